"""The server side of the load benchmark and the reliability tests: a fresh database (SQLite file or throwaway
PostgreSQL cluster), ``jitterlab publish``, and the production server command (gunicorn) in its own process group,
so that a crash can be simulated with SIGKILL.
"""

from __future__ import annotations

import contextlib
import json
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import requests

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    """A free TCP port from the kernel's ephemeral range (never 5000)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(database_url: str, extra: dict[str, str] | None = None) -> dict[str, str]:
    return {
        **os.environ,
        "DATABASE_URL": database_url,
        "JITTERLAB_SECRET_KEY": "load-test-secret",
        "PYTHONPATH": str(REPO),
        # The simulated participants name their own address in X-Forwarded-For, as a proxy in front would.
        "JITTERLAB_PROXY_HOPS": "1",
        **(extra or {}),
    }


# The documented production recipe (server/README.md): threaded workers, so a slow or half-sent request holds one
# thread, not a whole worker process.
RECIPE = ("--worker-class", "gthread", "--threads", "32")


def group_cpu_seconds(proc: subprocess.Popen | None) -> float:
    """User + system CPU seconds of every live process in ``proc``'s process group (it leads its own group)."""
    if proc is None:
        return 0.0
    total, tick = 0, os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == proc.pid:  # pgrp
            total += int(fields[11]) + int(fields[12])  # utime, stime
    return total / tick


def stop_group(proc: subprocess.Popen | None, sig: int = signal.SIGTERM, timeout: float = 15.0) -> None:
    """Signal ``proc``'s process group and wait for its leader; SIGKILL the group if it does not end in time."""
    if proc is None or proc.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, sig)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)  # stray members, if any


def wait_for_port(port: int, proc: subprocess.Popen, timeout: float, what: str, log: Path) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"{what} exited with {proc.returncode}:\n{log.read_text(errors='replace')[-3000:]}")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=1):
            return
        time.sleep(0.05)
    raise RuntimeError(f"{what} did not listen on port {port} within {timeout} s")


class Server:
    """The production server command in its own process group, so that a crash can be simulated by SIGKILL."""

    def __init__(self, database_url: str, workdir: Path, workers: int = 4, port: int | None = None,
                 env: dict[str, str] | None = None, args: tuple[str, ...] = RECIPE,
                 app: str = "server:create_app()") -> None:
        """``env``: extra environment (settings); ``args``: gunicorn options (default: the recipe's workers);
        ``app``: the WSGI application (a bare one for comparisons)."""
        self.database_url, self.workdir, self.workers = database_url, Path(workdir), workers
        self.env, self.args, self.app = env or {}, tuple(args), app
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
            *self.args,
            self.app,
        ]
        with self.log.open("ab") as log:
            self.proc = subprocess.Popen(
                cmd,
                cwd=self.workdir,
                env=_env(self.database_url, self.env),
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"gunicorn exited with {self.proc.returncode}:\n{self.log_tail()}")
            with contextlib.suppress(requests.RequestException):
                if requests.get(self.base + "/api/v1/openapi.json", timeout=2).status_code in (200, 404):
                    return self
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"gunicorn did not answer within {timeout} s:\n{self.log_tail()}")

    def cpu_seconds(self) -> float:
        """User + system CPU time of the master and every live worker (the process group), in seconds."""
        return group_cpu_seconds(self.proc)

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


NGINX_CONF = REPO / "server" / "deploy" / "nginx.conf"


def nginx_binary() -> str:
    """The nginx executable (Debian package nginx, installed by ``make system-deps``)."""
    found = shutil.which("nginx") or next((p for p in ("/usr/sbin/nginx",) if os.access(p, os.X_OK)), None)
    if found is None:
        raise RuntimeError("nginx is not installed: run `make system-deps` (Debian package nginx)")
    return found


