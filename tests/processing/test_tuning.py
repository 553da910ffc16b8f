"""The parameter searches on tiny cases whose best parameter is known."""

from __future__ import annotations

import json

import numpy as np
import pytest

from processing.evaluation.cases import Case, Score, make_cases, score_positions
from processing.motion import Motion
from processing.skeletons import DEEPMIMIC_HUMANOID
from processing.tuning import load_result, tune, tuned_params
from processing.tuning.objective import Errors, Evaluator
from processing.tuning.search import Dim, mean_error_search
from processing.tuning.thesis import adaptive_grid_search, average_params, standard_grid_search


class QuadraticBowl:
    """An objective with a known minimum per case: MPJPE = 1 + (s - best_i)^2 * 1e4, AAE constant.

    Stands in for the smoothing of case i, so the search logic can be checked against exact answers.
    """

    def __init__(self, bests: list[float]) -> None:
        self.bests = np.array(bests)
        self.n_cases = len(bests)
        self.calls = 0

    def label(self, i):
        return f"case {i}"

    def prefetch(self, method, points, indices=None):
        pass

    def errors(self, method, params, indices=None):
        idx = list(range(len(self.bests))) if indices is None else list(indices)
        self.calls += 1
        s = params["s"]
        mpjpe = 1.0 + (s - self.bests[idx]) ** 2 * 1e4
        ones = np.ones(len(idx))
        return Errors(mpjpe=mpjpe, aae=ones, noise_mpjpe=2 * ones, noise_aae=2 * ones)

    def rejection(self, method, params):
        return None


GRID = {"s": (0.0019, 0.0030, 0.0050, 0.012, 0.019)}


def test_standard_grid_search_averages_the_per_case_winners() -> None:
    ev = QuadraticBowl([0.0031, 0.0049, 0.0118, 0.0029])  # nearest grid points 0.003, 0.005, 0.012, 0.003
    got = standard_grid_search(ev, "bspline", 0.5, GRID)
    assert [c["best"]["s"] for c in got["per_case"]] == [0.0030, 0.0050, 0.012, 0.0030]
    assert got["params"]["s"] == pytest.approx((0.003 + 0.005 + 0.012 + 0.003) / 4)


def test_adaptive_grid_search_recentres_on_the_last_five_winners() -> None:
    ev = QuadraticBowl([0.0041] * 7)
    got = adaptive_grid_search(ev, "bspline", 0.5, GRID)
    first, second = got["per_case"][0], got["per_case"][1]
    assert first["grid"]["s"] == list(GRID["s"]) and first["best"]["s"] == 0.0050
    # Re-centred on 0.005 at half the (geometric) spread: the middle point is the centre itself.
    assert 0.0050 in second["grid"]["s"] and max(second["grid"]["s"]) < 0.019
    assert abs(second["best"]["s"] - 0.0041) < abs(0.0050 - 0.0041)  # the finer grid gets closer
    assert all(abs(c["best"]["s"] - 0.0041) <= abs(0.0050 - 0.0041) for c in got["per_case"])


def test_average_params_rounds_windows_to_odd_and_orders_to_integers() -> None:
    used, raw = average_params([{"window_length": 17, "polyorder": 3}, {"window_length": 23, "polyorder": 4}])
    assert raw == {"window_length": 20.0, "polyorder": 3.5}
    assert used == {"window_length": 21, "polyorder": 4}


def test_mean_error_search_finds_the_minimum_of_the_mean_not_the_mean_of_winners() -> None:
    # The mean of squared distances is minimal at the mean of the bests: 0.0054. The optimiser must find it
    # between the grid points, closer than the grid can.
    ev = QuadraticBowl([0.0031, 0.0049, 0.0082])
    dims = (Dim("s", GRID["s"], "log", low=1e-4, high=0.1),)
    got = mean_error_search(ev, "bspline", 0.5, dims)
    assert got["params"]["s"] == pytest.approx(0.0054, rel=0.01)
    assert got["objective"] <= got["grid_best"]["objective"]
    assert {t["stage"] for t in got["trace"]} == {"grid", "optimiser"}
    assert "minimize_scalar" in got["optimiser"]


def _constant_case(seed: int) -> Case:
    """A constant pose with white jitter on its quaternions: more smoothing is always better."""
    rng = np.random.default_rng(seed)
    n_frames, n_joints = 60, DEEPMIMIC_HUMANOID.n_joints
    q0 = rng.normal(size=(1, n_joints, 4))
    q0 /= np.linalg.norm(q0, axis=-1, keepdims=True)
    clean_q = np.repeat(q0, n_frames, axis=0)
    noisy_q = clean_q + 0.02 * rng.normal(size=clean_q.shape)
    noisy_q /= np.linalg.norm(noisy_q, axis=-1, keepdims=True)
    translation = np.tile([0.0, 0.9, 0.0], (n_frames, 1))
    clean = Motion(clean_q, translation, 30.0, DEEPMIMIC_HUMANOID, clip=f"constant-{seed}")
    noisy = clean.replace(rotations=noisy_q)
    ref = clean.positions()
    return Case(f"constant-{seed}", seed, clean, noisy, ref, score_positions(noisy.positions(), ref))


