"""Bar chart of per-solve latency by solver, from a bench payload."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..bench.report import row_ok
from ._save import save_figure

__all__ = ["plot_latency"]


def _panel(ax: Axes, rows: list[dict[str, Any]], color: Any) -> None:
    per = np.array([r["median_s"] / r["n"] for r in rows])
    p95 = np.array([(r["p95_s"] if r["p95_s"] is not None else r["median_s"]) / r["n"]
                    for r in rows])
    ok = [row_ok(r) for r in rows]
    y = np.arange(len(rows))[::-1]
    bars = ax.barh(y, per, color=color, edgecolor="black", linewidth=0.4,
                   xerr=[np.zeros_like(per), np.maximum(p95 - per, 0.0)], capsize=2)
    for patch, good, xi, yi in zip(bars.patches, ok, per, y):
        if not good:
            patch.set_hatch("//")
            ax.text(xi, yi, "  FAIL", va="center", fontsize=8, color="red")
    labels = [f"{r['case']} / {r['solver']}" + (f" (n={r['n']})" if r["n"] > 1 else "")
              for r in rows]
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xscale("log")
    positive = per[per > 0]
    if positive.size:
        # bars on a log axis start at its left edge: put it a whole decade below the fastest
        ax.set_xlim(left=10.0 ** np.floor(np.log10(positive.min())))
    ax.grid(axis="x", which="both", alpha=0.3)


def plot_latency(payload: dict[str, Any], path: str | None = None) -> Figure:
    """Median seconds per solve of every row, on a log scale, one panel per suite.

    One horizontal bar per timed case (``median_s / n``), with a whisker to
    the 95th percentile per solve.  Rows that failed their correctness check
    are hatched and marked FAIL: they are shown, not hidden.

    Parameters
    ----------
    payload
        The JSON payload of ``eyecontrol bench`` (:func:`eyecontrol.bench.report.assemble`).
    path
        Where to save the figure (the format follows the extension).
    """
    rows = [r for r in payload.get("rows", []) if r.get("median_s") is not None and r.get("n")]
    suites = list(dict.fromkeys(r["suite"] for r in rows))
    counts = [sum(r["suite"] == s for r in rows) for s in suites] or [1]
    fig, axes = plt.subplots(len(counts), 1, figsize=(8.0, 1.0 + 0.5 * len(counts)
                                                      + 0.26 * sum(counts)),
                             height_ratios=[c + 1.5 for c in counts], layout="constrained",
                             squeeze=False)
    machine = payload.get("machine", {})
    fig.suptitle(f"eyecontrol bench: {machine.get('cpu', '')}, {machine.get('cores', '?')} cores",
                 fontsize=9)
    if not rows:
        axes[0, 0].text(0.5, 0.5, "no timed rows", ha="center", va="center",
                        transform=axes[0, 0].transAxes)
        axes[0, 0].set_axis_off()
    for i, (ax, suite) in enumerate(zip(axes[:, 0], suites)):
        _panel(ax, [r for r in rows if r["suite"] == suite], plt.get_cmap("tab10")(i % 10))
        ax.set_title(suite, fontsize=9, loc="left")
    if rows:
        axes[-1, 0].set_xlabel("median time per solve [s] (whisker: p95)")
    return save_figure(fig, path, dpi=120)
