"""Training data: clean clips -> (augmented) -> noisy copies -> windows of network features.

Every random draw comes from one ``numpy.random.Generator`` seeded by the training seed, in a fixed order (clip
by clip, copy by copy), so the same config gives the same windows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from processing import rotations as rot
from processing.motion import Motion
from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.features import encode
from processing.smoothing.lstm.inputs import heading_of, network_input, turned_root
from processing.smoothing.lstm.pipeline import held_filled
from processing.smoothing.lstm.windows import cut
from processing.training.augment import augment
from processing.training.config import TrainConfig

__all__ = ["Windows", "noisy_pairs", "draw_copy", "make_windows", "load_clips"]


@dataclass(frozen=True)
class Windows:
    """Network inputs and targets.

    Attributes
    ----------
    noisy : ndarray, shape (N, L, C * F) float32: network input of the noisy windows (see network_input)
    clean : ndarray, shape (N, L, F) float32: features of the same frames without noise
    """

    noisy: np.ndarray
    clean: np.ndarray

    def __len__(self) -> int:
        return self.noisy.shape[0]


def load_clips(names: list[str]) -> list[Motion]:
    """The clips named (embedded names or paths), all on one skeleton; a ValueError names the odd one out."""
    import processing
    from processing.training.smpl_data import PREFIX, load_smpl

    clips = [load_smpl(name) if name.startswith(PREFIX) else processing.load(name) for name in names]
    if not clips:
        raise ValueError("no clips given")
    first = clips[0].skeleton
    for name, clip in zip(names, clips, strict=True):
        if not clip.skeleton.same_as(first):
            raise ValueError(
                f"{name}: skeleton {clip.skeleton.name!r} differs from {names[0]}'s {first.name!r}; "
                "one model is trained for one skeleton"
            )
    return clips


def noisy_pairs(clips: list[Motion], train: TrainConfig, rng: np.random.Generator,
                augmented: bool) -> list[tuple[Motion, Motion]]:
    """(noisy, clean) motions: ``train.noise_copies`` per clip, augmented first, when ``augmented``; else
    ``train.validation_copies`` per clip as they are."""
    from processing import noise

    pairs = []
    for clip in clips:
        for _ in range(train.noise_copies if augmented else train.validation_copies):
            clean, spec, seed = draw_copy(clip, train, rng, augmented)
            noisy = noise.apply(clean, spec["model"], seed=seed, **spec.get("params", {}))
            pairs.append((noisy, clean))
    return pairs


def draw_copy(clip: Motion, train: TrainConfig, rng: np.random.Generator,
              augmented: bool) -> tuple[Motion, dict[str, Any], int]:
    """One noisy copy's clean motion (augmented, when ``augmented``), noise spec and noise seed, drawn from
    ``rng`` in this order."""
    clean = clip
    if augmented:
        clean = augment(clip, rng, mirror_p=0.5 if train.mirror else 0.0, yaw=train.yaw,
                        speed=(train.speed[0], train.speed[1]) if train.speed else None,
                        tile_seconds=train.tile_seconds)
    seed = int(rng.integers(2**31 - 1))
    # Drawn only with a mix, so that a config without one keeps its stream (and its weights).
    spec = train.noise_mix[int(rng.integers(len(train.noise_mix)))] if augmented and train.noise_mix \
        else train.noise
    return clean, spec, seed


def make_windows(pairs: list[tuple[Motion, Motion]], model: ModelConfig, stride: int) -> Windows:
    """All windows of every pair, noisy and clean aligned frame by frame.

    A causal model takes a window ending at every frame (as at inference); a centred one every ``stride``
    frames. Quaternions are unrolled in time first so that axis-angle and 6-D features change smoothly.
    """
    step = 1 if model.window == "causal" else stride
    noisy, clean = [], []
    for n, c in pairs:
        n = held_filled(n, model)  # as at inference
        if model.heading_frame:  # both in the noisy clip's heading frame, as at inference
            inverse = rot.quat_conjugate(heading_of(n, model))
            n, c = turned_root(n, inverse), turned_root(c, inverse)
        noisy.append(cut(network_input(n, model), model.seq_len, model.window, stride=step))
        clean_feats = encode(rot.unroll(c.rotations, axis=0), model.representation)
        clean.append(cut(clean_feats, model.seq_len, model.window, stride=step))
    return Windows(np.ascontiguousarray(np.concatenate(noisy)), np.ascontiguousarray(np.concatenate(clean)))
