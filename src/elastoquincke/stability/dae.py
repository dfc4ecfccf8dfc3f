r"""The semi-discrete full model as a differential-algebraic system ``M q̇ = F(q)``.

The Appendix A scheme (:class:`elastoquincke.numerics.stepper.PaperStepper`) is a time discretisation
of one semi-discrete system. Taking Δt → 0 in it — the lagged tangent r_s^k, the lagged tension
T^{k+1}(r^k), the lagged base velocity U^k of the tension flux, the extrapolated angle θ̌ = 2θ^k − θ^{k−1}
and the linearised sin θ^{k+1}, cos θ^{k+1} of eq. theta_small all become instantaneous — gives the
index-1 DAE written here, with *the same* discrete operators: the second-order stencils of
:class:`elastoquincke.numerics.fd.Grid`, eq. fila_pos at the interior nodes j = 2 … N−3, the clamp
(eqs. num_bc_s0_1, num_fix_tangent) in the rows of nodes 0 and 1, the free end (eq. BC_s1_r) in the
rows of nodes N−2 and N−1, the force- and torque-free conditions (eqs. num_force_free,
num_torque_free), the dipole equations (eqs. non-PQ, non-P3) and the tension equation (eq. fila_T with
its penalty term, T_s(0) from the tension boundary condition of §2.4 with r_s·r_t = r_s·U, T(1) = 0).
The rows carry the stepper's scalings (PDE rows × h⁴/|c|, k-th-derivative rows × h^k), which change
neither the solutions nor the generalised eigenvalues.

Two formulations share the code:

* :class:`LabDAE` — the lab frame, ``q = (r (2N, node-major y, z), x_p (2), θ, P_Q, P_3, U (2), Ω,
  T (N))``; differential variables: the interior nodes of r, x_p, θ, P_Q, P_3 (2N−3 of them).
* :class:`CorotatingDAE` — the frame that translates and rotates with the particle. With
  ρ(s) = R(θ)ᵀ(r(s) − x_p), u = R(θ)ᵀU and the *lab-frame* dipole P = (P_y, P_z) the equations no
  longer contain θ or x_p (the model is invariant under rigid motions of the mechanical part with the
  lab-frame dipole held fixed; the field enters only through eq. non-PQ/non-P3 and the electric torque
  (P × E)_x = Ē P_y). ``q = (ρ (2N), P_y, P_z, u (2), Ω, T (N))``, differential variables: interior ρ
  and P (2N−6). Eq. fila_pos becomes μ̄(ρ_t + u + Ω e_x × ρ) = c[…](ρ, T), the dipole equations
  Ṗ = Ω e_x × P − κ(P + κη̄Ē e_z), and the kinematics θ̇ = Ω, ẋ_p = R(θ)u decouple. Steady spinning
  (constant Ω, shape steady in the body frame, dipole steady in the *lab* frame — the Quincke dipole
  does not turn with the particle) is a steady state of this system, and its linearisation gives the
  stability of the relative equilibrium directly (no neutral modes remain).

Residuals accept complex ``q`` (and complex μ̄) and are analytic, so the Jacobians are exact
complex-step derivatives, assembled with a column colouring (every row touches at most six
consecutive nodes), see :meth:`BaseDAE.jacobian`.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from ..numerics.fd import Grid
from ..params import Params

__all__ = ["BaseDAE", "LabDAE", "CorotatingDAE", "COMPLEX_STEP"]

#: Imaginary step of the complex-step derivative (any tiny value: no subtractive cancellation).
COMPLEX_STEP = 1e-30

_PATTERNS: dict[tuple[str, int], dict[int, np.ndarray]] = {}


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class BaseDAE:
    """Common pieces: grid, operators, row scalings, filament and tension residuals, Jacobians."""

    #: number of unknowns after r/ρ and before T (set by subclasses)
    n_mid: int = 0
    #: names of the unknowns between r and T, in order
    mid_names: tuple[str, ...] = ()

    def __init__(self, params: Params, n: int):
        if not params.filament:
            raise ValueError("the DAE needs the filament (Params(filament=True))")
        self.params = params
        self.n = int(n)
        self.grid = Grid(self.n)
        g = self.grid
        self.h = g.h
        self.D1 = g.d1.matrix()
        self.D2 = g.d2.matrix()
        self.D3 = g.d3.matrix()
        self.D4 = g.d4.matrix()
        self.interior = np.arange(2, self.n - 2)
        c = params.c
        self.scale_pde = self.h**4 / abs(c)
        self.scale_base = self.h / max(params.alpha, self.h)
        # unknown layout
        self.i_r = slice(0, 2 * self.n)
        self.i_mid = 2 * self.n
        self.i_T = slice(2 * self.n + self.n_mid, 3 * self.n + self.n_mid)
        self.size = 3 * self.n + self.n_mid
        self.index = {name: self.i_mid + k for k, name in enumerate(self.mid_names)}

    # ---- pieces shared by both frames ---------------------------------------------------------------
    def _derivs(self, r):
        return self.D1 @ r, self.D2 @ r, self.D3 @ r, self.D4 @ r

    def _elastic(self, r_s, r_ss, r_ssss, T, T_s):
        """c[−2T_s r_s − T r_ss + r_ssss + (r_s·r_ssss) r_s] at the interior nodes (eq. fila_pos)."""
        j = self.interior
        c = self.params.c
        t = r_s[j]
        return c * (
            -2.0 * T_s[j, None] * t
            - T[j, None] * r_ss[j]
            + r_ssss[j]
            + _dot(t, r_ssss[j])[:, None] * t
        )

    def _tension_rows(self, r_s, r_ss, r_sss, r_ssss, T, base_dot_U, mu):
        """Rows of eq. fila_T (divided by 2c) with the two boundary conditions, as in
        :meth:`PaperStepper.solve_tension`: h·(T_s(0) − flux), interior D2T − ½|r_ss|²T − rhs, T(1)."""
        p = self.params
        c, beta = p.c, p.beta_p
        out = [None] * 3
        T_s = self.D1 @ T
        flux = -3.0 * _dot(r_ss[0], r_sss[0]) - mu * base_dot_U / (2.0 * c)
        out[0] = np.atleast_1d(self.h * (T_s[0] - flux))
        i = slice(1, self.n - 1)
        penalty = (mu * beta / c) * (1.0 - _dot(r_s[i], r_s[i]))
        rhs = 0.5 * (-7.0 * _dot(r_ss[i], r_ssss[i]) - 6.0 * _dot(r_sss[i], r_sss[i]) - penalty)
        d2T = (T[:-2] - 2.0 * T[1:-1] + T[2:]) / self.h**2
        out[1] = d2T - 0.5 * _dot(r_ss[i], r_ss[i]) * T[i] - rhs
        out[2] = np.atleast_1d(T[-1])
        return np.concatenate(out), T_s

    def _free_end_rows(self, r_ss, r_sss):
        h = self.h
        return np.concatenate([h**2 * r_ss[-1], h**3 * r_sss[-1]])

    def _assemble_r_rows(self, pde, clamp_pos, clamp_tan, free):
        """Rows of the 2N filament unknowns: nodes 0, 1 take the clamp, N−2, N−1 the free end."""
        n = self.n
        rows = np.empty((n, 2), dtype=np.result_type(pde, clamp_pos, clamp_tan, free))
        rows[0] = clamp_pos
        rows[1] = clamp_tan
        rows[2 : n - 2] = pde * self.scale_pde
        rows[n - 2] = free[:2]
        rows[n - 1] = free[2:]
        return rows.ravel()

    # ---- interface --------------------------------------------------------------------------------
    def residual(self, q: np.ndarray, mu=None) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def mass_diagonal(self, mu=None) -> np.ndarray:
        """Diagonal of M (the DAE is ``M q̇ = F(q)``); zero on the algebraic unknowns."""
        mu = self.params.mu if mu is None else mu
        m = np.zeros(self.size)
        r_int = np.zeros((self.n, 2))
        r_int[self.interior] = mu * self.scale_pde
        m[self.i_r] = r_int.ravel()
        for name in self.differential_mid:
            m[self.index[name]] = 1.0
        return m

    differential_mid: tuple[str, ...] = ()

    def mass(self, mu=None) -> sp.csc_matrix:
        return sp.diags(self.mass_diagonal(mu)).tocsc()

    @cached_property
    def differential(self) -> np.ndarray:
        """Indices of the differential unknowns (nonzero mass)."""
        return np.flatnonzero(self.mass_diagonal() != 0.0)

    @cached_property
    def algebraic(self) -> np.ndarray:
        return np.flatnonzero(self.mass_diagonal() == 0.0)

    @cached_property
    def _colours(self) -> list[np.ndarray]:
        """Column groups with disjoint row supports: node-based unknowns (r_j,y, r_j,z, T_j) of nodes
        ``sep`` apart share a colour (each row touches at most six consecutive nodes, the widest
        one-sided stencil); the particle unknowns get a colour each."""
        g = self.grid
        sep = max(g.d1.width, g.d2.width, g.d3.width, g.d4.width) + 1
        groups = []
        nodes = np.arange(self.n)
        for k in range(sep):
            sel = nodes[nodes % sep == k]
            groups.append(2 * sel)  # y
            groups.append(2 * sel + 1)  # z
            groups.append(self.i_T.start + sel)  # T
        for m in range(self.n_mid):
            groups.append(np.array([self.i_mid + m]))
        return groups

    def _pattern(self) -> dict[int, np.ndarray]:
        """Row support of every column (structural, found once per (class, N) by complex-step columns
        at a random point, where no entry vanishes by accident)."""
        key = (type(self).__name__, self.n)
        if key not in _PATTERNS:
            rng = np.random.default_rng(12345)
            q = rng.uniform(0.5, 1.5, self.size)
            support = {}
            for k in range(self.size):
                dq = np.zeros(self.size, dtype=complex)
                dq[k] = 1j * COMPLEX_STEP
                support[k] = np.flatnonzero(np.imag(self.residual(q + dq)) != 0.0)
            _PATTERNS[key] = support
        return _PATTERNS[key]

    @cached_property
    def _compressed(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """For each colour: (columns, rows, owning column of each row); checks that the row supports
        of the columns of one colour are disjoint."""
        support = self._pattern()
        out = []
        for grp in self._colours:
            if grp.size == 0:
                continue
            rows = np.concatenate([support[int(k)] for k in grp])
            owner = np.concatenate([np.full(support[int(k)].size, k) for k in grp])
            if np.unique(rows).size != rows.size:
                raise RuntimeError("Jacobian colouring is not valid for this stencil layout")
            out.append((grp, rows, owner))
        return out

    def jacobian(self, q: np.ndarray, mu=None) -> sp.csc_matrix:
        """Exact (complex-step) sparse Jacobian ∂F/∂q at a real ``q`` (one residual per colour)."""
        q = np.asarray(q, dtype=float)
        rows_all, cols_all, vals_all = [], [], []
        for grp, rows, owner in self._compressed:
            dq = np.zeros(self.size, dtype=complex)
            dq[grp] = 1j * COMPLEX_STEP
            col = np.imag(self.residual(q + dq, mu)) / COMPLEX_STEP
            rows_all.append(rows)
            cols_all.append(owner)
            vals_all.append(col[rows])
        rows = np.concatenate(rows_all)
        cols = np.concatenate(cols_all)
        vals = np.concatenate(vals_all)
        return sp.csc_matrix((vals, (rows, cols)), shape=(self.size, self.size))

    def jacobian_dense_check(self, q: np.ndarray, mu=None) -> np.ndarray:
        """Column-by-column complex-step Jacobian (dense; for tests of the colouring)."""
        q = np.asarray(q, dtype=float)
        J = np.empty((self.size, self.size))
        for k in range(self.size):
            dq = np.zeros(self.size, dtype=complex)
            dq[k] = 1j * COMPLEX_STEP
            J[:, k] = np.imag(self.residual(q + dq, mu)) / COMPLEX_STEP
        return J

    def d_dmu(self, q: np.ndarray, mu=None) -> np.ndarray:
        """∂F/∂μ̄ at fixed q (complex step in μ̄)."""
        mu = self.params.mu if mu is None else mu
        return np.imag(self.residual(np.asarray(q, dtype=complex), mu + 1j * COMPLEX_STEP)) / COMPLEX_STEP

    def with_mu(self, mu: float):
        """The same system at another μ̄ (a new object; operators are rebuilt, which is cheap)."""
        return type(self)(self.params.replace(mu=float(mu)), self.n)


class LabDAE(BaseDAE):
    """The lab-frame DAE, ``q = (r, x_p, θ, P_Q, P_3, U, Ω, T)`` (see the module docstring)."""

    mid_names = ("y_p", "z_p", "theta", "P_Q", "P_3", "U_y", "U_z", "omega")
    n_mid = 8
    differential_mid = ("y_p", "z_p", "theta", "P_Q", "P_3")

    def residual(self, q: np.ndarray, mu=None) -> np.ndarray:
        """F(q) of ``M q̇ = F(q)`` (rows in the order of the unknowns)."""
        p = self.params
        mu = p.mu if mu is None else mu
        n, h, al, E, k = self.n, self.h, p.alpha, p.E, p.kappa
        eta = al**3 * mu
        r = q[: 2 * n].reshape(n, 2)
        m = q[2 * n : 2 * n + 8]
        xp, th, PQ, P3, U, Om = m[0:2], m[2], m[3], m[4], m[5:7], m[7]
        T = q[self.i_T]
        r_s, r_ss, r_sss, r_ssss = self._derivs(r)
        cth, sth = np.cos(th), np.sin(th)
        tan0 = np.stack([sth, -cth])  # r_s(0) = −e_p (eq. nonbrs_s0)
        trows, T_s = self._tension_rows(r_s, r_ss, r_sss, r_ssss, T, _dot(r_s[0], U), mu)
        pde = self._elastic(r_s, r_ss, r_ssss, T, T_s)
        clamp_pos = self.scale_base * (r[0] - al * r_s[0] - xp)  # eq. nonbr_s0 / num_bc_s0_1
        clamp_tan = h * (r_s[0] - tan0)  # eq. nonbrs_s0 / num_fix_tangent
        free = self._free_end_rows(r_ss, r_sss)  # eq. BC_s1_r
        s3 = h**3
        force = s3 * (-r_sss[0] + T[0] * r_s[0] - 0.75 * al * mu * U)  # eq. num_force_free
        torque = s3 * (  # eq. num_torque_free
            -eta * Om + E * (cth * PQ - sth * P3) + _cross(tan0, r_ss[0] - al * r_sss[0])
        )
        g = k * k * eta * E
        mid = [
            U[0],  # dx_p/dt = U (eq. par-kin)
            U[1],
            Om,  # dθ/dt = Ω
            -k * PQ - g * sth,  # eq. non-PQ
            -k * P3 - g * cth,  # eq. non-P3
            force[0],
            force[1],
            torque,
        ]
        return np.concatenate([self._assemble_r_rows(pde, clamp_pos, clamp_tan, free), np.stack(mid), trows])

    def equilibrium(self, theta: float = 0.0, x_p=(0.0, 0.0)) -> np.ndarray:
        """The straight, aligned stationary state: r = x_p − (α+s)e_p, T = 0, U = Ω = 0,
        P̂ = −κη̄Ē(sin θ̂, cos θ̂) (eq. base-dipole)."""
        p = self.params
        q = np.zeros(self.size)
        tan = np.array([math.sin(theta), -math.cos(theta)])
        r = np.asarray(x_p, float)[None, :] + (p.alpha + self.grid.s)[:, None] * tan[None, :]
        q[self.i_r] = r.ravel()
        a = -p.kappa * p.eta * p.E
        q[self.i_mid : self.i_mid + 5] = [x_p[0], x_p[1], theta, a * math.sin(theta), a * math.cos(theta)]
        return q

    def neutral_vectors(self, q: np.ndarray) -> np.ndarray:
        """The three exact null vectors of the linearisation about a stationary state (columns):
        translations along e_y, e_z and the rigid rotation about the particle centre with the lab-frame
        dipole fixed (δP_Q, δP_3) = (P_3, −P_Q) — the tangent of the family θ̂ ↦ q̂(θ̂)."""
        n = self.n
        V = np.zeros((self.size, 3))
        r = q[: 2 * n].reshape(n, 2)
        xp = q[self.index["y_p"] : self.index["y_p"] + 2]
        for a in range(2):
            e = np.zeros((n, 2))
            e[:, a] = 1.0
            V[: 2 * n, a] = e.ravel()
            V[self.index["y_p"] + a, a] = 1.0
        d = r - xp[None, :]
        V[: 2 * n, 2] = np.stack([-d[:, 1], d[:, 0]], axis=1).ravel()
        V[self.index["theta"], 2] = 1.0
        V[self.index["P_Q"], 2] = q[self.index["P_3"]]
        V[self.index["P_3"], 2] = -q[self.index["P_Q"]]
        return V


class CorotatingDAE(BaseDAE):
    """The co-rotating (body-frame mechanics, lab-frame dipole) DAE,
    ``q = (ρ, P_y, P_z, u_y, u_z, Ω, T)`` (see the module docstring)."""

    mid_names = ("P_y", "P_z", "u_y", "u_z", "omega")
    n_mid = 5
    differential_mid = ("P_y", "P_z")

    def residual(self, q: np.ndarray, mu=None) -> np.ndarray:
        p = self.params
        mu = p.mu if mu is None else mu
        n, h, al, E, k = self.n, self.h, p.alpha, p.E, p.kappa
        eta = al**3 * mu
        rho = q[: 2 * n].reshape(n, 2)
        m = q[2 * n : 2 * n + 5]
        Py, Pz, u, Om = m[0], m[1], m[2:4], m[4]
        T = q[self.i_T]
        r_s, r_ss, r_sss, r_ssss = self._derivs(rho)
        trows, T_s = self._tension_rows(r_s, r_ss, r_sss, r_ssss, T, _dot(r_s[0], u), mu)
        j = self.interior
        rj = rho[j]
        frame = u[None, :] + Om * np.stack([-rj[:, 1], rj[:, 0]], axis=1)  # u + Ω e_x × ρ
        pde = self._elastic(r_s, r_ss, r_ssss, T, T_s) - mu * frame
        tan0 = np.array([0.0, -1.0])  # body-frame clamp tangent R(θ)ᵀ(sin θ, −cos θ)
        clamp_pos = self.scale_base * (rho[0] - al * r_s[0])
        clamp_tan = h * (r_s[0] - tan0)
        free = self._free_end_rows(r_ss, r_sss)
        s3 = h**3
        force = s3 * (-r_sss[0] + T[0] * r_s[0] - 0.75 * al * mu * u)
        torque = s3 * (-eta * Om + E * Py + _cross(tan0, r_ss[0] - al * r_sss[0]))
        g = k * k * eta * E
        mid = [
            -Om * Pz - k * Py,  # lab frame: dP/dt = Ω e_x × P − κ(P + κη̄Ē e_z)
            Om * Py - k * Pz - g,
            force[0],
            force[1],
            torque,
        ]
        return np.concatenate([self._assemble_r_rows(pde, clamp_pos, clamp_tan, free), np.stack(mid), trows])

    def equilibrium(self) -> np.ndarray:
        """The stationary state in this frame: straight ρ = −(α+s)e_z, P = −κη̄Ē e_z, T = u = Ω = 0."""
        p = self.params
        q = np.zeros(self.size)
        rho = np.zeros((self.n, 2))
        rho[:, 1] = -(p.alpha + self.grid.s)
        q[self.i_r] = rho.ravel()
        q[self.index["P_z"]] = -p.kappa * p.eta * p.E
        return q

    def reflect(self, q: np.ndarray) -> np.ndarray:
        """The mirror image y → −y (Ω → −Ω): the model is reflection symmetric."""
        out = np.array(q, dtype=float, copy=True)
        out[0 : 2 * self.n : 2] *= -1.0
        for name in ("P_y", "u_y", "omega"):
            out[self.index[name]] *= -1.0
        return out

    # ---- conversions to/from the simulator's lab-frame state ----------------------------------------
    def from_lab(self, r, x_p, theta, P_Q, P_3, U, omega, tension) -> np.ndarray:
        """Body-frame unknowns from a lab-frame state (e.g. of a
        :class:`~elastoquincke.numerics.stepper.State`)."""
        c, s = math.cos(theta), math.sin(theta)
        Rt = np.array([[c, s], [-s, c]])  # R(θ)ᵀ
        rho = (np.asarray(r) - np.asarray(x_p)[None, :]) @ Rt.T
        u = Rt @ np.asarray(U)
        Py, Pz = P_Q * c - P_3 * s, P_Q * s + P_3 * c
        q = np.zeros(self.size)
        q[self.i_r] = rho.ravel()
        q[self.i_mid : self.i_mid + 5] = [Py, Pz, u[0], u[1], omega]
        q[self.i_T] = tension
        return q

    def to_lab(self, q: np.ndarray, theta: float = 0.0, x_p=(0.0, 0.0)) -> dict:
        """Lab-frame fields of a body-frame state at orientation θ and centre x_p."""
        c, s = math.cos(theta), math.sin(theta)
        R = np.array([[c, -s], [s, c]])
        rho = q[self.i_r].reshape(self.n, 2)
        Py, Pz = q[self.index["P_y"]], q[self.index["P_z"]]
        u = q[self.index["u_y"] : self.index["u_y"] + 2]
        return {
            "r": np.asarray(x_p)[None, :] + rho @ R.T,
            "x_p": np.asarray(x_p, float),
            "theta": theta,
            "P_Q": Py * c + Pz * s,
            "P_3": -Py * s + Pz * c,
            "U": R @ u,
            "omega": q[self.index["omega"]],
            "tension": q[self.i_T].copy(),
        }


class ParticleDAE:
    """The lone Quincke sphere (``Params(filament=False)``, Appendix C / §4.1): ``q = (θ, P_Q, P_3, Ω)``
    with θ̇ = Ω, eqs. non-PQ, non-P3 and the torque balance 0 = −η̄Ω + Ē(P_Q cos θ − P_3 sin θ)
    (eq. non-theta without the filament) — the semi-discrete system of :class:`ParticleStepper`."""

    mid_names = ("theta", "P_Q", "P_3", "omega")

    def __init__(self, params: Params, n: int | None = None):
        self.params = params
        self.n = 0
        self.size = 4
        self.index = {k: i for i, k in enumerate(self.mid_names)}

    def residual(self, q, mu=None):
        p = self.params
        mu = p.mu if mu is None else mu
        eta = p.alpha**3 * mu
        th, PQ, P3, Om = q[0], q[1], q[2], q[3]
        g = p.kappa**2 * eta * p.E
        return np.stack([Om, -p.kappa * PQ - g * np.sin(th), -p.kappa * P3 - g * np.cos(th),
                         -eta * Om + p.E * (np.cos(th) * PQ - np.sin(th) * P3)])

    def mass_diagonal(self, mu=None):
        return np.array([1.0, 1.0, 1.0, 0.0])

    def jacobian(self, q, mu=None):
        q = np.asarray(q, dtype=float)
        J = np.empty((4, 4))
        for k in range(4):
            dq = np.zeros(4, dtype=complex)
            dq[k] = 1j * COMPLEX_STEP
            J[:, k] = np.imag(self.residual(q + dq, mu)) / COMPLEX_STEP
        return sp.csc_matrix(J)

    def equilibrium(self, theta: float = 0.0) -> np.ndarray:
        a = -self.params.kappa * self.params.eta * self.params.E
        return np.array([theta, a * math.sin(theta), a * math.cos(theta), 0.0])

    def neutral_vectors(self, q: np.ndarray) -> np.ndarray:
        """The rotation θ̂ → θ̂ + δ with the lab dipole fixed."""
        return np.array([[1.0], [q[2]], [-q[1]], [0.0]])
