r"""Validation of the elastohydrodynamic model against the simulator (paper §4.2, Table 1, Figs. 11–12).

The simulator's prescribed-oscillation mode (:func:`elastoquincke.numerics.prescribed.run_prescribed`)
rocks the clamped base on an arc of radius δ about the pivot V with θ'(t) = Θ̃ sin(σ_i t). The theory
(:mod:`elastoquincke.theory.ehd`) gives, per unit Θ_t e^{iσ_i t}, the complex force F̂_z and torque
Γ̂_x|_V of the filament on the base, eq. force-torque-full (``"full"``) and eq. force-torque-simple
(``"leading-order"``). The problem is linear in θ' and has real coefficients, and
Θ̃ sin(σ_i t) = Re(−iΘ̃ e^{iσ_i t}), so the predicted real signals are

    F_z(t) = Re(−i Θ̃ F̂_z e^{iσ_i t}),      Γ_x|_V(t) = Re(−i Θ̃ Γ̂_x|_V e^{iσ_i t}).

Amplitude and phase of a signal are defined by y(t) = A sin(σ_i t + φ) (φ measured from the forcing θ').
For the simulation they come from a least-squares fit on [cos σ_i t, sin σ_i t, e^{−λ₁t}] over whole
periods after a settling time; λ₁ = |c|k₁⁴/μ̄ (k₁ = 1.8751, first root of 1 + cos k cosh k = 0) is the
decay rate of the slowest free mode of the clamped–free filament, the only part of the start-up transient
left after one period (the next mode decays 39 times faster). Errors are those of the formulas against
the simulation: amplitude error A_theory/A_num − 1, phase error φ_theory − φ_num (degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..params import ParameterError
from .ehd import force_torque, force_torque_leading_order, length_scale

__all__ = [
    "TABLE1",
    "K1",
    "Case",
    "predicted_amplitudes",
    "predicted_series",
    "harmonic_fit",
    "default_schedule",
    "validate_case",
    "validate_cases",
    "plot_validation",
]

#: Table 1 of the paper: case → (Θ̃, δ, σ_i, μ̄).
TABLE1 = {
    1: (1e-3, 0.3, 0.2, 1e3),
    2: (0.1, 0.3, 0.2, 1e3),
    3: (1e-3, 0.8, 0.2, 1e3),
    4: (1e-3, 0.3, 2.0, 1e3),
    5: (1e-3, 0.3, 0.2, 1e2),
    6: (1e-3, 0.3, 0.2, 1e4),
}

#: First root of 1 + cos k cosh k = 0 (clamped–free beam).
K1 = 1.8751040687119611

QUANTITIES = ("F_z", "torque_V")
FORMULAS = ("full", "leading-order")


@dataclass(frozen=True)
class Case:
    """One prescribed-oscillation case: θ' = amplitude·sin(sigma_i t), arc radius delta, μ̄ = mu."""

    amplitude: float
    delta: float
    sigma_i: float
    mu: float
    eps: float = 0.01
    label: str = ""

    @classmethod
    def table1(cls, k: int) -> Case:
        if k not in TABLE1:
            raise ParameterError(f"case must be one of 1..6 (Table 1), got {k!r}")
        return cls(*TABLE1[k], label=f"case {k}")

    @property
    def L(self) -> float:
        """𝓛 = [μ̄σ_i/(−1−2 log ε)]^{1/4} (eq. mL)."""
        return float(length_scale(self.mu, self.sigma_i, self.eps))

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.sigma_i

    @property
    def decay_rate(self) -> float:
        """λ₁ = |c|k₁⁴/μ̄, decay rate of the slowest free mode."""
        return -(1.0 + 2.0 * math.log(self.eps)) * K1**4 / self.mu


def predicted_amplitudes(case: Case, formula: str = "full") -> dict[str, complex]:
    """Complex amplitudes C (signal = Re(C e^{iσ_i t})) of F_z and Γ_x|_V for θ' = Θ̃ sin σ_i t."""
    if formula == "full":
        F, GV, _ = force_torque(case.L, case.delta, 0.0, "full")
    elif formula == "leading-order":
        F, GV, _ = force_torque_leading_order(case.L, case.delta, 0.0)
    else:
        raise ParameterError(f"formula must be one of {', '.join(FORMULAS)}, got {formula!r}")
    k = -1j * case.amplitude
    return {"F_z": complex(k * F), "torque_V": complex(k * GV)}


