"""Training the any-skeleton scale network (:class:`processing.training.scalenet.GeometryScaleNet`) on clips of
several skeletons at once.

The target and loss are the scale network's (:mod:`processing.training.train_scale`): the exact log-factor of
each joint's distortion run (the same noise seed drawn with the jitter off), squared error weighted by ``|r|``
times the joint's lever, here divided by the body's height so that every skeleton counts alike. What differs:
every window is cut into one sequence per joint (with the joint's geometry appended), so a batch mixes joints
of any skeleton, and the training clips come in three groups, each augmented as fits it:

- clips that are files (a motion-capture folder, ``train-lstm --clips DIR``): ``clips_per_epoch`` of them drawn
  each epoch, one noisy copy each, played 0.8 to 1.25 times as fast (long, varied clips; not tiled);
- embedded clips: ``noise_copies`` copies each per epoch, tiled to ``tile_seconds``, played ``speed`` times as
  fast (a few short loops);
- SMPL retargets (``smpl:`` names): half as many copies, augmented like the embedded clips.

All are mirrored half the time and turned about the vertical; each copy draws one entry of ``noise_mix``. The
validation criterion is the mean over the groups present of MPJPE % + AAE % through the whole smoother (the
post filter included), so that the many motion-capture clips cannot buy their gain with the others' loss; the
epoch kept is the best, the untrained network (the hand-made run removal) included as epoch 0.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from processing import noise
from processing.motion import Motion
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.descale import INPUTS, scale_input
from processing.smoothing.lstm.geometry import GEOMETRY, body_size, joint_geometry, per_joint
from processing.smoothing.lstm.pipeline import held_filled
from processing.smoothing.lstm.windows import cut
from processing.training.augment import augment
from processing.training.config import TrainConfig
from processing.training.scale_targets import lever, true_logscale

__all__ = ["FILE_SPEED", "VALIDATION_TILE_SECONDS", "groups_of", "joint_windows", "train_any"]

# Time resampling of the motion-capture files: they are long and varied already.
FILE_SPEED = (0.8, 1.25)
# Validation copies of looping clips are tiled to this, as `jitterlab evaluate` tiles them.
VALIDATION_TILE_SECONDS = 5.0
_GROUPS = ("files", "embedded", "smpl")


def groups_of(names: list[str]) -> dict[str, list[str]]:
    """Clip names by group: ``smpl:`` retargets, embedded names (no file suffix), files."""
    from processing.training.smpl_data import PREFIX

    out: dict[str, list[str]] = {g: [] for g in _GROUPS}
    for n in names:
        out["smpl" if n.startswith(PREFIX) else "files" if "." in n.rsplit("/", 1)[-1] else "embedded"].append(n)
    return out


def _load(names: list[str]) -> list[Motion]:
    import processing
    from processing.training.smpl_data import PREFIX, load_smpl

    return [load_smpl(n) if n.startswith(PREFIX) else processing.load(n) for n in names]


def joint_windows(clean: Motion, spec: dict[str, Any], seed: int,
                  model: ModelConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One noisy copy of ``clean`` as per-joint training sequences: x (M, L, INPUTS + GEOMETRY), the true
    log-factors y (M, L) and their weights w (M, L); windows of ``model.seq_len`` every half of it. The input
    is what inference sees: held poses filled when ``model.fill_holds`` (:func:`held_filled`; held frames are
    not scored), runs found by ``model.destep`` and ``model.run_model``
    (:func:`processing.smoothing.lstm.descale.scale_input`)."""
    params = dict(spec.get("params", {}))
    noisy, lost = noise.apply_with_mask(clean, spec["model"], seed=seed, **params)
    scaled = noise.apply(clean, spec["model"], seed=seed, **{**params, "jitter_mean": 0.0, "jitter_sd": 0.0})
    target, weight = true_logscale(clean, scaled, lost)
    from processing.stimuli.character import rest_positions

    height = float(np.ptp(rest_positions(clean.skeleton)[:, 1])) or body_size(clean.skeleton)
    weight = weight * (lever(clean.skeleton) / height)[None].astype(np.float32)
    t, j = target.shape
    feats = scale_input(held_filled(noisy, model), model.destep, model.run_model).features.reshape(t, j, INPUTS)
    joined = np.concatenate([feats, np.broadcast_to(joint_geometry(clean.skeleton)[None], (t, j, GEOMETRY))], -1)
    seq_len = model.seq_len
    step = seq_len // 2
    x = per_joint(np.asarray(cut(joined.reshape(t, -1), seq_len, "centred", stride=step), dtype=np.float32),
                  INPUTS + GEOMETRY)

    def seqs(a: np.ndarray) -> np.ndarray:
        return np.asarray(cut(a, seq_len, "centred", stride=step)).transpose(0, 2, 1).reshape(-1, seq_len)

    return x, seqs(target), seqs(weight)


