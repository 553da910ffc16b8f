"""A seeded, recorded split of clips into training, validation and test sets."""

from __future__ import annotations

import glob
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from processing.datasets.embedded import embedded_clips

__all__ = ["MOTION_SUFFIXES", "SPLIT_NAMES", "Split", "dataset_files", "dataset_split", "default_split", "is_dataset",
           "resolve_clips", "split_clips", "training_parts"]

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


# Files a dataset folder is searched for: the formats processing.load reads (BEDLAM/AMASS/native .npz,
# DeepMimic JSON motions, BVH, Acclaim AMC). A .json beside a .bvh or .amc of the same name is that file's labels
# (as in the Bandai Namco dataset), not a motion.
MOTION_SUFFIXES = (".npz", ".json", ".txt", ".bvh", ".amc")
_LABELLED = (".bvh", ".amc")


def is_dataset(spec: str) -> bool:
    """``spec`` names a folder or a glob pattern (``*``, ``?`` or ``[``), not one clip."""
    return Path(spec).is_dir() or any(ch in spec for ch in "*?[")


def dataset_files(spec: str) -> list[str]:
    """The motion files of a folder (recursively, by :data:`MOTION_SUFFIXES`) or of a glob, sorted; a .json that
    labels a .bvh or .amc of the same name is left out.

    Raises ValueError naming ``spec`` when nothing matches.
    """
    if Path(spec).is_dir():
        files = [p for p in Path(spec).rglob("*") if p.is_file() and p.suffix.lower() in MOTION_SUFFIXES]
        what = f"no motion files ({', '.join(MOTION_SUFFIXES)}) under the folder"
    else:
        files = [Path(p) for p in glob.glob(spec, recursive=True) if Path(p).is_file()]
        what = "no file matches the pattern"
    files = [p for p in files if not (p.suffix.lower() == ".json" and _labels(p))]
    if not files:
        raise ValueError(f"{spec}: {what}")
    return sorted(str(p) for p in files)


def _labels(path: Path) -> bool:
    """``path`` (a .json) labels a motion file of the same name beside it."""
    return any(path.with_suffix(s).is_file() or path.with_suffix(s.upper()).is_file() for s in _LABELLED)


def dataset_split(spec: str, split_file: str | None = None, seed: int = 0) -> Split:
    """Train/validation/test paths of a dataset folder or glob.

    Parameters
    ----------
    spec : str
        Folder or glob of motion files (see :func:`dataset_files`).
    split_file : str, optional
        JSON ``{"train": [...], "validation": [...], "test": [...]}`` of paths relative to the folder (or to
        the working directory for a glob) or absolute; files of the dataset it does not list are left out.
        Without it, :func:`split_clips` with ``seed`` cuts the sorted paths 60/20/20.
    seed : int
        Seed of the rule when there is no ``split_file``; recorded in the result either way.

    Returns
    -------
    Split whose entries are paths as :func:`dataset_files` gives them.
    """
    files = dataset_files(spec)
    if split_file is None:
        return split_clips(files, seed=seed)
    try:
        doc = json.loads(Path(split_file).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{split_file}: not a readable split file ({exc})") from None
    if not isinstance(doc, dict) or not set(doc) <= set(SPLIT_NAMES) or not all(
            isinstance(v, list) and all(isinstance(p, str) for p in v) for v in doc.values()):
        raise ValueError(f"{split_file}: expected {{\"train\": [paths], \"validation\": [...], \"test\": [...]}}")
    root = Path(spec) if Path(spec).is_dir() else Path(".")
    known = {str(Path(p).resolve()): p for p in files}
    parts: dict[str, tuple[str, ...]] = {}
    seen: dict[str, str] = {}
    for name in SPLIT_NAMES:
        out = []
        for entry in doc.get(name, []):
            full = str((root / entry).resolve())
            if full not in known:
                raise ValueError(f"{split_file}: {name}: {entry!r} is not a motion file of {spec}")
            if full in seen:
                raise ValueError(f"{split_file}: {entry!r} is in both {seen[full]} and {name}")
            seen[full] = name
            out.append(known[full])
        parts[name] = tuple(sorted(out))
    return Split(train=parts["train"], validation=parts["validation"], test=parts["test"], seed=seed)


def training_parts(spec: str, split_file: str | None = None, seed: int = 0) -> tuple[list[str], list[str]]:
    """The train and validation paths of a dataset folder or glob (:func:`dataset_split`), both non-empty.

    For ``train-lstm --clips DIR``: a ValueError names the dataset and the empty part.
    """
    if not is_dataset(spec):
        raise ValueError(f"{spec}: not a folder or glob of motion files")
    split = dataset_split(spec, split_file, seed)
    for name in ("train", "validation"):
        if not split[name]:
            raise ValueError(f"{spec}: the {name} part of its split is empty (give more files or a split file)")
    return list(split.train), list(split.validation)
