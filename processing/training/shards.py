"""Training clips in shards: a dataset of any size trains with a bounded number of clips in memory.

A training set of at most :data:`SHARD_CLIPS` clips is one shard: it is loaded once and its (noisy, clean)
pairs are drawn exactly as before sharding existed (so the default models' weights do not change). A larger
one (``train-lstm --clips DIR``) is cut into consecutive shards of that many clips; every epoch loads one
shard at a time, draws its pairs, cuts its windows and trains on them in a seeded random order, then drops
it. Memory: one shard's clips, pairs and windows (about ``SHARD_CLIPS`` x (clip + ``noise_copies`` x (pair +
windows)) bytes), plus the validation clips, which are held whole for early stopping.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.training.config import TrainConfig
from processing.training.data import load_clips, noisy_pairs

__all__ = ["SHARD_CLIPS", "TrainingClips"]

SHARD_CLIPS = 256  # clips in memory at a time: 256 SMPL clips of 5 s are ~30 MB of motion, ~1 GB of windows
_STREAM_SHARD = 2  # random stream of a shard's fixed noise (train.py's streams are 0 and 1)


class TrainingClips:
    """The training clips of one run, loaded a shard at a time.

    Parameters
    ----------
    names : sequence of str
        Clip names or paths (``load_clips``), all on one skeleton.
    train : TrainConfig
        Noise copies, augmentation and whether the noise is drawn afresh every epoch (``fresh_noise``).
    shard_clips : int
        Clips per shard (default :data:`SHARD_CLIPS`).
    """

    def __init__(self, names: Sequence[str], train: TrainConfig, shard_clips: int = SHARD_CLIPS) -> None:
        if not (isinstance(shard_clips, int) and shard_clips >= 1):
            raise ValueError(f"shard_clips must be a positive int, got {shard_clips!r}")
        names = list(names)
        if not names:
            raise ValueError("no training clips given")
        self.train = train
        self.parts = [names[k:k + shard_clips] for k in range(0, len(names), shard_clips)]
        # One shard stays loaded (and keeps its fixed pairs) for the whole run, as training did unsharded.
        self._whole: list[Motion] | None = load_clips(names) if len(self.parts) == 1 else None
        self.skeleton: Skeleton = (self._whole or load_clips(self.parts[0][:1]))[0].skeleton
        self._fixed: list[tuple[Motion, Motion]] | None = None

    def _load(self, part: list[str]) -> list[Motion]:
        if self._whole is not None:
            return self._whole
        clips = load_clips(part)
        if not clips[0].skeleton.same_as(self.skeleton):
            raise ValueError(f"{part[0]}: skeleton {clips[0].skeleton.name!r} differs from the first training "
                             f"clip's {self.skeleton.name!r}; one model is trained for one skeleton")
        return clips

    def epoch(self, rng: np.random.Generator, seed: int) -> Iterator[list[tuple[Motion, Motion]]]:
        """Each shard's (noisy, clean) pairs for one epoch, shard by shard.

        Fresh noise comes from ``rng`` (one stream through the whole run). Fixed noise is the same every epoch:
        one shard draws it once from ``rng``, the first time; several shards each draw theirs again every epoch
        from a generator of (``seed``, shard), so that nothing but the current shard is kept.
        """
        fresh = self.train.fresh_noise
        for k, part in enumerate(self.parts):
            clips = self._load(part)
            if fresh:
                yield noisy_pairs(clips, self.train, rng, augmented=True)
            elif self._whole is not None:
                if self._fixed is None:
                    self._fixed = noisy_pairs(clips, self.train, rng, augmented=True)
                yield self._fixed
            else:
                yield noisy_pairs(clips, self.train, np.random.default_rng([seed, _STREAM_SHARD, k]), augmented=True)
