"""Load benchmark: many simulated participants complete a survey at once through the real HTTP API.

The server is the production command (gunicorn, several worker processes) on SQLite and on a throwaway
PostgreSQL cluster. Each participant does what the web app does: reads the survey, starts, reads its state,
fetches every stimulus of a set, stores a ranking per set, completes. Clients retry connection errors and
502/503/504 with backoff (as the web app's retry queue does). Afterwards the database is queried: every ranking
acknowledged with a 2xx must be stored (lost = 0) and no (participant, set) may be stored twice (duplicates = 0).

Run:  .venv/bin/python bench/load_test.py                       (200 participants, SQLite then PostgreSQL)
      .venv/bin/python bench/load_test.py --participants 50 --db sqlite --workers 2
      .venv/bin/python bench/load_test.py --kill-at 0.3             (a crash and restart in the middle)
The server side is in bench/load_harness.py; both are reused by the fault tests in tests/reliability/.
"""

from __future__ import annotations

import argparse
import collections
import json
import random
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import requests

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench.load_harness import Server, count_sets, database, find_bundle, publish

__all__ = ["Server", "Stats", "publish", "run_load", "run_load_with_crash", "verify"]

RETRY_STATUS = (502, 503, 504)


@dataclass
class Stats:
    """What the clients saw, shared by the participant threads."""

    latencies: dict[str, list[float]] = field(default_factory=lambda: collections.defaultdict(list))
    acked: list[tuple[str, str, str]] = field(default_factory=list)  # (participant, set, ranking JSON)
    completed: list[str] = field(default_factory=list)
    retries: collections.Counter = field(default_factory=collections.Counter)
    gave_up: list[str] = field(default_factory=list)
    unexpected: list[str] = field(default_factory=list)  # a 4xx/5xx that retrying cannot fix
    lock: threading.Lock = field(default_factory=threading.Lock)

    def n_requests(self) -> int:
        return sum(len(v) for v in self.latencies.values())


class GaveUp(Exception):
    pass


class Participant:
    """One simulated participant: a requests session, a seeded rng and a deadline."""

    def __init__(self, base: str, survey_id: str, seed: int, stats: Stats, deadline: float, stimuli: bool,
                 think: tuple[float, float] | None = None, start_delay: float = 0.0) -> None:
        """``think``: seconds (low, high) spent on each set before its ranking (paced mode); ``start_delay``: seconds
        before the first request (participants arrive over a ramp)."""
        self.base, self.survey_id, self.stats, self.deadline = base, survey_id, stats, deadline
        self.think, self.start_delay = think, start_delay
        self.rng = random.Random(seed)
        self.http = requests.Session()
        # each participant from its own address (the server trusts one proxy hop): rate limits are per address
        self.http.headers["X-Forwarded-For"] = f"10.{seed >> 16 & 255}.{seed >> 8 & 255}.{seed & 255}"
        self.fetch_stimuli = stimuli

    def call(self, method: str, endpoint: str, path: str, expect: int | tuple[int, ...] = 200,
             **kw: object) -> requests.Response:
        """One API call, retried on connection errors and 502/503/504 until the deadline."""
        attempt = 0
        while True:
            start = time.perf_counter()
            try:
                resp = self.http.request(method, self.base + path, timeout=30, **kw)
            except requests.RequestException as exc:
                reason = type(exc).__name__
            else:
                with self.stats.lock:
                    self.stats.latencies[endpoint].append(time.perf_counter() - start)
                if resp.status_code in ((expect,) if isinstance(expect, int) else expect):
                    return resp
                if resp.status_code not in RETRY_STATUS:
                    with self.stats.lock:
                        self.stats.unexpected.append(f"{method} {path}: {resp.status_code} {resp.text[:200]}")
                    raise GaveUp(f"{endpoint}: {resp.status_code}")
                reason = str(resp.status_code)
            with self.stats.lock:
                self.stats.retries[f"{endpoint} {reason}"] += 1
            if time.monotonic() > self.deadline:
                raise GaveUp(f"{endpoint}: deadline passed ({reason})")
            attempt += 1
            time.sleep(min(1.0, 0.05 * 2**attempt) * (0.5 + self.rng.random()))

    def run(self) -> None:
        time.sleep(self.start_delay)
        self.call("GET", "GET survey", f"/api/v1/surveys/{self.survey_id}")
        start = self.call(
            "POST",
            "POST participants",
            f"/api/v1/surveys/{self.survey_id}/participants",
            expect=(200, 201),  # 200: a retry after a lost 201 resumes the participant it made
            json={"prolific_pid": f"load-{self.rng.getrandbits(32):08x}"},
        ).json()
        pid, auth = start["participant_id"], {"Authorization": f"Bearer {start['token']}"}
        self.call("GET", "GET participant", f"/api/v1/participants/{pid}", headers=auth)
        for section in start["assignment"]["sections"]:
            for s in section["sets"]:
                if self.fetch_stimuli:
                    for stim in s["stimuli"]:
                        self.call("GET", "GET stimulus", stim["url"])
                if self.think:
                    time.sleep(self.rng.uniform(*self.think))
                ranking = [st["label"] for st in s["stimuli"]]
                self.rng.shuffle(ranking)
                body = {"ranking": ranking, "seconds_on_set": round(self.rng.uniform(5, 60), 1), "loops_watched": 2}
                self.call(
                    "PUT", "PUT ranking", f"/api/v1/participants/{pid}/rankings/{s['set_id']}", json=body, headers=auth
                )
                with self.stats.lock:
                    self.stats.acked.append((pid, s["set_id"], json.dumps(ranking, separators=(",", ":"))))
        self.call("POST", "POST complete", f"/api/v1/participants/{pid}/complete", headers=auth)
        with self.stats.lock:
            self.stats.completed.append(pid)

    def run_safely(self) -> None:
        try:
            self.run()
        except GaveUp as exc:
            with self.stats.lock:
                self.stats.gave_up.append(str(exc))
        finally:
            self.http.close()


