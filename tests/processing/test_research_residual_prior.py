"""The residual prior's parts (research/residual_prior.py): its forward kinematics is the product's, the
untrained network leaves the spline as it is, and the faster copies of its training clips are the same motion."""

import numpy as np
import torch

import processing
from processing import forward_kinematics
from research.residual_prior import WINDOW, Ensemble, Residual, corrected, main, quaternion_fk, rate_copies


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


def test_rate_copies_are_every_kth_frame_of_every_other_long_enough_clip():
    walk = processing.load("deepmimic/walk")
    long = walk.replace(rotations=np.tile(walk.rotations, (8, 1, 1))[: 3 * WINDOW],
                        translation=np.tile(walk.translation, (8, 1))[: 3 * WINDOW])
    short = long.replace(rotations=long.rotations[: 2 * WINDOW], translation=long.translation[: 2 * WINDOW])
    copies = rate_copies([long, walk, short], [2, 3])
    # Every other clip: the first and the third; the third (128 frames) is too short for a third of its rate.
    assert [(c.n_frames, c.fps) for c in copies] == [(96, walk.fps / 2), (64, walk.fps / 2), (64, walk.fps / 3)]
    np.testing.assert_array_equal(copies[2].rotations, long.rotations[::3])
    np.testing.assert_array_equal(copies[2].translation, long.translation[::3])
    np.testing.assert_array_equal(copies[1].rotations, short.rotations[::2])


def test_a_rate_below_two_is_refused_before_anything_is_read(tmp_path, capsys):
    assert main(["train", "--retargeted", str(tmp_path / "absent"), "--rates", "1", "--out",
                 str(tmp_path / "p.pt")]) == 2
    assert "--rates must be integers of at least 2, got [1]" in capsys.readouterr().err


def test_an_ensemble_corrects_by_its_networks_mean():
    rng = np.random.default_rng(1)
    y = rng.normal(size=(70, 3))
    g = y + rng.normal(scale=0.1, size=y.shape)
    torch.manual_seed(0)
    trained, untrained = Residual(8), Residual(8)
    torch.nn.init.normal_(trained.out.weight, std=0.1)
    alone = corrected(trained, y, g) - g
    np.testing.assert_allclose(corrected(Ensemble([trained, untrained]), y, g) - g, alone / 2, atol=1e-6)


def test_distillation_aims_at_the_teachers_pose_not_the_clean_one(tmp_path):
    # `train --teachers`: the loss compares the student's pose with its teachers' (their mean correction), so a
    # network taught by itself has nothing to learn, and one taught by the untrained network (the spline) is
    # pulled back to the spline, a different target from the clean pose.
    from processing.evaluation.cases import prepare_clip
    from processing.resources import packaged
    from research.aae_budget import without_spline
    from research.residual_prior import _loss, _windows

    clean = prepare_clip("deepmimic/walk", 5.0)
    d = _windows([(clean, processing.noise.apply(clean, "final", seed=0))],
                 without_spline(packaged("deepmimic_lstm.pt"), tmp_path), WINDOW)
    idx = torch.arange(len(d["F"]))
    torch.manual_seed(0)
    student, spline = Residual(8), Residual(8)
    torch.nn.init.normal_(student.out.weight, std=0.2)
    with torch.no_grad():
        itself, to_spline, to_clean = (_loss(student, d, idx, 0.1, teacher)[0] for teacher in (student, spline, None))
        spline_to_clean = _loss(spline, d, idx, 0.1)[0]
    assert itself < 1e-5  # the loss's own floor: sqrt(1e-12) per joint and frame
    assert to_spline > 100 * itself
    assert abs(float(to_clean - to_spline)) > 0.1 * float(to_spline)
    assert float(spline_to_clean) > 0 and _loss(spline, d, idx, 0.1, spline)[0] < 1e-5
