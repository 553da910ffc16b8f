"""Datasets as folders, batch smoothing/FK/metrics, and the same bytes in-process and on a real Dask cluster."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import processing
from jitterlab.cli import main
from processing import metrics
from processing.evaluation.cases import make_cases
from processing.evaluation.stream import CaseSet, NoiseSpec, _Cache, score_specs
from processing.motion import forward_kinematics, forward_kinematics_batch
from processing.smoothing import resolve, smooth
from processing.smoothing.batch import smooth_rotations_batch
from processing.splits import dataset_files, dataset_split

CLIPS = ["deepmimic/walk", "deepmimic/run", "deepmimic/jump", "deepmimic/punch", "deepmimic/kick"]
BIN = Path(sys.executable).parent
# How the README starts workers: Dask's nanny would set MALLOC_TRIM_THRESHOLD_ (see processing/evaluation/engine.py).
NO_MALLOC_TRIM = {"DASK_DISTRIBUTED__NANNY__PRE_SPAWN_ENVIRON__MALLOC_TRIM_THRESHOLD_": "None"}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    """Five embedded clips saved as native .npz files in nested folders, plus a stray non-motion file."""
    root = tmp_path_factory.mktemp("dataset")
    for k, name in enumerate(CLIPS):
        folder = root / f"part{k % 2}"
        folder.mkdir(exist_ok=True)
        processing.load(name).save(folder / f"{name.split('/')[1]}.npz")
    (root / "README.md").write_text("not a motion\n")
    return root


def test_a_folder_is_its_motion_files_and_splits_by_seed_or_by_file(dataset, tmp_path) -> None:
    files = dataset_files(str(dataset))
    assert len(files) == 5 and all(f.endswith(".npz") for f in files)
    assert dataset_files(str(dataset / "part0" / "*.npz")) == [f for f in files if "part0" in f]
    by_rule = dataset_split(str(dataset), seed=3)
    assert sorted(by_rule.train + by_rule.validation + by_rule.test) == files
    assert by_rule == dataset_split(str(dataset), seed=3) and len(by_rule.validation) == 1
    split = tmp_path / "split.json"
    split.write_text(json.dumps({"train": ["part0/walk.npz", "part1/run.npz"], "test": ["part0/jump.npz"]}))
    by_file = dataset_split(str(dataset), str(split))
    assert [Path(p).name for p in by_file.train] == ["walk.npz", "run.npz"] and by_file.validation == ()
    split.write_text(json.dumps({"train": ["part0/nope.npz"]}))
    with pytest.raises(ValueError, match="'part0/nope.npz' is not a motion file of"):
        dataset_split(str(dataset), str(split))
    split.write_text(json.dumps({"train": ["part0/walk.npz"], "test": ["part0/walk.npz"]}))
    with pytest.raises(ValueError, match="in both train and test"):
        dataset_split(str(dataset), str(split))
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.md").write_text("x")
    with pytest.raises(ValueError, match="no motion files"):
        dataset_files(str(tmp_path / "empty"))


def test_batch_smoothing_fk_and_metrics_equal_clip_by_clip() -> None:
    cases = make_cases(["deepmimic/walk"], "final", [0, 1, 2], tile_seconds=0)
    q = np.stack([c.noisy.rotations for c in cases])
    t = np.stack([c.noisy.translation for c in cases])
    skeleton = cases[0].noisy.skeleton
    for method, params in (("savgol", {"window_length": 9, "polyorder": 2}), ("spline", {"s": 0.003}),
                           ("bspline", {"s": 0.003}), ("des", {"alpha": 0.5, "beta": 0.1})):
        used = resolve(method, params, n_frames=q.shape[1], fps=30.0)
        batch = smooth_rotations_batch(q, 30.0, method, used)
        for k, c in enumerate(cases):
            np.testing.assert_allclose(batch[k], smooth(c.noisy, method, **params).rotations, rtol=0, atol=1e-12)
    positions = forward_kinematics_batch(skeleton, q, t)
    assert positions.tobytes() == np.stack([forward_kinematics(skeleton, q[k], t[k]) for k in range(3)]).tobytes()
    clean = np.stack([c.clean_positions for c in cases])
    mpjpe, aae = metrics.batch_errors(positions, clean)
    np.testing.assert_allclose(mpjpe, [metrics.mpjpe(positions[k], clean[k]) for k in range(3)], rtol=1e-12)
    np.testing.assert_allclose(aae, [metrics.acceleration_error(positions[k], clean[k]) for k in range(3)],
                               rtol=1e-12)
    with pytest.raises(ValueError, match=r"\(B, T, J, 3\)"):
        metrics.batch_errors(positions[0], clean[0])


def test_a_streamed_task_scores_like_cases_in_memory_and_names_rejections() -> None:
    spec = NoiseSpec.of("final", {}, 0.0)
    got = score_specs([("deepmimic/run", 0), ("deepmimic/walk", 1)], spec,
                      [("gaussian", {"sigma": 2.0}), ("savgol", {"window_length": 31, "polyorder": 2})])
    cases = make_cases(["deepmimic/run", "deepmimic/walk"], "final", [0, 1], tile_seconds=0)
    run0, walk1 = cases[0], cases[3]
    for row, case in enumerate((run0, walk1)):
        smoothed = smooth(case.noisy, "gaussian", sigma=2.0)
        assert got.errors[row, 0, 0] == pytest.approx(metrics.mpjpe(smoothed.positions(), case.clean_positions),
                                                      rel=1e-12)
        assert got.noise[row, 0] == pytest.approx(case.noise.mpjpe, rel=1e-12)
    assert np.isnan(got.errors[0, 1, 0]) and not np.isnan(got.errors[1, 1, 0])  # run has 25 frames, walk 39
    assert "deepmimic/run (seed 0)" in got.rejected[1] and "must not exceed" in got.rejected[1]


def test_the_case_cache_keeps_to_its_byte_budget() -> None:
    cases = make_cases(["deepmimic/walk"], "final", [0, 1, 2, 3], tile_seconds=0)
    size = cases[0].clean.rotations.nbytes * 2 + cases[0].clean_positions.nbytes + cases[0].clean.translation.nbytes * 2
    cache = _Cache(int(size * 2.5))
    for k, c in enumerate(cases):
        cache.put((k,), c)
    assert cache.used <= cache.budget and len(cache.items) == 2
    assert cache.case((0,)) is None and cache.case((3,)) is cases[3]


def test_case_sets_cut_tasks_the_same_whatever_runs_them() -> None:
    cs = CaseSet(("a", "b", "c"), (0, 1), NoiseSpec.of("final"), chunk=4)
    assert len(cs) == 6 and cs.spec(3) == ("b", 1)
    assert cs.tasks(range(6)) == [[0, 1, 2, 3], [4, 5]]
    with pytest.raises(ValueError, match="seeds must be distinct"):
        CaseSet(("a",), (0, 0), NoiseSpec.of("final"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster():
    """A real `dask scheduler` and two `dask worker` processes on 127.0.0.1, started as the README says."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    env.update({"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", **NO_MALLOC_TRIM})
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for _ in range(2):
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nthreads", "1", "--host",
                                       "127.0.0.1", "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
    from distributed import Client

    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                with Client(address, timeout=5) as client:
                    client.wait_for_workers(2, timeout=max(1, deadline - time.monotonic()))
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def _tune(dataset: Path, out: Path, *extra: str) -> bytes:
    assert main(["tune", "--clips", str(dataset), "--split-seed", "1", "--methods", "gaussian", "savgol",
                 "--weights", "0.5", "--tile-seconds", "0", "--seeds", "0", "1", "--no-progress",
                 "--out", str(out), *extra]) == 0
    return out.read_bytes()


