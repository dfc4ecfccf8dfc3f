"""Drawing style shared by the paper's figures: figure and panel layout, notes on panels, regime
symbols (as in Fig. 6), number formatting, and saving ``figN.png``.

Matplotlib is imported when a figure is drawn; the backend is the caller's (the CLI selects Agg
before it draws, :func:`elastoquincke.cli._app.use_file_backend`).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "new_figure",
    "panel_label",
    "note_on",
    "finish",
    "log_x",
    "finite",
    "fmt",
    "fmt_bracket",
    "REGIME_STYLE",
    "plot_regimes",
]


def new_figure(nrows: int, ncols: int, *, size=(10.0, 6.0), **kw):
    """A figure with an ``nrows`` × ``ncols`` array of axes (constrained layout)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=size, constrained_layout=True, squeeze=False, **kw)
    return fig, axes


def panel_label(ax, text: str) -> None:
    ax.text(
        0.01, 0.98, f"({text})", transform=ax.transAxes, va="top", ha="left", fontsize=10, fontweight="bold"
    )


def note_on(ax, text: str) -> None:
    """Write a note (e.g. a missing piece) in the middle of an axes."""
    ax.text(
        0.5,
        0.5,
        text,
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=8,
        color="0.3",
        wrap=True,
        bbox=dict(boxstyle="round", fc="0.95", ec="0.7"),
    )


def finish(fig, out_dir: str | Path, number: int, *, fast: bool, notes: Sequence[str] = ()) -> Path:
    """Title mark for the fast version, notes in a footer, save ``out_dir/figN.png``, close."""
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if fast:
        fig.suptitle(
            f"Fig. {number} — fast version (coarse grid, short runs: not the paper's numbers)",
            fontsize=9,
            color="tab:red",
        )
    if notes:
        lines = [ln for n in notes for ln in textwrap.wrap(str(n), 160)][:12]
        h = min(0.3, (0.02 + 0.017 * len(lines)) * 7.0 / fig.get_figheight())
        engine = fig.get_layout_engine()
        if engine is not None and hasattr(engine, "set"):
            engine.set(rect=(0.0, h, 1.0, 1.0 - h))
        fig.text(0.005, 0.004, "\n".join(lines), fontsize=6.5, color="0.35", va="bottom", ha="left")
    path = out_dir / f"fig{number}.png"
    fig.savefig(path, dpi=90 if fast else 130)
    plt.close(fig)
    return path


def log_x(ax) -> None:
    """A logarithmic x axis labelled 100, 200, 500, 1000, … (no crowded minor labels)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def finite(x) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    return np.isfinite(a)


def fmt(v: Any, spec: str = ".4g") -> str:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return format(f, spec) if math.isfinite(f) else "—"


def fmt_bracket(b) -> str:
    if not b:
        return "—"
    return f"({fmt(b[0])}, {fmt(b[1])})"


REGIME_STYLE = {
    "stationary": dict(marker="o", color="0.45", mfc="none", label="stationary"),
    "oscillating": dict(marker="^", color="tab:blue", label="undulating (oscillating)"),
    "spinning": dict(marker="D", color="tab:red", label="steady spinning"),
    "undecided": dict(marker="x", color="0.6", label="undecided (run longer)"),
}


def plot_regimes(ax, x, y, regimes, *, ms=5) -> None:
    """Symbols per regime (stationary points as a dashed line at 0, as in Fig. 6)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    regimes = np.asarray(regimes, dtype=object)
    for reg, st in REGIME_STYLE.items():
        m = regimes == reg
        if not m.any():
            continue
        yy = np.where(np.isfinite(y[m]), y[m], 0.0) if reg != "undecided" else np.zeros(m.sum())
        if reg == "stationary":
            order = np.argsort(x[m])
            ax.plot(x[m][order], np.zeros(m.sum()), ls="--", color="0.45", lw=1.2, label=st["label"])
            continue
        ax.plot(
            x[m],
            yy,
            ls="none",
            marker=st["marker"],
            color=st["color"],
            mfc=st.get("mfc", st["color"]),
            ms=ms,
            label=st["label"],
        )
