"""The thesis's 55-configuration grid (table 4.1) over a BEDLAM-scale set made on the fly, never stored.

Run: .venv/bin/python bench/bench_scale.py [--clips 10000] [--workers 1 2] [--scaling-clips 1000] [--sample 8]
[--json FILE]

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
import contextlib  # noqa: E402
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


def reset_peak() -> None:
    """Start this process's peak resident set afresh (Linux: ``/proc/self/clear_refs``), for per-run peaks."""
    with contextlib.suppress(OSError):  # elsewhere the peak is the process's lifetime peak
        Path("/proc/self/clear_refs").write_text("5", encoding="ascii")


def peak_mb() -> float:
    """Peak resident set of this process since :func:`reset_peak` (VmHWM), else since it started, MB."""
    try:
        for line in Path("/proc/self/status").read_text(encoding="ascii").splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Totals:
    """Running sums over the clips in task order: what the run reports, in memory independent of its size."""

    def __init__(self, n_variants: int) -> None:
        self.clips = self.frames = 0
        self.cpu = 0.0
        self.errors = np.zeros((n_variants, 2))  # sums over clips of each grid point's MPJPE and AAE
        self.rejected: dict[int, str] = {}

    def add(self, scores, cpu: float) -> None:
        self.clips += len(scores.frames)
        self.frames += int(scores.frames.sum())
        self.cpu += cpu
        self.errors += scores.errors.sum(axis=0)
        for p, why in scores.rejected.items():
            self.rejected.setdefault(p, why)


def run_grid(n_clips: int, seconds: float, variants: list, workers: int | None, chunk: int) -> dict:
    """Time the grid over clips 0 .. n_clips-1 on ``workers`` local processes (None: in-process).

    Results are folded into running sums as they arrive, in task order (:meth:`Engine.imap`, a bounded
    number of tasks in flight), so the driver holds no per-clip data.
    """
    tasks = [(list(range(k, min(k + chunk, n_clips))), seconds, variants) for k in range(0, n_clips, chunk)]
    progress = Progress(f"grid, {workers or 'in-process'} workers", n_clips)
    totals = Totals(len(variants))
    with Engine(workers) as engine:
        if engine.client is not None:  # start-up is not work: wait for the workers, warm them up
            engine.client.wait_for_workers(workers)
            engine.map(score_task, [([0], seconds, variants[:1])] * workers)
            engine.client.run(reset_peak)
        reset_peak()
        start = time.perf_counter()
        for scores, cpu in engine.imap(score_task, tasks,
                                       lambda r: progress.update(len(r[0].frames), int(r[0].frames.sum()))):
            totals.add(scores, cpu)
        elapsed = time.perf_counter() - start
        driver_mb = peak_mb()
        worker_mb = list(engine.client.run(peak_mb).values()) if engine.client is not None else []
    progress.close()
    frames = totals.frames
    return {"workers": workers or 0, "clips": n_clips, "frames": frames, "seconds": round(elapsed, 2),
            "cpu_seconds": round(totals.cpu, 2), "frames_per_cpu_s": round(frames / totals.cpu, 1),
            "frames_per_s": round(frames / elapsed, 1), "grid_frames_per_s": round(frames * len(variants) / elapsed),
            "peak_mb_driver": round(driver_mb, 1), "peak_mb_workers": [round(m, 1) for m in worker_mb],
            "rejected": len(totals.rejected),
            "mean_mpjpe_mm": round(float(totals.errors[:, 0].sum() / (totals.clips * len(variants))), 4)}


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


