"""Training jitterlab's learned smoothers in PyTorch, and exporting them to the ONNX files inference runs.

Nothing in :mod:`processing.smoothing` imports this package, except a ``.pt`` checkpoint run without its ``.onnx``
(:func:`processing.smoothing.lstm.method.smooth_with_checkpoint`, which then needs torch). Modules, in the order
the data flows: :mod:`config` (how a model is trained) and :mod:`presets` (the named designs), :mod:`augment`,
:mod:`data` and :mod:`shards` (training windows), :mod:`smpl_data` (SMPL training motions retargeted from the
embedded clips), :mod:`model`, :mod:`perjoint` and :mod:`scalenet` (the networks), :mod:`kinematics` and
:mod:`loss`, :mod:`scale_targets` (the scale network's exact target), :mod:`epochs` (what both loops share),
:mod:`train` and :mod:`train_scale` (the loops), :mod:`checkpoint` and :mod:`export` (the .pt and the .onnx),
:mod:`infer` (a torch network on a clip), :mod:`evaluation` (% of noise left), :mod:`grid` (the thesis's
hyperparameter search, ``jitterlab train-lstm --grid``). ``research/`` holds the scripts that measure the results.
"""
