"""Run control of the two-rod minimal model (Zhu & Stone, JFM, §5): :func:`simulate_minimal`.

:func:`simulate_minimal` integrates eqs. non_model_vel + non_P_model (plus dx_p/dt = U) with a SciPy
``solve_ivp`` method and returns an :class:`elastoquincke.result.Result` whose dataset has the layout
of the full model (docs/conventions.md) with ``model="minimal"``. The integrator's settings are a
:class:`~elastoquincke.minimal.numerics.MinimalNumerics` (defaults and their measurement there).

The time loop is the one of ``solve_ivp`` (the same ``OdeSolver`` steps, the same dense-output
evaluation on the output grid, so the same numbers bit for bit), written out so that a Ctrl-C (or a
SIGTERM that a caller turns into ``KeyboardInterrupt``, as the CLI does) between two steps ends the
run as ``status="interrupted"`` with every sample computed so far kept.

Initial state (§5.1). θ(0) = ``theta0`` (default 0), θ₁(0) = 0, and the dipole of §5.1 (the
instantaneous polarisation P^∞, same as eq. bp_perturb) plus the full model's kick ε_P|P^∞| added to
each component (:func:`elastoquincke.physics.minimal.initial_dipole`), default ε_P = 1e-3 as in the
full model (paper: 1e-4 to 1e-3). Without the kick θ = θ₁ = 0, P_Q = 0 is an exact (unstable above
μ̆_cri1) equilibrium and nothing would happen. ``initial`` overrides this with an explicit state, a
previous run (continuation in μ̆) or ``"spinning"`` (the stable steadily spinning state of
:func:`elastoquincke.theory.minimal_lsa.spinning_state`).

Stop when decided (``MinimalNumerics(stop="decided")``). The samples of Ω on the output grid are fed,
step by step, to :class:`elastoquincke.analysis.StopWhenDecided` built from the run's own attributes
(:meth:`~elastoquincke.analysis.StopWhenDecided.from_attrs`: Ω_QR and κ exactly as
:func:`~elastoquincke.minimal.summarize_minimal` reads them) — the very rule of the full model, which
calls :func:`elastoquincke.analysis.classify`; there are no thresholds of its own here. The run ends
after the integrator step at which that classification is first not ``"undecided"`` (the dataset
then holds exactly the samples it was classified on, so its summary has the same regime); the status
stays ``completed``, the message reads ``stopped_when_decided: <regime>: <reason> (at t = …)`` and the
attributes ``stopped_when_decided`` and ``t_stopped`` record it. Undecided by ``t_end``: the run is
the default run, sample for sample.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._version import __version__
from ..params import ParameterError, Params, _number
from ..physics import minimal as phys
from ..result import Result
from .numerics import MinimalNumerics
from .params import MinimalParams

__all__ = ["simulate_minimal"]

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


def _initial_state(params: Params, initial, theta0: float, eps_P: float) -> tuple[np.ndarray, str]:
    if initial is None or (isinstance(initial, str) and initial == "paper"):
        pq, p3 = phys.initial_dipole(params, theta0, eps_P)
        return np.array([theta0, 0.0, pq, p3, 0.0, 0.0]), "paper"
    if isinstance(initial, str):
        if initial != "spinning":
            raise ParameterError(
                f"initial must be 'paper', 'spinning', a mapping or a Dataset; got {initial!r}"
            )
        from ..theory.minimal_lsa import spinning_fold, spinning_state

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
        y = [_number(k, initial[k], "initial state") for k in ("theta", "theta1", "P_Q", "P_3")]
        y += [_number(k, initial.get(k, 0.0), "initial state") for k in ("y_p", "z_p")]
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


_LEGACY = ("t_end", "save_every", "theta0", "eps_P", "method", "rtol", "atol", "max_step", "stop")


def simulate_minimal(
    params: MinimalParams | Params,
    numerics: MinimalNumerics | None = None,
    *,
    initial: Any = None,
    dense: bool = False,
    **settings: Any,
) -> Result:
    """Integrate the minimal model (eqs. non_model_vel and non_P_model) from t = 0 to ``t_end``.

    Parameters
    ----------
    params
        :class:`~elastoquincke.minimal.MinimalParams` or :class:`~elastoquincke.params.Params`;
        ``mu`` is μ̆ (η̄ = α³μ̆), ``eps`` sets c.
    numerics
        :class:`~elastoquincke.minimal.MinimalNumerics` (t_end, save_every, theta0, eps_P, method,
        rtol, atol, max_step, stop); default ``MinimalNumerics()``.
    initial
        ``None``/``"paper"`` (default), ``"spinning"``, a mapping with ``theta, theta1, P_Q, P_3``
        (optionally ``y_p, z_p``), a sequence of 4 or 6 values in that order, or a previous minimal
        Dataset (its last sample; the dipole is rescaled by η̄_new/η̄_old, since P ∝ η̄).
    dense
        Keep the :class:`~scipy.integrate.OdeSolution` in ``result.state["solution"]``.
    **settings
        Fields of :class:`MinimalNumerics` given one by one (``t_end=4000, method="LSODA"``), the
        older call form; they replace the fields of ``numerics``.

    Returns
    -------
    Result
        ``status`` ``completed``, ``blown_up`` (the integrator failed or the state became non-finite;
        the samples before are kept) or ``interrupted`` (Ctrl-C / SIGTERM as ``KeyboardInterrupt``;
        the samples so far are kept). ``dataset`` with variables omega, theta, omega1, theta1, y_p,
        z_p, U_y, U_z, P_Q, P_3, torque_electric, torque_hydro, torque_elastic, spring_moment on
        dimension ``t``; ``state`` = the final state as a dict (plus ``solution`` when ``dense``).
    """
    if isinstance(params, MinimalParams):
        params = params.as_params()
    if not isinstance(params, Params):
        raise ParameterError(
            f"params must be an elastoquincke.minimal.MinimalParams or elastoquincke.params.Params, "
            f"got {type(params).__name__}"
        )
    unknown = sorted(set(settings) - set(_LEGACY))
    if unknown:
        raise ParameterError(f"unknown setting(s) {', '.join(unknown)}; allowed: {', '.join(_LEGACY)}")
    if numerics is None:
        numerics = MinimalNumerics(**settings)
    elif not isinstance(numerics, MinimalNumerics):
        raise ParameterError(
            f"numerics must be an elastoquincke.minimal.MinimalNumerics, got {type(numerics).__name__}"
        )
    elif settings:
        numerics = numerics.replace(**settings)
    nm = numerics
    y0, start = _initial_state(params, initial, nm.theta0, nm.eps_P)
    # clip: save_every * k can exceed t_end by round-off (e.g. 801.3 with 0.05)
    t_grid = np.minimum(nm.save_every * np.arange(nm.n_samples), nm.t_end)

    attrs: dict[str, Any] = {
        **{k: (int(v) if isinstance(v, bool) else v) for k, v in params.to_dict().items()},
        **params.derived(),
    }
    rule = None
    if nm.stop == "decided":
        from ..analysis.stopping import StopWhenDecided

        rule = StopWhenDecided.from_attrs(attrs)
    t0 = time.perf_counter()
    t_out, Y, nfev, status, message, solution = _integrate(params, y0, nm, t_grid, dense, rule)
    wall = time.perf_counter() - t0
    decided = rule is not None and rule.decision.decided and status == "completed"
    if not np.all(np.isfinite(Y)):
        good = np.all(np.isfinite(Y), axis=0)
        last = int(np.argmin(good))
        t_out, Y = t_out[:last], Y[:, :last]
        status, message = "blown_up", "non-finite state; try a smaller rtol or another method"

    ds = _dataset(params, t_out, Y)
    ds.attrs.update(attrs)
    ds.attrs.update(
        t_end=nm.t_end,
        save_every=nm.save_every,
        theta0=nm.theta0,
        eps_P=nm.eps_P,
        initial=start,
        method=nm.method,
        rtol=nm.rtol,
        atol=nm.atol,
        max_step=(nm.max_step if nm.max_step is not None else math.inf),
        stop=nm.stop,
        nfev=int(nfev),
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
    if decided:
        ds.attrs.update(stopped_when_decided=rule.decision.summary(), t_stopped=float(t_out[-1]))
    if t_out.size:
        state: dict[str, Any] = {k: float(v) for k, v in zip(phys.STATE_NAMES, Y[:, -1])}
        state["t"] = float(t_out[-1])
    else:
        state = {k: float(v) for k, v in zip(phys.STATE_NAMES, y0)}
        state["t"] = 0.0
    if solution is not None:
        state["solution"] = solution
    return Result(dataset=ds, status=status, message=message, state=state, wall_time=wall)


def _integrate(params: Params, y0: np.ndarray, nm: MinimalNumerics, t_grid: np.ndarray, dense: bool,
               rule: Any = None):
    """The loop of ``solve_ivp`` with ``t_eval=t_grid``: step, evaluate the step's dense output on
    the grid points it covers. With ``rule`` (a :class:`~elastoquincke.analysis.StopWhenDecided`)
    the new samples of Ω are fed to it after each step and the loop ends once it is decided.
    Returns ``(t, Y, nfev, status, message, OdeSolution | None)``."""
    from scipy import integrate

    cls = getattr(integrate, nm.method)  # one of METHODS, checked by MinimalNumerics

    def fun(t, y):
        return phys.rhs(t, y, params)

    options: dict[str, Any] = {"rtol": nm.rtol, "atol": nm.atol}
    if nm.max_step is not None:
        options["max_step"] = nm.max_step
    if nm.method in ("Radau", "BDF", "LSODA"):
        options["jac"] = lambda t, y: phys.rhs_jacobian(t, y, params)
    ts: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    ti: list[float] = [0.0]
    interpolants: list[Any] = []
    status, message = "completed", f"reached t_end = {nm.t_end:g}"
    solver = None
    i = 0
    try:
        solver = cls(fun, 0.0, y0, nm.t_end, vectorized=False, **options)
        while True:
            step_message = solver.step()
            if solver.status == "failed":
                status = "blown_up"
                message = f"solve_ivp stopped at t = {solver.t:g}: {step_message}"
                break
            sol = solver.dense_output() if dense else None
            if dense:
                interpolants.append(sol)
                ti.append(solver.t)
            j = int(np.searchsorted(t_grid, solver.t, side="right"))
            if j > i:
                if sol is None:
                    sol = solver.dense_output()
                ts.append(t_grid[i:j])
                ys.append(sol(t_grid[i:j]))
                i = j
                if rule is not None and j < t_grid.size:
                    y = ys[-1]
                    om = phys.velocities_batch(y[0], y[1], y[2], y[3], params)[:, 0]
                    for a, b in zip(ts[-1], om):
                        rule.add(float(a), float(b))
                    if rule.check().decided:
                        message = (f"stopped_when_decided: {rule.decision.summary()} (at t = "
                                   f"{float(ts[-1][-1]):g} of t_end = {nm.t_end:g})")
                        break
            if solver.status == "finished":
                break
    except KeyboardInterrupt as exc:
        reached = float(ts[-1][-1]) if ts else 0.0
        why = str(exc) or "Ctrl-C"
        status = "interrupted"
        message = (
            f"interrupted at t = {reached:g} ({why}); the samples up to there are kept — continue "
            "with simulate_minimal(params, ..., initial=<this dataset>)"
        )
    except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
        status = "blown_up"
        message = f"right-hand side failed ({exc}); try a smaller rtol or another method"
    if ts:
        t_out, Y = np.hstack(ts), np.hstack(ys)
    elif status == "completed" or solver is None:
        t_out, Y = t_grid[:1], y0[:, None]
    else:
        t_out, Y = t_grid[:1], y0[:, None]
    nfev = solver.nfev if solver is not None else 0
    solution = None
    if dense and interpolants:
        alt = nm.method in ("BDF", "LSODA")
        solution = integrate.OdeSolution(ti, interpolants, alt_segment=alt)
    return t_out, Y, nfev, status, message, solution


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
