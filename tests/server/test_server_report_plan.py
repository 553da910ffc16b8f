"""The report checks the analysis it ran against the bundle's study record and states what it could detect."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from server_helpers import SQLITE_ONLY

from server import synthetic
from server.bundle import publish, read_bundle
from server.db import get_session
from server.report import build, plan_check
from server.report.tidy import design_from_db, rows_from_db

SMALL = Path(__file__).resolve().parents[1] / "stimuli" / "small.yaml"


@pytest.fixture(scope="module")
def built(small_bundle):
    """The small survey built by the real builder, with its record.json (tests/conftest.py: once per session)."""
    return small_bundle[0]


def _report(app, client, path: Path, survey_id: str):
    bundle = read_bundle(path)
    with app.app_context():
        publish(get_session(), bundle)
        get_session().commit()
    order = ["ground_truth", "savgol", "bspline", "smooth_more", "des", "noisy", "broken"]
    quality = {v: -float(i) for i, v in enumerate(order)}
    ranker = synthetic.thurstone_ranker({"jitter": quality, "naturalness": quality})
    synthetic.run_participants(client, survey_id, bundle.key, 10, ranker, seed=3)
    with app.app_context():
        rows = rows_from_db(get_session(), survey_id)
        design = design_from_db(get_session(), survey_id)
    return build.compute(survey_id, rows, n_boot=200, seed=0, design=design, with_figures=False)


@SQLITE_ONLY
def test_report_of_a_recorded_bundle_ran_the_recorded_analysis(app, client, built):
    rep = _report(app, client, built, "small")
    items = {r["item"]: r for r in rep.tables["plan_check"]}
    assert {"alpha", "power", "effect", "min_fps", "exclude_flagged", "criteria", "tests.omnibus",
            "tests.correction"} <= set(items)
    assert all(r["as_recorded"] == "true" for r in rep.tables["plan_check"]), rep.tables["plan_check"]
    assert rep.tables["plan_deviations"] == []
    assert items["criteria"]["ran"] == "jitter, naturalness"
    # The power line: one per panel, the same simulation as `jitterlab plan` on the panel's design.
    lines = rep.tables["power"]
    assert [line["panel"] for line in lines] == [label for label, r in rep.panels.items() if r is not None]
    for line in lines:
        assert line["n_participants"] == 10 and line["k_methods"] == 6
        assert 0 < line["detectable_ranks"] < 5
        assert f"with 10 participants the smallest difference detectable at 80% power was " \
               f"{line['detectable_ranks']:.2f} ranks" == line["sentence"]


@SQLITE_ONLY
def test_every_deviation_from_the_record_is_listed(app, client, built, tmp_path):
    edited = tmp_path / "edited"
    shutil.copytree(built, edited)
    manifest = json.loads((edited / "manifest.json").read_text())
    manifest["survey_id"] = "small-edited"
    manifest["analysis"].update(alpha=0.1, exclude_flagged=True)  # changed after the record was written
    (edited / "manifest.json").write_text(json.dumps(manifest))
    key = json.loads((edited / "key.json").read_text())
    key["survey_id"] = "small-edited"
    (edited / "key.json").write_text(json.dumps(key))
    rep = _report(app, client, edited, "small-edited")
    deviations = [d["deviation"] for d in rep.tables["plan_deviations"]]
    assert deviations == ["alpha: recorded 0.05, the report ran 0.1",
                          "exclude_flagged: recorded false, the report ran true"]
    assert all(f"Deviation from the recorded plan: {d}." in rep.notes for d in deviations)


def test_bundle_without_record_says_so_and_stimuli_are_checked(built):
    rows, deviations = plan_check.check(None, {})
    assert rows == [] and "no study record" in deviations[0]
    key = json.loads((built / "key.json").read_text())
    record = key["record"]
    ran = {**{k: record["analysis"][k] for k in ("alpha", "power", "effect", "min_fps", "exclude_flagged")},
           "criteria": ["jitter", "naturalness"], "tests": dict(plan_check.RAN_TESTS)}
    assert plan_check.check(record, ran, key)[1] == []
    sid = next(s for s, v in key["stimuli"].items() if v["variant"] == "savgol" and v["set_id"] == "jitter-1")
    key["stimuli"][sid]["params"] = {**key["stimuli"][sid]["params"], "polyorder": 2}
    assert plan_check.check(record, ran, key)[1] == [
        "stimuli whose method or parameters differ from the record: jitter-1/savgol"]


@SQLITE_ONLY
def test_publish_keeps_the_record_and_refuses_one_that_differs(app, built, tmp_path):
    from server.bundle import BundleError
    from server.models import Survey

    with app.app_context():
        publish(get_session(), read_bundle(built))
        get_session().commit()
        stored = json.loads(get_session().get(Survey, "small").key_json)["record"]
    assert stored == json.loads((built / "record.json").read_text())
    edited = tmp_path / "edited"
    shutil.copytree(built, edited)
    record = json.loads((edited / "record.json").read_text())
    record["analysis"]["alpha"] = 0.2
    (edited / "record.json").write_text(json.dumps(record))
    with pytest.raises(BundleError, match=r"record\.json: differs from the key's 'record'"):
        read_bundle(edited)
