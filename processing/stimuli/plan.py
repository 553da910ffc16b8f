"""A survey config resolved: what the builder follows, set by set and variant by variant (data only)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from processing.stimuli.schema import SurveyConfig

__all__ = ["SetPlan", "SurveyPlan", "VariantPlan"]


@dataclass(frozen=True)
class VariantPlan:
    """A variant with its concrete parameters. ``kind``: ground_truth, noisy, method, source (a file) or broken."""

    name: str
    method: str
    params: dict[str, Any]  # as the method is called: a file parameter as the file's absolute path
    kind: str
    source: str | None = None  # kind source: the file's absolute path
    # File parameters as the config writes them (relative to its folder, or a shipped model's name): what the key
    # and the record show, so that neither depends on where the study folder is.
    written: dict[str, str] = field(default_factory=dict)

    @property
    def shown_params(self) -> dict[str, Any]:
        """The parameters as the key and the record show them (file parameters as written)."""
        return {**self.params, **self.written}


@dataclass(frozen=True)
class SetPlan:
    """One set, resolved: where its clip is, which frames, which noise, which variants with which parameters."""

    set_id: str
    section_id: str | None  # None for the training set
    clip: str | None  # as written in the config; None: real noise without a clip
    source: str  # embedded name or absolute path
    cut: tuple[str, int, int]  # ("slice", start, stop) or ("tile", n_frames, 0)
    n_frames: int
    fps: float
    noise_model: str
    noise_seed: int
    noise_params: dict[str, Any]
    priority: str | None  # None: priority_rule none and no priority given (no by_priority or per-priority tune)
    variants: tuple[VariantPlan, ...]
    attention_check: bool = False
    # Real noisy input: {"file": as written, "source": absolute path, "offset", "fps": the file's}; None: noise model
    noisy: dict[str, Any] | None = None
    has_truth: bool = True  # False: real noise without a clip, so no ground truth and no metrics
    load_options: dict[str, Any] = field(default_factory=dict)  # processing.load(source, **these): a BVH's units, up


@dataclass(frozen=True)
class SurveyPlan:
    config: SurveyConfig
    file: str
    config_sha256: str
    sections: tuple[tuple[str, tuple[SetPlan, ...]], ...]  # (section_id, sets) in config order
    training: SetPlan | None

    def all_sets(self) -> list[SetPlan]:
        """Every set to build, the training set first."""
        out = [self.training] if self.training else []
        return out + [s for _, sets in self.sections for s in sets]
