"""The run model (processing/smoothing/lstm/runmodel.py): forward-backward over the noise's Markov chain of runs."""

import numpy as np
import pytest
from scipy.stats import norm

from processing.smoothing.lstm.config import ModelConfig
from processing.smoothing.lstm.destep import DestepParams, run_levels
from processing.smoothing.lstm.runmodel import RunModelParams, run_posterior, step_evidence
from processing.training.presets import scale_model


def _relative_likelihoods(r: np.ndarray, bad: np.ndarray, p: RunModelParams, levels: np.ndarray) -> tuple:
    """Each frame's densities of the step given a change of level, from the model's definition
    (runmodel's docstring) with scipy's normal law: staying has the step's own spread ``sd``, entering level
    ``l`` is centred on ``+l`` and leaving on ``-l`` with the spread widened by the neighbours' squared steps
    (``iso``); each a mixture with the wide outlier law. Relative to staying, 1 where the step is unseen."""
    spike, sd = step_evidence(r, bad, p)
    seen = np.isfinite(sd)
    neighbours = np.zeros_like(spike)
    neighbours[1:] += np.where(seen[:-1], spike[:-1], 0.0) ** 2
    neighbours[:-1] += np.where(seen[1:], spike[1:], 0.0) ** 2
    s = np.where(seen, sd, 1.0)
    js = np.sqrt(s ** 2 + p.iso * neighbours)

    def mixture(centre: np.ndarray, spread: np.ndarray) -> np.ndarray:
        return (1 - p.outlier) * norm.pdf(spike[..., None], centre, spread[..., None]) + p.outlier * norm.pdf(
            spike[..., None], centre, p.outlier_sd)

    stay = mixture(np.zeros(1), s)
    enter, leave = mixture(levels, js) / stay, mixture(-levels, js) / stay
    enter[~seen], leave[~seen] = 1.0, 1.0
    return enter, leave


def _dense_reference(r: np.ndarray, bad: np.ndarray, p: RunModelParams) -> np.ndarray:
    """The textbook forward-backward (Rabiner 1989, eqs. 19-27) on the full (K+1) x (K+1) chain, one joint and
    one frame at a time: state 0 off, state k the k-th level; the emission of a transition i -> j is the
    density of the step given the change of level it makes."""
    main = np.linspace(p.beta_min, p.beta_max, p.n_levels)
    wide = np.exp(np.linspace(np.log(p.wide_min), np.log(p.wide_max), p.wide_levels))
    levels = np.log(np.concatenate([main, wide]))
    prior = np.exp(-0.5 * ((main - 1.0) / p.beta_sd) ** 2)
    prior = np.concatenate([(1 - p.wide) * prior / prior.sum(), np.full(p.wide_levels, p.wide / p.wide_levels)])
    n = len(levels) + 1
    a = np.zeros((n, n))
    a[0, 0], a[0, 1:] = 1.0 - p.p_on, p.p_on * prior
    a[1:, 0] = 1.0 - p.p_stay
    a[np.arange(1, n), np.arange(1, n)] = p.p_stay
    enter, leave = _relative_likelihoods(r, bad, p, levels)
    n_frames, n_joints = r.shape[:2]
    out = np.zeros((n_frames, n_joints))
    def emission(t: int, j: int) -> np.ndarray:
        e = np.ones((n, n))  # relative to staying, as the module's are: the posterior does not change
        e[0, 1:], e[1:, 0] = enter[t, j], leave[t, j]
        return e

    for j in range(n_joints):
        alpha = np.zeros((n_frames, n))
        alpha[0, 0] = 1.0
        for t in range(1, n_frames):
            alpha[t] = alpha[t - 1] @ (a * emission(t, j))
            alpha[t] /= alpha[t].sum()
        beta_ = np.ones((n_frames, n))
        for t in range(n_frames - 2, -1, -1):
            beta_[t] = (a * emission(t + 1, j)) @ beta_[t + 1]
            beta_[t] /= beta_[t].sum()
        gamma = alpha * beta_
        gamma /= gamma.sum(axis=1, keepdims=True)
        out[:, j] = gamma[:, 1:] @ levels
    return out


def _motion(n_frames: int, n_joints: int, seed: int) -> np.ndarray:
    """Smooth rotation vectors (T, J, 3) of lengths 0.5-1.1 rad turning slowly."""
    t = np.arange(n_frames)[:, None]
    rng = np.random.default_rng(seed)
    phase, speed = rng.uniform(0, 2 * np.pi, (2, n_joints))
    length = 0.8 + 0.3 * np.sin(0.05 * t + phase)
    angle = speed * 0.01 * t
    axis = np.stack([np.cos(angle), np.sin(angle), 0.3 * np.ones_like(angle)], axis=-1)
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    return length[..., None] * axis


