r"""Exact linear stability of the stationary state with hydrodynamic interactions (issue 14).

With ``Params(hydrodynamics="rpy")`` the simulator is the paper's Appendix A scheme with the
Rotne–Prager–Yamakawa grand mobility (:class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper`);
there is no separate semi-discrete DAE of that model (:mod:`.dae` is the local model). The exact
linear stability is therefore that of the stepper's own step map z^{k+1} = Φ_Δt(z^k) about the
straight, aligned stationary state (:func:`.stepmap.stationary_state`, a fixed point of Φ_Δt with
every interaction term on: the filament is force-free there, so the blob forces, the base force and
the torque vanish):

* the Jacobian A_Δt = ∂Φ_Δt/∂z by fourth-order central differences (:func:`.stepmap.step_jacobian`).
  The mobility 𝓜 is evaluated at r^k, but it multiplies forces that vanish at the stationary
  state, so its own variation drops out of A_Δt: the linearisation is that of the fully implicit
  step with 𝓜 frozen at the straight configuration;
* its eigenvalues λ; the three neutral ones (translations along e_y, e_z and the rigid rotation of
  the aligned state, symmetries of Φ_Δt since the RPY tensor depends on relative positions only) are
  removed by eigenvector (alignment with the exact null vectors, as :mod:`.linear` does), modes with
  Re λ ≤ 0 or |log λ| ≥ 1 (|σ|Δt ≳ 1: the stiff bending modes, λ ≈ 0, and the two-step mode of the
  extrapolation θ̌ = 2θ^k − θ^{k−1} of eq. num_torque_free_dis) are not slow physical modes;
* eigenvalues that move when the difference step changes (round-off of the dense solve amplified
  by 1/step; :func:`step_spectrum`) are not physical either;
* σ_BE = (1 − 1/λ)/Δt of the remaining ones (for the local model this is the DAE's σ with an
  O(Δt²) error, :mod:`.stepmap` and ``tests/test_stability_linear.py``), and log λ/Δt (what a fitted
  run measures at that Δt).

Richardson extrapolation in Δt (:func:`sigma_extrapolated`, second order) gives the continuous-time
σ of the semi-discrete interacting model; :func:`critical_mu1` the μ̄ where its real part crosses 0,
both at Δt and extrapolated, and the simulator's own threshold at that Δt (|λ| = 1). With
``filament="local", coupling=False`` the stepper is the paper's scheme and everything here reduces to
the local model's exact stability (a test).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..numerics.state import State
from ..params import Numerics, ParameterError, Params
from . import stepmap

__all__ = ["interacting_stepper", "StepSpectrum", "step_spectrum", "leading_sigma", "sigma_extrapolated",
           "critical_mu1", "critical_mu1_exact", "DEFAULT_N", "DEFAULT_DT"]

#: Grid of the interacting exact stability when none is given (its Jacobian costs 2N + 8 steps at
#: O(N²)–O(N³) each: N = 101 takes seconds, N = 201 about a minute)
DEFAULT_N = 101
#: The paper's Δt; Richardson uses Δt and Δt/2
DEFAULT_DT = 5e-3
#: An eigenvalue λ of the step's Jacobian counts as physical only if a second Jacobian at 2.5× the
#: difference step reproduces it to this (:func:`step_spectrum`): the leading pair moves by 5e-8 at
#: N = 201, spurious eigenvalues by ≥ 4e-3 at N = 101
ROBUST_TOL = 1e-6


def interacting_stepper(params: Params, n: int, dt: float, *, filament: str | None = None,
                        coupling: bool | None = None):
    """The planar paper-scheme stepper with interactions (``filament``, ``coupling`` as in
    :class:`~elastoquincke.numerics.hydro_stepper.HydroPaperStepper`: by default what
    ``params.hydrodynamics`` says), NumPy implementation."""
    from ..numerics.hydro_stepper import HydroPaperStepper

    if params.motion != "planar" or not params.filament:
        raise ParameterError("the exact stability with interactions needs motion='planar' and filament=True, "
                             f"got motion={params.motion!r}, filament={params.filament!r}")
    num = Numerics(n=n, dt=dt, t_end=max(dt, 1.0), scheme="paper")
    return HydroPaperStepper(params, num, filament=filament, coupling=coupling)


def _neutral_vectors(params: Params, n: int, theta: float) -> np.ndarray:
    """(2N+8, 3): translations along e_y, e_z and the rigid rotation of the aligned state (derivative
    of :func:`.stepmap.stationary_state` in θ̂, central difference) in the layout of
    :func:`.stepmap.state_to_vector`."""
    size = 2 * n + 8
    out = np.zeros((size, 3))
    for k in range(2):
        out[k : 2 * n : 2, k] = 1.0
        out[2 * n + k, k] = 1.0
    d = 1e-6
    zp = stepmap.state_to_vector(stepmap.stationary_state(params, n, theta + d))
    zm = stepmap.state_to_vector(stepmap.stationary_state(params, n, theta - d))
    out[:, 2] = (zp - zm) / (2 * d)
    return out


@dataclass
class StepSpectrum:
    """Spectrum of the linearised step of the interacting stepper about the stationary state.

    ``lam``: every eigenvalue; ``slow``: the slow physical ones (neutral, stiff and two-step modes
    removed, module docstring), sorted by decreasing Re σ_BE; ``sigma``: the leading σ_BE (σ_i ≥ 0),
    ``sigma_log``: log λ/Δt of the same mode, ``lam_leading`` its λ; ``neutral``: the three removed
    λ and ``neutral_alignment`` the smallest cosine of their eigenvectors with the exact null space;
    ``max_abs``: max |λ| over all non-neutral modes (> 1: the step itself amplifies something);
    ``wall_s``: seconds spent.
    """

    params: Params
    n: int
    dt: float
    filament: str
    coupling: bool
    lam: np.ndarray
    slow: np.ndarray
    lam_leading: complex
    sigma: complex
    sigma_log: complex
    neutral: np.ndarray
    neutral_alignment: float
    max_abs: float
    wall_s: float

    @property
    def sigma_r(self) -> float:
        return float(self.sigma.real)

    @property
    def sigma_i(self) -> float:
        return float(abs(self.sigma.imag))

    def to_dict(self) -> dict:
        p = self.params
        return {"E": p.E, "mu": p.mu, "alpha": p.alpha, "n": self.n, "dt": self.dt,
                "hydrodynamics": p.hydrodynamics, "filament": self.filament, "coupling": self.coupling,
                "sigma_r": self.sigma_r, "sigma_i": self.sigma_i,
                "period": 2 * math.pi / self.sigma_i if self.sigma_i > 0 else math.inf,
                "sigma_log_r": float(self.sigma_log.real), "abs_lambda": float(abs(self.lam_leading)),
                "max_abs_lambda": self.max_abs, "neutral_alignment": self.neutral_alignment,
                "wall_s": self.wall_s}


def step_spectrum(params: Params, n: int = DEFAULT_N, dt: float = DEFAULT_DT, *,
                  filament: str | None = None, coupling: bool | None = None,
                  theta: float = 0.0) -> StepSpectrum:
    """The linearised step of :func:`interacting_stepper` about the stationary state at θ̂ = ``theta``
    and its slow physical spectrum (module docstring)."""
    t0 = time.perf_counter()
    stepper = interacting_stepper(params, n, dt, filament=filament, coupling=coupling)
    st: State = stepmap.stationary_state(params, n, theta)
    h1 = min(1e-6, 4e-4 / n**2)  # the relative step of :func:`.stepmap.step_jacobian`
    J = stepmap.step_jacobian(params, n, dt, st, rel_step=h1, stepper=stepper)
    lam, V = np.linalg.eig(J)
    Q, _ = np.linalg.qr(_neutral_vectors(params, n, theta))
    cos = np.linalg.norm(Q.T @ (V / np.linalg.norm(V, axis=0)), axis=0)
    idx = np.argsort(-cos)[:3]
    keep = np.setdiff1d(np.arange(lam.size), idx)
    rest = lam[keep]
    # the dense solve's round-off (~2e-11 in r per step) divided by the difference step makes a few
    # spurious eigenvalues, some of them real and > 1 at N ≳ 100; they move with the step, physical
    # ones do not (the leading pair agrees to ~1e-12 between steps 1e-8 and 1e-7 at N = 101): keep
    # the eigenvalues that a second Jacobian at 2.5× the step reproduces to ROBUST_TOL
    lam2 = np.linalg.eigvals(stepmap.step_jacobian(params, n, dt, st, rel_step=2.5 * h1, stepper=stepper))
    robust = np.min(np.abs(rest[:, None] - lam2[None, :]), axis=1) < ROBUST_TOL
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.log(rest.astype(complex))
        slow = rest[(rest.real > 0) & (np.abs(logs) < 1.0) & robust]
        be = (1.0 - 1.0 / slow) / dt
    if slow.size == 0:
        raise RuntimeError(f"no slow physical mode in the step map (n={n}, dt={dt:g})")
    order = np.lexsort((-be.imag, -np.round(be.real, 12)))
    slow = slow[order]
    lead = complex(slow[0])
    if lead.imag < 0:
        lead = lead.conjugate()
    return StepSpectrum(params, n, dt, stepper.filament_model, stepper.coupling, lam, slow, lead,
                        complex((1 - 1 / lead) / dt), complex(np.log(lead) / dt), lam[idx],
                        float(cos[idx].min()), float(np.max(np.abs(rest))), time.perf_counter() - t0)


def leading_sigma(params: Params, n: int = DEFAULT_N, dt: float = DEFAULT_DT, **kw) -> complex:
    """Leading σ_BE of :func:`step_spectrum` (σ_i ≥ 0)."""
    return step_spectrum(params, n, dt, **kw).sigma


def sigma_extrapolated(params: Params, n: int = DEFAULT_N, dt: float = DEFAULT_DT, **kw) -> dict:
    """σ_BE at Δt and Δt/2 and their Richardson extrapolation (4σ(Δt/2) − σ(Δt))/3 (second order,
    measured in ``docs/hydrodynamics.md``), the continuous-time σ of the interacting model."""
    s1 = leading_sigma(params, n, dt, **kw)
    s2 = leading_sigma(params, n, dt / 2, **kw)
    return {"sigma_dt": s1, "sigma_dt2": s2, "sigma": (4 * s2 - s1) / 3}


def _root(fn, mu0: float, rtol: float, info: dict) -> float:
    """Brent's method on fn(μ̄) = 0 (increasing through 0), bracketed from μ̄0 by factors of 1.1
    (at most 30 moves); nan without a bracket. Counts the evaluations in ``info``."""
    from scipy.optimize import brentq

    cache: dict[float, float] = {}

    def f(mu: float) -> float:
        if mu not in cache:
            cache[mu] = fn(mu)
        return cache[mu]

    a, b = mu0 / 1.05, mu0 * 1.05
    found = False
    for _ in range(30):
        if f(a) < 0.0 <= f(b):
            found = True
            break
        a, b = (a / 1.1, a) if f(a) >= 0.0 else (b, b * 1.1)
    root = float(brentq(f, a, b, rtol=rtol)) if found else math.nan
    info["evaluations"] = info.get("evaluations", 0) + len(cache)
    return root


def critical_mu1(E: float, alpha: float, n: int = DEFAULT_N, dt: float = DEFAULT_DT, *,
                 filament: str | None = None, coupling: bool | None = None, extrapolate: bool = True,
                 seed: float | None = None, rtol: float = 1e-5, simulator_onset: bool = True,
                 info: dict | None = None, **kw) -> float:
    """μ̄_cri1(Ē, α) with interactions: the zero of Re σ_BE of the leading slow mode of the step map.

    At Δt and (``extrapolate``) at Δt/2, combined by Richardson, (4μ̄(Δt/2) − μ̄(Δt))/3 — the
    continuous-time onset of the semi-discrete interacting model (the return value). ``seed``: where
    the bracket search starts (default: the local model's exact μ̄_cri1 at N = 41,
    :func:`.linear.critical_mu1`, times 0.85, close to the interacting value at Ē = 1.5, α = 0.3).
    ``kw`` go to :class:`Params` (eps, R, S, hydrodynamics; default hydrodynamics="rpy"). ``info``
    receives ``mu_dt``, ``mu_dt2``, ``mu_sim_dt`` (``simulator_onset``: where |λ| = 1 at Δt, the
    simulator's own onset, what growth fits at that Δt find), ``sigma_i`` at the crossing, ``seed``,
    ``evaluations`` and ``wall_s``. nan when no crossing is bracketed.
    """
    t0 = time.perf_counter()
    kw.setdefault("hydrodynamics", "rpy")
    base = Params(E=E, mu=1.0, alpha=alpha, **kw)
    out = {} if info is None else info
    if seed is None:
        from . import linear

        local = {k: v for k, v in kw.items() if k != "hydrodynamics"}
        seed = linear.critical_mu1(E, alpha, 41, **local)
        if not math.isfinite(seed):
            out.update(seed=seed, wall_s=time.perf_counter() - t0, reason="no local onset to seed from")
            return math.nan
        rpy = base.hydrodynamics == "rpy"
        on = (filament or ("rpy" if rpy else "local")) == "rpy" or (rpy if coupling is None else coupling)
        seed = 0.85 * seed if on else seed
    out["seed"] = float(seed)

    spectra: dict[tuple[float, float], StepSpectrum] = {}

    def spec(mu, step):
        if (mu, step) not in spectra:
            spectra[(mu, step)] = step_spectrum(base.replace(mu=mu), n, step, filament=filament,
                                                coupling=coupling)
        return spectra[(mu, step)]

    mu1 = _root(lambda m: spec(m, dt).sigma_r, seed, rtol, out)
    out["mu_dt"] = mu1
    if not math.isfinite(mu1):
        out["wall_s"] = time.perf_counter() - t0
        return math.nan
    s = spec(mu1, dt)
    out["sigma_i"] = s.sigma_i
    if simulator_onset:
        out["mu_sim_dt"] = _root(lambda m: math.log(abs(spec(m, dt).lam_leading)), mu1, rtol, out)
    result = mu1
    if extrapolate:
        mu2 = _root(lambda m: spec(m, dt / 2).sigma_r, mu1, rtol, out)
        out["mu_dt2"] = mu2
        result = (4 * mu2 - mu1) / 3
    out.update(n=n, dt=dt, mu_cri1=result, spectra=len(spectra), wall_s=time.perf_counter() - t0)
    return float(result)


def critical_mu1_exact(E: float, alpha: float, *, eps: float = 0.01, R: float | None = None,
                       S: float | None = None, n: int = DEFAULT_N, dt: float = DEFAULT_DT) -> float:
    """:func:`critical_mu1` with interactions, with the signature of the models of the
    ``critical --model`` command (:data:`elastoquincke.cli.theory.CRITICAL_MODELS`)."""
    kw = {"eps": eps}
    if R is not None:
        kw["R"] = R
    if S is not None:
        kw["S"] = S
    return critical_mu1(E, alpha, n, dt, **kw)
