"""The compiled fast path of the paper's scheme against the NumPy/SciPy reference (issue 3).

``FastPaperStepper`` (numerics/fast.py, numba) must solve the same linear systems as ``PaperStepper``
(numerics/paper_numpy.py) — same stencils, same scaling, same lagged quantities (Appendix A, eqs.
num_bc_s0_1, num_fix_tangent, num_force_free, num_torque_free_dis, num_PQ3) — so the trajectories
agree to round-off, amplified by the conditioning of the coupled system (~1e10 at N = 201).

Norm of the comparisons: max over the run's steps of the infinity norm of the difference, for r in
units of L, for Ω relative to the lone-sphere Quincke rate κ√(Ē²−1) (the natural scale of Ω), for
P_Q, P_3 relative to |P^∞| (eq. bp_perturb).
"""

from __future__ import annotations

import logging
import sys

import numpy as np
import pytest

from elastoquincke import Numerics, Params
from elastoquincke.numerics import fast
from elastoquincke.numerics.paper_numpy import PaperStepper
from elastoquincke.numerics.registry import make_stepper
from elastoquincke.physics import quincke

P = Params(E=1.5, mu=635.0, alpha=0.3)

pytestmark = pytest.mark.skipif(fast.load_kernels() is None, reason="numba kernels unavailable")


def _scales(p: Params) -> tuple[float, float]:
    pq, p3 = quincke.instantaneous_dipole(p, 0.0)
    return p.quincke_rate, float(np.hypot(pq, p3))


def _compare(p: Params, nm: Numerics, steps: int) -> dict[str, float]:
    ref, fst = PaperStepper(p, nm), fast.FastPaperStepper(p, nm)
    a, b = ref.initial_state(), fst.initial_state()
    om_s, p_s = _scales(p)
    err = dict(r=0.0, omega=0.0, P=0.0, x_p=0.0, theta=0.0)
    for _ in range(steps):
        a, b = ref.step(a), fst.step(b)
        err["r"] = max(err["r"], float(np.max(np.abs(a.r - b.r))))
        err["omega"] = max(err["omega"], abs(a.omega - b.omega) / om_s)
        err["P"] = max(err["P"], max(abs(a.P_Q - b.P_Q), abs(a.P_3 - b.P_3)) / p_s)
        err["x_p"] = max(err["x_p"], float(np.max(np.abs(a.x_p - b.x_p))))
        err["theta"] = max(err["theta"], abs(a.theta - b.theta))
    assert a.step == b.step and a.t == b.t
    da, db = ref.diagnostics(a), fst.diagnostics(b)
    err["torque_elastic"] = abs(da["torque_elastic"] - db["torque_elastic"])
    err["inextensibility_error"] = abs(da["inextensibility_error"] - db["inextensibility_error"])
    return err


@pytest.mark.parametrize("n", [51, 201])
def test_1000_steps_match_the_reference(n):
    err = _compare(P, Numerics(n=n, dt=5e-3, t_end=5.0), 1000)
    # issue 3: the same trajectory to 1e-8 (norm: module docstring). Measured at N = 201: r 4e-10,
    # Ω 1e-12, P 5e-13 (N = 51: 4e-12, 2e-14, 1e-14) — round-off of an ill-conditioned solve.
    assert err["r"] < 1e-8
    assert err["omega"] < 1e-8
    assert err["P"] < 1e-8
    assert err["x_p"] < 1e-8
    assert err["theta"] < 1e-8
    assert err["torque_elastic"] < 1e-8
    assert err["inextensibility_error"] < 1e-8


def test_strongly_bent_spin_up_matches_the_reference():
    # μ̄ = 2000, ε_P = 0.1: the filament bends strongly while the sphere spins up (docs/simulator.md);
    # 3000 steps (t = 15) at N = 51, where the threshold pivoting must still choose well.
    err = _compare(Params(E=1.5, mu=2000.0, alpha=0.3), Numerics(n=51, dt=5e-3, t_end=15, eps_P=0.1), 3000)
    assert max(err["r"], err["omega"], err["P"]) < 1e-8


