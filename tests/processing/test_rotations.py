"""Rotation vectors from quaternions: scipy's ``as_rotvec`` is the reference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from processing import rotations as rot


def _quats(angles: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    axes = rng.normal(size=(len(angles), 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return np.concatenate([np.sin(angles / 2)[:, None] * axes, np.cos(angles / 2)[:, None]], axis=1)


def test_rotation_vectors_equal_scipys_from_the_identity_to_nearly_pi():
    rng = np.random.default_rng(0)
    angles = np.concatenate([[0.0, 1e-300, 1e-12, 1e-6], rng.uniform(0, np.pi, 2000), [np.pi - 1e-6, np.pi - 1e-9]])
    q = _quats(angles, rng)
    q[::3] *= -1  # the other hemisphere: the same rotation
    q[1::5] *= 2.5  # not unit length: scipy normalises
    got = rot.quat_to_rotvec(q.reshape(-1, 2, 4)).reshape(-1, 3)  # any leading shape
    np.testing.assert_allclose(got, Rotation.from_quat(q).as_rotvec(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), angles, rtol=0, atol=1e-9)


def test_a_half_turn_is_pi_about_its_axis_either_way():
    q = _quats(np.array([np.pi]), np.random.default_rng(1))
    got, ref = rot.quat_to_rotvec(q)[0], Rotation.from_quat(q).as_rotvec()[0]
    assert np.linalg.norm(got) == pytest.approx(np.pi, abs=1e-12)
    np.testing.assert_allclose(np.abs(got), np.abs(ref), atol=1e-12)  # +pi or -pi about the axis: one rotation


def test_a_bad_shape_is_named():
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 4\)"):
        rot.quat_to_rotvec(np.zeros((3, 3)))
