"""Assemble the report from tidy rows: statistics, figures and CSV tables, as files, a zip, or HTML parts."""

from __future__ import annotations

import base64
import io
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from server.csvsafe import write_csv
from server.report import agreement, exclusions, figures, plan_check, stats
from server.report import design as design_mod
from server.report.design import Design
from server.report.exclusions import Exclusions
from server.report.tidy import to_csv

# A fixed timestamp inside the zip: the same responses give a byte-identical archive.
_ZIP_DATE = (2024, 1, 1, 0, 0, 0)


@dataclass
class Report:
    survey_id: str
    design: Design
    n_rows: int                         # judgements in the statistics (after every exclusion)
    n_participants: int                 # participants with at least one judgement in the statistics
    panels: dict[str, stats.PanelResult | None]   # panel label ("jitter/mpjpe") -> result, in design order
    position: list[dict]
    correlations: list[dict]
    notes: list[str] = field(default_factory=list)   # what the design or the data do not allow, in words
    set_agreement: list[dict] = field(default_factory=list)   # per set: Kendall's W with its CI
    consistency: list[dict] = field(default_factory=list)     # per participant: agreement with the others
    excluded: Exclusions = field(default_factory=Exclusions)   # what was left out of the statistics, and why
    tables: dict[str, list[dict]] = field(default_factory=dict)
    figures: dict[str, bytes] = field(default_factory=dict)   # "panels.png" -> bytes


def _fmt(x: float) -> str:
    return "" if x != x else f"{x:.6g}"  # NaN -> empty cell


def _panel_cols(r: stats.PanelResult) -> dict:
    return {"panel": r.spec.label, "criterion_id": r.spec.criterion_id, "priority": r.spec.priority}


def _tables(rep: Report) -> None:
    panels = [r for r in rep.panels.values() if r is not None]
    rep.tables["friedman"] = [
        {**_panel_cols(r), "n_participants": r.n_participants, "n_sets": r.n_sets, "k_methods": len(r.methods),
         "chi2": _fmt(r.friedman_chi2), "p": _fmt(r.friedman_p), "kendall_w": _fmt(r.kendall_w),
         "notes": "; ".join(r.notes)} for r in panels]
    rep.tables["mean_ranks"] = [
        {**_panel_cols(r), "method": m, "mean_rank": _fmt(r.mean_rank[i]),
         "ci95_low": _fmt(r.ci_low[i]), "ci95_high": _fmt(r.ci_high[i]),
         "median_rank": _fmt(float(np.median(r.ranks[m]))) if len(r.ranks[m]) else "",
         "n_judgements": len(r.ranks[m])}
        for r in panels for i, m in enumerate(r.methods)]
    rep.tables["posthoc"] = [
        {**_panel_cols(r), "method_a": a, "method_b": b,
         "p_nemenyi": _fmt(float(r.posthoc.loc[a, b])), "p_wilcoxon_holm": _fmt(float(r.wilcoxon.loc[a, b]))}
        for r in panels for i, a in enumerate(r.methods) for b in r.methods[i + 1:]]
    rep.tables["position_bias"] = [{"k_variants": b["k_variants"], "position": pos, "mean_rank": _fmt(mr)}
                                   for b in rep.position
                                   for pos, mr in zip(b["positions"], b["mean_rank"], strict=True)]
    rep.tables["position_bias_test"] = [{"k_variants": b["k_variants"], "n_participants": b["n_participants"],
                                         "chi2": _fmt(b["chi2"]), "p": _fmt(b["p"]),
                                         "kendall_w": _fmt(b["kendall_w"])} for b in rep.position]
    rep.tables["metric_correlation"] = [
        {"criterion_id": c["criterion"], "metric": c["metric"], "n_stimuli": c["n_stimuli"],
         "relative_rank": c["relative_rank"], "spearman_rho": _fmt(c["spearman_rho"]), "p": _fmt(c["p"])}
        for c in rep.correlations]
    rep.tables["set_agreement"] = [{k: (_fmt(v) if isinstance(v, float) else v) for k, v in row.items()}
                                   for row in rep.set_agreement]
    rep.tables["participant_consistency"] = [{k: (_fmt(v) if isinstance(v, float) else v) for k, v in row.items()}
                                             for row in rep.consistency]
    rep.tables["notes"] = [{"note": n} for n in rep.notes]
    rep.tables["exclusions"] = rep.excluded.table()


def _panel_of(df: pd.DataFrame, design: Design) -> dict[str, str]:
    """set_id -> the label of the panel it belongs to."""
    if df.empty:
        return {}
    by_key = {spec.key: spec.label for spec in design.panels}
    sets = df.groupby("set_id").agg(cid=("criterion_id", "first"), prio=("priority", "first"),
                                    variants=("variant", lambda v: tuple(sorted(set(v)))))
    return {str(sid): by_key.get((r.cid, r.prio or "", r.variants), "") for sid, r in sets.iterrows()}


