"""A progress bar on stderr for the sweeps (tqdm when installed, else one plain line per case)."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

__all__ = ["progress_bar"]


def progress_bar(total: int, enabled: bool, name: str, unit: str,
                 label: Callable[[Any], str]) -> tuple[Callable[[int, Any], None] | None, Callable[[], None]]:
    """``(update, close)``: ``update(i, result)`` after each case (``None`` when disabled), ``close()`` at the end.

    ``label(result)`` says which case finished (shown beside the bar, or on its plain line).
    """
    if not enabled:
        return None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        def plain(i: int, res: Any) -> None:
            print(f"{name}: {i + 1}/{total} {label(res)}", file=sys.stderr)
        return plain, lambda: None
    bar = tqdm(total=total, desc=name, unit=unit, file=sys.stderr, leave=False)

    def update(i: int, res: Any) -> None:
        bar.set_postfix_str(label(res))
        bar.update(1)
    return update, bar.close