def test_assembled_matrix_is_the_reference_matrix():
    # The fast assembly writes PaperStepper's numbers with the boundary rows reordered: compare the
    # dense matrices row by row (exact but for the order of a few floating-point sums).
    from elastoquincke.numerics import _paper_kernels as K

    nm = Numerics(n=21, dt=5e-3, t_end=1.0, eps_P=0.2)
    ref, fst = PaperStepper(P, nm), fast.FastPaperStepper(P, nm)
    st = ref.initial_state()
    for _ in range(30):
        st = ref.step(st)
    T = ref.solve_tension(st)
    ab, rhs = ref.assemble(st, T)
    nu, kl, ku = ref.n_unknowns, ref.kl, ref.ku
    A = np.zeros((nu, nu))
    for i in range(nu):
        for j in range(max(0, i - kl), min(nu, i + ku + 1)):
            A[i, j] = ab[ku + i - j, j]
    t_int = np.zeros((nm.n, 2))
    t_int[: nm.n - 1] = ref.grid.d1.apply(st.r)[: nm.n - 1]
    M = np.zeros_like(fst._M)
    b = np.zeros(nu)
    K.paper_assemble(st.r, T, t_int, st.x_p, st.theta, st.theta_prev, st.P_Q, st.P_3, fst._prm, fst._SS,
                     fst._SW, fst._bw, fst._kl_fast, M, b)
    B = np.zeros((nu, nu))
    W = M.shape[1]
    for i in range(nu):
        for w in range(W):
            j = i - fst._kl_fast + w
            if 0 <= j < nu:
                B[i, j] = M[i, w]
    last = 9 + 2 * (nm.n - 4)
    order = list(K.ROW_OF) + list(range(9, last)) + [last + 2, last + 3, last, last + 1]  # ref row i → fast
    np.testing.assert_allclose(B[order], A, rtol=1e-14, atol=1e-14 * np.max(np.abs(A)))
    np.testing.assert_allclose(b[order], rhs, rtol=1e-14, atol=1e-14 * np.max(np.abs(rhs)))


def test_tension_solve_matches_the_reference():
    from elastoquincke.numerics import _paper_kernels as K

    nm = Numerics(n=101, dt=5e-3, t_end=1.0, eps_P=0.2)
    ref, fst = PaperStepper(P, nm), fast.FastPaperStepper(P, nm)
    st = ref.initial_state()
    for _ in range(50):
        st = ref.step(st)
    T_ref = ref.solve_tension(st)
    T = np.empty(nm.n)
    K.tension_solve(st.r, st.U, fst._prm, fst._SS, fst._SW, T, np.empty((nm.n, 2)), np.empty((3, nm.n)))
    # eq. fila_T with the flux condition: a tridiagonal sweep instead of LAPACK's banded solve; the
    # right-hand side contains μ̄β_p(1 − |r_s|²)/c, whose round-off sets the agreement
    assert np.max(np.abs(T - T_ref)) < 1e-9 * max(1.0, np.max(np.abs(T_ref)))


def test_make_stepper_backends():
    nm = Numerics(n=21, scheme="paper")
    assert type(make_stepper(P, nm)) is fast.FastPaperStepper
    assert type(make_stepper(P, nm, backend="numba")) is fast.FastPaperStepper
    assert type(make_stepper(P, nm, backend="numpy")) is PaperStepper
    with pytest.raises(ValueError, match="backend"):
        make_stepper(P, nm, backend="fortran")
    with pytest.raises(ValueError, match="NumPy"):
        make_stepper(P, nm.replace(scheme="bdf2"), backend="numpy")


