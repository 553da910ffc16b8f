"""Score variants on cases and lay the results out as the thesis's tables 4.4 to 4.10."""

from __future__ import annotations

import csv
import dataclasses
import io
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from processing.evaluation.cases import Case
from processing.evaluation.engine import Engine, Progress
from processing.evaluation.stats import stratified_mean_ci
from processing.evaluation.stream import DEFAULT_CHUNK, CaseSet, Scores, score_cases, score_specs
from processing.evaluation.variants import Variant

__all__ = ["Row", "evaluate", "score_all", "table_csv", "table_markdown", "table_text", "with_paired"]

HEADERS = ("Method", "MPJPE/frame (mm) [95 % CI]", "% of noise", "vs best filter (mm) [95 % CI]",
           "AAE/frame (mm/frame²) [95 % CI]", "% of noise", "vs best filter (mm/frame²) [95 % CI]")


@dataclass(frozen=True)
class Row:
    """One table row: pooled errors over all cases (frame-weighted) and each as % of the noise's.

    ``mpjpe_ci`` and ``aae_ci`` are 95 % intervals of the pooled errors (:mod:`processing.evaluation.stats`);
    ``vs_best`` (set by :func:`with_paired`) holds, per metric, the paired difference from the best filter of
    the table: ``{"mpjpe": {"reference": label, "diff": mm, "ci": (low, high), "points": % of the noise}}``.
    """

    label: str
    method: str
    params: dict[str, Any]
    group: str
    mpjpe: float
    mpjpe_pct: float
    aae: float
    aae_pct: float
    per_case: tuple[dict[str, Any], ...]
    mpjpe_ci: tuple[float, float] = (float("nan"), float("nan"))
    aae_ci: tuple[float, float] = (float("nan"), float("nan"))
    vs_best: dict[str, dict[str, Any]] | None = None
    errors: np.ndarray | None = field(default=None, repr=False, compare=False)  # (N, 2) per case, unrounded
    frames: np.ndarray | None = field(default=None, repr=False, compare=False)
    noise: tuple[float, float] = (float("nan"), float("nan"))  # the noise's pooled MPJPE and AAE

    def to_dict(self) -> dict[str, Any]:
        out = {"label": self.label, "method": self.method, "params": self.params, "group": self.group,
               "mpjpe_mm": round(self.mpjpe, 4), "mpjpe_pct": round(self.mpjpe_pct, 2),
               "mpjpe_ci_mm": [_r(x) for x in self.mpjpe_ci],
               "aae_mm_per_frame2": round(self.aae, 4), "aae_pct": round(self.aae_pct, 2),
               "aae_ci_mm_per_frame2": [_r(x) for x in self.aae_ci]}
        if self.vs_best is not None:
            out["vs_best_filter"] = {m: {"reference": d["reference"], "diff": _r(d["diff"]),
                                         "ci": [_r(x) for x in d["ci"]], "points": _r(d["points"], 2)}
                                     for m, d in self.vs_best.items()}
        out["per_case"] = list(self.per_case)
        return out


def _r(x: float, digits: int = 4) -> float | None:
    return None if not np.isfinite(x) else round(float(x), digits)


