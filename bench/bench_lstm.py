"""Learned smoother speed on CPU: training windows per second, inference frames per second, beside Butterworth.

    .venv/bin/python bench/bench_lstm.py [--seconds 3] [--threads 1 2]

For the thesis's model (causal, 2 x 330, seq_len 5), the per-joint pose network (``conv``: the SMPL default)
and jitterlab's DeepMimic default (the per-joint scale network; a window holds one sequence per joint),
it times Adam steps on random windows of the real input width, and ``denoise`` on a 60 s noisy clip (the
embedded walk tiled), with 1 and 2 torch threads. The ratio shows what a second thread buys on this machine.

Then, in the same run, for each thread count, whole smoothers on the same clip, as the stimulus builder calls
them (``JITTERLAB_ONNX_THREADS`` set to it): the committed default (``processing.smooth(clip, "lstm")``: held
poses filled, the run model, the GCV spline and the learned prior; its scale network has a zero correction and
is skipped since round 22), the same with that network run through onnxruntime (as before), the any-skeleton
model (``any_lstm.onnx``, also a zero correction) on the same clip and on a 22-joint BVH clip as long
(``"lstm"`` on a skeleton with no default of its own), the default through its torch checkpoint, and
Butterworth alone, in frames per second. The first table's networks are given a small random head, so that
they run.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import torch

import processing
from processing.training.infer import denoise, kept_joints, predict
from processing.training.model import build_model
from processing.training.presets import any_model, default_model, scale_model, thesis_model


def _timed(fn, seconds: float) -> float:
    """Calls of ``fn`` per second, after one warm-up call."""
    fn()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - start)


def bench(name: str, config, seconds: float, threads: int, clip: processing.Motion) -> dict[str, float]:
    torch.manual_seed(0)
    torch.set_num_threads(threads)
    n_joints = clip.n_joints
    net = build_model(config, n_joints)
    # A fresh scale or per-joint network's head is zero, and inference skips such a network (its output is its
    # first estimate: model.correction_is_zero); a small random head makes it run, as a trained one does.
    with torch.no_grad():
        for p in net.head.parameters() if hasattr(net, "head") else ():
            p.copy_(1e-3 * torch.randn(p.shape))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    batch = 64 if config.window == "causal" else 32
    scale = config.target == "scale"  # the default: one log-factor per joint, not rotation features
    x = torch.randn(batch, config.seq_len, config.input_width(n_joints))
    y = torch.randn(batch, config.seq_len, n_joints * (1 if scale else config.feature_width))
    if config.any_skeleton:  # one sequence per window and joint: the same windows, J times as many sequences
        x, y = torch.randn(batch * n_joints, config.seq_len, config.input_width(n_joints)), \
            torch.randn(batch * n_joints, config.seq_len)
    fixed = kept_joints(clip.skeleton, config)

    def step() -> None:
        loss = torch.mean(((net(x) if scale else predict(net, x, fixed)) - y) ** 2)
        opt.zero_grad()
        loss.backward()
        opt.step()

    train_rate = _timed(step, seconds) * batch
    net.eval()
    infer_rate = _timed(lambda: denoise(net, config, clip), seconds) * clip.n_frames
    return {"model": name, "threads": threads, "train_windows_per_s": train_rate,
            "train_frames_per_s": train_rate * config.seq_len, "infer_frames_per_s": infer_rate}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    clip = processing.noise.apply(processing.load("deepmimic/walk").tile(60.0), "final", seed=0)
    print(f"CPU, torch {torch.__version__}; inference on a {clip.n_frames}-frame clip ({clip.duration:.0f} s)")
    print(f"{'model':8s} {'threads':>7s} {'train windows/s':>16s} {'train frames/s':>15s} {'infer frames/s':>15s}")
    for name, config in (("thesis", thesis_model()), ("conv", default_model()), ("default", scale_model()),
                         ("any", any_model())):
        rows = [bench(name, config, args.seconds, t, clip) for t in args.threads]
        for r in rows:
            print(f"{name:8s} {r['threads']:7d} {r['train_windows_per_s']:16.0f} {r['train_frames_per_s']:15.0f} "
                  f"{r['infer_frames_per_s']:15.0f}")
        if len(rows) > 1:
            print(f"{name:8s} ratio {rows[-1]['threads']}/{rows[0]['threads']} threads: training "
                  f"{rows[-1]['train_windows_per_s'] / rows[0]['train_windows_per_s']:.2f}x, inference "
                  f"{rows[-1]['infer_frames_per_s'] / rows[0]['infer_frames_per_s']:.2f}x")


    for threads in args.threads:
        smoothers(clip, args.seconds, threads)


def smoothers(clip: processing.Motion, seconds: float, threads: int = 1) -> None:
    """Frames per second of whole smoothers on ``clip``, measured one after the other: onnxruntime (and torch)
    on ``threads`` intra-op threads (``JITTERLAB_ONNX_THREADS``), Butterworth on one."""
    import os

    from processing.smoothing.lstm import runtime
    from processing.smoothing.lstm.method import resolve_model
    from processing.smoothing.lstm.pipeline import held_filled
    from processing.training.checkpoint import load

    os.environ[runtime.THREADS_ENV] = str(threads)
    runtime.load_cached.cache_clear()  # type: ignore[attr-defined]
    torch.set_num_threads(threads)
    ckpt = load(resolve_model("auto", clip.skeleton).with_suffix(".pt"))
    post = ckpt.post_filter
    reference = {"method": "butterworth", "params": {"cutoff": 6.0}}  # what every rate is compared with

    def by_torch() -> processing.Motion:
        out = clip.replace(rotations=denoise(ckpt.net, ckpt.model, clip))
        return processing.smooth(out, post["method"], **post.get("params", {})) if post else out

    from pathlib import Path

    bvh = Path(__file__).resolve().parents[1] / "tests" / "data" / "bvh" / "walk.bvh"
    # a 22-joint BVH skeleton of no default model; looped only to make a clip as long as the other
    other = processing.load(str(bvh)).replace(loop=True).tile(clip.duration)
    other = processing.noise.apply(other, "final", seed=0)
    # The default's network has a zero correction and is skipped (runtime.OnnxModel.zero_correction); the same
    # file with that flag removed runs its graph, as every release before round 22 did.
    default = runtime.load(resolve_model("auto", clip.skeleton))
    graph = dataclasses.replace(default, meta={k: v for k, v in default.meta.items() if k != "zero_correction"})
    rates = {
        "default smoother, onnxruntime (the `lstm` method)": _timed(lambda: processing.smooth(clip, "lstm"), seconds),
        "the same, its zero-correction network run (round 21)": _timed(
            lambda: runtime.denoise(graph, held_filled(clip, graph.model)), seconds),
        "any-skeleton smoother, onnxruntime, same clip": _timed(
            lambda: processing.smooth(clip, "lstm", checkpoint="any_lstm.onnx"), seconds),
        "any-skeleton smoother, onnxruntime, 22-joint BVH clip": _timed(
            lambda: processing.smooth(other, "lstm"), seconds) * clip.n_frames / other.n_frames,
        "default smoother, torch": _timed(by_torch, seconds),
        f"{reference['method']} {reference['params']} alone": _timed(
            lambda: processing.smooth(clip, reference["method"], **reference["params"]), seconds),
    }
    print(f"\nwhole smoothers on the same {clip.n_frames}-frame clip, {threads} onnxruntime/torch thread(s), same run:")
    base = list(rates.values())[-1]
    for name, rate in rates.items():
        print(f"{name:58s} {rate * clip.n_frames:12.0f} frames/s  ({rate / base:.3f} x Butterworth)")


if __name__ == "__main__":
    main()
