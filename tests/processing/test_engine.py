"""The Dask engine: results in task order with a bounded number of tasks in flight; workers at full speed."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence

import pytest

from processing.evaluation.engine import Engine


class _Watched(Sequence):
    """Tasks that remember the furthest one handed out, to check how far ahead the engine submits."""

    def __init__(self, tasks: list[tuple]) -> None:
        self.tasks, self.furthest = tasks, -1

    def __len__(self) -> int:
        return len(self.tasks)

    def __getitem__(self, k):  # type: ignore[override]
        self.furthest = max(self.furthest, k)
        return self.tasks[k]


@pytest.fixture(scope="module")
def engine():
    with Engine(workers=2) as e:
        e.client.wait_for_workers(2)
        yield e


def test_imap_yields_in_task_order_with_at_most_window_tasks_ahead(engine) -> None:
    # Early tasks sleep longest, so tasks finish roughly in reverse order.
    tasks = _Watched([(k, 0.02 * (12 - k)) for k in range(12)])
    done: list[int] = []
    got = []
    for y, result in enumerate(engine.imap(lambda k, d: (time.sleep(d), k * k)[1], tasks, done.append, window=3)):
        assert tasks.furthest <= y + 3  # the yielded one and at most `window` after it handed out
        got.append(result)
    assert got == [k * k for k in range(12)]
    assert sorted(done) == got  # on_done saw every result, in the order they finished
    with pytest.raises(ValueError, match="window must be a positive int"):
        list(engine.imap(abs, [(1,)], window=0))


def test_in_process_imap_is_lazy_and_map_is_its_list() -> None:
    tasks = _Watched([(k,) for k in range(5)])
    it = Engine().imap(lambda k: -k, tasks)
    assert next(it) == 0 and tasks.furthest == 0
    assert Engine().map(lambda k: -k, tasks) == [0, -1, -2, -3, -4]


def test_local_workers_run_without_dasks_malloc_trim_threshold(engine) -> None:
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536, which makes every large numpy temporary an mmap:
    # the grid ran 1.7x slower in such a worker than in-process.
    assert set(engine.client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_").values()) == {None}
