"""Run control of the two-rod minimal model (Zhu & Stone, JFM, §5): simulations, the secondary
critical number μ̆_cri2 by bisection, and the data of Fig. 16.

:func:`simulate_minimal` integrates eqs. non_model_vel + non_P_model (plus dx_p/dt = U) with SciPy's
``solve_ivp`` and returns a :class:`elastoquincke.result.Result` whose dataset has the layout of the
full model (docs/conventions.md) with ``model="minimal"``.

Integrator. The default is **DOP853 with rtol = atol = 1e-10**, chosen by measurement (table in
docs/minimal.md, "Integrator"): on the limit cycle at (Ē, α, μ̆) = (1.5, 0.3, 3000), t ∈ [0, 4000],
against a DOP853 reference at rtol = 1e-13, DOP853 at 1e-10 needs 61k right-hand-side evaluations for a
phase error of 9e-9 and period/amplitude errors ≤ 2e-10; LSODA at 1e-10 needs 40k but its phase error is
60× larger (5e-7); RK45 needs 116k for 6e-8; BDF (the family of the paper's MATLAB ode15s) 86k for 1e-6;
Radau 409k for 1.4e-8. The problem is not stiff for μ̆ ≳ 50 (rates between |σ_r| ≪ 1 and κ ≈ 0.70), so
the implicit methods pay for Jacobians and LU solves without a step-size gain. Two exceptions, both
measured: for small μ̆ the spring makes it stiff (σ ≈ −40 at μ̆ = 10: LSODA 30× cheaper) and once a
run has settled on a fixed point of the reduced system (stationary or steadily spinning) LSODA, which
switches to BDF, is 4–5× cheaper at the same tolerance — :func:`diagram_point` uses LSODA; pass
``method="LSODA"`` for μ̆ ≲ 50.

Initial state (§5.1). θ(0) = ``theta0`` (default 0), θ₁(0) = 0, and the dipole of §5.1 (the
instantaneous polarisation P^∞, same as eq. bp_perturb) plus the full model's kick ε_P|P^∞| added to
each component (:func:`elastoquincke.physics.minimal.initial_dipole`), default ε_P = 1e-3 as in the
full model (paper: 1e-4 to 1e-3). Without the kick θ = θ₁ = 0, P_Q = 0 is an exact (unstable above
μ̆_cri1) equilibrium and nothing would happen. ``initial`` overrides this with an explicit state, a
previous run (continuation in μ̆) or ``"spinning"`` (the stable steadily spinning state of
:func:`elastoquincke.theory.minimal_lsa.spinning_state`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp

from ._version import __version__
from .params import ParameterError, Params
from .physics import minimal as phys
from .result import Result

__all__ = [
    "DEFAULT_METHOD",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "METHODS",
    "simulate_minimal",
    "summarize_minimal",
    "cycle_metrics",
    "classify_minimal",
    "regime_at",
    "find_mu_cri2",
    "Cri2Result",
    "diagram_point",
    "recommended_t_end",
    "fit_linear_mode",
    "simulated_growth_rate",
    "compute_diagram",
    "diagram_dataset",
    "plot_diagram",
    "plot_dispersion",
    "plot_figure16",
]

DEFAULT_METHOD = "DOP853"
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10
METHODS = ("DOP853", "RK45", "RK23", "LSODA", "Radau", "BDF")

_LONG_NAMES = {
    "t": "dimensionless time t/tau_s",
    "omega": "particle rotation rate Omega = d theta/dt",
    "theta": "particle orientation angle theta from e_z",
    "omega1": "minimal model: rotation rate of rod 2 relative to rod 1, d theta1/dt",
    "theta1": "minimal model: angle of rod 2 relative to rod 1",
    "y_p": "particle centre, y component",
    "z_p": "particle centre, z component",
    "U_y": "particle velocity, y component",
    "U_z": "particle velocity, z component",
    "P_Q": "retarding dipole, Q component (rotating frame)",
    "P_3": "retarding dipole, e_3 component (rotating frame)",
    "torque_electric": "electric torque P x E on the particle (x component)",
    "torque_hydro": "hydrodynamic torque -eta*Omega on the particle (x component)",
    "torque_elastic": "torque of rod 1 on the particle (= hydrodynamic torque on both rods about P)",
    "spring_moment": "minimal model: spring moment K*theta1 on rod 2 (units of K)",
}


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------
def _real(name: str, value: Any, meaning: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{name} ({meaning}) must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{name} ({meaning}) must be finite, got {value}")
    return value


def _positive(name: str, value: Any, meaning: str) -> float:
    value = _real(name, value, meaning)
    if value <= 0:
        raise ParameterError(f"{name} ({meaning}) must be > 0, got {value:g}")
    return value


def _initial_state(params: Params, initial, theta0: float, eps_P: float) -> tuple[np.ndarray, str]:
    if initial is None or (isinstance(initial, str) and initial == "paper"):
        pq, p3 = phys.initial_dipole(params, theta0, eps_P)
        return np.array([theta0, 0.0, pq, p3, 0.0, 0.0]), "paper"
    if isinstance(initial, str):
        if initial != "spinning":
            raise ParameterError(
                f"initial must be 'paper', 'spinning', a mapping or a Dataset; got {initial!r}"
            )
        from .theory.minimal_lsa import spinning_fold, spinning_state

        st = spinning_state(params)
        if st is None:
            fold = spinning_fold(params.E, params.alpha)
            where = f"; it exists for mu >= {fold.mu:.6g}" if fold is not None else ""
            raise ParameterError(f"initial='spinning': no stable spinning state at mu={params.mu:g}{where}")
        b = st.body_state(theta0)
        return np.array([b["theta"], b["theta1"], b["P_Q"], b["P_3"], 0.0, 0.0]), "spinning"
    if isinstance(initial, xr.Dataset):
        last = initial.isel(t=-1)
        eta_old = float(initial.attrs.get("eta", params.eta))
        scale = params.eta / eta_old if eta_old else 1.0
        y = [
            float(last["theta"]),
            float(last["theta1"]),
            scale * float(last["P_Q"]),
            scale * float(last["P_3"]),
            0.0,
            0.0,
        ]
        return np.array(y), f"continued (mu={initial.attrs.get('mu', float('nan')):g}, P scaled by eta)"
    if isinstance(initial, Mapping):
        missing = [k for k in ("theta", "theta1", "P_Q", "P_3") if k not in initial]
        if missing:
            raise ParameterError(f"initial state is missing {', '.join(missing)}")
        y = [_real(k, initial[k], "initial state") for k in ("theta", "theta1", "P_Q", "P_3")]
        y += [_real(k, initial.get(k, 0.0), "initial state") for k in ("y_p", "z_p")]
        return np.array(y), "given"
    if isinstance(initial, (Sequence, np.ndarray)):
        arr = np.asarray(initial, dtype=float).ravel()
        if arr.size not in (4, 6) or not np.all(np.isfinite(arr)):
            raise ParameterError(
                "initial state must have 4 or 6 finite values (theta, theta1, P_Q, P_3[, y_p, z_p])"
            )
        return np.concatenate([arr, np.zeros(6 - arr.size)]), "given"
    raise ParameterError(
        f"initial must be 'paper', 'spinning', a mapping or a Dataset; got {type(initial).__name__}"
    )


# --------------------------------------------------------------------------------------------------
# simulation
# --------------------------------------------------------------------------------------------------
def simulate_minimal(
    params: Params,
    *,
    t_end: float,
    theta0: float = 0.0,
    eps_P: float = 1e-3,
    save_every: float = 0.05,
    initial: Any = None,
    method: str = DEFAULT_METHOD,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_step: float | None = None,
    dense: bool = False,
) -> Result:
    """Integrate the minimal model (eqs. non_model_vel and non_P_model) from t = 0 to ``t_end``.

    Parameters
    ----------
    params
        :class:`~elastoquincke.params.Params`; ``mu`` is μ̆ (η̄ = α³μ̆), ``eps`` sets c.
    t_end
        Final time (> 0).
    theta0, eps_P
        Initial orientation and the relative dipole kick ε_P of the paper's initial state (§5.1).
    save_every
        Spacing of the uniform output grid (solve_ivp dense output); 0 < save_every ≤ t_end.
    initial
        ``None``/``"paper"`` (default), ``"spinning"``, a mapping with ``theta, theta1, P_Q, P_3``
        (optionally ``y_p, z_p``), a sequence of 4 or 6 values in that order, or a previous minimal
        Dataset (its last sample; the dipole is rescaled by η̄_new/η̄_old, since P ∝ η̄).
    method, rtol, atol, max_step
        Passed to :func:`scipy.integrate.solve_ivp` (see the module docstring for the defaults).
    dense
        Keep the :class:`~scipy.integrate.OdeSolution` in ``result.state["solution"]``.

    Returns
    -------
    Result
        ``dataset`` with variables omega, theta, omega1, theta1, y_p, z_p, U_y, U_z, P_Q, P_3,
        torque_electric, torque_hydro, torque_elastic, spring_moment on dimension ``t``;
        ``state`` = the final state as a dict (plus ``solution`` when ``dense``).
    """
    if not isinstance(params, Params):
        raise ParameterError(f"params must be an elastoquincke.params.Params, got {type(params).__name__}")
    t_end = _positive("t_end", t_end, "final time")
    theta0 = _real("theta0", theta0, "initial orientation angle")
    eps_P = _real("eps_P", eps_P, "initial dipole perturbation")
    save_every = _positive("save_every", save_every, "output interval")
    if save_every > t_end:
        raise ParameterError(f"save_every (output interval) must be <= t_end ({t_end:g}), got {save_every:g}")
    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    rtol = _positive("rtol", rtol, "relative tolerance")
    if rtol >= 1:
        raise ParameterError(f"rtol (relative tolerance) must be < 1, got {rtol:g}")
    atol = _positive("atol", atol, "absolute tolerance")
    if max_step is not None:
        max_step = _positive("max_step", max_step, "largest time step")
    n_out = int(math.floor(t_end / save_every + 1e-9)) + 1
    if n_out > 20_000_000:
        raise ParameterError(
            f"save_every={save_every:g} gives {n_out} samples up to t_end={t_end:g}; use a larger one"
        )
    y0, start = _initial_state(params, initial, theta0, eps_P)

    # clip: save_every * k can exceed t_end by round-off (e.g. 801.3 with 0.05), which solve_ivp rejects
    t_grid = np.minimum(save_every * np.arange(n_out), t_end)
    kwargs = dict(method=method, rtol=rtol, atol=atol, args=(params,), dense_output=dense)
    if max_step is not None:
        kwargs["max_step"] = max_step
    if method in ("Radau", "BDF", "LSODA"):
        kwargs["jac"] = phys.rhs_jacobian
    if not dense:
        kwargs["t_eval"] = t_grid
    t0 = time.perf_counter()
    status, message = "completed", f"reached t_end = {t_end:g}"
    try:
        sol = solve_ivp(phys.rhs, (0.0, t_end), y0, **kwargs)
    except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
        sol = None
        status, message = "blown_up", f"right-hand side failed ({exc}); try a smaller rtol or another method"
    wall = time.perf_counter() - t0
    if sol is not None and sol.status != 0:
        status, message = "blown_up", f"solve_ivp stopped at t = {sol.t[-1]:g}: {sol.message}"
    if sol is None:
        t_out, Y = t_grid[:1], y0[:, None]
    elif dense:
        t_out = t_grid[t_grid <= sol.t[-1] + 1e-12]
        Y = sol.sol(t_out)
    else:
        t_out, Y = sol.t, sol.y
    if not np.all(np.isfinite(Y)):
        good = np.all(np.isfinite(Y), axis=0)
        last = int(np.argmin(good)) if not good.all() else Y.shape[1]
        t_out, Y = t_out[:last], Y[:, :last]
        status, message = "blown_up", "non-finite state; try a smaller rtol or another method"

    ds = _dataset(params, t_out, Y)
    ds.attrs.update(
        {
            **{k: (int(v) if isinstance(v, bool) else v) for k, v in params.to_dict().items()},
            **params.derived(),
        }
    )
    ds.attrs.update(
        t_end=t_end,
        save_every=save_every,
        theta0=theta0,
        eps_P=eps_P,
        initial=start,
        method=method,
        rtol=rtol,
        atol=atol,
        max_step=(max_step if max_step is not None else math.inf),
        nfev=int(sol.nfev) if sol is not None else 0,
        model="minimal",
        elastoquincke_version=__version__,
        status=status,
        message=message,
        title="elastoquincke run: two-rod minimal model (paper section 5)",
        references=(
            "L. Zhu and H. A. Stone, Harnessing elasticity to generate self-oscillation via an "
            "electrohydrodynamic instability, J. Fluid Mech."
        ),
    )
    state = {k: float(v) for k, v in zip(phys.STATE_NAMES, Y[:, -1])}
    state["t"] = float(t_out[-1])
    if dense and sol is not None:
        state["solution"] = sol.sol
    return Result(dataset=ds, status=status, message=message, state=state, wall_time=wall)


def _dataset(params: Params, t: np.ndarray, Y: np.ndarray) -> xr.Dataset:
    theta, theta1, P_Q, P_3, y_p, z_p = Y
    if t.size:
        V = phys.velocities_batch(theta, theta1, P_Q, P_3, params)
    else:
        V = np.zeros((0, 4))
    tq = phys.torques(theta, V[:, 0], P_Q, P_3, params)
    data = {
        "omega": V[:, 0],
        "theta": theta,
        "omega1": V[:, 1],
        "theta1": theta1,
        "y_p": y_p,
        "z_p": z_p,
        "U_y": V[:, 2],
        "U_z": V[:, 3],
        "P_Q": P_Q,
        "P_3": P_3,
        **tq,
        "spring_moment": theta1,
    }
    meta = lambda k: {"units": "1", "long_name": _LONG_NAMES[k]}  # noqa: E731
    return xr.Dataset(
        {k: ("t", np.asarray(v, dtype=float), meta(k)) for k, v in data.items()},
        coords={"t": ("t", np.asarray(t, dtype=float), meta("t"))},
    )


# --------------------------------------------------------------------------------------------------
# analysis of a run
# --------------------------------------------------------------------------------------------------
def _window(ds: xr.Dataset, frac: float) -> xr.Dataset:
    t = ds["t"].values
    return ds.sel(t=slice(t[-1] - frac * (t[-1] - t[0]), None))


def _upward_crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times where x crosses zero upwards, by cubic interpolation through 4 samples."""
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    i = i[(i >= 1) & (i + 2 < x.size)]
    out = []
    for j in i:
        tt, xx = t[j - 1 : j + 3], x[j - 1 : j + 3]
        coef = np.polyfit(tt - tt[1], xx, 3)
        roots = np.roots(coef)
        h = tt[2] - tt[1]
        r = [z.real for z in roots if abs(z.imag) < 1e-12 and -1e-12 <= z.real <= h + 1e-12]
        out.append(tt[1] + (r[0] if r else h * (-xx[1] / (xx[2] - xx[1]))))
    return np.array(out)


