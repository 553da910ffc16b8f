"""A study's running state: open, paused or closed, with an optional cap and close time, and the per-survey
settings of the bundle's ``study`` block (what the survey config's ``study:`` says; docs/running-a-study.md).

Only an ``open`` survey takes new participants. Whoever is in already can go on and finish in every state: their
token keeps working, and their answers count. A cap counts every participant started (completed and in progress).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from typing import Literal, cast

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from server.models import Participant, Survey

STATES = ("open", "paused", "closed")
# What a survey that is not taking participants says about itself (the API's status; 410 codes survey_<status>).
STATUSES = ("open", "paused", "closed", "full")
# Lab mode: many participants behind one address (a campus NAT, a lab's machines).
LAB_LIMITS = {"starts": "600 per minute;6000 per hour", "screenouts": "600 per minute;6000 per hour"}


@dataclass(frozen=True)
class StudySettings:
    """The manifest's ``study`` block with its defaults (bundles built before it had one get these)."""

    require_prolific: bool
    allow_speed: bool
    max_participants: int | None
    closes_at: dt.datetime | None
    limits: dict[str, str]  # only what the config sets (or lab mode): server.ratelimit has today's defaults
    lab_mode: bool


def _when(value: object, where: str) -> dt.datetime | None:
    if value is None:
        return None
    if not isinstance(value, str):
        raise ValueError(f"{where}: must be an ISO 8601 date and time with a time zone")
    when = dt.datetime.fromisoformat(value.replace("Z", "+00:00"))
    if when.tzinfo is None:
        raise ValueError(f"{where}: {value!r} has no time zone (write e.g. 2027-01-31T18:00:00Z)")
    return when


def settings(manifest: dict) -> StudySettings:
    """The study settings of a manifest. ``require_prolific`` defaults to whether a completion code is set."""
    block = manifest.get("study") or {}
    require = block.get("require_prolific")
    if require is None:
        require = bool((manifest.get("completion") or {}).get("code"))
    lab = bool(block.get("lab_mode", False))
    limits = dict(LAB_LIMITS) if lab else {}
    limits.update({k: v for k, v in (block.get("limits") or {}).items() if v})
    return StudySettings(require_prolific=bool(require), allow_speed=bool(block.get("allow_speed", False)),
                         max_participants=block.get("max_participants"),
                         closes_at=_when(block.get("closes_at"), "manifest.json: study.closes_at"),
                         limits=limits, lab_mode=lab)


def _aware(when: dt.datetime) -> dt.datetime:
    # SQLite hands back naive datetimes; every time this server stores is UTC.
    return when if when.tzinfo is not None else when.replace(tzinfo=dt.UTC)


Status = Literal["open", "paused", "closed", "full"]


def status(session: Session, survey: Survey, now: dt.datetime | None = None) -> Status:
    """``open``, ``paused``, ``closed`` (by state or close time) or ``full`` (the cap is reached)."""
    if survey.state in ("paused", "closed"):
        return cast(Status, survey.state)
    now = now or dt.datetime.now(dt.UTC)
    if survey.closes_at is not None and now >= _aware(survey.closes_at):
        return "closed"
    if survey.max_participants is not None:
        started = session.scalar(select(func.count()).select_from(Participant)
                                 .where(Participant.survey_id == survey.survey_id))
        if (started or 0) >= survey.max_participants:
            return "full"
    return "open"


def set_state(session: Session, survey_id: str, state: str, max_participants: int | None = None,
              closes_at: dt.datetime | None = None, clear_caps: bool = False) -> Survey:
    """Open, pause or close ``survey_id``; on open, optionally a new cap and close time (``clear_caps``: none)."""
    if state not in STATES:
        raise ValueError(f"state: must be one of {', '.join(STATES)}, got {state!r}")
    if max_participants is not None and max_participants < 1:
        raise ValueError(f"max_participants: must be at least 1, got {max_participants}")
    if closes_at is not None and closes_at.tzinfo is None:
        raise ValueError("closes_at: needs a time zone (e.g. 2027-01-31T18:00:00Z)")
    survey = session.get(Survey, survey_id)
    if survey is None:
        raise ValueError(f"survey_id: no published survey {survey_id!r}")
    survey.state = state
    if clear_caps:
        survey.max_participants, survey.closes_at = None, None
    if max_participants is not None:
        survey.max_participants = max_participants
    if closes_at is not None:
        survey.closes_at = closes_at
    return survey
