"""Parameters from a ``jitterlab tune`` result file, for one method and one weight.

The weight ``w`` is that of MPJPE in the tuned error ``w MPJPE + (1 - w) AAE``: a survey's MPJPE-priority sets
take a high ``w``, its AAE-priority sets a low one. A result holds entries of the form
``{"method": "savgol", "weight": 0.75, "params": {...}}``, either as a list (under ``"results"`` or at the top)
or nested as ``{"methods": {"savgol": {"0.75": {"params": {...}}}}}``; both are read.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["tuned_params"]


def tuned_params(path: Path, method: str, weight: float) -> dict[str, Any]:
    """The tuned parameters of ``method`` at ``weight`` in the result file ``path``.

    Raises ``ValueError`` naming the file when it is missing, unreadable, or has no entry for that method and
    weight (the message lists the weights it has for the method).
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"cannot read tune result {path} ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"tune result {path} is not JSON ({exc.msg}, line {exc.lineno})") from None
    weights = []
    for m, w, params in _entries(data):
        if m != method:
            continue
        weights.append(w)
        if math.isclose(w, weight, abs_tol=1e-9):
            if not isinstance(params, dict):
                raise ValueError(f"tune result {path}: params of {method} at weight {w:g} are not a mapping")
            return dict(params)
    have = ", ".join(f"{w:g}" for w in sorted(set(weights))) or "none"
    raise ValueError(f"tune result {path} has no entry for method {method!r} at weight {weight:g} "
                     f"(weights for {method!r}: {have})")


def _entries(data: Any) -> Iterator[tuple[str, float, Any]]:
    rows = data.get("results", []) if isinstance(data, dict) else data
    if isinstance(rows, list):
        for row in rows:
            if isinstance(row, dict) and "method" in row and "weight" in row and "params" in row:
                yield str(row["method"]), float(row["weight"]), row["params"]
    methods = data.get("methods", {}) if isinstance(data, dict) else {}
    if isinstance(methods, dict):
        for m, by_weight in methods.items():
            if not isinstance(by_weight, dict):
                continue
            for w, entry in by_weight.items():
                try:
                    weight = float(w)
                except ValueError:
                    continue
                params = entry.get("params") if isinstance(entry, dict) and "params" in entry else entry
                yield str(m), weight, params
