"""`jitterlab plan`: the participants a config's design needs, from a stated effect or a pilot export."""

from __future__ import annotations

import json
from pathlib import Path

from jitterlab.cli import main

REPO = Path(__file__).resolve().parents[1]
SMALL = REPO / "tests" / "stimuli" / "small.yaml"


def test_plan_prints_participants_needed_and_writes_the_curve(tmp_path, capsys):
    out = tmp_path / "plan"
    code = main(["plan", str(SMALL), "--effect", "1.5", "2.5", "--replicates", "200", "--max-participants", "80",
                 "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    # small.yaml: two sections (latin square: multiples of 2), sets of each priority once per section.
    assert "participants in multiples of 2" in text and "jitter/mpjpe 1" in text
    doc = json.loads((out / "plan.json").read_text())
    rows = {(r["panel"], r["effect"]): r["needed"] for r in doc["rows"]}
    assert set(rows) == {(p, e) for p in ("jitter/mpjpe", "jitter/aae", "naturalness/mpjpe", "naturalness/aae")
                         for e in (1.5, 2.5)}
    small, large = rows[("jitter/mpjpe", 1.5)], rows[("jitter/mpjpe", 2.5)]
    assert large is not None and large % 2 == 0 and (small is None or small > large)  # a larger effect: fewer
    assert f"participants needed for every panel: {small if small is not None else 'more than 80'}" in text
    assert (out / "power_curve.png").read_bytes().startswith(b"\x89PNG")
    assert [c["label"] for c in doc["curves"]] == ["1.5 ranks", "2.5 ranks"]


def test_plan_from_a_pilot_resamples_its_participants(tmp_path, capsys):
    from server.report.tidy import to_csv

    # A pilot of 6 participants ranking four variants in one panel; every third swaps the first two.
    rows = []
    order = ["ground_truth", "savgol", "des", "noisy"]
    swapped = ["savgol", "ground_truth", "des", "noisy"]
    for p in range(6):
        for rank, variant in enumerate(order if p % 3 else swapped, start=1):
            rows.append({"participant_id": f"p{p}", "set_id": "s1", "section_id": "jitter", "criterion": "c",
                         "criterion_id": "jitter", "priority": "mpjpe", "attention_check": False,
                         "is_attention_check": False, "stimulus_id": f"{p}{variant}", "variant": variant,
                         "method": variant, "params": "{}", "rank": rank, "label": "A", "position": rank})
    pilot = tmp_path / "pilot.csv"
    pilot.write_text(to_csv(rows))
    code = main(["plan", str(SMALL), "--pilot", str(pilot), "--replicates", "200", "--max-participants", "60",
                 "--out", str(tmp_path / "out")])
    text = capsys.readouterr().out
    assert code == 0 and "resampling the pilot's participants" in text
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert len(doc["rows"]) == 6  # every pair of the pilot's four variants, largest observed difference first
    assert doc["rows"][0]["effect"] == max(r["effect"] for r in doc["rows"])
    assert doc["rows"][0]["needed"] is not None


def test_plan_refuses_an_impossible_effect(capsys):
    assert main(["plan", str(SMALL), "--effect", "7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["jitterlab plan: error: --effect 7: a difference in mean rank must be in (0, 5) with 6 versions"]
