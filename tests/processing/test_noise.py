"""Noise models: statistics match the model, seeds reproduce, parameters are validated."""

from __future__ import annotations

import numpy as np
import pytest

import processing
from processing.noise import apply, apply_with_mask, markov_runs


@pytest.fixture(scope="module")
def walk():
    return processing.load("deepmimic/walk").tile(20.0)


def _literal_chain(rng, n, p, p_after):
    state, out = False, []
    for _ in range(n):
        state = rng.random() < (p_after if state else p)
        out.append(state)
    return np.array(out)


def _run_lengths(mask_col):
    padded = np.concatenate([[0], mask_col.astype(int), [0]])
    edges = np.flatnonzero(np.diff(padded))
    return edges[1::2] - edges[::2]


def test_markov_runs_transition_probabilities_and_run_lengths():
    rng = np.random.default_rng(7)
    runs = markov_runs(rng, 4000, 200, p=0.03, p_after=0.96)
    on = runs > 0
    prev, cur = on[:-1], on[1:]
    p_on_after_off = cur[~prev].mean()
    p_on_after_on = cur[prev].mean()
    assert p_on_after_off == pytest.approx(0.03, rel=0.05)
    assert p_on_after_on == pytest.approx(0.96, abs=0.003)
    lengths = np.concatenate([_run_lengths(on[:, c]) for c in range(0, 200, 10)])
    assert lengths.mean() == pytest.approx(1 / (1 - 0.96), rel=0.15)
    # the same statistics as a literal frame-by-frame chain
    literal = np.stack([_literal_chain(rng, 4000, 0.03, 0.96) for _ in range(20)], axis=1)
    assert on.mean() == pytest.approx(literal.mean(), rel=0.25)
    # each run has its own id, constant inside the run
    col = runs[:, 0]
    for rid in np.unique(col[col > 0])[:5]:
        idx = np.flatnonzero(col == rid)
        assert np.all(np.diff(idx) == 1)


def test_jitter_sigma_matches(walk):
    noisy = apply(walk, "final", seed=11, jitter_sd=0.0, distort_p=0.0, jitter_mean=0.02)
    moving = ~np.array(walk.skeleton.fixed)
    diff = (noisy.rotvecs() - walk.rotvecs())[:, moving]
    assert diff.std() == pytest.approx(0.02, rel=0.03)
    assert abs(diff.mean()) < 0.002
    # fixed joints (DeepMimic wrists) and the root translation are untouched
    np.testing.assert_array_equal(noisy.rotations[:, ~moving], walk.rotations[:, ~moving])
    np.testing.assert_array_equal(noisy.translation, walk.translation)


def test_final_distortion_scales_rotation_by_one_beta_per_run(walk):
    noisy = apply(walk, "final", seed=5, jitter_mean=0.0, jitter_sd=0.0, distort_p=0.05)
    r, rn = walk.rotvecs(), noisy.rotvecs()
    j = walk.skeleton.index("right_hip")
    ratio = np.linalg.norm(rn[:, j], axis=-1) / np.linalg.norm(r[:, j], axis=-1)
    distorted = ~np.isclose(ratio, 1.0, atol=1e-9)
    assert distorted.any() and not distorted.all()
    lengths = _run_lengths(distorted)
    assert lengths.max() > 3  # p_after = 0.96 gives long runs
    first = np.flatnonzero(distorted)[0]
    run = slice(first, first + lengths[0])
    np.testing.assert_allclose(ratio[run], ratio[first], rtol=1e-6)  # one beta for the whole run
    # direction unchanged: a pure scaling of the rotation vector
    a, b = rn[run, j], r[run, j]
    cos = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    np.testing.assert_allclose(np.abs(cos), 1.0, atol=1e-6)


def test_beta_spread(walk):
    betas = []
    for seed in range(30):
        noisy = apply(walk, "final", seed=seed, jitter_mean=0.0, jitter_sd=0.0)
        r, rn = walk.rotvecs(), noisy.rotvecs()
        norm = np.linalg.norm(r, axis=-1)
        ok = norm > 0.2
        ratio = np.linalg.norm(rn, axis=-1)[ok] / norm[ok]
        betas.append(ratio[~np.isclose(ratio, 1.0, atol=1e-9)])
    betas = np.concatenate(betas)
    assert np.std(betas) == pytest.approx(0.3, rel=0.35)  # runs are long, so draws are correlated


def test_initial_model_corrupted_frames(walk):
    noisy = apply(walk, "initial", seed=2, jitter_mean=0.0, jitter_sd=0.0)
    corrupted = 1.0 - np.abs(np.sum(noisy.rotations * walk.rotations, axis=-1)) > 1e-12
    frac = corrupted[:, ~np.array(walk.skeleton.fixed)].mean()
    stationary = 0.02 / (0.02 + 0.25)  # p / (p + 1 - p_after)
    assert frac == pytest.approx(stationary, rel=0.5)


