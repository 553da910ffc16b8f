"""What each change to the thesis's design is worth: the residual model (the previous default), one change undone
at a time.

    python -m research.ablation [--epochs 12]

Every variant trains for the same number of epochs (early stopping on), on the default split's training clips,
and is scored on the validation clips (the default's 5 noise draws); the table is Markdown for
models/README.md. "kept epoch" 0 means no epoch beat the untrained network (for a residual one: its filter).
It takes a few minutes per variant on one core.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from processing.smoothing.lstm.config import ModelConfig
from processing.training.config import TrainConfig
from processing.training.presets import residual_model, residual_train

__all__ = ["VARIANTS", "variants", "main"]

# name -> (changes to the model config, changes to the training config)
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "default": ({}, {}),
    "reads the pose, not only the detail": ({"detail_only": False}, {}),
    "no filter (network alone on the noisy pose)": ({"filters": [], "detail_only": False}, {}),
    "blend of noisy and Gaussian 1, 2, 4 instead of a correction": (
        {"detail_only": False, "residual": False, "blend": True,
         "filters": [{"method": "gaussian", "params": {"sigma": s}} for s in (1.0, 2.0, 4.0)]}, {}),
    "root corrected too": ({"correct_root": True}, {}),
    "axis-angle instead of 6-D": ({"representation": "axis_angle"}, {}),
    # Still a centred window, so it reads some future frames; the fully causal design is the thesis model's row.
    "one-way LSTM instead of bidirectional": ({"bidirectional": False}, {}),
    "96-frame windows": ({"seq_len": 96}, {"stride": 24}),
    "one fixed noise draw": ({}, {"fresh_noise": False}),
    "no augmentation": ({}, {"mirror": False, "yaw": False, "speed": None, "tile_seconds": 0.0}),
    "squared position errors (MSE)": ({}, {"position_loss": "squared", "acc_weight": 4.0, "rotation_weight": 0.1}),
}


def variants(names: Sequence[str], epochs: int) -> list[tuple[str, ModelConfig, TrainConfig]]:
    """The configs of the named variants of the default, each capped at ``epochs``."""
    base_model, base_train = residual_model(), residual_train()
    out = []
    for name in names:
        if name not in VARIANTS:
            raise ValueError(f"unknown variant {name!r}; known: {', '.join(VARIANTS)}")
        model_changes, train_changes = VARIANTS[name]
        model = ModelConfig.from_dict({**base_model.to_dict(), **model_changes})
        out.append((name, model, base_train.replace(epochs=epochs, **train_changes)))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    from processing.training.train import train

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--epochs", type=int, default=12)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS))
    args = parser.parse_args(argv)
    try:
        configs = variants(args.variants, args.epochs)
    except ValueError as exc:
        print(f"ablation: error: {exc}", file=sys.stderr)
        return 2
    print("| variant | MPJPE % of noise | AAE % of noise | epochs | kept epoch | seconds |\n"
          "|---|---:|---:|---:|---:|---:|")
    for name, model, train_cfg in configs:
        r = train(model, train_cfg)
        print(f"| {name} | {r.metrics['mpjpe_left_pct']:.2f} | {r.metrics['aae_left_pct']:.2f} | "
              f"{len(r.history)} | {r.best_epoch} | {r.seconds:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
