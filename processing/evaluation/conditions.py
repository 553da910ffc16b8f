"""The noise conditions every method is compared on (``docs/results.md``): one list, used by every table.

To add a condition, add an entry to :data:`CONDITIONS` (name -> noise model and parameter overrides); the
noise presets (``processing/models/noise_presets.json``: published estimator errors, calibrated on each clip by
:mod:`processing.noise_presets`) are appended by :func:`conditions` as ``preset NAME``.
"""

from __future__ import annotations

from processing import noise_presets

__all__ = ["CONDITIONS", "conditions"]

# name -> (noise model, parameters): the thesis's final model first (the tables' main condition), then the
# conditions nothing was tuned or trained on alone.
CONDITIONS: dict[str, tuple[str, dict[str, float]]] = {
    "final": ("final", {}),
    "initial": ("initial", {}),
    "dropout": ("dropout", {}),
    "jitter x2": ("final", {"jitter_mean": 0.02, "jitter_sd": 0.02}),
    "distortion sd 0.5": ("final", {"distort_sd": 0.5}),
}


def conditions(presets: bool = True) -> dict[str, tuple[str, dict[str, float | str]]]:
    """:data:`CONDITIONS`, then each noise preset (when its file exists and ``presets``) as ``{"preset": NAME}``:
    ``noise.apply`` calibrates it on each clip."""
    out: dict[str, tuple[str, dict[str, float | str]]] = {k: (m, dict(p)) for k, (m, p) in CONDITIONS.items()}
    if presets and noise_presets.PRESETS_FILE.is_file():
        for name in noise_presets.preset_names():
            out[f"preset {name}"] = ("final", {"preset": name})
    return out
