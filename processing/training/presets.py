"""The named presets: the model, training and post filter of each design jitterlab ships or has shipped.

``jitterlab train-lstm --preset NAME`` trains one; models/README.md gives what each is and its figures. The
schema they fill is :mod:`processing.smoothing.lstm.config`.
"""

from __future__ import annotations

from typing import Any

from processing.smoothing.lstm.config import ModelConfig
from processing.training.config import TrainConfig

__all__ = [
    "DEFAULT_POST_FILTER", "PERJOINT_POST_FILTER", "GCV_FILTERS", "NOISE_MIX", "PRESETS", "thesis_model",
    "default_model", "default_train", "scale_model", "scale_train", "perjoint_model", "perjoint_train",
    "residual_model", "residual_train", "any_model", "any_train", "preset",
]

# The hybrid (thesis 5.2.6): the network's output goes through this filter, chosen on the validation split's
# MPJPE % + AAE % (clips tiled to 5 s, noise seeds 0-4) among none and Butterworth 2.5, 3, 3.8, 4.5 and 6 Hz;
# see models/README.md. The previous per-joint default used 4.5 Hz, chosen the same way.
DEFAULT_POST_FILTER: dict[str, Any] | None = {"method": "butterworth", "params": {"cutoff": 6.0}}
PERJOINT_POST_FILTER: dict[str, Any] | None = {"method": "butterworth", "params": {"cutoff": 4.5}}
# The DeepMimic and SMPL defaults' filter after their run removal (models/README.md, "The GCV spline"): each channel's
# smoothing chosen by generalised cross-validation with a degree of freedom charged twice (gamma 2, chosen on
# the training and validation clips among 1.2 to 2.5 and against the Gaussian + Butterworth it replaces).
GCV_FILTERS: tuple[dict[str, Any], ...] = ({"method": "spline_gcv", "params": {"gamma": 2.0}},)


def thesis_model(seq_len: int = 5) -> ModelConfig:
    """The thesis's network (3.4.2): causal, axis-angle, 2 x 330, the last frame of ``seq_len`` predicted."""
    return ModelConfig(seq_len=seq_len)


def residual_model() -> ModelConfig:
    """The previous default: a bidirectional LSTM on 6-D rotations correcting a Gaussian-filtered copy of its input.

    The LSTM reads the detail the Gaussian filter (sigma 2 frames) removed, noisy minus filtered, and outputs a
    correction added to the filtered pose (the root excepted). Centred 32-frame windows, 2 x 64 hidden units
    each way (about 200 000 weights, under 1 MB). Kept for :mod:`research.ablation`.
    """
    return ModelConfig(representation="rot6d", hidden_size=64, num_layers=2, bidirectional=True,
                       residual=True, window="centred", seq_len=32, correct_root=False, detail_only=True,
                       filters=[{"method": "gaussian", "params": {"sigma": 2.0}}])


def residual_train(seed: int = 0) -> TrainConfig:
    """Training for :func:`residual_model`: fresh noise, every augmentation, a loss on joint positions.

    The position terms are the mean joint distance and acceleration-error length (what MPJPE and AAE measure),
    with ``acc_weight`` 1.5 because the noise's AAE is about 1.5 times smaller than its MPJPE in mm, so both
    "% of noise left" count alike. The kept epoch is the one best on MPJPE % + AAE % over 5 validation draws.
    """
    return TrainConfig(fresh_noise=True, noise_copies=2, validation_copies=5, mirror=True, yaw=True, speed=[0.5, 2.5],
                       tile_seconds=8.0, acc_weight=1.5, position_weight=1.0, rotation_weight=0.01,
                       position_loss="euclidean",
                       epochs=30, patience=8, select="metrics", batch_size=32, lr=1e-3, stride=8, seed=seed)


def perjoint_model() -> ModelConfig:
    """The previous default: the per-joint network (:mod:`processing.training.perjoint`).

    One bidirectional 2 x 32 LSTM, shared by all joints, reads each joint's unwrapped rotation vector (the
    ``"rotvec"`` representation) and the detail a Gaussian filter (sigma 2 frames) removed, over centred
    64-frame windows, and corrects the filtered rotation by a scale and an offset; the root is the filter's.
    About 38 000 weights. The choice and its figures are in models/README.md.
    """
    return ModelConfig(representation="rotvec", hidden_size=32, num_layers=2, bidirectional=True,
                       window="centred", seq_len=64, correct_root=False, per_joint=True,
                       filters=[{"method": "gaussian", "params": {"sigma": 2.0}}])


def perjoint_train(seed: int = 0) -> TrainConfig:
    """Training for :func:`perjoint_model`: :func:`residual_train` with smaller batches, denser windows, 10 epochs.

    Windows every 4 frames in batches of 16 give the shared network more Adam steps per epoch; 10 epochs keep
    it within about 2.5 minutes on an idle 2-core machine.
    """
    return residual_train(seed).replace(epochs=10, batch_size=16, stride=4)


