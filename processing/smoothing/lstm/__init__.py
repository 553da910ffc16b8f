"""The LSTM smoother (thesis 3.4) and jitterlab's learned smoother: trained in PyTorch, run with onnxruntime.

Importing this package registers the smoothing method ``"lstm"`` and does not load torch: a model runs from
the ``.onnx`` file that training exports (:mod:`runtime`); torch is imported only to train, or to run a ``.pt``
checkpoint that has no ``.onnx`` beside it::

    processing.smooth(motion, "lstm")                      # the default model of the motion's skeleton
    processing.smooth(motion, "lstm", checkpoint="models/deepmimic_lstm.onnx")

Modules, in the order the data flows: :mod:`config` (what a model is) and :mod:`presets` (the named designs),
:mod:`features` (rotation representations, forward kinematics in torch), :mod:`augment` and :mod:`data`
(training windows), :mod:`smpl_data` (SMPL training motions retargeted from the embedded clips),
:mod:`windows` (cutting and stitching, padding), :mod:`model` and :mod:`perjoint` (the default network),
:mod:`loss`, :mod:`train`, :mod:`checkpoint` and :mod:`export` (the .pt and the .onnx), :mod:`pipeline` (a
network on a clip), :mod:`infer` (torch) and :mod:`runtime` (onnxruntime), :mod:`method` (the registered
method), :mod:`evaluation` (% of noise left), :mod:`grid` (the thesis's hyperparameter search), :mod:`compare`
(the results table) and :mod:`ablation` (what each design choice is worth). models/README.md gives the
results.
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
                  help="'auto' (the skeleton's default model), or an .onnx or .pt file written by "
                       "`jitterlab train-lstm`; relative paths also looked up in the project"),),
    apply=smooth_with_checkpoint,
    causal=False,
))
