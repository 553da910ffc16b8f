"""Quality signals and idempotent starts: stimulus fetch times, the Latin-square row, the client key, restarts.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-15
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0005"
down_revision = "0004"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("participants") as batch:
        batch.add_column(sa.Column("latin_row", sa.Integer(), nullable=True))
        batch.add_column(sa.Column("client_key", sa.String(64), nullable=True))
        batch.add_column(sa.Column("starts", sa.Integer(), nullable=False, server_default="1"))
        batch.create_unique_constraint("uq_participants_client_key", ["survey_id", "client_key"])
    op.create_table(
        "stimulus_fetches",
        sa.Column("participant_pk", sa.Integer(), sa.ForeignKey("participants.id", ondelete="CASCADE"),
                  primary_key=True),
        sa.Column("set_id", sa.String(128), primary_key=True),
        sa.Column("first_at", sa.DateTime(timezone=True), nullable=False),
    )


def downgrade() -> None:
    op.drop_table("stimulus_fetches")
    with op.batch_alter_table("participants") as batch:
        batch.drop_constraint("uq_participants_client_key", type_="unique")
        for name in ("starts", "client_key", "latin_row"):
            batch.drop_column(name)
