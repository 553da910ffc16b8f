"""The load benchmark in small, and a server crash (SIGKILL of gunicorn and its workers) in the middle of it.

Both run against the production server command on SQLite and on PostgreSQL, and check the database afterwards:
every ranking acknowledged with a 2xx is stored with the acknowledged value, nothing is stored twice.
"""

from __future__ import annotations

from bench.load_test import run_load, run_load_with_crash, verify

N = 20
SETS = 8  # the synthetic survey: 2 sections x 2 priorities x 2 sets


def test_twenty_participants_at_once_lose_nothing(served):
    survey_id = served.new_survey("load")
    stats, _ = run_load(served.server.base, survey_id, N, seed=1, timeout=120, stimuli=False)
    db = verify(served.database_url, survey_id, stats)
    assert stats.unexpected == [] and stats.gave_up == [] and not stats.retries
    assert db == {
        "participants_started": N,
        "sessions_completed": N,
        "rankings_stored": N * SETS,
        "rankings_acknowledged": N * SETS,
        "duplicates": 0,
        "lost": 0,
    }
    assert "GET stimulus" not in stats.latencies  # fetched by the kill test and the benchmark


def test_sigkill_mid_load_loses_no_acknowledged_ranking(served):
    survey_id = served.new_survey("kill")
    stats, _, before = run_load_with_crash(served.server, survey_id, N, SETS, kill_at=1 / 3, seed=2, timeout=120)
    assert 0 < before < N * SETS, "the kill must land in the middle of the load"
    db = verify(served.database_url, survey_id, stats)
    failed_while_down = sum(n for reason, n in stats.retries.items() if "Error" in reason)
    assert failed_while_down > 0, "no client noticed the crash, so the test proved nothing"
    assert stats.unexpected == [] and stats.gave_up == []
    assert len(stats.completed) == N and db["sessions_completed"] == N
    assert db["lost"] == 0 and db["duplicates"] == 0
    # A start whose 201 was lost in the crash leaves an unfinished participant; its client started again.
    assert db["rankings_stored"] == db["rankings_acknowledged"] == N * SETS
