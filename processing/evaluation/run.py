"""Score variants on cases and lay the results out as the thesis's tables 4.4 to 4.10."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from processing.evaluation.cases import Case, Score, pooled, score_motion
from processing.evaluation.variants import Variant
from processing.smoothing import smooth

__all__ = ["Row", "evaluate", "table_csv", "table_markdown", "table_text"]

HEADERS = ("Method", "MPJPE/frame (mm)", "% of noise", "AAE/frame (mm/frame²)", "% of noise")


@dataclass(frozen=True)
class Row:
    """One table row: pooled errors over all cases (frame-weighted) and each as % of the noise's."""

    label: str
    method: str
    params: dict[str, Any]
    group: str
    mpjpe: float
    mpjpe_pct: float
    aae: float
    aae_pct: float
    per_case: tuple[dict[str, Any], ...]

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label, "method": self.method, "params": self.params, "group": self.group,
                "mpjpe_mm": round(self.mpjpe, 4), "mpjpe_pct": round(self.mpjpe_pct, 2),
                "aae_mm_per_frame2": round(self.aae, 4), "aae_pct": round(self.aae_pct, 2),
                "per_case": list(self.per_case)}


def _row(label: str, method: str, params: dict, group: str, scores: Sequence[Score], cases: Sequence[Case]) -> Row:
    mpjpe, aae = pooled(scores)
    noise_mpjpe, noise_aae = pooled([c.noise for c in cases])
    per_case = tuple({"clip": c.clip, "seed": c.seed, "mpjpe_mm": round(s.mpjpe, 4),
                      "aae_mm_per_frame2": round(s.aae, 4)} for c, s in zip(cases, scores, strict=True))
    return Row(label, method, params, group, mpjpe, 100 * mpjpe / noise_mpjpe, aae, 100 * aae / noise_aae, per_case)


def evaluate(cases: Sequence[Case], variants: Sequence[Variant],
             on_step: Callable[[], Any] | None = None,
             skipped: dict[str, str] | None = None) -> dict[tuple, Row]:
    """Score every distinct variant on every case; returns rows keyed by :attr:`Variant.key`, plus ``("noisy",)``.

    A variant whose parameters a case rejects (a window longer than that clip) is a ValueError naming the
    variant and the case: every row must cover the same cases to be comparable. Only when ``skipped`` is given
    do *optional* variants (those the default suite found on disk, group ``learned``: an LSTM checkpoint) that
    fail go into it as ``{label: reason}`` instead, so one unreadable checkpoint does not lose the other rows.
    """
    if not cases:
        raise ValueError("no cases to evaluate")
    rows: dict[tuple, Row] = {("noisy",): _row("Noise", "noisy", {}, "noise", [c.noise for c in cases], cases)}
    for v in variants:
        if v.key in rows:
            continue
        try:
            scores = _scores(cases, v, on_step)
        except ValueError as exc:
            if skipped is None or v.group != "learned":
                raise
            skipped[v.label] = str(exc)
            continue
        rows[v.key] = _row(v.label, v.method, dict(v.params), v.group, scores, cases)
    return rows


def _scores(cases: Sequence[Case], v: Variant, on_step: Callable[[], Any] | None) -> list[Score]:
    scores = []
    for case in cases:
        try:
            smoothed = smooth(case.noisy, v.method, **dict(v.params))
        except ValueError as exc:
            raise ValueError(f"{v.label} on {case.label}: {exc}") from None
        scores.append(score_motion(smoothed, case))
        if on_step is not None:
            on_step()
    return scores


def _cells(row: Row) -> list[str]:
    return [row.label, f"{row.mpjpe:.3f}", f"{row.mpjpe_pct:.2f}", f"{row.aae:.3f}", f"{row.aae_pct:.2f}"]


def table_text(rows: Sequence[Row]) -> str:
    """An aligned plain-text table."""
    cells = [list(HEADERS)] + [_cells(r) for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(HEADERS))]
    lines = []
    for k, r in enumerate(cells):
        lines.append("  ".join(c.ljust(widths[0]) if i == 0 else c.rjust(widths[i]) for i, c in enumerate(r)))
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def table_markdown(rows: Sequence[Row], bold_best: bool = True) -> str:
    """A Markdown table; the lowest MPJPE and AAE among the smoothing rows in bold (the thesis's green)."""
    smoothing = [r for r in rows if r.method != "noisy"]
    best_m = min((r.mpjpe for r in smoothing), default=None)
    best_a = min((r.aae for r in smoothing), default=None)
    out = ["| " + " | ".join(HEADERS) + " |", "|" + "|".join(["---"] + ["---:"] * 4) + "|"]
    for r in rows:
        c = _cells(r)
        if bold_best and r.method != "noisy":
            if r.mpjpe == best_m:
                c[1], c[2] = f"**{c[1]}**", f"**{c[2]}**"
            if r.aae == best_a:
                c[3], c[4] = f"**{c[3]}**", f"**{c[4]}**"
        c[0] = c[0].replace("|", "\\|")
        out.append("| " + " | ".join(c) + " |")
    return "\n".join(out)


def table_csv(tables: dict[str, Sequence[Row]]) -> str:
    """All tables as one CSV with a ``table`` column."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["table", "label", "method", "group", "params", "mpjpe_mm", "mpjpe_pct", "aae_mm_per_frame2",
                     "aae_pct"])
    for name, rows in tables.items():
        for r in rows:
            params = ";".join(f"{k}={v}" for k, v in r.params.items())
            writer.writerow([name, r.label, r.method, r.group, params, f"{r.mpjpe:.4f}", f"{r.mpjpe_pct:.2f}",
                             f"{r.aae:.4f}", f"{r.aae_pct:.2f}"])
    return buf.getvalue()
