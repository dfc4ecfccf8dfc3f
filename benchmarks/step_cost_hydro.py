"""Cost of one time step with and without hydrodynamic interactions, and one paper number with both.

(1) ``cost``: CPU time per step (``time.process_time``, minimum over blocks, from a state 50 steps into
a run at Ē = 1.5, μ̄ = 635, α = 0.3, Δt = 5e-3) of the local paper scheme — the NumPy reference
:class:`~elastoquincke.numerics.paper_numpy.PaperStepper` and the compiled
:class:`~elastoquincke.numerics.fast.FastPaperStepper` — against
:class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper` (``hydrodynamics="rpy"``), split
into its parts: the paper's banded assembly, the dense grand mobility, the interaction terms, the dense
LU solve. At N = 101, 201, 401.

(2) ``growth``: the linear growth rate σ and angular frequency ω of the oscillation that destabilises
the stationary state, from runs at Ē = 1.5, α = 0.3, Δt = 5e-3 (the paper's numerics) started from the
paper's perturbed initial condition: Ω(t) on t ∈ [t_fit, t_end] fitted by A e^{σt} cos(ωt + φ) + B.
With and without interactions, or each term alone (``--variants local rpy filament coupling``), at
the μ̄ given (``--mu``), N (``--n``); μ̄_cri1 is where σ = 0.

(3) ``cost3d``: the same for the 3D model (``motion="3d"``) at N = 31, 51, 101: the interacting 3D step
(:class:`~elastoquincke.numerics.hydro_stepper_3d.HydroThreeDStepper`) and its parts against the planar
interacting step and the 3D local steps.

Run: ``OMP_NUM_THREADS=1 python benchmarks/step_cost_hydro.py cost`` (about a minute), ``... cost3d``,
and
``... growth --mu 550 600 635 --n 51`` (about a minute per μ̄ and model at N = 51 on one core).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.linalg import lu_factor, lu_solve
from scipy.optimize import curve_fit

from elastoquincke.numerics.fast import FastPaperStepper
from elastoquincke.numerics.hydro_stepper import HydroPaperStepper
from elastoquincke.numerics.hydro_stepper_3d import HydroThreeDStepper
from elastoquincke.numerics.paper_numpy import PaperStepper
from elastoquincke.numerics.three_d import ThreeDStepper
from elastoquincke.numerics.three_d_fast import FastThreeDStepper
from elastoquincke.params import Numerics, Params


def _per_step(fn, st, steps: int, blocks: int) -> float:
    best = np.inf
    for _ in range(blocks):
        t0 = time.process_time()
        for _ in range(steps):
            fn(st)
        best = min(best, (time.process_time() - t0) / steps)
    return best


def cost(ns, blocks: int, reference: bool = False) -> None:
    print("CPU ms per step (min over blocks); Ē = 1.5, μ̄ = 635, α = 0.3, Δt = 5e-3")
    ref = f" {'rpy numpy ref':>13}" if reference else ""
    print(f"{'N':>5} {'local numpy':>12} {'local numba':>12} {'rpy':>9}{ref} | rpy parts: "
          f"{'tension+banded':>14} {'terms':>7} {'LU':>7}  {'rpy/numpy':>9}")
    for n in ns:
        _cost_row(n, blocks, reference)


def _cost_row(n: int, blocks: int, reference: bool) -> None:
    nm = Numerics(n=n, dt=5e-3, scheme="paper")
    p = Params(E=1.5, mu=635.0, alpha=0.3)
    ref, fast = PaperStepper(p, nm), FastPaperStepper(p, nm)
    hyd = HydroPaperStepper(Params(E=1.5, mu=635.0, alpha=0.3, hydrodynamics="rpy"), nm)
    st = ref.initial_state()
    for _ in range(50):
        st = ref.step(st)
    k = max(3, 4000 // n)
    t_ref = _per_step(ref.step, st, k, blocks)
    fast.step(st)
    t_fast = _per_step(fast.step, st, 10 * k, blocks)
    kh = max(2, k // 4)
    hyd.step(st)  # compile
    t_hyd = _per_step(hyd.step, st, kh, blocks)
    col = ""
    if reference:  # the NumPy reference assembly of the interaction terms (forms the grand mobility)
        def step_numpy(s):
            tension = hyd.solve_tension(s)
            ab, rhs = hyd.assemble(s, tension)
            a = hyd.dense_matrix(ab)
            hyd.add_interactions(a, s, tension, compiled=False)
            lu_solve(lu_factor(a, overwrite_a=True, check_finite=False), rhs, check_finite=False)

        col = f" {1e3 * _per_step(step_numpy, st, max(2, kh // 4), blocks):13.2f}"
    tension = hyd.solve_tension(st)

    def banded(s):
        hyd.dense_matrix(hyd.assemble(s, hyd.solve_tension(s))[0])

    a = hyd.dense_matrix(hyd.assemble(st, tension)[0])
    rhs = np.ones(a.shape[0])
    t_band = _per_step(banded, st, kh, blocks)
    t_terms = _per_step(lambda s: hyd.add_interactions(a.copy(), s, tension), st, kh, blocks)
    t_lu = _per_step(lambda s: lu_solve(lu_factor(a, check_finite=False), rhs, check_finite=False), st,
                     kh, blocks)
    ms = [1e3 * x for x in (t_ref, t_fast, t_hyd, t_band, t_terms, t_lu)]
    print(f"{n:5d} {ms[0]:12.3f} {ms[1]:12.3f} {ms[2]:9.2f}{col} |            {ms[3]:14.2f} "
          f"{ms[4]:7.2f} {ms[5]:7.2f}  {t_hyd / t_ref:9.1f}", flush=True)


def cost3d(ns, blocks: int) -> None:
    """(3) ``cost3d``: the 3D step with interactions (:class:`HydroThreeDStepper`) against the planar
    interacting step and the 3D local steps (NumPy :class:`ThreeDStepper`, compiled
    :class:`FastThreeDStepper`), from a 3D state 50 steps into a run (ε_out = 1e-2, φ₀ = 0.3), with the
    parts of the 3D interacting step: tension + banded assembly + dense copy, interaction terms, LU."""
    print("CPU ms per step (min over blocks); Ē = 1.5, μ̄ = 635, α = 0.3, Δt = 5e-3")
    print(f"{'N':>5} {'planar rpy':>10} {'3d local numpy':>14} {'3d local numba':>14} {'3d rpy':>8} | "
          f"3d rpy parts: {'tension+banded':>14} {'terms':>7} {'LU':>7}  {'3d rpy/planar rpy':>17}")
    for n in ns:
        _cost3d_row(n, blocks)


def _cost3d_row(n: int, blocks: int) -> None:
    nm = Numerics(n=n, dt=5e-3, scheme="paper")
    p3 = Params(E=1.5, mu=635.0, alpha=0.3, motion="3d")
    ref, fast = ThreeDStepper(p3, nm, eps_P_out=1e-2, phi0=0.3), FastThreeDStepper(p3, nm)
    hyd = HydroThreeDStepper(p3.replace(hydrodynamics="rpy"), nm, eps_P_out=1e-2, phi0=0.3)
    planar = HydroPaperStepper(Params(E=1.5, mu=635.0, alpha=0.3, hydrodynamics="rpy"), nm)
    st = ref.initial_state()
    for _ in range(50):
        st = ref.step(st)
    st2 = planar.initial_state()
    for _ in range(50):
        st2 = planar.step(st2)
    k = max(3, 4000 // n)
    kh = max(2, k // 4)
    t_ref = _per_step(ref.step, st, k, blocks)
    fast.step(st)
    t_fast = _per_step(fast.step, st, 10 * k, blocks)
    hyd.step(st)  # compile
    t_hyd = _per_step(hyd.step, st, kh, blocks)
    t_pl = _per_step(planar.step, st2, kh, blocks)
    tension = hyd.solve_tension(st)
    ab, rhs, _ = hyd.assemble(st, tension)
    a = hyd.dense_matrix(ab)

    def banded(s):
        hyd.dense_matrix(hyd.assemble(s, hyd.solve_tension(s))[0])

    t_band = _per_step(banded, st, kh, blocks)
    t_terms = _per_step(lambda s: hyd.add_interactions(a.copy(), rhs.copy(), s, tension), st, kh, blocks)
    t_lu = _per_step(lambda s: lu_solve(lu_factor(a, check_finite=False), rhs, check_finite=False), st,
                     kh, blocks)
    ms = [1e3 * x for x in (t_pl, t_ref, t_fast, t_hyd, t_band, t_terms, t_lu)]
    print(f"{n:5d} {ms[0]:10.2f} {ms[1]:14.3f} {ms[2]:14.3f} {ms[3]:8.2f} |              {ms[4]:14.2f} "
          f"{ms[5]:7.2f} {ms[6]:7.2f}  {t_hyd / t_pl:17.2f}", flush=True)


def _model(t, a, sigma, omega, phi, b):
    return a * np.exp(sigma * t) * np.cos(omega * t + phi) + b


#: Model variants of ``growth``: the paper; all interactions; the filament's own nonlocal drag only; the
#: sphere–filament coupling only (HydroPaperStepper's ``filament``, ``coupling``).
VARIANTS = {"local": None, "rpy": ("rpy", True), "filament": ("rpy", False), "coupling": ("local", True)}


def growth_rate(mu: float, n: int, variant: str, t_end: float, t_fit: float, dt: float = 5e-3):
    """(σ, ω, max inextensibility error) of a run (module docstring, (2)) of a :data:`VARIANTS` model."""
    nm = Numerics(n=n, dt=dt, scheme="paper")
    if VARIANTS[variant] is None:
        stepper = PaperStepper(Params(E=1.5, mu=mu, alpha=0.3), nm)
    else:
        fil, cpl = VARIANTS[variant]
        stepper = HydroPaperStepper(Params(E=1.5, mu=mu, alpha=0.3, hydrodynamics="rpy"), nm,
                                    filament=fil, coupling=cpl)
    st = stepper.initial_state()
    t, om, inx = [], [], 0.0
    for k in range(int(round(t_end / dt))):
        st = stepper.step(st)
        t.append(st.t)
        om.append(st.omega)
        if k % 100 == 0:
            inx = max(inx, stepper.diagnostics(st)["inextensibility_error"])
    t, om = np.array(t), np.array(om)
    keep = t >= t_fit
    tk, ok = t[keep], om[keep]
    scale = np.abs(ok).max()
    guess = [ok[0] / scale, 0.0, 2 * np.pi / 14.0, 0.0, 0.0]
    c, _ = curve_fit(_model, tk - tk[0], ok / scale, p0=guess, maxfev=20000)
    return c[1], abs(c[2]), inx


def growth(mus, ns, t_end: float, t_fit: float, variants=("local", "rpy")) -> None:
    print(f"growth rate σ and frequency ω of Ω at Ē = 1.5, α = 0.3, Δt = 5e-3 "
          f"(fit t ∈ [{t_fit:g}, {t_end:g}])")
    print(f"{'N':>4} {'mu':>7} {'model':>8} {'sigma':>10} {'omega':>8} {'max||r_s|-1|':>13}")
    for n in ns:
        for mu in mus:
            for h in variants:
                s, w, inx = growth_rate(mu, n, h, t_end, t_fit)
                print(f"{n:4d} {mu:7g} {h:>8} {s:10.5f} {w:8.4f} {inx:13.2e}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("cost")
    c.add_argument("--n", type=int, nargs="+", default=[101, 201, 401])
    c.add_argument("--blocks", type=int, default=3)
    c.add_argument("--reference", action="store_true",
                   help="also time the step with the NumPy reference assembly of the interactions")
    c3 = sub.add_parser("cost3d")
    c3.add_argument("--n", type=int, nargs="+", default=[31, 51, 101])
    c3.add_argument("--blocks", type=int, default=3)
    g = sub.add_parser("growth")
    g.add_argument("--mu", type=float, nargs="+", default=[600.0, 635.0])
    g.add_argument("--n", type=int, nargs="+", default=[51])
    g.add_argument("--t-end", type=float, default=40.0)
    g.add_argument("--t-fit", type=float, default=5.0)
    g.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=["local", "rpy"])
    a = ap.parse_args()
    if a.what == "cost":
        cost(a.n, a.blocks, a.reference)
    elif a.what == "cost3d":
        cost3d(a.n, a.blocks)
    else:
        growth(a.mu, a.n, a.t_end, a.t_fit, a.variants)


if __name__ == "__main__":
    main()
