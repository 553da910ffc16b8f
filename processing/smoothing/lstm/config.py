"""What a model is, as a pydantic model that a checkpoint stores as plain dicts.

Checkpoints are read with ``torch.load(weights_only=True)``, which accepts tensors, numbers, strings, lists and
dicts only; so every config here round-trips through :meth:`to_dict` / ``from_dict`` and holds nothing else.
The models are frozen, forbid unknown keys and take values strictly (no "5" for 5, no true for 1), like the
survey schema; ``from_dict`` turns a validation error into one line naming the key. The named designs built
from them are in :mod:`processing.training.presets`.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from processing.smoothing.lstm.features import width

__all__ = ["ModelConfig", "StrictConfig", "WINDOWS", "JOINTS", "KERNEL", "check_float", "check_int"]

# "causal": the window ends at the predicted frame and only its last frame is used (the thesis, 3.4.2).
# "centred": every frame of the window is predicted; inference keeps the middle half of overlapping windows (for
# a convolutional network, the middle of long windows with its reach as margin: ModelConfig.context).
WINDOWS = ("causal", "centred")
# How a scale network tells joints apart: a learned embedding (one skeleton) or measured geometry (any).
JOINTS = ("embedding", "geometry")
# Kernel width of the dilated convolutions (processing.training.perjoint): here, torch-free, because inference
# cuts a convolutional network's windows by its receptive field (ModelConfig.context).
KERNEL = 5

class StrictConfig(BaseModel):
    """Frozen, strict, no unknown keys; plain-dict round trip."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True)

    def to_dict(self) -> dict[str, Any]:
        return self.model_dump()

    @classmethod
    def _parse(cls, data: Any, where: str) -> Any:
        if not isinstance(data, dict):
            raise ValueError(f"{where} must be a mapping, got {type(data).__name__}")
        unknown = sorted(set(data) - set(cls.model_fields))
        if unknown:
            raise ValueError(f"{where} has unknown key(s) {unknown}; known keys are {sorted(cls.model_fields)}")
        try:
            return cls(**data)
        except ValidationError as exc:
            first = exc.errors()[0]
            loc = ".".join(str(part) for part in first["loc"])
            message = first["msg"].removeprefix("Value error, ")
            raise ValueError(f"{where}: {loc + ': ' if loc else ''}{message}") from None


