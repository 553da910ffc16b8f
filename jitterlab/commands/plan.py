"""`jitterlab plan CONFIG`: how many participants a survey needs to detect a difference between two methods."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

HELP = ("how many participants a survey's design needs to detect a difference in mean rank between two methods "
        "at alpha and power, with the report's analysis (Friedman, then Wilcoxon with Holm), by seeded "
        "simulation; prints a table and writes a power curve (PNG)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="survey config, e.g. survey_configs/demo.yaml")
    parser.add_argument("--effect", type=float, nargs="+", default=None, metavar="RANKS",
                        help="difference in mean rank to detect, one or more (default: the config's "
                             "analysis.effect, 0.5)")
    parser.add_argument("--alpha", type=float, default=None, help="significance level (default: analysis.alpha)")
    parser.add_argument("--power", type=float, default=None, help="power target (default: analysis.power)")
    parser.add_argument("--pilot", default=None, metavar="CSV",
                        help="a pilot's response export (tidy CSV): resample its participants instead of the model")
    parser.add_argument("--participant-sd", type=float, default=0.0, metavar="TAU",
                        help="spread of the participants' own utilities, in units of the per-set noise (0)")
    parser.add_argument("--max-participants", type=int, default=300, metavar="N", help="largest count tried (300)")
    parser.add_argument("--replicates", type=int, default=1000, help="simulated studies per count (1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulation (0)")
    parser.add_argument("--out", default="build/plan", metavar="DIR",
                        help="folder for power_curve.png and plan.json (build/plan)")


def _period(n: int) -> int:
    # A balanced Latin square of n conditions repeats after n rows (2 n for odd n): whole squares balance.
    return n if n % 2 == 0 else 2 * n


def design(plan: Any) -> dict[str, Any]:
    """The parts of a config that decide power: panels, sets per participant in each, versions, counterbalancing."""
    cfg = plan.config
    sections = {sec.id: sec for sec in cfg.sections}
    panels: dict[str, int] = {}
    step = 1
    for section_id, sets in plan.sections:
        criterion = getattr(sections[section_id], "criterion_id", None) or section_id
        scored = [s for s in sets if not s.attention_check]  # the report leaves attention checks out
        for s in scored:
            key = f"{criterion}/{s.priority}"
            panels[key] = panels.get(key, 0) + 1
        if cfg.counterbalance.sets == "latin_square":
            step = math.lcm(step, _period(len(sets)))
    if cfg.counterbalance.sections == "latin_square":
        step = math.lcm(step, _period(len(plan.sections)))
    k = len(plan.all_sets()[0].variants)
    return {"panels": panels, "k": k, "step": step, "n_sections": len(plan.sections),
            "counterbalance": cfg.counterbalance.model_dump()}


def run(args: argparse.Namespace) -> int:
    from processing.stimuli import load_config

    plan = load_config(args.config)
    analysis = plan.config.analysis
    alpha = analysis.alpha if args.alpha is None else args.alpha
    target = analysis.power if args.power is None else args.power
    effects = [analysis.effect] if args.effect is None else args.effect
    for name, value in (("--alpha", alpha), ("--power", target)):
        if not 0 < value < 1:
            raise ValueError(f"{name} must be in (0, 1), got {value}")
    if args.replicates < 100 or args.max_participants < 2 or args.participant_sd < 0:
        raise ValueError("--replicates must be >= 100, --max-participants >= 2 and --participant-sd >= 0")
    d = design(plan)
    k = d["k"]
    for e in effects:
        if not 0 < e < k - 1:
            raise ValueError(f"--effect {e:g}: a difference in mean rank must be in (0, {k - 1}) with {k} versions")
    common = {"alpha": alpha, "target": target, "step": d["step"], "n_max": args.max_participants,
              "replicates": args.replicates, "seed": args.seed}
    if args.pilot:
        rows, curves = _pilot(args.pilot, common)
    else:
        rows, curves = _model(d, effects, args.participant_sd, common)
    _print(args, d, rows, alpha, target)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _figure(curves, target, d).savefig(out / "power_curve.png", dpi=110, metadata={"Software": None})
    doc = {"config": args.config, "design": d, "alpha": alpha, "power": target, "pilot": args.pilot,
           "participant_sd": args.participant_sd, "replicates": args.replicates, "seed": args.seed, "rows": rows,
           "curves": [{"label": c["label"], "n": c["n"], "power": c["power"]} for c in curves]}
    (out / "plan.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out / 'power_curve.png'} and {out / 'plan.json'}")
    return 0


def _model(d: dict, effects: list[float], tau: float, common: dict) -> tuple[list[dict], list[dict]]:
    from server.report import power as pw

    rows, curves = [], []
    by_m: dict[tuple[int, float], pw.PowerResult] = {}
    for effect in effects:
        for panel, m in d["panels"].items():
            if (m, effect) not in by_m:  # panels with the same number of sets have the same power
                sampler = pw.thurstone_sampler(d["k"], m, effect, tau)
                res = pw.participants_needed(sampler, common["alpha"], common["target"], step=common["step"],
                                             n_max=common["n_max"], replicates=common["replicates"],
                                             seed=common["seed"])
                by_m[(m, effect)] = res
                curves.append({"label": f"{effect:g} rank{'s' if effect != 1 else ''}"
                               + (f", {m} sets" if len(set(d["panels"].values())) > 1 else ""),
                               "n": res.n.tolist(), "power": res.power.round(4).tolist()})
            res = by_m[(m, effect)]
            rows.append({"panel": panel, "sets": m, "pair": "two methods (others between)", "effect": effect,
                         "needed": res.needed, "power_at_needed": _at(res, res.needed)})
    return rows, curves


def _pilot(path: str, common: dict) -> tuple[list[dict], list[dict]]:
    import numpy as np

    from server.report import power as pw
    from server.report import stats
    from server.report.tidy import from_csv

    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"--pilot {path}: cannot be read ({exc.strerror or exc})") from None
    import pandas as pd

    df = pd.DataFrame(from_csv(text))
    df = df[~df["attention_check"].astype(bool)] if not df.empty else df  # the report leaves them out
    if df.empty:
        raise ValueError(f"--pilot {path}: no responses outside attention checks")
    criterion = "criterion_id" if "criterion_id" in df.columns else "criterion"
    rows: list[dict] = []
    curves: list[dict] = []
    for (crit, priority), sub in sorted(df.groupby([criterion, "priority"])):
        wide = stats.participant_matrix(sub, "variant")
        methods = stats.ordered_methods(list(wide.columns))
        matrix = wide[methods].to_numpy(dtype=float)
        if matrix.shape[0] < 2 or len(methods) < 2:
            continue
        sampler = pw.resampling_sampler(matrix)
        cache: dict[int, np.ndarray] = {}
        mean = matrix.mean(axis=0)
        i, j = pw.pair_index(len(methods))
        order = np.argsort(-np.abs(mean[i] - mean[j]), kind="stable")
        for p in order:
            res = pw.participants_needed(sampler, common["alpha"], common["target"], int(p), step=common["step"],
                                         n_max=common["n_max"], replicates=common["replicates"],
                                         seed=common["seed"], cache=cache)
            pair = f"{methods[i[p]]} vs {methods[j[p]]}"
            rows.append({"panel": f"{crit}/{priority}", "sets": int(sub.groupby("participant_id")["set_id"]
                                                                     .nunique().median()),
                         "pair": pair, "effect": round(float(abs(mean[i[p]] - mean[j[p]])), 3),
                         "needed": res.needed, "power_at_needed": _at(res, res.needed)})
            if len(curves) < 8 and res.needed is not None:
                curves.append({"label": f"{crit}/{priority}: {pair} ({rows[-1]['effect']:.2f} ranks)",
                               "n": res.n.tolist(), "power": res.power.round(4).tolist()})
    if not rows:
        raise ValueError(f"--pilot {path}: no panel with two participants who ranked every version")
    return rows, curves


def _at(res: Any, n: int | None) -> float | None:
    if n is None:
        return None
    return round(float(res.power[list(res.n).index(n)]), 4)


def _print(args: argparse.Namespace, d: dict, rows: list[dict], alpha: float, target: float) -> None:
    k, pairs = d["k"], d["k"] * (d["k"] - 1) // 2
    cb = d["counterbalance"]
    print(f"{args.config}: {d['n_sections']} sections, {k} versions per set; panels (criterion/priority) with "
          f"their sets per participant: {', '.join(f'{p} {m}' for p, m in d['panels'].items())}")
    print(f"counterbalance: sections {cb['sections']}, sets {cb['sets']} -> participants in multiples of "
          f"{d['step']}")
    source = (f"resampling the pilot's participants ({args.pilot})" if args.pilot else
              f"Thurstone model, two methods apart and the others between them, participant sd "
              f"{args.participant_sd:g}")
    print(f"analysis: Friedman, then Wilcoxon signed-rank with Holm over {pairs} pairs, alpha {alpha:g}; power "
          f"target {target:g}; {source}; {args.replicates} simulated studies per count, seed {args.seed}")
    print(f"\n{'panel':<24} {'sets':>4}  {'pair':<34} {'effect':>7}  {'participants':>12}  {'power':>6}")
    for r in rows:
        shown = str(r["needed"]) if r["needed"] is not None else f"> {args.max_participants}"
        powr = f"{r['power_at_needed']:.3f}" if r["power_at_needed"] is not None else ""
        print(f"{r['panel']:<24} {r['sets']:>4}  {r['pair']:<34} {r['effect']:>7.3g}  {shown:>12}  {powr:>6}")
    needed = [r["needed"] for r in rows]
    if not args.pilot:
        worst = f"more than {args.max_participants}" if None in needed else str(max(needed))
        print(f"\nparticipants needed for every panel: {worst}")


def _figure(curves: list[dict], target: float, d: dict) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for c in curves:
        ax.plot(c["n"], c["power"], marker="o", markersize=3, label=c["label"])
    ax.axhline(target, color="black", linestyle="--", linewidth=1, label=f"target {target:g}")
    ax.set_xlabel("participants")
    ax.set_ylabel("power")
    ax.set_ylim(0, 1)
    ax.set_title(f"Power to detect a difference in mean rank ({d['k']} versions per set)", fontsize=10)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    return fig
