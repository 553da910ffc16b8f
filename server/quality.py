"""Quality signals per participant, shown and exported, never used to reject anyone silently.

- ``ranked_before_one_loop``: a set answered sooner after its first file was fetched than one loop of its animation
  (the manifest's ``duration_s``) lasts, so the participant cannot have watched it;
- ``stimuli_not_fetched``: a set answered although none of its files was fetched with this participant's url;
- ``attention_check_failed``: an attention-check set in which the deliberately broken stimulus was not ranked last;
- ``prolific_id_restarted``: the same Prolific id started again (it resumed the first participant).

The dashboard counts them, ``/admin/surveys/<id>/participants.csv`` lists them, and the report reads
:func:`participant_flags` (its ``quality_flags`` column) to state, and optionally exclude, flagged participants.
"""

from __future__ import annotations

import json

from sqlalchemy import and_, select
from sqlalchemy.orm import Session

from server.models import Participant, Ranking, StimulusFetch
from server.surveys import SurveyDocs
from server.surveys import docs as survey_docs

FLAGS = ("ranked_before_one_loop", "stimuli_not_fetched", "attention_check_failed", "prolific_id_restarted")
COLUMNS = ["participant_id", "prolific_pid", "study_id", "session_id", "started_at", "completed_at", "starts",
           "sets_answered", "sets_before_one_loop", "sets_not_fetched", "attention_checks", "attention_failed",
           "quality_flags"]


def _seconds(later, earlier) -> float:
    # SQLite gives naive datetimes, PostgreSQL aware ones; both columns come from the same database.
    return (later - earlier).total_seconds()


def participant_quality(session: Session, docs: SurveyDocs) -> list[dict]:
    """One row per participant of the survey (columns :data:`COLUMNS`), in start order."""
    sets = docs.set_index()
    key_sets, key_stimuli = docs.key.get("sets", {}), docs.key.get("stimuli", {})
    answers: dict[int, list] = {}
    for pk, set_id, ranking_json, answered_at, fetched_at in session.execute(
            select(Ranking.participant_pk, Ranking.set_id, Ranking.ranking_json, Ranking.created_at,
                   StimulusFetch.first_at)
            .join(Participant, Participant.id == Ranking.participant_pk)
            .outerjoin(StimulusFetch, and_(StimulusFetch.participant_pk == Ranking.participant_pk,
                                           StimulusFetch.set_id == Ranking.set_id))
            .where(Participant.survey_id == docs.survey_id)):
        answers.setdefault(pk, []).append((set_id, json.loads(ranking_json), answered_at, fetched_at))
    rows = []
    for p in session.scalars(select(Participant).where(Participant.survey_id == docs.survey_id)
                             .order_by(Participant.id)):
        shown = {st["set_id"]: st["stimuli"] for sec in json.loads(p.assignment_json)["sections"]
                 for st in sec["sets"]}
        fast = unfetched = checks = failed = 0
        for set_id, ranking, answered_at, fetched_at in answers.get(p.id, []):
            if fetched_at is None:
                unfetched += 1
            elif _seconds(answered_at, fetched_at) < float(sets.get(set_id, ({}, {}))[1].get("duration_s") or 0):
                fast += 1
            if key_sets.get(set_id, {}).get("attention_check"):
                broken = [s["label"] for s in shown.get(set_id, [])
                          if key_stimuli.get(s["stimulus_id"], {}).get("is_attention_check")]
                if broken:
                    checks += 1
                    failed += int(ranking[-1] != broken[0])
        flags = [name for name, on in zip(FLAGS, (fast, unfetched, failed, p.starts > 1), strict=True) if on]
        rows.append({"participant_id": p.participant_id, "prolific_pid": p.prolific_pid, "study_id": p.study_id,
                     "session_id": p.session_id, "started_at": p.created_at.isoformat(),
                     "completed_at": p.completed_at.isoformat() if p.completed_at else None, "starts": p.starts,
                     "sets_answered": len(answers.get(p.id, [])), "sets_before_one_loop": fast,
                     "sets_not_fetched": unfetched, "attention_checks": checks, "attention_failed": failed,
                     "quality_flags": ";".join(flags)})
    return rows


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
