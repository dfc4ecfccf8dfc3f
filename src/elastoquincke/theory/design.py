r"""Physical-units front end: from lab quantities to the paper's groups and a predicted behaviour.

Inputs are quantities with units (pint): solvent viscosity μ; solvent and particle conductivities σ_s,
σ_p; solvent and particle permittivities ε_s, ε_p (relative — dimensionless — or absolute, e.g. F/m);
field E; sphere radius A; filament length L; filament radius a; Young's modulus Y. They give (§2)

    R = σ_p/σ_s,  S = ε_p/ε_s,  κ = (R+2)/(S+2) (eq. kappa),  τ_s = ε_s/σ_s,  τ_MW = τ_s/κ,
    E_cri = √(2σ_sμ(R+2)²/(3ε_s²(S−R)))  (eq. Ecri),  Ē = E/E_cri,
    D = πa⁴Y/4,  μ̄ = 8πμL⁴/(Dτ_s)  (eq. barmu),  α = A/L,  ε = a/L,

and a predicted behaviour:

* ``stationary`` if Ē < 1 (below the Quincke threshold) or μ̄ < μ̄_cri1 (the LSA gives σ_r <= 0);
* ``spinning`` if Ē >= Ē_cri^rod (Appendix C: the object spins whatever the filament stiffness);
* ``self-oscillating`` otherwise when the LSA growth rate has σ_r > 0 (regime name ``oscillating``
  in docs/conventions.md). The LSA does not predict the upper end μ̄_cri2 of the self-oscillating
  window, above which the simulations show steady spinning (e.g. Ē = 1.5, α = 0.3: μ̄ = 2000 spins).

:func:`example_inputs` holds *example* values (a hexadecane-like solvent and a PMMA/PS-like
particle, tuned so that R and S are the paper's 2.3e-7 and 0.84); they are illustrations, not data.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from ..params import ParameterError, Params
from . import dispersion, quincke, rigid_rod

__all__ = ["DesignResult", "design", "example_inputs", "input_to_si", "parse_quantity", "INPUTS",
           "VACUUM_PERMITTIVITY"]

#: ε₀ in F/m (CODATA 2018).
VACUUM_PERMITTIVITY = 8.8541878128e-12

#: name → (meaning, SI unit, pint dimensionality text) of every input.
INPUTS: dict[str, tuple[str, str, str]] = {
    "viscosity": ("solvent viscosity", "Pa*s", "[mass] / [length] / [time]"),
    "solvent_conductivity": ("solvent conductivity", "S/m", "[current]**2 [time]**3 / [mass] / [length]**3"),
    "particle_conductivity": ("particle conductivity", "S/m",
                              "[current]**2 [time]**3 / [mass] / [length]**3"),
    "solvent_permittivity": ("solvent permittivity", "F/m", "dimensionless (relative) or F/m (absolute)"),
    "particle_permittivity": ("particle permittivity", "F/m", "dimensionless (relative) or F/m (absolute)"),
    "field": ("electric field", "V/m", "[mass] [length] / [time]**3 / [current]"),
    "sphere_radius": ("sphere radius", "m", "[length]"),
    "filament_length": ("filament length", "m", "[length]"),
    "filament_radius": ("filament radius", "m", "[length]"),
    "youngs_modulus": ("Young's modulus", "Pa", "[mass] / [length] / [time]**2"),
}


def example_inputs() -> dict[str, str]:
    """Example inputs (strings with units). Illustrative values, not measured data.

    Hexadecane-like solvent (μ = 3 mPa·s, ε_r = 2.0, σ_s = 1e-8 S/m, as with a little AOT), a
    PMMA/PS-like particle with ε_r = 1.68 and σ_p = 2.3e-15 S/m (so S = 0.84, R = 2.3e-7 as in the paper),
    a 3 µm sphere on a 10 µm filament of radius 0.1 µm (α = 0.3, ε = 0.01) with Y = 5 MPa (a soft
    elastomer), in 0.8 MV/m. This lands at Ē ≈ 1.45, μ̄ ≈ 1.1e3: self-oscillating.
    """
    return {
        "viscosity": "3 mPa*s",
        "solvent_conductivity": "1e-8 S/m",
        "particle_conductivity": "2.3e-15 S/m",
        "solvent_permittivity": "2.0",
        "particle_permittivity": "1.68",
        "field": "0.8 MV/m",
        "sphere_radius": "3 um",
        "filament_length": "10 um",
        "filament_radius": "0.1 um",
        "youngs_modulus": "5 MPa",
    }


_UREG = None


def _ureg():
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


def parse_quantity(value: Any, name: str):
    """A pint Quantity from a string like ``"3 mPa*s"`` (or a Quantity); ParameterError naming ``name``."""
    ureg = _ureg()
    meaning = INPUTS.get(name, (name,))[0]
    if isinstance(value, ureg.Quantity):
        return value
    if hasattr(value, "magnitude") and hasattr(value, "units"):  # a Quantity of another registry
        return ureg.Quantity(value.magnitude, str(value.units))
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return ureg.Quantity(float(value))
    try:
        return ureg.Quantity(str(value))
    except Exception as exc:  # pint raises many kinds (undefined unit, syntax, tokenizer errors)
        raise ParameterError(
            f"{name} ({meaning}): cannot read {value!r} as a quantity with units ({exc})"
        ) from None


def _to_si(value: Any, name: str) -> float:
    import pint

    meaning, unit, dim = INPUTS[name]
    q = parse_quantity(value, name)
    try:
        out = float(q.to(unit).magnitude)
    except pint.DimensionalityError:
        raise ParameterError(
            f"{name} ({meaning}) must have units of {unit} (dimension {dim}), got {value!s} "
            f"(dimension {q.dimensionality})"
        ) from None
    if not math.isfinite(out) or out <= 0:
        raise ParameterError(f"{name} ({meaning}) must be positive, got {value!s}")
    return out


def _permittivity_si(value: Any, name: str) -> float:
    """Absolute permittivity in F/m from a relative (dimensionless) or absolute input."""
    import pint

    meaning, unit, dim = INPUTS[name]
    q = parse_quantity(value, name)
    try:
        if q.dimensionless:
            out = float(q.to("dimensionless").magnitude) * VACUUM_PERMITTIVITY
        else:
            out = float(q.to("F/m").magnitude)
    except pint.DimensionalityError:
        raise ParameterError(
            f"{name} ({meaning}) must be a relative permittivity (dimensionless) or an absolute one in "
            f"F/m, got {value!s} (dimension {q.dimensionality})"
        ) from None
    if not math.isfinite(out) or out <= 0:
        raise ParameterError(f"{name} ({meaning}) must be positive, got {value!s}")
    return out


@dataclass(frozen=True)
class DesignResult:
    """Dimensional inputs (SI), the paper's groups and the predicted behaviour.

    Units: ``tau_s``, ``tau_MW`` in s; ``E_cri``, ``field`` in V/m; ``D`` in N·m²; the rest
    dimensionless (``E_cri_rod`` = Ē_cri^rod, ``mu_cri1`` = μ̄_cri1, ``sigma_r``/``sigma_i`` in 1/τ_s).
    """

    inputs_si: dict[str, float]
    R: float
    S: float
    kappa: float
    tau_s: float
    tau_MW: float
    E_cri: float
    E: float
    D: float
    mu: float
    alpha: float
    eps: float
    E_cri_rod: float
    mu_cri1: float
    sigma_r: float
    sigma_i: float
    model: str
    behaviour: str
    regime: str
    reason: str
    note: str

    UNITS = {"tau_s": "s", "tau_MW": "s", "E_cri": "V/m", "D": "N*m^2", "sigma_r": "1/tau_s",
             "sigma_i": "1/tau_s"}

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["units"] = dict(self.UNITS)
        return out


def input_to_si(name: str, value: Any) -> float:
    """One input of :func:`design` in SI units (permittivities: absolute, F/m); ParameterError naming
    the input for an unknown name, unreadable or mismatched units, or a value that is not positive."""
    if name not in INPUTS:
        raise ParameterError(f"unknown design input {name!r}; known: {', '.join(INPUTS)}")
    return _permittivity_si(value, name) if "permittivity" in name else _to_si(value, name)


def design(viscosity, solvent_conductivity, particle_conductivity, solvent_permittivity,
           particle_permittivity, field, sphere_radius, filament_length, filament_radius,
           youngs_modulus, *, model: str = "full") -> DesignResult:
    """Dimensionless groups and predicted behaviour from dimensional inputs (module docstring).

    Every argument is a pint Quantity or a string with units (permittivities may be dimensionless,
    i.e. relative). ``model`` selects the LSA torque model ("full" by default: it matches the
    simulations better at moderate μ̄, see docs/theory.md; "leading-order" is the paper's).
    Raises ParameterError naming the input for unreadable or mismatched units.
    """
    si = {
        "viscosity": _to_si(viscosity, "viscosity"),
        "solvent_conductivity": _to_si(solvent_conductivity, "solvent_conductivity"),
        "particle_conductivity": _to_si(particle_conductivity, "particle_conductivity"),
        "solvent_permittivity": _permittivity_si(solvent_permittivity, "solvent_permittivity"),
        "particle_permittivity": _permittivity_si(particle_permittivity, "particle_permittivity"),
        "field": _to_si(field, "field"),
        "sphere_radius": _to_si(sphere_radius, "sphere_radius"),
        "filament_length": _to_si(filament_length, "filament_length"),
        "filament_radius": _to_si(filament_radius, "filament_radius"),
        "youngs_modulus": _to_si(youngs_modulus, "youngs_modulus"),
    }
    mu_v, sig_s, sig_p = si["viscosity"], si["solvent_conductivity"], si["particle_conductivity"]
    eps_s, eps_p = si["solvent_permittivity"], si["particle_permittivity"]
    A, L, a, Y = si["sphere_radius"], si["filament_length"], si["filament_radius"], si["youngs_modulus"]

    R = sig_p / sig_s
    S = eps_p / eps_s
    kap = quincke.kappa(R, S)
    tau_s = quincke.charge_relaxation_time(eps_s, sig_s)
    tau_mw = quincke.maxwell_wagner_time(tau_s, R, S)
    E_cri = quincke.critical_field(mu_v, sig_s, eps_s, R, S)
    E_bar = si["field"] / E_cri  # 0 when there is no Quincke threshold (R >= S)
    D = math.pi * a**4 * Y / 4.0
    mu_bar = 8.0 * math.pi * mu_v * L**4 / (D * tau_s)
    alpha = A / L
    eps = a / L

    params = Params(E=E_bar, mu=mu_bar, alpha=alpha, eps=eps, R=R, S=S)  # validates the groups
    E_rod = rigid_rod.critical_field(alpha, eps)
    mu_c = math.nan
    sig = complex(math.nan, math.nan)
    note = ""
    if R >= S:
        behaviour, reason = "stationary", (
            f"R = {R:.3g} >= S = {S:.3g}: the particle's charge relaxes faster than the solvent's, "
            "no Quincke rotation")
    elif E_bar < 1.0:
        behaviour, reason = "stationary", f"E = {E_bar:.4g} < 1: below the Quincke threshold"
    elif E_bar >= E_rod:
        behaviour, reason = "spinning", (
            f"E = {E_bar:.4g} >= E_cri_rod = {E_rod:.4g}: even a rigid rod spins (Appendix C)")
    else:
        root = dispersion.physical_root(params, model)
        mu_c = dispersion.critical_mu1(E_bar, alpha, model, eps=eps, R=R, S=S)
        if root is None:
            behaviour, reason = "stationary", "the LSA has no oscillatory root here"
        else:
            sig = root.sigma
            if sig.real > 0:
                behaviour, reason = "self-oscillating", (
                    f"1 <= E < E_cri_rod and the LSA ({model}) gives sigma_r = {sig.real:.3g} > 0 "
                    f"(mu > mu_cri1 = {mu_c:.4g})")
                note = ("The LSA does not predict the upper end mu_cri2 of the self-oscillating window; "
                        "above it the object spins steadily (e.g. E = 1.5, alpha = 0.3: mu = 2000 spins "
                        "in the paper's simulations).")
            else:
                behaviour, reason = "stationary", (
                    f"the LSA ({model}) gives sigma_r = {sig.real:.3g} <= 0 (mu < mu_cri1 = {mu_c:.4g})")
    regime = {"self-oscillating": "oscillating"}.get(behaviour, behaviour)
    return DesignResult(
        inputs_si=si, R=R, S=S, kappa=kap, tau_s=tau_s, tau_MW=tau_mw, E_cri=E_cri, E=E_bar, D=D,
        mu=mu_bar, alpha=alpha, eps=eps, E_cri_rod=E_rod, mu_cri1=mu_c, sigma_r=sig.real,
        sigma_i=sig.imag, model=model, behaviour=behaviour, regime=regime, reason=reason, note=note,
    )
