"""Frozen, validated parameter objects.

Everything in the core is dimensionless, as in the paper (Zhu & Stone, JFM, §2): lengths are scaled by
the filament length L, time by the solvent charge-relaxation time tau_s, fields by the Quincke threshold
E_cri (eq. Ecri).

Two objects describe a run:

* :class:`Params` — the physical dimensionless groups (``E``, ``mu``, ``alpha``, ``eps``, ``R``, ``S``,
  ``beta_p``) and the groups derived from them (``kappa``, ``c``, ``eta``);
* :class:`Numerics` — how the equations are solved (grid points ``n``, time step ``dt``, ``t_end``,
  save intervals, initial perturbation ``eps_P``, initial angle ``theta0``, time scheme).

Both validate themselves when built and raise :class:`ParameterError` (a ``ValueError``) whose message
names the parameter, its value and the allowed range. Both can be read from a TOML file
(:func:`load_toml`) with sections ``[params]`` and ``[numerics]``; unknown keys are an error.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ParameterError
from .numerics.registry import check_compatible, scheme_info, scheme_names

__all__ = [
    "ParameterError",
    "Params",
    "Numerics",
    "load_toml",
    "MIN_GRID_POINTS",
    "SCHEMES",
    "STOP_RULES",
    "MOTIONS",
    "HYDRODYNAMICS",
    "check_compatible",
]

#: Smallest grid the finite-difference stencils of the filament allow: the one-sided fourth-derivative
#: stencils near each end use six points and the interior equations need at least two interior nodes.
MIN_GRID_POINTS = 9

#: Time schemes the simulator knows, from the scheme table of :mod:`elastoquincke.numerics.registry`
#: (``"bdf2"``: second order, tension implicit; ``"paper"``: Appendix A, backward Euler, lagged tension).
SCHEMES = scheme_names()
#: Values of Numerics.stop: run to t_end, stop as soon as the run's regime is decided, or (planar
#: models) as soon as it is decided or the growth rate of its linear phase is known.
STOP_RULES = ("t_end", "decided", "growth")
#: Values of Params.motion: the paper's planar restriction, or the unconstrained 3D model
#: (:mod:`elastoquincke.numerics.three_d`, ``docs/three_d.md``).
MOTIONS = ("planar", "3d")
#: Values of Params.hydrodynamics: the paper's local drag, or the Rotne–Prager–Yamakawa blob model with
#: the filament's nonlocal self-interaction and the sphere–filament coupling (``docs/hydrodynamics.md``).
HYDRODYNAMICS = ("local", "rpy")

#: eps must keep c = 1 + 2 log(eps) < 0, i.e. eps < exp(-1/2).
EPS_MAX = math.exp(-0.5)

#: Largest field strength E/E_cri accepted: the paper works at E of order 1 (Ē <= 3); beyond 1e4 the
#: Quincke rate kappa*sqrt(E**2 - 1) (eq. non_omega_QR) would need time steps below 1e-5 and the dipole
#: scale overflows long before E = 1e308.
E_MAX = 1e4




def _number(name: str, value: Any, meaning: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.isrealobj(value):
                value = float(value)
            else:
                raise TypeError
        except TypeError:
            raise ParameterError(
                f"{name} ({meaning}) must be a real number, got {value!r} ({type(value).__name__})"
            ) from None
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{name} ({meaning}) must be finite, got {value}")
    return value


def _check(name: str, value: float, meaning: str, *, gt=None, ge=None, lt=None, le=None) -> None:
    ok = True
    rng = []
    if gt is not None:
        ok &= value > gt
        rng.append(f"> {gt:g}")
    if ge is not None:
        ok &= value >= ge
        rng.append(f">= {ge:g}")
    if lt is not None:
        ok &= value < lt
        rng.append(f"< {lt:g}")
    if le is not None:
        ok &= value <= le
        rng.append(f"<= {le:g}")
    if not ok:
        raise ParameterError(f"{name} ({meaning}) must be {' and '.join(rng)}, got {value:g}")


def _clamps(value: Any, alpha: float, eps: float) -> tuple[tuple[float, float], ...]:
    """``Params.clamps`` as a tuple of (clamp_angle, clamp_tangent_angle) float pairs, validated: at
    least one pair, each finite with 0 <= clamp_angle <= pi and |clamp_tangent_angle - clamp_angle| < pi/2,
    and no two base points closer than a filament diameter 2 eps (on the sphere of radius alpha the
    base points of angles b_i, b_j are 2 alpha sin(|b_i - b_j|/2) apart)."""
    what = "clamps (one (clamp_angle, clamp_tangent_angle) pair in radians per filament)"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ParameterError(f"{what} must be a sequence of pairs, e.g. ((0, 0), (1.5708, 1.5708)), "
                             f"got {value!r}")
    if len(value) == 0:
        raise ParameterError(f"{what} must hold at least one filament, got {value!r}")
    out = []
    for k, pair in enumerate(value):
        if isinstance(pair, (str, bytes)) or not hasattr(pair, "__len__") or len(pair) != 2:
            raise ParameterError(f"clamps[{k}] must be a pair (clamp_angle, clamp_tangent_angle), "
                                 f"got {pair!r}")
        be = _number(f"clamps[{k}][0]", pair[0], "polar angle of the clamp point from -e_p")
        ch = _number(f"clamps[{k}][1]", pair[1], "angle of the clamped tangent from -e_p")
        _check(f"clamps[{k}][0]", be, "polar angle of the clamp point from -e_p, radians", ge=0, le=math.pi)
        if not abs(ch - be) < 0.5 * math.pi:
            raise ParameterError(
                f"clamps[{k}][1] (angle of the clamped tangent from -e_p, radians) must be within pi/2 of "
                f"clamps[{k}][0]={be:g} (the filament must leave the sphere outwards), got {ch:g}")
        out.append((be, ch))
    for i in range(len(out)):
        for j in range(i):
            gap = 2.0 * alpha * math.sin(0.5 * abs(out[i][0] - out[j][0]))
            if not gap >= 2.0 * eps:
                raise ParameterError(
                    f"clamps[{j}] and clamps[{i}] put two filaments at the same point: their base points "
                    f"(clamp angles {out[j][0]:g}, {out[i][0]:g}) are {gap:.3g} apart, less than a filament "
                    f"diameter 2*eps = {2.0 * eps:g}; the clamp angles must differ by more than "
                    f"{2.0 * math.asin(min(1.0, eps / alpha)):.3g} rad")
    return tuple(out)


@dataclass(frozen=True)
class Params:
    """Dimensionless groups of the sphere–filament problem (paper §2).

    Parameters
    ----------
    E
        Field strength Ē = E/E_cri (eq. Ecri). Quincke rotation of a lone sphere needs Ē > 1.
    mu
        Elasto-electro-viscous (EEV) number μ̄ = 8πμL⁴/(D τ_s) (eq. barmu); for the two-rod minimal
        model of §5 it is μ̆ = 8πμL³/(K τ_s).
    alpha
        Size ratio α = A/L (sphere radius / filament length).
    eps
        Filament slenderness ε_sl = a/L; must keep c = 1 + 2 log ε < 0 (eq. c).
    R, S
        Conductivity and permittivity ratios σ_p/σ_s and ε_p/ε_s (paper: 2.3e-7 and 0.84).
    beta_p
        Inextensibility penalty β_p of eq. fila_T (paper: 100).
    filament
        ``False`` gives a lone Quincke sphere (no filament), the limit of Appendix C.
    motion
        ``"planar"`` (default, the paper's restriction of §2.2: P in the yz-plane, φ = ψ = 0, P_N = 0)
        or ``"3d"``: the unconstrained system (orientation as a quaternion, three dipole components,
        the filament in x, y, z; :mod:`elastoquincke.numerics.three_d`; schemes ``"bdf2"`` and ``"paper"``).
    axial_drag
        3D model only (``True`` needs ``motion="3d"``): add the filament's rotational drag about its own
        centreline, transmitted to the sphere by a twist-rigid filament, to the torque balance
        (default False: the no-twist model; ``docs/three_d.md``). A physical term of the torque
        balance, hence a field of ``Params``, like ``filament``.
    clamp_angle, clamp_tangent_angle
        3D model only (non-zero needs ``motion="3d"``): the clamp geometry in the body frame
        (``docs/three_d.md``, "What restores the oscillation"). The base sits on the sphere at the polar
        angle ``clamp_angle`` β from −e_p, b = α(sin β e_2 − cos β e_3); the clamped base tangent makes
        the angle ``clamp_tangent_angle`` χ with −e_p, t = sin χ e_2 − cos χ e_3 (radians, both towards
        +e_2). Default 0, 0: the paper's radial clamp at −e_p. β = χ is a radial clamp elsewhere (the
        same object); β ≠ χ puts the filament off the line through the centre (distance α|sin(β − χ)|),
        so that every rotation of the sphere moves it through the fluid. Needs |χ − β| < π/2 (the
        filament leaves the surface outwards) and 0 ≤ β ≤ π.
    clamps
        Several filaments on the sphere (3D model): a tuple of (clamp_angle, clamp_tangent_angle)
        pairs in radians, one per filament, each read as ``clamp_angle`` β and ``clamp_tangent_angle``
        χ above (any sequence of pairs is accepted and stored as a tuple of float pairs; TOML
        ``clamps = [[0, 0], [1.5708, 1.5708]]``, CLI ``--clamps "0,0;1.5708,1.5708"``). Default
        ``None``: the one filament of ``clamp_angle``/``clamp_tangent_angle`` (and then
        :meth:`to_dict`, files and JSON hold no ``clamps`` at all). One pair is the one-filament model
        with that clamp; more than one needs ``motion="3d"``, ``hydrodynamics="local"``, no
        ``axial_drag``, and base points at least a filament diameter 2ε apart (the model
        ``"multi3d"``, :mod:`elastoquincke.numerics.three_d_multi`, ``docs/three_d.md``, "Several
        filaments"). With ``clamps`` given, ``clamp_angle`` and ``clamp_tangent_angle`` stay 0.
    hydrodynamics
        ``"local"`` (default, the paper: local slender-body drag on the filament, isolated-sphere drags)
        or ``"rpy"``: the Rotne–Prager–Yamakawa blob model of :mod:`elastoquincke.physics.hydro` (the
        filament's nonlocal self-interaction and the two-way sphere–filament coupling; planar model with
        schemes ``"bdf2"`` and ``"paper"``, 3D model with ``"paper"``; ``docs/hydrodynamics.md``).
    """

    E: float
    mu: float
    alpha: float
    eps: float = 0.01
    R: float = 2.3e-7
    S: float = 0.84
    beta_p: float = 100.0
    filament: bool = True
    motion: str = "planar"
    axial_drag: bool = False
    clamp_angle: float = 0.0
    clamp_tangent_angle: float = 0.0
    hydrodynamics: str = "local"
    clamps: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("E", _number("E", self.E, "field strength / Quincke threshold field"))
        _check("E", self.E, "field strength / Quincke threshold field", ge=0, le=E_MAX)
        set_("mu", _number("mu", self.mu, "elasto-electro-viscous number"))
        _check("mu", self.mu, "elasto-electro-viscous number", gt=0)
        set_("alpha", _number("alpha", self.alpha, "sphere radius / filament length"))
        _check("alpha", self.alpha, "sphere radius / filament length", gt=0)
        set_("eps", _number("eps", self.eps, "filament slenderness a/L"))
        _check("eps", self.eps, "filament slenderness a/L, so that c = 1 + 2 log(eps) < 0",
               gt=0, lt=round(EPS_MAX, 6))
        set_("R", _number("R", self.R, "conductivity ratio sigma_p/sigma_s"))
        _check("R", self.R, "conductivity ratio sigma_p/sigma_s", ge=0)
        set_("S", _number("S", self.S, "permittivity ratio eps_p/eps_s"))
        _check("S", self.S, "permittivity ratio eps_p/eps_s", gt=0)
        if self.S == 1.0:
            raise ParameterError(
                "S (permittivity ratio eps_p/eps_s) must differ from 1: the initial dipole of "
                "eq. bp_perturb divides by S - 1"
            )
        if abs(self.kappa - (self.R - 1.0) / (self.S - 1.0)) < 1e-12:
            raise ParameterError(
                f"R={self.R:g}, S={self.S:g} make kappa = (R-1)/(S-1): the instantaneous dipole of "
                "eq. bp_perturb is undefined; change R or S"
            )
        set_("beta_p", _number("beta_p", self.beta_p, "inextensibility penalty"))
        _check("beta_p", self.beta_p, "inextensibility penalty", ge=0)
        try:  # with E <= E_MAX, an overflow here comes from alpha and mu
            scale_ok = math.isfinite(self.kappa**2 * self.eta * max(self.E, 1.0) * self.alpha)
        except OverflowError:
            scale_ok = False
        if not scale_ok:
            raise ParameterError(
                f"alpha={self.alpha:g} and mu={self.mu:g} give eta = alpha**3*mu, which "
                "overflows the dipole scale; use physically sized values (alpha ~ 0.1-1, mu <~ 1e8)"
            )
        if not isinstance(self.filament, bool):
            raise ParameterError(f"filament must be True or False, got {self.filament!r}")
        if not isinstance(self.motion, str) or self.motion not in MOTIONS:
            raise ParameterError(f"motion (planar or three-dimensional model) must be one of "
                                 f"{', '.join(MOTIONS)}, got {self.motion!r}")
        if not isinstance(self.axial_drag, bool):
            raise ParameterError(f"axial_drag (filament's rotational drag about its axis, 3D model) must "
                                 f"be True or False, got {self.axial_drag!r}")
        if self.axial_drag and self.motion != "3d":
            raise ParameterError("axial_drag=True needs motion='3d' (the planar model has no rotation "
                                 f"about the filament's axis), got motion={self.motion!r}")
        set_("clamp_angle", _number("clamp_angle", self.clamp_angle,
                                    "polar angle of the clamp point from -e_p"))
        _check("clamp_angle", self.clamp_angle, "polar angle of the clamp point from -e_p, radians",
               ge=0, le=math.pi)
        set_("clamp_tangent_angle", _number("clamp_tangent_angle", self.clamp_tangent_angle,
                                            "angle of the clamped tangent from -e_p"))
        if not abs(self.clamp_tangent_angle - self.clamp_angle) < 0.5 * math.pi:
            raise ParameterError(
                f"clamp_tangent_angle (angle of the clamped tangent from -e_p, radians) must be within "
                f"pi/2 of clamp_angle={self.clamp_angle:g} (the filament must leave the sphere outwards), "
                f"got {self.clamp_tangent_angle:g}")
        if (self.clamp_angle != 0.0 or self.clamp_tangent_angle != 0.0) and self.motion != "3d":
            raise ParameterError(
                "clamp_angle/clamp_tangent_angle other than 0 need motion='3d' (the planar model has the "
                f"paper's radial clamp), got motion={self.motion!r}")
        if not isinstance(self.hydrodynamics, str) or self.hydrodynamics not in HYDRODYNAMICS:
            raise ParameterError(f"hydrodynamics (hydrodynamic interaction model) must be one of "
                                 f"{', '.join(HYDRODYNAMICS)}, got {self.hydrodynamics!r}")
        if self.clamps is not None:
            set_("clamps", _clamps(self.clamps, self.alpha, self.eps))
            self._check_clamps()

    def _check_clamps(self) -> None:
        """What a given ``clamps`` needs of the other fields (the pairs themselves: :func:`_clamps`)."""
        k = len(self.clamps)
        if self.clamp_angle != 0.0 or self.clamp_tangent_angle != 0.0:
            raise ParameterError(
                "clamps (the filaments' clamp angles) replaces clamp_angle/clamp_tangent_angle: give the "
                f"first filament's pair in clamps and leave those at 0, got "
                f"clamp_angle={self.clamp_angle:g}, clamp_tangent_angle={self.clamp_tangent_angle:g}")
        if not self.filament:
            raise ParameterError("clamps (the filaments' clamp angles) needs filament=True, got "
                                 "filament=False")
        if k == 1:
            if self.clamps[0] != (0.0, 0.0) and self.motion != "3d":
                raise ParameterError(
                    "clamps other than ((0, 0),) need motion='3d' (the planar model has the paper's "
                    f"radial clamp), got motion={self.motion!r}")
            return
        if self.motion != "3d":
            raise ParameterError(f"clamps with {k} filaments needs motion='3d' (several filaments are a "
                                 f"3D model), got motion={self.motion!r}")
        if self.hydrodynamics != "local":
            raise ParameterError(f"clamps with {k} filaments is implemented for hydrodynamics='local' "
                                 f"only, got hydrodynamics={self.hydrodynamics!r}")
        if self.axial_drag:
            raise ParameterError(f"clamps with {k} filaments is implemented for axial_drag=False only "
                                 "(the no-twist model), got axial_drag=True")

    # ---- derived groups -------------------------------------------------------------------------
    @property
    def kappa(self) -> float:
        """κ = (R+2)/(S+2), inverse Maxwell–Wagner time in units of τ_s (eq. kappa)."""
        return (self.R + 2.0) / (self.S + 2.0)

    @property
    def c(self) -> float:
        """Slender-body drag factor c = 1 + 2 log ε_sl < 0 (eq. c)."""
        return 1.0 + 2.0 * math.log(self.eps)

    @property
    def eta(self) -> float:
        """Rotational drag of the sphere η̄ = α³μ̄ (eq. bareta)."""
        return self.alpha**3 * self.mu

    @property
    def translational_drag(self) -> float:
        """Translational drag of the sphere 3αμ̄/4 (eq. force-free-non)."""
        return 0.75 * self.alpha * self.mu

    @property
    def quincke_rate(self) -> float:
        """Spin rate of a lone sphere Ω_QR = κ√(Ē²−1) (eq. non_omega_QR); 0 below threshold."""
        return self.kappa * math.sqrt(self.E**2 - 1.0) if self.E > 1.0 else 0.0

    def replace(self, **changes: Any) -> Params:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def n_filaments(self) -> int:
        """Number of filaments on the sphere: ``len(clamps)``, 1 without ``clamps``, 0 without filament."""
        if not self.filament:
            return 0
        return 1 if self.clamps is None else len(self.clamps)

    @property
    def clamp_pairs(self) -> tuple[tuple[float, float], ...]:
        """The (clamp_angle, clamp_tangent_angle) of every filament: ``clamps``, or the one pair of
        ``clamp_angle``, ``clamp_tangent_angle`` when ``clamps`` is None."""
        if self.clamps is None:
            return ((self.clamp_angle, self.clamp_tangent_angle),)
        return self.clamps

    def to_dict(self) -> dict[str, Any]:
        """Fields as a plain dict (the names used in CLI flags, files and JSON). ``clamps`` is left out
        when it is None (its default), so the files and JSON of one-filament runs are as before."""
        d = dataclasses.asdict(self)
        if d["clamps"] is None:
            del d["clamps"]
        return d

    def derived(self) -> dict[str, float]:
        """The derived groups kappa, c, eta."""
        return {"kappa": self.kappa, "c": self.c, "eta": self.eta}


def _default_dt(scheme: str, save_every: float, t_end: float) -> float:
    """Δt of ``Numerics(dt=None)``: the scheme's default, or the largest step below it (and below
    ``t_end``) that divides ``save_every``, so that samples fall on time steps."""
    target = min(scheme_info(scheme).default_dt, t_end)
    k = math.ceil(save_every / target * (1.0 - 1e-12))
    dt = save_every / k
    return target if abs(dt - target) <= 1e-12 * target else dt


@dataclass(frozen=True)
class Numerics:
    """How the equations are solved (Appendix A).

    Parameters
    ----------
    n
        Grid points on the filament N (paper: 201).
    dt
        Time step Δt; ``None`` (the default): the scheme's own default
        (:attr:`~elastoquincke.numerics.registry.SchemeInfo.default_dt`; ``"bdf2"``: 0.025,
        ``"paper"`` and ``"bdf2-adaptive"``: 5e-3), lowered to the largest step that divides
        ``save_every`` and is at most ``t_end``; the attribute holds the value used (so does a run's
        file). With ``scheme="bdf2"`` any Δt is stable and the error is O(Δt²): at Ē = 1.5,
        μ̄ = 635, N = 201 the growth rate is 0.34 % off at the default 0.025, 0.2 % at 0.02 and 1 % at
        0.04 (0.013 % at 5e-3), the μ̄ = 825 limit cycle's amplitude and period 0.05 % at 0.025
        (benchmarks/work_precision.py). With the paper's lagged-tension scheme the penalty is stable
        only for roughly β_p·Δt ≲ 0.5, and the error is O(Δt) (6 % at 5e-3). :meth:`replace` with
        another ``scheme`` (or ``save_every``, ``t_end``) re-derives a default Δt.
    t_end
        Final dimensionless time.
    save_every
        Interval of the saved time series (rounded to a whole number of steps).
    shape_every
        Interval of the saved filament shapes r(s) (rounded to a whole number of steps).
    eps_P
        Relative perturbation ε_P of the initial dipole, eq. bp_perturb (paper: 1e-4 to 1e-3).
    theta0
        Initial orientation angle θ₀ of the particle (radians, from e_z).
    eps_P_out
        3D model only (``Params(motion="3d")``; must be 0 for a planar run, :func:`check_compatible`):
        out-of-plane initial dipole perturbation, a body component P_N along e_1 (= e_x at φ₀ = 0) of
        size eps_P_out·|P^∞| (default 0: the motion stays in the yz-plane).
    phi0
        3D model only (must be 0 for a planar run): initial rotation of the particle about the field
        axis e_z (radians), applied after the tilt θ₀ about e_x (default 0).
    scheme
        Time scheme. ``"bdf2"`` (the default: the most accurate per unit of work) — second-order BDF
        with the tension solved together with the shape, its penalty implicit
        (:mod:`elastoquincke.numerics.bdf2`); ``"paper"`` — the Appendix A scheme (backward Euler,
        tension lagged), compiled with numba (:mod:`elastoquincke.numerics.fast`), first order;
        ``"bdf2-adaptive"`` — ``bdf2`` with step-size control by ``rtol``, ``atol`` (below).
    max_inextensibility_error
        A run stops (status ``"blown_up"``) when max_s | |r_s| - 1 | exceeds this.
    stop
        When the run ends. ``"t_end"`` (default): at ``t_end``. ``"decided"``: as soon as the regime
        classifier (:func:`elastoquincke.analysis.classify`, through
        :class:`elastoquincke.analysis.StopWhenDecided`) classifies the samples so far — a stationary
        state decayed below the zero tolerance or decaying at a well-fitted negative growth rate,
        spinning converged, or a periodic state repeating over 5 periods — and at ``t_end`` at the
        latest. The status stays ``"completed"``; the file's ``stopped_when_decided`` attribute holds
        the regime and the classifier's reason and ``t_stopped`` the time (``docs/analysis.md``).
        ``"growth"`` (planar models; runs used for σ_r only, Figs. 13–14): as ``"decided"``, or as
        soon as the growth-rate fit of the run's summary (:func:`elastoquincke.analysis.fit_growth_rate`)
        is known with confidence — two disjoint halves of its peaks agree, enough peaks, the side
        of 0 clear, the amplitude still small (:class:`elastoquincke.analysis.StopWhenGrowthKnown`);
        ``stopped_when_decided`` then reads ``"growth rate known: ..."``.
    rtol, atol
        Error tolerances of the step-size control of ``scheme="bdf2-adaptive"`` (in the manner of
        ``scipy.integrate.solve_ivp``; the other schemes ignore them): a step is accepted when its
        estimated local error is at most atol + rtol·m in every controlled unknown (θ, P_Q, P_3, the
        filament shape; m its largest magnitude so far). There ``dt`` is the first step and the unit
        of the time grid on which samples lie (``save_every`` is rounded to a multiple of it); no step
        is longer than ``save_every`` (:mod:`elastoquincke.numerics.bdf2_adaptive`). The defaults
        (rtol = 1e-6: a local error per step; the growth rate σ_r ≪ the frequency, so σ_r needs a
        tight one) keep σ_r at μ̄ = 635 within 0.5 % and the μ̄ = 825 limit cycle's amplitude and
        period within 0.2 % at N = 201 (benchmarks/work_precision.py).
    """

    n: int = 201
    dt: float | None = None
    t_end: float = 100.0
    save_every: float = 0.05
    shape_every: float = 0.5
    eps_P: float = 1e-3
    theta0: float = 0.0
    scheme: str = "bdf2"
    max_inextensibility_error: float = 0.05
    stop: str = "t_end"
    rtol: float = 1e-6
    atol: float = 1e-12
    eps_P_out: float = 0.0
    phi0: float = 0.0

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if isinstance(self.n, numbers.Integral) and not isinstance(self.n, bool):
            set_("n", int(self.n))
        else:
            if isinstance(self.n, numbers.Real) and float(self.n).is_integer():
                set_("n", int(self.n))
            else:
                raise ParameterError(f"n (grid points on the filament) must be an integer, got {self.n!r}")
        if self.n < MIN_GRID_POINTS:
            raise ParameterError(
                f"n (grid points on the filament) must be >= {MIN_GRID_POINTS} for the "
                f"finite-difference stencils, got {self.n}"
            )
        set_("t_end", _number("t_end", self.t_end, "final time"))
        _check("t_end", self.t_end, "final time", gt=0)
        set_("save_every", _number("save_every", self.save_every, "time-series save interval"))
        _check("save_every", self.save_every, "time-series save interval", gt=0)
        set_("shape_every", _number("shape_every", self.shape_every, "filament-shape save interval"))
        _check("shape_every", self.shape_every, "filament-shape save interval", gt=0)
        set_("eps_P", _number("eps_P", self.eps_P, "initial dipole perturbation"))
        set_("theta0", _number("theta0", self.theta0, "initial orientation angle"))
        set_("max_inextensibility_error", _number(
            "max_inextensibility_error", self.max_inextensibility_error, "blow-up threshold"))
        _check("max_inextensibility_error", self.max_inextensibility_error, "blow-up threshold", gt=0)
        if self.scheme not in SCHEMES:
            raise ParameterError(f"scheme must be one of {', '.join(SCHEMES)}, got {self.scheme!r}")
        if self.stop not in STOP_RULES:
            raise ParameterError(f"stop (when the run ends) must be one of {', '.join(STOP_RULES)}, "
                                 f"got {self.stop!r}")
        if self.dt is None:  # the scheme's default, on the save_every grid and at most t_end
            object.__setattr__(self, "_dt_from_scheme", True)  # not a field: see replace()
            set_("dt", _default_dt(self.scheme, self.save_every, self.t_end))
        set_("dt", _number("dt", self.dt, "time step"))
        _check("dt", self.dt, "time step", gt=0)
        if self.dt > self.t_end:
            raise ParameterError(f"dt (time step) must be <= t_end ({self.t_end:g}), got {self.dt:g}")
        # step-size control of scheme="bdf2-adaptive" (numerics/bdf2_adaptive.py); other schemes ignore
        set_("rtol", _number("rtol", self.rtol, "relative error tolerance per step"))
        _check("rtol", self.rtol, "relative error tolerance per step", gt=0, lt=1)
        set_("atol", _number("atol", self.atol, "absolute error tolerance per step"))
        _check("atol", self.atol, "absolute error tolerance per step", gt=0)
        # initial conditions of the 3D model (Params(motion="3d")); the planar model ignores them
        set_("eps_P_out", _number("eps_P_out", self.eps_P_out, "out-of-plane initial dipole perturbation"))
        set_("phi0", _number("phi0", self.phi0, "initial rotation about the field axis"))

    @property
    def save_stride(self) -> int:
        """Steps between saved time-series samples (at least 1)."""
        return max(1, int(round(self.save_every / self.dt)))

    @property
    def shape_stride(self) -> int:
        """Steps between saved filament shapes, a multiple of :attr:`save_stride`."""
        k = max(1, int(round(self.shape_every / (self.dt * self.save_stride))))
        return k * self.save_stride

    @property
    def n_steps(self) -> int:
        """Number of time steps to reach t_end."""
        return int(round(self.t_end / self.dt))

    def replace(self, **changes: Any) -> Numerics:
        """A copy with ``changes``; when Δt was the scheme's default (``dt=None``) and ``changes`` does
        not set it, the copy takes its own default (e.g. ``Numerics().replace(scheme="paper")`` steps
        at the paper's 5e-3, not at bdf2's 0.025)."""
        if "dt" not in changes and getattr(self, "_dt_from_scheme", False):
            changes = {**changes, "dt": None}
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


_SECTIONS = {"params": Params, "numerics": Numerics}


def _build(cls, values: dict[str, Any], where: str):
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ParameterError(
            f"unknown key(s) {', '.join(unknown)} in {where}; allowed: {', '.join(sorted(names))}"
        )
    required = [f.name for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    missing = [k for k in required if k not in values]
    if missing:
        raise ParameterError(
            f"{where}: missing required parameter(s) {', '.join(missing)} (give them in the file or as "
            f"{', '.join('--' + k for k in missing)})"
        )
    try:
        return cls(**values)
    except TypeError as exc:  # pragma: no cover - every field is checked above
        raise ParameterError(f"{where}: {exc}") from None


def read_toml_sections(path: str | Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``[params]`` and ``[numerics]`` tables of a TOML file (unknown sections are an error)."""
    import tomllib  # here: a run from command-line flags never reads TOML

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ParameterError(f"config file {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"config file {path} is not valid TOML: {exc}") from None
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ParameterError(
            f"unknown section(s) {', '.join(unknown)} in {path}; allowed: [params], [numerics]"
        )
    return dict(data.get("params", {})), dict(data.get("numerics", {}))


def load_toml(path: str | Path, **overrides: Any) -> tuple[Params, Numerics]:
    """Read ``[params]`` and ``[numerics]`` from a TOML file.

    Keyword ``overrides`` (e.g. from CLI flags) replace file values; a key belongs to whichever of the
    two objects has a field of that name. Unknown sections or keys raise :class:`ParameterError`.
    """
    params, numerics = read_toml_sections(path)
    return split_overrides(params, numerics, overrides, where=str(path))


def split_overrides(
    params: dict[str, Any], numerics: dict[str, Any], overrides: dict[str, Any], *, where: str = "input"
) -> tuple[Params, Numerics]:
    """Build (Params, Numerics) from two dicts and a flat dict of overrides (``None`` values ignored)."""
    pnames = {f.name for f in dataclasses.fields(Params)}
    nnames = {f.name for f in dataclasses.fields(Numerics)}
    params = dict(params)
    numerics = dict(numerics)
    for key, value in overrides.items():
        if value is None:
            continue
        if key in pnames:
            params[key] = value
        elif key in nnames:
            numerics[key] = value
        else:
            raise ParameterError(f"unknown parameter {key!r}")
    return (
        _build(Params, params, f"[params] of {where}"),
        _build(Numerics, numerics, f"[numerics] of {where}"),
    )

