"""Pictures of rulebooks, like MATLAB's plotmf, gensurf and ruleview.

matplotlib is imported only here, and only through ``figure()``: a headless ``Figure`` (no
pyplot, so no global figure state and no display needed). Without matplotlib installed the
caller gets ``PlotUnavailable`` with the one-line install hint.
"""

from __future__ import annotations

import io
from pathlib import Path

INSTALL_HINT = "plots need matplotlib: pip install 'fuzzyc[plot]'"


class PlotUnavailable(RuntimeError):
    pass


def figure(width: float, height: float):
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
        raise PlotUnavailable(INSTALL_HINT) from exc
    return Figure(figsize=(width, height), dpi=100, layout="constrained")


def save(fig, path: Path) -> None:
    """Write the figure in the format the extension names, atomically."""
    from fuzzyc.atomic import write_bytes_atomic

    fmt = Path(path).suffix.lower().lstrip(".")
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt)
    write_bytes_atomic(Path(path), buffer.getvalue())
