"""The playback record of each ranking (fps, hidden tab, frames) and the screen-outs table.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-15
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("rankings") as batch:
        batch.add_column(sa.Column("playback_fps", sa.Float(), nullable=True))
        batch.add_column(sa.Column("playback_hidden", sa.Boolean(), nullable=True))
        batch.add_column(sa.Column("playback_frames", sa.Integer(), nullable=True))
    op.create_table(
        "screenouts",
        sa.Column("id", sa.Integer(), primary_key=True, autoincrement=True),
        sa.Column("survey_id", sa.String(64), sa.ForeignKey("surveys.survey_id", ondelete="CASCADE"),
                  nullable=False, index=True),
        sa.Column("reason", sa.String(32), nullable=False),
        sa.Column("fps", sa.Float(), nullable=True),
        sa.Column("screen_width", sa.Integer(), nullable=True),
        sa.Column("screen_height", sa.Integer(), nullable=True),
        sa.Column("prolific_pid", sa.String(200), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
    )


def downgrade() -> None:
    op.drop_table("screenouts")
    with op.batch_alter_table("rankings") as batch:
        for name in ("playback_frames", "playback_hidden", "playback_fps"):
            batch.drop_column(name)
