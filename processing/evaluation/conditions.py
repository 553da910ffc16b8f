"""The noise conditions every method is compared on (``docs/results.md``): one list, used by every table.

To add a condition, add an entry to :data:`CONDITIONS` (name -> noise model and parameter overrides); the
fitted noise presets (``models/noise_presets.json``, ``jitterlab fit-noise``) are appended by :func:`conditions`
as ``preset NAME``.
"""

from __future__ import annotations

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


def conditions(presets: bool = True) -> dict[str, tuple[str, dict[str, float]]]:
    """:data:`CONDITIONS`, then each fitted noise preset (when its file exists and ``presets``)."""
    out = dict(CONDITIONS)
    if presets:
        try:
            from processing import noise_presets
        except ImportError:  # presets are optional: a checkout without them still has every base condition
            return out
        if noise_presets.PRESETS_FILE.is_file():
            for name in noise_presets.preset_names():
                out[f"preset {name}"] = ("final", noise_presets.preset_params(name))
    return out