def test_same_seed_same_bytes_other_seed_differs(walk):
    a = apply(walk, "final", seed=4)
    b = apply(walk, "final", seed=4)
    c = apply(walk, "final", seed=5)
    assert a.rotations.tobytes() == b.rotations.tobytes()
    assert a.rotations.tobytes() != c.rotations.tobytes()


def test_dropout_holds_last_seen_frame(walk):
    noisy, lost = apply_with_mask(walk, "dropout", seed=3, dropout_p=0.05, dropout_base="none")
    assert lost.any() and not lost[0]
    idx = np.flatnonzero(lost)
    np.testing.assert_array_equal(noisy.rotations[idx], noisy.rotations[idx - 1])
    np.testing.assert_allclose(np.abs(np.sum(noisy.rotations[~lost] * walk.rotations[~lost], -1)), 1.0, atol=1e-12)


def test_translation_noise_opt_in(walk):
    noisy = apply(walk, "final", seed=1, translation_sigma=0.01)
    assert np.std(noisy.translation - walk.translation) == pytest.approx(0.01, rel=0.05)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"model": "gaussian"}, "model must be one of"),
        ({"seed": -1}, "seed must be a non-negative integer"),
        ({"distort_p": 1.5}, "distort_p must be a probability"),
        ({"jitter_sd": -1.0}, "jitter_sd must be >= 0"),
        ({"sigma": 1.0}, "unknown noise parameter"),
        ({"root": "world"}, "root must be one of heading, thesis"),
    ],
)
def test_validation(walk, kwargs, message):
    args = {"model": "final", "seed": 0} | kwargs
    model, seed = args.pop("model"), args.pop("seed")
    with pytest.raises(ValueError, match=message):
        apply(walk, model, seed, **args)


def _turned(motion, angle, shift=(0.0, 0.0)):
    """The clip turned by ``angle`` about the vertical (y) through the origin, then moved on the floor."""
    yaw = np.array([0.0, np.sin(angle / 2), 0.0, np.cos(angle / 2)])
    q = motion.rotations.copy()
    q[:, 0] = processing.rotations.quat_multiply(yaw, q[:, 0])
    t = motion.translation @ processing.rotations.quat_to_matrix(yaw).T + np.array([shift[0], 0.0, shift[1]])
    return motion.replace(rotations=processing.rotations.normalise(q), translation=t)


@pytest.mark.parametrize("model", ["final", "initial", "dropout"])
def test_noise_metrics_do_not_depend_on_heading_or_floor_position(model):
    from processing import metrics

    clip = processing.load("deepmimic/walk").tile(6.0)
    reference = None
    for angle, shift in [(0.0, (0, 0)), (0.7, (1.5, -2.0)), (np.pi / 2, (0, 0)), (np.pi, (-3.0, 0.5)),
                         (-2.3, (0, 4.0))]:
        turned = _turned(clip, angle, shift)
        noisy = apply(turned, model, seed=8)
        figures = (metrics.mpjpe(noisy, turned), metrics.acceleration_error(noisy, turned))
        if reference is None:
            reference = figures
        np.testing.assert_allclose(figures, reference, rtol=1e-9)
        # the noisy clip is the noisy original turned and moved the same way
        np.testing.assert_allclose(noisy.positions(), _turned(apply(clip, model, seed=8), angle, shift).positions(),
                                   atol=1e-9)


def test_thesis_root_noise_depends_on_heading():
    # The thesis's literal model scales the root's world rotation vector, which holds the heading: the walk turned
    # by 180 degrees gets about three times the error (20 mm against 60 mm over seeds 0-4 when this was written).
    from processing import metrics

    clip = processing.load("deepmimic/walk").tile(5.0)

    def mean_error(c, **params):
        return np.mean([metrics.mpjpe(apply(c, "final", seed=s, **params), c) for s in range(5)])

    facing, turned = mean_error(clip, root="thesis"), mean_error(_turned(clip, np.pi), root="thesis")
    assert turned > 2 * facing
    assert mean_error(clip) == pytest.approx(mean_error(_turned(clip, np.pi)), rel=1e-9)


def test_clip_heading_is_the_mean_yaw():
    from processing.noise import clip_heading

    yaws = np.array([0.2, 0.4, 0.6])
    q = np.stack([np.zeros(3), np.sin(yaws / 2), np.zeros(3), np.cos(yaws / 2)], axis=1)
    h = clip_heading(-q)  # either quaternion sign
    assert 2 * np.arctan2(h[1], h[3]) == pytest.approx(0.4)
    with pytest.raises(ValueError, match="root must have shape"):
        clip_heading(np.zeros((3, 3)))