def test_the_compiled_recursion_equals_the_textbook_forward_backward():
    rng = np.random.default_rng(0)
    r = _motion(60, 3, seed=1)
    r[20:45, 1] *= 1.5
    r[40:, 2] *= 0.7
    r += rng.normal(0, 0.02, r.shape)
    r[5:8, 0] *= 0.05  # short vectors: steps without information
    bad = np.zeros(r.shape[:2], dtype=bool)
    bad[30, 0] = True
    p = RunModelParams(n_levels=7, wide_levels=3)
    np.testing.assert_allclose(run_posterior(r, bad, p), _dense_reference(r, bad, p), atol=1e-10)


def test_a_run_is_found_inside_the_clip_and_one_open_at_its_end():
    """Two runs of one joint, the second lasting to the clip's last frame: the run model finds the first and
    puts part of its weight on the second, from its one edge (its prior, 0.93 a frame to stay on, weighs against
    a 40-frame run nothing closes); the hand-made removal needs both edges and finds only the first."""
    rng = np.random.default_rng(3)
    clean = _motion(200, 1, seed=2)
    factor = np.ones(200)
    factor[50:90], factor[160:] = 1.4, 0.75
    r = factor[:, None, None] * clean + rng.normal(0, 0.01, clean.shape)
    levels = run_posterior(r, np.zeros((200, 1), dtype=bool), RunModelParams())[:, 0]
    inside, open_end = slice(54, 86), slice(164, 200)
    off = np.r_[0:46, 94:156]
    np.testing.assert_allclose(levels[inside], np.log(1.4), atol=0.05)
    assert np.all(levels[open_end] < 0.4 * np.log(0.75)) and np.all(levels[open_end] > np.log(0.75) - 0.05)
    assert np.abs(levels[off]).max() < 0.05
    hand = run_levels(r, DestepParams())[:, 0]
    assert np.abs(hand[open_end]).max() == 0.0 and np.abs(hand[inside] - np.log(1.4)).max() < 0.05


def test_jitter_alone_makes_no_run():
    rng = np.random.default_rng(4)
    r = _motion(300, 4, seed=5) + rng.normal(0, 0.02, (300, 4, 3))
    levels = np.abs(run_posterior(r, np.zeros((300, 4), dtype=bool), RunModelParams()))
    assert levels.max() < 0.1 and levels.mean() < 0.01  # a run of 1.1 (0.095) would be visible


def test_unseen_steps_say_nothing():
    """A frame marked bad (a replaced outlier) or too short weighs no level: its emissions are all 1."""
    r = _motion(40, 1, seed=6)
    r[20:, 0] *= 1.5
    bad = np.zeros((40, 1), dtype=bool)
    bad[20] = True
    p = RunModelParams()
    spike, sd = step_evidence(r, bad, p)
    assert np.isinf(sd[0, 0]) and np.isinf(sd[18:24, 0]).all() and np.isfinite(sd[10, 0])
    assert (spike[18:24, 0] == 0.0).all()
    # The run's one edge (frame 20) is unseen: nothing shows the run, and its levels stay near 0 ...
    assert np.abs(run_posterior(r, bad, p)[:, 0]).max() < 0.05
    # ... while seen, the same edge opens a run to the clip's end.
    assert run_posterior(r, np.zeros_like(bad), p)[25:, 0].mean() > 0.5 * np.log(1.5)


@pytest.mark.parametrize("bad, message", [
    ({"p_stay": 1.0}, "run_model.p_stay must be a probability"),
    ({"beta_sd": 0.0}, "run_model.beta_sd must be a number > 0"),
    ({"beta_max": 0.2}, "run_model.beta_max must be > beta_min"),
    ({"wide_max": 0.01}, "run_model.wide_max must be > wide_min"),
    ({"wide": 1.0}, "run_model.wide must be a probability"),
    ({"wide_levels": 0}, "run_model.wide_levels must be an integer >= 1"),
    ({"n_levels": 1}, "run_model.n_levels must be an integer >= 2"),
    ({"n_levels": 4.0}, "run_model.n_levels must be an integer >= 2"),
    ({"iso": -1.0}, "run_model.iso must be a number >= 0"),
    ({"motion_sd": True}, "run_model.motion_sd must be a number, got True"),
    ({"outlier_sd": float("nan")}, "run_model.outlier_sd must be a number, got nan"),
    ({"levels": 3}, r"run_model has unknown parameter\(s\) \['levels'\]"),
])
def test_run_model_parameters_are_checked(bad, message):
    with pytest.raises(ValueError, match=message):
        RunModelParams.from_dict(bad)
    key = message.split(" must")[0].split(" has")[0]  # the key path, whichever layer reports it
    with pytest.raises(ValueError, match=key):
        ModelConfig.from_dict({**scale_model().to_dict(), "run_model": bad})


