r"""Exact linear stability of the stationary state of the discretised full model.

The linearisation of the DAE ``M q̇ = F(q)`` of :mod:`.dae` about the straight, aligned equilibrium
(θ̂ arbitrary, P̂ = −κη̄Ē(sin θ̂, cos θ̂), eq. base-dipole; T̂ = Û = Ω̂ = 0) is the pencil
``J v = σ M v`` with J = ∂F/∂q (exact complex-step Jacobian) and M diagonal and singular. Since the
DAE has index 1, the algebraic block J_aa is regular and the finite eigenvalues are those of the
Schur complement

    A = M_dd⁻¹ (J_dd − J_da J_aa⁻¹ J_ad)            (2N−3 differential unknowns),

which is what :func:`finite_spectrum` diagonalises (the infinite eigenvalues of the pencil never
appear). In the lab frame three eigenvalues are exactly zero: translations along e_y, e_z and the
rigid rotation θ̂ → θ̂ + δ with the lab dipole fixed (:meth:`LabDAE.neutral_vectors`); they are
identified by their eigenvectors (alignment with that null space), not by value, and excluded. The
remaining ones are the physical spectrum; σ = σ_r + iσ_i below is the one with the largest σ_r
(σ_i ≥ 0), the analogue of the complex rate of eq. linear_qr / eq. hsig without the paper's
leading-order filament model.

For speed, :func:`track` refines a known eigenpair with Newton's method on the bordered system
``[(J−σM)v = 0, wᴴv = 1]`` (sparse complex LU, quadratic convergence), and :func:`critical_mu1`
finds μ̄_cri1 (σ_r = 0) by Brent's method along the tracked eigenvalue. Tracking uses the
co-rotating formulation (:class:`CorotatingDAE`), whose spectrum is the physical one without the
three zero eigenvalues (equality with the lab frame is a test), so a leading eigenvalue near 0 can
never be confused with a neutral mode.

Relation to the simulator. One step of the Appendix A scheme is, linearised, z^{k+1} = A_Δt z^k
(:mod:`.stepmap`). For a DAE mode e^{σt} the backward-Euler part gives the amplification factor
λ = 1/(1 − σΔt); the lagged pieces (tension from r^k, r_s^k in the projection, U^k in the tension
flux, θ̌, eq. theta_small) add O(Δt²) to λ, so σ_Δt = (1 − 1/λ)/Δt and log λ/Δt both converge to σ
at first order in Δt, and 2σ_{Δt/2} − σ_Δt at second order (checked in tests/test_stability_linear.py).
A simulation's fitted growth rate and period measure log|λ|/Δt and 2πΔt/arg λ.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..params import ParameterError, Params
from .dae import CorotatingDAE, LabDAE, ParticleDAE

__all__ = [
    "finite_spectrum",
    "Spectrum",
    "stationary_spectrum",
    "leading_eigenvalue",
    "track",
    "exact_sigma",
    "critical_mu1",
    "critical_mu1_exact",
    "DEFAULT_N",
]

#: Grid used when none is given (the paper's N).
DEFAULT_N = 201


def finite_spectrum(J: sp.spmatrix, m: np.ndarray, vectors: bool = False):
    """Finite eigenvalues (and optionally full eigenvectors) of ``J v = σ diag(m) v``.

    Eliminates the algebraic unknowns (m = 0) with a sparse LU of J_aa and diagonalises the Schur
    complement with LAPACK. Returns ``vals`` or ``(vals, V)`` with V of shape (len(m), n_d).
    """
    J = sp.csc_matrix(J)
    d = np.flatnonzero(m != 0.0)
    a = np.flatnonzero(m == 0.0)
    Jaa = J[a][:, a].tocsc()
    Jad = J[a][:, d].toarray()
    Jda = J[d][:, a].tocsc()
    Jdd = J[d][:, d].toarray()
    lu = spla.splu(Jaa)
    X = lu.solve(Jad)
    A = (Jdd - Jda @ X) / m[d][:, None]
    if not vectors:
        return scipy.linalg.eigvals(A, overwrite_a=True, check_finite=False)
    vals, Vd = scipy.linalg.eig(A, overwrite_a=True, check_finite=False)
    V = np.zeros((m.size, d.size), dtype=complex)
    V[d] = Vd
    V[a] = -X @ Vd
    return vals, V


@dataclass
class Spectrum:
    """Physical spectrum of the stationary state.

    ``sigma``: leading eigenvalue (largest σ_r, σ_i ≥ 0); ``physical``: all non-neutral finite
    eigenvalues, sorted by decreasing real part; ``neutral``: the three excluded eigenvalues and
    ``neutral_alignment`` the smallest cosine between their eigenvectors and the exact null space
    (1 = exactly neutral modes); ``vector``: eigenvector of ``sigma`` (full unknown vector);
    ``wall_s``: seconds spent.
    """

    params: Params
    n: int
    sigma: complex
    physical: np.ndarray
    neutral: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    neutral_alignment: float = float("nan")
    vector: np.ndarray | None = None
    frame: str = "lab"
    wall_s: float = 0.0

    @property
    def sigma_r(self) -> float:
        return float(self.sigma.real)

    @property
    def sigma_i(self) -> float:
        return float(abs(self.sigma.imag))

    def _others(self, k: int) -> list[complex]:
        """The next k eigenvalues after σ (one of each conjugate pair, σ_i ≥ 0)."""
        out = []
        for z in self.physical:
            if abs(z - self.sigma) < 1e-12 * max(1.0, abs(z)) or z.imag < 0:
                continue
            out.append(complex(z))
            if len(out) == k:
                break
        return out

    def to_dict(self) -> dict:
        return {
            "E": self.params.E,
            "mu": self.params.mu,
            "alpha": self.params.alpha,
            "n": self.n,
            "frame": self.frame,
            "sigma_r": self.sigma_r,
            "sigma_i": self.sigma_i,
            "period": 2 * math.pi / self.sigma_i if self.sigma_i > 0 else math.inf,
            "neutral_max_abs": float(np.max(np.abs(self.neutral))) if self.neutral.size else None,
            "neutral_alignment": self.neutral_alignment,
            "next": [[float(z.real), float(z.imag)] for z in self._others(5)],
            "wall_s": self.wall_s,
        }


def _pick_leading(vals: np.ndarray) -> int:
    """Index of the eigenvalue with the largest real part, preferring σ_i ≥ 0 within a pair."""
    key = np.round(vals.real, 12)
    best = np.flatnonzero(key == key.max())
    return int(best[np.argmax(vals[best].imag)])


def stationary_spectrum(params: Params, n: int = DEFAULT_N, theta_hat: float = 0.0,
                        frame: str = "lab") -> Spectrum:
    """Full finite spectrum of the stationary state and its leading physical eigenvalue.

    ``frame="lab"`` linearises :class:`LabDAE` and removes the three neutral modes by eigenvector;
    ``frame="corotating"`` linearises :class:`CorotatingDAE` (no neutral modes: θ and x_p are not
    unknowns there). Both give the same physical spectrum. With ``Params(filament=False)`` the lone
    sphere (:class:`ParticleDAE`: one neutral mode, then σ = κ(Ē²−1) and −κ exactly, eq. linear_qr
    with Γ = 0).
    """
    t0 = time.perf_counter()
    if not params.filament:
        dae = ParticleDAE(params)
        q = dae.equilibrium(theta_hat)
    elif frame == "lab":
        dae = LabDAE(params, n)
        q = dae.equilibrium(theta_hat)
    elif frame == "corotating":
        dae = CorotatingDAE(params, n)
        q = dae.equilibrium()
    else:
        raise ParameterError(f"frame must be 'lab' or 'corotating', got {frame!r}")
    J = dae.jacobian(q)
    m = dae.mass_diagonal()
    vals, V = finite_spectrum(J, m, vectors=True)
    neutral = np.zeros(0, complex)
    align = float("nan")
    if frame == "lab" or not params.filament:
        N0 = dae.neutral_vectors(q)
        Q, _ = np.linalg.qr(N0)
        Vn = V / np.linalg.norm(V, axis=0)
        cosines = np.linalg.norm(Q.T @ Vn, axis=0)
        idx = np.argsort(-cosines)[: N0.shape[1]]
        align = float(cosines[idx].min())
        neutral = vals[idx]
        keep = np.setdiff1d(np.arange(vals.size), idx)
        vals, V = vals[keep], V[:, keep]
    order = np.lexsort((-vals.imag, -np.round(vals.real, 12)))
    vals, V = vals[order], V[:, order]
    i = _pick_leading(vals)
    sigma = complex(vals[i])
    vec = V[:, i]
    if sigma.imag < 0:
        sigma, vec = sigma.conjugate(), vec.conj()
    return Spectrum(params, n, sigma, vals, neutral, align, vec, frame, time.perf_counter() - t0)


# ---- eigenpair tracking ---------------------------------------------------------------------------------
def track(J: sp.spmatrix, m: np.ndarray, sigma: complex, v: np.ndarray | None = None, *,
          tol: float = 1e-8, maxit: int = 20) -> tuple[complex, np.ndarray]:
    """Refine an eigenpair of ``J v = σ diag(m) v`` near ``sigma`` by Newton's method.

    Without ``v`` a start vector comes from two steps of inverse iteration at the shift ``sigma``.
    Stops when the update of σ is below ``tol``·max(1, |σ|), or when it stagnates below 1e-6 (the
    round-off floor: the fourth-difference rows cancel to relative accuracy ~1e-16/h⁴; the spread of σ
    between start vectors is ~2e-10 at N = 201, ~3e-9 at N = 401 and ~5e-8 at N = 801, far below what
    μ̄_cri1 to 4–6 digits needs). Returns ``(σ, v)`` normalised with wᴴv = 1 (w = the starting vector).
    """
    J = sp.csc_matrix(J, dtype=complex)
    M = sp.diags(m.astype(complex)).tocsc()
    size = J.shape[0]
    if v is None:
        rng = np.random.default_rng(7)
        b = rng.standard_normal(size) + 1j * rng.standard_normal(size)
        lu = spla.splu((J - sigma * M).tocsc())
        v = lu.solve(M @ b)
        v = lu.solve(M @ v)
    v = np.asarray(v, dtype=complex)
    w = v / np.vdot(v, v)
    v = v / np.vdot(w, v)
    sig = complex(sigma)
    prev = math.inf
    for it in range(maxit):
        Mv = M @ v
        res = J @ v - sig * Mv
        K = sp.bmat([[J - sig * M, -Mv[:, None]], [w.conj()[None, :], None]], format="csc")
        rhs = np.concatenate([-res, [1.0 - np.vdot(w, v)]])
        dx = spla.splu(K).solve(rhs)
        v = v + dx[:size]
        sig = sig + dx[size]
        step = abs(dx[size])
        if step <= tol * max(1.0, abs(sig)):
            break
        if it >= 2 and step > 0.5 * prev and step <= 1e-6 * max(1.0, abs(sig)):
            break  # stagnation at the round-off floor (fine grids)
        prev = step
    else:
        raise RuntimeError(f"eigenvalue tracking did not converge near {sigma}")
    return sig, v


def _reduced_system(params: Params, n: int):
    """Jacobian and mass of the stationary state in the co-rotating frame: the same physical spectrum
    as the lab frame without its three zero eigenvalues, so that tracking a leading eigenvalue close
    to 0 can never slide onto a neutral mode."""
    dae = CorotatingDAE(params, n)
    q = dae.equilibrium()
    return dae.jacobian(q), dae.mass_diagonal()


def leading_eigenvalue(params: Params, n: int = DEFAULT_N, *, guess: complex | None = None,
                       vector: np.ndarray | None = None, coarse_n: int = 41,
                       frame: str = "corotating") -> tuple[complex, np.ndarray]:
    """Leading physical eigenvalue at grid ``n`` and its eigenvector, fast.

    Without a guess, the full spectrum at ``coarse_n`` points (cheap, dense) identifies the leading
    mode; Newton tracking then refines it at ``n`` (a coarse-grid eigenvalue is within a few per cent,
    see the N-convergence table of docs/stability.md). The returned σ has σ_i ≥ 0.

    ``frame="corotating"`` (default) tracks in the formulation without neutral modes; ``"lab"`` in the
    lab frame (the two differ only by the floating-point floor of the fourth differences, ~eps/h⁴
    relative: 4e-6 at N = 201, 5e-5 at N = 401, where the lab frame is the cleaner of the two).
    """
    if not params.filament:
        spec = stationary_spectrum(params, n)
        return spec.sigma, spec.vector
    if guess is None:
        spec = stationary_spectrum(params, min(n, coarse_n), frame="corotating")
        guess = spec.sigma
        if n == spec.n:
            return spec.sigma, spec.vector
    if frame == "lab":
        dae = LabDAE(params, n)
        q = dae.equilibrium()
        J, m = dae.jacobian(q), dae.mass_diagonal()
        vector = vector if vector is not None and vector.size == dae.size else None
    else:
        J, m = _reduced_system(params, n)
        vector = vector if vector is not None and vector.size == J.shape[0] else None
    try:
        sig, v = track(J, m, guess, vector)
    except RuntimeError:  # e.g. near a double (real/complex transition) eigenvalue: dense fallback
        spec = stationary_spectrum(params, n, frame="corotating")
        vals = spec.physical
        i = int(np.argmin(np.abs(vals - guess)))
        sig, v = complex(vals[i]), None
        if abs(sig - guess) > 0.05 * max(abs(guess), 1e-2):
            sig = spec.sigma
        return (sig.conjugate() if sig.imag < 0 else sig), v
    if sig.imag < 0:
        sig, v = sig.conjugate(), v.conj()
    return sig, v


def exact_sigma(E: float, alpha: float, mu: float, n: int = DEFAULT_N, **kw) -> complex:
    """Leading physical σ of the stationary state (exact discretised model). (Named ``growth_rate``
    before; "growth rate" of a run is its fit, :func:`elastoquincke.analysis.fit_growth_rate`.)"""
    return leading_eigenvalue(Params(E=E, mu=mu, alpha=alpha, **kw), n)[0]


def critical_mu1(E: float, alpha: float, n: int = DEFAULT_N, *, mu_range: tuple[float, float] = (20.0, 1e6),
                 rtol: float = 1e-7, coarse_n: int = 41, info: dict | None = None, **kw) -> float:
    """μ̄_cri1(Ē, α): where σ_r of the leading physical eigenvalue of the stationary state crosses 0.

    1. Scan μ̄ on a logarithmic grid (6 per decade) with the dense spectrum at ``coarse_n`` for the
       first sign change of the leading σ_r, refine it there with Brent's method;
    2. at ``n``, track that eigenvalue (Newton on the eigenpair) and solve σ_r(μ̄) = 0 by Brent's
       method within a ±5 % bracket around the coarse value (widened if needed).

    Returns nan when σ_r does not change sign in ``mu_range`` (e.g. Ē ≤ 1, or Ē above the rigid-rod
    threshold of Appendix C, where the state is unstable for all μ̄). ``info`` (a dict) receives the
    eigenvalue at the crossing, the coarse value and the wall time.
    """
    from scipy.optimize import brentq

    t0 = time.perf_counter()
    base = Params(E=E, mu=1.0, alpha=alpha, **kw)

    def coarse_sr(mu: float) -> float:
        return stationary_spectrum(base.replace(mu=mu), coarse_n, frame="corotating").sigma_r

    lo, hi = mu_range
    grid = np.geomspace(lo, hi, int(6 * math.log10(hi / lo)) + 1)
    prev = None
    bracket = None
    for mu in grid:
        val = coarse_sr(float(mu))
        if prev is not None and prev[1] < 0.0 <= val:
            bracket = (prev[0], float(mu))
            break
        prev = (float(mu), val)
    if bracket is None:
        if info is not None:
            info.update(wall_s=time.perf_counter() - t0, reason="sigma_r does not cross 0 in mu_range")
        return math.nan
    mu_c = brentq(coarse_sr, *bracket, rtol=1e-4)
    if n == coarse_n:
        mu_star = brentq(coarse_sr, *bracket, rtol=rtol)
        if info is not None:
            info.update(wall_s=time.perf_counter() - t0, mu_coarse=mu_c, n=n)
        return float(mu_star)
    state = {}
    spec = stationary_spectrum(base.replace(mu=mu_c), coarse_n, frame="corotating")
    v_size = CorotatingDAE(base, n).size

    def fine(mu: float) -> complex:
        # track from the nearest μ̄ already solved at this n (or from the coarse eigenvalue)
        if state:
            near = min(state, key=lambda x: abs(math.log(x / mu)))
            g, v = state[near]
        else:
            g, v = spec.sigma, None
        sig, vec = leading_eigenvalue(base.replace(mu=mu), n, guess=g, vector=v)
        state[mu] = (sig, vec if vec is not None and vec.size == v_size else None)
        return sig

    a, b = mu_c * 0.95, mu_c * 1.05
    fa, fb = fine(a).real, fine(b).real
    for _ in range(20):
        if fa < 0.0 <= fb:
            break
        if fa >= 0.0:
            b, fb = a, fa
            a = a / 1.1
            fa = fine(a).real
        else:
            a, fa = b, fb
            b = b * 1.1
            fb = fine(b).real
    else:
        raise RuntimeError(f"could not bracket sigma_r = 0 at n={n} near mu={mu_c:g}")
    mu_star = brentq(lambda x: fine(x).real, a, b, rtol=rtol)
    if info is not None:
        sig = state[min(state, key=lambda x: abs(x - mu_star))][0]
        info.update(wall_s=time.perf_counter() - t0, mu_coarse=mu_c, n=n, sigma_i=abs(sig.imag),
                    evaluations=len(state))
    return float(mu_star)


critical_mu = critical_mu1  # former name


def critical_mu1_exact(E: float, alpha: float, *, eps: float = 0.01, R: float | None = None,
                       S: float | None = None, n: int = DEFAULT_N) -> float:
    """μ̄_cri1 from the exact discretised stability, with the signature of the models of the
    ``critical --model`` command (:data:`elastoquincke.cli.theory.CRITICAL_MODELS`)."""
    kw = {"eps": eps}
    if R is not None:
        kw["R"] = R
    if S is not None:
        kw["S"] = S
    return critical_mu1(E, alpha, n, **kw)


critical_mu_exact = critical_mu1_exact  # former name
