"""SQLAlchemy 2 models. JSON documents (manifest, key, assignment) are stored as text so that SQLite and
PostgreSQL hold byte-identical values."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import (
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


class Base(DeclarativeBase):
    pass


class Survey(Base):
    __tablename__ = "surveys"

    survey_id: Mapped[str] = mapped_column(String(64), primary_key=True)
    title: Mapped[str] = mapped_column(Text)
    manifest_json: Mapped[str] = mapped_column(Text)
    key_json: Mapped[str] = mapped_column(Text)
    bundle_sha256: Mapped[str] = mapped_column(String(64))
    # Incremented atomically for each new participant: the row of the Latin square and the assignment seed.
    n_participants: Mapped[int] = mapped_column(Integer, default=0)
    published_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    # "open", "paused" or "closed" (server.study): only an open survey takes new participants.
    state: Mapped[str] = mapped_column(String(16), default="open", server_default="open")
    # Caps from the config's study block at publish, changeable by `jitterlab survey open`; None: no cap.
    max_participants: Mapped[int | None] = mapped_column(Integer, nullable=True)
    closes_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    # Participants deleted on withdrawal: the count stays on record, never who they were.
    deletions: Mapped[int] = mapped_column(Integer, default=0, server_default="0")


class Stimulus(Base):
    __tablename__ = "stimuli"

    stimulus_id: Mapped[str] = mapped_column(String(16), primary_key=True)
    survey_id: Mapped[str] = mapped_column(ForeignKey("surveys.survey_id", ondelete="CASCADE"), index=True)
    set_id: Mapped[str] = mapped_column(String(128))
    sha256: Mapped[str] = mapped_column(String(64))
    data: Mapped[bytes] = mapped_column(LargeBinary)


class Participant(Base):
    __tablename__ = "participants"
    __table_args__ = (UniqueConstraint("survey_id", "client_key", name="uq_participants_client_key"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    participant_id: Mapped[str] = mapped_column(String(32), unique=True)
    survey_id: Mapped[str] = mapped_column(ForeignKey("surveys.survey_id", ondelete="CASCADE"), index=True)
    # sha256 of a 256-bit random token: a fast hash is enough for a secret that cannot be guessed.
    token_sha256: Mapped[str] = mapped_column(String(64))
    sequence: Mapped[int] = mapped_column(Integer)
    seed: Mapped[int] = mapped_column(Integer)
    assignment_json: Mapped[str] = mapped_column(Text)
    prolific_pid: Mapped[str | None] = mapped_column(String(200), nullable=True)
    study_id: Mapped[str | None] = mapped_column(String(200), nullable=True)
    session_id: Mapped[str | None] = mapped_column(String(200), nullable=True)
    feedback_json: Mapped[str | None] = mapped_column(Text, nullable=True)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    completed_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    # The row of the Latin square (chosen among the rows least used by participants who answered).
    latin_row: Mapped[int | None] = mapped_column(Integer, nullable=True)
    # A key the client chose for its start: a retried POST returns this participant instead of a new one.
    client_key: Mapped[str | None] = mapped_column(String(64), nullable=True)
    # How often this participant was started: > 1 when the same Prolific id came back (a cleared browser).
    starts: Mapped[int] = mapped_column(Integer, default=1)
    # The Prolific id of an earlier participant of the survey, started from another Prolific session: kept as a
    # participant of its own and flagged, never allowed to take over the earlier one's place.
    duplicate_of: Mapped[str | None] = mapped_column(String(32), nullable=True)


class StimulusFetch(Base):
    """When a participant first fetched one of a set's stimuli (the quality signals compare it with the answer)."""

    __tablename__ = "stimulus_fetches"

    participant_pk: Mapped[int] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), primary_key=True)
    set_id: Mapped[str] = mapped_column(String(128), primary_key=True)
    first_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True))


class Ranking(Base):
    __tablename__ = "rankings"
    __table_args__ = (UniqueConstraint("participant_pk", "set_id", name="uq_rankings_participant_set"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    participant_pk: Mapped[int] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"), index=True)
    set_id: Mapped[str] = mapped_column(String(128))
    # The labels best first, as JSON: '["C","A","F","B","E","D"]'.
    ranking_json: Mapped[str] = mapped_column(Text)
    seconds_on_set: Mapped[float | None] = mapped_column(Float, nullable=True)
    loops_watched: Mapped[int | None] = mapped_column(Integer, nullable=True)
    # What the browser played during the set (the ranking's optional "playback" record).
    playback_fps: Mapped[float | None] = mapped_column(Float, nullable=True)
    playback_hidden: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    playback_frames: Mapped[int | None] = mapped_column(Integer, nullable=True)
    # Seconds from the first frame showing every character of the set to the answer (the client's clock).
    seconds_shown: Mapped[float | None] = mapped_column(Float, nullable=True)
    # The playback rate the set was watched at (1 unless the survey's config allows jl_speed).
    speed: Mapped[float | None] = mapped_column(Float, nullable=True)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class Screenout(Base):
    """Someone who stopped before consent, and why (no WebGL, too slow, too small a screen, declined)."""

    __tablename__ = "screenouts"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    survey_id: Mapped[str] = mapped_column(ForeignKey("surveys.survey_id", ondelete="CASCADE"), index=True)
    reason: Mapped[str] = mapped_column(String(32))
    fps: Mapped[float | None] = mapped_column(Float, nullable=True)
    screen_width: Mapped[int | None] = mapped_column(Integer, nullable=True)
    screen_height: Mapped[int | None] = mapped_column(Integer, nullable=True)
    prolific_pid: Mapped[str | None] = mapped_column(String(200), nullable=True)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class Researcher(Base):
    __tablename__ = "researchers"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    username: Mapped[str] = mapped_column(String(80), unique=True)
    password_hash: Mapped[str] = mapped_column(String(256))
    # Part of every session cookie; logout and a password change increment it, which ends every session at once.
    session_version: Mapped[int] = mapped_column(Integer, default=0)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class RateLimit(Base):
    """A rate-limit counter (Flask-Limiter's fixed windows), shared by every worker process."""

    __tablename__ = "rate_limits"

    key: Mapped[str] = mapped_column(String(512), primary_key=True)
    count: Mapped[int] = mapped_column(Integer)
    expires_at: Mapped[float] = mapped_column(Float)  # Unix time


class ReportCache(Base):
    """The last report computed for a survey, with the answers' revision it was computed from."""

    __tablename__ = "report_cache"

    survey_id: Mapped[str] = mapped_column(ForeignKey("surveys.survey_id", ondelete="CASCADE"), primary_key=True)
    revision: Mapped[str | None] = mapped_column(String(64), nullable=True)
    computed_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    body_html: Mapped[str | None] = mapped_column(Text, nullable=True)
    zip_data: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
    # A computation under way: for which revision and since when (another worker then does not start one).
    pending_revision: Mapped[str | None] = mapped_column(String(64), nullable=True)
    pending_since: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