def _epoch(groups: list[tuple[list[Motion], int, float, tuple[float, float] | None]], train: TrainConfig,
           model: ModelConfig, rng: np.random.Generator) -> tuple[torch.Tensor, ...]:
    xs, ys, ws = [], [], []
    for clips, copies, tile, speed in groups:
        for clip in clips:
            for _ in range(copies):
                clean = augment(clip, rng, mirror_p=0.5 if train.mirror else 0.0, yaw=train.yaw, speed=speed,
                                tile_seconds=tile)
                seed = int(rng.integers(2**31 - 1))
                spec = train.noise_mix[int(rng.integers(len(train.noise_mix)))] if train.noise_mix else train.noise
                x, y, w = joint_windows(clean, spec, seed, model)
                xs.append(x)
                ys.append(y)
                ws.append(w)
    return tuple(torch.from_numpy(np.concatenate(a).astype(np.float32)) for a in (xs, ys, ws))


def _validation(clips: list[Motion], copies: int, train: TrainConfig) -> list[tuple[Motion, Motion]]:
    """Fixed noisy copies of one group's validation clips (each group its own seeded stream); looping clips
    tiled, or cut, to :data:`VALIDATION_TILE_SECONDS`."""
    from processing.training.epochs import STREAM_VALIDATION

    rng = np.random.default_rng([train.seed, STREAM_VALIDATION])
    out = []
    for c in clips:
        for _ in range(copies):
            clean = c.tile(VALIDATION_TILE_SECONDS) if c.loop else c
            s = int(rng.integers(2**31 - 1))
            out.append((noise.apply(clean, train.noise["model"], seed=s, **train.noise.get("params", {})), clean))
    return out


def train_any(model: ModelConfig, train_cfg: TrainConfig, progress: Callable[[Any], None] | None = None,
              post_filter: dict[str, Any] | None = None) -> Any:
    """Train an any-skeleton scale network as the module docstring says; returns a ``TrainResult``."""
    from processing.training import epochs as ep
    from processing.training.model import build_model

    if not model.any_skeleton:
        raise ValueError("train_any trains an any-skeleton model (model.joints='geometry')")
    split = ep.resolve_split(train_cfg)
    names, val_names = groups_of(split["train"]), groups_of(split["validation"])
    clips = {g: _load(names[g]) for g in _GROUPS}
    val_clips = {g: _load(val_names[g]) for g in _GROUPS}
    ep.deterministic(train_cfg.seed, train_cfg.threads)
    speed = (train_cfg.speed[0], train_cfg.speed[1]) if train_cfg.speed else None
    fixed_groups = [(clips["embedded"], train_cfg.noise_copies, train_cfg.tile_seconds, speed),
                    (clips["smpl"], max(train_cfg.noise_copies // 2, 1), train_cfg.tile_seconds, speed)]
    copies = {"files": 1, "embedded": train_cfg.validation_copies, "smpl": train_cfg.validation_copies}
    val_sets = {g: _validation(val_clips[g], copies[g], train_cfg) for g in _GROUPS if val_clips[g]}
    if not val_sets:
        raise ValueError("no validation clips")
    first = next(c for g in _GROUPS for c in clips[g])
    net = build_model(model, first.n_joints)
    ep.start_from(net, model, train_cfg)
    optimiser = torch.optim.Adam(net.parameters(), lr=train_cfg.lr)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, train_cfg.epochs)
    order = torch.Generator().manual_seed(train_cfg.seed)
    rng = np.random.default_rng([train_cfg.seed, ep.STREAM_TRAIN])
    # The first training clip's skeleton is recorded for the checkpoint's metadata; an any-skeleton model's
    # check ignores it (ModelConfig.any_skeleton).
    result = ep.TrainResult(net, model, train_cfg, first.skeleton, split)

    def evaluate() -> tuple[float, dict[str, float]]:
        found = {g: ep.score(net, model, pairs, post_filter) for g, pairs in val_sets.items()}
        extra = {f"{g}_{k}": s[k] for g, s in found.items() for k in ("mpjpe_left_pct", "aae_left_pct")}
        return float(np.mean([s["mpjpe_left_pct"] + s["aae_left_pct"] for s in found.values()])), extra

    initial, _ = evaluate()
    keeper = ep.Keeper(result, initial, initial)
    files = clips["files"]
    for epoch in range(1, train_cfg.epochs + 1):
        n = min(train_cfg.clips_per_epoch or len(files), len(files))
        pick = rng.choice(len(files), size=n, replace=False) if files else np.array([], dtype=int)
        groups = [([files[i] for i in sorted(pick)], 1, 0.0, FILE_SPEED), *fixed_groups]
        x_all, y_all, w_all = _epoch(groups, train_cfg, model, rng)
        net.train()
        total = 0.0
        for idx in torch.randperm(len(x_all), generator=order).split(train_cfg.batch_size):
            loss = torch.mean(w_all[idx] * (net(x_all[idx]) - y_all[idx]) ** 2)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(idx)
        schedule.step()
        criterion, extra = evaluate()
        row = {"epoch": epoch, "train_loss": total / len(x_all), "validation_loss": criterion, **extra}
        if keeper.keep(row, criterion, len(x_all), progress):
            break
    return keeper.finish([p for pairs in val_sets.values() for p in pairs], post_filter)
