"""A checkpoint's weights under another model config: the same network, what runs around it changed.

    python -m research.swap_config SRC.pt OUT.pt --model '{"run_model": {}}' [--post-filter null]

Writes ``OUT.pt`` and its ``.onnx`` (the same export as training writes) with ``--model``'s keys replacing the
recorded model config's and, when given, ``--post-filter`` (JSON: null or ``{"method": ..., "params": ...}``)
replacing the recorded post filter. Everything else the checkpoint records (training config, skeleton, split,
validation metrics, history) is kept as it was: they describe how the weights were made, and the metrics no
longer describe the new pipeline. For a network whose output does not depend on its weights (the untrained
scale network, whose correction is zero) this is the whole model: how ``processing/models/any_lstm.pt`` got
the run model and the GCV spline in round 17 (models/README.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m research.swap_config", description=__doc__.splitlines()[0])
    parser.add_argument("src", type=Path, help="checkpoint to read (.pt)")
    parser.add_argument("out", type=Path, help="checkpoint to write (.pt; the .onnx beside it too)")
    parser.add_argument("--model", default="{}", help="JSON object: model config keys to replace")
    parser.add_argument("--post-filter", default=None, help="JSON: null or a post filter to replace the recorded one")
    args = parser.parse_args(argv)
    try:
        changes = json.loads(args.model)
        post = json.loads(args.post_filter) if args.post_filter is not None else None
    except json.JSONDecodeError as exc:
        print(f"swap_config: --model and --post-filter must be JSON: {exc}", file=sys.stderr)
        return 2
    if not isinstance(changes, dict):
        print("swap_config: --model must be a JSON object of model config keys", file=sys.stderr)
        return 2
    if args.out.suffix != ".pt" or args.out.resolve() == args.src.resolve():
        print("swap_config: OUT must be a new .pt path, not SRC", file=sys.stderr)
        return 2

    import torch

    from processing.smoothing.lstm.config import ModelConfig
    from processing.training import checkpoint

    try:
        ck = checkpoint.load(args.src)
        model = ModelConfig.from_dict({**ck.model.to_dict(), **changes})
    except (FileNotFoundError, ValueError) as exc:
        print(f"swap_config: {exc}", file=sys.stderr)
        return 2
    payload = torch.load(args.src, weights_only=True)
    payload["model"] = model.to_dict()
    if args.post_filter is not None:
        payload["post_filter"] = post
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(payload, args.out)
    checkpoint.export_again(args.out)
    print(f"wrote {args.out} and {args.out.with_suffix('.onnx')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
