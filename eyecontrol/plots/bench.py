"""Bar chart of per-solve latency by solver, from a bench payload."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..bench.report import row_ok

__all__ = ["plot_latency"]


def plot_latency(payload: dict[str, Any], path: str | None = None) -> Figure:
    """Median seconds per solve of every row, on a log scale.

    One horizontal bar per timed case (``median_s / n``), with a whisker to
    the 95th percentile, coloured by suite.  Rows that failed their
    correctness check are hatched and marked FAIL: they are shown, not hidden.

    Parameters
    ----------
    payload
        The JSON payload of ``eyecontrol bench`` (:func:`eyecontrol.bench.report.assemble`).
    path
        Where to save the figure (the format follows the extension).
    """
    rows = [r for r in payload.get("rows", []) if r.get("median_s") is not None and r.get("n")]
    fig_height = 1.2 + 0.28 * max(len(rows), 1)
    fig, ax = plt.subplots(figsize=(8.0, fig_height), layout="constrained")
    if not rows:
        ax.text(0.5, 0.5, "no timed rows", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
    else:
        suites = list(dict.fromkeys(r["suite"] for r in rows))
        colors = {s: plt.get_cmap("tab10")(i % 10) for i, s in enumerate(suites)}
        per = np.array([r["median_s"] / r["n"] for r in rows])
        p95 = np.array([(r["p95_s"] if r["p95_s"] is not None else r["median_s"]) / r["n"]
                        for r in rows])
        y = np.arange(len(rows))[::-1]
        ok = [row_ok(r) for r in rows]
        bars = ax.barh(y, per, color=[colors[r["suite"]] for r in rows], edgecolor="black",
                       linewidth=0.4, xerr=[np.zeros_like(per), np.maximum(p95 - per, 0.0)],
                       capsize=2)
        for patch, good in zip(bars.patches, ok):
            if not good:
                patch.set_hatch("//")
        labels = [f"{r['case']} / {r['solver']}" + (f" (n={r['n']})" if r["n"] > 1 else "")
                  for r in rows]
        ax.set_yticks(y, labels, fontsize=8)
        for yi, xi, good in zip(y, per, ok):
            if not good:
                ax.text(xi, yi, "  FAIL", va="center", fontsize=8, color="red")
        ax.set_xscale("log")
        # bars on a log axis start at its left edge: put it a whole decade below the fastest
        ax.set_xlim(left=10.0 ** np.floor(np.log10(per[per > 0].min())) if np.any(per > 0) else None)
        ax.set_xlabel("median time per solve [s] (whisker: p95)")
        ax.grid(axis="x", which="both", alpha=0.3)
        ax.legend(handles=[Patch(color=colors[s], label=s) for s in suites], loc="best",
                  fontsize=8)
    machine = payload.get("machine", {})
    ax.set_title(f"eyecontrol bench: {machine.get('cpu', '')}, {machine.get('cores', '?')} cores",
                 fontsize=9)
    if path:
        fig.savefig(path, dpi=120)
    return fig