def test_run_model_needs_destep():
    with pytest.raises(ValueError, match="run_model needs destep"):
        ModelConfig.from_dict({"run_model": {}})


def test_run_posterior_checks_its_arrays():
    r = _motion(10, 2, seed=0)
    with pytest.raises(ValueError, match=r"r must be \(T, J, 3\)"):
        run_posterior(r[..., :2], np.zeros((10, 2), dtype=bool), RunModelParams())
    with pytest.raises(ValueError, match=r"bad must be a \(T, J\)"):
        run_posterior(r, np.zeros((10, 3), dtype=bool), RunModelParams())
    assert run_posterior(r[:1], np.zeros((1, 2), dtype=bool), RunModelParams()).shape == (1, 2)


def test_a_run_far_outside_the_final_noise_is_found_through_the_wide_prior():
    """A factor of 2.8 (a preset can scale distort_sd to 3): the final noise's own prior (wide 0) takes its
    edges for outliers; the default's wide share of the prior finds it."""
    rng = np.random.default_rng(7)
    clean = 0.7 * _motion(150, 1, seed=8)  # lengths 0.35-0.77 rad, so 2.8 times stays below pi
    factor = np.ones(150)
    factor[60:100] = 2.8
    r = factor[:, None, None] * clean + rng.normal(0, 0.01, clean.shape)
    bad = np.zeros((150, 1), dtype=bool)
    found = run_posterior(r, bad, RunModelParams())[64:96, 0]
    missed = run_posterior(r, bad, RunModelParams(wide=0.0))[64:96, 0]
    np.testing.assert_allclose(found, np.log(2.8), atol=0.1)
    assert np.abs(missed).max() < 0.5 * np.log(2.8)


def test_steps_far_in_the_tails_keep_the_recursion_finite():
    """A joint jumping between 0.16 and 3 rad every frame (log-steps of +-2.9, about 1e-49 as likely as staying):
    the messages neither overflow nor vanish."""
    r = np.zeros((200, 2, 3))
    r[:, :, 0] = np.where(np.arange(200) % 2 == 0, 0.16, 3.0)[:, None]
    levels = run_posterior(r, np.zeros((200, 2), dtype=bool), RunModelParams())
    assert np.isfinite(levels).all()


def test_the_step_where_a_held_pose_ends_is_no_run_edge():
    """Under the dropout noise the tracker repeats its last pose; the frame where it resumes is exactly the first
    after each lost stretch (``resumed``), and the run model takes no evidence from its step: on lost frames
    without any run (distort_p 0), the false levels it finds fall to less than 0.6 of what it finds when the
    resumed steps count as evidence."""
    import processing
    from processing import noise
    from processing.noise import clip_heading
    from processing.smoothing.lstm.descale import canonical_local, resumed, scale_input
    from processing.smoothing.lstm.destep import outlier_mask

    clip = processing.load("deepmimic/walk").tile(5.0)
    assert not resumed(canonical_local(clip, clip_heading(clip.rotations[:, 0]))).any()
    p, moving = RunModelParams(), ~np.asarray(clip.skeleton.fixed)
    masked = unmasked = 0.0
    for seed in range(4):
        noisy, lost = noise.apply_with_mask(clip, "dropout", seed=seed, dropout_p=0.05, distort_p=0.0)
        q = canonical_local(noisy, clip_heading(noisy.rotations[:, 0]))
        ends = np.flatnonzero(lost[:-1] & ~lost[1:]) + 1
        assert len(ends) >= 3
        np.testing.assert_array_equal(np.flatnonzero(resumed(q)), ends)
        inp = scale_input(noisy, {}, p.to_dict())
        seen = run_posterior(inp.rotvecs[:, moving], outlier_mask(q, p.unseen_angle)[:, moving], p)
        masked += np.abs(inp.levels).sum()
        unmasked += np.abs(seen).sum()
    assert masked < 0.6 * unmasked
