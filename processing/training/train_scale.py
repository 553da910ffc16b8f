"""Training the scale network (:mod:`processing.training.scalenet`) on the true distortion factors.

The target is supervised and exact (:func:`processing.training.scale_targets.true_logscale`): every noisy copy
is drawn twice from the same seed, once as it is and once with the jitter off, whose rotation vectors are the
clean ones times each run's beta. The loss is the squared error of the predicted log-factor weighted by ``|r|``
(the rotation error a wrong factor makes) times the joint's lever (the mean distance of the joints it moves,
:func:`processing.training.scale_targets.lever`), so that joints count as they move the body. (The absolute error,
closer to MPJPE, left the network at its start: the median correction is none.) Each epoch draws fresh noisy
copies (``noise_copies`` per clip, augmented, one entry of ``noise_mix`` each) from the seeded training stream; Adam's
learning rate follows a cosine from ``lr`` to 0 over ``epochs``. The epoch kept is the one with the lowest
MPJPE % + AAE % on the validation clips (``validation_copies`` fixed draws of ``noise``) through the whole
smoother (run removal, filters, post filter), the untrained network (the hand-made run removal) included.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from processing import noise
from processing.motion import Motion
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.descale import scale_input
from processing.smoothing.lstm.pipeline import held_filled
from processing.smoothing.lstm.windows import cut
from processing.training.config import TrainConfig
from processing.training.data import draw_copy, load_clips
from processing.training.epochs import (
    STREAM_TRAIN,
    STREAM_VALIDATION,
    Keeper,
    TrainResult,
    deterministic,
    resolve_split,
    score,
    start_from,
)
from processing.training.model import build_model
from processing.training.scale_targets import lever, true_logscale

__all__ = ["scale_windows", "train_scale"]



def scale_windows(clips: list[Motion], model: ModelConfig, train: TrainConfig, rng: np.random.Generator,
                  augmented: bool) -> tuple[list[tuple[Motion, Motion]], tuple[torch.Tensor, ...]]:
    """Noisy copies of ``clips`` and their training windows.

    Returns
    -------
    (pairs, (x, y, w))
        ``pairs``: (noisy, clean) motions; ``x`` (N, L, J * INPUTS) features, ``y`` (N, L, J) true log-factors,
        ``w`` (N, L, J) weights (0 on the root unless ``model.correct_root``).
    """
    pairs, xs, ys, ws = [], [], [], []
    step = train.stride if augmented else max(model.seq_len // 2, 1)
    for clip in clips:
        for _ in range(train.noise_copies if augmented else train.validation_copies):
            clean, spec, seed = draw_copy(clip, train, rng, augmented)
            params = dict(spec.get("params", {}))
            noisy, lost = noise.apply_with_mask(clean, spec["model"], seed=seed, **params)
            scaled = noise.apply(clean, spec["model"], seed=seed, **{**params, "jitter_mean": 0.0, "jitter_sd": 0.0})
            target, weight = true_logscale(clean, scaled, lost)
            weight = weight * lever(clean.skeleton)[None].astype(np.float32)
            if not model.correct_root:
                weight[:, 0] = 0.0
            pairs.append((noisy, clean))
            feats = scale_input(held_filled(noisy, model), model.destep, model.run_model).features  # held: not scored
            xs.append(cut(feats, model.seq_len, "centred", stride=step))
            ys.append(cut(target, model.seq_len, "centred", stride=step))
            ws.append(cut(weight, model.seq_len, "centred", stride=step))
    tensors = tuple(torch.from_numpy(np.ascontiguousarray(np.concatenate(a), dtype=np.float32)) for a in (xs, ys, ws))
    return pairs, tensors


def _loss(net: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    return torch.mean(w * (net(x) - y) ** 2)


def train_scale(model: ModelConfig, train_cfg: TrainConfig, progress: Callable[[Any], None] | None = None,
                post_filter: dict[str, Any] | None = None) -> TrainResult:
    """Train a scale network as the module docstring says."""
    deterministic(train_cfg.seed, train_cfg.threads)
    split = resolve_split(train_cfg)
    train_clips = load_clips(split["train"])
    skeleton = train_clips[0].skeleton
    validation_clips = load_clips(split["validation"])
    if not validation_clips[0].skeleton.same_as(skeleton):
        raise ValueError(f"validation clips use skeleton {validation_clips[0].skeleton.name!r}, "
                         f"training clips {skeleton.name!r}")
    rng = np.random.default_rng([train_cfg.seed, STREAM_TRAIN])
    validation_pairs, (vx, vy, vw) = scale_windows(
        validation_clips, model, train_cfg, np.random.default_rng([train_cfg.seed, STREAM_VALIDATION]), False)
    net = build_model(model, skeleton.n_joints)
    start_from(net, model, train_cfg)
    optimiser = torch.optim.Adam(net.parameters(), lr=train_cfg.lr)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, train_cfg.epochs)
    order = torch.Generator().manual_seed(train_cfg.seed)
    result = TrainResult(net, model, train_cfg, skeleton, split)

    def evaluate() -> tuple[float, float, dict[str, float]]:
        net.eval()
        with torch.inference_mode():
            val = float(_loss(net, vx, vy, vw))
        s = score(net, model, validation_pairs, post_filter)
        return val, s["mpjpe_left_pct"] + s["aae_left_pct"], {k: s[k] for k in ("mpjpe_left_pct", "aae_left_pct")}

    initial, initial_criterion, _ = evaluate()
    keeper = Keeper(result, initial, initial_criterion)
    for epoch in range(1, train_cfg.epochs + 1):
        _, (x_all, y_all, w_all) = scale_windows(train_clips, model, train_cfg, rng, True)
        net.train()
        total = 0.0
        for idx in torch.randperm(len(x_all), generator=order).split(train_cfg.batch_size):
            loss = _loss(net, x_all[idx], y_all[idx], w_all[idx])
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(idx)
        schedule.step()
        val, criterion, extra = evaluate()
        row = {"epoch": epoch, "train_loss": total / len(x_all), "validation_loss": val, **extra}
        if keeper.keep(row, criterion, len(x_all), progress):
            break
    return keeper.finish(validation_pairs, post_filter)
