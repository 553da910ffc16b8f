"""What ``jitterlab evaluate`` compares: named variants (a method with parameters) and the default suite."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from processing.smoothing import get, names
from processing.smoothing.plugins import is_import_path
from processing.tuning.results import tuned_params, weight_key
from processing.tuning.thesis import THESIS_PARAMS

__all__ = ["PRIORITY_WEIGHTS", "Variant", "checkpoints", "fitting_clips", "from_tune", "parse_variant", "suite"]

# The weight of MPJPE that stands for each of the thesis's two priorities (its w = 0.75 and 0.25 extremes).
PRIORITY_WEIGHTS = {"mpjpe": 0.75, "aae": 0.25}
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


@dataclass(frozen=True)
class Variant:
    """A row of the tables: ``label`` shown, ``method`` and ``params`` passed to ``processing.smooth``.

    ``group`` says where the parameters come from: ``thesis`` (tables 4.7/4.9), ``thesis-procedure`` (the
    thesis's grid searches re-run on our training clips), ``tuned`` (mean-error search), ``explicit``
    (given on the command line) or ``learned`` (an LSTM checkpoint).
    """

    label: str
    method: str
    params: Mapping[str, Any] = field(default_factory=dict)
    group: str = "explicit"

    @property
    def key(self) -> tuple:
        return (self.method, tuple(sorted(self.params.items())))


def _value(text: str) -> Any:
    if text in ("true", "false"):
        return text == "true"
    if _NUMBER.match(text):
        number = float(text)
        return int(number) if number.is_integer() and not any(c in text for c in ".eE") else number
    return text


SWITCHES = ("translation", "fill_holds")  # processing.smooth's own keywords, not a method's parameters


def parse_variant(spec: str) -> Variant:
    """``"savgol"`` or ``"savgol:window_length=21,polyorder=3"`` (seconds as ``window_length=0.7s``).

    A plugin's method may be named by its import path: ``"package.module:function:param=1"``.

    ``translation=true`` also smooths the root translation, ``fill_holds=true`` first fills held poses (both
    :func:`processing.smoothing.smooth`'s own switches);
    ``tune=0.75`` takes the parameters from a tune result (see :func:`from_tune`).

    The method must be registered; its parameters are checked against each clip when it is applied.
    """
    method, _, rest = spec.partition(":")
    method = method.strip()
    head, _, tail = rest.partition(":")
    if method not in names() and is_import_path(f"{method}:{head.strip()}"):  # "package.module:function[:params]"
        method, rest = f"{method}:{head.strip()}", tail
    get(method)  # unknown method -> ValueError listing the known ones
    params: dict[str, Any] = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, value = item.partition("=")
        if not eq or not key.strip() or not value.strip():
            raise ValueError(f"method spec {spec!r}: {item!r} is not NAME=VALUE")
        if key.strip() in params:
            raise ValueError(f"method spec {spec!r}: parameter {key.strip()!r} is given twice")
        params[key.strip()] = _value(value.strip())
    for key in params:
        if key not in (*SWITCHES, "tune", "strategy"):  # see from_tune
            get(method).param(key)  # unknown parameter -> ValueError listing the method's parameters
    return Variant(label=spec.strip(), method=method, params=params, group="explicit")


def from_tune(variant: Variant, tune_result: Mapping[str, Any] | None) -> Variant:
    """Resolve ``method:tune=W[,strategy=S]`` to the tune result's parameters (others pass through).

    ``W`` is the weight of MPJPE, ``S`` one of ``mean_error`` (default), ``standard_grid``, ``adaptive_grid``.
    """
    params = dict(variant.params)
    if "tune" not in params:
        if "strategy" in params:
            raise ValueError(f"method spec {variant.label!r}: strategy= needs tune=WEIGHT")
        return variant
    if tune_result is None:
        raise ValueError(f"method spec {variant.label!r} asks for tuned parameters but no tune result was given "
                         "(--tune FILE, or run `jitterlab tune`)")
    weight, strategy = params.pop("tune"), params.pop("strategy", "mean_error")
    if not isinstance(weight, int | float) or isinstance(weight, bool):
        raise ValueError(f"method spec {variant.label!r}: tune= must be a weight such as 0.75, got {weight!r}")
    tuned = tuned_params(tune_result, variant.method, weight, str(strategy))
    return Variant(label=f"{variant.label} ({_describe(tuned)})", method=variant.method, params={**tuned, **params},
                   group="tuned")


def _describe(params: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in params.items())


def checkpoints(models_dir: str | Path = "models") -> list[Path]:
    """LSTM checkpoints (``*.pt``) in ``models_dir``, sorted; none if the folder is missing."""
    path = Path(models_dir)
    return sorted(path.glob("*.pt")) if path.is_dir() else []


def suite(tune_result: Mapping[str, Any] | None, lstm_checkpoints: Sequence[Path] = ()) -> dict[str, list[Variant]]:
    """The default comparison, per priority (``mpjpe``, ``aae``), in the thesis's order.

    Thesis methods with the thesis's parameters; when a tune result is given, the thesis's two procedures
    re-run on our training clips and the mean-error search for every tuned method, all at the priority's
    weight; then one LSTM row per checkpoint.
    """
    out: dict[str, list[Variant]] = {}
    for priority, weight in PRIORITY_WEIGHTS.items():
        rows = [
            Variant(f"{m} thesis ({_describe(p)})", m, p, "thesis") for m, p in THESIS_PARAMS[priority].items()
        ]
        if tune_result is not None:
            w = weight_key(weight)
            for strategy, tag in (("standard_grid", "thesis standard grid"), ("adaptive_grid", "thesis adaptive grid")):
                for m in THESIS_PARAMS[priority]:
                    if m in tune_result["results"] and strategy in tune_result["results"][m].get(w, {}):
                        p = tuned_params(tune_result, m, weight, strategy)
                        rows.append(Variant(f"{m} {tag} w={w} ({_describe(p)})", m, p, "thesis-procedure"))
            for m in tune_result["results"]:
                p = tuned_params(tune_result, m, weight, "mean_error")
                rows.append(Variant(f"{m} tuned w={w} ({_describe(p)})", m, p, "tuned"))
        if "lstm" in names():
            for ckpt in lstm_checkpoints:
                rows.append(Variant(f"lstm ({ckpt.name})", "lstm", {"checkpoint": str(ckpt)}, "learned"))
        out[priority] = rows
    return out


def fitting_clips(clips: Sequence[str], variants: Sequence[Variant],
                  tile_seconds: float) -> tuple[list[str], dict[str, str]]:
    """The clips on which every variant's parameters hold, and each other clip with the first that does not.

    Every row of a table must cover the same cases to be comparable, so a clip too short for one method's
    window (four clips of Bandai Namco's dataset-1 have 20 to 31 frames, the thesis's Savitzky-Golay window is 21)
    is left out of all rows, by name, rather than ending the evaluation.

    Parameters
    ----------
    clips : embedded names or paths, as the cases load them
    variants : the variants to be scored
    tile_seconds : as the cases tile looping clips (their length is the tiled one)
    """
    from processing.evaluation.cases import prepare_clip
    from processing.smoothing import resolve

    kept: list[str] = []
    left_out: dict[str, str] = {}
    for clip in clips:
        motion = prepare_clip(clip, tile_seconds)
        for v in variants:
            try:
                params = {k: p for k, p in v.params.items() if k not in SWITCHES}
                resolve(v.method, params, n_frames=motion.n_frames, fps=motion.fps)
            except ValueError as exc:
                left_out[clip] = f"{v.label}: {exc}"
                break
        else:
            kept.append(clip)
    return kept, left_out