TARGET_SECONDS, TARGET_RATIO, TARGET_SCALING = 600.0, 20.0, 0.8  # issue targets: 10 min, 20x, 0.8 N


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=10000, help="clips in the set (10000: BEDLAM-sized)")
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds per clip (5)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                        help="worker counts for the scaling figure (1 2); the full set runs on the largest")
    parser.add_argument("--scaling-clips", type=int, default=1000,
                        help="clips for the 1 -> N workers figure (1000; at most --clips)")
    parser.add_argument("--sample", type=int, default=8, help="clips for the loop and FITPACK comparison (8)")
    parser.add_argument("--chunk", type=int, default=8, help="clips per task (8)")
    parser.add_argument("--json", default="bench/bench_scale.json", help="where to write the figures")
    args = parser.parse_args()
    if min(args.clips, args.sample, args.chunk, args.scaling_clips, *args.workers) < 1:
        parser.error("--clips, --sample, --chunk, --scaling-clips and --workers must be >= 1")
    command = (f"python bench/bench_scale.py --clips {args.clips} --workers {' '.join(map(str, args.workers))} "
               f"--scaling-clips {args.scaling_clips} --sample {args.sample} --chunk {args.chunk}")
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

    n_scaling = min(args.scaling_clips, args.clips)
    counts = sorted(set(args.workers))
    full = run_grid(args.clips, args.seconds, grid("spline"), counts[-1], args.chunk)
    runs = [full if n_scaling == args.clips and w == counts[-1] else
            run_grid(n_scaling, args.seconds, grid("spline"), w, args.chunk) for w in counts]
    for r in [full] + [r for r in runs if r is not full]:
        print(f"{r['clips']} clips on {r['workers']} workers: {r['seconds']:.1f} s, {r['frames_per_s']:,.0f} clip "
              f"frames/s ({r['grid_frames_per_s']:,.0f} smoothed-and-scored frames/s); peak memory: driver "
              f"{r['peak_mb_driver']:.0f} MB, workers {r['peak_mb_workers']} MB")
    scaling = {f"{r['workers']}": round(runs[0]["seconds"] / r["seconds"], 2) for r in runs}
    per_worker = {w: round(x / (int(w) / counts[0]), 2) for w, x in scaling.items()}
    ratio_vs_loop = full["frames_per_s"] / loop["frames_per_s"]
    projected_full = 10000 * args.seconds * FPS / full["frames_per_s"]

    def verdict(ok: bool) -> str:
        return "met" if ok else "missed"

    print(f"total time {full['seconds']:.1f} s for {args.clips} clips on {counts[-1]} workers"
          + (f" (target <= {TARGET_SECONDS:.0f} s: {verdict(full['seconds'] <= TARGET_SECONDS)})"
             if args.clips == 10000 else f"; projected 10,000 clips: {projected_full:.0f} s"))
    print(f"{full['frames_per_s']:,.0f} frames/s: {ratio_vs_loop:.1f}x the per-channel loop measured in this run "
          f"(target >= {TARGET_RATIO:.0f}x: {verdict(ratio_vs_loop >= TARGET_RATIO)})")
    if len(counts) > 1:
        print(f"scaling on {n_scaling} clips, speed-up over {counts[0]} worker(s): {scaling}, per worker "
              f"{per_worker} (target >= {TARGET_SCALING}: {verdict(min(per_worker.values()) >= TARGET_SCALING)})")
    else:
        print("scaling: not timed (give --workers 1 2)")
    out = Path(args.json)
    out.write_text(json.dumps({
        "command": command,
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, numpy {np.__version__}",
        "load_average_at_start": [round(x, 2) for x in load], "load_average_at_end": [
            round(x, 2) for x in os.getloadavg()],
        "grid_points": 55, "loop_sample": loop, "sample_fitpack": exact, "sample_spline": fast_sample,
        "ratio_sample_fitpack_vs_loop": round(loop["seconds"] / exact["seconds"], 2),
        "ratio_sample_spline_vs_loop": round(loop["seconds"] / fast_sample["seconds"], 2),
        "full": full, "scaling_runs": runs, "scaling_clips": n_scaling, "scaling": scaling,
        "scaling_per_worker": per_worker, "ratio_vs_loop": round(ratio_vs_loop, 2),
        "projected_10000_clips_s": round(projected_full, 1),
        "targets": {"seconds_10000_clips": TARGET_SECONDS, "ratio_vs_loop": TARGET_RATIO,
                    "scaling_per_worker": TARGET_SCALING},
    }, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    # Run as the module bench_scale, not __main__: cloudpickle sends a function of __main__ by value, with the
    # globals it uses (the loaded source clips), in every task; by reference the worker imports it once.
    # (Measured: the driver's peak grew from 249 MB at 1,000 clips to 469 MB at 3,000 by value.)
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_scale

    bench_scale.main()
