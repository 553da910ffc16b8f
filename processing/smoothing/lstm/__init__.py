"""The LSTM smoother (thesis 3.4) and jitterlab's learned smoother: trained in PyTorch, run with onnxruntime.

Importing this package registers the smoothing method ``"lstm"`` and does not load torch: a model runs from
the ``.onnx`` file that training exports (:mod:`runtime`); torch is imported only to train, or to run a ``.pt``
checkpoint that has no ``.onnx`` beside it::

    processing.smooth(motion, "lstm")                      # the default model of the motion's skeleton
    processing.smooth(motion, "lstm", checkpoint="deepmimic_lstm.onnx")  # a shipped model, or any path

Modules (numpy, scipy and onnxruntime; no torch): :mod:`config` (what a model is), :mod:`features` (rotation
representations), :mod:`inputs` (what a network reads), :mod:`windows` (cutting and stitching, padding),
:mod:`destep` and :mod:`descale` (run removal), :mod:`pipeline` (a network on a clip), :mod:`runtime`
(onnxruntime), :mod:`method` (the registered method). Training is :mod:`processing.training`; the scripts that
measure the models are in ``research/``, their results in models/README.md.
"""

from __future__ import annotations

from processing.smoothing.lstm.method import AUTO, smooth_with_checkpoint
from processing.smoothing.registry import Method, Param, register

__all__ = ["smooth_with_checkpoint", "DEFAULT_CHECKPOINT"]

DEFAULT_CHECKPOINT = AUTO

register(Method(
    name="lstm",
    summary="learned denoiser (thesis 3.4; by default jitterlab's per-joint model for the motion's skeleton)",
    params=(Param("checkpoint", str, default=DEFAULT_CHECKPOINT, unit="path",
                  help="'auto' (the skeleton's default model), a shipped model's file name (deepmimic_lstm.onnx, "
                       "smpl_lstm.onnx), or an .onnx or .pt file written by `jitterlab train-lstm` (in a survey "
                       "config, relative to the config's folder)"),),
    apply=smooth_with_checkpoint,
    causal=False,
))
