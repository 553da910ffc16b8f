"""A seeded, recorded split of clips into training, validation and test sets."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from processing.datasets.embedded import embedded_clips

__all__ = ["Split", "split_clips", "default_split", "resolve_clips", "SPLIT_NAMES"]

SPLIT_NAMES = ("train", "validation", "test")


@dataclass(frozen=True)
class Split:
    train: tuple[str, ...]
    validation: tuple[str, ...]
    test: tuple[str, ...]
    seed: int

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    def __getitem__(self, name: str) -> tuple[str, ...]:
        if name not in SPLIT_NAMES:
            raise ValueError(f"split must be one of {', '.join(SPLIT_NAMES)}, got {name!r}")
        return getattr(self, name)


def split_clips(clips: list[str], seed: int = 0, fractions: tuple[float, float, float] = (0.6, 0.2, 0.2)) -> Split:
    """Shuffle the sorted clip names with ``seed`` and cut them by ``fractions`` (train, validation, test).

    Validation and test get at least one clip each when there are three or more clips.
    """
    if len(fractions) != 3 or any(f < 0 for f in fractions) or not np.isclose(sum(fractions), 1.0):
        raise ValueError(f"fractions must be three non-negative numbers summing to 1, got {fractions}")
    names = sorted(set(clips))
    if len(names) < 3:
        raise ValueError(f"clips must hold at least 3 distinct clips to split, got {len(names)}")
    order = np.random.Generator(np.random.PCG64(seed)).permutation(len(names))
    shuffled = [names[i] for i in order]
    n_val = max(1, int(round(fractions[1] * len(names))))
    n_test = max(1, int(round(fractions[2] * len(names))))
    n_train = len(names) - n_val - n_test
    return Split(
        train=tuple(sorted(shuffled[:n_train])),
        validation=tuple(sorted(shuffled[n_train : n_train + n_val])),
        test=tuple(sorted(shuffled[n_train + n_val :])),
        seed=seed,
    )


def default_split(seed: int = 0) -> Split:
    """The split of the embedded DeepMimic clips that tuning, training and evaluation share (9 / 3 / 3)."""
    return split_clips(embedded_clips(), seed=seed)


def resolve_clips(spec: list[str] | str, seed: int = 0) -> list[str]:
    """Clip names from split names (``train``, ``validation``, ``test``, ``all``) and explicit names or paths."""
    items = [spec] if isinstance(spec, str) else list(spec)
    out: list[str] = []
    for item in items:
        if item in SPLIT_NAMES:
            out.extend(default_split(seed)[item])
        elif item == "all":
            out.extend(embedded_clips())
        else:
            out.append(item)
    return out
