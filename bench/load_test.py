"""Load benchmark: many simulated participants complete a survey at once through the real HTTP API.

The server is the production command (gunicorn, several worker processes) on SQLite and on a throwaway
PostgreSQL cluster. Each participant does what the web app does: reads the survey, starts, reads its state,
fetches every stimulus of a set, stores a ranking per set, completes. Clients retry connection errors and
502/503/504 with backoff (as the web app's retry queue does). Afterwards the database is queried: every ranking
acknowledged with a 2xx must be stored (lost = 0) and no (participant, set) may be stored twice (duplicates = 0).

Run:  .venv/bin/python bench/load_test.py                       (200 participants, SQLite then PostgreSQL)
      .venv/bin/python bench/load_test.py --participants 50 --db sqlite --workers 2
The pieces (Server, publish, run_load, verify) are reused by the fault tests in tests/reliability/.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import requests

REPO = Path(__file__).resolve().parents[1]
RETRY_STATUS = (502, 503, 504)


def free_port() -> int:
    """A free TCP port from the kernel's ephemeral range (never 5000)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(database_url: str) -> dict[str, str]:
    return {
        **os.environ,
        "DATABASE_URL": database_url,
        "JITTERLAB_SECRET_KEY": "load-test-secret",
        "PYTHONPATH": str(REPO),
    }


class Server:
    """The production server command in its own process group, so that a crash can be simulated by SIGKILL."""

    def __init__(self, database_url: str, workdir: Path, workers: int = 4, port: int | None = None) -> None:
        self.database_url, self.workdir, self.workers = database_url, Path(workdir), workers
        self.port = port or free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.log = self.workdir / "gunicorn.log"
        self.proc: subprocess.Popen | None = None

    def start(self, timeout: float = 60.0) -> Server:
        self.workdir.mkdir(parents=True, exist_ok=True)
        cmd = [
            sys.executable,
            "-m",
            "gunicorn",
            "--workers",
            str(self.workers),
            "--bind",
            f"127.0.0.1:{self.port}",
            "--timeout",
            "60",
            "--graceful-timeout",
            "5",
            "server:create_app()",
        ]
        with self.log.open("ab") as log:
            self.proc = subprocess.Popen(
                cmd,
                cwd=self.workdir,
                env=_env(self.database_url),
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"gunicorn exited with {self.proc.returncode}:\n{self.log_tail()}")
            with contextlib.suppress(requests.RequestException):
                if requests.get(self.base + "/api/v1/openapi.json", timeout=2).status_code == 200:
                    return self
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"gunicorn did not answer within {timeout} s:\n{self.log_tail()}")

    def log_tail(self, chars: int = 3000) -> str:
        return self.log.read_text(errors="replace")[-chars:] if self.log.exists() else ""

    def _signal_group(self, sig: int) -> None:
        if self.proc is not None and self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, sig)

    def kill(self) -> None:
        """SIGKILL the master and every worker at once: a crash, no shutdown code runs."""
        self._signal_group(signal.SIGKILL)
        if self.proc is not None:
            self.proc.wait(timeout=30)
        # Workers are in the same group; wait (a while: a zombie never goes) until none holds the port.
        end = time.monotonic() + 10
        with contextlib.suppress(ProcessLookupError, PermissionError):
            while self.proc is not None and time.monotonic() < end:
                os.killpg(self.proc.pid, 0)
                time.sleep(0.05)

    def stop(self) -> None:
        self._signal_group(signal.SIGTERM)
        if self.proc is not None:
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.kill()
        self._signal_group(signal.SIGKILL)  # stray workers, if any

    def __enter__(self) -> Server:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def publish(bundle: Path, database_url: str, workdir: Path) -> str:
    """``jitterlab publish BUNDLE`` into ``database_url``; returns the survey id."""
    cmd = [sys.executable, "-m", "jitterlab.cli", "publish", str(bundle)]
    result = subprocess.run(cmd, cwd=workdir, env=_env(database_url), capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        raise RuntimeError(f"publish failed ({result.returncode}): {result.stderr.strip()}")
    return json.loads((bundle / "manifest.json").read_text())["survey_id"]


def find_bundle(workdir: Path, bundle: Path | None = None) -> Path:
    """The given bundle, else the demo bundle build/demo when it was built, else a synthetic one in workdir."""
    if bundle is not None:
        return Path(bundle)
    demo = REPO / "build" / "demo"
    if (demo / "manifest.json").is_file():
        return demo
    from server import synthetic

    manifest, key, blobs = synthetic.make_bundle(survey_id="load", sets_per_panel=2)
    return synthetic.write_bundle(Path(workdir) / "bundle", manifest, key, blobs)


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

    def __init__(self, base: str, survey_id: str, seed: int, stats: Stats, deadline: float, stimuli: bool) -> None:
        self.base, self.survey_id, self.stats, self.deadline = base, survey_id, stats, deadline
        self.rng = random.Random(seed)
        self.http = requests.Session()
        self.fetch_stimuli = stimuli

    def call(self, method: str, endpoint: str, path: str, expect: int = 200, **kw: object) -> requests.Response:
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
                if resp.status_code == expect:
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
        self.call("GET", "GET survey", f"/api/v1/surveys/{self.survey_id}")
        start = self.call(
            "POST",
            "POST participants",
            f"/api/v1/surveys/{self.survey_id}/participants",
            expect=201,
            json={"prolific_pid": f"load-{self.rng.getrandbits(32):08x}"},
        ).json()
        pid, auth = start["participant_id"], {"Authorization": f"Bearer {start['token']}"}
        self.call("GET", "GET participant", f"/api/v1/participants/{pid}", headers=auth)
        for section in start["assignment"]["sections"]:
            for s in section["sets"]:
                if self.fetch_stimuli:
                    for stim in s["stimuli"]:
                        self.call("GET", "GET stimulus", stim["url"])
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
) -> tuple[Stats, float]:
    """All participants at once (one thread each); returns the client-side stats and the wall time in s."""
    stats = stats or Stats()
    deadline = time.monotonic() + timeout
    clients = [Participant(base, survey_id, seed * 100_003 + i, stats, deadline, stimuli) for i in range(participants)]
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=participants) as pool:
        list(pool.map(lambda c: c.run_safely(), clients))
    return stats, time.perf_counter() - start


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