def predicted_series(case: Case, t, formula: str = "full") -> dict[str, np.ndarray]:
    """Real time series of F_z and Γ_x|_V predicted by a formula at times t."""
    e = np.exp(1j * case.sigma_i * np.asarray(t, float))
    return {k: np.real(C * e) for k, C in predicted_amplitudes(case, formula).items()}


def amplitude_phase(C: complex) -> tuple[float, float]:
    """(A, φ in degrees) of Re(C e^{iσt}) = A sin(σt + φ)."""
    return abs(C), math.degrees(np.angle(1j * C))


def harmonic_fit(t, y, sigma_i: float, t_start: float, t_stop: float | None = None,
                 decay_rate: float | None = None) -> complex:
    """Complex amplitude C of y ≈ Re(C e^{iσ_i t}) [+ b e^{−λ(t − t_start)}] by least squares on
    the samples with t_start ≤ t ≤ t_stop (default: the last sample)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    t_stop = t[-1] if t_stop is None else t_stop
    m = (t >= t_start - 1e-9) & (t <= t_stop + 1e-9)
    if m.sum() < 8:
        raise ParameterError(f"harmonic_fit needs at least 8 samples in [{t_start:g}, {t_stop:g}]")
    cols = [np.cos(sigma_i * t[m]), -np.sin(sigma_i * t[m])]
    if decay_rate is not None:
        cols.append(np.exp(-decay_rate * (t[m] - t_start)))
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), y[m], rcond=None)
    return complex(coef[0], coef[1])


def default_schedule(case: Case, fit_periods: int = 2) -> tuple[float, float]:
    """(t_fit_start, t_end): settle for max(1 period, 2/λ₁) rounded up to whole periods, then fit
    over ``fit_periods`` whole periods."""
    P = case.period
    settle = math.ceil(max(P, 2.0 / case.decay_rate) / P - 1e-9) * P
    return settle, settle + fit_periods * P


@dataclass
class CaseResult:
    """Fitted and predicted amplitudes/phases of one case (see :meth:`to_dict`)."""

    case: Case
    n: int
    dt: float
    t_fit: tuple[float, float]
    numerical: dict[str, complex]
    predicted: dict[str, dict[str, complex]]
    wall_time_s: float
    status: str
    dataset: object = field(default=None, repr=False)

    def errors(self, quantity: str, formula: str) -> tuple[float, float]:
        """(amplitude error A_th/A_num − 1, phase error φ_th − φ_num in degrees)."""
        Cn = self.numerical[quantity]
        Ct = self.predicted[formula][quantity]
        return abs(Ct) / abs(Cn) - 1.0, math.degrees(np.angle(Ct / Cn))

    def to_dict(self) -> dict:
        c = self.case
        out = {
            "case": c.label, "amplitude": c.amplitude, "delta": c.delta, "sigma_i": c.sigma_i,
            "mu": c.mu, "eps": c.eps, "L": c.L, "n": self.n, "dt": self.dt,
            "t_fit_start": self.t_fit[0], "t_end": self.t_fit[1], "status": self.status,
            "wall_time_s": self.wall_time_s,
        }
        for q in QUANTITIES:
            A, ph = amplitude_phase(self.numerical[q])
            d = {"numerical": {"amplitude": A, "phase_deg": ph}}
            for f in FORMULAS:
                At, pt = amplitude_phase(self.predicted[f][q])
                ea, ep = self.errors(q, f)
                d[f] = {"amplitude": At, "phase_deg": pt, "amplitude_error": ea, "phase_error_deg": ep}
            out[q] = d
        return out

    def rows(self) -> list[dict]:
        """Flat table rows: one per quantity."""
        out = []
        for q in QUANTITIES:
            A, ph = amplitude_phase(self.numerical[q])
            row = {"case": self.case.label, "L": round(self.case.L, 3), "quantity": q,
                   "A_num": A, "phase_num": ph}
            for f, tag in (("full", "full"), ("leading-order", "lead")):
                ea, ep = self.errors(q, f)
                row[f"dA_{tag}_%"] = 100.0 * ea
                row[f"dphi_{tag}_deg"] = ep
            out.append(row)
        return out


def validate_case(case: Case | int, *, n: int = 201, dt: float = 5e-3, fit_periods: int = 2,
                  t_fit_start: float | None = None, t_end: float | None = None,
                  beta_p: float = 100.0, keep_dataset: bool = False) -> CaseResult:
    """Simulate one case and compare its fitted F_z, Γ_x|_V with both formulas."""
    from ..numerics.prescribed import run_prescribed

    if isinstance(case, (int, np.integer)) and not isinstance(case, bool):
        case = Case.table1(int(case))
    if not isinstance(case, Case):
        raise ParameterError(f"case must be a Table 1 number 1..6 or a Case, got {case!r}")
    t0, t1 = default_schedule(case, fit_periods)
    t0 = t0 if t_fit_start is None else float(t_fit_start)
    t1 = t1 if t_end is None else float(t_end)
    if not 0.0 <= t0 < t1:
        raise ParameterError(f"need 0 <= t_fit_start < t_end, got {t0:g}, {t1:g}")
    ds = run_prescribed(case.delta, case.amplitude, case.sigma_i, case.mu, n=n, dt=dt, t_end=t1,
                        eps=case.eps, beta_p=beta_p).dataset
    if ds.attrs["status"] != "completed":
        raise RuntimeError(f"{case.label}: simulation {ds.attrs['status']}: {ds.attrs['message']}")
    t = ds["t"].values
    num = {q: harmonic_fit(t, ds[q].values, case.sigma_i, t0, t1, case.decay_rate) for q in QUANTITIES}
    pred = {f: predicted_amplitudes(case, f) for f in FORMULAS}
    return CaseResult(case, int(n), float(dt), (t0, t1), num, pred, float(ds.attrs["wall_time_s"]),
                      ds.attrs["status"], ds if keep_dataset else None)


def validate_cases(cases=(1, 2, 3, 4, 5, 6), **kwargs) -> list[CaseResult]:
    """:func:`validate_case` for several cases (same numerics)."""
    return [validate_case(c, **kwargs) for c in cases]


def plot_validation(results: list[CaseResult], directory: str | Path, *, periods: float = 2.0) -> list[Path]:
    """Figures like Figs. 11 (F_z) and 12 (Γ_x|_V): one panel per case over the last ``periods``
    periods; numerical solid, full formula dashed, leading order dot-dashed. Needs results made with
    ``keep_dataset=True``. Returns the two PNG paths."""
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    names = {"F_z": ("fig11_force.png", r"$F_z$"), "torque_V": ("fig12_torque.png", r"$\Gamma_x|_V$")}
    paths = []
    ncol = 3 if len(results) > 1 else 1
    nrow = math.ceil(len(results) / ncol)
    for q, (fname, ylabel) in names.items():
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.0 * nrow), squeeze=False)
        for ax, res in zip(axes.ravel(), results):
            if res.dataset is None:
                raise ParameterError("plot_validation needs results made with keep_dataset=True")
            c = res.case
            t = res.dataset["t"].values
            m = t >= t[-1] - periods * c.period - 1e-9
            ts = t[m]
            ax.plot(ts, res.dataset[q].values[m], "k-", lw=1.6, label="numerical")
            ax.plot(ts, predicted_series(c, ts, "full")[q], "r--", lw=1.3, label="full")
            ax.plot(ts, predicted_series(c, ts, "leading-order")[q], "b-.", lw=1.3, label="leading order")
            ax.set_title(f"{c.label}: $\\tilde\\Theta$={c.amplitude:g}, $\\delta$={c.delta:g}, "
                         f"$\\sigma_i$={c.sigma_i:g}, $\\bar\\mu$={c.mu:g} ($\\mathcal{{L}}$={c.L:.2f})",
                         fontsize=8)
            ax.set_xlabel("t")
            ax.set_ylabel(ylabel)
        for ax in axes.ravel()[len(results):]:
            ax.set_visible(False)
        axes.ravel()[0].legend(fontsize=7, loc="best")
        fig.tight_layout()
        p = directory / fname
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths
