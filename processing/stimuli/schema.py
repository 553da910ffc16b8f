"""The survey config schema (pydantic): what a ``survey_configs/*.yaml`` file may hold.

Only the shape of the file is checked here; :mod:`processing.stimuli.config` checks what needs the data (clips
exist and are long enough, methods and parameters are known, sections referred to exist).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AwareDatetime, BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "AmcSpec", "AnalysisSpec", "AttentionCheckSpec", "BrokenSpec", "BvhSpec", "CompletionSpec", "CounterbalanceSpec",
    "FeedbackQuestion", "LimitsSpec", "NoiseSpec", "NoisySourceSpec", "SectionSpec", "SetSpec", "StudySpec",
    "SurveyConfig", "TextsSpec",
    "TuneSpec", "VariantSpec", "PRIORITIES", "SPECIAL_METHODS", "THESIS_VARIANTS",
]

PRIORITIES = ("mpjpe", "aae")
# Variants that are not smoothing methods: the clip itself and the noisy input every method starts from.
SPECIAL_METHODS = ("ground_truth", "noisy")
THESIS_VARIANTS = ("ground_truth", "noisy", "bspline", "savgol", "des", "lstm")

Identifier = Annotated[str, Field(pattern=r"^[a-z0-9][a-z0-9_-]{0,63}$")]
Priority = Literal["mpjpe", "aae"]
Params = dict[str, Any]


class _Strict(BaseModel):
    # Unknown keys are errors: a misspelt key would otherwise be silently ignored.
    model_config = ConfigDict(extra="forbid", frozen=True)


class NoiseSpec(_Strict):
    model: Literal["initial", "final", "dropout"] = "final"
    seed: Annotated[int, Field(ge=0)] = 0
    preset: str | None = None  # a real estimator's error (processing.noise_presets); params override it
    params: dict[str, float | str] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _known_preset(self) -> NoiseSpec:
        # The preset is calibrated on the set's clip when the plan is made (processing.stimuli.config), and its
        # strengths are written into the set's noise parameters there: the plan, the cache key and the study
        # record hold the numbers used. Here only the name and the model are checked.
        if self.preset is not None:
            from processing.noise_presets import check

            check(self.preset, self.model)
        return self


class TuneSpec(_Strict):
    """Parameters from a ``jitterlab tune`` result file (path relative to the config): the entry for this method,
    weight ``w`` (the weight of MPJPE in ``w MPJPE + (1 - w) AAE``; one, or one per priority) and search."""

    file: str
    weight: Annotated[float, Field(ge=0.0, le=1.0)] | dict[Priority, Annotated[float, Field(ge=0.0, le=1.0)]]
    strategy: Literal["mean_error", "standard_grid", "adaptive_grid"] = "mean_error"


class VariantSpec(_Strict):
    """One version of the motion in every set: ``"savgol"`` alone, or a mapping with method and parameters."""

    name: Identifier
    method: str | None = None  # default: the name; a plugin may be named "package.module:function"
    params: Params = Field(default_factory=dict)
    by_priority: dict[Priority, Params] = Field(default_factory=dict)
    tune: TuneSpec | None = None
    # A method's output computed elsewhere: a motion file (relative to the config) on the clip's skeleton and
    # fps; frames: which [start, stop) of the file are the set's frames (default: all of it, or the set's cut
    # of it when it holds the whole clip).
    source: str | None = None
    frames: tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=1)]] | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_name(cls, value: Any) -> Any:
        return {"name": value} if isinstance(value, str) else value

    @model_validator(mode="after")
    def _source_alone(self) -> VariantSpec:
        if self.source is not None and (self.method or self.params or self.by_priority or self.tune):
            raise ValueError("a variant with source (a file) takes no method, params, by_priority or tune")
        if self.frames is not None and self.source is None:
            raise ValueError("frames belongs to a variant with source (which frames of the file)")
        if self.frames is not None and self.frames[0] >= self.frames[1]:
            raise ValueError(f"frames [start, stop) needs start < stop, got {list(self.frames)}")
        return self

    @property
    def method_name(self) -> str:
        return self.method or self.name


class BvhSpec(_Strict):
    """How to read a BVH clip, which states neither: its length unit (a name, or metres per file unit; "auto"
    takes whichever of m, cm, mm, inch makes the body about 1.7 m tall) and its up axis."""

    units: Literal["auto", "m", "cm", "mm", "inch"] | Annotated[float, Field(gt=0.0)] = "auto"
    up: Literal["y", "z"] = "y"


class AmcSpec(_Strict):
    """How to read an Acclaim AMC clip when the defaults do not hold: its skeleton file (``asf``, relative to the
    config; default: the subject's ``.asf`` beside the clip, or the only one there) and its frame rate (``fps``;
    AMC files do not state it, and CMU's are 120)."""

    asf: str | None = None
    fps: Annotated[float, Field(gt=0.0, le=1000.0)] | None = None


class NoisySourceSpec(_Strict):
    """Real noisy input: an estimator's output (a motion file, relative to the config). Frame ``offset`` of the
    file (counted at its own fps) shows the clip's frame 0; a different fps is resampled by slerp."""

    source: str
    offset: int = 0


class SetSpec(_Strict):
    """One set: a clip, its length (exactly one of ``duration_s``, ``cycles``, ``frames``), noise, priority.

    With ``noisy: {source: ...}`` the set shows a real estimator's output instead of a noise model, the clip
    being its ground truth; without a clip, a set shows real noise with no ground truth (and so no metrics).
    """

    id: Identifier | None = None
    clip: str | None = None
    duration_s: Annotated[float, Field(gt=0.0, le=600.0)] | None = None
    cycles: Annotated[int, Field(ge=1, le=100)] | None = None
    frames: tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=1)]] | None = None
    noise: NoiseSpec = Field(default_factory=NoiseSpec)
    priority: Priority | None = None
    variants: list[VariantSpec] | None = None
    noisy: NoisySourceSpec | None = None
    bvh: BvhSpec | None = None  # how to read the clip when it is a BVH file
    amc: AmcSpec | None = None  # how to read the clip when it is an Acclaim AMC file

    @property
    def clip_key(self) -> str:
        """What identifies the set's motion: the clip, or the noisy file of a set without ground truth."""
        return self.clip if self.clip is not None else self.noisy.source  # type: ignore[union-attr]

    @model_validator(mode="after")
    def _one_length(self) -> SetSpec:
        if self.clip is None and self.noisy is None:
            raise ValueError("required key is missing: clip (the ground truth), or noisy: {source: FILE} for real "
                             "noise without one")
        if self.noisy is not None and "noise" in self.model_fields_set:
            raise ValueError("give noise (a noise model) or noisy (a file of real noise), not both")
        given = [k for k in ("duration_s", "cycles", "frames") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of duration_s (seconds), cycles (whole loops of a looping clip) or frames "
                f"([start, stop)); got {', '.join(given) if given else 'none'}"
            )
        if self.frames is not None and self.frames[0] >= self.frames[1]:
            raise ValueError(f"frames [start, stop) needs start < stop, got {list(self.frames)}")
        return self


class BrokenSpec(_Strict):
    """The deliberately broken variant of an attention check: the ground truth shaken by per-frame random
    rotations of every joint (``sd_deg`` degrees), replacing the variant ``replaces`` (default: the last)."""

    replaces: Identifier | None = None
    sd_deg: Annotated[float, Field(gt=0.0, le=180.0)] = 25.0
    seed: Annotated[int, Field(ge=0)] = 0


class AttentionCheckSpec(SetSpec):
    section: Identifier
    broken: BrokenSpec = Field(default_factory=BrokenSpec)


class SectionSpec(_Strict):
    id: Identifier
    title: str = Field(min_length=1)
    criterion: str = Field(min_length=1)
    # What the section asks, as a short id ("jitter", "naturalness"): the report groups sections by it. Default:
    # the section's id.
    criterion_id: Identifier | None = None
    sets: list[SetSpec] | None = None
    sets_from: Identifier | None = None  # the same clips as another section (priorities swapped by the rule)

    @model_validator(mode="after")
    def _sets_or_from(self) -> SectionSpec:
        if (self.sets is None) == (self.sets_from is None):
            raise ValueError("give exactly one of sets (a list) or sets_from (the id of another section)")
        if self.sets is not None and not self.sets:
            raise ValueError("sets must hold at least one set")
        return self


class TextsSpec(_Strict):
    welcome: str = Field(min_length=1)
    consent: str = Field(min_length=1)
    instructions: str = Field(min_length=1)
    completion: str = Field(min_length=1)


class FeedbackQuestion(_Strict):
    id: Identifier
    text: str = Field(min_length=1)
    kind: Literal["text", "scale"] = "text"
    min: int | None = None
    max: int | None = None

    @model_validator(mode="after")
    def _scale_bounds(self) -> FeedbackQuestion:
        if self.kind == "scale" and (self.min is None or self.max is None or self.min >= self.max):
            raise ValueError("a scale question needs integers min < max")
        if self.kind == "text" and (self.min is not None or self.max is not None):
            raise ValueError("min and max belong to kind: scale only")
        return self


class CompletionSpec(_Strict):
    code: Annotated[str, Field(pattern=r"^[A-Za-z0-9]{4,32}$")]
    redirect_url: Annotated[str, Field(pattern=r"^https?://\S+$")] | None = None


class CounterbalanceSpec(_Strict):
    sections: Literal["fixed", "random", "latin_square"] = "latin_square"
    sets: Literal["fixed", "random", "latin_square"] = "random"


class AnalysisSpec(_Strict):
    """The planned analysis, fixed before any answer comes in: the report checks what it ran against it."""

    alpha: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.05
    power: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.8  # the target of `jitterlab plan`
    effect: Annotated[float, Field(gt=0.0)] = 0.5  # difference in mean rank between two methods to detect
    min_fps: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.0  # sets played slower than this are excluded
    exclude_flagged: bool = False  # leave out participants who failed an attention check


RateLimit = Annotated[str, Field(pattern=r"^\d+ per (\d+ )?(second|minute|hour|day)s?(;\d+ per (\d+ )?"
                                         r"(second|minute|hour|day)s?)*$")]


class LimitsSpec(_Strict):
    """Per-address limits of the survey server (Flask-Limiter syntax); unset: the server's defaults."""

    starts: RateLimit | None = None  # participant starts from one address (default 30 per minute;300 per hour)
    screenouts: RateLimit | None = None  # screen-outs from one address (the same default)


class StudySpec(_Strict):
    """How the server runs the study: who may start, until when, and how many (docs/running-a-study.md)."""

    max_participants: Annotated[int, Field(ge=1)] | None = None  # completed plus in progress
    closes_at: AwareDatetime | None = None  # no new participants from then on (ISO 8601 with a zone)
    require_prolific: bool | None = None  # refuse starts without PROLIFIC_PID; default: yes (a completion code)
    allow_speed: bool = False  # let ?jl_speed= change the playback rate (browser tests only, never a study)
    lab_mode: bool = False  # many participants behind one address: 600 starts a minute per address
    limits: LimitsSpec = Field(default_factory=LimitsSpec)

    def manifest(self, has_completion_code: bool) -> dict[str, Any]:
        """The manifest's ``study`` block, ``require_prolific`` resolved."""
        require = self.require_prolific if self.require_prolific is not None else has_completion_code
        return {"max_participants": self.max_participants,
                "closes_at": self.closes_at.isoformat() if self.closes_at else None,
                "require_prolific": require, "allow_speed": self.allow_speed, "lab_mode": self.lab_mode,
                "limits": self.limits.model_dump(exclude_none=True)}


class SurveyConfig(_Strict):
    survey_id: Identifier
    title: str = Field(min_length=1)
    seed: Annotated[int, Field(ge=0)]
    texts: TextsSpec
    feedback: list[FeedbackQuestion] = Field(default_factory=list)
    completion: CompletionSpec
    counterbalance: CounterbalanceSpec = Field(default_factory=CounterbalanceSpec)
    # "swap": a clip shown with MPJPE-priority parameters in one section gets AAE-priority ones in the other.
    priority_rule: Literal["swap", "none"] = "swap"
    variants: list[VariantSpec] = Field(default_factory=lambda: [VariantSpec(name=n) for n in THESIS_VARIANTS])
    sections: list[SectionSpec] = Field(min_length=1)
    training: SetSpec | None = None
    attention_check: AttentionCheckSpec | None = None
    analysis: AnalysisSpec = Field(default_factory=AnalysisSpec)
    study: StudySpec = Field(default_factory=StudySpec)
