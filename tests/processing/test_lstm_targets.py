"""The targets script's paired figures (research/targets.py)."""

import numpy as np
import pytest

from research.targets import _pct, main, paired_difference


def _table(rng: np.random.Generator, n: int = 40) -> np.ndarray:
    noise = rng.uniform(50, 100, size=(n, 2))
    return np.column_stack([noise * rng.uniform(0.2, 0.9, size=(n, 2)), noise])


def test_paired_difference_is_the_difference_of_the_pooled_percentages_with_its_interval():
    rng = np.random.default_rng(0)
    a, b = _table(rng), _table(rng)
    b[:, 2:] = a[:, 2:]  # the same cases: the same noise
    d, ci = paired_difference(a, b)
    np.testing.assert_allclose(d, _pct(a[None])[0] - _pct(b[None])[0])
    assert np.all(ci[:, 0] <= d) and np.all(d <= ci[:, 1])
    same, same_ci = paired_difference(a, a)
    np.testing.assert_array_equal(same, 0.0)
    np.testing.assert_array_equal(same_ci, 0.0)
    # A method 10 % better on every case is better with an interval that excludes zero.
    better = a.copy()
    better[:, :2] *= 0.9
    d, ci = paired_difference(better, a)
    assert np.all(ci[:, 1] < 0)
    with pytest.raises(ValueError, match="same cases"):
        paired_difference(a, a[:-1])


def test_baseline_column_of_a_checkpoint_against_itself_is_zero(capsys):
    from processing.smoothing.lstm.method import DEFAULT_MODELS

    code = main(["--seeds", "1", "--sets", "test", "--conditions", "final",
                 "--baseline", DEFAULT_MODELS["deepmimic_humanoid"]])
    assert code == 0
    row = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| test split")][0]
    assert row.endswith("| +0.00 [+0.00, +0.00] | +0.00 [+0.00, +0.00] |")
