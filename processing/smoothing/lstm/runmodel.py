"""Finding distortion runs by the noise's own model of them: forward-backward over a hidden Markov chain.

The ``final`` noise turns each joint's runs on and off by a two-state Markov chain and gives each run one factor
beta drawn from a normal law (thesis eq. 3.5-3.8, :mod:`processing.noise_model`). The hand-made run removal
(:mod:`processing.smoothing.lstm.destep`) pairs a run's two edges and misses a run whenever one edge is unclear,
hidden by a neighbour's motion or cut by the clip's end. Here, per joint, the chain itself is the prior: states
"off" and "on at level l_k" for a grid of log-factors ``l_k = log beta_k``, weighted by the normal law of beta;
off -> on with ``p_on``, on stays with ``p_stay``. What each frame shows is the step of the log-length minus the
local median step (the same ``spike`` as the hand-made removal): entering level ``l`` predicts a step of ``+l``,
leaving it ``-l``, staying 0, each with the noise the jitter makes at that length plus the motion's own. A real
motion changes the log-length over several frames, a run edge in one; so a step whose neighbours also move is
weak evidence of an edge (``iso``), and a frame whose rotation jumps away from both neighbours (a corrupted
frame of the ``initial`` model that the outlier replacement left, ``unseen_angle``) is no evidence at all.
Forward-backward gives each frame's posterior of the levels; the log-factor returned is its mean. A run open at
the clip's end is found from its one edge (in part: the prior weighs against a long run nothing closes), and a
run whose edge is hidden is still inferred from the prior and the other edge.

The evidence is vectorised over frames and joints; the emissions and the recursion over frames are compiled
(:mod:`processing.smoothing.lstm.runkernel`). The parameters were chosen on the training and validation splits
(models/README.md, "The run model").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d

from processing.smoothing.lstm.destep import edge_terms
from processing.smoothing.lstm.runkernel import posterior_mean

__all__ = ["RunModelParams", "MAX_RATIO", "step_evidence", "level_grid", "run_posterior"]

# The largest emission ratio: a step far out in the tails of staying's law could reach 1e49; no posterior a
# clip can show needs a larger one. The messages never vanish: staying has ratio 1, so a frame keeps at least
# min(1 - p_on, p_stay) of their mass, and they are normalised every frame.
MAX_RATIO = 1e60


@dataclass(frozen=True)
class RunModelParams:
    """The chain, the grid of factors and the evidence model of :func:`run_posterior`."""

    p_on: float = 0.03  # off -> on per frame (the noise's distort_p)
    p_stay: float = 0.93  # on -> on per frame (the noise has 0.96; 0.93 guards against runs motion mimics)
    beta_sd: float = 0.3  # the factor's normal law around 1 (the noise's distort_sd)
    beta_min: float = 0.3  # the grid of factors: beta_min .. beta_max, n_levels points
    beta_max: float = 2.2
    n_levels: int = 32
    # A share of runs whose factor is log-uniform on [wide_min, wide_max] (wide_levels points): a noise preset
    # can scale distort_sd far past the final model's 0.3 (3.0 on a calm walk), and a prior of the final noise
    # alone then takes its large runs for outliers.
    wide: float = 0.05
    wide_min: float = 0.1
    wide_max: float = 6.0
    wide_levels: int = 32
    motion_sd: float = 0.02  # the motion's own spread of the detrended log-length step
    outlier: float = 0.002  # share of steps from a wider law (sd outlier_sd): motion the median does not follow
    outlier_sd: float = 0.2
    iso: float = 1.0  # an edge's spread grows by iso x its neighbours' squared steps
    min_length: float = 0.15  # rad: shorter rotation vectors carry no information about their length
    ratio: float = 0.3  # a step turning the vector more than ratio x its radial part + 3 jitter: weaker (x3)
    bad_pad: int = 2  # frames each side of a ``bad`` frame's two steps that carry no information too
    unseen_angle: float = 0.5  # rad: a frame this far from both neighbours' rotations carries no information

    def to_dict(self) -> dict[str, int | float]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}

    @classmethod
    def from_dict(cls, data: dict[str, int | float] | None) -> RunModelParams:
        data = data or {}
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ValueError(f"run_model has unknown parameter(s) {unknown}; known: {sorted(cls.__dataclass_fields__)}")
        out = cls(**data)  # type: ignore[arg-type]

        def number(name: str) -> float:
            value = getattr(out, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
                raise ValueError(f"run_model.{name} must be a number, got {value!r}")
            return float(value)

        for name in ("p_on", "p_stay", "outlier", "wide"):
            if not 0.0 <= number(name) < 1.0:
                raise ValueError(f"run_model.{name} must be a probability in [0, 1), got {getattr(out, name)!r}")
        for name in ("beta_sd", "beta_min", "motion_sd", "outlier_sd", "wide_min"):
            if not number(name) > 0.0:
                raise ValueError(f"run_model.{name} must be a number > 0, got {getattr(out, name)!r}")
        for name in ("iso", "min_length", "ratio", "unseen_angle"):
            if not number(name) >= 0.0:
                raise ValueError(f"run_model.{name} must be a number >= 0, got {getattr(out, name)!r}")
        for high, low in (("beta_max", "beta_min"), ("wide_max", "wide_min")):
            if not number(high) > number(low):
                raise ValueError(f"run_model.{high} must be > {low} ({getattr(out, low)}), got {getattr(out, high)!r}")
        for name, least in (("n_levels", 2), ("wide_levels", 1), ("bad_pad", 0)):
            value = getattr(out, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= least):
                raise ValueError(f"run_model.{name} must be an integer >= {least}, got {value!r}")
        return out


def step_evidence(r: np.ndarray, bad: np.ndarray, p: RunModelParams) -> tuple[np.ndarray, np.ndarray]:
    """Each frame's detrended log-length step and its spread.

    Parameters
    ----------
    r : ndarray, shape (T, J, 3)
        Rotation vectors, angle in [0, pi], outliers replaced.
    bad : ndarray, shape (T, J) bool
        Frames whose rotation is more than ``unseen_angle`` from both neighbours'
        (:func:`processing.smoothing.lstm.destep.outlier_mask`): their steps, and ``bad_pad`` more each side,
        say nothing.
    p : RunModelParams

    Returns
    -------
    (spike, sd), each (T, J): the step between frame t - 1 and t and its standard deviation; ``inf`` (and a
    step of 0) where the step says nothing: frame 0, a vector shorter than ``min_length``, a replaced outlier.
    """
    e = edge_terms(r)
    good = e.shorter > p.min_length
    # The jitter per joint from the steps themselves (median absolute step times the length, robust to the
    # few run edges): each clip draws its own jitter, twice as strong in some conditions.
    counts = good.sum(axis=0)
    ordered = np.sort(np.where(good, np.abs(e.spike * e.shorter), np.inf), axis=0)  # good frames first
    low = np.take_along_axis(ordered, np.maximum(counts - 1, 0)[None] // 2, axis=0)[0]
    high = np.take_along_axis(ordered, (counts // 2)[None], axis=0)[0] if len(ordered) else low
    middle = np.where(counts % 2 == 1, low, 0.5 * (low + high))
    sigma = np.where(counts > 0, 1.4826 * middle / np.sqrt(2.0), 0.01)
    sigma = np.maximum(sigma, 1e-3)
    sd = np.sqrt(2.0 * sigma[None] ** 2 / np.maximum(e.shorter, 1e-3) ** 2 + p.motion_sd ** 2)
    turned = e.tangential > p.ratio * np.abs(e.radial) + 3.0 * sigma[None]
    sd = np.where(turned, 3.0 * sd, sd)
    informative = good.copy()
    if bad.any():
        informative &= maximum_filter1d(bad.astype(np.uint8), 2 * p.bad_pad + 2, axis=0, origin=0) == 0
    informative[0] = False
    return np.where(informative, e.spike, 0.0), np.where(informative, sd, np.inf)


def _evidence_terms(spike: np.ndarray, sd: np.ndarray, p: RunModelParams) -> dict[str, np.ndarray]:
    """The (T, J) factors of the likelihoods of entering and leaving a level, relative to staying: entering
    level ``l`` is ``core_gain exp(core (x - l)^2) + tail_gain exp(-(x - l)^2 / (2 outlier_sd^2))``, leaving
    it the same at ``x + l``, and exactly 1 where the step is unseen (``unseen``): there it favours no level."""
    # Unseen steps (sd inf) are 0 here and weigh nothing on their neighbours.
    neighbours = np.zeros_like(spike)
    neighbours[1:] += spike[:-1] ** 2
    neighbours[:-1] += spike[1:] ** 2
    jump_sd = np.sqrt(sd ** 2 + p.iso * neighbours)
    seen = np.isfinite(sd)
    s, js = np.where(seen, sd, 1.0), np.where(seen, jump_sd, 1.0)
    tail = p.outlier / p.outlier_sd
    stay = (1.0 - p.outlier) / s * np.exp(-0.5 * np.square(spike / s)) + tail * np.exp(
        -0.5 / p.outlier_sd ** 2 * np.square(spike))
    weight = np.where(seen, 1.0 / stay, 0.0)
    return {"spike": np.ascontiguousarray(spike, dtype=np.float64), "core": -0.5 / np.square(js),
            "core_gain": (1.0 - p.outlier) / js * weight, "tail_gain": tail * weight, "unseen": ~seen}


def level_grid(p: RunModelParams) -> tuple[np.ndarray, np.ndarray]:
    """The log-factors ``l_k`` (K,) the chain can be on at and their prior weights (K,), summing to 1."""
    beta = np.linspace(p.beta_min, p.beta_max, p.n_levels)
    prior = np.exp(-0.5 * ((beta - 1.0) / p.beta_sd) ** 2)
    prior *= (1.0 - p.wide) / prior.sum()
    if p.wide > 0:
        wide = np.geomspace(p.wide_min, p.wide_max, p.wide_levels)
        beta = np.concatenate([beta, wide])
        prior = np.concatenate([prior, np.full(p.wide_levels, p.wide / p.wide_levels)])
    return np.log(beta), prior


def run_posterior(r: np.ndarray, bad: np.ndarray, p: RunModelParams) -> np.ndarray:
    """The posterior mean log-factor of the distortion runs per frame and joint (0 where surely off).

    Parameters
    ----------
    r : ndarray, shape (T, J, 3)
        Rotation vectors, angle in [0, pi] (the noise model's coordinates), outliers replaced.
    bad : ndarray, shape (T, J) bool
        As for :func:`step_evidence`.
    p : RunModelParams

    Returns
    -------
    ndarray, shape (T, J)
    """
    r, bad = np.asarray(r, dtype=np.float64), np.asarray(bad)
    if r.ndim != 3 or r.shape[2] != 3:
        raise ValueError(f"r must be (T, J, 3) rotation vectors, got shape {r.shape}")
    if bad.shape != r.shape[:2] or bad.dtype != bool:
        raise ValueError(f"bad must be a (T, J) = {r.shape[:2]} bool array, got {bad.dtype} {bad.shape}")
    n_frames, n_joints = r.shape[:2]
    if n_frames < 2 or n_joints == 0:
        return np.zeros((n_frames, n_joints))
    levels, prior = level_grid(p)
    terms = _evidence_terms(*step_evidence(r, bad, p), p)
    return posterior_mean(terms["spike"], terms["core"], terms["core_gain"], terms["tail_gain"], terms["unseen"],
                          levels, p.p_on * prior, 1.0 - p.p_stay, 1.0 - p.p_on, p.p_stay,
                          -0.5 / p.outlier_sd ** 2, MAX_RATIO)
