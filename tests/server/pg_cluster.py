"""A throwaway PostgreSQL cluster from the Debian server package, for tests and load benchmarks.

PostgreSQL refuses to run as root, so as root the cluster belongs to the ``postgres`` system user (created by the
Debian package) and its programs run through ``runuser``. It listens on a unix socket in its own folder only.
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path


class PostgresUnavailable(RuntimeError):
    pass


def find_bin() -> Path:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if not found:
        raise PostgresUnavailable(
            "PostgreSQL server binaries not found under /usr/lib/postgresql/*/bin; install them with "
            "`apt-get install postgresql` (`make system-deps`). The server tests run against PostgreSQL too "
            "and are not skipped.")
    return Path(found[-1]).parent


class Cluster:
    """``with Cluster() as pg: pg.url`` -> a SQLAlchemy URL of database ``jitterlab`` on a fresh server."""

    def __init__(self, dbname: str = "jitterlab", fsync: bool = False) -> None:
        self.bin = find_bin()
        self.dbname, self.fsync = dbname, fsync
        self.base = Path(tempfile.mkdtemp(prefix="jitterlab-pg-"))
        self.data = self.base / "data"
        self.prefix: list[str] = []
        if os.geteuid() == 0:
            try:
                pw = pwd.getpwnam("postgres")
            except KeyError:
                raise PostgresUnavailable("running as root needs the 'postgres' system user "
                                          "(created by Debian's postgresql package)") from None
            os.chown(self.base, pw.pw_uid, pw.pw_gid)
            self.prefix = ["runuser", "-u", "postgres", "--"]
        with socket.socket() as s:  # a port number only names the socket file; nothing listens on TCP
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.url = f"postgresql+psycopg://postgres@/{dbname}?host={self.base}&port={self.port}"

    def _run(self, *cmd: str) -> None:
        result = subprocess.run([*self.prefix, *cmd], capture_output=True, text=True, timeout=120)
        if result.returncode != 0:
            log = self.base / "server.log"
            tail = log.read_text()[-2000:] if log.exists() else ""
            raise PostgresUnavailable(f"{' '.join(cmd)} failed ({result.returncode}): "
                                      f"{result.stderr.strip()}\n{tail}")

    def start(self) -> Cluster:
        self._run(str(self.bin / "initdb"), "-D", str(self.data), "-U", "postgres", "--auth=trust",
                  "-E", "UTF8", "--no-locale", "--no-sync")
        # fsync off by default: a test cluster is thrown away, so durability costs time for nothing; the load
        # benchmark turns it on to measure what a production server pays.
        fsync = "on" if self.fsync else "off"
        opts = f"-k {self.base} -p {self.port} -c listen_addresses='' -c fsync={fsync} -c max_connections=200"
        self._run(str(self.bin / "pg_ctl"), "-D", str(self.data), "-l", str(self.base / "server.log"), "-w",
                  "-t", "60", "-o", opts, "start")
        self._run(str(self.bin / "createdb"), "-h", str(self.base), "-p", str(self.port), "-U", "postgres",
                  self.dbname)
        return self

    def stop(self) -> None:
        if (self.data / "postmaster.pid").exists():
            subprocess.run([*self.prefix, str(self.bin / "pg_ctl"), "-D", str(self.data), "-m", "fast", "-w",
                            "stop"], capture_output=True, timeout=60)
        shutil.rmtree(self.base, ignore_errors=True)

    def __enter__(self) -> Cluster:
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc: object) -> None:
        self.stop()