@contextlib.contextmanager
def database(kind: str, workdir: Path) -> Iterator[str]:
    """A fresh database URL: a SQLite file in workdir, or a new PostgreSQL cluster (tests/server/pg_cluster.py)."""
    if kind == "sqlite":
        yield f"sqlite:///{workdir / 'load.sqlite3'}"
        return
    sys.path.insert(0, str(REPO / "tests" / "server"))
    from pg_cluster import Cluster

    with Cluster() as cluster:
        yield cluster.url


def bench(kind: str, args: argparse.Namespace) -> bool:
    with tempfile.TemporaryDirectory(prefix=f"jl-load-{kind}-") as tmp, database(kind, Path(tmp)) as url:
        workdir = Path(tmp)
        bundle = find_bundle(workdir, args.bundle)
        survey_id = publish(bundle, url, workdir)
        with Server(url, workdir / "server", workers=args.workers) as server:
            stats, wall = run_load(
                server.base, survey_id, args.participants, seed=args.seed, stimuli=not args.no_stimuli
            )
        db = verify(url, survey_id, stats)
        label = f"{kind}: {args.participants} participants, gunicorn --workers {args.workers}, bundle {bundle}"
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
    args = parser.parse_args(argv)
    kinds = [k.strip() for k in args.db.split(",") if k.strip()]
    unknown = sorted(set(kinds) - {"sqlite", "postgres"})
    if unknown or not kinds:
        parser.error(f"--db: unknown database kind {unknown}; use sqlite, postgres")
    if args.participants < 1 or args.workers < 1:
        parser.error("--participants and --workers must be at least 1")
    return 0 if all([bench(kind, args) for kind in kinds]) else 1


if __name__ == "__main__":
    sys.exit(main())