def _evaluate(dataset: Path, out: Path, *extra: str) -> bytes:
    assert main(["evaluate", "--clips", str(dataset), "--part", "all", "--methods", "spline:s=0.003",
                 "savgol:window_length=0.3s,polyorder=2", "--tile-seconds", "0", "--seeds", "0", "1", "--no-progress",
                 "--out", str(out), *extra]) == 0
    return (out / "evaluate.json").read_bytes()


def test_tune_and_evaluate_write_the_same_bytes_serially_and_on_a_cluster(dataset, cluster, tmp_path,
                                                                       capsys) -> None:
    serial = _tune(dataset, tmp_path / "serial.json")
    assert _tune(dataset, tmp_path / "cluster.json", "--scheduler", cluster) == serial
    doc = json.loads(serial)
    assert doc["config"]["dataset"]["files"] == 5 and len(doc["config"]["clips"]) == 3
    assert doc["noise"]["train"]["cases"] == 6  # 3 training files x 2 seeds
    ev_serial = _evaluate(dataset, tmp_path / "ev-serial")
    assert _evaluate(dataset, tmp_path / "ev-cluster", "--scheduler", cluster) == ev_serial
    rows = json.loads(ev_serial)["tables"]["methods"]
    assert [len(r["per_case"]) for r in rows] == [10, 10, 10]
    from distributed import Client

    with Client(cluster, timeout=10) as client:  # the nanny told not to set it: full numpy speed
        assert set(client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_").values()) == {None}


def test_a_local_cluster_of_two_workers_writes_the_same_bytes(dataset, tmp_path) -> None:
    assert _evaluate(dataset, tmp_path / "local", "--workers", "2") == _evaluate(dataset, tmp_path / "serial")


def test_scale_options_are_one_line_errors(dataset, tmp_path, capsys) -> None:
    assert main(["evaluate", "--clips", str(dataset), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1",
                 "--no-progress", "--out", str(tmp_path)]) == 2
    assert "give --workers or --scheduler, not both" in capsys.readouterr().err
    assert main(["tune", "--clips", "deepmimic/walk", "--split-file", "x.json", "--no-progress"]) == 2
    assert "--split-file needs --clips to be one dataset folder or glob" in capsys.readouterr().err
    assert main(["evaluate", "--clips", str(tmp_path / "*.npz"), "--no-progress", "--out", str(tmp_path)]) == 2
    assert "no file matches the pattern" in capsys.readouterr().err


def test_the_speed_section_reads_the_bench_file_old_and_new() -> None:
    from processing.evaluation.report import _scale

    sample = {"clips": 2, "frames": 300, "seconds": 1.0, "cpu_seconds": 1.0, "frames_per_s": 300.0,
              "frames_per_cpu_s": 300.0}
    run = {"workers": 2, "clips": 10, "frames": 1500, "seconds": 2.0, "frames_per_s": 750.0,
           "frames_per_cpu_s": 400.0, "peak_mb_driver": 140.2, "peak_mb_workers": [160.0, 161.0]}
    one = {**run, "workers": 1, "seconds": 3.9, "peak_mb_workers": [158.0]}
    new = {"command": "python bench/bench_scale.py", "machine": "x", "load_average_at_start": [0.5, 0, 0],
           "load_average_at_end": [1.5, 0, 0], "loop_sample": sample, "sample_fitpack": sample,
           "sample_spline": sample, "full": run, "scaling_runs": [one, run], "scaling_clips": 10,
           "scaling": {"1": 1.0, "2": 1.95}, "scaling_per_worker": {"1": 1.0, "2": 0.97}, "ratio_vs_loop": 2.5}
    text = "\n".join(_scale(new))
    assert "| 2 | 10 | 1500 | 2.0 | 750 | 400 | 140 | 160, 161 |" in text and "| 1 | 10 |" in text
    assert "2.5x the per-channel loop" in text and "2 workers 1.95x (0.97 per worker)" in text
    old = {k: v for k, v in new.items() if k not in ("full", "scaling_runs")}
    old.update(runs=[{k: v for k, v in run.items() if k != "peak_mb_driver"}], scaling={"2": 1.0},
               projected_10000_clips_min=10.8)
    text = "\n".join(_scale(old))
    assert "| 2 | 10 | 1500 | 2.0 | 750 | 400 | - | 160, 161 |" in text and "not timed in this run" in text


def test_batch_metrics_are_linalg_norms_bit_for_bit_and_refuse_non_finite_input() -> None:
    rng = np.random.default_rng(3)
    est, ref = rng.normal(size=(3, 40, 22, 3)), rng.normal(size=(3, 40, 22, 3))
    mpjpe, aae = metrics.batch_errors(est, ref)
    err = est - ref
    assert mpjpe.tobytes() == (np.linalg.norm(err, axis=-1).mean(axis=(1, 2)) * 1000).tobytes()
    assert aae.tobytes() == (np.linalg.norm(np.diff(err, n=2, axis=1), axis=-1).mean(axis=(1, 2)) * 1000).tobytes()
    for bad in (np.nan, np.inf):
        broken = ref.copy()
        broken[1, 7, 3, 2] = bad
        with pytest.raises(ValueError, match="must be finite"):
            metrics.batch_errors(est, broken)
