"""Metrics on analytic cases."""

from __future__ import annotations

import numpy as np
import pytest

import processing
from processing.metrics import acceleration_error, mpjpe, per_joint_acceleration_error, per_joint_mpjpe


def test_constant_offset():
    rng = np.random.default_rng(0)
    ref = rng.normal(size=(50, 4, 3))
    est = ref + np.array([0.003, 0.004, 0.0])  # 5 mm everywhere
    assert mpjpe(est, ref) == pytest.approx(5.0)
    assert acceleration_error(est, ref) == pytest.approx(0.0, abs=1e-9)
    assert mpjpe(est, ref, root_relative=True) == pytest.approx(0.0, abs=1e-12)


def test_parabola_acceleration():
    t = np.arange(20.0)[:, None, None]
    a = np.array([0.001, -0.002, 0.002])  # metres per frame^2 coefficient of t^2
    est = np.broadcast_to(a * t**2, (20, 3, 3))
    ref = np.zeros_like(est)
    # second difference of a t^2 is 2a: |2a| = 2 * 3 mm
    assert acceleration_error(est, ref) == pytest.approx(6.0)
    np.testing.assert_allclose(per_joint_acceleration_error(est, ref), 6.0)


def test_per_joint_and_motion_inputs():
    m = processing.load("deepmimic/walk")
    noisy = processing.noise.apply(m, "final", seed=0)
    pj = per_joint_mpjpe(noisy, m)
    assert pj.shape == (15,) and pj[0] == 0.0  # the root position is not perturbed
    assert mpjpe(noisy, m) == pytest.approx(pj.mean())
    assert mpjpe(m, m) == 0.0 and acceleration_error(m, m) == 0.0


def test_errors():
    with pytest.raises(ValueError, match="same shape"):
        mpjpe(np.zeros((3, 2, 3)), np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="at least 3 frames"):
        acceleration_error(np.zeros((2, 2, 3)), np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match="shape \\(T, J, 3\\)"):
        mpjpe(np.zeros((3, 3)), np.zeros((3, 3)))
