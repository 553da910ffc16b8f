"""Was the analysis the report ran the one recorded before the study, and what could it detect?

The bundle's study record (``record.json``, kept in the key as ``"record"``) fixes the planned analysis at
build time: alpha, the power target and effect, the exclusion rules, the criteria and the tests. The report
compares what it ran with that record item by item and lists every deviation; with no record it says so.
Its power line states the smallest difference in mean rank that the participants it analysed could detect
at the planned power (``server.report.power``, the same simulation as ``jitterlab plan``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from server.report import power as pw

__all__ = ["RAN_TESTS", "add_to", "check", "power_lines", "ran_analysis"]

# What server.report.stats runs; the record's "tests" were written from the same description at build time.
RAN_TESTS = {
    "unit": "participant: ranks averaged over the participant's sets of a panel (criterion x priority)",
    "omnibus": "friedman",
    "posthoc": "wilcoxon_signed_rank",
    "correction": "holm",
    "attention_check_sets": "excluded from the statistics",
}
_ANALYSIS_KEYS = ("alpha", "power", "effect", "min_fps", "exclude_flagged")


def ran_analysis(analysis: Any, criteria: Sequence[str], exclude_flagged: bool) -> dict[str, Any]:
    """The analysis a report ran: its ``Analysis`` settings, the criteria of its panels and its tests."""
    ran = {k: getattr(analysis, k) for k in _ANALYSIS_KEYS}
    ran["exclude_flagged"] = bool(exclude_flagged)
    return {**ran, "criteria": sorted(criteria), "tests": dict(RAN_TESTS)}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, int | float) and isinstance(b, int | float) and not isinstance(a, bool):
        return abs(float(a) - float(b)) <= 1e-12 * max(1.0, abs(float(a)))
    return a == b


def check(record: Mapping[str, Any] | None, ran: Mapping[str, Any],
          key: Mapping[str, Any] | None = None) -> tuple[list[dict], list[str]]:
    """Item-by-item comparison of the recorded and the run analysis.

    Parameters
    ----------
    record : mapping or None
        The study record (``key["record"]``); None for a bundle built without one.
    ran : mapping
        :func:`ran_analysis` of the report.
    key : mapping, optional
        The bundle's key: its stimuli must carry the methods and parameters the record lists.

    Returns
    -------
    rows, deviations : list of dict, list of str
        One row per item (``item``, ``recorded``, ``ran``, ``as_recorded``) and one sentence per deviation.
    """
    if not record:
        return [], ["no study record in this bundle (jitterlab build writes one): the planned analysis cannot "
                    "be checked"]
    planned = record.get("analysis") or {}
    rows, deviations = [], []

    def item(name: str, recorded: Any, actual: Any) -> None:
        same = _same(recorded, actual)
        rows.append({"item": name, "recorded": _text(recorded), "ran": _text(actual), "as_recorded": same})
        if not same:
            deviations.append(f"{name}: recorded {_text(recorded)}, the report ran {_text(actual)}")

    for k in _ANALYSIS_KEYS:
        item(k, planned.get(k), ran[k])
    recorded_criteria = sorted({c.get("criterion_id") for c in planned.get("criteria", [])})
    item("criteria", recorded_criteria, ran["criteria"])
    tests = planned.get("tests") or {}
    for k in sorted(set(tests) | set(ran["tests"])):
        item(f"tests.{k}", tests.get(k), ran["tests"].get(k))
    if key is not None:
        _check_stimuli(record, key, rows, deviations)
    return rows, deviations


def _check_stimuli(record: Mapping[str, Any], key: Mapping[str, Any], rows: list[dict],
                   deviations: list[str]) -> None:
    shown = {(s.get("set_id"), s.get("variant")): s for s in key.get("stimuli", {}).values()}
    differ = []
    for s in record.get("sets", []):
        for v in s.get("variants", []):
            stim = shown.get((s.get("set_id"), v.get("name")))
            if stim is None or stim.get("method") != v.get("method") or stim.get("params") != v.get("params"):
                differ.append(f"{s.get('set_id')}/{v.get('name')}")
    recorded = {s.get("set_id") for s in record.get("sets", [])}
    extra = sorted({sid for sid, _ in shown} - recorded)
    rows.append({"item": "stimuli (methods and parameters)", "recorded": f"{len(recorded)} sets",
                 "ran": "as recorded" if not (differ or extra) else f"{len(differ) + len(extra)} differ",
                 "as_recorded": not (differ or extra)})
    if differ:
        deviations.append(f"stimuli whose method or parameters differ from the record: {', '.join(differ)}")
    if extra:
        deviations.append(f"sets in the key that the record does not list: {', '.join(extra)}")


def _text(value: Any) -> str:
    if isinstance(value, list):
        return ", ".join(map(str, value)) or "(none)"
    if isinstance(value, bool) or value is None:
        return str(value).lower()
    return f"{value:g}" if isinstance(value, float) else str(value)


def power_lines(panels: Mapping[str, Any], alpha: float, target: float, *, replicates: int = 300,
                seed: int = 0) -> list[dict]:
    """Per panel: the smallest difference in mean rank its participants could detect at power ``target``.

    Parameters
    ----------
    panels : mapping
        Panel label -> ``PanelResult`` (or None): its participants, sets and methods are the design simulated.
    alpha, target : float
        The analysis's alpha and power target.

    Returns
    -------
    list of dict
        ``panel``, ``n_participants``, ``sets_per_participant``, ``k_methods``, ``detectable_ranks`` (None
        when even k - 1 ranks are not detected that often) and ``sentence``.
    """
    out = []
    seen: dict[tuple[int, int, int], float | None] = {}
    for label, r in panels.items():
        if r is None or r.n_participants < 2 or len(r.methods) < 2:
            continue
        # Sets per participant as answered: each judged set gives every method one rank.
        m = max(1, round(len(r.ranks[r.methods[0]]) / r.n_participants))
        design = (r.n_participants, m, len(r.methods))
        if design not in seen:
            seen[design] = pw.detectable_difference(*design, alpha, target, replicates=replicates, seed=seed,
                                                    tol=0.05)
        x = seen[design]
        sentence = (f"with {r.n_participants} participants the smallest difference detectable at "
                    f"{target:.0%} power was {x:.2f} ranks" if x is not None else
                    f"with {r.n_participants} participants no difference up to {len(r.methods) - 1} ranks was "
                    f"detectable at {target:.0%} power")
        out.append({"panel": label, "n_participants": r.n_participants, "sets_per_participant": m,
                    "k_methods": len(r.methods), "detectable_ranks": x, "sentence": sentence})
    return out



def add_to(rep: Any) -> None:
    """Put the plan check and the power line into a report (``server.report.build.Report``).

    Tables ``plan_check`` (item by item), ``plan_deviations`` (one sentence each; with no record, the one
    saying so) and ``power``; each deviation from a recorded plan is also a note of the report.
    """
    analysis = rep.design.analysis
    ran = ran_analysis(analysis, rep.design.criteria, rep.excluded.flagged_excluded)
    record = getattr(rep.design, "record", None)
    rows, deviations = check(record, ran)
    rep.tables["plan_check"] = [{**r, "as_recorded": str(r["as_recorded"]).lower()} for r in rows]
    rep.tables["plan_deviations"] = [{"deviation": d} for d in deviations]
    if record:
        rep.notes.extend(f"Deviation from the recorded plan: {d}." for d in deviations)
    lines = power_lines(rep.panels, analysis.alpha, analysis.power)
    rep.tables["power"] = [{k: ("" if v is None else v) for k, v in line.items()} for line in lines]
