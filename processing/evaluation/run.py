"""Score variants on cases and lay the results out as the thesis's tables 4.4 to 4.10."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from processing.evaluation.cases import Case, Score, pooled
from processing.evaluation.engine import Engine, Progress
from processing.evaluation.stream import DEFAULT_CHUNK, CaseSet, Scores, score_cases, score_specs
from processing.evaluation.variants import Variant

__all__ = ["Row", "evaluate", "score_all", "table_csv", "table_markdown", "table_text"]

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


def _row(label: str, method: str, params: dict, group: str, errors: np.ndarray, noise: np.ndarray,
         frames: np.ndarray, specs: Sequence[tuple[str, int]]) -> Row:
    scores = [Score(float(m), float(a), int(t)) for (m, a), t in zip(errors, frames, strict=True)]
    mpjpe, aae = pooled(scores)
    noise_mpjpe, noise_aae = pooled([Score(float(m), float(a), int(t)) for (m, a), t in zip(noise, frames,
                                                                                           strict=True)])
    per_case = tuple({"clip": c, "seed": s, "mpjpe_mm": round(e.mpjpe, 4), "aae_mm_per_frame2": round(e.aae, 4)}
                     for (c, s), e in zip(specs, scores, strict=True))
    return Row(label, method, params, group, mpjpe, 100 * mpjpe / noise_mpjpe, aae, 100 * aae / noise_aae, per_case)


def score_all(cases: Sequence[Case] | CaseSet, variants: Sequence[tuple[str, dict[str, Any]]],
              engine: Engine | None = None, progress: Progress | None = None) -> Scores:
    """Every variant on every case, in tasks of :data:`DEFAULT_CHUNK` cases; one :class:`Scores` in case order."""
    work: list[tuple[Any, ...]]
    fn: Callable[..., Scores]
    if isinstance(cases, CaseSet):
        tasks = cases.tasks(range(len(cases)))
        work = [([cases.spec(i) for i in t], cases.noise, variants) for t in tasks]
        fn = score_specs
    else:
        work = [(cases[k:k + DEFAULT_CHUNK], variants) for k in range(0, len(cases), DEFAULT_CHUNK)]
        fn = score_cases

    def done(r: Scores) -> None:
        if progress is not None:
            progress.update(len(r.frames), int(r.frames.sum()))

    results = (engine or Engine()).map(fn, work, done)
    rejected: dict[int, str] = {}
    for r in results:
        for p, why in r.rejected.items():
            rejected.setdefault(p, why)
    return Scores(np.concatenate([r.errors for r in results]), np.concatenate([r.noise for r in results]),
                  np.concatenate([r.frames for r in results]), np.concatenate([r.fps for r in results]), rejected)


def evaluate(cases: Sequence[Case] | CaseSet, variants: Sequence[Variant],
             on_step: Callable[[], Any] | None = None,
             skipped: dict[str, str] | None = None, *, engine: Engine | None = None,
             progress: Progress | None = None, keep: list[Scores] | None = None) -> dict[tuple, Row]:
    """Score every distinct variant on every case; returns rows keyed by :attr:`Variant.key`, plus ``("noisy",)``.

    All variants are scored in one pass over the cases (a CaseSet is streamed: its cases are made where they
    are scored, by ``engine``). A variant whose parameters a case rejects (a window longer than that clip) is a
    ValueError naming the variant and the case: every row must cover the same cases to be comparable. Only
    when ``skipped`` is given do *optional* variants (those the default suite found on disk, group
    ``learned``: an LSTM checkpoint) that fail go into it as ``{label: reason}`` instead, so one unreadable
    checkpoint does not lose the other rows. ``on_step`` is called once per variant scored; ``keep``, if
    given, receives the raw :class:`Scores` (frames and fps of every case among them).
    """
    if not len(cases):
        raise ValueError("no cases to evaluate")
    unique = list({v.key: v for v in variants}.values())
    got = score_all(cases, [(v.method, dict(v.params)) for v in unique], engine, progress)
    if keep is not None:
        keep.append(got)
    specs = [cases.spec(i) for i in range(len(cases))] if isinstance(cases, CaseSet) else [
        (c.clip, c.seed) for c in cases]
    rows: dict[tuple, Row] = {("noisy",): _row("Noise", "noisy", {}, "noise", got.noise, got.noise, got.frames,
                                               specs)}
    for p, v in enumerate(unique):
        if p in got.rejected:
            if skipped is None or v.group != "learned":
                raise ValueError(f"{v.label} on {got.rejected[p]}")
            skipped[v.label] = got.rejected[p]
            continue
        rows[v.key] = _row(v.label, v.method, dict(v.params), v.group, got.errors[:, p], got.noise, got.frames,
                           specs)
        if on_step is not None:
            on_step()
    return rows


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


def table_csv(tables: Mapping[str, Sequence[Row]]) -> str:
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
