"""Report figures with ``matplotlib.figure.Figure`` (no pyplot: no global state, safe in server threads)."""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure

from server.report.design import PanelSpec
from server.report.stats import METRICS, PanelResult

PRIORITY_TITLES = {"mpjpe": "MPJPE", "aae": "AAE"}


def _grid(n: int) -> tuple[int, int]:
    """Rows and columns for ``n`` panels: 2 x 2 for four (the thesis's figure 4.4), else rows of up to three."""
    cols = 2 if n in (2, 4) else max(1, min(3, n))
    return -(-max(n, 1) // cols), cols


def panel_title(letter: str, result: PanelResult | None, spec: PanelSpec) -> str:
    title = f"({letter}) Ranked by {spec.title.lower()}"
    if spec.priority:
        title += f", models favouring {PRIORITY_TITLES.get(spec.priority, spec.priority)}"
    if spec.split:
        title += f" ({len(spec.variants)} variants)"
    return title


def panels_figure(panels: dict[str, PanelResult | None], specs: Sequence[PanelSpec]) -> Figure:
    """Box plots of rank per method, one panel per criterion x priority of the design (the thesis's figure 4.4
    for its design: jitter / naturalness x MPJPE / AAE priority)."""
    rows, cols = _grid(len(specs))
    fig = Figure(figsize=(5.5 * cols, 4 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).reshape(rows, cols)
    for ax in axes.flat[len(specs):]:
        ax.set_visible(False)
    for index, (ax, spec) in enumerate(zip(axes.flat, specs, strict=False)):
        result = panels[spec.label]
        ax.set_title(panel_title(chr(ord("a") + index % 26), result, spec), fontsize=9)
        if result is None:
            ax.text(0.5, 0.5, "no answers yet", ha="center", va="center", transform=ax.transAxes)
            ax.set_xticks([])
            continue
        data = [result.ranks[m] for m in result.methods]
        ax.boxplot(data, tick_labels=result.methods, medianprops={"color": "red", "linewidth": 2},
                   showfliers=True)
        ax.plot(np.arange(1, len(result.methods) + 1), result.mean_rank, "D", color="black", markersize=4,
                label="mean (per participant)")
        ax.set_ylim(0.5, len(result.methods) + 0.5)
        ax.set_yticks(range(1, len(result.methods) + 1))
        friedman = f"Friedman p = {result.friedman_p:.2g}, " if result.friedman_p == result.friedman_p else ""
        ax.text(0.01, 0.98, f"n = {result.n_participants}, {friedman}W = {result.kendall_w:.2f}",
                transform=ax.transAxes, va="top", fontsize=8)
        ax.tick_params(axis="x", labelrotation=20)
    for ax in axes[:, 0]:
        ax.set_ylabel("rank (1 = best; lower is better)")
    return fig


def position_figure(bias: list[dict]) -> Figure:
    """Mean rank per screen position, one panel per number of variants shown."""
    fig = Figure(figsize=(5 * max(1, len(bias)), 3.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(1, len(bias)), squeeze=False)).ravel()
    for ax, b in zip(axes, bias, strict=False):
        ax.bar(b["positions"], b["mean_rank"], color="#6a8caf")
        k = b["k_variants"]
        ax.axhline((k + 1) / 2, color="black", linestyle="--", linewidth=1, label="no bias")
        ax.legend(loc="lower right", fontsize=8)
        ax.set_title(f"Position bias, {k} variants (Friedman p = {b['p']:.2g})", fontsize=9)
    for ax in axes:
        ax.set_xlabel("screen position (1 = label A, leftmost)")
        ax.set_ylabel("mean rank")
    if not bias:
        axes[0].set_title("Position bias check: no answers yet", fontsize=9)
    return fig


def correlation_figure(correlations: list[dict]) -> Figure:
    """Scatter of each stimulus's metric against its mean perceived rank, one panel per criterion x metric."""
    criteria = list(dict.fromkeys(c["criterion"] for c in correlations)) or ["(none)"]
    fig = Figure(figsize=(9, 3.5 * len(criteria)))
    # A fixed grid instead of the constrained layout: the scatter panels are regular and this is 3x faster.
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.94, wspace=0.25, hspace=0.35)
    axes = np.atleast_2d(fig.subplots(len(criteria), len(METRICS), squeeze=False))
    by_key = {(c["criterion"], c["metric"]): c for c in correlations}
    for i, criterion in enumerate(criteria):
        for j, (metric, label) in enumerate(METRICS):
            ax = axes[i, j]
            c = by_key.get((criterion, metric))
            if c is None:
                continue
            pts = c["points"]
            for variant, group in pts.groupby("variant"):
                ax.scatter(group[metric], group["mean_rank"], s=18, label=variant)
            ax.set_xlabel(label)
            ax.set_ylabel(f"mean {'relative ' if c['relative_rank'] else ''}rank ({criterion})")
            ax.set_title(f"{criterion}: Spearman rho = {c['spearman_rho']:.2f} (p = {c['p']:.2g})", fontsize=9)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    return fig


def render(fig: Figure, fmt: str) -> bytes:
    """PNG or SVG bytes with fixed metadata (no dates), so that reruns are byte-identical."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"fmt must be 'png' or 'svg', got {fmt!r}")
    buf = io.BytesIO()
    metadata = {"Software": None} if fmt == "png" else {"Date": None, "Creator": None}
    # Fixed metadata and SVG ids: the same responses give byte-identical files.
    with rc_context({"svg.hashsalt": "jitterlab", "svg.fonttype": "none"}):
        fig.savefig(buf, format=fmt, dpi=110, metadata=metadata)
    return buf.getvalue()
