"""What a bundle's files are made of: digests of the inputs and of the code, and JSON written whole."""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = ["code_version", "file_digest", "write_json"]


def write_json(path: Path, data: Any) -> None:
    """``data`` as sorted, indented JSON, written whole (a temporary file renamed) so no reader sees half."""
    text = json.dumps(data, sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


@lru_cache(maxsize=64)
def file_digest(source: str) -> str:
    """SHA-256 of a clip or file (an embedded name: its file in pybullet_data); ``missing:...`` if unreadable."""
    from processing.datasets.embedded import EMBEDDED_PREFIX, embedded_path

    path = embedded_path(source) if source.startswith(EMBEDDED_PREFIX) and not Path(source).exists() else Path(source)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return f"missing:{source}"


@lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of every Python file of the ``processing`` package: any code change invalidates the cache."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()