# The training noise of the default: the final model (twice, as it is the target), jitter twice as strong,
# distortion sd 0.5, the initial model and lost frames; each training pair draws one.
NOISE_MIX: list[dict[str, Any]] = [
    {"model": "final", "params": {}},
    {"model": "final", "params": {}},
    {"model": "final", "params": {"jitter_mean": 0.02, "jitter_sd": 0.02}},
    {"model": "final", "params": {"distort_sd": 0.5}},
    {"model": "initial", "params": {}},
    {"model": "dropout", "params": {}},
]


def default_model() -> ModelConfig:
    """The SMPL default (preset ``"smpl"``) and the previous DeepMimic one (``"conv"``): run removal, a Gaussian
    filter, and a per-joint network correcting both.

    The noisy pose has its detected distortion runs divided out (:mod:`processing.smoothing.lstm.destep`) and
    is filtered by a Gaussian (sigma 2 frames); a per-joint network (weights shared by all joints, five residual
    blocks of dilated convolutions, 32 channels, a 125-frame receptive field, :mod:`perjoint`) reads each joint's
    noisy and filtered ``"rotvec_aligned"`` vectors (a flipped frame does not leave the angle past pi) over
    centred 96-frame windows and corrects the filtered one by a scale and an offset per frame; the root is
    corrected too, in the clip's heading frame. The run removal's thresholds are written out (the defaults of
    :class:`processing.smoothing.lstm.destep.DestepParams`), so that a checkpoint keeps them. About 26 000
    weights. The untrained network is run removal plus
    the Gaussian; training keeps an epoch only where it beats that on the validation clips.
    """
    from processing.smoothing.lstm.destep import DestepParams

    return ModelConfig(representation="rotvec_aligned", hidden_size=32, num_layers=5, bidirectional=True,
                       window="centred", seq_len=96, correct_root=True, per_joint=True, heading_frame=True,
                       temporal="conv", destep=DestepParams().to_dict(),
                       filters=[{"method": "gaussian", "params": {"sigma": 2.0}}])


def default_train(seed: int = 0, clips: tuple[list[str], list[str]] | None = None) -> TrainConfig:
    """Training for :func:`default_model`: :func:`perjoint_train` on :data:`NOISE_MIX`, windows every 8 frames,
    learning rate 3e-4, at most 10 epochs (within 15 minutes on the shared 2-core machine, one torch thread).

    ``clips`` = (training, validation) clip names; None is the embedded clips' default split.
    """
    train = perjoint_train(seed).replace(noise_mix=[dict(n) for n in NOISE_MIX], stride=8, epochs=10, patience=4,
                                         lr=3e-4)
    if clips is not None:
        train = train.replace(train_clips=list(clips[0]), validation_clips=list(clips[1]))
    return train


def scale_model() -> ModelConfig:
    """jitterlab's DeepMimic default (preset ``"default"``), run removal by the noise's own model of runs and a
    learned correction: each joint's log-factor is the posterior mean of the run model
    (:mod:`processing.smoothing.lstm.runmodel`, forward-backward over the noise's Markov chain of runs; its
    parameters written out so that a checkpoint keeps them), which a scale network
    (:mod:`processing.training.scalenet`, 5 blocks of 32 channels, centred 128-frame windows, about 21 000
    weights) corrects where the correction is at least 0.2, the root's fading out between 2.0 and 2.5 rad from
    the clip's mean heading; the pose, runs divided out, is then smoothed by :data:`GCV_FILTERS` (a smoothing
    spline per channel, its smoothing chosen by GCV), with no post filter (:func:`preset`). Held poses are
    filled first (``fill_holds``, round 18)."""
    from processing.smoothing.lstm.destep import DestepParams
    from processing.smoothing.lstm.runmodel import RunModelParams

    return ModelConfig(target="scale", min_correction=0.2, hidden_size=32, num_layers=5, window="centred", seq_len=128,
                       correct_root=True, root_fade=[2.0, 2.5], heading_frame=True, destep=DestepParams().to_dict(),
                       run_model=RunModelParams().to_dict(), filters=[dict(f) for f in GCV_FILTERS], fill_holds=True)


def scale_train(seed: int = 0, clips: tuple[list[str], list[str]] | None = None) -> TrainConfig:
    """Training for :func:`scale_model`: 64 fresh noisy copies of every training clip per epoch from
    :data:`NOISE_MIX` (mirrored, turned, played 0.6 to 1.8 times as fast, tiled to 6 s), windows every 64 frames
    in batches of 4 (each window is one sequence per joint), Adam from 2e-3 on a cosine schedule over 8 epochs;
    the epoch kept is the best on the validation clips' MPJPE % + AAE % (10 draws; 5 until round 17, when
    an epoch 0.12 points better on 5 draws was worse on AAE over 10 seeds) through the whole smoother, the
    untrained network (the run model alone) included."""
    train = TrainConfig(noise_mix=[dict(n) for n in NOISE_MIX], fresh_noise=True, noise_copies=64,
                        validation_copies=10, mirror=True, yaw=True, speed=[0.6, 1.8], tile_seconds=6.0, epochs=8,
                        patience=8, select="metrics", batch_size=4, lr=2e-3, stride=64, seed=seed)
    if clips is not None:
        train = train.replace(train_clips=list(clips[0]), validation_clips=list(clips[1]))
    return train