def run_load(
    base: str,
    survey_id: str,
    participants: int,
    seed: int = 0,
    timeout: float = 600.0,
    stimuli: bool = True,
    stats: Stats | None = None,
    think: tuple[float, float] | None = None,
    ramp: float = 0.0,
) -> tuple[Stats, float]:
    """All participants at once (one thread each; paced: arriving evenly over ``ramp`` s and thinking ``think`` s
    per set); returns the client-side stats and the wall time in s."""
    stats = stats or Stats()
    deadline = time.monotonic() + timeout
    clients = [Participant(base, survey_id, seed * 100_003 + i, stats, deadline, stimuli, think,
                           ramp * i / max(1, participants)) for i in range(participants)]
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=participants) as pool:
        list(pool.map(lambda c: c.run_safely(), clients))
    return stats, time.perf_counter() - start


def run_load_with_crash(
    server: Server,
    survey_id: str,
    participants: int,
    n_sets: int,
    kill_at: float,
    seed: int = 0,
    timeout: float = 600.0,
    stimuli: bool = True,
) -> tuple[Stats, float, int]:
    """:func:`run_load`, with the server SIGKILLed (master and workers) once a fraction ``kill_at`` of all
    rankings is acknowledged, and started again. Returns the stats, the wall time and the rankings acknowledged
    before the kill."""
    stats = Stats()
    out: dict[str, tuple[Stats, float]] = {}
    load = threading.Thread(
        target=lambda: out.update(
            result=run_load(
                server.base, survey_id, participants, seed=seed, timeout=timeout, stimuli=stimuli, stats=stats
            )
        ),
        daemon=True,
    )
    load.start()
    target, end = int(kill_at * participants * n_sets), time.monotonic() + timeout
    while len(stats.acked) < target and load.is_alive() and time.monotonic() < end:
        time.sleep(0.01)
    before = len(stats.acked)
    server.kill()
    server.start()
    load.join(timeout + 60)
    if load.is_alive():
        raise RuntimeError("clients did not finish after the restart")
    return (*out["result"], before)


def verify(database_url: str, survey_id: str, stats: Stats) -> dict[str, int]:
    """Compare what clients were acknowledged with what the database holds."""
    from sqlalchemy import create_engine, text

    engine = create_engine(database_url)
    try:
        with engine.connect() as conn:
            rows = conn.execute(
                text(
                    "SELECT p.participant_id, r.set_id, r.ranking_json FROM rankings r "
                    "JOIN participants p ON p.id = r.participant_pk WHERE p.survey_id = :s"
                ),
                {"s": survey_id},
            ).all()
            completed = conn.execute(
                text("SELECT count(*) FROM participants WHERE survey_id = :s AND completed_at IS NOT NULL"),
                {"s": survey_id},
            ).scalar_one()
            started = conn.execute(
                text("SELECT count(*) FROM participants WHERE survey_id = :s"), {"s": survey_id}
            ).scalar_one()
    finally:
        engine.dispose()
    stored = collections.Counter((pid, set_id) for pid, set_id, _ in rows)
    value = {(pid, set_id): ranking for pid, set_id, ranking in rows}
    lost = sum(1 for pid, set_id, ranking in stats.acked if value.get((pid, set_id)) != ranking)
    return {
        "participants_started": started,
        "sessions_completed": completed,
        "rankings_stored": len(rows),
        "rankings_acknowledged": len(stats.acked),
        "duplicates": sum(n - 1 for n in stored.values() if n > 1),
        "lost": lost,
    }


