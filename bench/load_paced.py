"""The paced load benchmark: participants arrive over a ramp, spend a think time on each set, and (in the second
run) download each set's stimuli as the web app does; prints PUT p99 without and with stimulus traffic, and the
server's CPU time per PUT against a bare Flask route on the same gunicorn recipe.

Run:  .venv/bin/python bench/load_test.py --paced                      (200 participants, SQLite then PostgreSQL)
      .venv/bin/python bench/load_test.py --paced --participants 50 --db sqlite --think 1 3
      .venv/bin/python bench/load_test.py --paced --recipe nginx     (the production recipe: nginx in front)
PostgreSQL runs with ``fsync=on`` here (a production server's setting).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import requests

from bench.load_harness import Nginx, Server, database, find_bundle, publish


def cpu_per_put(server: Server, url: str, headers: dict[str, str], bodies: list[dict], n: int,
                proxy: Nginx | None = None) -> tuple[float, float]:
    """CPU seconds per PUT of the server (gunicorn's process group) and of the proxy in front (0 without one), over
    ``n`` sequential PUTs from one client (after a warm-up)."""
    http = requests.Session()
    http.headers.update(headers)
    for i in range(20):
        http.put(url, json=bodies[i % len(bodies)], timeout=30).raise_for_status()
    before = server.cpu_seconds(), proxy.cpu_seconds() if proxy else 0.0
    for i in range(n):
        http.put(url, json=bodies[i % len(bodies)], timeout=30).raise_for_status()
    return (server.cpu_seconds() - before[0]) / n, ((proxy.cpu_seconds() - before[1]) / n if proxy else 0.0)


@contextlib.contextmanager
def front(recipe: str, server: Server, workdir: Path, stimuli: Path) -> Iterator[tuple[str, Nginx | None]]:
    """The base URL clients use: gunicorn itself, or the recipe's nginx (server/deploy/nginx.conf) in front."""
    if recipe != "nginx":
        yield server.base, None
        return
    (workdir / "dist" / "assets").mkdir(parents=True, exist_ok=True)
    with Nginx(workdir, f"127.0.0.1:{server.port}", workdir / "dist", stimuli) as nginx:
        yield nginx.base, nginx


def _p99_ms(values: list[float]) -> float:
    return float(np.percentile(np.array(values) * 1000, 99)) if values else float("nan")


def paced(kind: str, args: argparse.Namespace) -> bool:
    from bench.load_test import report, run_load, verify

    with tempfile.TemporaryDirectory(prefix=f"jl-paced-{kind}-") as tmp, \
            database(kind, Path(tmp), fsync=True) as url:
        workdir = Path(tmp)
        bundle = find_bundle(workdir, args.bundle)
        # --stimuli-files: the recipe's immutable files (sent with sendfile), else the database's blobs; --recipe
        # nginx: the files sent by nginx after the API's X-Accel-Redirect
        stimuli = workdir / "stimuli"
        env = {"JITTERLAB_STIMULI_DIR": str(stimuli)} if args.stimuli_files or args.recipe == "nginx" else {}
        if args.recipe == "nginx":
            # The simulated participants name their own address in X-Forwarded-For and nginx adds its hop.
            env |= {"JITTERLAB_STIMULI_ACCEL": "/_stimuli/", "JITTERLAB_PROXY_HOPS": "2"}
        survey_id = publish(bundle, url, workdir, env=env)
        ok = True
        with Server(url, workdir / "server", workers=args.workers, env=env) as server, \
                front(args.recipe, server, workdir / "nginx", stimuli) as (base, nginx):
            start = requests.post(f"{base}/api/v1/surveys/{survey_id}/participants", json={},
                                  headers={"X-Forwarded-For": "10.255.0.1"}, timeout=30).json()
            set_id = start["assignment"]["sections"][0]["sets"][0]["set_id"]
            labels = [s["label"] for s in start["assignment"]["sections"][0]["sets"][0]["stimuli"]]
            bodies = [{"ranking": labels, "seconds_on_set": 10.0, "loops_watched": 2,
                       "playback": {"fps": 60.0, "hidden": False, "frames": 600}},
                      {"ranking": labels[::-1], "seconds_on_set": 11.0, "loops_watched": 2}]
            put_cpu, put_proxy = cpu_per_put(
                server, f"{base}/api/v1/participants/{start['participant_id']}/rankings/{set_id}",
                {"Authorization": f"Bearer {start['token']}"}, bodies, args.cpu_puts, nginx)
            results = {}
            served = {"nginx": " (files sent by nginx)"}.get(args.recipe, " (files)" if args.stimuli_files else
                                                                       " (database blobs)")
            for stimuli in (False, True):
                stats, wall = run_load(base, survey_id, args.participants, seed=args.seed + int(stimuli),
                                       stimuli=stimuli, think=tuple(args.think), ramp=args.ramp)
                db = verify(url, survey_id, stats)
                label = (f"{kind} paced, recipe {args.recipe}: {args.participants} participants, think "
                         f"{args.think[0]:g}-{args.think[1]:g} s per set, {'with' if stimuli else 'without'} "
                         f"stimulus downloads{served if stimuli else ''}")
                print(report(label, stats, wall, db), flush=True)
                results[stimuli] = _p99_ms(stats.latencies["PUT ranking"])
                ok &= not stats.unexpected and not stats.gave_up and db["lost"] == 0 and db["duplicates"] == 0
        with Server(url, workdir / "bare", workers=args.workers, app="bench.bare_app:create_app()") as bare, \
                front(args.recipe, bare, workdir / "nginx-bare", stimuli) as (bare_base, bare_nginx):
            bare_cpu, bare_proxy = cpu_per_put(bare, f"{bare_base}/bare", {}, bodies, args.cpu_puts, bare_nginx)
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        proxy = (f"; nginx CPU per PUT {put_proxy * 1000:.2f} ms (bare route {bare_proxy * 1000:.2f} ms)"
                 if nginx else "")
        print(f"{kind}, recipe {args.recipe}: PUT p99 {results[False]:.1f} ms without stimulus traffic, "
              f"{results[True]:.1f} ms with it (target <= 100 ms); server CPU per PUT {put_cpu * 1000:.2f} ms, bare "
              f"Flask route {bare_cpu * 1000:.2f} ms ({put_cpu / bare_cpu:.1f}x, target <= 2x){proxy}; "
              f"load average {load}", flush=True)
        return ok
