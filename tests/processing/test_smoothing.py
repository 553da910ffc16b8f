"""Each smoothing filter against its definition, and the registry's validation."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from processing.motion import Motion
from processing.skeletons import DEEPMIMIC_HUMANOID
from processing.smoothing import get, names, resolve, smooth, smooth_channels
from processing.smoothing.classical import savgol_max_polyorder
from processing.smoothing.reference import bspline_loop, des_loop, one_euro_loop, savgol_loop

CHANNEL_METHODS = [n for n in names() if n != "lstm"]
RNG_SEED = 20240601


def _random_unit_quaternions(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    q = rng.normal(size=shape + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _motion(rotations: np.ndarray, fps: float = 30.0) -> Motion:
    n_frames = rotations.shape[0]
    translation = np.column_stack([np.linspace(0, 1, n_frames), np.full(n_frames, 0.9), np.zeros(n_frames)])
    return Motion(rotations=rotations, translation=translation, fps=fps, skeleton=DEEPMIMIC_HUMANOID)


def _noisy_motion(n_frames: int = 90, seed: int = RNG_SEED) -> Motion:
    """A smooth random rotation path per joint with jitter and some hemisphere sign flips."""
    rng = np.random.default_rng(seed)
    n_joints = DEEPMIMIC_HUMANOID.n_joints
    base = _random_unit_quaternions(rng, (n_joints,))
    t = np.linspace(0.0, 2.0 * np.pi, n_frames)[:, None, None]
    path = base + 0.3 * np.sin(t + rng.uniform(0, 6, size=(1, n_joints, 4))) + 0.02 * rng.normal(
        size=(n_frames, n_joints, 4)
    )
    q = path / np.linalg.norm(path, axis=-1, keepdims=True)
    q[rng.random((n_frames, n_joints)) < 0.2] *= -1.0  # the same rotations, stored with either sign
    return _motion(q)


# -- each filter against its definition ------------------------------------------------------------------


@pytest.mark.parametrize("polyorder", [0, 2, 3, 5])
def test_savgol_keeps_a_polynomial_of_its_order(polyorder: int) -> None:
    rng = np.random.default_rng(polyorder)
    t = np.linspace(-1.0, 1.0, 60)[:, None]
    coefficients = rng.normal(size=(polyorder + 1, 7))
    x = sum(coefficients[k] * t**k for k in range(polyorder + 1))
    y = smooth_channels(x, "savgol", fps=30, window_length=15, polyorder=polyorder)
    np.testing.assert_allclose(y, x, atol=1e-9)
    # ...while two orders more are changed (an even order also keeps the next odd one inside the clip), so
    # this test would catch a filter that does nothing.
    bumped = x + 5.0 * t ** (polyorder + 2)
    z = smooth_channels(bumped, "savgol", fps=30, window_length=15, polyorder=polyorder)
    assert np.max(np.abs(z - bumped)) > 1e-6


@pytest.mark.parametrize("method", CHANNEL_METHODS)
def test_every_method_keeps_a_constant_rotation(method: str) -> None:
    rng = np.random.default_rng(1)
    q = np.repeat(_random_unit_quaternions(rng, (1, DEEPMIMIC_HUMANOID.n_joints)), 80, axis=0)
    out = smooth(_motion(q), method)
    np.testing.assert_allclose(out.rotations, q, atol=1e-9)


def test_des_equals_a_literal_loop_of_eq_2_3() -> None:
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.normal(size=(120, 9)), axis=0)
    for alpha, beta, h in [(0.51, 0.09, 0), (0.7, 0.05, 0), (0.1, 0.4, 1), (1.0, 0.3, 0), (0.3, 0.0, 2.5),
                           (0.9, 1.0, 0.5)]:
        np.testing.assert_allclose(
            smooth_channels(x, "des", fps=30, alpha=alpha, beta=beta, horizon=h),
            des_loop(x, alpha=alpha, beta=beta, horizon=h), rtol=1e-10, atol=1e-10,
        )


def test_des_by_hand() -> None:
    # alpha = beta = 0.5 on 0, 2, 2: a = 0 | 0.5*2 + 0.5*(0+0) = 1, b = 0.5*1 = 0.5 | 0.5*2 + 0.5*1.5 = 1.75,
    # b = 0.5*0.75 + 0.5*0.5 = 0.625; with h = 2 the forecasts a + 2b are 0 | 2 | 3.
    y = smooth_channels(np.array([0.0, 2.0, 2.0]), "des", fps=30, alpha=0.5, beta=0.5)
    np.testing.assert_allclose(y, [0.0, 1.0, 1.75])
    y = smooth_channels(np.array([0.0, 2.0, 2.0]), "des", fps=30, alpha=0.5, beta=0.5, horizon=2)
    np.testing.assert_allclose(y, [0.0, 2.0, 3.0])


@pytest.mark.parametrize("window_length", [5, 11, 21, 39, 61, 101, 201])
def test_savgol_keeps_polynomials_up_to_its_validated_order_limit(window_length: int) -> None:
    polyorder = savgol_max_polyorder(window_length)
    t = np.linspace(-1.0, 1.0, 3 * window_length)[:, None]
    x = sum(np.random.default_rng(window_length).normal(size=(1, 3)) * t**k for k in range(polyorder + 1))
    y = smooth_channels(x, "savgol", fps=30, window_length=window_length, polyorder=polyorder)
    assert np.abs(y - x).max() < 1e-3 * np.abs(x).max()


def test_vectorised_filters_equal_the_per_channel_loops() -> None:
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(scale=0.01, size=(100, 12)), axis=0)
    np.testing.assert_allclose(
        smooth_channels(x, "bspline", fps=30, s=0.002), bspline_loop(x, s=0.002), atol=1e-12
    )
    np.testing.assert_allclose(
        smooth_channels(x, "savgol", fps=30, window_length=21, polyorder=3),
        savgol_loop(x, window_length=21, polyorder=3), atol=1e-12,
    )


def test_one_euro_equals_the_per_sample_reference() -> None:
    rng = np.random.default_rng(8)
    x = np.cumsum(rng.normal(scale=0.05, size=(150, 5)), axis=0)
    for params in ({"min_cutoff": 1.0, "beta": 0.0, "d_cutoff": 1.0},
                   {"min_cutoff": 0.3, "beta": 4.0, "d_cutoff": 2.0}):
        np.testing.assert_allclose(smooth_channels(x, "one_euro", fps=60, **params),
                                   one_euro_loop(x, fps=60, **params), rtol=1e-10, atol=1e-12)


def test_bspline_with_s_zero_interpolates() -> None:
    rng = np.random.default_rng(4)
    x = rng.normal(size=(50, 6))
    np.testing.assert_allclose(smooth_channels(x, "bspline", fps=30, s=0.0), x, atol=1e-10)
    smoothed = smooth_channels(x, "bspline", fps=30, s=5.0)
    residual = np.sum((smoothed - x) ** 2, axis=0)
    assert np.all(residual <= 5.0 * (1 + 1e-3)) and np.all(residual > 0.5)  # the condition s, and it smooths


@pytest.mark.parametrize("method", ["des", "one_euro"])
def test_causal_methods_do_not_look_ahead(method: str) -> None:
    rng = np.random.default_rng(5)
    x = rng.normal(size=(60, 4))
    changed = x.copy()
    changed[40:] += 3.0
    a, b = smooth_channels(x, method, fps=30), smooth_channels(changed, method, fps=30)
    np.testing.assert_array_equal(a[:40], b[:40])
    assert not np.allclose(a[40:], b[40:])
    assert get(method).causal


def test_one_euro_follows_fast_motion_more_with_beta() -> None:
    fps = 60.0
    t = np.arange(240) / fps
    ramp = np.where(t > 1.0, (t - 1.0) * 2.0, 0.0)[:, None]
    lag_still = np.abs(smooth_channels(ramp, "one_euro", fps=fps, min_cutoff=0.5, beta=0.0) - ramp).max()
    lag_fast = np.abs(smooth_channels(ramp, "one_euro", fps=fps, min_cutoff=0.5, beta=5.0) - ramp).max()
    assert lag_fast < 0.5 * lag_still


def test_butterworth_removes_high_frequencies_and_keeps_low_ones() -> None:
    fps = 60.0
    t = np.arange(300) / fps
    slow, fast = np.sin(2 * np.pi * 0.5 * t), 0.3 * np.sin(2 * np.pi * 15.0 * t)
    y = smooth_channels((slow + fast)[:, None], "butterworth", fps=fps, cutoff=4.0, order=4)[:, 0]
    assert np.sqrt(np.mean((y - slow)[30:-30] ** 2)) < 0.1 * np.sqrt(np.mean(fast**2))


def test_gaussian_keeps_the_mean_and_reduces_the_variance_of_noise() -> None:
    rng = np.random.default_rng(6)
    x = rng.normal(size=(2000, 3))
    y = smooth_channels(x, "gaussian", fps=30, sigma=3.0)
    # White noise through a Gaussian kernel of sigma frames keeps 1 / (2 sigma sqrt(pi)) of its variance.
    np.testing.assert_allclose(y[50:-50].var(axis=0), 1 / (2 * 3.0 * np.sqrt(np.pi)), rtol=0.15)


# -- on motions ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", CHANNEL_METHODS)
def test_output_is_unit_quaternions_without_nan(method: str) -> None:
    noisy = _noisy_motion()
    out = smooth(noisy, method)
    assert out.rotations.shape == noisy.rotations.shape
    assert np.all(np.isfinite(out.rotations))
    np.testing.assert_allclose(np.linalg.norm(out.rotations, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(out.translation, noisy.translation)  # translation left alone by default
    assert out.fps == noisy.fps and out.skeleton is noisy.skeleton


def test_sign_flips_are_unrolled_before_filtering() -> None:
    # Flipping the stored sign of frames must not change the smoothed rotations (q and -q are one rotation).
    noisy = _noisy_motion()
    flipped = noisy.rotations.copy()
    flipped[1::2] *= -1.0
    a = smooth(noisy, "savgol", window_length=11, polyorder=2).rotations
    b = smooth(noisy.replace(rotations=flipped), "savgol", window_length=11, polyorder=2).rotations
    dots = np.abs(np.sum(a * b, axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)


def test_translation_is_smoothed_only_when_asked() -> None:
    noisy = _noisy_motion()
    jittered = noisy.translation + 0.01 * np.random.default_rng(7).normal(size=noisy.translation.shape)
    m = noisy.replace(translation=jittered)
    out = smooth(m, "gaussian", sigma=2.0, translation=True)
    def jitter(x: np.ndarray) -> float:
        return float(np.abs(np.diff(x, 2, axis=0)).mean())

    assert jitter(out.translation) < 0.5 * jitter(jittered)
    assert not np.array_equal(out.rotations, m.rotations)


# -- parameters -------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("method", "params", "message"),
    [
        ("savgol", {"window_length": 20}, "'window_length' must be odd, got 20"),
        ("savgol", {"window_length": 91}, "must not exceed the clip's 90 frames"),
        ("savgol", {"window_length": 11, "polyorder": 11}, "'polyorder' (11) must be below window_length"),
        ("savgol", {"window_length": 11.5}, "whole number of frames"),
        ("savgol", {"window_length": 21, "polyorder": 18}, "'polyorder' (18) must be at most 12 for window_length 21"),
        ("savgol", {"window_length": "ten"}, 'number of frames or seconds such as "0.5s"'),
        ("des", {"alpha": 0.0}, "'alpha' must be in (0, 1], got 0"),
        ("des", {"alpha": 1.2}, "'alpha' must be in (0, 1], got 1.2"),
        ("des", {"beta": -0.1}, "'beta' must be in [0, 1]"),
        ("des", {"alpha": float("nan")}, "must be a finite number"),
        ("bspline", {"s": -1.0}, "'s' must be >= 0"),
        ("butterworth", {"cutoff": 15.0}, "below the Nyquist frequency 15 Hz"),
        ("butterworth", {"order": 9}, "'order' must be in [1, 8]"),
        ("gaussian", {"sigma": 0}, "'sigma' must be > 0"),
        ("one_euro", {"min_cutoff": -1.0}, "'min_cutoff' must be > 0 Hz"),
        ("savgol", {"windowlength": 11}, "no parameter 'windowlength' (its parameters: window_length"),
        ("nope", {}, "unknown smoothing method 'nope'; known methods: bspline, butterworth, des"),
    ],
)
def test_bad_parameters_are_value_errors_naming_the_parameter_and_limit(method, params, message) -> None:
    with pytest.raises(ValueError) as info:
        smooth(_noisy_motion(n_frames=90), method, **params)
    assert message in str(info.value)


def test_butterworth_needs_a_clip_longer_than_its_padding() -> None:
    with pytest.raises(ValueError, match="needs a clip longer than 15 frames"):
        smooth(_noisy_motion(n_frames=15), "butterworth", cutoff=3.0, order=4)


def test_seconds_are_converted_with_the_clip_fps_and_recorded() -> None:
    assert resolve("savgol", {"window_length": "0.7s"}, n_frames=200, fps=30)["window_length"] == 21
    assert resolve("savgol", {"window_length": "0.7s"}, n_frames=200, fps=60)["window_length"] == 43
    assert resolve("savgol", {"window_length": "0.5s"}, n_frames=200, fps=16)["window_length"] == 9
    assert resolve("gaussian", {"sigma": "0.1s"}, n_frames=200, fps=60)["sigma"] == pytest.approx(6.0)
    assert resolve("des", {}, n_frames=200, fps=30) == {"alpha": 0.51, "beta": 0.09, "horizon": 0.0}
    with pytest.raises(ValueError, match="'alpha' must be a number of units, got '0.5s'"):
        resolve("des", {"alpha": "0.5s"}, n_frames=200, fps=30)


def test_the_same_call_gives_identical_bytes() -> None:
    noisy = _noisy_motion()
    for method in CHANNEL_METHODS:
        assert smooth(noisy, method).rotations.tobytes() == smooth(noisy, method).rotations.tobytes()


def test_importing_the_package_does_not_load_torch_and_lists_lstm() -> None:
    code = "import sys, processing.smoothing as s; print('lstm' in s.names(), 'torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["True", "False"]


# -- properties over the whole parameter space --------------------------------------------------------------

_RANGES = {
    "bspline": {"s": (0.0, 1.0)}, "spline": {"s": (0.0, 1.0)},
    "des": {"alpha": (1e-3, 1.0), "beta": (0.0, 1.0), "horizon": (0.0, 10.0)},
    "savgol": {}, "gaussian": {"sigma": (0.1, 20.0)},
    "one_euro": {"min_cutoff": (0.01, 30.0), "beta": (0.0, 100.0), "d_cutoff": (0.01, 30.0)},
    "butterworth": {"cutoff": (0.1, 14.9)}, "spline_gcv": {"gamma": (1.0, 10.0)},
    "spline_prior": {"gamma": (1.0, 10.0)},
}


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(method=st.sampled_from(CHANNEL_METHODS), data=st.data(), seed=st.integers(0, 2**16))
def test_any_valid_parameters_give_unit_quaternions(method: str, data, seed: int) -> None:
    params = {k: data.draw(st.floats(lo, hi), label=k) for k, (lo, hi) in _RANGES[method].items()}
    if method == "savgol":
        window = data.draw(st.integers(1, 30), label="half window") * 2 + 1
        top = savgol_max_polyorder(window)
        params = {"window_length": window, "polyorder": data.draw(st.integers(0, top), label="polyorder")}
    if method == "butterworth":
        params["order"] = data.draw(st.integers(1, 8), label="order")
    out = smooth(_noisy_motion(n_frames=64, seed=seed), method, **params)
    assert np.all(np.isfinite(out.rotations))
    np.testing.assert_allclose(np.linalg.norm(out.rotations, axis=-1), 1.0, atol=1e-12)
