"""Where jitterlab's own files are, how a file a user names is found, and which version is running.

The files jitterlab ships (``processing/models/``: the learned smoothers' ONNX exports and checkpoints, the tuned
parameters ``tune.json``, the fitted noise presets ``noise_presets.json``) are package data, read through
:mod:`importlib.resources`, so an installed wheel finds them from any folder. A file a user names (a checkpoint, a
tune result, a clip) is taken as given when absolute, relative to the survey config that names it, or as the
caller passed it (an argument, an environment variable); nothing is searched for in the current folder or in a
checkout. A bare file name of a packaged file (``"deepmimic_lstm.onnx"``, ``"tune.json"``: no folder in it) names
the packaged file; ``./tune.json`` names a file of that name in the current folder.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import metadata, resources
from pathlib import Path

__all__ = ["DISTRIBUTION", "is_packaged", "packaged", "packaged_names", "resolve", "version"]

DISTRIBUTION = "jitterlab"


def version() -> str:
    """The installed distribution's version (``importlib.metadata``); ``"0+unknown"`` when run uninstalled."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "0+unknown"


def _models_dir() -> Path:
    # A wheel installs as plain files (jitterlab is not zip-safe: onnxruntime opens models by path).
    return Path(str(resources.files("processing") / "models"))


@lru_cache(maxsize=1)
def packaged_names() -> tuple[str, ...]:
    """The names of the files shipped in ``processing/models`` (README excluded), sorted."""
    return tuple(sorted(p.name for p in _models_dir().iterdir() if p.is_file() and p.suffix != ".md"))


def is_packaged(value: str | Path) -> bool:
    """True when ``value`` is a bare file name (no folder) of a packaged file."""
    text = str(value)
    return "/" not in text and "\\" not in text and text in packaged_names()


def packaged(name: str) -> Path:
    """The path of the packaged file ``name`` (e.g. ``"tune.json"``).

    Raises
    ------
    FileNotFoundError naming the file and the packaged files there are.
    """
    if not is_packaged(name):
        raise FileNotFoundError(f"{name}: not a file jitterlab ships (it ships {', '.join(packaged_names())})")
    return _models_dir() / name


def resolve(value: str | Path, base: Path | None = None) -> Path:
    """The file a user names: a packaged file's bare name -> that file; an absolute path as given; a relative
    path under ``base`` (the folder of the config that names it) or, without ``base``, as given (the caller's
    own argument, which the operating system takes from the current folder)."""
    if is_packaged(value):
        return packaged(str(value))
    path = Path(value).expanduser()
    if path.is_absolute() or base is None:
        return path
    return base / path