def _agreement_notes(rep: Report) -> list[str]:
    notes = []
    unclear = [r["set_id"] for r in rep.set_agreement if r["beyond_chance"] is False]
    if unclear:
        notes.append(f"{len(unclear)} of {len(rep.set_agreement)} sets show no agreement between participants "
                     f"beyond chance (Kendall's W, alpha {rep.design.analysis.alpha:g}): {', '.join(unclear)}.")
    random_like = [r["participant_id"] for r in rep.consistency if r["like_random"]]
    if random_like:
        notes.append(f"{len(random_like)} of {len(rep.consistency)} participants ranked no closer to the others "
                     f"than chance would: {', '.join(random_like)}.")
    return notes


def _design_notes(design: Design, panels: dict[str, stats.PanelResult | None], n_participants: int,
                  correlations: list[dict]) -> list[str]:
    notes = []
    if n_participants < 2:
        notes.append(f"{n_participants} participant{'s' if n_participants != 1 else ''} in the statistics: "
                     "the tests compare participants and need at least two.")
    for label, r in panels.items():
        if r is None:
            notes.append(f"panel {label}: no answers yet.")
        else:
            notes.extend(f"panel {label}: {n}." for n in r.notes)
    for c in correlations:
        if c["spearman_rho"] != c["spearman_rho"] and c["metric"] == stats.METRICS[0][0]:
            notes.append(f"metric correlation for {c['criterion']}: {c['n_stimuli']} stimuli with metrics and "
                         "varying ranks (Spearman's rho needs at least three).")
    if design.no_truth:
        notes.append(f"{len(design.no_truth)} sets have real noise and no ground truth ({', '.join(design.no_truth)}):"
                     " no metrics, so they are left out of the metric-rank correlation.")
    if design.source == "responses":
        notes.append("design read from the responses alone (no bundle): panels in alphabetical order.")
    return notes


def compute(survey_id: str, rows: Sequence[dict], n_boot: int = 2000, seed: int = 0,
            with_figures: bool = True, design: Design | None = None) -> Report:
    """The full report for ``rows`` (see ``server.report.tidy``) on the study's ``design``.

    ``design`` comes from the bundle (``server.report.design.from_bundle``); without it the design seen in
    the rows is used. ``seed`` drives the bootstrap.
    """
    design = design or design_mod.from_rows(rows)
    df, excluded = exclusions.apply(rows, design.analysis)
    panels = {spec.label: stats.panel(df, spec, n_boot=n_boot, seed=seed) for spec in design.panels}
    bias = stats.position_bias(df)
    corr = stats.metric_correlation(df, design.criteria)
    n_participants = int(df["participant_id"].nunique()) if not df.empty else 0
    rep = Report(survey_id, design, len(df), n_participants, panels, bias, corr,
                 excluded.notes() + _design_notes(design, panels, n_participants, corr), excluded=excluded)
    alpha = design.analysis.alpha
    rep.set_agreement = agreement.per_set(df, _panel_of(df, design), n_boot=n_boot, seed=seed, alpha=alpha)
    rep.consistency = agreement.participant_consistency(df, alpha=alpha)
    rep.notes.extend(_agreement_notes(rep))
    plan_check.add_to(rep)  # the recorded plan against what ran, and the power line
    _tables(rep)
    rep.tables["attention_checks"] = stats.attention_checks(rows)
    if with_figures:
        for name, fig in (("panels", figures.panels_figure(panels, design.panels)),
                          ("position_bias", figures.position_figure(bias)),
                          ("metric_correlation", figures.correlation_figure(corr))):
            for fmt in ("png", "svg"):
                rep.figures[f"{name}.{fmt}"] = figures.render(fig, fmt)
    rep.tables["responses"] = list(rows)
    return rep


def table_csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    return write_csv(list(rows[0]), rows)


_TEMPLATES = Path(__file__).resolve().parents[1] / "templates"


def standalone_html(rep: Report) -> str:
    """The report page for reading offline: the admin page's content, figures linked from ``figures/``."""
    from jinja2 import Environment, FileSystemLoader, select_autoescape

    env = Environment(loader=FileSystemLoader(_TEMPLATES), autoescape=select_autoescape(["html"]))
    images = {name: f"figures/{name}" for name in rep.figures if name.endswith(".svg")}
    return env.get_template("admin/report_standalone.html").render(rep=rep, images=images, zip_url=None)


def files(rep: Report) -> dict[str, bytes]:
    """Every file of the report: report.html, figures/*.png|svg and tables/*.csv (responses.csv: the tidy export)."""
    out = {f"figures/{name}": data for name, data in sorted(rep.figures.items())}
    if rep.figures:
        out["report.html"] = standalone_html(rep).encode()
    for name, rows in sorted(rep.tables.items()):
        text = to_csv(rows) if name == "responses" else table_csv(rows)
        out[f"tables/{name}.csv"] = text.encode()
    return out


def write_dir(rep: Report, out: str | Path) -> list[Path]:
    root = Path(out)
    written = []
    for rel, data in files(rep).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        written.append(path)
    return written


def zip_bytes(rep: Report) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for rel, data in files(rep).items():
            info = zipfile.ZipInfo(f"{rep.survey_id}-report/{rel}", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, data)
    return buf.getvalue()


def data_uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode()}"