def check_int(name: str, value: Any, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")


def check_float(name: str, value: Any, low: float, high: float | None = None) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and value >= low
    if not ok or (high is not None and value > high):
        bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be a number {bound}, got {value!r}")


class ModelConfig(StrictConfig):
    """The network and its input/output.

    Attributes
    ----------
    representation : "axis_angle" (thesis) or "rot6d" (continuous 6-D).
    hidden_size, num_layers : LSTM size (thesis: 330 and 2).
    bidirectional : read the window both ways (needs ``window="centred"``).
    residual : predict a correction to the last input block (the noisy pose, or the last filter's output).
    blend : predict, per frame and joint, softmax weights over the input blocks and output their weighted
        mean: a learned, locally adaptive choice between the noisy pose and its filtered versions, which can
        never leave the span of its inputs (so it cannot invent poses on motions unlike its training data).
    window : "causal" or "centred", see ``WINDOWS``.
    seq_len : frames per window.
    dropout : between LSTM layers, training only.
    detail_only : the LSTM reads only the noisy pose minus the last filter's output (the detail the filter
        removed), not the pose itself, so it cannot memorise the few training clips' poses and must learn the
        noise's structure instead. Needs a filter.
    correct_root : let the network change the root's rotation. Off, the root comes from the last input block
        unchanged: a root error moves every joint, and on clips unlike the training data a learned root
        correction cost more MPJPE than it saved (models/README.md).
    filters : [{"method": name, "params": {...}}, ...]: smoothing methods whose outputs are fed to the network
        as further input blocks after the noisy pose. An untrained residual network is then the last filter,
        an untrained blending one mostly the first, and training learns what the filters get wrong.
    per_joint : one bidirectional LSTM with weights shared by all joints, reading each joint's own axis-angle
        channels and correcting the last filter's output by a scale and an offset
        (:mod:`processing.training.perjoint`). Needs a 3-number representation ("axis_angle", "rotvec" or
        "rotvec_aligned"), a filter, a centred window and ``bidirectional``; ``residual``, ``blend`` and
        ``detail_only`` do not apply.
    heading_frame : the network sees (and corrects) the root's rotation relative to the noisy clip's mean heading
        (``processing.noise.clip_heading``), which is turned back afterwards; the noise acts in that frame too,
        so the network's input does not depend on the direction the clip faces.
    temporal : how the per-joint network reads a joint's sequence: "lstm" (bidirectional, ``num_layers`` x
        ``hidden_size``) or "conv" (``num_layers`` residual blocks of dilated convolutions, ``hidden_size``
        channels). Read only with ``per_joint``.
    destep : None, or the parameters of :func:`processing.smoothing.lstm.destep.destep` (``{}`` for its
        defaults): the filters then run on the noisy pose with its detected distortion runs divided out, so an
        untrained network is run removal followed by its filter. Used only with ``filters``.
    target : "pose" (the network outputs rotation features) or "scale" (:mod:`processing.training.scalenet`:
        it outputs each joint's distortion log-factor, which is divided out before ``filters`` smooth the pose;
        needs ``destep``, a centred window and ``per_joint=False``; ``hidden_size`` channels, ``num_layers``
        blocks; the root keeps the hand-made factor unless ``correct_root``).
    min_correction : with ``target="scale"``, corrections of the log-factor smaller than this are dropped at
        inference (chosen on the training and validation splits).
    root_fade : with ``target="scale"`` and ``correct_root``, None or (low, high) radians: the network's root
        correction fades linearly to the hand-made factor as the root's angle in the heading frame goes from
        ``low`` to ``high`` (:func:`processing.smoothing.lstm.descale.fade_root`): near pi its rotation vector
        folds, and a clip that turns far from its mean heading (a spin, a cartwheel) gets wrong corrections there.
    run_model : with ``destep``, None or the parameters of
        :class:`processing.smoothing.lstm.runmodel.RunModelParams` (``{}`` for its defaults): how the runs are
        found, for a scale network's level channel (which it corrects) or, with ``target="pose"``, for the
        filters' input. None: the hand-made run removal (pairs of clear edges,
        :func:`processing.smoothing.lstm.destep.run_levels`); a dict: the posterior mean of the noise's own
        Markov model of runs (:func:`processing.smoothing.lstm.runmodel.run_posterior`).
    fill_holds : held poses (frames equal to the one before them in every number: a tracker that lost its
        subject) are filled by interpolation before anything else (:func:`processing.smoothing.holds.fill_holds`),
        the translation's too; the shipped defaults since round 18.
    joints : with ``target="scale"``, how the shared network tells joints apart: ``"embedding"`` (a learned
        vector per joint index: one skeleton only) or ``"geometry"`` (numbers measured on the bones,
        :mod:`processing.smoothing.lstm.geometry`: any skeleton; the network reads one joint's sequence at a
        time, so its input is (N * J, L, INPUTS + GEOMETRY) whatever the skeleton).
    """

    representation: str = "axis_angle"
    hidden_size: int = 330
    num_layers: int = 2
    bidirectional: bool = False
    residual: bool = False
    blend: bool = False
    correct_root: bool = True
    detail_only: bool = False
    window: str = "causal"
    seq_len: int = 5
    dropout: float = 0.0
    filters: list[dict[str, Any]] = Field(default_factory=list)
    per_joint: bool = False
    heading_frame: bool = False
    temporal: str = "lstm"
    destep: dict[str, float] | None = None
    target: str = "pose"
    min_correction: float = 0.0
    root_fade: list[float] | None = None
    joints: str = "embedding"
    run_model: dict[str, int | float] | None = None
    fill_holds: bool = False

    @model_validator(mode="after")
    def _check(self) -> ModelConfig:
        width(self.representation)
        if self.target not in ("pose", "scale"):
            raise ValueError(f"target must be 'pose' or 'scale', got {self.target!r}")
        check_float("min_correction", self.min_correction, 0.0, 1.0)
        if self.root_fade is not None and not (len(self.root_fade) == 2
                                               and 0.0 <= self.root_fade[0] < self.root_fade[1] <= math.pi):
            raise ValueError("root_fade must be (low, high) radians with 0 <= low < high <= pi (3.1416), "
                             f"got {self.root_fade!r}")
        if self.root_fade is not None and (self.target != "scale" or not self.correct_root):
            raise ValueError("root_fade needs target='scale' and correct_root=True (it fades the root's correction); "
                             "with correct_root=False set root_fade to null")
        if self.joints not in JOINTS:
            raise ValueError(f"joints must be one of {list(JOINTS)}, got {self.joints!r}")
        if self.joints == "geometry" and self.target != "scale":
            raise ValueError("joints='geometry' needs target='scale' (the any-skeleton network is a scale network)")
        if self.target == "scale" and (self.destep is None or self.window != "centred" or self.per_joint):
            raise ValueError("target='scale' needs destep, window='centred' and per_joint=False")
        if self.per_joint and (self.representation == "rot6d" or not self.filters or self.window != "centred"
                               or not self.bidirectional or self.residual or self.blend or self.detail_only):
            raise ValueError("per_joint=True needs representation 'axis_angle', 'rotvec' or 'rotvec_aligned', at least "
                             "one filter, "
                             "window='centred' and bidirectional=True, and excludes residual, blend and detail_only")
        if self.temporal not in ("lstm", "conv"):
            raise ValueError(f"temporal must be 'lstm' or 'conv', got {self.temporal!r}")
        if self.destep is not None:
            from processing.smoothing.lstm.destep import DestepParams

            DestepParams.from_dict(self.destep)
        if self.run_model is not None:
            if self.destep is None:
                raise ValueError("run_model needs destep (it finds the runs that destep's outlier replacement "
                                 "prepares, for a scale network's level channel or the filters' input)")
            from processing.smoothing.lstm.runmodel import RunModelParams

            RunModelParams.from_dict(self.run_model)
        if not isinstance(self.filters, list) or not all(
            isinstance(f, dict) and isinstance(f.get("method"), str) and isinstance(f.get("params", {}), dict)
            for f in self.filters
        ):
            raise ValueError(f"filters must be a list of {{'method': name, 'params': {{...}}}}, got {self.filters!r}")
        if self.detail_only and not self.filters:
            raise ValueError("detail_only=True needs at least one filter (the detail is noisy minus filtered)")
        if self.blend and (self.residual or not self.filters):
            raise ValueError("blend=True needs at least one filter and excludes residual=True")
        check_int("hidden_size", self.hidden_size, 1)
        check_int("num_layers", self.num_layers, 1)
        check_int("seq_len", self.seq_len, 1)
        check_float("dropout", self.dropout, 0.0, 0.9)
        if self.window not in WINDOWS:
            raise ValueError(f"window must be one of {list(WINDOWS)}, got {self.window!r}")
        if self.bidirectional and self.window == "causal":
            raise ValueError("bidirectional=True needs window='centred': a causal window has no future to read")
        if self.window == "centred" and self.seq_len < 4:
            raise ValueError(f"seq_len must be >= 4 for a centred window, got {self.seq_len}")
        return self

    @property
    def feature_width(self) -> int:
        return width(self.representation)

    def input_width(self, n_joints: int) -> int:
        """Numbers per frame in the network's input for a skeleton of ``n_joints`` joints."""
        if self.target == "scale":
            from processing.smoothing.lstm.descale import INPUTS
            from processing.smoothing.lstm.geometry import GEOMETRY

            return INPUTS + GEOMETRY if self.any_skeleton else n_joints * INPUTS
        return n_joints * self.feature_width * self.input_copies

    @property
    def context(self) -> int | None:
        """Frames each side of a frame that a convolutional network's output there can depend on, None for an LSTM.

        The dilated stack (kernel :data:`KERNEL`, dilations 1, 2, 4, ...) reaches ``(KERNEL // 2) (2^n - 1)``
        frames each way; one more because the per-joint network's frame-to-frame step reads the frame before.
        Inference gives such a network long windows with this margin (:func:`windows.cut_context`), so that
        each prediction is the one of the whole clip in one sequence: no window edge inside its reach.
        """
        if self.target == "scale" or (self.per_joint and self.temporal == "conv"):
            return (KERNEL // 2) * (2 ** self.num_layers - 1) + 1
        return None

    @property
    def any_skeleton(self) -> bool:
        """The network reads joints by their geometry, so it runs on any skeleton."""
        return self.joints == "geometry"

    @property
    def input_copies(self) -> int:
        """Feature blocks per frame in the network's input: the noisy pose, then one per filter."""
        return 1 + len(self.filters)

    @classmethod
    def from_dict(cls, data: Any, where: str = "model config") -> ModelConfig:
        return cls._parse(data, where)