def any_model() -> ModelConfig:
    """The any-skeleton model (preset ``"any"``): :func:`scale_model` with the joint embedding replaced by each
    joint's measured geometry (``joints="geometry"``, :mod:`processing.smoothing.lstm.geometry`), so that one
    network runs on every skeleton, and corrections applied from 0.4 (not 0.2): chosen on the validation
    criterion among 0.2 to 0.5 with the weights of a training run (models/README.md), as a smaller correction
    gained a little on the motion-capture clips and lost more on the other skeletons. Like the DeepMimic
    default it fills held poses, finds the runs with the run model and smooths with :data:`GCV_FILTERS`, no
    post filter (since round 18; before, the hand-made pairs, a Gaussian of 2 frames and
    :data:`DEFAULT_POST_FILTER`). ``bandai_lstm`` is this model trained on Bandai Namco dataset-2, ``any_lstm``
    the same network untrained (models/README.md)."""
    return ModelConfig.from_dict({**scale_model().to_dict(), "joints": "geometry", "min_correction": 0.4})


def any_train(seed: int = 0) -> TrainConfig:
    """Training for :func:`any_model` (:mod:`processing.training.train_any`): the embedded clips' training split
    and its SMPL retargets (validation: their validation splits), plus the clips of ``train-lstm --clips DIR``
    (Bandai Namco dataset-2 for ``bandai_lstm``, split by ``research/bandai_dataset2_split.json``); per
    epoch 100 of the folder's clips once each, 32 copies of every embedded clip and 16 of every retarget, from
    :data:`NOISE_MIX` (mirrored, turned; the embedded clips tiled to 6 s and played 0.6 to 1.8 times as fast),
    windows every 64 frames, one sequence per joint, batches of 64 sequences, Adam from 5e-4 on a cosine over 8
    epochs; validation: 3 draws of each embedded clip and retarget, one of each folder clip. The embedded
    clips' 32 copies (16 per retarget) and the learning rate are what kept the folder's clips from pulling the
    network away from the DeepMimic and SMPL validation clips (with 8 copies no epoch beat the untrained
    network); on a skeleton it never saw it still does worse than untrained (models/README.md), so the network
    this trains ships as ``bandai_lstm``, for the folder's skeleton."""
    from processing.splits import default_split
    from processing.training.smpl_data import smpl_split

    split, smpl = default_split(), smpl_split()
    return TrainConfig(noise_mix=[dict(n) for n in NOISE_MIX], fresh_noise=True, noise_copies=32,
                       validation_copies=3, mirror=True, yaw=True, speed=[0.6, 1.8], tile_seconds=6.0, epochs=8,
                       patience=8, select="metrics", batch_size=64, lr=5e-4, stride=64, seed=seed,
                       clips_per_epoch=100, train_clips=[*split["train"], *smpl["train"]],
                       validation_clips=[*split["validation"], *smpl["validation"]])


PRESETS = ("default", "smpl", "any", "conv", "perjoint", "thesis")


def preset(name: str) -> tuple[ModelConfig, TrainConfig, dict[str, Any] | None]:
    """(model, training, post filter) of a named preset.

    ``"default"``: the DeepMimic default, the run model and the learned run removal (:func:`scale_model`);
    ``"smpl"``: the SMPL default, :func:`default_model` with its runs found by the run model
    (``run_model``, round 17) and held poses filled (``fill_holds``, round 18) on the embedded clips
    retargeted to SMPL (:mod:`processing.training.smpl_data`;
    the learned run removal trained so failed on the BEDLAM clip, models/README.md); ``"any"``: the
    any-skeleton model (:func:`any_model`), what ``"lstm"`` runs on a skeleton without a default of its own;
    ``"conv"``: the previous DeepMimic default (:func:`default_model`, a per-joint network correcting the pose,
    which never beat its untrained state); ``"perjoint"``: the one before; ``"thesis"``: the thesis's network
    (3.4). ``"default"``, ``"smpl"`` and ``"any"`` smooth with :data:`GCV_FILTERS` and have no post
    filter; ``"conv"`` ends with :data:`DEFAULT_POST_FILTER`, ``"perjoint"`` with
    :data:`PERJOINT_POST_FILTER`, ``"thesis"`` with none.
    """
    if name == "default":
        return scale_model(), scale_train(), None
    if name == "smpl":
        from processing.training.smpl_data import smpl_split

        split = smpl_split()
        from processing.smoothing.lstm.runmodel import RunModelParams

        model = ModelConfig.from_dict({**default_model().to_dict(), "filters": [dict(f) for f in GCV_FILTERS],
                                       "run_model": RunModelParams().to_dict(), "fill_holds": True})
        return model, default_train(clips=(split["train"], split["validation"])), None
    if name == "any":
        return any_model(), any_train(), None
    if name == "conv":
        return default_model(), default_train(), DEFAULT_POST_FILTER
    if name == "perjoint":
        return perjoint_model(), perjoint_train(), PERJOINT_POST_FILTER
    if name == "thesis":
        return thesis_model(), TrainConfig(), None
    raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {name!r}")
