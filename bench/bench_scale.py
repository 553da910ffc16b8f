"""The thesis's 55-configuration grid (table 4.1) over a BEDLAM-scale set made on the fly, never stored.

Run: .venv/bin/python bench/bench_scale.py [--clips 10000] [--workers 1 2] [--sample 8] [--json FILE]

The set: ``--clips`` clips of ``--seconds`` (5) s at 30 fps on the SMPL 22-joint body (BEDLAM's skeleton),
each made from an embedded DeepMimic clip (``i % 15``) by copying its joints' local rotations to the SMPL
joints they correspond to (:data:`JOINT_MAP`; SMPL joints without a DeepMimic counterpart rest), resampling
it to 30 fps at a seeded speed (0.8 to 1.2) from a seeded start, looping, and turning it by a seeded heading;
then the ``final`` noise model with seed ``i``. Clip ``i`` depends on ``i`` only, so every worker makes the
clips of its own tasks and nothing is stored.

What is timed, for each worker count: every task makes its clips and noise, and scores all 55 grid points
(B-spline 5, Savitzky-Golay 25, DES 25) on them: smoothing all channels of all the task's clips in one filter
call per grid point, forward kinematics and both metrics in one call each. The grid runs twice: with
``spline`` (the B-spline's condition solved exactly, vectorised) in place of FITPACK, and, on ``--sample``
clips, with FITPACK's ``bspline`` as the thesis ran it; and the per-channel loop implementation
(``processing/smoothing/reference.py``, clip by clip, FK and metrics per clip) on the same sample, in the same
run. Peak memory is the largest resident set of the process and of each worker.
"""

from __future__ import annotations

import os

# One BLAS thread per process: N workers use N cores (set before numpy loads).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import processing  # noqa: E402
from processing import metrics, noise, rotations  # noqa: E402
from processing.evaluation.cases import Case, score_positions  # noqa: E402
from processing.evaluation.engine import Engine, Progress  # noqa: E402
from processing.evaluation.stream import score_cases  # noqa: E402
from processing.motion import Motion  # noqa: E402
from processing.skeletons import DEEPMIMIC_HUMANOID, SMPL_BODY  # noqa: E402
from processing.smoothing import resolve  # noqa: E402
from processing.smoothing.reference import bspline_loop, des_loop, savgol_loop  # noqa: E402
from processing.tuning.thesis import THESIS_GRID, _grid_points  # noqa: E402

FPS = 30.0
# SMPL joint <- DeepMimic joint whose local rotation it takes.
JOINT_MAP = {"pelvis": "root", "spine3": "chest", "neck": "neck", "left_hip": "left_hip", "right_hip": "right_hip",
             "left_knee": "left_knee", "right_knee": "right_knee", "left_ankle": "left_ankle",
             "right_ankle": "right_ankle", "left_shoulder": "left_shoulder", "right_shoulder": "right_shoulder",
             "left_elbow": "left_elbow", "right_elbow": "right_elbow", "left_wrist": "left_wrist",
             "right_wrist": "right_wrist"}
LOOPS = {"bspline": bspline_loop, "savgol": savgol_loop, "des": des_loop}


def grid(spline: str) -> list[tuple[str, dict]]:
    """Table 4.1's 55 points; the B-spline's five as ``spline`` (``"bspline"`` or ``"spline"``)."""
    return [(spline if m == "bspline" else m, p) for m in ("bspline", "savgol", "des")
            for p in _grid_points(THESIS_GRID[m])]


_SOURCES: list[Motion] = []


def _sources() -> list[Motion]:
    if not _SOURCES:
        _SOURCES.extend(processing.load(name) for name in processing.embedded_clips())
    return _SOURCES


