"""CPU time of one ranking PUT inside the app (no HTTP server, no client) against a bare Flask PUT route.

Both are called as WSGI applications with a prebuilt request, many times, in one process, so the figure is the
application's own cost (routing, body model, database statements, response) and varies less with a busy machine
than ``bench/load_test.py --paced``, which measures the gunicorn workers from outside. ``--profile`` prints the
top functions by CPU time (cProfile with a CPU clock).

Run:  .venv/bin/python bench/put_cpu.py                  (SQLite and PostgreSQL, 3000 PUTs each)
      .venv/bin/python bench/put_cpu.py --db postgres --profile
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import json
import os
import pstats
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import cast

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.load_harness import database

WsgiApp = Callable[..., object]


def _environ(path: str, body: bytes, token: str | None) -> dict:
    env = {"REQUEST_METHOD": "PUT", "PATH_INFO": path, "SCRIPT_NAME": "", "QUERY_STRING": "",
           "SERVER_NAME": "x", "SERVER_PORT": "80", "SERVER_PROTOCOL": "HTTP/1.1", "HTTP_HOST": "x",
           "wsgi.url_scheme": "http", "wsgi.input": io.BytesIO(body), "wsgi.errors": sys.stderr,
           "wsgi.multithread": True, "wsgi.multiprocess": True, "wsgi.run_once": False, "wsgi.version": (1, 0),
           "CONTENT_TYPE": "application/json", "CONTENT_LENGTH": str(len(body)),
           "REMOTE_ADDR": "127.0.0.1", "HTTP_X_FORWARDED_FOR": "10.0.0.1"}
    if token:
        env["HTTP_AUTHORIZATION"] = f"Bearer {token}"
    return env


def _caller(app: WsgiApp, path: str, bodies: list[bytes], token: str | None) -> Callable[[int], str]:
    status: list[str] = []

    def call(i: int) -> str:
        out = cast(Iterable[bytes], app(_environ(path, bodies[i % len(bodies)], token),
                                        lambda s, h, exc=None: status.append(s)))
        b"".join(out)
        getattr(out, "close", lambda: None)()
        return status[-1]

    return call


def cpu_ms(call: Callable[[int], str], n: int) -> float:
    start = time.process_time()
    for i in range(n):
        call(i)
    return (time.process_time() - start) / n * 1000


@contextlib.contextmanager
def published_app(kind: str, workdir: Path) -> Iterator[tuple[WsgiApp, str, list[bytes], str]]:
    """The jitterlab app on a fresh database with a synthetic survey and one participant: (app, PUT path, bodies,
    token)."""
    from server import create_app, synthetic
    from server.bundle import publish, read_bundle
    from server.db import get_session

    os.environ["JITTERLAB_PROXY_HOPS"] = "1"
    with database(kind, workdir, fsync=True) as url:
        app = create_app({"DATABASE_URL": url, "SECRET_KEY": "bench", "AUTO_MIGRATE": True})
        manifest, key, blobs = synthetic.make_bundle(survey_id="cpu")
        bundle = synthetic.write_bundle(workdir / "bundle", manifest, key, blobs)
        with app.app_context():
            publish(get_session(), read_bundle(bundle))
            get_session().commit()
        start = app.test_client().post("/api/v1/surveys/cpu/participants", json={},
                                       headers={"X-Forwarded-For": "10.0.0.2"}).get_json()
        the_set = start["assignment"]["sections"][0]["sets"][0]
        labels = [s["label"] for s in the_set["stimuli"]]
        bodies = [json.dumps({"ranking": labels, "seconds_on_set": 10.0, "loops_watched": 2,
                              "playback": {"fps": 60.0, "hidden": False, "frames": 600}}).encode(),
                  json.dumps({"ranking": labels[::-1], "seconds_on_set": 11.0, "loops_watched": 2}).encode()]
        path = f"/api/v1/participants/{start['participant_id']}/rankings/{the_set['set_id']}"
        try:
            yield app.wsgi_app, path, bodies, start["token"]
        finally:
            app.extensions["jitterlab_engine"].dispose()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default="sqlite,postgres", help="comma-separated: sqlite, postgres")
    parser.add_argument("--n", type=int, default=3000, help="PUTs per measurement (default 3000)")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds of PUT and bare (default 3)")
    parser.add_argument("--profile", action="store_true", help="also print the PUT's top functions by CPU time")
    args = parser.parse_args(argv)
    from bench.bare_app import create_app as bare_app

    for kind in [k.strip() for k in args.db.split(",") if k.strip()]:
        with tempfile.TemporaryDirectory(prefix=f"jl-putcpu-{kind}-") as tmp, \
                published_app(kind, Path(tmp)) as (app, path, bodies, token):
            put = _caller(app, path, bodies, token)
            bare = _caller(bare_app().wsgi_app, "/bare", bodies, None)
            if not put(0).startswith("200"):
                raise SystemExit(f"{kind}: the PUT answered {put(0)}")
            cpu_ms(put, 100)
            rounds = [(cpu_ms(put, args.n), cpu_ms(bare, args.n)) for _ in range(args.rounds)]
            best_put, best_bare = min(r[0] for r in rounds), min(r[1] for r in rounds)
            load = " ".join(f"{x:.2f}" for x in os.getloadavg())
            print(f"{kind}: app CPU per ranking PUT {best_put:.3f} ms, bare Flask PUT {best_bare:.3f} ms "
                  f"(best of {args.rounds} x {args.n}; {best_put / best_bare:.1f}x); load average {load}", flush=True)
            if args.profile:
                prof = cProfile.Profile(time.process_time)
                prof.runcall(cpu_ms, put, args.n)
                pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    return 0


if __name__ == "__main__":
    sys.exit(main())