def test_thesis_searches_on_real_smoothing_pick_the_strongest_smoothing_for_a_constant_pose() -> None:
    ev = Evaluator([_constant_case(0), _constant_case(1)])
    grid = {"window_length": (5, 11, 21), "polyorder": (1, 3)}
    got = standard_grid_search(ev, "savgol", 0.5, grid)
    assert [c["best"] for c in got["per_case"]] == [{"window_length": 21, "polyorder": 1}] * 2
    des = standard_grid_search(ev, "des", 0.5, {"alpha": (0.2, 0.6, 1.0), "beta": (0.0, 0.3)})
    assert des["params"] == {"alpha": 0.2, "beta": 0.0}
    assert ev.errors("savgol", {"window_length": 21, "polyorder": 1}).mpjpe.max() < ev.cases[0].noise.mpjpe


def test_an_infeasible_grid_point_is_skipped_and_recorded() -> None:
    ev = Evaluator([_constant_case(0)])
    assert ev.errors("savgol", {"window_length": 61, "polyorder": 1}) is None  # longer than the 60 frames
    assert "must not exceed the clip's 60 frames" in ev.rejection("savgol", {"window_length": 61, "polyorder": 1})
    got = standard_grid_search(ev, "savgol", 0.5, {"window_length": (21, 61), "polyorder": (1,)})
    assert got["params"] == {"window_length": 21, "polyorder": 1}


def test_evaluator_caches_each_case_and_parameter_set_once() -> None:
    ev = Evaluator([_constant_case(0), _constant_case(1)])
    a = ev.errors("gaussian", {"sigma": 2.0})
    b = ev.errors("gaussian", {"sigma": 2.0}, [1])
    assert ev.computed == 2 and b.mpjpe[0] == a.mpjpe[1]
    np.testing.assert_allclose(a.normalised(1.0), a.mpjpe / a.noise_mpjpe)


def test_tune_writes_a_reproducible_result_that_tuned_params_reads(tmp_path) -> None:
    train = make_cases(["deepmimic/walk", "deepmimic/run"], "final", [0], tile_seconds=0)
    val = make_cases(["deepmimic/punch"], "final", [0], tile_seconds=0)
    results = [tune(train, val, methods=["gaussian", "des"], weights=[0.5], config={"clips": ["x"]})
               for _ in range(2)]
    text = [json.dumps(r, indent=1) for r in results]
    assert text[0] == text[1]  # byte-identical for the same inputs
    path = tmp_path / "tune.json"
    path.write_text(text[0])
    doc = load_result(path)
    entry = doc["results"]["des"]["0.5"]
    assert set(entry) == {"mean_error", "standard_grid", "adaptive_grid"}
    assert set(doc["results"]["gaussian"]["0.5"]) == {"mean_error"}
    for e in entry.values():
        assert e["train"]["mpjpe_pct"] > 0 and e["validation"]["aae_pct"] > 0
    # The mean-error search is best on its own objective (the training mean), never worse than the thesis's.
    assert entry["mean_error"]["train"]["objective"] <= entry["standard_grid"]["train"]["objective"]
    assert entry["mean_error"]["train"]["objective"] <= entry["adaptive_grid"]["train"]["objective"]
    sigma = tuned_params(doc, "gaussian", 0.5)["sigma"]
    assert isinstance(sigma, str) and sigma.endswith("s")
    with pytest.raises(ValueError, match="no weight 0.75 for des"):
        tuned_params(doc, "des", 0.75)
    with pytest.raises(ValueError, match="no method 'savgol'"):
        tuned_params(doc, "savgol", 0.5)


def test_bad_tune_inputs_are_value_errors(tmp_path) -> None:
    cases = [_constant_case(0)]
    with pytest.raises(ValueError, match="no search space"):
        tune(cases, cases, methods=["lstm"])
    with pytest.raises(ValueError, match=r"weights must be numbers in \[0, 1\]"):
        tune(cases, cases, methods=["gaussian"], weights=[1.5])
    bad = tmp_path / "x.json"
    bad.write_text("{}")
    with pytest.raises(ValueError, match="not a tune result"):
        load_result(bad)
    with pytest.raises(ValueError, match="no such tune result"):
        load_result(tmp_path / "missing.json")


def test_score_is_pooled_by_frames() -> None:
    from processing.evaluation.cases import pooled

    mpjpe, aae = pooled([Score(10.0, 1.0, 10), Score(40.0, 4.0, 40)])
    assert mpjpe == pytest.approx((100 + 1600) / 50)
    assert aae == pytest.approx((8 + 152) / 46)
