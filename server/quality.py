"""Quality signals per participant, shown and exported, never used to reject anyone silently.

- ``ranked_before_one_loop``: a set answered before one loop of its animation (the manifest's ``duration_s``)
  can have played on screen. The client says when the set was *shown* (``seconds_shown``: from the first frame
  with every character drawn, so preloading changes nothing), how many loops played and at which speed; a set is
  flagged when fewer than one loop played or ``seconds_shown x speed < duration_s``. A ranking without
  ``seconds_shown`` (a client that never drew the set) falls back to the time since the set's first fetch;
- ``stimuli_not_fetched``: a set answered although none of its files was fetched with this participant's url;
- ``attention_check_failed``: an attention-check set in which the deliberately broken stimulus was not ranked last;
- ``prolific_id_restarted``: the same Prolific id and session started again (it resumed the first participant);
- ``duplicate_prolific_id``: a Prolific id that an earlier participant of the survey started from another
  Prolific session: a participant of its own (``duplicate_of`` names the earlier one);
- ``no_prolific_id``: started without a Prolific id (on a survey that does not require one).

The dashboard counts them, ``/admin/surveys/<id>/participants.csv`` lists them, and the report reads
:func:`participant_flags` (its ``quality_flags`` column) to state, and optionally exclude, flagged participants.
"""

from __future__ import annotations

import json
from typing import NamedTuple

from sqlalchemy import and_, select
from sqlalchemy.orm import Session

from server.models import Participant, Ranking, StimulusFetch
from server.surveys import SurveyDocs
from server.surveys import docs as survey_docs

FLAGS = ("ranked_before_one_loop", "stimuli_not_fetched", "attention_check_failed", "prolific_id_restarted",
         "duplicate_prolific_id", "no_prolific_id")
COLUMNS = ["participant_id", "prolific_pid", "study_id", "session_id", "started_at", "completed_at", "starts",
           "duplicate_of", "sets_answered", "sets_before_one_loop", "sets_not_fetched", "attention_checks",
           "attention_failed", "quality_flags"]


class _Answer(NamedTuple):
    set_id: str
    ranking: list[str]
    answered_at: object
    fetched_at: object
    seconds_shown: float | None
    loops: int | None
    speed: float | None


def _seconds(later, earlier) -> float:
    # SQLite gives naive datetimes, PostgreSQL aware ones; both columns come from the same database.
    return (later - earlier).total_seconds()


def _too_fast(a: _Answer, duration_s: float) -> bool:
    """Whether the answer came before one loop of the set can have played on the participant's screen."""
    if a.seconds_shown is not None:
        return (a.loops or 0) < 1 or a.seconds_shown * (a.speed or 1.0) < duration_s
    return a.fetched_at is not None and _seconds(a.answered_at, a.fetched_at) < duration_s


def _answers(session: Session, survey_id: str) -> dict[int, list[_Answer]]:
    answers: dict[int, list[_Answer]] = {}
    for pk, set_id, ranking_json, answered_at, fetched_at, shown, loops, speed in session.execute(
            select(Ranking.participant_pk, Ranking.set_id, Ranking.ranking_json, Ranking.created_at,
                   StimulusFetch.first_at, Ranking.seconds_shown, Ranking.loops_watched, Ranking.speed)
            .join(Participant, Participant.id == Ranking.participant_pk)
            .outerjoin(StimulusFetch, and_(StimulusFetch.participant_pk == Ranking.participant_pk,
                                           StimulusFetch.set_id == Ranking.set_id))
            .where(Participant.survey_id == survey_id)):
        answers.setdefault(pk, []).append(
            _Answer(set_id, json.loads(ranking_json), answered_at, fetched_at, shown, loops, speed))
    return answers


def _row(p: Participant, mine: list[_Answer], docs: SurveyDocs, sets: dict) -> dict:
    key_sets, key_stimuli = docs.key.get("sets", {}), docs.key.get("stimuli", {})
    shown = {st["set_id"]: st["stimuli"] for sec in json.loads(p.assignment_json)["sections"] for st in sec["sets"]}
    fast = unfetched = checks = failed = 0
    for a in mine:
        unfetched += a.fetched_at is None
        fast += _too_fast(a, float(sets.get(a.set_id, ({}, {}))[1].get("duration_s") or 0))
        if key_sets.get(a.set_id, {}).get("attention_check"):
            broken = [s["label"] for s in shown.get(a.set_id, [])
                      if key_stimuli.get(s["stimulus_id"], {}).get("is_attention_check")]
            if broken:
                checks += 1
                failed += int(a.ranking[-1] != broken[0])
    on = (fast, unfetched, failed, p.starts > 1, p.duplicate_of is not None, not p.prolific_pid)
    flags = [name for name, hit in zip(FLAGS, on, strict=True) if hit]
    return {"participant_id": p.participant_id, "prolific_pid": p.prolific_pid, "study_id": p.study_id,
            "session_id": p.session_id, "started_at": p.created_at.isoformat(),
            "completed_at": p.completed_at.isoformat() if p.completed_at else None, "starts": p.starts,
            "duplicate_of": p.duplicate_of, "sets_answered": len(mine), "sets_before_one_loop": fast,
            "sets_not_fetched": unfetched, "attention_checks": checks, "attention_failed": failed,
            "quality_flags": ";".join(flags)}


def participant_quality(session: Session, docs: SurveyDocs) -> list[dict]:
    """One row per participant of the survey (columns :data:`COLUMNS`), in start order."""
    sets = docs.set_index()
    answers = _answers(session, docs.survey_id)
    return [_row(p, answers.get(p.id, []), docs, sets)
            for p in session.scalars(select(Participant).where(Participant.survey_id == docs.survey_id)
                                     .order_by(Participant.id))]


def participant_flags(session: Session, survey_id: str) -> dict[str, list[str]]:
    """participant_id -> its quality flags (empty list: none), for the survey ``survey_id``."""
    docs = survey_docs(session, survey_id)
    if docs is None:
        raise ValueError(f"survey_id: no published survey {survey_id!r}")
    return {r["participant_id"]: [f for f in r["quality_flags"].split(";") if f]
            for r in participant_quality(session, docs)}


def flag_counts(rows: list[dict]) -> dict[str, int]:
    """flag -> participants carrying it, over :func:`participant_quality` rows."""
    return {flag: sum(flag in r["quality_flags"].split(";") for r in rows) for flag in FLAGS}
