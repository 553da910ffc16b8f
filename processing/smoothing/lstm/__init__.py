"""The LSTM smoother (thesis 3.4) and jitterlab's learned smoother, in PyTorch.

Importing this package loads torch and registers the smoothing method ``"lstm"``::

    processing.smooth(motion, "lstm", checkpoint="models/deepmimic_lstm.pt")

Modules, in the order the data flows: :mod:`config` (what a model is, the presets), :mod:`features` (rotation
representations, forward kinematics in torch), :mod:`augment` and :mod:`data` (training windows),
:mod:`windows` (cutting and stitching, padding), :mod:`model` and :mod:`perjoint` (the default network),
:mod:`loss`, :mod:`train`, :mod:`checkpoint`, :mod:`infer`, :mod:`method` (the registered method),
:mod:`evaluation` (% of noise left), :mod:`grid` (the thesis's hyperparameter search), :mod:`compare` (the
results table) and :mod:`ablation` (what each design choice is worth). models/README.md gives the results.
"""

from __future__ import annotations

from processing.smoothing.lstm.method import smooth_with_checkpoint
from processing.smoothing.registry import Method, Param, register

__all__ = ["smooth_with_checkpoint", "DEFAULT_CHECKPOINT"]

DEFAULT_CHECKPOINT = "models/deepmimic_lstm.pt"

register(Method(
    name="lstm",
    summary="learned LSTM denoiser from a checkpoint (thesis 3.4; jitterlab's per-joint model by default)",
    params=(Param("checkpoint", str, default=DEFAULT_CHECKPOINT, unit="path",
                  help="a .pt file written by `jitterlab train-lstm`; relative paths also looked up in the project"),),
    apply=smooth_with_checkpoint,
    causal=False,
))