def test_falls_back_to_numpy_when_the_kernels_fail_to_load(monkeypatch, caplog):
    # the kernel modules fail to import (here: numba made unimportable after the package was loaded;
    # any failure of load_kernels, a compilation error included, takes the same path)
    monkeypatch.setitem(sys.modules, "numba", None)
    for mod in ("_jit", "_paper_kernels", "_bdf2_kernels", "banded"):
        monkeypatch.delitem(sys.modules, f"elastoquincke.numerics.{mod}", raising=False)
    monkeypatch.setattr(fast, "_KERNELS", None)
    monkeypatch.setattr(fast, "_FAILED", None)
    nm = Numerics(n=21, dt=5e-3, t_end=0.1, scheme="paper")
    with caplog.at_level(logging.WARNING, logger="elastoquincke.numerics"):
        s1 = make_stepper(P, nm)
        s2 = make_stepper(P, nm)
    assert type(s1) is PaperStepper and type(s2) is PaperStepper
    msgs = [r.getMessage() for r in caplog.records if "fast path is unavailable" in r.getMessage()]
    assert len(msgs) == 1  # one-time warning, naming the cause
    assert "numba" in msgs[0]
    # and the reference stepper still runs
    st = s1.step(s1.initial_state())
    assert np.isfinite(st.omega)


def test_falls_back_when_the_fast_set_up_fails(monkeypatch, caplog):
    def broken(self):
        raise RuntimeError("compilation failed (simulated)")

    monkeypatch.setattr(fast.FastPaperStepper, "_setup_fast", broken)
    from elastoquincke.numerics import _jit

    monkeypatch.setattr(_jit, "_warned", set())
    with caplog.at_level(logging.WARNING, logger="elastoquincke.numerics"):
        s = make_stepper(P, Numerics(n=21, scheme="paper"))
    assert type(s) is PaperStepper
    assert any("compilation failed (simulated)" in r.getMessage() for r in caplog.records)


def test_steps_depend_only_on_the_state():
    # checkpoint/resume within one backend: stepping a copy of a state gives the same bits
    s = fast.FastPaperStepper(P, Numerics(n=31, dt=5e-3, t_end=1.0, eps_P=0.1))
    st = s.initial_state()
    for _ in range(20):
        st = s.step(st)
    c = st.copy()
    a, b = s.step(st), s.step(c)
    s.step(s.initial_state())  # scratch arrays reused in between must not matter
    b2 = s.step(c)
    for x, y in ((a, b), (a, b2)):
        assert x.omega == y.omega and x.P_Q == y.P_Q and x.theta == y.theta
        np.testing.assert_array_equal(x.r, y.r)
        np.testing.assert_array_equal(x.tension, y.tension)
        np.testing.assert_array_equal(x.x_p, y.x_p)


def _same_state(a, b) -> None:
    for f in ("t", "step", "theta", "theta_prev", "P_Q", "P_3", "omega", "theta_check"):
        assert getattr(a, f) == getattr(b, f), f
    for f in ("x_p", "U", "r", "tension", "history"):
        x, y = getattr(a, f), getattr(b, f)
        assert (x is None and y is None) or np.array_equal(x, y), f


@pytest.mark.parametrize("scheme", ["paper", "bdf2"])
def test_advance_equals_repeated_steps_bit_for_bit(scheme):
    # advance(state, n): n steps in one compiled call; from the start (bdf2: the backward-Euler first
    # step inside the loop) and from a state in mid-run, every field identical to n calls of step()
    s = make_stepper(P, Numerics(n=31, dt=5e-3, t_end=1.0, eps_P=0.1, scheme=scheme))
    st = s.initial_state()
    for start in (st, s.advance(st, 7)[0]):
        a = start
        for _ in range(23):
            a = s.step(a)
        b, n_done = s.advance(start, 23)
        assert n_done == 23
        _same_state(a, b)
    with pytest.raises(ValueError, match="n_steps"):
        s.advance(st, 0)


@pytest.mark.parametrize("scheme", ["paper", "bdf2"])
def test_advance_stops_at_the_first_non_finite_step(scheme):
    # a NaN in the state: the first step is already non-finite, so the loop stops after it and hands
    # back that state (the run loop reports the blow-up at its time) with n_done = 1
    s = make_stepper(P, Numerics(n=31, dt=5e-3, t_end=1.0, eps_P=0.1, scheme=scheme))
    st, _ = s.advance(s.initial_state(), 3)
    st.r = st.r.copy()
    st.r[10, 0] = np.nan
    bad, n_done = s.advance(st, 50)
    assert n_done == 1 and bad.step == st.step + 1 and bad.t == bad.step * s.dt
    assert not (np.isfinite(bad.omega) and np.isfinite(bad.r).all())
