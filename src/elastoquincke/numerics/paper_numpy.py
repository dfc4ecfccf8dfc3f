"""The paper's scheme (Appendix A) for the sphere with its filament, in NumPy/SciPy: :class:`PaperStepper`.

The paper's scheme (``scheme="paper"``), one step k → k+1:

1. **Tension first.** T^{k+1}(s) solves eq. fila_T discretised with r^k (second-order finite
   differences), with T = 0 at s = 1 and the base condition 2c T_s + 6c r_ss·r_sss = −μ̄ r_s·r_t at
   s = 0. That condition contains r_s·r_t, unknown before the coupled solve; with the clamp
   r_t(0) = U + α ∂_t r_s(0) and r_s·∂_t r_s = 0, so r_s·r_t = r_s·U, which we take lagged,
   r_s^k(0)·U^k (the velocity of the previous step; U^0 = 0). This is a first-order-in-Δt error, like
   the rest of the scheme.
2. **One coupled linear solve** for [U_y, U_z, Ω, P_Q, P_3, r^{k+1}(s)] (2N+5 unknowns, planar):
   backward Euler for eq. fila_pos with the tension terms −2cT_s r_s − cT r_ss implicit in r^{k+1}
   (T = T^{k+1} known) and the projection term c(r_s·r_ssss)r_s linearised as c(r_s^k r_s^k)·r^{k+1}_ssss;
   the clamp eqs. num_bc_s0_1 and num_fix_tangent; the free-end conditions r_ss = r_sss = 0 (eq.
   BC_s1_r); the force-free conditions eq. num_force_free; the torque-free condition eq.
   num_torque_free_dis with θ̌ = 2θ^k − θ^{k−1}; the dipole equations eq. num_PQ3.
3. x_p^{k+1} = x_p^k + Δt U^{k+1}, θ^{k+1} = θ^k + Δt Ω^{k+1}.

The PDE is imposed at the interior nodes j = 2 … N−3; the eight boundary conditions take the rows of
the four end nodes. Rows are scaled (PDE rows by h⁴/|c|, k-th-derivative rows by h^k) because the raw
rows span about ten orders of magnitude (|c|/h⁴ against 1), which would otherwise leave the boundary
conditions violated at the 1e-6 level after pivoting.

Unknown ordering (keeps the matrix banded, kl = 8, ku = 12): [U_y, U_z, Ω, P_Q, P_3, y_0, z_0, y_1,
z_1, …, y_{N−1}, z_{N−1}].
"""

from __future__ import annotations

import math

import numpy as np

from ..params import Numerics, Params
from ..physics import filament as fil
from ..physics import quincke
from .fd import Grid
from .state import N_PARTICLE, State, base_tangent

__all__ = ["PaperStepper"]


