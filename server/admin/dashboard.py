"""Live counts for the researcher's dashboard: started, completed, drop-off and median time per set."""

from __future__ import annotations

import json
import statistics

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from server import quality
from server.assignment import set_ids_in_order
from server.models import Participant, Ranking, Screenout
from server.surveys import SurveyDocs


def survey_counts(session: Session, docs: SurveyDocs) -> dict:
    """``{"started", "completed", "in_progress", "screened_out": {reason: n}, "flagged": {flag: participants},
    "sets": [{"set_id", "section_id", "answered", "dropped_here", "median_seconds"}]}``; a participant "dropped"
    at the first set of their own order that they have not answered (only participants who have not completed)."""
    participants = session.execute(select(Participant.id, Participant.assignment_json, Participant.completed_at)
                                   .where(Participant.survey_id == docs.survey_id)).all()
    answers: dict[int, dict[str, float | None]] = {}
    for pk, set_id, seconds in session.execute(
            select(Ranking.participant_pk, Ranking.set_id, Ranking.seconds_on_set)
            .join(Participant).where(Participant.survey_id == docs.survey_id)):
        answers.setdefault(pk, {})[set_id] = seconds
    per_set = {set_id: {"set_id": set_id, "section_id": sec["section_id"], "answered": 0, "dropped_here": 0,
                        "seconds": []} for set_id, (sec, _) in docs.set_index().items()}
    completed = 0
    for pk, assignment_json, completed_at in participants:
        mine = answers.get(pk, {})
        for set_id, seconds in mine.items():
            if set_id in per_set:
                per_set[set_id]["answered"] += 1
                if seconds is not None:
                    per_set[set_id]["seconds"].append(seconds)
        if completed_at is not None:
            completed += 1
            continue
        pending = [s for s in set_ids_in_order(json.loads(assignment_json)) if s not in mine]
        if pending and pending[0] in per_set:
            per_set[pending[0]]["dropped_here"] += 1
    rows = []
    for entry in per_set.values():
        seconds = entry.pop("seconds")
        entry["median_seconds"] = round(statistics.median(seconds), 1) if seconds else None
        rows.append(entry)
    screened = dict(session.execute(select(Screenout.reason, func.count()).where(Screenout.survey_id == docs.survey_id)
                                    .group_by(Screenout.reason).order_by(Screenout.reason)).all())
    flagged = quality.flag_counts(quality.participant_quality(session, docs))
    return {"started": len(participants), "completed": completed,
            "in_progress": len(participants) - completed, "screened_out": screened, "flagged": flagged,
            "sets": rows}