def _peak_values(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Parabola-refined values of the local maxima of x (uniform samples)."""
    if x.size < 3:
        return np.zeros(0)
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    d0, d2 = x[i - 1] - x[i], x[i + 1] - x[i]
    den = d0 + d2
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = np.where(den != 0, (d0 - d2) ** 2 / (8.0 * den), 0.0)
    return x[i] - corr


def cycle_metrics(ds: xr.Dataset, *, frac: float = 0.25, variable: str = "theta1") -> dict[str, float]:
    """Period and amplitudes of a (converged) oscillation over the final ``frac`` of the run.

    Period: mean spacing of the upward zero crossings of ``variable − mean`` (θ₁ by default: it
    oscillates about 0 on the symmetric limit cycle), located by cubic interpolation; amplitudes:
    half the difference of the mean parabola-refined maxima and minima of Ω, Ω₁, θ, θ₁ between the
    first and last crossing (whole periods), and their means over those periods. Intended for precise
    comparisons (integrators, the Hopf fit, the period scaling); for classification use
    :func:`summarize_minimal`.
    """
    w = _window(ds, frac)
    t = w["t"].values
    x = w[variable].values
    tc = _upward_crossings(t, x - x.mean())
    out = {
        "period": float(np.mean(np.diff(tc))) if tc.size >= 2 else math.nan,
        "period_spread": float(np.ptp(np.diff(tc))) if tc.size >= 3 else math.nan,
        "n_periods": int(max(tc.size - 1, 0)),
    }
    sel = (t >= tc[0]) & (t <= tc[-1]) if tc.size >= 2 else np.ones(t.size, bool)
    for name in ("omega", "omega1", "theta", "theta1"):
        v = w[name].values[sel]
        hi, lo = _peak_values(t[sel], v), -_peak_values(t[sel], -v)
        out[f"{name}_amplitude"] = 0.5 * float(np.mean(hi) - np.mean(lo)) if hi.size and lo.size else 0.0
        out[f"{name}_mean"] = float(v.mean()) if v.size else math.nan
    return out


def classify_minimal(ds: xr.Dataset, *, frac: float = 0.1) -> tuple[str, str]:
    """A small regime test of its own (used only when :mod:`elastoquincke.analysis` has no summarize).

    spinning: Ω tends to a nonzero constant and Ω₁ → 0; stationary: |Ω| and |Ω₁| below 1e-8 or
    decaying; oscillating: a saturated oscillation; otherwise undecided with a reason.
    """
    if ds.attrs.get("status", "completed") != "completed":
        return "undecided", f"run {ds.attrs.get('status')}: {ds.attrs.get('message', '')}"
    w = _window(ds, frac)
    om, om1 = w["omega"].values, w["omega1"].values
    if om.size < 20:
        return "undecided", "too few samples"
    mean = float(np.mean(om))
    var = float(np.ptp(om))
    scale = max(abs(mean), 1e-300)
    if abs(mean) > 1e-6 and var < 1e-3 * scale and np.max(np.abs(om1)) < 1e-3 * scale:
        return "spinning", "Omega constant, Omega1 -> 0"
    half = om.size // 2
    a1, a2 = np.max(np.abs(om[:half])), np.max(np.abs(om[half:]))
    if a2 < 1e-8:
        return "stationary", "Omega below 1e-8"
    if a2 < a1 * (1 - 1e-3):
        return (
            ("stationary", "Omega decaying")
            if a2 < 1e-2 * np.max(np.abs(ds["omega"].values))
            else ("undecided", "still decaying: run longer")
        )
    if a2 > a1 * (1 + 1e-3):
        return "undecided", "still growing: run longer"
    return "oscillating", "saturated oscillation of Omega and Omega1"


def summarize_minimal(ds: xr.Dataset) -> dict[str, Any]:
    """Summary of a minimal run: :func:`elastoquincke.analysis.summarize` when available (regime,
    omega_amplitude, omega_mean, period, growth_rate, swim_speed, omega1_amplitude, …), else the small
    fallback of :func:`classify_minimal` + :func:`cycle_metrics`. Always adds ``omega_magnitude``
    (max |Ω| over the last 10 %, the Ω^mag of Fig. 16a, which is |Ω| when spinning) and
    ``omega1_magnitude``."""
    out: dict[str, Any] | None = None
    try:
        from .analysis import summarize  # type: ignore[attr-defined]
    except ImportError:
        summarize = None
    if summarize is not None:
        try:
            out = dict(summarize(ds))
        except Exception as exc:  # noqa: BLE001 - a bug elsewhere must not hide our result
            out = None
            fallback_note = f"analysis.summarize failed: {exc}"
    if out is None:
        regime, reason = classify_minimal(ds)
        cm = cycle_metrics(ds, frac=0.1) if regime == "oscillating" else {}
        w = _window(ds, 0.1)
        out = {
            "regime": regime,
            "reason": reason,
            "omega_amplitude": cm.get("omega_amplitude", 0.5 * float(np.ptp(w["omega"].values))),
            "omega_mean": float(w["omega"].mean()),
            "period": cm.get("period", math.nan),
            "growth_rate": math.nan,
            "swim_speed": math.nan,
        }
        if summarize is not None:
            out["note"] = fallback_note
    w = _window(ds, 0.1)
    out.setdefault("omega1_amplitude", 0.5 * float(np.ptp(w["omega1"].values)))
    out["omega_magnitude"] = float(np.max(np.abs(w["omega"].values)))
    out["omega1_magnitude"] = float(np.max(np.abs(w["omega1"].values)))
    return out


# --------------------------------------------------------------------------------------------------
# regimes, μ̆_cri2, Fig. 16a
# --------------------------------------------------------------------------------------------------
def recommended_t_end(params: Params, base: float = 4000.0, cap: float = 40000.0) -> float:
    """A run length that lets the oscillation saturate: max(base, 30/|σ_r|), at most ``cap``."""
    from .theory.minimal_lsa import leading_growth_rate

    sr = abs(leading_growth_rate(params).real)
    return float(min(cap, max(base, 30.0 / sr if sr > 0 else cap)))


def regime_at(params: Params, *, t_end: float = 6000.0, initial: Any = None, **kw) -> str:
    """Regime reached from ``initial`` (default: the paper's initial state), by :func:`classify_minimal`
    on the final 10 % (spinning vs oscillating is unambiguous there: Ω₁ → 0 or not)."""
    res = simulate_minimal(params, t_end=t_end, initial=initial, save_every=kw.pop("save_every", 0.1), **kw)
    return classify_minimal(res.dataset)[0]


@dataclass(frozen=True)
class Cri2Result:
    """μ̆_cri2 bracket ``(lo, hi)``: ``lo`` ends in ``below`` and ``hi`` in ``above``."""

    lo: float
    hi: float
    below: str
    above: str
    initial: str
    t_end: float
    evaluations: int

    @property
    def mu_cri2(self) -> float:
        return 0.5 * (self.lo + self.hi)

    def to_dict(self) -> dict[str, Any]:
        return {
            "mu_cri2": self.mu_cri2,
            "mu_cri2_bracket": [self.lo, self.hi],
            "below": self.below,
            "above": self.above,
            "initial": self.initial,
            "t_end": self.t_end,
            "evaluations": self.evaluations,
        }


def find_mu_cri2(
    E: float,
    alpha: float,
    *,
    lo: float = 3500.0,
    hi: float = 5000.0,
    tol: float = 1.0,
    t_end: float = 6000.0,
    initial: str = "paper",
    progress=None,
    sim_kwargs: Mapping[str, Any] | None = None,
    **kw,
) -> Cri2Result:
    """Bisection for μ̆_cri2, where the wiggling limit cycle gives way to steady spinning.

    ``lo`` must end oscillating and ``hi`` spinning (checked). With ``initial="paper"`` this is the
    paper's μ̆_cri2 (≈ 4300; we find 4394.02); with ``initial="spinning"`` each run starts on the
    stable spinning state of its μ̆ (below the fold, where there is none, on the fold's state with the
    dipole rescaled by η̄) and the bisection instead finds where steady spinning stops persisting —
    the lower end of the hysteresis loop, by simulation, to compare with the fold μ̆_sn of
    :func:`elastoquincke.theory.minimal_lsa.spinning_fold` (docs/minimal.md).
    ``sim_kwargs`` go to :func:`simulate_minimal` (e.g. ``eps_P``, ``rtol``); ``**kw`` to Params.
    """
    sk = dict(sim_kwargs or {})
    for name, v in (("lo", lo), ("hi", hi), ("tol", tol), ("t_end", t_end)):
        _positive(name, v, "bisection setting")
    if hi <= lo:
        raise ParameterError(f"hi ({hi:g}) must be > lo ({lo:g})")
    mk = lambda m: Params(E=E, mu=m, alpha=alpha, **kw)  # noqa: E731
    if initial == "spinning":
        from .theory.minimal_lsa import spinning_fold, spinning_state

        fold = spinning_fold(E, alpha, **kw)
        if fold is None:
            raise ParameterError("no spinning state exists for these parameters")
        fold_eta = Params(E=E, mu=fold.mu, alpha=alpha, **kw).eta

        def run(m):
            p = mk(m)
            st = spinning_state(p)
            if st is not None:
                init: Any = "spinning"
            else:  # below the fold: start from the fold's spinning state, dipole rescaled by η̄
                b = fold.body_state(0.0)
                sc = p.eta / fold_eta
                init = {"theta": 0.0, "theta1": b["theta1"], "P_Q": sc * b["P_Q"], "P_3": sc * b["P_3"]}
            return regime_at(p, t_end=t_end, initial=init, **sk)
    else:
        run = lambda m: regime_at(mk(m), t_end=t_end, initial=initial, **sk)  # noqa: E731
    r_lo, r_hi = run(lo), run(hi)
    n = 2
    good_lo = ("oscillating",)
    if r_lo not in good_lo or r_hi != "spinning":
        raise ParameterError(
            f"bracket [{lo:g}, {hi:g}] does not straddle mu_cri2: got {r_lo!r} at lo and {r_hi!r} at hi"
        )
    below = r_lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        r = run(mid)
        n += 1
        if progress is not None:
            progress(mid, r)
        if r == "spinning":
            hi = mid
        elif r in good_lo:
            lo, below = mid, r
        else:
            raise ParameterError(f"at mu={mid:g} the run ended {r!r}; increase t_end (now {t_end:g})")
    return Cri2Result(lo, hi, below, "spinning", initial, t_end, n)


def diagram_point(
    E: float,
    alpha: float,
    mu: float,
    *,
    t_end: float | None = None,
    initial: Any = None,
    method: str = "LSODA",
    **kw,
) -> dict[str, Any]:
    """One point of Fig. 16a: regime and the magnitudes Ω^mag, Ω₁^mag (max |·| over the last 10 %).

    Default LSODA at rtol = atol = 1e-10: on stationary and spinning points it needs 4–5× fewer
    evaluations than DOP853 (it switches to BDF once the state settles), and the cycle amplitude is
    still right to 4e-9 and the spinning Ω to 2e-10 (docs/minimal.md), ample for a diagram;
    :func:`compute_diagram` picks per point (``_diagram_method``)."""
    p = Params(E=E, mu=mu, alpha=alpha, **kw)
    te = recommended_t_end(p) if t_end is None else t_end
    cpu0 = time.process_time()
    res = simulate_minimal(p, t_end=te, save_every=0.1, initial=initial, method=method)
    out_method = method
    w = _window(res.dataset, 0.1)
    regime, reason = classify_minimal(res.dataset)
    return {
        "mu": mu,
        "regime": regime,
        "reason": reason,
        "t_end": te,
        "omega_magnitude": float(np.max(np.abs(w["omega"].values))),
        "omega1_magnitude": float(np.max(np.abs(w["omega1"].values))),
        "omega_mean": float(w["omega"].mean()),
        "method": out_method,
        "wall_time": res.wall_time,
        "cpu_time": time.process_time() - cpu0,
    }


# --------------------------------------------------------------------------------------------------
# growth-rate fit of the linear phase (Fig. 16b, numerical symbols)
# --------------------------------------------------------------------------------------------------
def fit_linear_mode(
    ds: xr.Dataset, *, t_start: float, t_stop: float | None = None, variable: str = "omega"
) -> dict[str, float]:
    """σ_r and σ_i from the parabola-refined maxima of ``variable`` in [t_start, t_stop].

    In the linear phase Ω(t) = Re(A e^{σt}) exactly (the neutral and the dipole modes do not enter Ω),
    so successive maxima are spaced by 2π/σ_i and their ratio is e^{σ_r 2π/σ_i}: σ_r is the slope of
    log(max) against the maximum's time (least squares) and σ_i = 2π/(mean spacing).
    """
    t = ds["t"].values
    x = ds[variable].values
    sel = (t >= t_start) & (t <= (t[-1] if t_stop is None else t_stop))
    t, x = t[sel], x[sel]
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]) & (x[1:-1] > 0))[0] + 1
    if i.size < 3:
        return {"sigma_r": math.nan, "sigma_i": math.nan, "n_peaks": int(i.size)}
    h = t[1] - t[0]
    d0, d2 = x[i - 1] - x[i], x[i + 1] - x[i]
    den = d0 + d2
    u = 0.5 * (d0 - d2) / den
    tp = t[i] + u * h
    vp = x[i] - (d0 - d2) ** 2 / (8.0 * den)
    slope = np.polyfit(tp, np.log(vp), 1)[0]
    return {
        "sigma_r": float(slope),
        "sigma_i": float(2 * math.pi / np.mean(np.diff(tp))),
        "n_peaks": int(i.size),
        "t_first": float(tp[0]),
        "t_last": float(tp[-1]),
    }


def simulated_growth_rate(
    params: Params, *, eps_P: float = 1e-6, periods: float = 25.0, t_relax: float | None = None
) -> dict[str, float]:
    """Simulate from a tiny kick and fit σ over ``periods`` oscillation periods after the dipole
    transient (t_relax, default 30/κ)."""
    from .theory.minimal_lsa import leading_growth_rate

    s = leading_growth_rate(params)
    T = 2 * math.pi / s.imag if s.imag > 0 else 50.0
    t0 = 30.0 / params.kappa if t_relax is None else t_relax
    res = simulate_minimal(params, t_end=t0 + periods * T, eps_P=eps_P, save_every=min(0.05, T / 200))
    fit = fit_linear_mode(res.dataset, t_start=t0)
    fit.update(mu=params.mu, lsa_sigma_r=s.real, lsa_sigma_i=s.imag)
    return fit


# --------------------------------------------------------------------------------------------------
# Fig. 16: diagram (panel a) and dispersion (panel b)
# --------------------------------------------------------------------------------------------------
def _diagram_method(p: Params) -> str:
    """Integrator for one diagram point, by measured CPU time (docs/minimal.md, §4): LSODA where the
    run settles on a fixed point of the reduced system — fast decay to the stationary state
    (σ_r < −0.01) or a spinning state exists (μ̆ > μ̆_sn; 4× cheaper there) — else DOP853, which is
    1.6× cheaper on the slowly growing small oscillations just above μ̆_cri1."""
    from .theory.minimal_lsa import leading_growth_rate, spinning_state

    if leading_growth_rate(p).real < -0.01 or spinning_state(p) is not None:
        return "LSODA"
    return "DOP853"


def _diagram_worker(args):
    E, alpha, mu, fast, kw = args
    p = Params(E=E, mu=mu, alpha=alpha, **kw)
    te = recommended_t_end(p, base=3000.0 if fast else 5000.0, cap=12000.0 if fast else 40000.0)
    return diagram_point(E, alpha, mu, t_end=te, method=_diagram_method(p), **kw)


def compute_diagram(
    E: float, alpha: float, mus, *, fast: bool = False, workers: int = 2, progress: bool = True, **kw
) -> tuple[list[dict[str, Any]], float]:
    """Run :func:`diagram_point` for every μ̆ (in parallel processes, tqdm progress on stderr)."""
    import sys
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    mus = [float(m) for m in mus]
    jobs = [(E, alpha, m, fast, kw) for m in mus]
    t0 = time.perf_counter()
    bar = tqdm(total=len(jobs), desc="minimal diagram", file=sys.stderr, disable=not progress)
    if workers == 1:
        out = []
        for j in jobs:
            out.append(_diagram_worker(j))
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            futs = [ex.submit(_diagram_worker, j) for j in jobs]
            for f in futs:
                f.add_done_callback(lambda _f: bar.update())
            out = [f.result() for f in futs]
    bar.close()
    return out, time.perf_counter() - t0


def diagram_dataset(E: float, alpha: float, points: list[dict[str, Any]], **kw) -> xr.Dataset:
    """The points of Fig. 16a as a Dataset on dimension ``mu``."""
    mu = np.array([p["mu"] for p in points])
    meta = lambda ln: {"units": "1", "long_name": ln}  # noqa: E731
    ds = xr.Dataset(
        {
            "omega_magnitude": ("mu", [p["omega_magnitude"] for p in points], meta("max |Omega|, last 10 %")),
            "omega1_magnitude": (
                "mu",
                [p["omega1_magnitude"] for p in points],
                meta("max |Omega1|, last 10 %"),
            ),
            "omega_mean": ("mu", [p["omega_mean"] for p in points], meta("mean Omega, last 10 %")),
            "t_end": ("mu", [p["t_end"] for p in points], meta("run length")),
            "regime": ("mu", np.array([p["regime"] for p in points], dtype=str)),
        },
        coords={"mu": ("mu", mu, meta("EEV number of the minimal model"))},
        attrs={
            "E": E,
            "alpha": alpha,
            "model": "minimal",
            "elastoquincke_version": __version__,
            **{k: v for k, v in kw.items()},
        },
    )
    return ds


def plot_diagram(
    E: float, alpha: float, points: list[dict[str, Any]], path, *, ax=None, mu_cri2: float | None = None, **kw
):
    """Fig. 16a: Ω^mag (diamonds, particle) and Ω₁^mag (circles, rod #2) versus μ̆, coloured by regime;
    regimes shaded (wiggling blue, spinning red) with the boundaries μ̆_cri1 (LSA) and μ̆_cri2 (given,
    or half-way between the last wiggling and the first spinning point); the spinning branch of the
    theory (stable solid, saddle dashed) shows where spinning coexists with wiggling."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from .theory.minimal_lsa import critical_mu1, spinning_branch

    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
    mu = np.array([p["mu"] for p in points], dtype=float)
    order = np.argsort(mu)
    mu = mu[order]
    reg = [points[i]["regime"] for i in order]
    om = np.array([points[i]["omega_magnitude"] for i in order])
    om1 = np.array([points[i]["omega1_magnitude"] for i in order])
    lo, hi = float(mu.min()), float(mu.max())
    colors = {"stationary": "0.35", "oscillating": "tab:blue", "spinning": "tab:red", "undecided": "0.75"}
    c1 = critical_mu1(E, alpha, **kw)
    if mu_cri2 is None:
        osc = [m for m, r in zip(mu, reg) if r == "oscillating"]
        spin = [m for m, r in zip(mu, reg) if r == "spinning" and (not osc or m > max(osc))]
        mu_cri2 = 0.5 * (max(osc) + min(spin)) if osc and spin else math.nan
    left = c1 if math.isfinite(c1) else lo
    right = mu_cri2 if math.isfinite(mu_cri2) else hi
    if any(r == "oscillating" for r in reg):
        ax.axvspan(max(lo, left), min(hi, right), color="tab:blue", alpha=0.12, lw=0)
    if any(r == "spinning" for r in reg) and math.isfinite(mu_cri2):
        ax.axvspan(mu_cri2, hi, color="tab:red", alpha=0.12, lw=0)
    ax.scatter(mu, om, marker="D", s=16, c=[colors[r] for r in reg], zorder=3)
    ax.scatter(mu, om1, marker="o", s=18, facecolors="none", edgecolors=[colors[r] for r in reg], zorder=3)
    th1 = -np.linspace(1.50, 2.4, 600)
    br = spinning_branch(E, alpha, th1, **kw)
    for stable, ls in ((True, "-"), (False, "--")):
        pts = sorted((s.mu, s.Omega) for s in br if s.stable == stable and lo <= s.mu <= hi)
        if pts:
            x, y = np.array(pts).T
            ax.plot(x, y, ls, color="k", lw=0.8)
    ymax = max(float(np.nanmax(om1)), float(np.nanmax(om)), 1e-3) * 1.08
    ax.set_ylim(-0.03 * ymax, ymax)
    for c, name in ((c1, "cri1"), (mu_cri2, "cri2")):
        if math.isfinite(c) and lo <= c <= hi:
            ax.axvline(c, color="k", lw=0.6, ls=":")
            ax.text(c, ymax * 0.97, rf" $\breve\mu_{{{name}}}$={c:.0f}", fontsize=8, va="top")
    handles = [
        Line2D([], [], marker="D", ls="", color="0.3", label=r"$\bar\Omega^{mag}$ (particle)"),
        Line2D([], [], marker="o", ls="", mfc="none", color="0.3", label=r"$\bar\Omega_1^{mag}$ (rod #2)"),
        Line2D([], [], color="k", lw=0.8, label="spinning, theory (stable)"),
        Line2D([], [], color="k", lw=0.8, ls="--", label="spinning, theory (saddle)"),
        Patch(color="tab:blue", alpha=0.25, label="wiggling"),
        Patch(color="tab:red", alpha=0.25, label="steady spinning"),
    ]
    ax.legend(
        handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, frameon=False
    )
    ax.set_xlabel(r"$\breve\mu$")
    ax.set_ylabel(r"$\bar\Omega^{mag}$, $\bar\Omega_1^{mag}$")
    ax.set_title(f"minimal model, $\\bar E$={E:g}, $\\alpha$={alpha:g}", fontsize=9)
    if own:
        fig.tight_layout()
        fig.savefig(path, dpi=150)
        plt.close(fig)
    return ax


def plot_figure16(
    E: float,
    alpha: float,
    points: list[dict[str, Any]],
    path,
    *,
    mus_lsa=None,
    n_sim: int = 9,
    mu_cri2: float | None = None,
    **kw,
) -> None:
    """Both panels of Fig. 16: (a) :func:`plot_diagram`, (b) :func:`plot_dispersion`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12.0, 4.8))
    plot_diagram(E, alpha, points, None, ax=a, mu_cri2=mu_cri2, **kw)
    mus_lsa = np.arange(100.0, 5000.0 + 1e-9, 50.0) if mus_lsa is None else mus_lsa
    plot_dispersion(E, alpha, mus_lsa, None, ax=b, n_sim=n_sim, **kw)
    a.set_title("(a) " + a.get_title(), fontsize=9)
    b.set_title("(b) " + b.get_title(), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_dispersion(E: float, alpha: float, mus, path, *, n_sim: int = 0, ax=None, **kw):
    """Fig. 16b: σ_r and σ_i of the corrected eq. sigma_linker versus μ̆ (lines) with μ̆_cri0, μ̆_cri1
    marked, and optionally ``n_sim`` values fitted from simulations near μ̆_cri1 (symbols)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .theory.minimal_lsa import critical_mu0, critical_mu1, growth_rates

    mus = np.asarray(sorted(mus), dtype=float)
    fine = np.linspace(mus.min(), mus.max(), max(400, mus.size))
    sig = np.array([growth_rates(Params(E=E, mu=m, alpha=alpha, **kw))[0] for m in fine])
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(fine, sig.real, "r-", lw=1.2, label=r"$\sigma_r$ (LSA)")
    ax.plot(fine, np.abs(sig.imag), "r--", lw=1.2, label=r"$\sigma_i$ (LSA)")
    ax.axhline(0, color="k", lw=0.5)
    c0, c1 = critical_mu0(E, alpha, **kw), critical_mu1(E, alpha, **kw)
    for c, name in ((c0, "cri0"), (c1, "cri1")):
        if math.isfinite(c) and fine[0] <= c <= fine[-1]:
            ax.plot([c], [0], "kx", ms=8)
            ax.annotate(
                rf"$\breve\mu_{{{name}}}$={c:.0f}",
                (c, 0),
                textcoords="offset points",
                xytext=(3, 6),
                fontsize=8,
            )
    if n_sim > 0 and math.isfinite(c1):
        sims = [
            simulated_growth_rate(Params(E=E, mu=m, alpha=alpha, **kw))
            for m in np.linspace(0.85 * c1, 1.15 * c1, n_sim)
        ]
        ax.plot(
            [s["mu"] for s in sims],
            [s["sigma_r"] for s in sims],
            "bs",
            mfc="none",
            ms=5,
            label=r"$\sigma_r$ (simulation)",
        )
        ax.plot(
            [s["mu"] for s in sims],
            [s["sigma_i"] for s in sims],
            "bo",
            mfc="none",
            ms=5,
            label=r"$\sigma_i$ (simulation)",
        )
    ax.set_xlabel(r"$\breve\mu$")
    ax.set_ylabel(r"$\sigma_r$, $\sigma_i$")
    ax.set_title(f"minimal model, $\\bar E$={E:g}, $\\alpha$={alpha:g}", fontsize=9)
    ax.legend(fontsize=7)
    if own:
        fig.tight_layout()
        fig.savefig(path, dpi=150)
        plt.close(fig)
    return ax
