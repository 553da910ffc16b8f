"""The residual prior's parts (research/residual_prior.py): its forward kinematics is the product's, and the
untrained network leaves the spline as it is."""

import numpy as np
import torch

import processing
from processing import forward_kinematics
from research.residual_prior import Residual, corrected, quaternion_fk


def test_quaternion_fk_gives_the_products_positions():
    # The training loss is taken on these positions; they must be what the metrics score.
    for name in ("deepmimic/cartwheel", "deepmimic/walk"):
        m = processing.load(name)
        got = quaternion_fk(torch.tensor(m.rotations[None]), torch.tensor(m.translation[None]),
                            torch.tensor(m.skeleton.offsets[None]), m.skeleton.parents.tolist())[0].numpy()
        np.testing.assert_allclose(got, forward_kinematics(m.skeleton, m.rotations, m.translation), atol=1e-12)


def test_untrained_residual_is_the_spline_and_a_trained_one_moves_only_moving_channels():
    rng = np.random.default_rng(0)
    y = rng.normal(size=(80, 6))
    y[:, 2] = 0.5  # a fixed joint's channel
    g = y + rng.normal(scale=0.1, size=y.shape)
    net = Residual()
    np.testing.assert_array_equal(corrected(net, y, g), g)
    torch.nn.init.normal_(net.out.weight, std=0.1)
    out = corrected(net, y, g)
    assert np.all(np.abs(out - g)[:, [0, 1, 3, 4, 5]].max(axis=0) > 0)
    np.testing.assert_array_equal(out[:, 2], g[:, 2])