class Nginx:
    """The recipe's nginx (server/deploy/nginx.conf, its @NAMES@ filled in) in a temporary prefix on a free port,
    in front of the API at ``api`` (host:port); no root needed, in its own process group."""

    def __init__(self, prefix: Path, api: str, web_dist: Path, stimuli_dir: Path, port: int | None = None,
                 conf: str = "nginx.conf", names: dict[str, str] | None = None) -> None:
        self.prefix, self.port, self.conf = Path(prefix), port or free_port(), conf
        self.names = {"@LISTEN@": f"127.0.0.1:{self.port}", "@API@": api, "@WEB_DIST@": str(web_dist),
                      "@STIMULI_DIR@": str(stimuli_dir), **(names or {})}
        self.base = f"http://127.0.0.1:{self.port}"
        self.log = self.prefix / "nginx.out"
        self.proc: subprocess.Popen | None = None

    def start(self, timeout: float = 30.0) -> Nginx:
        (self.prefix / "tmp").mkdir(parents=True, exist_ok=True)
        for part in (self.conf, "http.conf", "locations.conf"):  # the main file and the two it includes
            conf = (NGINX_CONF.parent / part).read_text()
            for name, value in self.names.items():
                conf = conf.replace(name, value)
            (self.prefix / part).write_text(conf)
        # Started by root (a container), nginx would run its workers as nobody, who cannot read a private temp dir.
        run_as = f"user {pwd.getpwuid(os.geteuid()).pw_name};" if os.geteuid() == 0 else ""
        cmd = [nginx_binary(), "-p", f"{self.prefix}/", "-c", self.conf, "-e", "error.log",
               "-g", f"daemon off; {run_as}"]
        with self.log.open("ab") as log:
            self.proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            wait_for_port(self.port, self.proc, timeout, "nginx", self.log)
        except RuntimeError:
            self.stop()
            raise RuntimeError(f"{self.log_tail()}") from None
        return self

    def log_tail(self, chars: int = 3000) -> str:
        out = [p.read_text(errors="replace")[-chars:] for p in (self.log, self.prefix / "error.log") if p.exists()]
        return "\n".join(out)

    def cpu_seconds(self) -> float:
        return group_cpu_seconds(self.proc)

    def stop(self) -> None:
        stop_group(self.proc)

    def __enter__(self) -> Nginx:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def cli(database_url: str, workdir: Path, *args: str, env: dict[str, str] | None = None) -> str:
    """``jitterlab ARGS...`` on ``database_url``; its stdout (RuntimeError with stderr when it fails)."""
    cmd = [sys.executable, "-m", "jitterlab.cli", *args]
    result = subprocess.run(cmd, cwd=workdir, env=_env(database_url, env), capture_output=True, text=True,
                            timeout=300)
    if result.returncode != 0:
        raise RuntimeError(f"jitterlab {args[0]} failed ({result.returncode}): {result.stderr.strip()}")
    return result.stdout


def publish(bundle: Path, database_url: str, workdir: Path, env: dict[str, str] | None = None) -> str:
    """``jitterlab publish BUNDLE`` into ``database_url``; returns the survey id."""
    cli(database_url, workdir, "publish", str(bundle), env=env)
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


def count_sets(bundle: Path) -> int:
    manifest = json.loads((Path(bundle) / "manifest.json").read_text())
    return sum(len(section["sets"]) for section in manifest["sections"])


@contextlib.contextmanager
def database(kind: str, workdir: Path, fsync: bool = False) -> Iterator[str]:
    """A fresh database URL: a SQLite file in workdir, or a new PostgreSQL cluster (tests/server/pg_cluster.py;
    ``fsync`` on as a production server has it, off as a throwaway test cluster)."""
    if kind == "sqlite":
        yield f"sqlite:///{workdir / 'load.sqlite3'}"
        return
    sys.path.insert(0, str(REPO / "tests" / "server"))
    from pg_cluster import Cluster  # type: ignore[import-not-found]

    with Cluster(fsync=fsync) as cluster:
        yield cluster.url
