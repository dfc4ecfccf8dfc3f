"""Pictures of one run of the three-dimensional model (``Params(motion="3d")``, models ``"full3d"`` and
``"particle3d"``): Ω(t) by component, the particle trajectory and the orientation in 3D, the filament
shapes over one period in 3D, and a 3D animation (matplotlib's mplot3d).

:func:`~.runplots.plot_run` and :func:`~.runplots.animate_run` hand 3D runs to :func:`plot_run_3d` and
:func:`animate_run_3d`, so ``elastoquincke plot`` and ``animate`` work on either kind of file.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

__all__ = ["plot_run_3d", "animate_run_3d", "final_window_3d"]


def _vec(ds: xr.Dataset, names) -> np.ndarray:
    return np.stack([np.asarray(ds[k].values, dtype=float) for k in names], axis=1)


def final_window_3d(ds: xr.Dataset) -> tuple[float, float]:
    """(t0, t1): the last period of the run by :func:`~elastoquincke.analysis.three_d.summarize_3d`
    when it has one, else the last 10 % of the run."""
    from ..analysis.three_d import summarize_3d

    t = np.asarray(ds["t"].values, dtype=float)
    if t.size < 2:
        return float(t[0]), float(t[-1])
    period = summarize_3d(ds).get("period", math.nan)
    if period is not None and math.isfinite(period) and t[-1] - period >= t[0]:
        return float(t[-1] - period), float(t[-1])
    return float(t[0] + 0.9 * (t[-1] - t[0])), float(t[-1])


def _equal_3d(ax, pts: np.ndarray, pad: float = 0.0) -> None:
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    c, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
    half = half if half > 0 else 1.0
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(c[2] - half, c[2] + half)


def plot_run_3d(ds: xr.Dataset, path: str | Path, *, title: str | None = None) -> Path:
    """Write an image with Ω(t) (components and |Ω|), the particle trajectory x_p(t) in 3D, the
    orientation e_p(t) on the unit sphere, and the filament r(s) over the final window in 3D."""
    path = Path(path)
    t = np.asarray(ds["t"].values, dtype=float)
    om = _vec(ds, ("omega", "omega_y", "omega_z"))
    xp = _vec(ds, ("x_p", "y_p", "z_p"))
    ep = _vec(ds, ("e_p_x", "e_p_y", "e_p_z"))
    alpha = float(ds.attrs.get("alpha", 0.3))
    t0, t1 = final_window_3d(ds)
    fig = plt.figure(figsize=(13, 8), constrained_layout=True)
    gs = fig.add_gridspec(2, 3)
    ax = fig.add_subplot(gs[0, :])
    for i, lab in enumerate((r"$\Omega_x$", r"$\Omega_y$", r"$\Omega_z$")):
        ax.plot(t, om[:, i], lw=0.7, label=lab)
    ax.plot(t, np.linalg.norm(om, axis=1), lw=1.0, color="k", label=r"$|\Omega|$")
    ax.axvspan(t0, t1, color="C2", alpha=0.2, lw=0)
    ax.set_xlabel(r"$\bar t$")
    ax.set_ylabel(r"$\bar\Omega$")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or (f"E={ds.attrs.get('E')}, mu={ds.attrs.get('mu')}, alpha={alpha}  "
                           f"[{ds.attrs.get('model')}, status: {ds.attrs.get('status')}]"))
    a1 = fig.add_subplot(gs[1, 0], projection="3d")
    a1.plot(xp[:, 0], xp[:, 1], xp[:, 2], lw=0.6, color="k")
    a1.set_title("particle trajectory")
    a1.set_xlabel("x")
    a1.set_ylabel("y")
    a1.set_zlabel("z")
    a2 = fig.add_subplot(gs[1, 1], projection="3d")
    a2.plot(ep[:, 0], ep[:, 1], ep[:, 2], lw=0.6, color="C0")
    a2.scatter(*ep[-1], color="C3", s=12)
    a2.quiver(0, 0, 0, 0, 0, 1, color="C2", lw=1.0, arrow_length_ratio=0.1)  # the field axis
    a2.set_xlim(-1, 1)
    a2.set_ylim(-1, 1)
    a2.set_zlim(-1, 1)
    a2.set_title(r"orientation $e_p(t)$ (green: E)")
    a3 = fig.add_subplot(gs[1, 2], projection="3d")
    if "r" in ds:
        ts = np.asarray(ds["t_shape"].values, dtype=float)
        idx = np.nonzero((ts >= t0) & (ts <= t1))[0]
        if idx.size < 2:
            idx = np.arange(max(0, ts.size - 6), ts.size)
        idx = idx[np.linspace(0, idx.size - 1, min(8, idx.size)).astype(int)]
        cmap = plt.get_cmap("viridis")
        shapes = np.asarray(ds["r"].values[idx], dtype=float)
        for k, i in enumerate(idx):
            col = cmap(k / max(1, len(idx) - 1))
            # several filaments (model "multi3d", r(t_shape, filament, s, component)): each in the colour
            for f, r in enumerate(shapes[k] if shapes.ndim == 4 else shapes[k][None]):
                a3.plot(r[:, 0], r[:, 1], r[:, 2], color=col, lw=1.5, label=None if f else f"t={ts[i]:.4g}")
            j = int(np.argmin(np.abs(t - ts[i])))
            a3.scatter(*xp[j], color=col, s=10)
        _equal_3d(a3, shapes.reshape(-1, 3), pad=alpha)
        a3.legend(fontsize=6, loc="upper left")
        a3.set_title("filament over the final window")
    else:
        a3.text2D(0.5, 0.5, "no filament shapes in this run", ha="center", va="center",
                  transform=a3.transAxes)
        a3.set_axis_off()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animate_run_3d(ds: xr.Dataset, path: str | Path, *, fps: int = 15, max_frames: int = 200,
                   progress=None) -> Path:
    """Write an animated GIF of the filament and the particle centre in 3D (needs the shapes ``r``)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    if "r" not in ds:
        raise ValueError("this run has no filament shapes (lone particle): nothing to animate")
    path = Path(path)
    ts = np.asarray(ds["t_shape"].values, dtype=float)
    frames = np.arange(ts.size)[-max_frames:]
    r_all = np.asarray(ds["r"].values, dtype=float)
    t = np.asarray(ds["t"].values, dtype=float)
    xp = _vec(ds, ("x_p", "y_p", "z_p"))
    alpha = float(ds.attrs.get("alpha", 0.3))
    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    _equal_3d(ax, r_all[frames].reshape(-1, 3), pad=alpha)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if r_all.ndim == 3:  # one filament; several (model "multi3d") have a filament axis
        r_all = r_all[:, None]
    lines = [ax.plot([], [], [], lw=2, color="C0")[0] for _ in range(r_all.shape[1])]
    (centre,) = ax.plot([], [], [], "o", color="C3", ms=max(3.0, 40 * alpha))
    (trail,) = ax.plot([], [], [], lw=0.5, color="k", alpha=0.5)
    txt = ax.text2D(0.02, 0.95, "", transform=ax.transAxes)

    def draw(i):
        for line, r in zip(lines, r_all[i]):
            line.set_data_3d(r[:, 0], r[:, 1], r[:, 2])
        j = int(np.argmin(np.abs(t - ts[i])))
        centre.set_data_3d([xp[j, 0]], [xp[j, 1]], [xp[j, 2]])
        trail.set_data_3d(xp[: j + 1, 0], xp[: j + 1, 1], xp[: j + 1, 2])
        txt.set_text(f"t = {ts[i]:.4g}")
        return (*lines, centre, trail, txt)

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps), progress_callback=progress)
    plt.close(fig)
    return path
