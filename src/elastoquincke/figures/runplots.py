"""Pictures of one run: Ω(t), the particle trajectory and filament snapshots (like Figs. 3 and 4), and an
animation of the beating filament."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

__all__ = ["plot_run", "animate_run", "last_period_window"]


def last_period_window(ds: xr.Dataset) -> tuple[float, float]:
    """(t0, t1) spanning the last whole period of Ω (or the last 10% of the run if not periodic)."""
    t = ds["t"].values
    om = ds["omega"].values
    if t.size < 5:
        return float(t[0]), float(t[-1])
    inner = (om[1:-1] > om[:-2]) & (om[1:-1] >= om[2:])
    peaks = np.nonzero(inner)[0] + 1
    if peaks.size >= 2 and np.ptp(om[peaks[-1] :]) >= 0:
        return float(t[peaks[-2]]), float(t[peaks[-1]])
    return float(t[0] + 0.9 * (t[-1] - t[0])), float(t[-1])


def _is_3d(ds: xr.Dataset) -> bool:
    """A run of the three-dimensional model (models ``full3d``, ``particle3d``)."""
    model = ds.attrs.get("model", "full")
    return (model.decode() if isinstance(model, bytes) else str(model)) in ("full3d", "particle3d", "multi3d")


def _particle_circle(ax, centre, alpha, **kw):
    th = np.linspace(0, 2 * np.pi, 80)
    ax.plot(centre[0] + alpha * np.cos(th), centre[1] + alpha * np.sin(th), **kw)


def plot_run(ds: xr.Dataset, path: str | Path, *, title: str | None = None) -> Path:
    """Write a PNG with Ω(t), the particle trajectory and the filament over one period (a run of the 3D
    model: :func:`~.run3d.plot_run_3d`)."""
    if _is_3d(ds):
        from .run3d import plot_run_3d

        return plot_run_3d(ds, path, title=title)
    path = Path(path)
    t = ds["t"].values
    om = ds["omega"].values
    alpha = float(ds.attrs.get("alpha", 0.3))
    has_shape = "r" in ds
    fig = plt.figure(figsize=(12, 7.5), constrained_layout=True)
    gs = fig.add_gridspec(2, 3)
    ax = fig.add_subplot(gs[0, :])
    ax.plot(t, om, lw=0.8, color="C0")
    ax.set_xlabel(r"$\bar t$")
    ax.set_ylabel(r"$\bar\Omega$")
    ttl = title or (
        f"E={ds.attrs.get('E')}, mu={ds.attrs.get('mu')}, alpha={alpha}  "
        f"[{ds.attrs.get('model')}, status: {ds.attrs.get('status')}]"
    )
    ax.set_title(ttl)
    t0, t1 = last_period_window(ds)
    ax.axvspan(t0, t1, color="C2", alpha=0.2, lw=0)
    # trajectory of the particle centre
    ax2 = fig.add_subplot(gs[1, 0])
    ax2.plot(ds["y_p"].values, ds["z_p"].values, lw=0.6, color="k")
    ax2.set_xlabel(r"$\bar y_p$")
    ax2.set_ylabel(r"$\bar z_p$")
    ax2.set_title("particle trajectory")
    ax2.set_aspect("equal", adjustable="datalim")
    # Ω over the last period
    ax3 = fig.add_subplot(gs[1, 1])
    sel = (t >= t0) & (t <= t1)
    ax3.plot(t[sel], om[sel], color="C0")
    ax3.set_xlabel(r"$\bar t$")
    ax3.set_ylabel(r"$\bar\Omega$")
    ax3.set_title("last period")
    # filament snapshots over one period
    ax4 = fig.add_subplot(gs[1, 2])
    if has_shape:
        ts = ds["t_shape"].values
        idx = np.nonzero((ts >= t0) & (ts <= t1))[0]
        if idx.size < 2:
            idx = np.arange(max(0, ts.size - 6), ts.size)
        idx = idx[np.linspace(0, idx.size - 1, min(6, idx.size)).astype(int)]
        cmap = plt.get_cmap("viridis")
        tp = ds["t"].values
        for k, i in enumerate(idx):
            r = ds["r"].values[i]
            col = cmap(k / max(1, len(idx) - 1))
            ax4.plot(r[:, 0], r[:, 1], color=col, lw=1.5, label=f"t={ts[i]:.4g}")
            j = int(np.argmin(np.abs(tp - ts[i])))
            centre = (ds["y_p"].values[j], ds["z_p"].values[j])
            _particle_circle(ax4, centre, alpha, color=col, lw=1.0)
        ax4.legend(fontsize=7, loc="best")
        ax4.set_aspect("equal", adjustable="datalim")
        ax4.set_title("filament snapshots")
    else:
        ax4.text(0.5, 0.5, "no filament shapes in this run", ha="center", va="center")
        ax4.set_axis_off()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animate_run(ds: xr.Dataset, path: str | Path, *, fps: int = 15, max_frames: int = 200,
                progress=None) -> Path:
    """Write an animated GIF of the filament and particle (needs the saved shapes ``r``).

    ``progress(i, n)``, if given, is called after each frame (matplotlib's ``progress_callback``)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    if _is_3d(ds):  # the 3D model: a 3D animation
        from .run3d import animate_run_3d

        return animate_run_3d(ds, path, fps=fps, max_frames=max_frames, progress=progress)
    if "r" not in ds:
        raise ValueError(
            "this run has no filament shapes (lone particle or minimal model): nothing to animate"
        )
    path = Path(path)
    ts = ds["t_shape"].values
    frames = np.arange(ts.size)
    if frames.size > max_frames:
        frames = frames[-max_frames:]
    r_all = ds["r"].values
    tp = ds["t"].values
    yp, zp = ds["y_p"].values, ds["z_p"].values
    alpha = float(ds.attrs.get("alpha", 0.3))
    sel = r_all[frames]
    pad = 0.2 + alpha
    ymin, ymax = sel[..., 0].min() - pad, sel[..., 0].max() + pad
    zmin, zmax = sel[..., 1].min() - pad, sel[..., 1].max() + pad
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.set_xlim(ymin, ymax)
    ax.set_ylim(zmin, zmax)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\bar y$")
    ax.set_ylabel(r"$\bar z$")
    (line,) = ax.plot([], [], lw=2, color="C0")
    (circ,) = ax.plot([], [], lw=1.5, color="C3")
    (trail,) = ax.plot([], [], lw=0.5, color="k", alpha=0.5)
    txt = ax.text(0.02, 0.95, "", transform=ax.transAxes)
    th = np.linspace(0, 2 * np.pi, 60)

    def draw(i):
        r = r_all[i]
        line.set_data(r[:, 0], r[:, 1])
        j = int(np.argmin(np.abs(tp - ts[i])))
        circ.set_data(yp[j] + alpha * np.cos(th), zp[j] + alpha * np.sin(th))
        trail.set_data(yp[: j + 1], zp[: j + 1])
        txt.set_text(f"t = {ts[i]:.4g}")
        return line, circ, trail, txt

    anim = FuncAnimation(fig, draw, frames=frames, blit=True)
    anim.save(path, writer=PillowWriter(fps=fps), progress_callback=progress)
    plt.close(fig)
    return path
