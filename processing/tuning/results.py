"""Reading a tune result (``jitterlab-tune/1``, written by :func:`processing.tuning.run.tune`): the parameters
it chose per method, weight and search. Standard library only, so that evaluation and the stimuli builder read
tune results without importing the searches."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["FORMAT", "STRATEGIES", "WEIGHTS", "load_result", "tuned_params", "weight_key"]

FORMAT = "jitterlab-tune/1"
WEIGHTS = (0.75, 0.5, 0.25)
STRATEGIES = ("mean_error", "standard_grid", "adaptive_grid")


def weight_key(weight: float) -> str:
    """The JSON key of a weight: ``0.75 -> "0.75"``."""
    return f"{float(weight):g}"


def load_result(path: str | Path) -> dict[str, Any]:
    """Read a tune result; a missing file or another format is a ValueError naming the file."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such tune result (run `jitterlab tune --out {path}`)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable tune result ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or not isinstance(doc.get("results"), dict):
        raise ValueError(f"{path}: not a tune result (expected format {FORMAT!r})")
    return doc


def tuned_params(result: Mapping[str, Any], method: str, weight: float,
                 strategy: str = "mean_error") -> dict[str, Any]:
    """The parameters a tune result chose for ``method`` at weight ``weight`` by ``strategy``.

    Raises ValueError naming what is missing (method, weight or strategy) and what the result holds.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {', '.join(STRATEGIES)}, got {strategy!r}")
    methods = result["results"]
    if method not in methods:
        raise ValueError(f"the tune result has no method {method!r} (it has {', '.join(methods)})")
    key = weight_key(weight)
    if key not in methods[method]:
        raise ValueError(f"the tune result has no weight {key} for {method} (it has {', '.join(methods[method])})")
    entry = methods[method][key]
    if strategy not in entry:
        raise ValueError(f"the tune result has no {strategy} search for {method} (it has {', '.join(entry)})")
    return dict(entry[strategy]["params"])
