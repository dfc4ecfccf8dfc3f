"""Helpers shared by the tests of the steppers with interactions (tests/test_hydro_3d.py,
tests/test_hydro_bdf2.py, tests/test_hydro_bdf2_3d.py): running a stepper, relative errors, the balance
scales of a rate, the planar-reduction comparison of a 3D interacting stepper with its planar
counterpart, and the compiled interaction terms of a bdf2 stepper against its NumPy reference. Each test
states its own source and tolerances and passes the tolerances in.
"""

from __future__ import annotations

import math

import numpy as np

from elastoquincke.params import Params


def run(stepper, steps, st=None):
    """``steps`` calls of ``stepper.step`` from ``st`` (default: the stepper's initial state)."""
    st = stepper.initial_state() if st is None else st
    for _ in range(steps):
        st = stepper.step(st)
    return st


def rel(a, b) -> float:
    """max |a − b| / max |b|."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def planar_angle(q) -> float:
    """The rotation angle about e_x of a quaternion q = (cos θ/2, sin θ/2, 0, 0)."""
    return 2.0 * math.atan2(q[1], q[0])


def scales(p: Params, h: float, p_max: float, r_max: float) -> dict[str, float]:
    """The balance scales of tests/test_three_d.py: Ω against Ē|P|/η̄ (the electric torque terms of
    eq. num_torque_free_dis), U against |r|/(h³·3αμ̄/4) (the r_sss stencil of eq. num_force_free), T
    against μ̄β_p/|c| (the penalty of eq. fila_T): the round-off of a residual rate is relative to the
    terms of its balance, not to its own (smaller) value."""
    return {"omega": p.E * p_max / p.eta, "U": r_max / (h**3 * p.translational_drag),
            "T": p.mu * p.beta_p / abs(p.c)}


def check_planar_reduction(p: Params, planar, three_d, steps: int, *, rel_tol: float, xp_tol: float):
    """Step the planar stepper ``planar`` and the 3D one ``three_d`` side by side from their initial
    states and assert that the 3D run is the planar one: θ, P_Q, P_3, r to ``rel_tol`` relative; Ω, U,
    T to ``rel_tol`` of their balance scales (:func:`scales`); x_p to ``xp_tol`` absolute; the
    out-of-plane components (Ω_y, Ω_z, P_N, x, x_p, U_x, q_y, q_z) exactly zero. Returns the planar
    run's records (key → list of values per step) for the test's own checks."""
    sa, sb = planar.initial_state(), three_d.initial_state()
    keys = ("theta", "PQ", "P3", "x_p", "r", "omega", "U", "T")
    rec = {k: ([], []) for k in keys}
    out, p_max, r_max = 0.0, 0.0, 0.0
    for _ in range(steps):
        sa, sb = planar.step(sa), three_d.step(sb)
        for key, va, vb in zip(keys, (sa.theta, sa.P_Q, sa.P_3, sa.x_p, sa.r, sa.omega, sa.U, sa.tension),
                               (planar_angle(sb.q), sb.P[1], sb.P[2], sb.x_p[1:], sb.r[:, 1:],
                                sb.omega[0], sb.U[1:], sb.tension)):
            rec[key][0].append(np.copy(va))
            rec[key][1].append(np.copy(vb))
        out = max(out, abs(sb.omega[1]), abs(sb.omega[2]), abs(sb.P[0]), abs(sb.x_p[0]), abs(sb.U[0]),
                  np.max(np.abs(sb.r[:, 0])), np.max(np.abs(sb.q[2:])))
        p_max = max(p_max, math.hypot(sa.P_Q, sa.P_3))
        r_max = max(r_max, np.max(np.abs(sa.r)))
    for key in ("theta", "PQ", "P3", "r"):
        assert rel(rec[key][1], rec[key][0]) <= rel_tol, key
    assert np.max(np.abs(np.asarray(rec["x_p"][1]) - np.asarray(rec["x_p"][0]))) <= xp_tol
    for key, sc in scales(p, three_d.grid.h, p_max, r_max).items():
        assert np.max(np.abs(np.asarray(rec[key][1]) - np.asarray(rec[key][0]))) <= rel_tol * sc, key
    assert out == 0.0
    return {k: v[0] for k, v in rec.items()}


def check_compiled_terms_match_reference(stepper_cls, params, numerics, st, bound):
    """For each combination of terms (filament rpy/local, coupling on/off), the compiled interaction
    terms of the bdf2 system at ``st`` against the NumPy reference that forms the grand mobility: the
    terms are there (they change a by > 1e-3 of max |a|, and b), and compiled = reference to ``bound``
    of max |a|, max |b|."""
    for filament, coupling in (("rpy", True), ("rpy", False), ("local", True)):
        s = stepper_cls(params, numerics, filament=filament, coupling=coupling)
        a0, b0, _, r_ext, xp_ext, _ = s.bdf_matrix(st)
        got, ref, bg, br = a0.copy(), a0.copy(), b0.copy(), b0.copy()
        s.add_interactions(got, bg, st, r_ext, xp_ext, compiled=True)
        s.add_interactions(ref, br, st, r_ext, xp_ext, compiled=False)
        assert np.max(np.abs(ref - a0)) > 1e-3 * np.max(np.abs(a0))  # the terms are there
        assert np.max(np.abs(br - b0)) > 0.0
        assert np.max(np.abs(got - ref)) < bound * np.max(np.abs(ref))
        assert np.max(np.abs(bg - br)) < bound * np.max(np.abs(br))
