"""Peer comparison with PyElastica on the prescribed-oscillation problem of Table 1, case 1 (paper §4.2).

Both codes rock the clamped end of the filament on an arc of radius δ = 0.3 about a pivot V with
θ'(t) = Θ̃ sin(σ_i t), Θ̃ = 1e-3, σ_i = 0.2, μ̄ = 1e3, ε = 0.01, run three periods from a straight
filament at rest, and fit the base force F_z over the last period exactly as
:mod:`elastoquincke.theory.validation` does (least squares on cos, sin at σ_i and the slowest free-mode
decay). The error is that of each code against the analytic full formula eq. force-torque-full:
|F_z| amplitude numerical/theory − 1.

**Accuracy target: 2 % on the F_z amplitude.** Each code is run at a coarse and at a finer setting; the
wall-time ratio is taken between the cheapest setting of each code that meets the target.

PyElastica model (dimensionless: length L, bending stiffness EI = 1, time τ_s, as in the paper):

* Cosserat rod, ``n_elem`` elements, base radius r = 0.02 (EA/EI = 4/r² = 1e4, GA ≈ EA/3, stretch
  strains here ~1e-10), Young's modulus E = 1/(πr⁴/4).
* Drag from eq. local, 8πμ r_t = c(I + r_s r_s)·f: the fluid force per unit length on the filament is
  −ζ⊥v⊥ − ζ∥v∥ with ζ⊥ = μ̄/|c| and ζ∥ = μ̄/(2|c|) in these units (c = 1 + 2 log ε), applied at the
  nodes with their Voronoi lengths and the node tangent.
* PyElastica rods have inertia: the mass per length m is chosen so that the inertial time
  τ_m = m/ζ⊥ = 0.05 (σ_i τ_m = 0.01; the measured effect on the amplitude is ~0.1 %).
* Clamp: a constraint that sets node 0 to V + δ e_r(θ') and the director of element 0 to the rotation of
  the rest director by θ' about e_x (and their rates) every stage.
* Base force: the lab-frame contact force Qᵀn/e of the first two elements extrapolated linearly to
  s = 0 (the force of the rod on its first node, i.e. on the clamp).
* PositionVerlet with dt = 0.8·min(Δs/√(EA/m), 1/ω_sr), ω_sr = (2/r)√(α_c GA/m) the shear–rotation
  frequency of one element: 80 % of the two explicit limits (measured: n_elem = 80 is stable at
  dt = 2.8e-4 and blows up at 3.1e-4; n_elem = 40 stable at 4.5e-4, blows up at 5e-4).

Timing: in-process, the stepping loop only (elastoquincke: ``Result.wall_time`` of
:func:`~elastoquincke.numerics.prescribed.run_prescribed`, its compiled ``FastPrescribedStepper``;
PyElastica: the loop of ``stepper.step`` calls and the F_z samples), after one untimed warm-up of each
code (numba kernels loaded from the on-disk cache or compiled; the seconds are printed); the median of
``--repeat`` runs (default 3) of each setting.

Run: ``python benchmarks/peer_pyelastica.py`` (about 3–5 minutes with 3 repeats; ``--more`` adds finer
settings, ``--numpy`` also times elastoquincke's NumPy stepper at N = 21).
PyElastica is a benchmark-only dependency (``pip install -e .[bench]``); without it the script says so
and exits 0.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from elastoquincke.numerics.prescribed import run_prescribed
from elastoquincke.theory.validation import Case, harmonic_fit, predicted_amplitudes

CASE = Case.table1(1)
TARGET = 0.02
SAMPLE = 0.05  # sampling interval of F_z (both codes)
T_END = 3.0 * CASE.period
FIT = (2.0 * CASE.period, 3.0 * CASE.period)


def amplitude_error(t, F) -> tuple[float, float]:
    """(amplitude error numerical/theory − 1, phase error numerical − theory in degrees)."""
    C = harmonic_fit(t, F, CASE.sigma_i, FIT[0], FIT[1], CASE.decay_rate)
    pred = predicted_amplitudes(CASE, "full")["F_z"]
    return abs(C) / abs(pred) - 1.0, math.degrees(np.angle(C / pred))


def warm_up_elastoquincke() -> float:
    """Load (or compile) the numba kernels and the prescribed step once, untimed in the table; the
    seconds it took, which the run with a warm on-disk cache spends once per process."""
    w0 = time.perf_counter()
    run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, n=11, dt=5e-3, t_end=0.05,
                   eps=CASE.eps)
    return time.perf_counter() - w0


def run_elastoquincke(n: int, dt: float, backend: str | None = None) -> dict:
    """One run; wall time of the stepping loop (``Result.wall_time``) and CPU time of the call."""
    c0 = time.process_time()
    res = run_prescribed(CASE.delta, CASE.amplitude, CASE.sigma_i, CASE.mu, n=n, dt=dt, t_end=T_END,
                         eps=CASE.eps, save_every=SAMPLE, backend=backend)
    cpu = time.process_time() - c0
    if res.status != "completed":
        raise RuntimeError(res.message)
    ds = res.dataset
    err, ph = amplitude_error(ds["t"].values, ds["F_z"].values)
    label = "elastoquincke" + (f" ({backend})" if backend else "")
    return {"code": label, "settings": f"N={n}, dt={dt:g}", "amp_err_%": 100 * err,
            "phase_err_deg": ph, "wall_s": float(res.wall_time), "cpu_s": cpu,
            "steps": int(round(T_END / dt))}


def median_of(runs: list[dict]) -> dict:
    """The first run's row with wall and CPU time replaced by the medians over ``runs`` (the errors
    are the same in every repeat: both codes are deterministic)."""
    row = dict(runs[0])
    for k in ("wall_s", "cpu_s"):
        row[k] = float(np.median([r[k] for r in runs]))
    row["wall_range"] = f"{min(r['wall_s'] for r in runs):.2f}-{max(r['wall_s'] for r in runs):.2f}"
    row["repeats"] = len(runs)
    return row


def run_pyelastica(n_elem: int, dt: float | None = None, *, tau_m: float = 0.05, radius: float = 0.02,
                   t_end: float = T_END) -> dict:
    import elastica as ea
    from elastica.timestepper.symplectic_steppers import PositionVerlet

    th, d, sg, mu = CASE.amplitude, CASE.delta, CASE.sigma_i, CASE.mu
    absc = -(1.0 + 2.0 * math.log(CASE.eps))
    zeta_perp, zeta_par = mu / absc, mu / (2.0 * absc)
    m = tau_m * zeta_perp  # mass per unit length
    area = math.pi * radius**2
    E = 1.0 / (math.pi * radius**4 / 4.0)  # EI = 1
    if dt is None:
        # 80 % of the smaller of the two explicit limits: the stretching wave over one element,
        # ds/sqrt(EA/m), and the shear-rotation oscillation of one element, 1/omega with
        # omega = (2/r) sqrt(alpha_c G A/m) (rotational inertia m r^2/4, alpha_c = 27/28, G = E/3)
        c_s = math.sqrt(E * area / m)
        omega_sr = (2.0 / radius) * math.sqrt((27.0 / 28.0) * (E / 3.0) * area / m)
        dt = 0.8 * min(1.0 / (n_elem * c_s), 1.0 / omega_sr)

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing):
        pass

    sim = Sim()
    rod = ea.CosseratRod.straight_rod(
        n_elem, np.array([0.0, d, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]),
        1.0, radius, m / area, youngs_modulus=E)
    sim.append(rod)
    Q0 = rod.director_collection[..., 0].copy()

    def rot_x(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])

    class ArcClamp(ea.ConstraintBase):
        """Node 0 on the arc V + δ e_r(θ'), director 0 rotated by θ' about e_x (radial tangent)."""

        def constrain_values(self, system, time):
            a = th * math.sin(sg * time)
            system.position_collection[:, 0] = d * np.array([0.0, math.cos(a), math.sin(a)])
            system.director_collection[..., 0] = Q0 @ rot_x(a).T

        def constrain_rates(self, system, time):
            a = th * math.sin(sg * time)
            w = th * sg * math.cos(sg * time)
            system.velocity_collection[:, 0] = d * w * np.array([0.0, -math.sin(a), math.cos(a)])
            system.omega_collection[:, 0] = system.director_collection[..., 0] @ np.array([w, 0.0, 0.0])

    class LocalSBTDrag(ea.NoForces):
        """−ζ⊥v⊥ − ζ∥v∥ per unit length (eq. local), lumped on the nodes."""

        def apply_forces(self, system, time=0.0):
            v = system.velocity_collection
            tan = system.tangents
            tn = np.empty_like(v)
            tn[:, 1:-1] = 0.5 * (tan[:, 1:] + tan[:, :-1])
            tn[:, 0], tn[:, -1] = tan[:, 0], tan[:, -1]
            tn /= np.linalg.norm(tn, axis=0)
            vpar = np.sum(v * tn, axis=0) * tn
            dl = np.zeros(v.shape[1])
            dl[:-1] += 0.5 * system.lengths
            dl[1:] += 0.5 * system.lengths
            system.external_forces -= (zeta_perp * (v - vpar) + zeta_par * vpar) * dl

    sim.constrain(rod).using(ArcClamp, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.add_forcing_to(rod).using(LocalSBTDrag)
    sim.finalize()
    stepper = PositionVerlet()

    def base_force_z() -> float:
        rod.compute_internal_forces_and_torques(np.float64(0.0))
        n_lab = np.einsum("jik,jk->ik", rod.director_collection[..., :2], rod.internal_stress[:, :2])
        n_lab /= rod.dilatation[:2]
        return float(1.5 * n_lab[2, 0] - 0.5 * n_lab[2, 1])

    n_steps = int(round(t_end / dt))
    every = max(1, int(round(SAMPLE / dt)))
    ts, Fs = [0.0], [0.0]
    t = np.float64(0.0)
    w0, c0 = time.perf_counter(), time.process_time()
    for k in range(n_steps):
        t = stepper.step(sim, t, dt)
        if (k + 1) % every == 0:
            ts.append(float(t))
            Fs.append(base_force_z())
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    if not np.all(np.isfinite(Fs)):
        raise RuntimeError(f"PyElastica run n_elem={n_elem}, dt={dt:g} blew up")
    if t_end < FIT[1]:  # warm-up call
        return {"wall_s": wall}
    err, ph = amplitude_error(np.array(ts), np.array(Fs))
    return {"code": "PyElastica", "settings": f"n_elem={n_elem}, dt={dt:.3g}, tau_m={tau_m:g}, r={radius:g}",
            "amp_err_%": 100 * err, "phase_err_deg": ph, "wall_s": wall, "cpu_s": cpu,
            "max_stretch": float(np.max(np.abs(rod.dilatation - 1.0))), "steps": n_steps}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--more", action="store_true", help="also run finer settings (several minutes)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each setting; the table gives the median wall and CPU time (default 3)")
    ap.add_argument("--numpy", action="store_true",
                    help="also time elastoquincke's NumPy/SciPy stepper (backend='numpy') at N = 21")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {args.repeat}")
    try:
        import elastica  # noqa: F401
    except ImportError:
        print("pyelastica is not installed: this benchmark is skipped "
              "(install the benchmark extra: pip install -e '.[bench]')")
        return
    from elastoquincke.numerics.fast import compile_time

    print(f"Table 1 case 1: Theta={CASE.amplitude:g}, delta={CASE.delta:g}, sigma_i={CASE.sigma_i:g}, "
          f"mu={CASE.mu:g}, L={CASE.L:.3f}; t_end = 3 periods = {T_END:.2f}, fit over the last period")
    print(f"target: |F_z| amplitude within {100 * TARGET:g} % of eq. force-torque-full; "
          f"in-process times, median of {args.repeat} runs of each setting\n")
    warm = warm_up_elastoquincke()
    print(f"elastoquincke kernels ready in {warm:.2f} s in this process (load_kernels: "
          f"{compile_time() or float('nan'):.2f} s; from numba's on-disk cache when it is warm, "
          "else a compilation), not in the table")
    w0 = time.perf_counter()
    run_pyelastica(10, t_end=0.05)  # numba compilation, not timed
    print(f"PyElastica warm-up (its numba compilation) {time.perf_counter() - w0:.2f} s, not in the table\n")
    rows = []
    ours = [(16, 5e-3), (21, 5e-3), (51, 5e-3)] + ([(101, 5e-3)] if args.more else [])
    for n, dt in ours:
        rows.append(median_of([run_elastoquincke(n, dt) for _ in range(args.repeat)]))
    if args.numpy:
        rows.append(median_of([run_elastoquincke(21, 5e-3, "numpy") for _ in range(args.repeat)]))
    theirs = [40, 80] + ([160] if args.more else [])
    for ne in theirs:
        rows.append(median_of([run_pyelastica(ne) for _ in range(args.repeat)]))
    cols = ["code", "settings", "steps", "amp_err_%", "phase_err_deg", "wall_s", "wall_range", "cpu_s",
            "us_per_step"]
    for r in rows:
        r["us_per_step"] = 1e6 * r["wall_s"] / r["steps"]
    fmt = {"amp_err_%": "{:+.3f}", "phase_err_deg": "{:+.3f}", "wall_s": "{:.3f}", "cpu_s": "{:.3f}",
           "us_per_step": "{:.1f}"}
    cells = [[fmt.get(c, "{}").format(r[c]) for c in cols] + ["yes" if abs(r["amp_err_%"]) <= 100 * TARGET
                                                              else "no"] for r in rows]
    head = cols + ["meets target"]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(head)]
    print("  ".join(h.ljust(w) for h, w in zip(head, widths)))
    for c in cells:
        print("  ".join(v.ljust(w) for v, w in zip(c, widths)))

    def cheapest(code):
        ok = [r for r in rows if r["code"] == code and abs(r["amp_err_%"]) <= 100 * TARGET]
        return min(ok, key=lambda r: r["wall_s"]) if ok else None

    a, b = cheapest("elastoquincke"), cheapest("PyElastica")
    if a and b:
        print(f"\nwall-time ratio PyElastica / elastoquincke at the {100 * TARGET:g} % target: "
              f"{b['wall_s'] / a['wall_s']:.1f} ({b['settings']}: {b['wall_s']:.2f} s vs "
              f"{a['settings']}: {a['wall_s']:.3f} s); CPU-time ratio {b['cpu_s'] / a['cpu_s']:.1f}")
    else:
        print("\nno wall-time ratio: a code did not reach the target at the settings run")


if __name__ == "__main__":
    main()
