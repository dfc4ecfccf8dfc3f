"""What every paper figure shares: the cache of runs, the numerics of the full and the fast versions,
single runs and sweeps through :mod:`elastoquincke.sweep`, the paper's captions, and saving.

Every figure module ``figN.py`` has ``make(out_dir, *, fast=False, cache_dir=None, runner=None,
progress=False) -> FigureOutput``. The runs it needs are sweep points in one store under the cache
(``<cache>/store``; the cache is ``cache_dir``, else ``$ELASTOQUINCKE_CACHE``, else
``~/.cache/elastoquincke``), so a figure computes only what is missing, a killed figure continues
where it stopped, and figures that need the same run share it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import textwrap
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..sweep import Point, Store, SweepRunner, default_cache_dir, run_points, run_sweep  # noqa: E402

__all__ = [
    "FIGURES",
    "CAPTIONS",
    "PAPER_NUMBERS",
    "Number",
    "FigureOutput",
    "Context",
    "context",
    "numerics",
    "cache_root",
]

#: The paper's figures this package regenerates.
FIGURES = (3, 4, 5, 6, 7, 8, 9, 13, 14, 16)

#: Fixed physical values of §3 (α = 0.3; ε_sl, R, S, β_p at their defaults).
ALPHA = 0.3

# Numerics of the full (paper) and the fast (seconds, for tests) versions. "single": one run shown in
# detail (Figs. 3, 4, 5, 7a, 9); "sweep": many runs reduced to a summary (Figs. 6, 7, 8); "growth":
# runs for the growth rate of the linear phase (Figs. 13, 14); "minimal": the two-rod model (Fig. 16).
# The full version reproduces the paper with the paper's own method: its scheme (Appendix A), N = 201,
# Δt = 5e-3, ε_P = 1e-3 — so the comparison includes the paper's discretisation error.
_FULL = {
    "single": dict(n=201, dt=5e-3, t_end=2000.0, save_every=0.05, shape_every=0.25, scheme="paper"),
    "sweep": dict(n=201, dt=5e-3, t_end=2000.0, save_every=0.1, shape_every=10.0, scheme="paper"),
    "sweep8": dict(n=201, dt=5e-3, t_end=3000.0, save_every=0.1, shape_every=10.0, scheme="paper"),
    "growth": dict(n=201, dt=5e-3, t_end=1000.0, save_every=0.05, shape_every=10.0, scheme="paper"),
    "minimal": dict(t_end=8000.0, save_every=0.125),
}
_FAST = {
    "single": dict(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.25),
    "sweep": dict(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.25),
    "sweep8": dict(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.25),
    "growth": dict(n=21, dt=5e-3, t_end=4.0, save_every=0.05, shape_every=0.25),
    "minimal": dict(t_end=80.0, save_every=0.125),
}


def numerics(kind: str, fast: bool) -> dict[str, Any]:
    """The numerics of a kind of run (``single``, ``sweep``, ``sweep8``, ``growth``, ``minimal``)."""
    return dict((_FAST if fast else _FULL)[kind])


def cache_root(cache_dir: str | Path | None = None) -> Path:
    """``cache_dir``, else ``$ELASTOQUINCKE_CACHE``, else ``~/.cache/elastoquincke``."""
    return Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()


@dataclasses.dataclass
class Number:
    """A number the paper quotes, next to ours."""

    figure: str
    quantity: str
    paper: str
    ours: str
    note: str = ""

    def to_dict(self) -> dict[str, str]:
        return dataclasses.asdict(self)


@dataclasses.dataclass
class FigureOutput:
    """What ``make`` returns: the PNG, the numbers compared with the paper, notes (missing pieces)."""

    figure: int
    path: Path
    numbers: list[Number] = dataclasses.field(default_factory=list)
    notes: list[str] = dataclasses.field(default_factory=list)
    elapsed_s: float = math.nan
    fast: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {
            "figure": self.figure,
            "path": str(self.path),
            "numbers": [n.to_dict() for n in self.numbers],
            "notes": list(self.notes),
            "elapsed_s": self.elapsed_s,
            "fast": self.fast,
        }


_RUN_CACHE: dict[tuple[str, float], Any] = {}


def _open_run_cached(store: Store, key: str):
    """Full runs are opened once per process (figures 3, 4, 7, 9 share the μ̄ = 635 run)."""
    path = store.run_path(key)
    stamp = (str(path.resolve()), path.stat().st_mtime)
    ds = _RUN_CACHE.get(stamp)
    if ds is None:
        if len(_RUN_CACHE) >= 8:
            _RUN_CACHE.pop(next(iter(_RUN_CACHE)))
        ds = _RUN_CACHE[stamp] = store.open_run(key)
    return ds


class Context:
    """Cache, runner and mode of one figure (or of a whole ``reproduce``)."""

    def __init__(self, *, fast: bool, cache: Path, runner: SweepRunner, progress: bool):
        self.fast = fast
        self.cache = cache
        self.runner = runner
        self.progress = progress
        self.store = Store(cache / "store")
        self.mode = "fast" if fast else "full"

    def numerics(self, kind: str) -> dict[str, Any]:
        return numerics(kind, self.fast)

    def sweep(
        self,
        name: str,
        axes: Mapping[str, Any] | None = None,
        base: Mapping[str, Any] | None = None,
        *,
        points: Sequence[Point] | None = None,
        model: str = "full",
        keep_runs: bool = False,
    ):
        """Run (or read) a sweep; its manifest and table go to ``<cache>/sweeps/<mode>/<name>``."""
        res = run_sweep(
            axes,
            self.cache / "sweeps" / self.mode / name,
            base=base,
            points=points,
            model=model,
            store=self.store.root,
            runner=self.runner,
            keep_runs=keep_runs,
            progress=self.progress,
            desc=name,
        )
        return res.table

    def rows(
        self, points: Sequence[Point], *, keep_runs: bool = False, desc: str = "runs"
    ) -> dict[str, dict]:
        return run_points(
            points, self.store, runner=self.runner, keep_runs=keep_runs, progress=self.progress, desc=desc
        )

    def single(self, mu: float, E: float = 1.5, alpha: float = ALPHA, **extra):  # noqa: N803
        """The full run (dataset with shapes) of one point with the ``single`` numerics, and its row."""
        p = Point.from_values({"E": E, "mu": mu, "alpha": alpha, **self.numerics("single"), **extra})
        row = self.rows([p], keep_runs=True, desc=f"run mu={mu:g}")[p.key]
        if row["status"] != "completed" and not self.store.run_path(p.key).exists():
            return None, row
        return _open_run_cached(self.store, p.key), row

    def singles(self, mus: Sequence[float], E: float = 1.5, alpha: float = ALPHA):
        """Several single runs at once (in parallel); returns ``{mu: (dataset or None, row)}``."""
        pts = {
            m: Point.from_values({"E": E, "mu": m, "alpha": alpha, **self.numerics("single")}) for m in mus
        }
        rows = self.rows(list(pts.values()), keep_runs=True, desc="single runs")
        out = {}
        for m, p in pts.items():
            path = self.store.run_path(p.key)
            out[m] = (_open_run_cached(self.store, p.key) if path.exists() else None, rows[p.key])
        return out


@contextlib.contextmanager
def context(
    *,
    fast: bool,
    cache_dir=None,
    runner: SweepRunner | None = None,
    progress: bool = False,
    workers: int | None = None,
):
    """A :class:`Context`; a runner made here (serial in fast mode, all cores otherwise) is closed after."""
    own = runner is None
    if own:
        runner = SweepRunner(workers if workers is not None else (1 if fast else None))
    try:
        yield Context(fast=fast, cache=cache_root(cache_dir), runner=runner, progress=progress)
    finally:
        if own:
            runner.close()


# --------------------------------------------------------------------------------------------------
# drawing helpers
# --------------------------------------------------------------------------------------------------
def new_figure(nrows: int, ncols: int, *, size=(10.0, 6.0), **kw):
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
    """Title mark for the fast version, notes in a footer, save ``out_dir/figN.png`` (Agg), close."""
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


def table_rows(table) -> list[dict[str, Any]]:
    return [dict(r) for r in table.to_dict("records")]


def write_json(out_dir: Path, number: int, output: FigureOutput) -> Path:
    path = Path(out_dir) / f"fig{number}.json"
    from ..sweep import _json_safe

    path.write_text(json.dumps(_json_safe(output.to_dict()), indent=1))
    return path


def timed(fn):
    """Decorator for ``make``: fills ``elapsed_s`` and writes ``figN.json`` next to the PNG."""
    import functools

    @functools.wraps(fn)
    def wrapper(out_dir, *, fast=False, cache_dir=None, runner=None, progress=False, workers=None):
        t0 = time.perf_counter()
        with context(
            fast=fast, cache_dir=cache_dir, runner=runner, progress=progress, workers=workers
        ) as ctx:
            out = fn(Path(out_dir), ctx)
        out.elapsed_s = time.perf_counter() - t0
        out.fast = fast
        write_json(Path(out_dir), out.figure, out)
        return out

    return wrapper


# --------------------------------------------------------------------------------------------------
# the paper's captions (quoted from the LaTeX source, symbols written out) and quoted numbers
# --------------------------------------------------------------------------------------------------
CAPTIONS: dict[int, str] = {
    3: "μ̄-dependent time evolution of the rotational velocity Ω̄(t̄) for (a) μ̄=600, (b) μ̄=635 and (c) "
    "μ̄=2000 when Ē = 1.5. Their corresponding equilibrium configurations are stationary, undulating and "
    "steady spinning, respectively. Note that Ω̄ at t̄=0 is not necessarily zero because the induced dipole "
    "P̄ is slightly perturbed at t̄=0, see equation (eq. bp_perturb); moreover, (a) and (b) have "
    "strikingly different "
    "scales for Ω̄.",
    4: "(a) Highlighted cyan domain of figure 3b indicating the initial rapidly growing period of Ω̄(t̄), for "
    "μ̄=635 and Ē = 1.5. The red curve denotes the local peak Ω̄^lpk, and the inset of (a) shows the linear "
    "dependence of log Ω̄^lpk on t̄. (b) Highlighted green domain of figure 3b corresponding to the "
    "time-periodic response of Ω̄(t̄), where consecutive time instants t̄_i (i=1,...,6) within a period are "
    "marked. (c) Particle-filament configurations at t̄_i. (d) Trajectory of the particle centre within "
    "t̄ ∈ [0, 1940].",
    5: "Time evolution of the rotational velocity Ω̄(t̄) when Ē = 1.5 for (a) μ̄=825 and (b) μ̄=1000.",
    6: "Amplitude Ω̄^mag of the rotational velocity as a function μ̄ for (a) Ē=1.2, (b) 1.5 and (c) 1.7. The "
    "three μ̄-dependent regimes, stationary (dashed lines), undulating (triangles) and steady spinning "
    "(diamonds) of the composite object are separated by two thresholds μ̄_cri1 and μ̄_cri2. (d), (e) and "
    "(f) show the linear variation of (Ω̄^mag)² in μ̄ in close proximity to μ̄_cri1 for Ē=1.2, 1.5 and 1.7, "
    "respectively.",
    7: "(a) Trajectory of the particle centre for μ̄=635, when Ē=1.5. The dashed arrow indicates how the "
    "effective translational velocity 𝒰 is quantified. (b) 𝒰 versus μ̄ ∈ (μ̄_cri1, μ̄_cri2) when Ē=1.5, 𝒰 "
    "reaches an optimal value 𝒰_opt ≈ 6×10⁻³ at μ̄ = μ̄_opt ≈ 825. (c) The optimal EEV number μ̄_opt when "
    "the composite object attains the maximum effective translational velocity 𝒰_opt; μ̄_opt and 𝒰_opt are "
    "plotted versus the field strength Ē.",
    8: "Amplitude Ω̄^mag of the rotational velocity versus Ē for three EEV numbers μ̄=500, 2000 and 8000. "
    "Ē_cri1 (green star) and Ē_cri2 (magenta star) indicate where the Hopf and secondary bifurcations "
    "occur, respectively. The solid curve corresponds to the original QR rotational velocity, Ω̄_QR (see "
    "equation (eq. non_omega_QR)) and the hollow square denotes Ē=1, the occurrence of the pitchfork "
    "bifurcation.",
    9: "(a) Time evolution of the elastic Γ̄ˣ^{f→p} (solid), electric Γ̄ˣ^{elec} (dashed), hydrodynamic "
    "Γ̄ˣ^{hydro} (dot-dashed) and total Γ̄ˣ^{total} (straight solid) torque (x-component) on the particle "
    "with respect to its centre, where μ̄=635 and Ē=1.5. (b) Close-up view of the time-periodic state. "
    "Shaded regions indicate when the elastic Γ̄ˣ^{f→p} and hydrodynamic Γ̄ˣ^{hydro} torques have "
    "opposite signs.",
    13: "The real σ_r and imaginary σ_i part of the complex growth rate σ = σ_r + iσ_i versus μ̄ for two "
    "electric fields (a) Ē=1.15 and (b) Ē=1.5, where the size ratio α=0.3. Theoretical (LSA) and "
    "numerical predictions are denoted by red curves and blue symbols, respectively. The intersection of "
    "σ_r(μ̄) with σ=0 gives the critical EEV value μ̄_cri1 (indicated by diamonds and pentagrams for "
    "theoretical and numerical results, respectively) corresponding to the onset of instability.",
    14: "The LSA (hollow symbols) and numerical (filled symbols) predictions of the critical EEV number "
    "μ̄_cri1 (versus Ē) at which instability occurs through a Hopf bifurcation, for size ratios α=0.2 "
    "(circles), 0.3 (squares), 0.4 (diamonds) and 0.5 (triangles).",
    16: "(a) Numerical results of the rotational velocity magnitudes of the minimal model versus μ̆ by "
    "solving "
    "equations (eq. non_model_vel) and (eq. non_P_model), where (Ē,α)=(1.5, 0.3); diamonds and circles "
    "denote those of the particle "
    "and rod #2, respectively. μ̆_cri1 and μ̆_cri2 separate the three μ̆-dependent regimes: stationary, "
    "wiggling (blue) and steady spinning (red). (b) LSA (red) and numerical (blue) results of the real σ_r "
    "and imaginary σ_i parts of the complex growth rate σ versus μ̆, where (Ē,α)=(1.5,0.3). μ̆_cri0 "
    "distinguishes whether the perturbations decay monotonically when μ̆ < μ̆_cri0 or in an oscillatory "
    "manner when μ̆_cri0 < μ̆ < μ̆_cri1.",
}

#: Numbers the paper quotes (figure, quantity, value as printed).
PAPER_NUMBERS: list[tuple[str, str, str]] = [
    ("3", "Ω̄ amplitude of the periodic state, μ̄=635, Ē=1.5", "≈ 0.1"),
    ("3", "steady Ω̄ of the spinning state, μ̄=2000, Ē=1.5", "≈ −0.6"),
    ("3", "regimes at μ̄ = 600, 635, 2000", "stationary, undulating, spinning"),
    ("6b", "μ̄_cri1 at Ē=1.5", "∈ (600, 635)"),
    ("7b", "𝒰_opt at Ē=1.5", "≈ 6×10⁻³"),
    ("7b", "μ̄_opt at Ē=1.5", "≈ 825"),
    ("7c", "Ē of the largest 𝒰_opt", "≈ 1.55–1.6"),
    ("App. C", "Ē_cri^rod for α = 0.1, 0.3, 0.5, 0.7, 0.9", "5.278, 1.803, 1.348, 1.202, 1.136"),
    ("16", "μ̆_cri0 (Ē=1.5, α=0.3)", "≈ 345"),
    ("16", "μ̆_cri1 (Ē=1.5, α=0.3)", "≈ 2513"),
    ("16", "μ̆_cri2 (Ē=1.5, α=0.3)", "≈ 4300"),
]


# --------------------------------------------------------------------------------------------------
# optional theory (other modules of the package, imported lazily: draw what exists)
# --------------------------------------------------------------------------------------------------
def lsa_critical_mu(E: float, alpha: float, model: str = "full") -> float:  # noqa: N803
    """μ̄_cri1 from :mod:`elastoquincke.theory.dispersion` (NaN where the module or a root is missing)."""
    try:
        from ..theory import dispersion
    except ImportError:
        return math.nan
    try:
        return float(dispersion.critical_mu(E, alpha, model))
    except Exception:
        return math.nan


def mu_grid_around(mu_c: float, factors: Sequence[float], fallback: Sequence[float]) -> list[float]:
    """μ̄ values ``factors`` × ``mu_c`` rounded to 3 significant digits (``fallback`` if mu_c is NaN)."""
    if not (isinstance(mu_c, float) and math.isfinite(mu_c) and mu_c > 0):
        return [float(v) for v in fallback]
    out = []
    for f in factors:
        v = float(f"{f * mu_c:.3g}")
        if v not in out:
            out.append(v)
    return out
