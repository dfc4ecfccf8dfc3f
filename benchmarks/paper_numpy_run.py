"""The straightforward run, for ``whole_run.py``: the paper's scheme in NumPy, a plain loop, samples
written with NumPy.

The package's NumPy :class:`~elastoquincke.numerics.paper_numpy.PaperStepper` (the Appendix A scheme:
banded matrix assembled with NumPy, :func:`scipy.linalg.solve_banded`) at Δt = 5e-3, stepped in a
plain Python loop; every 0.05 the time series (t, Ω, θ, x_p, U, P_Q, P_3 and the stepper's
diagnostics: torques, base tension, inextensibility error) and every 0.5 the filament shape are kept
in lists and written at the end with :func:`numpy.savez` — what a straightforward implementation
does, without the package's run control (files, checkpoints, resume, locks).

Usage: ``python benchmarks/paper_numpy_run.py --E 1.5 --mu 825 --alpha 0.3 --t-end 150 --out ref.npz``
"""

from __future__ import annotations

import argparse

import numpy as np

from elastoquincke import Numerics, Params
from elastoquincke.numerics.paper_numpy import PaperStepper

COLUMNS = ("t", "omega", "theta", "y_p", "z_p", "U_y", "U_z", "P_Q", "P_3")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--E", type=float, required=True)
    ap.add_argument("--mu", type=float, required=True)
    ap.add_argument("--alpha", type=float, required=True)
    ap.add_argument("--t-end", type=float, default=150.0)
    ap.add_argument("--dt", type=float, default=5e-3)
    ap.add_argument("--n", type=int, default=201)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    stepper = PaperStepper(Params(E=a.E, mu=a.mu, alpha=a.alpha), Numerics(n=a.n, dt=a.dt, t_end=a.t_end))
    n_steps = round(a.t_end / a.dt)
    save, shape = round(0.05 / a.dt), round(0.5 / a.dt)
    rows, diag, shapes = [], [], []

    def keep(st):
        rows.append((st.t, st.omega, st.theta, *st.x_p, *st.U, st.P_Q, st.P_3))
        diag.append(stepper.diagnostics(st))

    st = stepper.initial_state()
    keep(st)
    shapes.append(st.r.copy())
    for _ in range(n_steps):
        st = stepper.step(st)
        if st.step % save == 0:
            keep(st)
        if st.step % shape == 0:
            shapes.append(st.r.copy())
    data = np.array(rows)
    out = {k: data[:, i] for i, k in enumerate(COLUMNS)}
    out.update({k: np.array([d[k] for d in diag]) for k in diag[0]})
    np.savez(a.out, r=np.array(shapes), **out)


if __name__ == "__main__":
    main()
