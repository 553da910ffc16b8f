"""Tidy responses: one row per participant x set x stimulus, from the database or from the exported CSV.

The CSV export and the report read the same rows, so a report computed from an exported CSV equals the one
computed from the database (tested as the CSV round trip).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.csvsafe import restore, write_csv
from server.models import Participant, Ranking, Survey
from server.report.design import Design, criterion_id_of, from_bundle
from server.surveys import docs_for

COLUMNS = ["participant_id", "prolific_pid", "study_id", "session_id", "section_id", "criterion_id", "criterion",
           "set_id",
           "clip", "priority", "attention_check", "is_attention_check", "stimulus_id", "variant", "method",
           "params", "rank", "label", "position", "seconds_on_set", "seconds_shown", "loops_watched", "speed",
           "playback_fps", "tab_hidden", "playback_frames", "mpjpe_mm", "accel_mm_per_frame2", "answered_at",
           "started_at", "completed_at", "quality_flags"]
_INT = {"rank", "position", "loops_watched", "playback_frames"}
_FLOAT = {"seconds_on_set", "seconds_shown", "speed", "mpjpe_mm", "accel_mm_per_frame2", "playback_fps"}
_BOOL = {"attention_check", "is_attention_check"}
_OPTIONAL_BOOL = {"tab_hidden"}           # None when the browser sent no playback record


def _flags(session: Session, survey_id: str) -> dict[str, list[str]]:
    """participant_id -> quality flags, from the server's quality checks when they are installed."""
    try:
        from server.quality import participant_flags
    except ImportError:
        return {}
    return {str(k): sorted(v) for k, v in participant_flags(session, survey_id).items()}


def _iso(value) -> str:
    return value.isoformat() if value is not None else ""


def design_from_db(session: Session, survey_id: str) -> Design:
    """The design of the published survey ``survey_id`` (its manifest and key)."""
    survey = session.get(Survey, survey_id)
    if survey is None:
        raise ValueError(f"survey_id: no published survey {survey_id!r}")
    docs = docs_for(survey)
    return from_bundle(docs.manifest, docs.key)


def rows_from_db(session: Session, survey_id: str) -> list[dict]:
    """Every stored ranking of ``survey_id`` as tidy rows, ordered by participant, then assignment order."""
    survey = session.get(Survey, survey_id)
    if survey is None:
        raise ValueError(f"survey_id: no published survey {survey_id!r}")
    docs = docs_for(survey)
    sections = {sec["section_id"]: sec for sec in docs.manifest["sections"]}
    labels = docs.labels
    flags = _flags(session, survey_id)
    participants = session.scalars(select(Participant).where(Participant.survey_id == survey_id)
                                   .order_by(Participant.id)).all()
    rankings: dict[int, dict[str, Ranking]] = {}
    for r in session.scalars(select(Ranking).join(Participant).where(Participant.survey_id == survey_id)):
        rankings.setdefault(r.participant_pk, {})[r.set_id] = r
    rows = []
    for p in participants:
        answered = rankings.get(p.id, {})
        for sec in json.loads(p.assignment_json)["sections"]:
            for st in sec["sets"]:
                answer = answered.get(st["set_id"])
                if answer is None:
                    continue
                order = json.loads(answer.ranking_json)
                kset = docs.key["sets"].get(st["set_id"], {})
                for s in st["stimuli"]:
                    kstim = docs.key["stimuli"][s["stimulus_id"]]
                    metrics = kstim.get("metrics") or {}
                    rows.append({
                        "participant_id": p.participant_id, "prolific_pid": p.prolific_pid or "",
                        "study_id": p.study_id or "", "session_id": p.session_id or "",
                        "section_id": sec["section_id"],
                        "criterion_id": criterion_id_of(sections[sec["section_id"]]),
                        "criterion": sections[sec["section_id"]].get("criterion", ""),
                        "set_id": st["set_id"], "clip": kset.get("clip", ""), "priority": kset.get("priority") or "",
                        "attention_check": bool(kset.get("attention_check", False)),
                        "is_attention_check": bool(kstim.get("is_attention_check", False)),
                        "stimulus_id": s["stimulus_id"], "variant": kstim["variant"],
                        "method": kstim.get("method", kstim["variant"]),
                        "params": json.dumps(kstim.get("params") or {}, sort_keys=True),
                        "rank": order.index(s["label"]) + 1, "label": s["label"],
                        "position": labels.index(s["label"]) + 1,
                        "seconds_on_set": answer.seconds_on_set, "seconds_shown": answer.seconds_shown,
                        "loops_watched": answer.loops_watched,
                        # the playback rate of the answer: 1 unless the config allowed jl_speed
                        "speed": answer.speed if answer.speed is not None else 1.0,
                        "playback_fps": answer.playback_fps,
                        "tab_hidden": answer.playback_hidden,
                        "playback_frames": answer.playback_frames,
                        "mpjpe_mm": metrics.get("mpjpe_mm"), "accel_mm_per_frame2": metrics.get("accel_mm_per_frame2"),
                        "answered_at": _iso(answer.updated_at), "started_at": _iso(p.created_at),
                        "completed_at": _iso(p.completed_at),
                        "quality_flags": ";".join(flags.get(p.participant_id, []))})
    return rows


def to_csv(rows: Iterable[dict]) -> str:
    """The tidy CSV; text cells a spreadsheet would run as a formula are neutralised (``server.csvsafe``)."""
    return write_csv(COLUMNS, rows)


def from_csv(text: str) -> list[dict]:
    """Parse an export back into rows with the database's types (empty cells become None)."""
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames != COLUMNS:
        raise ValueError(f"csv: expected the columns {COLUMNS}, got {reader.fieldnames}")
    rows = []
    for line, raw in enumerate(reader, start=2):
        row: dict = {}
        for k, v in raw.items():
            if k in _INT:
                row[k] = int(v) if v != "" else None
            elif k in _FLOAT:
                row[k] = float(v) if v != "" else None
            elif k in _BOOL or (k in _OPTIONAL_BOOL and v != ""):
                if v not in ("True", "False"):
                    raise ValueError(f"csv line {line}: {k} must be True or False, got {v!r}")
                row[k] = v == "True"
            elif k in _OPTIONAL_BOOL:
                row[k] = None
            else:
                row[k] = restore(v)
        rows.append(row)
    return rows