class PaperStepper:
    """The Appendix A scheme for the sphere with its filament (planar, 2N+5 unknowns per step).

    This is the straightforward NumPy/SciPy implementation: it assembles the banded matrix with NumPy
    and calls :func:`scipy.linalg.solve_banded`.
    """

    model = "full"

    def __init__(self, params: Params, numerics: Numerics):
        self.params = params
        self.numerics = numerics
        self.dt = numerics.dt
        self.grid = Grid(numerics.n)
        self._setup()

    # ---- set-up of the fixed sparsity pattern -----------------------------------------------------
    def _setup(self) -> None:
        g = self.grid
        n = g.n
        self.n_unknowns = 2 * n + N_PARTICLE
        h = g.h
        c = self.params.c
        # centred interior weights (offsets -2..2) for D1, D2, D4 at nodes 2..N-3
        self._w1c = np.array([0.0, -0.5, 0.0, 0.5, 0.0]) / h
        self._w2c = np.array([0.0, 1.0, -2.0, 1.0, 0.0]) / h**2
        self._w4c = np.array([1.0, -4.0, 6.0, -4.0, 1.0]) / h**4
        self.scale_pde = h**4 / abs(c)
        j = np.arange(2, n - 2)
        self._interior = j
        o = np.arange(-2, 3)
        a = np.arange(2)
        # broadcast shape (n_int, 5, 2, 2) over (node, offset, row comp a, col comp b)
        J, O, A, B = np.meshgrid(j, o, a, a, indexing="ij")
        self._pde_rows = (9 + 2 * (J - 2) + A).ravel()
        self._pde_cols = (N_PARTICLE + 2 * (J + O) + B).ravel()
        self._pde_shape = J.shape
        # stencil rows at the ends
        self._d1_0 = g.row(g.d1, 0)
        self._d2_0 = g.row(g.d2, 0)
        self._d3_0 = g.row(g.d3, 0)
        self._d2_1 = g.row(g.d2, n - 1)
        self._d3_1 = g.row(g.d3, n - 1)
        rows, cols = self._boundary_pattern()
        self._bnd_rows, self._bnd_cols = rows, cols
        all_rows = np.concatenate([self._pde_rows, rows])
        all_cols = np.concatenate([self._pde_cols, cols])
        self.kl = int(np.max(all_rows - all_cols))
        self.ku = int(np.max(all_cols - all_rows))
        # tension system: rows 0 (flux BC), 1..N-2 (interior), N-1 (T = 0); banded (l=1, u=2)
        self._t_int = np.arange(1, n - 1)

    def _boundary_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        vals_rows, vals_cols = [], []
        for row, col, _ in self._boundary_entries(dummy=True):
            vals_rows.append(row)
            vals_cols.append(col)
        return np.array(vals_rows), np.array(vals_cols)

    @staticmethod
    def cy(j):
        return N_PARTICLE + 2 * np.asarray(j)

    @staticmethod
    def cz(j):
        return N_PARTICLE + 2 * np.asarray(j) + 1

    def _boundary_entries(self, dummy=False, st: State | None = None, T0: float = 0.0):
        """(row, col, value) of the 9 particle/base rows and the 4 free-end rows, in a fixed order."""
        p, dt, h = self.params, self.dt, self.grid.h
        n = self.grid.n
        if dummy:
            th = thc = 0.0
        else:
            th, thc = st.theta, 2.0 * st.theta - st.theta_prev
        k, eta, E, al = p.kappa, p.eta, p.E, p.alpha
        g = k * k * eta * E
        cth, sth, cck, sck = math.cos(th), math.sin(th), math.cos(thc), math.sin(thc)
        out = []
        # rows 0, 1: dipole equations eq. num_PQ3, multiplied by dt
        out += [(0, 3, 1.0 + k * dt), (0, 2, g * dt * dt * cth)]
        out += [(1, 4, 1.0 + k * dt), (1, 2, -g * dt * dt * sth)]
        # row 2: torque-free, eq. num_torque_free_dis, times h^3
        s3 = h**3
        out += [(2, 2, eta * s3), (2, 3, -E * cck * s3), (2, 4, E * sck * s3)]
        nodes = np.union1d(self._d2_0[0], self._d3_0[0])
        w2 = np.zeros(nodes.size)
        w3 = np.zeros(nodes.size)
        w2[np.searchsorted(nodes, self._d2_0[0])] = self._d2_0[1]
        w3[np.searchsorted(nodes, self._d3_0[0])] = self._d3_0[1]
        wt = (w2 - al * w3) * s3
        for jj, w in zip(nodes, wt):
            out += [(2, int(self.cy(jj)), -cck * w), (2, int(self.cz(jj)), -sck * w)]
        # rows 3, 4: force-free, eq. num_force_free, times h^3
        nodes_f = np.union1d(self._d1_0[0], self._d3_0[0])
        w1 = np.zeros(nodes_f.size)
        w3f = np.zeros(nodes_f.size)
        w1[np.searchsorted(nodes_f, self._d1_0[0])] = self._d1_0[1]
        w3f[np.searchsorted(nodes_f, self._d3_0[0])] = self._d3_0[1]
        wf = (-w3f + T0 * w1) * s3
        drag = -p.translational_drag * s3
        out += [(3, 0, drag)] + [(3, int(self.cy(jj)), w) for jj, w in zip(nodes_f, wf)]
        out += [(4, 1, drag)] + [(4, int(self.cz(jj)), w) for jj, w in zip(nodes_f, wf)]
        # rows 5, 6: base position, eq. num_bc_s0_1: r_0 − α D1 r_0 − Δt U = x_p^k, times h/α-ish
        sb = h / max(al, h)
        n1, w1b = self._d1_0
        wpos = -al * w1b * sb
        wpos = wpos + np.where(n1 == 0, sb, 0.0)
        out += [(5, 0, -dt * sb)] + [(5, int(self.cy(jj)), w) for jj, w in zip(n1, wpos)]
        out += [(6, 1, -dt * sb)] + [(6, int(self.cz(jj)), w) for jj, w in zip(n1, wpos)]
        # rows 7, 8: base tangent, eq. num_fix_tangent, times h
        out += [(7, 2, -dt * cth * h)] + [(7, int(self.cy(jj)), w * h) for jj, w in zip(n1, w1b)]
        out += [(8, 2, -dt * sth * h)] + [(8, int(self.cz(jj)), w * h) for jj, w in zip(n1, w1b)]
        # free end, eq. BC_s1_r: D2 r = 0 (times h^2), D3 r = 0 (times h^3)
        last = 9 + 2 * (n - 4)
        m2, w2e = self._d2_1
        m3, w3e = self._d3_1
        out += [(last, int(self.cy(jj)), w * h**2) for jj, w in zip(m2, w2e)]
        out += [(last + 1, int(self.cz(jj)), w * h**2) for jj, w in zip(m2, w2e)]
        out += [(last + 2, int(self.cy(jj)), w * h**3) for jj, w in zip(m3, w3e)]
        out += [(last + 3, int(self.cz(jj)), w * h**3) for jj, w in zip(m3, w3e)]
        return out

    def _boundary_rhs(self, st: State) -> np.ndarray:
        """Right-hand side of the boundary rows 0..8 (the free-end rows are homogeneous)."""
        p, dt, h = self.params, self.dt, self.grid.h
        k, eta, E, al = p.kappa, p.eta, p.E, p.alpha
        g = k * k * eta * E
        th = st.theta
        sb = h / max(al, h)
        return np.array(
            [
                st.P_Q - g * dt * math.sin(th),
                st.P_3 - g * dt * math.cos(th),
                0.0,
                0.0,
                0.0,
                st.x_p[0] * sb,
                st.x_p[1] * sb,
                math.sin(th) * h,
                -math.cos(th) * h,
            ]
        )

    # ---- the two solves ---------------------------------------------------------------------------
    def solve_tension(self, st: State) -> np.ndarray:
        """T^{k+1} from r^k (eq. fila_T with the penalty term and its two boundary conditions)."""
        p, g = self.params, self.grid
        n, h = g.n, g.h
        r_s, r_ss, r_sss, r_ssss = g.derivatives(st.r)
        rhs = fil.tension_rhs(r_s, r_ss, r_sss, r_ssss, p.mu, p.beta_p, p.c)
        ab = np.zeros((4, n))  # u = 2, l = 1: ab[2 + i - j, j]
        i = self._t_int
        ab[2 + 0, i] = -2.0 / h**2 - 0.5 * np.einsum("ij,ij->i", r_ss[i], r_ss[i])  # diagonal
        ab[2 - 1, i + 1] = 1.0 / h**2  # super-diagonal (i, i+1)
        ab[2 + 1, i - 1] = 1.0 / h**2  # sub-diagonal (i, i-1)
        b = np.empty(n)
        b[i] = rhs[i]
        # row 0: one-sided D1 T = flux (times h)
        cols, w = g.row(g.d1, 0)
        for cc, ww in zip(cols, w):
            ab[2 + 0 - cc, cc] = ww * h
        b[0] = h * fil.tension_base_flux(r_s[0], r_ss[0], r_sss[0], st.U, p.mu, p.c)
        # row N-1: T = 0
        ab[2, n - 1] = 1.0
        b[n - 1] = 0.0
        from scipy.linalg import solve_banded  # here: the compiled subclasses never need SciPy

        return solve_banded((1, 2), ab, b, check_finite=False)

    def assemble(self, st: State, tension: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Banded matrix (LAPACK storage, shape (kl+ku+1, 2N+5)) and right-hand side of step 2."""
        p, g, dt = self.params, self.grid, self.dt
        n, c, mu = g.n, p.c, p.mu
        j = self._interior
        sc = self.scale_pde
        vals = pde_row_blocks(self, st.r, tension, mu, c, dt, sc)
        ab = np.zeros((self.kl + self.ku + 1, self.n_unknowns))
        ab[self.ku + self._pde_rows - self._pde_cols, self._pde_cols] = vals.ravel()
        entries = self._boundary_entries(st=st, T0=float(tension[0]))
        br = self._bnd_rows
        bc = self._bnd_cols
        bv = np.array([e[2] for e in entries])
        # boundary rows may repeat a (row, col) pair (e.g. y_0 in the base-position row): accumulate
        np.add.at(ab, (self.ku + br - bc, bc), bv)
        rhs = np.zeros(self.n_unknowns)
        rhs[:9] = self._boundary_rhs(st)
        rhs[9 : 9 + 2 * (n - 4)] = ((mu / dt) * sc) * st.r[j].ravel()
        return ab, rhs

    def step(self, st: State) -> State:
        """Advance one time step (steps 1–3 of the module docstring)."""
        tension = self.solve_tension(st)
        ab, rhs = self.assemble(st, tension)
        from scipy.linalg import solve_banded  # here: the compiled subclasses never need SciPy

        u = solve_banded((self.kl, self.ku), ab, rhs, check_finite=False)
        return self._unpack(st, u, tension)

    def _unpack(self, st: State, u: np.ndarray, tension: np.ndarray) -> State:
        dt = self.dt
        U = u[0:2].copy()
        om = float(u[2])
        return State(
            t=(st.step + 1) * dt,
            step=st.step + 1,
            theta=st.theta + dt * om,
            theta_prev=st.theta,
            P_Q=float(u[3]),
            P_3=float(u[4]),
            omega=om,
            x_p=st.x_p + dt * U,
            U=U,
            r=u[N_PARTICLE:].reshape(-1, 2).copy(),
            tension=tension,
            theta_check=2.0 * st.theta - st.theta_prev,
        )

    # ---- initial state and diagnostics ------------------------------------------------------------
    def initial_state(self) -> State:
        """Straight filament along −e_p, clamped at the sphere surface; dipole of eq. bp_perturb."""
        p, nm = self.params, self.numerics
        th = nm.theta0
        pq, p3 = quincke.initial_dipole(p, th, nm.eps_P)
        r = (p.alpha + self.grid.s)[:, None] * base_tangent(th)[None, :]
        # Ω at t = 0 from the torque balance (the straight filament exerts no torque): not zero, since
        # the dipole is perturbed (caption of Fig. 3). It is reported only; the step does not use it.
        om = quincke.electric_torque(p, th, pq, p3) / p.eta
        return State(
            t=0.0, step=0, theta=th, theta_prev=th, P_Q=pq, P_3=p3, omega=om,
            r=r, tension=np.zeros(self.grid.n), theta_check=th,
        )

    def diagnostics(self, st: State) -> dict[str, float]:
        """Torques on the particle, base tension and inextensibility error of a state.

        The torques are evaluated as in the discrete balance eq. num_torque_free_dis of the step that
        produced ``st`` (tangent and field angle θ̌ = 2θ^{k} − θ^{k−1}); their sum is the residual of
        that equation, i.e. zero to solver precision.
        """
        p, g = self.params, self.grid
        r = st.r
        th_check = st.theta_check
        r_s = g.d1.apply(r)
        r_ss0 = g.d2.weights[0] @ r[g.d2.start[0] : g.d2.start[0] + g.d2.width]
        r_sss0 = g.d3.weights[0] @ r[g.d3.start[0] : g.d3.start[0] + g.d3.width]
        el = fil.elastic_torque(base_tangent(th_check), r_ss0, r_sss0, p.alpha)
        ele = quincke.electric_torque(p, th_check, st.P_Q, st.P_3)
        return {
            "torque_elastic": el,
            "torque_electric": ele,
            "torque_hydro": -p.eta * st.omega,
            "tension_base": float(st.tension[0]),
            "inextensibility_error": float(np.max(np.abs(np.hypot(r_s[:, 0], r_s[:, 1]) - 1.0))),
        }


def pde_row_blocks(stepper, r: np.ndarray, tension: np.ndarray, mu: float, c: float, dt: float,
                   scale: float) -> np.ndarray:
    """The interior rows of eq. fila_pos in step 2, for a filament in d = 2 or 3 dimensions.

    Backward Euler with the tension terms −2cT_s r_s − cT r_ss implicit in r^{k+1} and the projection
    term linearised as c(I + r_s^k r_s^k)·r^{k+1}_ssss, on the five-point stencil: returns the blocks,
    shape (n_int, 5, d, d), already multiplied by the row scale. ``stepper`` provides the grid, the
    interior nodes and the stencil weights ``_w1c``, ``_w2c``, ``_w4c`` (the planar
    :class:`PaperStepper` and the 3D stepper share this function).
    """
    g, j = stepper.grid, stepper._interior
    t = g.d1.apply(r)[j]  # lagged tangent r_s^k at interior nodes, (n_int, d)
    T = tension[j]
    Ts = g.d1.apply(tension)[j]
    eye = np.eye(r.shape[1])
    proj = eye[None] + t[:, :, None] * t[:, None, :]  # (n_int, d, d): I + r_s r_s
    diag_part = (
        (mu / dt) * (np.arange(-2, 3) == 0)[None, :]
        + 2.0 * c * Ts[:, None] * stepper._w1c[None, :]
        + c * T[:, None] * stepper._w2c[None, :]
    )
    return (
        diag_part[:, :, None, None] * eye[None, None]
        - c * stepper._w4c[None, :, None, None] * proj[:, None, :, :]
    ) * scale
