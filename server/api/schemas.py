"""The participant API's request and response bodies (docs/contracts.md section 4).

These models are the one source of the API's shapes: requests are parsed with them (``server.api.body``), responses
are built through them, and ``/api/v1/openapi.json`` is generated from them (``server.api.spec``). Every number has
bounds and every string a length, so a hostile body is a 400 naming the field, never a 500.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt

Text200 = Annotated[str, Field(max_length=200)]
Label = Annotated[str, Field(max_length=64)]


class Body(BaseModel):
    """A request body: unknown fields are refused, numbers must be finite."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Out(BaseModel):
    """A response body."""

    model_config = ConfigDict(extra="forbid")


# ---- requests ---------------------------------------------------------------------------------------------------


class ParticipantCreate(Body):
    prolific_pid: Text200 | None = None
    study_id: Text200 | None = None
    session_id: Text200 | None = None
    client_key: Annotated[str, Field(min_length=8, max_length=64, pattern=r"^[A-Za-z0-9_-]+$")] | None = Field(
        None, description="A random key the client chose for this start: a retried POST returns the same participant")


class Playback(Body):
    """What the participant's browser actually played during the set."""

    fps: Annotated[float, Field(ge=0, le=1000)] = Field(description="Mean frames per second drawn during the set")
    hidden: StrictBool = Field(description="Whether the tab was hidden at some point during the set")
    frames: Annotated[StrictInt, Field(ge=0, le=10_000_000)] = Field(description="Frames drawn during the set")


class RankingBody(Body):
    ranking: Annotated[list[Label], Field(max_length=64)] = Field(description="The set's labels, best first")
    seconds_on_set: Annotated[float, Field(ge=0, le=86400)] | None = None
    loops_watched: Annotated[StrictInt, Field(ge=0, le=100_000)] | None = None
    playback: Playback | None = None
    seconds_shown: Annotated[float, Field(ge=0, le=86400)] | None = Field(
        None, description="Seconds from the first frame showing every character of the set to the answer")
    speed: Annotated[float, Field(ge=0.25, le=16)] | None = Field(
        None, description="The playback rate the set was watched at (other than 1 only where the survey allows it)")


# A scale answer is an integer; text is a string; a bool is accepted here and refused by the survey's questions (422).
Answer = StrictBool | Annotated[StrictInt, Field(ge=-1_000_000, le=1_000_000)] | Annotated[str, Field(max_length=5000)]


class FeedbackBody(Body):
    answers: Annotated[dict[Annotated[str, Field(max_length=64)], Answer], Field(max_length=100)]


class Screen(Body):
    width: Annotated[StrictInt, Field(ge=0, le=100_000)]
    height: Annotated[StrictInt, Field(ge=0, le=100_000)]


ScreenoutReason = Literal["no_webgl", "low_fps", "small_screen", "declined"]


class ScreenoutBody(Body):
    reason: ScreenoutReason
    fps: Annotated[float, Field(ge=0, le=1000)] | None = None
    screen: Screen | None = None
    prolific_pid: Text200 | None = None


# ---- responses --------------------------------------------------------------------------------------------------


class StimulusRef(Out):
    label: str
    url: str


class PublicSet(Out):
    set_id: str
    stimuli: list[StimulusRef]


class PublicSection(Out):
    section_id: str
    title: str
    criterion: str
    sets: list[PublicSet]


class Assignment(Out):
    sections: list[PublicSection]


class SurveyInfo(Out):
    survey_id: str
    title: str
    texts: dict[str, Any]
    feedback: list[dict[str, Any]]
    labels: list[str]
    training: PublicSet | None
    n_sets: int
    bounds: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="Per set id: the manifest's build-time box of where its characters ever "
        "are ({min, max, about_root}, metres); the viewer frames the set from it")
    min_fps: float = Field(0.0, ge=0, description="The manifest's analysis.min_fps: a browser that cannot play this "
                           "smoothly is told so before consent (0: no check)")
    status: Literal["open", "paused", "closed", "full"] = Field(
        "open", description="Whether the survey takes new participants; who is in already can finish in any state")
    allow_speed: bool = Field(False, description="Whether the config lets jl_speed change the playback rate")


class ParticipantCreated(Out):
    participant_id: str
    token: str
    assignment: Assignment
    resumed: bool = Field(False, description="True when an earlier start of the same client key or Prolific "
                                             "session was returned instead of a new participant")


class ParticipantState(Out):
    participant_id: str
    survey_id: str
    assignment: Assignment
    answered: dict[str, list[str]]
    completed: bool
    feedback: dict[str, Any] | None


class RankingStored(Out):
    set_id: str
    ranking: list[str]
    stored: bool


class FeedbackStored(Out):
    answers: dict[str, Any]
    stored: bool


class Completion(Out):
    completion_code: str | None
    redirect_url: str | None


class ScreenoutStored(Out):
    stored: bool


class ErrorDetail(Out):
    status: int
    code: str
    message: str


class Error(Out):
    error: ErrorDetail
    missing_sets: list[str] | None = Field(None, description="With 409 sets_missing: the sets not answered yet")
