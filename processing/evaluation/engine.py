"""Where tasks run: in this process, on a local Dask cluster of N worker processes, or on an existing cluster.

Every task is a pure function of its arguments (the cases it makes from (clip, seed) and the parameter sets),
and results are put back in task order before anything is summed, so the numbers, and the JSON written from
them, are the same bytes whatever ran the tasks and in whatever order they finished.

Memory: :meth:`Engine.imap` keeps at most ``window`` tasks in flight (submitted and not yet handed to the
caller; default :data:`WINDOW_PER_THREAD` per worker thread) and yields each result in task order as soon as
it and all before it are done, so the caller holds at most ``window`` results, whatever the number of tasks.

Speed: Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which turns off glibc's adaptive
mmap threshold, so every temporary array over 128 kB is mapped and unmapped (page faults on each): measured
125 ms a clip of the bench's 55-point grid in such a worker against 72 ms in-process. The local cluster
unsets it (Dask's documented ``distributed.nanny.pre-spawn-environ`` override). For workers of your own
cluster, start them with ``DASK_DISTRIBUTED__NANNY__PRE_SPAWN_ENVIRON__MALLOC_TRIM_THRESHOLD_=None``
(or ``dask worker --no-nanny``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

__all__ = ["WINDOW_PER_THREAD", "Engine", "Progress"]

WINDOW_PER_THREAD = 4  # tasks in flight per worker thread: enough to keep it busy, few enough to bound memory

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
            import dask

            os.environ.update({k: os.environ.get(k, v) for k, v in _SINGLE_THREAD.items()})
            os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)  # an earlier cluster's nanny left it here
            with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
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
        return list(self.imap(fn, tasks, on_done))

    def imap(self, fn: Callable[..., Any], tasks: Sequence[tuple], on_done: Callable[[Any], Any] | None = None,
             window: int | None = None) -> Iterator[Any]:
        """``fn(*t)`` for each of ``tasks``, yielded in task order, at most ``window`` tasks in flight.

        ``window`` (default :data:`WINDOW_PER_THREAD` times the cluster's threads) bounds the tasks submitted
        and not yet yielded, so a caller that folds the results as they come holds at most ``window`` of
        them. ``on_done(result)`` is called as each finishes (any order), for progress bars.
        """
        if window is not None and not (isinstance(window, int) and window >= 1):
            raise ValueError(f"window must be a positive int, got {window!r}")
        if self.client is None:
            for t in tasks:
                result = fn(*t)
                if on_done is not None:
                    on_done(result)
                yield result
            return
        yield from self._imap_cluster(fn, tasks, on_done, window)

    def _imap_cluster(self, fn: Callable[..., Any], tasks: Sequence[tuple], on_done: Callable[[Any], Any] | None,
                      window: int | None) -> Iterator[Any]:
        from distributed import as_completed

        if window is None:
            threads = sum(self.client.nthreads().values()) or 1
            window = WINDOW_PER_THREAD * threads
        order: dict[str, int] = {}
        ready: dict[int, Any] = {}  # finished, waiting for an earlier task
        pending = as_completed(with_results=True)
        live: dict[str, Any] = {}
        submitted = yielded = 0

        def submit() -> None:
            nonlocal submitted
            while submitted < len(tasks) and submitted - yielded < window:
                future = self.client.submit(fn, *tasks[submitted], pure=False)
                order[future.key], live[future.key] = submitted, future
                pending.add(future)
                submitted += 1

        try:
            submit()
            while yielded < len(tasks):
                future, result = next(pending)
                k = order.pop(future.key)
                live.pop(future.key).release()  # the worker may drop it now
                if on_done is not None:
                    on_done(result)
                ready[k] = result
                while yielded in ready:
                    out = ready.pop(yielded)
                    yielded += 1
                    submit()
                    yield out
        finally:
            for f in live.values():
                f.release()
