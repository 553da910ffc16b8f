"""Where the project's own files are (models/, bench/, build/), whatever folder a command runs in.

Standard library only: the CLI reads these defaults while it builds ``--help``.
"""

from __future__ import annotations

from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]


def project_file(relative: str) -> Path:
    """``relative`` (e.g. ``"models/tune.json"``) inside the project folder."""
    return PROJECT_ROOT / relative


def locate(path: str | Path) -> Path:
    """A file named by a user or a config: absolute as given; relative from the current folder when it exists
    there, else from the project folder (so ``models/deepmimic_lstm.pt`` works from anywhere)."""
    p = Path(path).expanduser()
    if p.is_absolute() or p.exists():
        return p
    in_project = PROJECT_ROOT / p
    return in_project if in_project.exists() else p


def portable(path: str | Path) -> str:
    """``path`` as recorded in a bundle: relative to the project when inside it (the record does not depend on
    where the project is checked out), else absolute."""
    full = Path(path).expanduser().resolve()
    try:
        return full.relative_to(PROJECT_ROOT).as_posix()
    except ValueError:
        return str(full)
