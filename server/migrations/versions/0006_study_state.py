"""Running a real study: survey state and caps, the deletion count, duplicate Prolific ids, when a set was shown
and at which speed, and the report cache.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-23
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("surveys") as batch:
        batch.add_column(sa.Column("state", sa.String(16), nullable=False, server_default="open"))
        batch.add_column(sa.Column("max_participants", sa.Integer(), nullable=True))
        batch.add_column(sa.Column("closes_at", sa.DateTime(timezone=True), nullable=True))
        batch.add_column(sa.Column("deletions", sa.Integer(), nullable=False, server_default="0"))
    with op.batch_alter_table("participants") as batch:
        batch.add_column(sa.Column("duplicate_of", sa.String(32), nullable=True))
    with op.batch_alter_table("rankings") as batch:
        batch.add_column(sa.Column("seconds_shown", sa.Float(), nullable=True))
        batch.add_column(sa.Column("speed", sa.Float(), nullable=True))
    op.create_table(
        "report_cache",
        sa.Column("survey_id", sa.String(64), sa.ForeignKey("surveys.survey_id", ondelete="CASCADE"),
                  primary_key=True),
        sa.Column("revision", sa.String(64), nullable=True),
        sa.Column("computed_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("body_html", sa.Text(), nullable=True),
        sa.Column("zip_data", sa.LargeBinary(), nullable=True),
        sa.Column("pending_revision", sa.String(64), nullable=True),
        sa.Column("pending_since", sa.DateTime(timezone=True), nullable=True),
        sa.Column("error", sa.Text(), nullable=True),
    )


def downgrade() -> None:
    op.drop_table("report_cache")
    with op.batch_alter_table("rankings") as batch:
        batch.drop_column("speed")
        batch.drop_column("seconds_shown")
    with op.batch_alter_table("participants") as batch:
        batch.drop_column("duplicate_of")
    with op.batch_alter_table("surveys") as batch:
        for name in ("deletions", "closes_at", "max_participants", "state"):
            batch.drop_column(name)