def _weights(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each case's weight in the pooled MPJPE (its T frames) and AAE (its T - 2 accelerations)."""
    t = np.asarray(frames, dtype=np.float64)
    return t, t - 2.0


def _row(label: str, method: str, params: dict, group: str, errors: np.ndarray, noise: np.ndarray,
         frames: np.ndarray, specs: Sequence[tuple[str, int]]) -> Row:
    clips = [c for c, _ in specs]
    weights = _weights(frames)
    mpjpe, m_low, m_high = stratified_mean_ci(errors[:, 0], clips, weights[0])
    aae, a_low, a_high = stratified_mean_ci(errors[:, 1], clips, weights[1])
    noise_mpjpe, noise_aae = (stratified_mean_ci(noise[:, k], clips, weights[k])[0] for k in range(2))
    per_case = tuple({"clip": c, "seed": s, "mpjpe_mm": round(float(m), 4), "aae_mm_per_frame2": round(float(a), 4)}
                     for (c, s), (m, a) in zip(specs, errors, strict=True))
    return Row(label, method, params, group, mpjpe, 100 * mpjpe / noise_mpjpe, aae, 100 * aae / noise_aae, per_case,
               (m_low, m_high), (a_low, a_high), None, errors, frames, (noise_mpjpe, noise_aae))


def with_paired(rows: Sequence[Row]) -> list[Row]:
    """``rows`` with :attr:`Row.vs_best`: each row's paired difference from the table's best filter per metric.

    The best filter is the row of lowest pooled error among the filters (not the noise, not a learned method);
    its own difference is zero. A difference "is" better or worse only where its interval excludes zero.
    """
    filters = [r for r in rows if r.method != "noisy" and r.group != "learned" and r.errors is not None]
    if not filters:
        return list(rows)
    bests = {"mpjpe": min(filters, key=lambda f: f.mpjpe), "aae": min(filters, key=lambda f: f.aae)}
    out = []
    for r in rows:
        if r.method == "noisy" or r.errors is None or r.frames is None:
            out.append(r)
            continue
        paired = {}
        for k, metric in enumerate(("mpjpe", "aae")):
            best = bests[metric]
            assert best.errors is not None  # internal invariant: filters were chosen with errors
            clips = [c["clip"] for c in r.per_case]
            diff, low, high = stratified_mean_ci(r.errors[:, k] - best.errors[:, k], clips, _weights(r.frames)[k])
            paired[metric] = {"reference": best.label, "diff": diff, "ci": (low, high),
                              "points": 100 * diff / r.noise[k]}
        out.append(dataclasses.replace(r, vs_best=paired))
    return out


def score_all(cases: Sequence[Case] | CaseSet, variants: Sequence[tuple[str, dict[str, Any]]],
              engine: Engine | None = None, progress: Progress | None = None) -> Scores:
    """Every variant on every case, in tasks of :data:`DEFAULT_CHUNK` cases; one :class:`Scores` in case order."""
    work: list[tuple[Any, ...]]
    fn: Callable[..., Scores]
    if isinstance(cases, CaseSet):
        tasks = cases.tasks(range(len(cases)))
        work = [([cases.spec(i) for i in t], cases.noise, variants, False) for t in tasks]  # one pass: no cache
        fn = score_specs
    else:
        work = [(cases[k:k + DEFAULT_CHUNK], variants) for k in range(0, len(cases), DEFAULT_CHUNK)]
        fn = score_cases

    def done(r: Scores) -> None:
        if progress is not None:
            progress.update(len(r.frames), int(r.frames.sum()))

    n = len(cases)
    out = Scores(np.empty((n, len(variants), 2)), np.empty((n, 2)), np.empty(n, dtype=np.int64), np.empty(n))
    start = 0
    for r in (engine or Engine()).imap(fn, work, done):  # in task order, a bounded number in flight
        stop = start + len(r.frames)
        out.errors[start:stop], out.noise[start:stop], out.frames[start:stop], out.fps[start:stop] = (
            r.errors, r.noise, r.frames, r.fps)
        for p, why in r.rejected.items():
            out.rejected.setdefault(p, why)
        start = stop
    return out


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


def _interval(mean: float, ci: tuple[float, float], digits: int) -> str:
    if not all(np.isfinite(ci)):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _paired(row: Row, metric: str) -> str:
    """The difference from the best filter; ``*`` where its interval excludes zero, ``best`` for that filter."""
    if row.vs_best is None:
        return ""
    d = row.vs_best[metric]
    if d["reference"] == row.label and d["diff"] == 0.0:
        return "best filter"
    low, high = d["ci"]
    sure = "*" if np.isfinite(low) and (low > 0 or high < 0) else ""
    return _interval(d["diff"], d["ci"], 2) + sure


def _cells(row: Row) -> list[str]:
    return [row.label, _interval(row.mpjpe, row.mpjpe_ci, 3), f"{row.mpjpe_pct:.2f}", _paired(row, "mpjpe"),
            _interval(row.aae, row.aae_ci, 3), f"{row.aae_pct:.2f}", _paired(row, "aae")]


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
    """A Markdown table; the lowest MPJPE and AAE among the smoothing rows in bold (the thesis's green).

    A "vs best filter" cell is the paired difference from the table's best filter with its 95 % interval,
    marked ``*`` where the interval excludes zero: only there is a method better or worse than that filter.
    """
    smoothing = [r for r in rows if r.method != "noisy"]
    best_m = min((r.mpjpe for r in smoothing), default=None)
    best_a = min((r.aae for r in smoothing), default=None)
    out = ["| " + " | ".join(HEADERS) + " |", "|" + "|".join(["---"] + ["---:"] * (len(HEADERS) - 1)) + "|"]
    for r in rows:
        c = _cells(r)
        if bold_best and r.method != "noisy":
            if r.mpjpe == best_m:
                c[1], c[2] = f"**{c[1]}**", f"**{c[2]}**"
            if r.aae == best_a:
                c[4], c[5] = f"**{c[4]}**", f"**{c[5]}**"
        c[0] = c[0].replace("|", "\\|")
        out.append("| " + " | ".join(c) + " |")
    return "\n".join(out)


def table_csv(tables: Mapping[str, Sequence[Row]]) -> str:
    """All tables as one CSV with a ``table`` column."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["table", "label", "method", "group", "params", "mpjpe_mm", "mpjpe_ci_low", "mpjpe_ci_high",
                     "mpjpe_pct", "mpjpe_vs_best", "mpjpe_vs_best_low", "mpjpe_vs_best_high", "aae_mm_per_frame2",
                     "aae_ci_low", "aae_ci_high", "aae_pct", "aae_vs_best", "aae_vs_best_low", "aae_vs_best_high"])

    def num(x: float) -> str:
        return f"{x:.4f}" if np.isfinite(x) else ""

    for name, rows in tables.items():
        for r in rows:
            params = ";".join(f"{k}={v}" for k, v in r.params.items())
            paired = []
            for metric in ("mpjpe", "aae"):
                d = (r.vs_best or {}).get(metric)
                paired.append([num(d["diff"]), num(d["ci"][0]), num(d["ci"][1])] if d else ["", "", ""])
            writer.writerow([name, r.label, r.method, r.group, params, f"{r.mpjpe:.4f}", num(r.mpjpe_ci[0]),
                             num(r.mpjpe_ci[1]), f"{r.mpjpe_pct:.2f}", *paired[0], f"{r.aae:.4f}",
                             num(r.aae_ci[0]), num(r.aae_ci[1]), f"{r.aae_pct:.2f}", *paired[1]])
    return buf.getvalue()
