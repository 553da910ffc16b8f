"""One Euro against its authors' published test data.

``groundTruth.csv`` of the authors' reference implementation (github.com/casiez/OneEuroFilter, commit 56126d8,
written by its C++ version): a noisy sine sampled at 120 Hz, filtered with min_cutoff = 1 Hz, beta = 0.1,
d_cutoff = 1 Hz. The first 40 rows, columns ``noisy`` and ``filtered``, printed there to 6 significant digits.
"""

from __future__ import annotations

import numpy as np

from processing.smoothing.modern import one_euro
from processing.smoothing.reference import one_euro_loop

GROUND_TRUTH = np.array([  # (noisy, filtered)
    (-0.0385099, -0.0385099),
    (-0.0280664, -0.0379872),
    (0.048622, -0.0334427),
    (0.111498, -0.0252696),
    (0.053026, -0.0207099),
    (0.120548, -0.0119912),
    (0.00972308, -0.0106507),
    (0.074193, -0.00526521),
    (-0.0236801, -0.00641239),
    (0.0462396, -0.00308863),
    (0.0892027, 0.00291027),
    (0.158329, 0.0135545),
    (0.0423086, 0.01552),
    (0.0887203, 0.0206024),
    (0.039102, 0.0218784),
    (0.140277, 0.030313),
    (0.156938, 0.0396331),
    (0.0961089, 0.0438101),
    (0.216881, 0.0572083),
    (0.067538, 0.057997),
    (0.0737634, 0.0591871),
    (0.0989231, 0.0621793),
    (0.148209, 0.0687489),
    (0.0959887, 0.0708137),
    (0.225627, 0.0829925),
    (0.292078, 0.100305),
    (0.185221, 0.107391),
    (0.133595, 0.109553),
    (0.216387, 0.118501),
    (0.316189, 0.135759),
    (0.156782, 0.137568),
    (0.164811, 0.139884),
    (0.167903, 0.142239),
    (0.273214, 0.153484),
    (0.305514, 0.166876),
    (0.342528, 0.182828),
    (0.334796, 0.196929),
    (0.210729, 0.198186),
    (0.401551, 0.217377),
    (0.267666, 0.222081),
])
CONFIG = {"min_cutoff": 1.0, "beta": 0.1, "d_cutoff": 1.0}


def test_one_euro_reproduces_the_authors_ground_truth():
    noisy, filtered = GROUND_TRUTH[:, :1], GROUND_TRUTH[:, 1]
    out = one_euro(noisy, 120.0, **CONFIG)[:, 0]
    # 1e-6: the file's 6 significant digits. The speed from the previous raw sample instead of the previous
    # filtered value (the reference code before 2023) is off by 0.046 on these rows.
    np.testing.assert_allclose(out, filtered, rtol=0, atol=1e-6)
    np.testing.assert_allclose(one_euro_loop(noisy, fps=120.0, **CONFIG)[:, 0], filtered, rtol=0, atol=1e-6)


def test_one_euro_filters_channels_independently():
    # Two channels at once give what each gives alone: the vectorised loop keeps no state across channels.
    both = np.stack([GROUND_TRUTH[:, 0], -2.0 * GROUND_TRUTH[:, 0]], axis=1)
    out = one_euro(both, 120.0, **CONFIG)
    np.testing.assert_allclose(out[:, 0], one_euro(both[:, :1], 120.0, **CONFIG)[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[:, 1], one_euro(both[:, 1:], 120.0, **CONFIG)[:, 0], rtol=0, atol=1e-15)
