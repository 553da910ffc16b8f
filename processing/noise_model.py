"""Noise models that make motion capture look like a pose estimator's output (thesis section 3.2): the draws.

:func:`processing.noise.apply` is the public entry (argument checks, presets); this module holds the models'
parameters and draws, and :func:`final_terms`, the final model's draws as terms linear in its two strengths that
the noise presets (:mod:`processing.noise_presets`) calibrate with.

Every model acts on the rotation vectors of every joint (the root orientation included, the skeleton's fixed
joints excluded); the root translation stays unless ``translation_sigma`` is given.

The root orientation is taken relative to the clip's heading (``root="heading"``, the default): with
``psi_t = 2 atan2(q_y, q_w)`` the yaw of the root quaternion about the vertical axis (y, the twist of its
swing-twist decomposition) and ``psi`` the circular mean of ``psi_t`` over the clip (:func:`clip_heading`), the
noise acts on the rotation vector of ``H^-1 q_root`` where ``H`` is the rotation by ``psi`` about y, and the
result is turned back by ``H``. Turning a clip by any angle about the vertical turns every ``psi_t`` and ``psi``
by that angle, so ``H^-1 q_root`` and the noise drawn on it are unchanged, and the noisy clip is the noisy
original turned the same way: MPJPE and acceleration error do not depend on the direction a clip faces or where
on the floor it is. ``root="thesis"`` is the thesis's literal model (eq. 3.1 and 3.5 on the root's world rotation
vector): a limb distortion then scales the clip's world heading, so the same motion turned by 180 degrees gets
several times the error. All randomness comes from
``numpy.random.Generator(PCG64(seed))`` drawn in a fixed order, so a seed gives the same noise on every machine.

Defaults are the thesis's parameters (3.2.3): mu_B = 0.01, theta_B = 0.01 (jitter sigma, drawn once per clip),
mu_L = 1, theta_L = 0.002 (corrupted-frame sigma, once per clip), theta_O = 0.3 (limb-distortion factor sd),
corruption p = 0.02 -> 0.75 after a corrupted frame, distortion p = 0.03 -> 0.96 while distorted.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from processing import rotations as rot
from processing.motion import Motion, forward_kinematics_batch

__all__ = ["MODELS", "ROOT_FRAMES", "FinalTerms", "NoiseParams", "clip_heading", "draw", "final_terms", "markov_runs"]

# How the root orientation is noised: relative to the clip's mean heading, or in the world (the thesis).
ROOT_FRAMES = ("heading", "thesis")
# The vertical axis of every built-in skeleton (y-up, formats.md).
_UP = 1


@dataclass(frozen=True)
class NoiseParams:
    """The parameters of all models with the thesis's defaults; each model reads the ones it needs."""

    jitter_mean: float = 0.01  # mu_B
    jitter_sd: float = 0.01  # theta_B
    corrupt_mean: float = 1.0  # mu_L
    corrupt_sd: float = 0.002  # theta_L
    corrupt_p: float = 0.02
    corrupt_p_after: float = 0.75
    distort_sd: float = 0.3  # theta_O
    distort_p: float = 0.03
    distort_p_after: float = 0.96
    dropout_p: float = 0.02
    dropout_p_after: float = 0.8
    dropout_base: str = "final"  # the noise under the dropouts: "final", "initial" or "none"
    translation_sigma: float = 0.0  # metres of Gaussian jitter on the root translation
    root: str = "heading"  # "heading": root noised relative to the clip's mean yaw; "thesis": in the world frame

    def validate(self) -> None:
        for name in ("corrupt_p", "corrupt_p_after", "distort_p", "distort_p_after", "dropout_p", "dropout_p_after"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0 or (name.endswith("_after") and value <= 0.0):
                raise ValueError(f"{name} must be a probability in [0, 1) (after-probabilities in (0, 1)), got {value}")
        for name in ("jitter_sd", "corrupt_sd", "distort_sd", "translation_sigma"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("jitter_mean", "corrupt_mean"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite")
        if self.root not in ROOT_FRAMES:
            raise ValueError(f"root must be one of {', '.join(ROOT_FRAMES)}, got {self.root!r}")
        if self.dropout_base not in ("final", "initial", "none"):
            raise ValueError(f"dropout_base must be 'final', 'initial' or 'none', got {self.dropout_base!r}")


def clip_heading(root: np.ndarray, up: int = _UP) -> np.ndarray:
    """The clip's mean heading: the rotation about the vertical by the circular mean of the root's yaw.

    Parameters
    ----------
    root : ndarray, shape (T, 4)
        Root quaternions (either sign).
    up : int
        Index of the vertical axis.

    Returns
    -------
    ndarray, shape (4,): unit quaternion of the rotation by ``atan2(sum sin psi_t, sum cos psi_t)`` about ``up``,
    ``psi_t = 2 atan2(q_up, q_w)``. Turning every ``q_t`` by ``a`` about ``up`` adds ``a`` to every ``psi_t``
    (the up and w components of ``Y_a q`` are those of ``q`` rotated by ``a / 2``), so the heading turns by ``a``
    too. A clip whose yaws cancel (a whole number of spins) has no mean; it gets the first frame's heading.
    """
    root = np.asarray(root, dtype=np.float64)
    if root.ndim != 2 or root.shape[1] != 4 or root.shape[0] < 1:
        raise ValueError(f"root must have shape (T, 4) with T >= 1, got {root.shape}")
    psi = 2.0 * np.arctan2(root[:, up], root[:, 3])
    s, c = np.sin(psi).sum(), np.cos(psi).sum()
    mean = np.arctan2(s, c) if np.hypot(s, c) > 1e-6 * len(psi) else psi[0]
    q = np.zeros(4)
    q[up], q[3] = np.sin(mean / 2), np.cos(mean / 2)
    return q


def markov_runs(rng: np.random.Generator, n_frames: int, n_chains: int, p: float, p_after: float) -> np.ndarray:
    """Run ids of a two-state Markov chain per column: 0 where off, k >= 1 inside the k-th run of 'on' frames.

    A frame is on with probability ``p`` after an off frame and ``p_after`` after an on frame (the first frame
    follows an off one). Instead of stepping through frames, the chain is drawn as alternating run lengths: an
    off run has Geometric(p) - 1 frames before the first on-run (>= 0) and Geometric(p) frames later (>= 1); an
    on run has Geometric(1 - p_after) frames (>= 1). ``n_frames`` pairs of runs always cover the clip.

    Returns
    -------
    ndarray, shape (n_frames, n_chains), int64.
    """
    if n_frames < 1 or n_chains < 1:
        return np.zeros((max(n_frames, 0), max(n_chains, 0)), dtype=np.int64)
    pairs = n_frames
    if p <= 0.0:
        return np.zeros((n_frames, n_chains), dtype=np.int64)
    off = rng.geometric(p, size=(n_chains, pairs))
    off[:, 0] -= 1
    on = rng.geometric(1.0 - p_after, size=(n_chains, pairs))
    lengths = np.stack([off, on], axis=-1).reshape(n_chains, 2 * pairs)
    bounds = np.minimum(np.cumsum(lengths, axis=1), n_frames)  # (C, 2P), each row non-decreasing in [0, T]
    # Frame t lies in run number (count of bounds <= t); one searchsorted over all chains, rows kept apart.
    stride = n_frames + 1
    flat = (bounds + stride * np.arange(n_chains)[:, None]).ravel()
    queries = np.arange(n_frames)[None, :] + stride * np.arange(n_chains)[:, None]
    index = np.searchsorted(flat, queries.ravel(), side="right").reshape(n_chains, n_frames)
    index -= 2 * pairs * np.arange(n_chains)[:, None]
    run_ids = np.where(index % 2 == 1, index // 2 + 1, 0)
    return run_ids.T.astype(np.int64)


def _jitter(rng: np.random.Generator, shape: tuple[int, ...], p: NoiseParams) -> np.ndarray:
    # The thesis draws the clip's sigma from N(mu_B, theta_B); a negative draw is a spread of |sigma|.
    sigma = abs(rng.normal(p.jitter_mean, p.jitter_sd))
    return rng.normal(0.0, sigma, size=shape)


def _initial(rng: np.random.Generator, r: np.ndarray, p: NoiseParams) -> np.ndarray:
    """Eq. 3.1-3.4: Gaussian jitter plus runs of corrupted frames with a larger Gaussian error."""
    n_frames, n_joints, _ = r.shape
    jitter = _jitter(rng, r.shape, p)
    sigma_corrupt = abs(rng.normal(p.corrupt_mean, p.corrupt_sd))
    corrupt = markov_runs(rng, n_frames, n_joints, p.corrupt_p, p.corrupt_p_after) > 0
    error = rng.normal(0.0, sigma_corrupt, size=r.shape)
    return r + jitter + corrupt[..., None] * error


def _final(rng: np.random.Generator, r: np.ndarray, p: NoiseParams) -> np.ndarray:
    """Eq. 3.5-3.8: jitter plus runs of limb distortion, each run scaling a joint's rotation by one beta."""
    n_frames, n_joints, _ = r.shape
    jitter = _jitter(rng, r.shape, p)
    runs = markov_runs(rng, n_frames, n_joints, p.distort_p, p.distort_p_after)
    betas = rng.normal(1.0, p.distort_sd, size=(n_frames + 1, n_joints))
    betas[0] = 1.0  # run id 0 = not distorted
    scale = np.take_along_axis(betas, runs, axis=0)
    return scale[..., None] * r + jitter


_MODELS = {"initial": _initial, "final": _final}
MODELS = ("initial", "final", "dropout")


def _local(motion: Motion, p: NoiseParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(moving-joint mask (J,), the clip's heading (4,), local rotation vectors (T, J, 3), root heading-relative)."""
    moving = ~np.array(motion.skeleton.fixed)
    heading = clip_heading(motion.rotations[:, 0]) if p.root == "heading" else rot.IDENTITY
    local = motion.rotations.copy()
    local[:, 0] = rot.quat_multiply(rot.quat_conjugate(heading), local[:, 0])
    return moving, heading, rot.quat_to_rotvec(local)


def draw(motion: Motion, model: str, seed: int, p: NoiseParams) -> tuple[Motion, np.ndarray]:
    """Noisy copy of ``motion`` under ``model`` with validated parameters ``p``, and the mask of lost frames (T,).

    :func:`processing.noise.apply_with_mask` is the public entry (it checks its arguments and resolves presets).
    """
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    moving, heading, r = _local(motion, p)
    base = p.dropout_base if model == "dropout" else model
    noisy_r = r.copy()
    if base != "none":
        noisy_r[:, moving] = _MODELS[base](rng, r[:, moving], p)
    rotations = rot.rotvec_to_quat(noisy_r)
    rotations[:, 0] = rot.quat_multiply(heading, rotations[:, 0])
    rotations[:, ~moving] = motion.rotations[:, ~moving]
    translation = motion.translation.copy()
    if p.translation_sigma > 0:
        translation += rng.normal(0.0, p.translation_sigma, size=translation.shape)
    lost = np.zeros(motion.n_frames, dtype=bool)
    if model == "dropout":
        lost = markov_runs(rng, motion.n_frames, 1, p.dropout_p, p.dropout_p_after)[:, 0] > 0
        lost[0] = False  # the tracker starts on its subject: frame 0 is always seen
        last_seen = np.maximum.accumulate(np.where(lost, 0, np.arange(motion.n_frames)))
        rotations = rotations[last_seen]
        translation = translation[last_seen]
    noisy = motion.replace(rotations=rot.unroll(rotations, axis=0), translation=translation)
    return noisy, lost


@dataclass(frozen=True, eq=False)
class FinalTerms:
    """The final model's draws for K seeds on one clip, as terms linear in the model's two strengths.

    With ``sigma_k = |jitter_mean + jitter_sd z_k|`` the clip's jitter spread under seed k, the noisy rotation
    vectors of the moving joints are ``r + distort_sd * distortion[k] + sigma_k * jitter[k]``: the generator's
    standard normals scaled, exactly as :func:`draw` scales them (to rounding). The noise presets solve for the
    strengths that give a target error with these terms fixed (common random numbers), so that the error is a
    smooth function of the strengths.

    Attributes
    ----------
    motion : Motion, T frames, J joints (M of them moving)
    heading : ndarray, shape (4,)
    r : ndarray, shape (T, M, 3)
        Local rotation vectors of the moving joints, the root's relative to ``heading``.
    z : ndarray, shape (K,)
        Each seed's standard normal behind its jitter spread.
    jitter : ndarray, shape (K, T, M, 3)
        Standard normal jitter.
    distortion : ndarray, shape (K, T, M, 3)
        ``(beta - 1) / distort_sd`` of the distortion run each frame and joint lies in (0 outside runs) times ``r``.
    """

    motion: Motion
    heading: np.ndarray
    r: np.ndarray
    z: np.ndarray
    jitter: np.ndarray
    distortion: np.ndarray

    @cached_property
    def clean_relative(self) -> np.ndarray:
        """The clean clip's joint positions relative to its root, (T, J, 3) metres."""
        clean = self.motion.positions()
        return clean - clean[:, :1]

    def positions(self, sigma: np.ndarray, distort_sd: float) -> np.ndarray:
        """Joint positions (K, T, J, 3) of the K noisy copies with jitter spreads ``sigma`` (K,) and ``distort_sd``."""
        sigma = np.asarray(sigma, dtype=np.float64)
        noisy = self.r + distort_sd * self.distortion + sigma[:, None, None, None] * self.jitter
        k, (t, n_joints) = len(sigma), self.motion.rotations.shape[:2]
        moving = ~np.array(self.motion.skeleton.fixed)
        rotations = np.broadcast_to(self.motion.rotations, (k, t, n_joints, 4)).copy()
        rotations[:, :, moving] = rot.rotvec_to_quat(noisy)
        rotations[:, :, 0] = rot.quat_multiply(self.heading, rotations[:, :, 0])
        translation = np.broadcast_to(self.motion.translation, (k, t, 3))
        return forward_kinematics_batch(self.motion.skeleton, rotations, translation)


def final_terms(motion: Motion, seeds: tuple[int, ...], p: NoiseParams, runs: bool = True) -> FinalTerms:
    """The final model's draws of ``seeds`` on ``motion`` as :class:`FinalTerms` (``p``'s run probabilities and
    root frame; its strengths are left to the caller).

    ``runs=True``: each seed's generator drawn in :func:`draw`'s order, the model's own noise. ``runs=False``:
    each frame and joint distorted on its own, with the probability the chain gives that frame
    (``pi (1 - lambda^(t+1))``, ``pi = p / (p + 1 - p_after)``, ``lambda = p_after - p``: the chain starts off)
    and its own factor: every frame's distribution is the model's, but frames are independent, so an average
    over frames (MPJPE) has far less spread than over runs of 25 frames; frame-to-frame terms (Accel) are not
    the model's.
    """
    moving, heading, r_all = _local(motion, p)
    r = r_all[:, moving]
    n_frames, n_moving = r.shape[:2]
    z = np.empty(len(seeds))
    jitter = np.empty((len(seeds),) + r.shape)
    distortion = np.empty_like(jitter)
    pi, lam = p.distort_p / (p.distort_p + 1.0 - p.distort_p_after), p.distort_p_after - p.distort_p
    on = pi * (1.0 - lam ** (np.arange(n_frames) + 1.0))
    for k, seed in enumerate(seeds):  # one generator per seed, each drawn in the model's order
        rng = np.random.Generator(np.random.PCG64(int(seed)))
        z[k] = rng.standard_normal()
        jitter[k] = rng.standard_normal(size=r.shape)
        if runs:
            ids = markov_runs(rng, n_frames, n_moving, p.distort_p, p.distort_p_after)
            betas = rng.standard_normal(size=(n_frames + 1, n_moving))
            betas[0] = 0.0  # run id 0 = not distorted
            factor = np.take_along_axis(betas, ids, axis=0)
        else:
            factor = (rng.random(size=(n_frames, n_moving)) < on[:, None]) * rng.standard_normal(size=(n_frames,
                                                                                                      n_moving))
        distortion[k] = factor[..., None] * r
    return FinalTerms(motion, heading, r, z, jitter, distortion)
