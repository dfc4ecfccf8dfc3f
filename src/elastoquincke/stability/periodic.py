r"""Self-oscillation as a periodic orbit of the simulator's step map; discrete relative equilibria.

The Appendix A step (:class:`PaperStepper`, or its compiled twin ``FastPaperStepper`` when its
kernels compile — same numbers) is exactly equivariant under rigid motions of the mechanical part with the
lab-frame dipole held fixed (the torque sees Ē P_y, the dipole equations rotate covariantly, eq.
num_PQ3 with eq. theta_small, and θ̌ shifts with θ). So it acts on the *reduced* state

    z = (ρ^k (2N), P_y^k, P_z^k, ω^k, u^k (2)),    ρ^k = R(θ^k)ᵀ(r^k − x_p^k), u^k = R(θ^k)ᵀU^k,
    ω^k = (θ^k − θ^{k−1})/Δt,

(body-frame filament shape, lab-frame dipole, the lag needed by θ̌ and by the tension flux) by
:class:`ReducedMap`: lift z to a stepper state at θ = 0, x_p = 0, step, reduce. In these coordinates

* steady spinning of the simulation is a fixed point of one step (:func:`discrete_spinning`), its
  stability the eigenvalues of that step's Jacobian (dense, central differences, 2N+5 steps);
* the self-oscillation is a fixed point of K steps with Δt = T/K (period T = KΔt an unknown; K is
  fixed during a solve and Δt stays within half a step of the nominal one), found by Newton–GMRES
  with finite-difference Jacobian–vector products (:func:`shoot`). The period map is a tiny
  perturbation of a low-rank map (the filament modes decay like e^{−8T} and faster over one period),
  so GMRES needs only a few period integrations per Newton step. Phase condition
  ⟨z − z_ref, f_ref⟩ = 0 with f_ref the one-step flow direction at the reference.
* Floquet multipliers: Arnoldi (ARPACK) on the linearised period map (:func:`floquet`);
* continuation in μ̄: pseudo-arclength in (z, T, log μ̄) with a secant predictor
  (:func:`periodic_branch`).

Because Δt is that of the simulation, these orbits are the simulation's limit cycles themselves
(not their Δt → 0 limit); the exact semi-discrete DAE (:mod:`.dae`) differs from them by O(Δt).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from ..numerics.registry import make_stepper
from ..numerics.state import State
from ..params import Numerics, Params

__all__ = ["make_fast_stepper", "ReducedMap", "discrete_spinning", "DiscreteSpinning", "PeriodicOrbit",
           "shoot", "floquet", "periodic_branch", "newton_gmres"]


def make_fast_stepper(params: Params, n: int, dt: float):
    """The paper scheme's stepper from :func:`~elastoquincke.numerics.registry.make_stepper`: compiled,
    or the NumPy reference (same scheme, same numbers) if the kernels cannot be compiled."""
    return make_stepper(params, Numerics(n=n, dt=dt, t_end=max(dt, 1.0), scheme="paper"))


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


class ReducedMap:
    """The step map of the simulator in the reduced coordinates z (module docstring)."""

    def __init__(self, params: Params, n: int, dt: float = 5e-3):
        self.params = params
        self.n = int(n)
        self.dt0 = float(dt)
        self._steppers: dict[float, object] = {}
        self.size = 2 * self.n + 5
        pmag = max(1.0, params.kappa * params.eta * params.E)
        #: typical magnitudes: shape 1, dipole |P̂|, ω 1, u 0.05
        self.scale = np.concatenate([np.ones(2 * self.n), [pmag, pmag, 1.0, 0.05, 0.05]])

    def stepper(self, dt: float):
        key = round(dt, 15)
        if key not in self._steppers:
            if len(self._steppers) > 8:
                self._steppers.clear()
            self._steppers[key] = make_fast_stepper(self.params, self.n, dt)
        return self._steppers[key]

    # ---- coordinates --------------------------------------------------------------------------------
    def lift(self, z: np.ndarray, dt: float) -> State:
        n = self.n
        r = z[: 2 * n].reshape(n, 2).copy()
        Py, Pz, om, uy, uz = z[2 * n :]
        return State(t=0.0, step=0, theta=0.0, theta_prev=-om * dt, P_Q=float(Py), P_3=float(Pz),
                     omega=float(om), x_p=np.zeros(2), U=np.array([uy, uz]), r=r,
                     tension=np.zeros(n), theta_check=0.0)

    def reduce(self, st: State, dt: float) -> np.ndarray:
        Rt = _rot(st.theta).T
        rho = (st.r - st.x_p[None, :]) @ Rt.T
        c, s = math.cos(st.theta), math.sin(st.theta)
        Py, Pz = st.P_Q * c - st.P_3 * s, st.P_Q * s + st.P_3 * c
        u = Rt @ st.U
        om = (st.theta - st.theta_prev) / dt
        return np.concatenate([rho.ravel(), [Py, Pz, om, u[0], u[1]]])

    def from_state(self, st: State, dt: float | None = None) -> np.ndarray:
        """z of a simulation state (e.g. the end of a run)."""
        return self.reduce(st, dt or self.dt0)

    def advance(self, z: np.ndarray, k: int, dt: float, record: bool = False):
        """z after k steps of size dt (and, with ``record``, Ω after each step and the lab motion).

        A state the step cannot handle (a wild Newton iterate) gives NaNs instead of an exception, so
        that the damped Newton iteration can back off."""
        try:
            return self._advance(z, k, dt, record)
        except (ZeroDivisionError, FloatingPointError, ArithmeticError, ValueError, np.linalg.LinAlgError):
            if record:
                raise
            return np.full(self.size, np.nan)

    def _advance(self, z, k, dt, record):
        stp = self.stepper(dt)
        st = self.lift(z, dt)
        om = np.empty(k) if record else None
        for i in range(k):
            st = stp.step(st)
            if record:
                om[i] = st.omega
        out = self.reduce(st, dt)
        if record:
            return out, om, st
        return out


# ---- generic Newton–GMRES ----------------------------------------------------------------------------
def newton_gmres(H, y0: np.ndarray, *, tol: float = 1e-9, maxit: int = 12, fd_eps: float = 1e-7,
                 gmres_rtol: float = 1e-4, krylov: int = 40, max_step: float = 1.0, verbose: bool = False):
    """Solve H(y) = 0 (y scaled to O(1)) by inexact Newton with FD Jacobian–vector products.

    Steps longer than ``max_step`` (scaled norm) are shortened; a step that raises ‖H‖ more than
    twofold (or gives NaN) is halved up to six times. Returns (y, info) with
    ``info = {"iterations", "residual", "evaluations"}``.
    """
    y = np.array(y0, dtype=float, copy=True)
    r = H(y)
    nev = 1
    for it in range(1, maxit + 1):
        rn = np.linalg.norm(r)
        if verbose:
            print(f"  newton {it - 1}: |H| = {rn:.3e}", flush=True)
        if rn < tol:
            return y, {"iterations": it - 1, "residual": rn, "evaluations": nev}
        counter = [0]

        def mv(v, y=y, r=r, counter=counter):
            counter[0] += 1
            nv = np.linalg.norm(v)
            if nv == 0:
                return np.zeros_like(v)
            e = fd_eps / nv
            return (H(y + e * v) - r) / e

        A = spla.LinearOperator((y.size, y.size), matvec=mv, dtype=float)
        dy, _ = spla.gmres(A, -r, rtol=gmres_rtol, restart=krylov, maxiter=2, atol=0.0)
        nev += counter[0]
        if not np.all(np.isfinite(dy)):
            raise RuntimeError("Newton-GMRES: the linearised period map gave non-finite values")
        if np.linalg.norm(dy) > max_step:
            dy *= max_step / np.linalg.norm(dy)
        # damped update if the residual grows a lot
        lam = 1.0
        for _ in range(6):
            yn = y + lam * dy
            rn_new = H(yn)
            nev += 1
            if np.all(np.isfinite(rn_new)) and np.linalg.norm(rn_new) < max(2.0 * rn, 1e-12):
                break
            lam *= 0.5
        y, r = yn, rn_new
    rn = np.linalg.norm(r)
    if rn < 1e3 * tol:
        return y, {"iterations": maxit, "residual": rn, "evaluations": nev}
    raise RuntimeError(f"Newton-GMRES did not converge (|H| = {rn:.3e})")


# ---- discrete spinning ---------------------------------------------------------------------------------
@dataclass
class DiscreteSpinning:
    """A relative equilibrium of the simulator's step: ``omega``, ``z`` and the step-Jacobian
    eigenvalues ``lam`` (sorted by modulus) with the implied rates ``sigma`` = log λ/Δt."""

    params: Params
    n: int
    dt: float
    z: np.ndarray
    lam: np.ndarray

    @property
    def omega(self) -> float:
        return float(self.z[2 * self.n + 2])

    @property
    def sigma(self) -> np.ndarray:
        return np.log(self.lam.astype(complex)) / self.dt

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.lam)) < 1.0)


def _dense_jac(f, z, scale, rel=None):
    """Fourth-order central differences; relative step min(1e-6, 4e-4/N²) as in
    :func:`.stepmap.step_jacobian` (the step's nonlinearity sharpens like 1/h²)."""
    if rel is None:
        n = (z.size - 5) // 2
        rel = min(1e-6, 4e-4 / n**2)
    J = np.empty((z.size, z.size))
    for k in range(z.size):
        h = rel * scale[k]
        e = np.zeros(z.size)
        e[k] = h
        J[:, k] = (8 * (f(z + e) - f(z - e)) - (f(z + 2 * e) - f(z - 2 * e))) / (12 * h)
    return J


def discrete_spinning(params: Params, n: int, z0: np.ndarray, dt: float = 5e-3, *, tol: float = 1e-11,
                      maxit: int = 12) -> DiscreteSpinning:
    """Fixed point of the reduced one-step map near z0 (Newton with a dense central-difference
    Jacobian), with its eigenvalues."""
    rm = ReducedMap(params, n, dt)
    f = lambda z: rm.advance(z, 1, dt) - z  # noqa: E731
    z = np.array(z0, float)
    prev = math.inf
    for it in range(maxit):
        r = f(z)
        J = _dense_jac(f, z, rm.scale)
        dz = np.linalg.solve(J, -r)
        z = z + dz
        step = np.linalg.norm(dz / rm.scale)
        if step < tol * (1 + np.linalg.norm(z / rm.scale)):
            break
        if it >= 2 and step > 0.5 * prev:  # stagnation at the round-off floor
            break
        prev = step
    res = np.linalg.norm(f(z) / rm.scale)
    if res > 1e-7:
        raise RuntimeError(f"discrete spinning: Newton did not converge (|F| = {res:.2e})")
    J = _dense_jac(lambda x: rm.advance(x, 1, dt), z, rm.scale)
    lam = np.linalg.eigvals(J)
    lam = lam[np.argsort(-np.abs(lam))]
    return DiscreteSpinning(params, n, dt, z, lam)


# ---- periodic orbits -------------------------------------------------------------------------------------
@dataclass
class PeriodicOrbit:
    """A limit cycle of the simulator's step map.

    ``z`` (reduced state at the phase point), ``period`` = K·Δt, ``omega_min/max/mean`` of Ω over
    the cycle, ``omega_amplitude`` = (max − min)/2 (as in :func:`elastoquincke.analysis.summarize`),
    ``drift`` = net rotation per period (0 for the symmetric oscillation), ``swim_speed`` = |Δx_p|/T,
    ``multipliers`` (Floquet, largest first, trivial ≈ 1 included) when computed.
    """

    params: Params
    n: int
    dt0: float
    K: int
    z: np.ndarray
    period: float
    omega_min: float = math.nan
    omega_max: float = math.nan
    omega_mean: float = math.nan
    drift: float = math.nan
    swim_speed: float = math.nan
    multipliers: np.ndarray | None = None
    residual: float = math.nan
    evaluations: int = 0
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        return self.period / self.K

    @property
    def omega_amplitude(self) -> float:
        return 0.5 * (self.omega_max - self.omega_min)

    @property
    def stable(self) -> bool | None:
        if self.multipliers is None:
            return None
        nontriv = _nontrivial(self.multipliers)
        return bool(np.max(np.abs(nontriv)) < 1.0) if nontriv.size else True

    def to_dict(self) -> dict:
        d = {"E": self.params.E, "mu": self.params.mu, "alpha": self.params.alpha, "n": self.n,
             "dt": self.dt, "K": self.K, "period": self.period, "omega_amplitude": self.omega_amplitude,
             "omega_min": self.omega_min, "omega_max": self.omega_max, "omega_mean": self.omega_mean,
             "drift": self.drift, "swim_speed": self.swim_speed, "residual": self.residual,
             "stable": self.stable, "wall_s": self.wall_s}
        if self.multipliers is not None:
            d["multipliers"] = [[float(m.real), float(m.imag)] for m in self.multipliers]
        return d


def _nontrivial(mult: np.ndarray) -> np.ndarray:
    """Multipliers without the trivial one (the one closest to 1)."""
    mult = np.asarray(mult)
    if mult.size == 0:
        return mult
    i = int(np.argmin(np.abs(mult - 1.0)))
    return np.delete(mult, i)


def _orbit_measures(rm: ReducedMap, z: np.ndarray, K: int, dt: float) -> dict:
    _, om, st = rm.advance(z, K, dt, record=True)
    return {"omega_min": float(om.min()), "omega_max": float(om.max()), "omega_mean": float(om.mean()),
            "drift": float(st.theta), "swim_speed": float(np.hypot(*st.x_p) / (K * dt))}


def shoot(params: Params, n: int, z0: np.ndarray, T0: float, dt0: float = 5e-3, *, tol: float = 1e-8,
          z_ref: np.ndarray | None = None, multipliers: int = 0, verbose: bool = False) -> PeriodicOrbit:
    """The limit cycle through (near) z0 with period near T0, by Newton–GMRES shooting.

    K = round(T0/dt0) steps of Δt = T/K. ``multipliers`` > 0 also computes that many Floquet
    multipliers (:func:`floquet`).
    """
    t0 = time.perf_counter()
    rm = ReducedMap(params, n, dt0)
    K = max(1, int(round(T0 / dt0)))
    s = rm.scale
    zr = np.asarray(z0 if z_ref is None else z_ref, float)
    fr = (rm.advance(zr, 1, T0 / K) - zr) / s
    fr /= np.linalg.norm(fr)
    Ts = T0

    def H(y):
        z = y[:-1] * s
        T = y[-1] * Ts
        zK = rm.advance(z, K, T / K)
        return np.concatenate([(zK - z) / s, [np.dot((z - zr) / s, fr)]])

    y0 = np.concatenate([np.asarray(z0, float) / s, [1.0]])
    y, info = newton_gmres(H, y0, tol=tol, verbose=verbose)
    z, T = y[:-1] * s, y[-1] * Ts
    meas = _orbit_measures(rm, z, K, T / K)
    orb = PeriodicOrbit(params, n, dt0, K, z, T, residual=info["residual"], evaluations=info["evaluations"],
                        **meas)
    if multipliers:
        orb.multipliers = floquet(orb, multipliers)
    orb.wall_s = time.perf_counter() - t0
    return orb


def floquet(orb: PeriodicOrbit, k: int = 6, fd_eps: float = 1e-7) -> np.ndarray:
    """The k largest Floquet multipliers of a periodic orbit (ARPACK on FD products of the
    linearised K-step map, in scaled coordinates)."""
    rm = ReducedMap(orb.params, orb.n, orb.dt0)
    s = rm.scale
    z, K, dt = orb.z, orb.K, orb.dt
    base = rm.advance(z, K, dt) / s

    def mv(v):
        nv = np.linalg.norm(v)
        if nv == 0:
            return np.zeros_like(v)
        e = fd_eps / nv
        return (rm.advance(z + e * v * s, K, dt) / s - base) / e

    A = spla.LinearOperator((z.size, z.size), matvec=mv, dtype=float)
    vals = spla.eigs(A, k=k, which="LM", tol=1e-8, maxiter=400, return_eigenvectors=False,
                     ncv=min(z.size - 1, max(2 * k + 1, 20)))
    return vals[np.argsort(-np.abs(vals))]


def periodic_branch(start: PeriodicOrbit, mu_stop: float, *, dmu: float = 20.0, max_steps: int = 30,
                    ds_max: float | None = None, period_max: float = 2000.0, tol: float = 1e-8,
                    multipliers: int = 4, callback=None, verbose: bool = False,
                    previous: PeriodicOrbit | None = None, grow: float = 1.0) -> list[PeriodicOrbit]:
    """Continue a periodic orbit in μ̄ towards ``mu_stop``.

    First step: natural parameter (μ̄ + dmu), or a secant from ``previous`` (to resume). Then
    pseudo-arclength in the scaled unknowns
    (z/scale, T/T_start, log μ̄/log-step) with a secant predictor, so that folds of cycles and the
    approach to a global bifurcation (T → ∞ at fixed μ̄) are followed. K is re-chosen (K = round(T/Δt₀))
    at each point; after a step that converged in ≤ 2 Newton iterations the next secant step is
    ``grow`` times longer (``ds_max`` caps it). Stops past ``mu_stop``, when T exceeds ``period_max``,
    or after ``max_steps``.
    """
    p_scale = abs(math.log((start.params.mu + dmu) / start.params.mu))
    T_scale = start.period
    direction = 1.0 if mu_stop > start.params.mu else -1.0
    if previous is not None:  # resume: secant from (previous, start)
        orbits = [previous, start]
    else:  # first step: natural parameter (halved up to four times if Newton fails)
        orbits = [start]
        step = abs(dmu)
        for attempt in range(5):
            mu1 = start.params.mu + direction * step
            try:
                nxt = shoot(start.params.replace(mu=mu1), start.n, start.z, start.period, start.dt0, tol=tol,
                            multipliers=multipliers, verbose=verbose)
                break
            except RuntimeError:
                if attempt == 4:
                    raise
                step *= 0.5
        orbits.append(nxt)
        if callback:
            callback(nxt)
    last_iterations = 3
    for _ in range(max_steps - 1):
        a, b = orbits[-2], orbits[-1]
        rm = ReducedMap(b.params, b.n, b.dt0)
        s = rm.scale

        def vec(o, s=s):
            return np.concatenate([o.z / s, [o.period / T_scale, math.log(o.params.mu) / p_scale]])

        ya, yb = vec(a), vec(b)
        d = yb - ya
        if last_iterations <= 2:  # easy last step: lengthen the next one
            d *= grow
        ds = np.linalg.norm(d)
        if ds_max is not None and ds > ds_max:
            d *= ds_max / ds
            ds = ds_max
        tau = d / np.linalg.norm(d)
        y_pred = yb + d
        K = max(1, int(round(y_pred[-2] * T_scale / b.dt0)))
        zr = b.z
        fr = (rm.advance(zr, 1, b.dt) - zr) / s
        fr /= np.linalg.norm(fr)
        base_params = b.params

        def H(y, K=K, zr=zr, fr=fr, y_pred=y_pred, tau=tau, base_params=base_params, s=s, b=b):
            if not np.all(np.isfinite(y)) or abs(y[-1] * p_scale) > 50:
                return np.full(y.size, np.nan)
            z = y[:-2] * s
            T = y[-2] * T_scale
            mu = math.exp(y[-1] * p_scale)
            rmu = ReducedMap(base_params.replace(mu=mu), b.n, b.dt0)
            zK = rmu.advance(z, K, T / K)
            return np.concatenate([(zK - z) / s, [np.dot((z - zr) / s, fr), np.dot(y - y_pred, tau)]])

        t0 = time.perf_counter()
        try:
            y, info = newton_gmres(H, y_pred, tol=tol, verbose=verbose)
        except RuntimeError:
            # retry with half the step
            y_pred = yb + 0.5 * d
            y, info = newton_gmres(lambda yy, yp=y_pred: H(yy, y_pred=yp), y_pred, tol=tol, verbose=verbose)
        last_iterations = info["iterations"]
        z, T, mu = y[:-2] * s, y[-2] * T_scale, math.exp(y[-1] * p_scale)
        p = base_params.replace(mu=mu)
        rmu = ReducedMap(p, b.n, b.dt0)
        meas = _orbit_measures(rmu, z, K, T / K)
        orb = PeriodicOrbit(p, b.n, b.dt0, K, z, T, residual=info["residual"],
                            evaluations=info["evaluations"], **meas)
        if multipliers:
            orb.multipliers = floquet(orb, multipliers)
        orb.wall_s = time.perf_counter() - t0
        orbits.append(orb)
        if callback:
            callback(orb)
        if (mu - mu_stop) * direction > 0 or T > period_max:
            break
    return orbits


def discrete_spinning_branch(start: DiscreteSpinning, mu_min: float, mu_max: float, *, ds: float = 0.05,
                             ds_max: float = 0.1, max_steps: int = 80, direction: int = -1):
    """Pseudo-arclength continuation (p = log μ̄) of the simulator's spinning fixed point, through its
    fold; ``info["sigma"]`` holds the rightmost rates log λ/Δt of the one-step Jacobian."""
    from .continuation import continue_branch

    n, dt = start.n, start.dt
    cache: dict[float, ReducedMap] = {}

    def rmap(p):
        mu = math.exp(p)
        key = round(mu, 12)
        if key not in cache:
            if len(cache) > 16:
                cache.clear()
            cache[key] = ReducedMap(start.params.replace(mu=mu), n, dt)
        return cache[key]

    def G(z, p):
        return rmap(p).advance(z, 1, dt) - z

    def Gx(z, p):
        rm = rmap(p)
        return _dense_jac(lambda x: rm.advance(x, 1, dt) - x, z, rm.scale)

    def Gp(z, p, h=1e-6):
        return (G(z, p + h) - G(z, p - h)) / (2 * h)

    def monitor(z, p):
        rm = rmap(p)
        lam = np.linalg.eigvals(_dense_jac(lambda x: rm.advance(x, 1, dt), z, rm.scale))
        sig = np.log(lam[np.abs(lam) > 1e-12].astype(complex)) / dt
        sig = sig[np.argsort(-sig.real)]
        return {"mu": math.exp(p), "omega": float(z[2 * n + 2]), "sigma": sig[:6]}

    scale = ReducedMap(start.params, n, dt).scale
    return continue_branch(G, Gx, Gp, start.z, math.log(start.params.mu), p_min=math.log(mu_min),
                           p_max=math.log(mu_max), ds=ds, ds_max=ds_max, max_steps=max_steps,
                           direction=direction, scale=np.maximum(np.abs(start.z), scale), monitor=monitor,
                           event=lambda info: float(info["sigma"][0].real), newton_tol=1e-10)
