"""Where tasks run: in this process, on a local Dask cluster of N worker processes, or on an existing cluster.

Every task is a pure function of its arguments (the cases it makes from (clip, seed) and the parameter sets),
and results are put back in task order before anything is summed, so the numbers, and the JSON written from
them, are the same bytes whatever ran the tasks and in whatever order they finished.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["Engine", "Progress"]

# One BLAS thread per worker process: N workers then use N cores, not N times the machine's threads.
_SINGLE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class Progress:
    """A progress bar on stderr for clips done, frames per second and time left (tqdm)."""

    def __init__(self, desc: str, total: int, enabled: bool = True) -> None:
        import sys

        from tqdm import tqdm

        # disable=None: no bar when stderr is not a terminal (logs, CI)
        self.bar = tqdm(total=total, desc=desc, unit=" clips", file=sys.stderr, leave=False, mininterval=0.5,
                        disable=None if enabled else True)
        self.frames = 0
        self.start = time.perf_counter()

    def reset(self, desc: str, total: int) -> None:
        self.bar.set_description_str(desc)
        self.bar.reset(total=total)
        self.frames, self.start = 0, time.perf_counter()

    def update(self, cases: int, frames: int) -> None:
        self.frames += frames
        elapsed = max(time.perf_counter() - self.start, 1e-9)
        self.bar.set_postfix_str(f"{self.frames / elapsed:,.0f} frames/s", refresh=False)
        self.bar.update(cases)

    def close(self) -> None:
        self.bar.close()


class Engine:
    """Runs tasks in-process (no arguments), on ``workers`` local processes, or on the cluster at ``scheduler``.

    Parameters
    ----------
    workers : int, optional
        Start a ``dask.distributed.LocalCluster`` of this many single-threaded worker processes.
    scheduler : str, optional
        Address of a running Dask scheduler, ``tcp://HOST:PORT``.

    Use as a context manager; :meth:`map` then runs tasks.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        if workers is not None and scheduler is not None:
            raise ValueError("give --workers or --scheduler, not both")
        if workers is not None and not (isinstance(workers, int) and workers >= 1):
            raise ValueError(f"workers must be a positive int, got {workers!r}")
        if scheduler is not None and not (isinstance(scheduler, str) and "://" in scheduler):
            raise ValueError(f"scheduler must be an address such as tcp://127.0.0.1:8786, got {scheduler!r}")
        self.workers, self.scheduler = workers, scheduler
        self.client: Any = None
        self._cluster: Any = None

    def describe(self) -> str:
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}"
        return f"local Dask cluster, {self.workers} workers" if self.workers else "in-process"

    def __enter__(self) -> Engine:
        if self.workers is None and self.scheduler is None:
            return self
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            try:
                self.client = Client(self.scheduler, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"cannot reach the Dask scheduler at {self.scheduler}: {exc}") from None
        else:
            os.environ.update({k: os.environ.get(k, v) for k, v in _SINGLE_THREAD.items()})
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                         dashboard_address="127.0.0.1:0", host="127.0.0.1", silence_logs=40)
            self.client = Client(self._cluster)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
        self.client = self._cluster = None

    def map(self, fn: Callable[..., Any], tasks: Sequence[tuple], on_done: Callable[[Any], Any] | None = None,
            ) -> list[Any]:
        """``[fn(*t) for t in tasks]``, in task order; ``on_done(result)`` as each finishes (any order)."""
        if self.client is None:
            out = []
            for t in tasks:
                out.append(fn(*t))
                if on_done is not None:
                    on_done(out[-1])
            return out
        from distributed import as_completed

        futures = [self.client.submit(fn, *t, pure=False) for t in tasks]
        order = {f.key: k for k, f in enumerate(futures)}
        results: list[Any] = [None] * len(futures)
        try:
            for future, result in as_completed(futures, with_results=True):
                results[order[future.key]] = result
                if on_done is not None:
                    on_done(result)
        finally:
            for f in futures:
                f.release()
        return results
