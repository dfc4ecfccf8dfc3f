"""Reference numbers of the test suite, each once, with its source.

A test imports the constant (``from reference import MU_CRI1_EXACT_N201``) and states its own
tolerance beside the assertion. Sources are the paper (Zhu & Stone, J. Fluid Mech.; section, table
or equation label), the project's measured tables in ``docs/`` (which say how they were computed),
or a measurement named here (command and result). A number with no source does not belong here.
"""

import math

# ---- the paper's material constants and the groups built from them -------------------------------
#: σ_p/σ_s and ε_p/ε_s of the paper's sphere and liquid (§2, the parameter values of the simulations).
R_PAPER = 2.3e-7
S_PAPER = 0.84
#: κ = (R + 2)/(S + 2), the inverse Maxwell–Wagner time in units of τ_s (eq. kappa).
KAPPA_PAPER = (R_PAPER + 2.0) / (S_PAPER + 2.0)
#: Ω_QR = κ √(Ē² − 1) at Ē = 1.5 (eq. non_omega_QR): 0.78735 (0.787 to 3 decimals, as in §3).
OMEGA_QR_E15 = KAPPA_PAPER * math.sqrt(1.5**2 - 1.0)

# ---- full model, Ē = 1.5, α = 0.3 -----------------------------------------------------------------
#: μ̄_cri1, exact stability of the discretised model at N = 201 (docs/stability.md, table
#: "μ̄_cri1(Ē, α), exact method": 623.752; `elastoquincke critical --model exact` prints it).
MU_CRI1_EXACT_N201 = 623.75
#: μ̄_cri1 of the finite-filament LSA (theory.dispersion, model "full"); equals the N → ∞
#: extrapolation 623.649 of the exact method (docs/stability.md, same table, "extrap." column).
MU_CRI1_FULL_LSA = 623.65
#: μ̄_cri1 of the paper's leading-order LSA, eq. hsig (docs/stability.md, same table, last column).
MU_CRI1_LEADING_ORDER = 453.617
#: Fold μ̄_sn of the spinning branch at N = 31 (DAE continuation; docs/stability.md §3 "Spinning
#: branch" table: N = 31 → 1420.48, Ω = 0.2520 at the fold). A coarse-grid value for fast tests;
#: the converged fold is ≈ 1012.
SPINNING_FOLD_MU_N31 = 1420.48
#: |Ω| of the spinning state at μ̄ = 2000, N = 201, Δt = 5e-3: the simulator's fixed point
#: 0.5386472 (docs/stability.md §3, "Against the simulator"; docs/simulator.md table).
SPIN_OMEGA_MU2000_N201 = 0.5386
#: σ_r of the μ̄ = 600 run (N = 51, Δt = 5e-3, t_end = 300, eq. bp_perturb start), fitted by
#: analysis.fit_growth_rate: measured −0.011137 ± 1.2e-9 over t = 17.8 … 291 (31 peaks); the same
#: run at N = 201 gives −0.010480 (issue 10, "a decaying run is called undecided").
SIGMA_R_MU600_N51 = -0.01114
#: Limit cycle at μ̄ = 825, N = 51, Δt = 5e-3 (default bdf2, eq. bp_perturb start), full run to
#: t_end = 800 summarised by analysis.summarize: period 27.642306, Ω^mag 0.3181051 (converged over
#: 5 periods, spreads 7.5e-6). μ̄_cri1 = 625.26 and μ̄_cri2 ≈ 1118.5 at N = 51 (docs/stability.md).
PERIOD_MU825_N51 = 27.642306
AMPLITUDE_MU825_N51 = 0.3181051
#: |Ω| of the spinning state at μ̄ = 2000, N = 51, Δt = 5e-3: full run to t_end = 300 summarised by
#: analysis.summarize, 0.4874618 (relative variation 1.6e-9 over the last 10 %).
SPIN_OMEGA_MU2000_N51 = 0.4874618

# ---- rigid rod (Appendix C) -----------------------------------------------------------------------
#: Ē_cri^rod at α = 0.3, Appendix C table.
E_CRI_ROD_ALPHA03 = 1.803

# ---- two-rod minimal model (§5), Ē = 1.5, α = 0.3 -------------------------------------------------
#: μ̆_cri1 (Hopf), closed form of the corrected eq. sigma_linker (docs/minimal.md: 2514.2685,
#: σ_i = 0.186097; the paper gives ≈ 2513).
MINIMAL_MU_CRI1 = 2514.2685
#: μ̆_cri2 (wiggling → spinning), bisection over simulations (docs/minimal.md: 4394.02 ± 0.01; the
#: paper gives ≈ 4300).
MINIMAL_MU_CRI2 = 4394.02
#: Period of the μ̆ = 3000 limit cycle: simulate_minimal(μ̆ = 3000, t_end = 4000, default DOP853
#: rtol/atol) measured 45.071617 (analysis.summarize, last 5 periods) and 45.071617
#: (minimal.cycle_metrics, zero crossings of θ₁ over the last 25 %).
MINIMAL_PERIOD_MU3000 = 45.0716
