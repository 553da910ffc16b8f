"""Motion: local joint rotations and a root translation over time, and forward kinematics."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from processing import rotations as rot
from processing.skeletons import Skeleton

__all__ = ["FK_BLOCK_FRAMES", "Motion", "forward_kinematics", "forward_kinematics_batch", "world_rotations"]

_UNIT_TOLERANCE = 1e-6


# Frames per block of forward kinematics: every frame is independent, and blocks of this size stay in the
# CPU's cache (measured: 3.0 to 3.4 us a frame of 22 joints up to this size, 4.4 us at 9,600 frames).
FK_BLOCK_FRAMES = 2048


@functools.cache
def _fk_plan(skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray, list[tuple[np.ndarray, ...]]]:
    """What the forward kinematics of ``skeleton`` computes, depth by depth (cached per skeleton).

    Returns the joints that have children (only their rotation matrices are needed: a leaf's position takes
    its parent's rotation), each joint's row among them (-1 for a leaf), and per depth d >= 1 the joints ``js``
    at d, their parents ``ps``, the rows ``inner`` of those among ``js`` that have children, and their rows.
    """
    parents = skeleton.parents
    has_children = np.zeros(skeleton.n_joints, dtype=bool)
    has_children[parents[parents >= 0]] = True
    needed = np.flatnonzero(has_children)
    row = np.full(skeleton.n_joints, -1)
    row[needed] = np.arange(len(needed))
    levels: list[tuple[np.ndarray, ...]] = []
    for d in range(1, int(skeleton.depth.max()) + 1):
        js = np.flatnonzero(skeleton.depth == d)
        inner = np.flatnonzero(has_children[js])
        levels.append((js, parents[js], inner, row[js[inner]], row[parents[js]]))
    return needed, row, levels


def _matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (K, 3, 3, N) of quaternions (K, 4, N): bit for bit scipy's ``from_quat().as_matrix()``
    (which normalises first), computed on the joint-major layout instead of one (3, 3) at a time."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    m = np.empty((q.shape[0], 3, 3, q.shape[2]))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2] = x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = 2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)
    m[:, 2, 0], m[:, 2, 1], m[:, 2, 2] = 2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2
    return m


def _fk_block(skeleton: Skeleton, rotations: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Forward kinematics of (N, J, 4) rotations in a joint-major layout: (K, 3, 3, N) matrices of the K joints
    that have children, so that every step is one operation over all N frames of some joints (long inner
    loops) rather than over axes of 3; leaves need no rotation matrix at all."""
    n, n_joints = rotations.shape[:2]
    needed, row, levels = _fk_plan(skeleton)
    local = _matrices(np.ascontiguousarray(rotations[:, needed].transpose(1, 2, 0)))  # (K, 3, 3, N)
    world = np.empty_like(local)
    positions = np.empty((n_joints, 3, n))
    if row[0] >= 0:
        world[row[0]] = local[row[0]]
    positions[0] = translation.T
    for js, ps, inner, rows, prow in levels:
        pw = world[prow]  # (k, 3, 3, N): the parents' world rotations
        if len(inner):
            pi, lj = pw[inner], local[rows]
            # Each entry of the 3x3 product: its three products summed in index order.
            world[rows] = pi[:, :, 0:1] * lj[:, 0:1] + pi[:, :, 1:2] * lj[:, 1:2] + pi[:, :, 2:3] * lj[:, 2:3]
        o = skeleton.offsets[js][:, None, :, None]  # (k, 1, 3, 1)
        positions[js] = positions[ps] + (pw[:, :, 0] * o[:, :, 0] + pw[:, :, 1] * o[:, :, 1]
                                         + pw[:, :, 2] * o[:, :, 2])
    return positions.transpose(2, 0, 1)


def forward_kinematics(skeleton: Skeleton, rotations: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Joint positions from local rotations.

    Global rotation of joint j = global rotation of its parent * local rotation of j; its position = parent's
    position + parent's global rotation applied to the rest offset. Joints of equal depth are computed together,
    so the Python loop runs over the depth of the tree (at most 9 here), never over frames or joints, for each
    block of :data:`FK_BLOCK_FRAMES` frames. Only elementwise float64 products and sums are used (no BLAS), so
    the result is the same on every machine.

    Parameters
    ----------
    skeleton : Skeleton with J joints
    rotations : ndarray, shape (T, J, 4)
        Local unit quaternions, scalar-last.
    translation : ndarray, shape (T, 3)
        Root position, metres.

    Returns
    -------
    ndarray, shape (T, J, 3), float64: world positions in metres.
    """
    rotations = np.asarray(rotations, dtype=np.float64)
    translation = np.asarray(translation, dtype=np.float64)
    n_frames = rotations.shape[0] if rotations.ndim else 0
    if rotations.shape != (n_frames, skeleton.n_joints, 4) or translation.shape != (n_frames, 3):
        raise ValueError(
            f"rotations must be (T, {skeleton.n_joints}, 4) and translation (T, 3); "
            f"got {rotations.shape} and {translation.shape}"
        )
    positions = np.empty((n_frames, skeleton.n_joints, 3))
    for k in range(0, n_frames, FK_BLOCK_FRAMES):  # a few blocks for a long clip, each vectorised
        positions[k:k + FK_BLOCK_FRAMES] = _fk_block(skeleton, rotations[k:k + FK_BLOCK_FRAMES],
                                                     translation[k:k + FK_BLOCK_FRAMES])
    return positions


def world_rotations(skeleton: Skeleton, rotations: np.ndarray) -> np.ndarray:
    """World rotations (T, J, 4) from local ones (T, J, 4), scalar-last: a joint's is its parent's times its own.

    Depth by depth, as the forward kinematics (:func:`_fk_plan`): one product over all frames and all joints of a
    depth each step, the roots' world rotations being their own.
    """
    world = np.array(rotations, copy=True)
    for js, ps, *_ in _fk_plan(skeleton)[2]:
        world[:, js] = rot.quat_multiply(world[:, ps], rotations[:, js])
    return world


def forward_kinematics_batch(skeleton: Skeleton, rotations: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Joint positions of B clips of T frames in one call, bit for bit those of :func:`forward_kinematics`.

    Every frame is independent, so the batch is :func:`forward_kinematics` over its B T frames.

    Parameters
    ----------
    skeleton : Skeleton with J joints
    rotations : ndarray, shape (B, T, J, 4)
    translation : ndarray, shape (B, T, 3)

    Returns
    -------
    ndarray, shape (B, T, J, 3), metres.
    """
    rotations = np.asarray(rotations, dtype=np.float64)
    translation = np.asarray(translation, dtype=np.float64)
    if rotations.ndim != 4 or translation.shape != rotations.shape[:2] + (3,):
        raise ValueError(f"rotations must be (B, T, J, 4) and translation (B, T, 3); got {rotations.shape} and "
                         f"{translation.shape}")
    b, t = rotations.shape[:2]
    flat = forward_kinematics(skeleton, rotations.reshape((b * t,) + rotations.shape[2:]), translation.reshape(-1, 3))
    return flat.reshape(b, t, -1, 3)


@dataclass(frozen=True, eq=False)
class Motion:
    """A clip of skeletal motion.

    Attributes
    ----------
    rotations : ndarray, shape (T, J, 4), float64
        Local joint rotations, unit quaternions, scalar-last ``(x, y, z, w)``.
    translation : ndarray, shape (T, 3), float64
        Root translation in metres, y-up.
    fps : float
        Frames per second.
    skeleton : Skeleton
    source : str
        Where the motion came from (file path or embedded name).
    clip : str
        Clip name for tables and plots.
    loop : bool
        The clip is a cycle: its last frame repeats the first pose one stride further on.
    metadata : Mapping
        What the reader decided while reading the source and why, e.g. a BVH file's
        ``{"bvh": {"units": "cm", "units_reason": "...", "reference_root": [...]}}``; kept by :meth:`replace`.
    """

    rotations: np.ndarray
    translation: np.ndarray
    fps: float
    skeleton: Skeleton
    source: str = ""
    clip: str = ""
    loop: bool = False
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        r = np.array(self.rotations, dtype=np.float64)
        t = np.array(self.translation, dtype=np.float64)
        where = self.source or self.clip or "motion"
        n_joints = self.skeleton.n_joints
        if r.ndim != 3 or r.shape[1:] != (n_joints, 4):
            raise ValueError(f"{where}: rotations must have shape (T, {n_joints}, 4), got {r.shape}")
        if t.shape != (r.shape[0], 3):
            raise ValueError(f"{where}: translation must have shape ({r.shape[0]}, 3), got {t.shape}")
        if r.shape[0] < 1:
            raise ValueError(f"{where}: a motion needs at least one frame")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(t))):
            raise ValueError(f"{where}: rotations and translation must be finite (found NaN or infinity)")
        if not np.all(np.abs(np.linalg.norm(r, axis=-1) - 1.0) < _UNIT_TOLERANCE):
            raise ValueError(f"{where}: rotations must be unit quaternions (use processing.rotations.normalise)")
        if not (isinstance(self.fps, int | float) and math.isfinite(self.fps) and self.fps > 0):
            raise ValueError(f"{where}: fps must be a positive number, got {self.fps!r}")
        r.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "rotations", r)
        object.__setattr__(self, "translation", t)
        object.__setattr__(self, "fps", float(self.fps))
        if not isinstance(self.metadata, Mapping):
            raise ValueError(f"{where}: metadata must be a mapping, got {type(self.metadata).__name__}")
        object.__setattr__(self, "metadata", dict(self.metadata))

    # -- shape -----------------------------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def n_joints(self) -> int:
        return self.rotations.shape[1]

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame plus one frame period."""
        return self.n_frames / self.fps

    def replace(self, **changes: Any) -> Motion:
        """A copy with some fields changed (``rotations``, ``translation``, ``clip``, ...)."""
        return dataclasses.replace(self, **changes)

    # -- kinematics ------------------------------------------------------------------------------------------
    def positions(self) -> np.ndarray:
        """Joint positions by forward kinematics, shape (T, J, 3), metres."""
        return forward_kinematics(self.skeleton, self.rotations, self.translation)

    def rotvecs(self) -> np.ndarray:
        """Local rotations as rotation vectors, shape (T, J, 3), radians."""
        return rot.quat_to_rotvec(self.rotations)

    # -- editing ---------------------------------------------------------------------------------------------
    def slice(self, start: int, stop: int | None = None) -> Motion:
        """Frames ``start`` to ``stop`` (exclusive); a range outside the clip is a ValueError."""
        stop = self.n_frames if stop is None else stop
        if not (0 <= start < stop <= self.n_frames):
            raise ValueError(
                f"{self.clip or self.source}: frame range [{start}, {stop}) is outside the clip's "
                f"{self.n_frames} frames"
            )
        return self.replace(
            rotations=self.rotations[start:stop], translation=self.translation[start:stop], loop=False
        )

    def tile(self, seconds: float) -> Motion:
        """A looping clip repeated to last at least ``seconds`` (then cut to ``round(seconds * fps)`` frames).

        The last frame of a cycle repeats the first pose one stride on, so a cycle is frames ``0 .. T-2``, and
        cycle ``k`` is cycle 0 moved by ``k`` times the stride: the horizontal displacement and the change of
        heading between the first and the last frame. The vertical coordinate is not carried forward. Before
        it is repeated the cycle is closed (:meth:`closed_cycle`), so that a clip whose last frame is not
        exactly its first pose one stride on has no jump at the seams.
        """
        n_out = int(round(seconds * self.fps))
        if n_out < 1:
            raise ValueError(f"seconds must give at least one frame at {self.fps:g} fps, got {seconds}")
        if n_out <= self.n_frames:
            return self.slice(0, n_out)
        if not self.loop:
            raise ValueError(
                f"{self.clip or self.source}: clip does not loop and lasts {self.duration:.2f} s, "
                f"shorter than the {seconds:g} s asked for"
            )
        if self.n_frames < 3:
            raise ValueError(f"{self.clip or self.source}: a looping clip needs at least 3 frames to tile")
        up = 1
        period = self.n_frames - 1
        heading = self._cycle_heading()
        cycle_rotations, cycle_translation = self.closed_cycle()
        start, end = cycle_translation[0], cycle_translation[-1]
        n_cycles = -(-n_out // period)
        rots, trans = [], []
        step = rot.IDENTITY
        origin = start.copy()
        for _ in range(n_cycles):  # a handful of cycles, each one vectorised over its frames
            rel = cycle_translation[:period] - start
            rel[:, up] = 0.0
            moved = _rotate(step, rel) + origin
            moved[:, up] = cycle_translation[:period, up]
            r = cycle_rotations[:period].copy()
            r[:, 0] = rot.quat_multiply(step, r[:, 0])
            rots.append(r)
            trans.append(moved)
            stride = end - start
            stride[up] = 0.0
            origin = origin + _rotate(step, stride)
            step = rot.quat_multiply(heading, step)
        rotations = rot.unroll(np.concatenate(rots)[:n_out], axis=0)
        return self.replace(rotations=rot.normalise(rotations), translation=np.concatenate(trans)[:n_out])

    def _cycle_heading(self) -> np.ndarray:
        """(4,) the change of heading over one cycle: the root's yaw at the last frame over its yaw at the first."""
        root = self.rotations[:, 0]
        return rot.quat_multiply(rot.yaw_quaternion(root[-1]), rot.quat_conjugate(rot.yaw_quaternion(root[0])))

    def closed_cycle(self) -> tuple[np.ndarray, np.ndarray]:
        """The looping clip's frames with its closure error spread over the cycle (what :meth:`tile` repeats).

        A looping clip's last frame ``T-1`` should be its first pose one stride on: the root's rotation turned by
        the cycle's change of heading, the other joints' rotations and the root's height as at frame 0 (the
        horizontal position is the stride's end by definition). Captured cycles miss it, and a tiled clip would
        jump by that much at every seam (the embedded DeepMimic loops by up to 58 degrees at a joint, spinkick).
        As the loop closure of animation tools, the error is spread linearly over the cycle: joint ``j`` at frame
        ``t`` (0 .. T-1) is rotated, in its parent's frame (the world for the root), by ``-(t / (T-1)) e_j``,
        where ``e_j`` is the rotation vector of ``q_j[T-1] z_j^-1`` (``z`` the first pose one stride on); the
        root's height is moved by ``-(t / (T-1))`` times its own closure error. Nothing else changes (the
        horizontal translation, the fixed joints' rotations when they close).

        Frame 0 is unchanged and frame T-1 becomes the first pose one stride on, so positions are continuous
        across a seam. A linear correction adds one constant velocity to a whole cycle (exactly for the height
        and a rotation about a fixed axis, to first order in the error otherwise), so it adds no velocity jump at
        a seam: the velocity across it is the clip's own, its last step followed by its first, and a clip whose
        last step differs from its first keeps that difference (measured in models/README.md). Each joint's
        rotation is changed by at most the angle of its closure error (at frame T-1; in a tiled clip, which
        repeats frames 0 .. T-2, by (T-2)/(T-1) of it); the embedded DeepMimic loops' joints move by at most
        437 mm (spinkick), the walker clips' by 168 mm. A clip that closes exactly is returned unchanged up to
        rounding (1e-12, ``tests/processing/test_motion_loop.py``).

        Returns
        -------
        rotations : ndarray, shape (T, J, 4)
            Unit quaternions, unrolled in time.
        translation : ndarray, shape (T, 3)
            Metres.
        """
        if self.n_frames < 2:
            raise ValueError(f"{self.clip or self.source}: a cycle needs at least 2 frames, got {self.n_frames}")
        up = 1
        q = rot.unroll(self.rotations, axis=0)
        first = q[0].copy()
        first[0] = rot.quat_multiply(self._cycle_heading(), first[0])
        closure = rot.quat_to_rotvec(rot.quat_multiply(q[-1], rot.quat_conjugate(first)))  # (J, 3) radians
        share = np.arange(self.n_frames, dtype=np.float64) / (self.n_frames - 1)  # (T,) 0 .. 1
        fix = rot.rotvec_to_quat(-share[:, None, None] * closure[None])  # (T, J, 4)
        rotations = rot.unroll(rot.normalise(rot.quat_multiply(fix, q)), axis=0)
        translation = self.translation.copy()
        translation[:, up] -= share * (translation[-1, up] - translation[0, up])
        return rotations, translation

    def ground_offset(self) -> float:
        """Height of the lowest sole over the whole clip: subtract it to put the motion on the floor."""
        return float(self.positions()[..., 1].min() - self.skeleton.ground_clearance)

    def grounded(self, reference: Motion | None = None) -> Motion:
        """The motion moved vertically so that the lowest sole (of ``reference``, default itself) is at y = 0.

        Variants of one clip share the ground truth's offset, so that a noisy leg that goes through the floor
        is seen going through it.
        """
        offset = (reference or self).ground_offset()
        t = self.translation.copy()
        t[:, 1] -= offset
        return self.replace(translation=t)

    # -- native file -----------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the native ``.npz`` that :func:`processing.load` reads back exactly."""
        from processing.datasets.native import save_native

        return save_native(self, path)


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``(..., 3)`` by one unit quaternion ``(4,)``."""
    return (v[..., None, :] * rot.quat_to_matrix(q)).sum(axis=-1)
