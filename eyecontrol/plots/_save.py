"""Saving a figure: the format comes from the final name's extension and is checked before any work.

The figure is written to a temporary file beside the target and renamed over
it (:func:`eyecontrol.fileio.atomic_path`), so an interrupted or failed save
never leaves a truncated image under the final name.
"""

from __future__ import annotations

import os

from matplotlib.figure import Figure

from ..errors import InvalidInput
from ..fileio import atomic_path

__all__ = ["plot_format", "save_figure"]


def plot_format(path: str) -> str:
    """The image format of ``path``, from its extension; :class:`InvalidInput` when matplotlib cannot write it."""
    from matplotlib.backend_bases import FigureCanvasBase

    ext = os.path.splitext(path)[1].lstrip(".").lower()
    supported = FigureCanvasBase.get_supported_filetypes()
    if ext not in supported:
        raise InvalidInput(f"cannot write plot {path}: unknown image format {ext or '(no extension)'!r}; "
                           f"use one of {', '.join(sorted(supported))}")
    return ext


def save_figure(fig: Figure, path: str | None, dpi: float) -> Figure:
    """Save ``fig`` to ``path`` (if given) atomically, in the format of its extension; return ``fig``."""
    if path:
        fmt = plot_format(path)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=dpi)
    return fig