def synthetic_case(i: int, seconds: float) -> Case:
    """Clip ``i`` of the set (see the module docstring) with its ``final`` noise, seed ``i``."""
    src = _sources()[i % len(_sources())]
    rng = np.random.Generator(np.random.PCG64(i))
    n = int(round(seconds * FPS))
    speed, start, heading = rng.uniform(0.8, 1.2), rng.uniform(0, src.n_frames - 1), rng.uniform(-np.pi, np.pi)
    # Frame positions in the source, looping (a non-looping clip restarts: a jump the filters see as motion).
    pos = (start + np.arange(n) * speed * src.fps / FPS) % (src.n_frames - 1)
    lo = np.floor(pos).astype(int)
    w = (pos - lo)[:, None, None]
    q = rotations.unroll(src.rotations, axis=0)
    local = rotations.normalise((1 - w) * q[lo] + w * q[lo + 1])
    out = np.zeros((n, SMPL_BODY.n_joints, 4))
    out[..., 3] = 1.0
    for smpl, dm in JOINT_MAP.items():
        out[:, SMPL_BODY.index(smpl)] = local[:, DEEPMIMIC_HUMANOID.index(dm)]
    yaw = np.array([0.0, np.sin(heading / 2), 0.0, np.cos(heading / 2)])
    out[:, 0] = rotations.quat_multiply(yaw, out[:, 0])
    translation = np.column_stack([np.linspace(0, speed * seconds, n), np.full(n, 0.95), np.zeros(n)])
    clean = Motion(rotations.normalise(out), translation, FPS, SMPL_BODY, clip=f"synthetic/{i}")
    noisy = noise.apply(clean, "final", seed=i)
    positions = clean.positions()
    return Case(clean.clip, i, clean, noisy, positions, score_positions(noisy.positions(), positions))


def score_task(indices: list[int], seconds: float, variants: list[tuple[str, dict]]):
    """A worker's task: make the clips ``indices`` and score every grid point on them; also its CPU seconds."""
    start = time.process_time()
    scores = score_cases([synthetic_case(i, seconds) for i in indices], variants)
    return scores, time.process_time() - start


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_grid(n_clips: int, seconds: float, variants: list, workers: int | None, chunk: int) -> dict:
    """Time the grid over clips 0 .. n_clips-1 on ``workers`` local processes (None: in-process)."""
    tasks = [(list(range(k, min(k + chunk, n_clips))), seconds, variants) for k in range(0, n_clips, chunk)]
    progress = Progress(f"grid, {workers or 'in-process'} workers", n_clips)
    with Engine(workers) as engine:
        if engine.client is not None:  # start-up is not work: wait for the workers, warm them up
            engine.client.wait_for_workers(workers)
            engine.map(score_task, [([0], seconds, variants[:1])] * workers)
        start = time.perf_counter()
        done = engine.map(score_task, tasks, lambda r: progress.update(len(r[0].frames), int(r[0].frames.sum())))
        elapsed = time.perf_counter() - start
        worker_mb = list(engine.client.run(peak_mb).values()) if engine.client is not None else []
    progress.close()
    results = [r for r, _ in done]
    cpu = sum(c for _, c in done)
    frames = int(sum(r.frames.sum() for r in results))
    errors = np.concatenate([r.errors for r in results])
    return {"workers": workers or 0, "clips": n_clips, "frames": frames, "seconds": round(elapsed, 2),
            "cpu_seconds": round(cpu, 2), "frames_per_cpu_s": round(frames / cpu, 1),
            "frames_per_s": round(frames / elapsed, 1), "grid_frames_per_s": round(frames * len(variants) / elapsed),
            "peak_mb_workers": [round(m, 1) for m in worker_mb], "rejected": len(results[0].rejected),
            "mean_mpjpe_mm": round(float(np.nanmean(errors[..., 0])), 4)}


