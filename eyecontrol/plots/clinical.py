"""Clinical figures: the Hess chart and the motility field, drawn as clinicians read them.

Both are drawn as the subject sees them: the left eye's chart or field on the
left, and within each, the subject's left on the left, up at the top.  A Hess
chart for one eye shows where that eye points while the *other* eye fixes the
chart points: the grey grid is the chart, the coloured one the eye's lines of
sight (a field displaced towards the nose is an esodeviation, a smaller field
an underacting eye).
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..clinical.hess import HessChart
from ..clinical.motility import Motility
from ..errors import InvalidInput
from ._save import save_figure

__all__ = ["plot_hess", "plot_motility"]

_COLOURS = {"left": "C0", "right": "C3"}


def _rings(points: np.ndarray) -> list[np.ndarray]:
    """Indices of the chart's square rings (the +-15 deg field, the +-30 deg one), each closed, in angular order."""
    size = np.max(np.abs(points), axis=-1)
    rings = []
    for r in np.unique(np.round(size, 12)):
        if r == 0:
            continue
        idx = np.flatnonzero(np.isclose(size, r))
        order = np.argsort(np.arctan2(points[idx, 1], -points[idx, 0]))
        rings.append(np.append(idx[order], idx[order][0]))
    return rings


def _deviation_label(d: np.ndarray) -> str:
    h, v, t = np.degrees(d)
    if not np.all(np.isfinite(d)):
        return "primary position not solved"
    return (f"in primary position: {abs(h):.2f}° {'eso' if h >= 0 else 'exo'}, {abs(v):.2f}° "
            f"{'hyper' if v >= 0 else 'hypo'}, {abs(t):.2f}° {'incyclo' if t >= 0 else 'excyclo'}")


def plot_hess(chart: HessChart, path: str | None = None) -> Figure:
    """The Hess chart: each eye's field (the other eye fixing) side by side, the grid, the deviations.

    Points the fixing eye cannot hold are marked with a red cross at the chart
    point and counted in the panel's title; none is dropped.
    """
    if not isinstance(chart, HessChart):
        raise InvalidInput(f"plot_hess needs a HessChart, got {type(chart).__name__}")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 5.2), layout="constrained")
    pts = np.degrees(chart.points)
    x, y = -pts[:, 0], pts[:, 1]  # the subject's right to the right
    reach = float(np.max(np.abs(pts))) + 10.0
    for ax, eye in zip(axes, ("left", "right")):
        fixing = "right" if eye == "left" else "left"
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.85", lw=0.6)
        ax.axvline(0, color="0.85", lw=0.6)
        for ring in _rings(pts):
            ax.plot(x[ring], y[ring], "-", color="0.7", lw=0.8)
        ax.plot(x, y, ".", color="0.6", ms=4)
        field = chart.fields.get(fixing)
        if field is None:
            ax.set_title(f"{eye} eye: not computed ({fixing} eye fixing not asked for)", fontsize=9)
            continue
        pos = np.degrees(field.chart_position)
        px, py = -pos[:, 0], pos[:, 1]
        col = _COLOURS[eye]
        for ring in _rings(pts):
            ok = field.solved[ring]
            seg = np.where(ok, px[ring], np.nan), np.where(ok, py[ring], np.nan)
            ax.plot(*seg, "-", color=col, lw=1.4)
        ax.plot(px[field.solved], py[field.solved], "o", color=col, ms=5)
        bad = ~field.solved
        if bad.any():
            ax.plot(x[bad], y[bad], "x", color="k", ms=9, mew=2, label="not solved (" + ", ".join(
                sorted(set(field.case_status[bad]))) + ")")
            ax.legend(fontsize=7, loc="lower left")
        role = f" - {chart.role(fixing)} deviation" if chart.role(fixing) else ""
        ax.set_title(f"{eye} eye ({fixing} eye fixing){role}\n{_deviation_label(field.primary_deviation)}",
                     fontsize=9)
        ax.set_xlabel("subject's left ←   [deg]   → subject's right")
        ax.set_ylabel("elevation [deg]  (+ up)")
    where = "optical infinity" if math.isinf(chart.distance) else f"{chart.distance:g} m"
    fig.suptitle(f"Hess chart, {chart.grid} points at {where}", fontsize=10)
    return save_figure(fig, path, dpi=120)


def plot_motility(motility: Motility, path: str | None = None) -> Figure:
    """Each eye's motility field as a polar map: the holdable region, the grid, the largest eccentricities."""
    if not isinstance(motility, Motility):
        raise InvalidInput(f"plot_motility needs a Motility, got {type(motility).__name__}")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 5.0), layout="constrained", subplot_kw={"projection": "polar"})
    for ax, field in zip(axes, (motility.left, motility.right)):
        page = math.pi - field.directions  # the subject's left (0 deg, +h1) on the left of the page
        ecc = np.degrees(field.eccentricities)
        largest = np.degrees(field.largest)
        closed = np.append(page, page[0]), np.append(largest, largest[0])
        col = _COLOURS[field.eye]
        ax.fill(closed[0], np.nan_to_num(closed[1]), color=col, alpha=0.25, lw=0)
        ax.plot(*closed, "-", color=col, lw=1.5, label="largest holdable eccentricity")
        T, R = np.meshgrid(page, ecc, indexing="ij")
        ax.plot(T[field.holdable], R[field.holdable], ".", color=col, ms=3, label="holdable")
        ax.plot(T[~field.holdable], R[~field.holdable], "x", color="0.5", ms=3, label="not holdable")
        ax.set_ylim(0, ecc[-1])
        ax.set_xticks(np.radians([0, 90, 180, 270]), ["right", "up", "left", "down"])
        temporal = "left" if field.eye == "left" else "right"
        ax.set_title(f"{field.eye} eye (abduction to the {temporal})", fontsize=9)
        ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.1, -0.15))
    fig.suptitle("Motility fields [deg from primary], as the subject sees them", fontsize=10)
    return save_figure(fig, path, dpi=120)
