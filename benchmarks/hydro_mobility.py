"""Tables of the RPY blob model of hydrodynamic interactions (docs/hydrodynamics.md).

Prints (1) the two-sphere error against the exact Stimson–Jeffery result and the Batchelor far field,
(2) the straight filament's resistances against slender-body theory and their convergence in N,
(3) Ē_cri^rod with and without interactions beside Appendix C, (3b) the same resistance for frozen
bent filaments, and (4) the cost of one mobility
evaluation (assemble the dense grand mobility + Cholesky factorisation + one solve) at N = 101, 201,
401 against the local drag, CPU time per call, minimum over repeats.

Run: ``OMP_NUM_THREADS=1 python benchmarks/hydro_mobility.py`` (about 20 s; one BLAS thread, since the
dense factorisation oversubscribes a shared 2-core machine otherwise). ``--only cost`` for (4) alone.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from elastoquincke.physics import hydro
from elastoquincke.theory import rigid_rod

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_hydro import (  # noqa: E402
    _arc,
    _filament_extrapolated,
    _pair,
    _rpy_sedimenting_pair,
    _sbt,
    stimson_jeffery,
)


def pairs() -> None:
    print("two equal spheres sedimenting along their line of centres: drag factor F/(6πμaU)")
    print(f"{'gap (ρ−2)':>10} {'exact SJ':>10} {'RPY':>10} {'RPY err':>9}")
    for rho in (2.01, 2.1, 2.5, 3.0, 4.0, 6.0, 10.0):
        ex, rp = stimson_jeffery(rho), _rpy_sedimenting_pair(rho)
        print(f"{rho - 2:>10.2f} {ex:>10.5f} {rp:>10.5f} {rp / ex - 1:>+9.2%}")
    print("\nunequal spheres, RPY x11a error = Batchelor's 60λ³/((1+λ)⁴s⁴) term (first missed order)")
    print(f"{'s':>6} " + " ".join(f"{'λ=' + str(lam):>10}" for lam in (0.04, 0.25, 1.0, 4.0, 27.0)))
    for s in (2.05, 2.5, 3.0, 4.0, 6.0, 10.0):
        row = [1 - _pair(lam, s)["xa11"] + 60 * lam**3 / ((1 + lam) ** 4 * s**4)
               for lam in (0.04, 0.25, 1.0, 4.0, 27.0)]
        print(f"{s:>6.2f} " + " ".join(f"{v:>10.2e}" for v in row))


def filament() -> None:
    print("\nstraight filament, ε = 0.01: resistances (μ = L = 1) and convergence in N")
    print(f"{'N':>6} {'ξ_∥':>10} {'ξ_⊥':>10} {'ξ_rot':>10}")
    for n in (51, 101, 201, 401, 801, 1601):
        print(f"{n:>6} " + " ".join(f"{v:>10.6f}" for v in hydro.filament_resistances(n, 0.01)))
    print("against two-term SBT (cylinder radius εL), Richardson in h/a_f:")
    c = 1 + 2 * math.log(0.01)
    print("  local drag (paper)  " + " ".join(
        f"{v:>10.6f}" for v in (-4 * math.pi / c, -8 * math.pi / c, -8 * math.pi / (12 * c))))
    for eps in (1e-2, 1e-3):
        v, ref = _filament_extrapolated(eps), _sbt(eps)
        print(f"  ε={eps:g}: RPY " + " ".join(f"{x:>10.6f}" for x in v) + "   SBT " + " ".join(
            f"{x:>10.6f}" for x in ref) + "   diff " + " ".join(f"{x:+.2%}" for x in v / ref - 1))


def rod() -> None:
    print("\nsphere + rigid rod (ε = 0.01): Ē_cri^rod")
    print(f"{'α':>5} {'App. C':>8} {'RPY full':>9} {'rod RPY, no coupling':>21} {'local + coupling':>17}")
    for alpha in (0.1, 0.3, 0.5, 0.7, 0.9):
        v = [hydro.rod_critical_field(alpha, 0.01, n) for n in (401, 801)]
        full = v[1] + (v[1] - v[0]) / 3.0
        nc = hydro.rod_critical_field(alpha, 0.01, 401, coupling=False)
        lc = hydro.rod_critical_field(alpha, 0.01, 401, filament="local")
        print(f"{alpha:>5} {rigid_rod.critical_field(alpha, 0.01):>8.4f} {full:>9.4f} {nc:>21.4f} "
              f"{lc:>17.4f}")


def bent() -> None:
    print("\nsphere (α = 0.3) + frozen filament bent into an arc of turning angle θ (ε = 0.01):")
    print("force-free rotational resistance about P / 8πμα³, Richardson from N = 201, 401")
    print(f"{'θ':>6} {'local':>8} {'RPY full':>9} {'ratio':>7} {'rod only':>9} {'coupling only':>14}")
    for theta in (1e-9, math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi):
        vals = []
        for n in (201, 401):
            r, t = _arc(n, 0.3, theta)
            body = hydro.sphere_and_filament(np.zeros(3), 0.3, r, t, 0.01)
            vals.append(np.array([hydro.rotational_resistance(body, 0.01, **kw) for kw in (
                {"filament": "local", "coupling": False}, {}, {"coupling": False}, {"filament": "local"})]))
        v = vals[1] + (vals[1] - vals[0]) / 3.0
        print(f"{theta:>6.3f} {v[0]:>8.4f} {v[1]:>9.4f} {v[1] / v[0]:>7.4f} {v[2]:>9.4f} {v[3]:>14.4f}")


def _cpu(fn, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def _cost_row(n: int, rng: np.random.Generator) -> str:
    body = hydro.sphere_with_rod(n, 0.3, 0.01)
    m = hydro.body_mobility(body, 1.0, 0.01)
    rhs = rng.normal(size=m.shape[0])
    fac = cho_factor(m)
    reps = 20 if n < 401 else 8
    t_as = _cpu(lambda: hydro.body_mobility(body, 1.0, 0.01), reps)
    t_mv = _cpu(lambda: m @ rhs, reps)
    t_ch = _cpu(lambda: cho_factor(m), reps)
    t_so = _cpu(lambda: cho_solve(fac, rhs), reps)
    t, w, f = body.tangents, body.weights, rng.normal(size=(n, 3))
    scale = -(1 + 2 * math.log(0.01)) / (8 * math.pi * w)

    def local_drag():
        return scale[:, None] * (f + t * np.einsum("ij,ij->i", t, f)[:, None])

    t_loc = _cpu(local_drag, 200)
    return (f"{n:>5} {t_as * 1e3:>8.2f}ms {t_mv * 1e3:>8.3f}ms {t_ch * 1e3:>8.2f}ms "
            f"{t_so * 1e3:>7.2f}ms {t_loc * 1e6:>9.1f}µs")


def cost() -> None:
    print("\ncost of one mobility evaluation (CPU, minimum over repeats)")
    print(f"{'N':>5} {'assemble':>10} {'M·F':>10} {'Cholesky':>10} {'solve':>9} {'local drag':>11}")
    rng = np.random.default_rng(0)
    for n in (101, 201, 401):
        print(_cost_row(n, rng))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=["pairs", "filament", "rod", "bent", "cost"])
    args = ap.parse_args(argv)
    for name, fn in (("pairs", pairs), ("filament", filament), ("rod", rod), ("bent", bent),
                     ("cost", cost)):
        if args.only in (None, name):
            fn()


if __name__ == "__main__":
    main()