def run_loop(indices: list[int], seconds: float) -> dict:
    """The per-channel loop implementation, clip by clip, on the same grid (FITPACK B-spline)."""
    start = time.perf_counter()
    cpu = time.process_time()
    cases = [synthetic_case(i, seconds) for i in indices]
    for c in cases:
        q = rotations.unroll(c.noisy.rotations, axis=0)
        x = q.reshape(c.noisy.n_frames, -1)
        for method, params in grid("bspline"):
            used = resolve(method, params, n_frames=c.noisy.n_frames, fps=c.noisy.fps)
            smoothed = rotations.normalise(LOOPS[method](x, **used).reshape(q.shape))
            motion = c.noisy.replace(rotations=smoothed)
            pos = motion.positions()
            metrics.mpjpe(pos, c.clean_positions), metrics.acceleration_error(pos, c.clean_positions)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    frames = sum(c.noisy.n_frames for c in cases)
    return {"clips": len(cases), "frames": frames, "seconds": round(elapsed, 2), "cpu_seconds": round(cpu, 2),
            "frames_per_s": round(frames / elapsed, 1), "frames_per_cpu_s": round(frames / cpu, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=10000, help="clips in the set (10000: BEDLAM-sized)")
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds per clip (5)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts to time (1 2)")
    parser.add_argument("--sample", type=int, default=8, help="clips for the loop and FITPACK comparison (8)")
    parser.add_argument("--chunk", type=int, default=8, help="clips per task (8)")
    parser.add_argument("--json", default="bench/bench_scale.json", help="where to write the figures")
    args = parser.parse_args()
    if args.clips < 1 or args.sample < 1 or args.chunk < 1 or min(args.workers) < 1:
        parser.error("--clips, --sample, --chunk and --workers must be >= 1")
    load = os.getloadavg()
    print(f"{args.clips} clips x {args.seconds:g} s at {FPS:g} fps, SMPL 22 joints; 55 grid points; "
          f"load average {load[0]:.1f} on {os.cpu_count()} CPUs")

    sample = list(range(min(args.sample, args.clips)))
    loop = run_loop(sample, args.seconds)
    exact = run_grid(len(sample), args.seconds, grid("bspline"), None, args.chunk)
    fast_sample = run_grid(len(sample), args.seconds, grid("spline"), None, args.chunk)
    print(f"sample of {len(sample)} clips, in-process: per-channel loop {loop['frames_per_s']:,.0f} frames/s; "
          f"batched with FITPACK {exact['frames_per_s']:,.0f} ({loop['seconds'] / exact['seconds']:.1f}x); "
          f"batched with spline {fast_sample['frames_per_s']:,.0f} ({loop['seconds'] / fast_sample['seconds']:.1f}x)")

    runs = [run_grid(args.clips, args.seconds, grid("spline"), w, args.chunk) for w in args.workers]
    for r in runs:
        print(f"{r['workers']} workers: {r['seconds']:.1f} s, {r['frames_per_s']:,.0f} clip frames/s "
              f"({r['grid_frames_per_s']:,.0f} smoothed-and-scored frames/s), worker peak {r['peak_mb_workers']} MB")
    base = runs[0]
    scaling = {f"{r['workers']}": round(base["seconds"] / r["seconds"], 2) for r in runs}
    ratio_vs_loop = runs[-1]["frames_per_s"] / loop["frames_per_s"]
    projected_full = 10000 * args.seconds * FPS / runs[-1]["frames_per_s"]
    print(f"speed-up over 1 worker: {scaling}; vs the loop on the sample: {ratio_vs_loop:.1f}x; "
          f"projected 10,000 clips: {projected_full / 60:.1f} min; main process peak {peak_mb():.0f} MB")
    out = Path(args.json)
    out.write_text(json.dumps({
        "command": f"python bench/bench_scale.py --clips {args.clips} --workers {' '.join(map(str, args.workers))}",
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, numpy {np.__version__}",
        "load_average_at_start": [round(x, 2) for x in load], "load_average_at_end": [
            round(x, 2) for x in os.getloadavg()],
        "grid_points": 55, "loop_sample": loop, "sample_fitpack": exact, "sample_spline": fast_sample,
        "ratio_sample_fitpack_vs_loop": round(loop["seconds"] / exact["seconds"], 2),
        "ratio_sample_spline_vs_loop": round(loop["seconds"] / fast_sample["seconds"], 2),
        "runs": runs, "scaling": scaling, "ratio_vs_loop": round(ratio_vs_loop, 2),
        "projected_10000_clips_min": round(projected_full / 60, 2), "main_peak_mb": round(peak_mb(), 1),
    }, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