def report(label: str, stats: Stats, wall: float, db: dict[str, int]) -> str:
    lines = [
        f"== {label}",
        f"wall time {wall:.1f} s, {stats.n_requests()} responses, {stats.n_requests() / wall:.1f} requests/s",
    ]
    lines += [f"{k.replace('_', ' ')}: {v}" for k, v in db.items()]
    lines.append(
        f"clients completed: {len(stats.completed)}, gave up: {len(stats.gave_up)}, "
        f"unexpected statuses: {len(stats.unexpected)}, retries: {sum(stats.retries.values())}"
    )
    lines.append(f"{'endpoint':<20}{'n':>7}{'p50 ms':>10}{'p95 ms':>10}{'p99 ms':>10}")
    for endpoint, values in sorted(stats.latencies.items()):
        p50, p95, p99 = np.percentile(np.array(values) * 1000, [50, 95, 99])
        lines.append(f"{endpoint:<20}{len(values):>7}{p50:>10.1f}{p95:>10.1f}{p99:>10.1f}")
    lines += [f"  retry: {k} x{n}" for k, n in sorted(stats.retries.items())]
    lines += [f"  unexpected: {u}" for u in stats.unexpected[:5]] + [f"  gave up: {g}" for g in stats.gave_up[:5]]
    return "\n".join(lines)


def bench(kind: str, args: argparse.Namespace) -> bool:
    with tempfile.TemporaryDirectory(prefix=f"jl-load-{kind}-") as tmp, database(kind, Path(tmp)) as url:
        workdir = Path(tmp)
        bundle = find_bundle(workdir, args.bundle)
        survey_id = publish(bundle, url, workdir)
        label = f"{kind}: {args.participants} participants, gunicorn --workers {args.workers}, bundle {bundle}"
        with Server(url, workdir / "server", workers=args.workers) as server:
            if args.kill_at is None:
                stats, wall = run_load(
                    server.base, survey_id, args.participants, seed=args.seed, stimuli=not args.no_stimuli
                )
            else:
                stats, wall, before = run_load_with_crash(
                    server,
                    survey_id,
                    args.participants,
                    count_sets(bundle),
                    args.kill_at,
                    seed=args.seed,
                    stimuli=not args.no_stimuli,
                )
                label += f"; SIGKILL + restart after {before} acknowledged rankings"
        db = verify(url, survey_id, stats)
        print(report(label, stats, wall, db), flush=True)
        ok = db["lost"] == 0 and db["duplicates"] == 0 and db["sessions_completed"] == args.participants
        print("result:", "OK" if ok else "FAILED", flush=True)
        return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--participants", type=int, default=200)
    parser.add_argument("--workers", type=int, default=4, help="gunicorn worker processes (default 4)")
    parser.add_argument("--db", default="sqlite,postgres", help="comma-separated: sqlite, postgres")
    parser.add_argument("--bundle", type=Path, default=None, help="bundle dir (default build/demo, else synthetic)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the participants' rankings and backoff")
    parser.add_argument("--no-stimuli", action="store_true", help="skip fetching the .glb files")
    parser.add_argument(
        "--kill-at",
        type=float,
        default=None,
        metavar="FRACTION",
        help="SIGKILL the server once this fraction of the rankings is acknowledged, then restart it",
    )
    parser.add_argument("--paced", action="store_true",
                        help="paced mode (bench/load_paced.py): think time, PUT p99 with and without stimulus "
                             "downloads, CPU per PUT against a bare route; PostgreSQL with fsync=on")
    parser.add_argument("--think", type=float, nargs=2, default=(2.0, 6.0), metavar=("LOW", "HIGH"),
                        help="paced mode: seconds spent on each set (uniform, default 2 6)")
    parser.add_argument("--ramp", type=float, default=20.0, help="paced mode: participants arrive over this many s")
    parser.add_argument("--cpu-puts", type=int, default=300, help="paced mode: PUTs for the CPU measurement")
    parser.add_argument("--stimuli-files", action="store_true",
                        help="paced mode: serve stimuli from exported immutable files (JITTERLAB_STIMULI_DIR)")
    parser.add_argument("--recipe", choices=("gunicorn", "nginx"), default="gunicorn",
                        help="paced mode: clients talk to gunicorn itself, or to the production recipe's nginx "
                             "(server/deploy/nginx.conf), which sends the stimulus files and proxies the API")
    args = parser.parse_args(argv)
    kinds = [k.strip() for k in args.db.split(",") if k.strip()]
    unknown = sorted(set(kinds) - {"sqlite", "postgres"})
    if unknown or not kinds:
        parser.error(f"--db: unknown database kind {unknown}; use sqlite, postgres")
    if args.participants < 1 or args.workers < 1:
        parser.error("--participants and --workers must be at least 1")
    if args.kill_at is not None and not 0 < args.kill_at < 1:
        parser.error(f"--kill-at must be a fraction between 0 and 1, got {args.kill_at}")
    if args.paced:
        from bench.load_paced import paced

        return 0 if all([paced(kind, args) for kind in kinds]) else 1
    return 0 if all([bench(kind, args) for kind in kinds]) else 1


if __name__ == "__main__":
    sys.exit(main())
