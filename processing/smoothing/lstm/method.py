"""The ``"lstm"`` smoothing method: a Motion through a learned smoother (and its post filter, if any).

A model is an ``.onnx`` file (run with onnxruntime, no torch) or a ``.pt`` checkpoint. A ``.pt`` with an
``.onnx`` of the same name beside it (``jitterlab train-lstm`` writes both) runs from the ``.onnx``, so that
a build gives the same bytes with and without torch installed; only a ``.pt`` alone needs torch.
``checkpoint="auto"`` picks the default model of the motion's skeleton (:data:`DEFAULT_MODELS`), a model
trained on the motion's joints (:data:`SKELETON_MODELS`), and the any-skeleton model (:data:`ANY_MODEL`) for
every other skeleton.
"""

from __future__ import annotations

from pathlib import Path

from processing import resources
from processing.motion import Motion
from processing.skeletons import Skeleton
from processing.smoothing.lstm.pipeline import held_filled

__all__ = ["AUTO", "ANY_MODEL", "DEFAULT_MODELS", "SKELETON_MODELS", "smooth_with_checkpoint", "find_checkpoint",
           "resolve_model"]

AUTO = "auto"
# The default learned smoother of each built-in skeleton, shipped as package data (processing/models/README.md),
# kept where it beats the any-skeleton model on that skeleton's validation clips; every other skeleton gets
# ANY_MODEL. The DeepMimic humanoid's ends in the learned spline_prior (CC BY-NC 4.0 through its data);
# deepmimic_lstm.onnx is the same pipeline with the plain GCV spline, on MIT/zlib data only.
DEFAULT_MODELS = {"deepmimic_humanoid": "deepmimic_prior_lstm.onnx", "smpl22": "smpl_lstm.onnx"}
ANY_MODEL = "any_lstm.onnx"
# Any-skeleton networks trained on one file skeleton, which "auto" picks for a motion whose joint names and
# parents are the ones the model records (a BVH file's skeleton has no name of its own): trained, they beat
# ANY_MODEL on that skeleton and lose to it on others (models/README.md).
SKELETON_MODELS = ("bandai_lstm.onnx",)


def find_checkpoint(checkpoint: str | Path) -> Path:
    """The file ``checkpoint`` names: a packaged model's bare name (``"deepmimic_lstm.onnx"``), or a path."""
    return resources.resolve(checkpoint)


def _skeleton_model(skeleton: Skeleton) -> str | None:
    """The first of :data:`SKELETON_MODELS` that records ``skeleton``'s joint names and parents, or None."""
    from processing.smoothing.lstm import runtime
    from processing.smoothing.lstm.pipeline import trained_for

    for name in SKELETON_MODELS:
        if trained_for(runtime.load_cached(find_checkpoint(name)).skeleton, skeleton):
            return name
    return None


def resolve_model(checkpoint: str | Path, skeleton: Skeleton | str) -> Path:
    """The file a ``checkpoint`` parameter names, the ``.onnx`` beside a ``.pt`` where there is one. For
    ``"auto"``: the default of the skeleton's name (:data:`DEFAULT_MODELS`), else, given a Skeleton and not
    only its name, a model of :data:`SKELETON_MODELS` trained on the same joints, else :data:`ANY_MODEL`."""
    if str(checkpoint) == AUTO:
        name = skeleton if isinstance(skeleton, str) else skeleton.name
        found = DEFAULT_MODELS.get(name) or (None if isinstance(skeleton, str) else _skeleton_model(skeleton))
        checkpoint = found or ANY_MODEL
    path = find_checkpoint(checkpoint)
    if path.suffix == ".pt" and path.with_suffix(".onnx").is_file():
        return path.with_suffix(".onnx")
    return path


def smooth_with_checkpoint(motion: Motion, checkpoint: str | Path = AUTO) -> Motion:
    """Smooth ``motion``'s rotations with a learned smoother.

    Parameters
    ----------
    motion : Motion, rotations (T, J, 4), any T >= 1
    checkpoint : ``"auto"``, or the path of an ``.onnx`` or ``.pt`` file from ``jitterlab train-lstm``

    Returns
    -------
    Motion with smoothed rotations (T, J, 4); translation and metadata unchanged, except that a model with
    ``fill_holds`` fills the translation of held frames as it fills their rotations.

    Raises
    ------
    FileNotFoundError : no such model file; ValueError : corrupt file, or one for another skeleton;
    ImportError : a ``.pt`` without its ``.onnx`` where torch is not installed.
    """
    path = resolve_model(checkpoint, motion.skeleton)
    where = f"motion {motion.clip or motion.source or ''}".rstrip()
    if path.suffix == ".onnx":
        from processing.smoothing.lstm import runtime

        model = runtime.load_cached(path)
        model.check_skeleton(motion.skeleton, where=where)
        filled = held_filled(motion, model.model)
        out = filled.replace(rotations=runtime.denoise(model, filled))
        post = model.post_filter
    else:
        try:
            from processing.training.checkpoint import load_cached
            from processing.training.infer import denoise
        except ImportError:
            raise ImportError(f"{path}: a .pt checkpoint without its .onnx needs torch "
                              "(pip install 'jitterlab[train]'), or export it by training again") from None
        ckpt = load_cached(path)
        ckpt.check_skeleton(motion.skeleton, where=where)
        filled = held_filled(motion, ckpt.model)
        out = filled.replace(rotations=denoise(ckpt.net, ckpt.model, filled))
        post = ckpt.post_filter
    if post:
        from processing.smoothing import smooth

        out = smooth(out, post["method"], **post.get("params", {}))
    return out

