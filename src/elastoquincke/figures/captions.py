"""The paper's figures, their captions (quoted from the LaTeX source, symbols written out) and the
numbers the paper quotes, which :mod:`elastoquincke.figures.reproduce` sets beside ours."""

from __future__ import annotations

import dataclasses

__all__ = ["FIGURES", "EXTRA_FIGURES", "ALL_FIGURES", "CAPTIONS", "EXTRA_CAPTIONS", "THREE_D_TEXT",
           "HYDRO_TEXT", "PAPER_NUMBERS", "Number"]

#: The paper's figures this package regenerates.
FIGURES = (3, 4, 5, 6, 7, 8, 9, 13, 14, 16)
#: Figures beyond the paper (named, not numbered): ``"3d"``, the three-dimensional model (issue 13);
#: ``"hydro"``, the paper's numbers with and without hydrodynamic interactions (issue 14).
EXTRA_FIGURES = ("3d", "hydro")
#: Every figure ``reproduce`` draws, the paper's first.
ALL_FIGURES = FIGURES + EXTRA_FIGURES


@dataclasses.dataclass
class Number:
    """A number the paper quotes, next to ours."""

    figure: str
    quantity: str
    paper: str
    ours: str
    note: str = ""

    def to_dict(self) -> dict[str, str]:
        return dataclasses.asdict(self)


CAPTIONS: dict[int, str] = {
    3: "μ̄-dependent time evolution of the rotational velocity Ω̄(t̄) for (a) μ̄=600, (b) μ̄=635 and (c) "
    "μ̄=2000 when Ē = 1.5. Their corresponding equilibrium configurations are stationary, undulating and "
    "steady spinning, respectively. Note that Ω̄ at t̄=0 is not necessarily zero because the induced dipole "
    "P̄ is slightly perturbed at t̄=0, see equation (eq. bp_perturb); moreover, (a) and (b) have "
    "strikingly different "
    "scales for Ω̄.",
    4: "(a) Highlighted cyan domain of figure 3b indicating the initial rapidly growing period of Ω̄(t̄), for "
    "μ̄=635 and Ē = 1.5. The red curve denotes the local peak Ω̄^lpk, and the inset of (a) shows the linear "
    "dependence of log Ω̄^lpk on t̄. (b) Highlighted green domain of figure 3b corresponding to the "
    "time-periodic response of Ω̄(t̄), where consecutive time instants t̄_i (i=1,...,6) within a period are "
    "marked. (c) Particle-filament configurations at t̄_i. (d) Trajectory of the particle centre within "
    "t̄ ∈ [0, 1940].",
    5: "Time evolution of the rotational velocity Ω̄(t̄) when Ē = 1.5 for (a) μ̄=825 and (b) μ̄=1000.",
    6: "Amplitude Ω̄^mag of the rotational velocity as a function μ̄ for (a) Ē=1.2, (b) 1.5 and (c) 1.7. The "
    "three μ̄-dependent regimes, stationary (dashed lines), undulating (triangles) and steady spinning "
    "(diamonds) of the composite object are separated by two thresholds μ̄_cri1 and μ̄_cri2. (d), (e) and "
    "(f) show the linear variation of (Ω̄^mag)² in μ̄ in close proximity to μ̄_cri1 for Ē=1.2, 1.5 and 1.7, "
    "respectively.",
    7: "(a) Trajectory of the particle centre for μ̄=635, when Ē=1.5. The dashed arrow indicates how the "
    "effective translational velocity 𝒰 is quantified. (b) 𝒰 versus μ̄ ∈ (μ̄_cri1, μ̄_cri2) when Ē=1.5, 𝒰 "
    "reaches an optimal value 𝒰_opt ≈ 6×10⁻³ at μ̄ = μ̄_opt ≈ 825. (c) The optimal EEV number μ̄_opt when "
    "the composite object attains the maximum effective translational velocity 𝒰_opt; μ̄_opt and 𝒰_opt are "
    "plotted versus the field strength Ē.",
    8: "Amplitude Ω̄^mag of the rotational velocity versus Ē for three EEV numbers μ̄=500, 2000 and 8000. "
    "Ē_cri1 (green star) and Ē_cri2 (magenta star) indicate where the Hopf and secondary bifurcations "
    "occur, respectively. The solid curve corresponds to the original QR rotational velocity, Ω̄_QR (see "
    "equation (eq. non_omega_QR)) and the hollow square denotes Ē=1, the occurrence of the pitchfork "
    "bifurcation.",
    9: "(a) Time evolution of the elastic Γ̄ˣ^{f→p} (solid), electric Γ̄ˣ^{elec} (dashed), hydrodynamic "
    "Γ̄ˣ^{hydro} (dot-dashed) and total Γ̄ˣ^{total} (straight solid) torque (x-component) on the particle "
    "with respect to its centre, where μ̄=635 and Ē=1.5. (b) Close-up view of the time-periodic state. "
    "Shaded regions indicate when the elastic Γ̄ˣ^{f→p} and hydrodynamic Γ̄ˣ^{hydro} torques have "
    "opposite signs.",
    13: "The real σ_r and imaginary σ_i part of the complex growth rate σ = σ_r + iσ_i versus μ̄ for two "
    "electric fields (a) Ē=1.15 and (b) Ē=1.5, where the size ratio α=0.3. Theoretical (LSA) and "
    "numerical predictions are denoted by red curves and blue symbols, respectively. The intersection of "
    "σ_r(μ̄) with σ=0 gives the critical EEV value μ̄_cri1 (indicated by diamonds and pentagrams for "
    "theoretical and numerical results, respectively) corresponding to the onset of instability.",
    14: "The LSA (hollow symbols) and numerical (filled symbols) predictions of the critical EEV number "
    "μ̄_cri1 (versus Ē) at which instability occurs through a Hopf bifurcation, for size ratios α=0.2 "
    "(circles), 0.3 (squares), 0.4 (diamonds) and 0.5 (triangles).",
    16: "(a) Numerical results of the rotational velocity magnitudes of the minimal model versus μ̆ by "
    "solving "
    "equations (eq. non_model_vel) and (eq. non_P_model), where (Ē,α)=(1.5, 0.3); diamonds and circles "
    "denote those of the particle "
    "and rod #2, respectively. μ̆_cri1 and μ̆_cri2 separate the three μ̆-dependent regimes: stationary, "
    "wiggling (blue) and steady spinning (red). (b) LSA (red) and numerical (blue) results of the real σ_r "
    "and imaginary σ_i parts of the complex growth rate σ versus μ̆, where (Ē,α)=(1.5,0.3). μ̆_cri0 "
    "distinguishes whether the perturbations decay monotonically when μ̆ < μ̆_cri0 or in an oscillatory "
    "manner when μ̆_cri0 < μ̆ < μ̆_cri1.",
}

#: Numbers the paper quotes (figure, quantity, value as printed).
PAPER_NUMBERS: list[tuple[str, str, str]] = [
    ("3", "Ω̄ amplitude of the periodic state, μ̄=635, Ē=1.5", "≈ 0.1"),
    ("3", "steady Ω̄ of the spinning state, μ̄=2000, Ē=1.5", "≈ −0.6"),
    ("3", "regimes at μ̄ = 600, 635, 2000", "stationary, undulating, spinning"),
    ("6b", "μ̄_cri1 at Ē=1.5", "∈ (600, 635)"),
    ("7b", "𝒰_opt at Ē=1.5", "≈ 6×10⁻³"),
    ("7b", "μ̄_opt at Ē=1.5", "≈ 825"),
    ("7c", "Ē of the largest 𝒰_opt", "≈ 1.55–1.6"),
    ("App. C", "Ē_cri^rod for α = 0.1, 0.3, 0.5, 0.7, 0.9", "5.278, 1.803, 1.348, 1.202, 1.136"),
    ("16", "μ̆_cri0 (Ē=1.5, α=0.3)", "≈ 345"),
    ("16", "μ̆_cri1 (Ē=1.5, α=0.3)", "≈ 2513"),
    ("16", "μ̆_cri2 (Ē=1.5, α=0.3)", "≈ 4300"),
]


#: Captions of the figures beyond the paper (ours, not quoted).
EXTRA_CAPTIONS: dict[str, str] = {
    "3d": "The three-dimensional model (issue 13). (a) End state of 3D simulations from a generic "
    "perturbation of the stationary state (filled symbols) and of the planar runs of the same numerics "
    "(open) over μ̄ at Ē = 1.2, 1.5, 1.7, α = 0.3, with the 3D stability results: the double Hopf point "
    "μ̄_cri1 of the 3D step map (dashed), where the axial spinning is stable (green bar) and where the "
    "unstable whirling exists (purple). (b) Leading growth rates: stationary state (in- and out-of-plane "
    "blocks coincide: a double pair), axial spinning (< 0), out-of-plane Floquet exponents of the planar "
    "beating and spinning (> 0). (c) Swimming speed of the selected 3D state beside the planar one "
    "(Fig. 7b). (d), (e) One transient run, Ē = 1.5, μ̄ = 1000: filament shapes in 3D, and |Ω|, its "
    "in-plane and out-of-plane parts and the tilt of the filament from E, with the largest Lyapunov "
    "exponent.",
    "hydro": "The paper's model (local resistive-force drag, no hydrodynamic interactions; blue) beside the "
    "RPY interaction model (Params(hydrodynamics=\"rpy\"): the filament's own nonlocal hydrodynamics and the "
    "two-way sphere–filament coupling; red), Ē = 1.5, α = 0.3, both with the paper's scheme at Δt = 5×10⁻³ "
    "on N = 101 points (the interacting step costs 1.3 ms at N = 101 and 5 ms at N = 201, against 0.016 and "
    "0.026 ms for the local one: hence N = 101, not the paper's 201; the two models at equal N). "
    "(a) The rigid-rod threshold Ē_cri^rod(α) of Appendix C: closed form without interactions, the blob "
    "model's force-free rotational resistance of the sphere + straight rod (201 blobs) with them; crosses: "
    "the paper's table. (b) Ω amplitude of the end state against μ̄ (undulating: triangles; steady "
    "spinning, |Ω|: diamonds) from runs that stop when decided (t ≤ 2000), with μ̄_cri1 from the exact "
    "linear stability of each discretised model (dashed) and the μ̄_cri2 bracket from a short bisection of "
    "runs (shaded). (c) The swimming speed 𝒰 over the oscillating range (Fig. 7b) and its optimum "
    "(μ̄_opt, 𝒰_opt) (stars).",
}

#: The text of the reproduce page's section on the three-dimensional model (numbers from
#: docs/three_d.md; HTML-escaped when written).
THREE_D_TEXT = (
    "The paper restricts its equations to a plane and expects, without that constraint, “more complex "
    "and diverse three-dimensional behaviours” (§6). The unconstrained model (Params(motion=\"3d\"), "
    "docs/three_d.md) answers the question: in 3D the object does not keep its planar beating. With the "
    "filament along the field the Hopf bifurcation is double (O(2) symmetry); its standing wave, the "
    "planar beating, is unstable out of the plane (Floquet multipliers 1.65 at μ̄ = 650 up to 5×10⁶ per "
    "period at μ̄ = 1000, Ē = 1.5, N = 31), its rotating wave, the whirling, is subcritical and unstable, "
    "and the planar steady spinning is unstable out of the plane too. The one stable state is the axial "
    "spinning: the filament perpendicular to E, straight, the composite turning about the filament's "
    "axis at the lone sphere's rate (Ω·e_p = 0.78597 against κ√(Ē² − 1) = 0.78735 at Ē = 1.5, "
    "Δt = 5×10⁻³), which an untwisted filament does not resist; it does not swim. Both methods agree: "
    "every simulation past the planar onset, at Ē = 1.2, 1.5 and 1.7, ends in axial spinning, and the "
    "stability tools find every planar and whirling state unstable and the axial spinning stable. Below "
    "the onset the object is bistable (rest along E, or the axial spin beyond a critical tilt θ_c = 26° "
    "at Ē = 1.5). The largest Lyapunov exponent of a run that leaves the plane is ≈ 0 once settled: not "
    "chaotic."
)

#: The text of the reproduce page's section on hydrodynamic interactions (numbers from
#: docs/hydrodynamics.md; HTML-escaped when written).
HYDRO_TEXT = (
    "The paper ignores the hydrodynamic interactions between the particle and the filament and along the "
    "filament (§2: the filament feels local resistive-force drag only) and warns that near μ̄_cri2 the "
    "filament bends so far that they “can be reasonably strong” (§3.3). The interacting model "
    "(Params(hydrodynamics=\"rpy\"), docs/hydrodynamics.md) adds both with Rotne–Prager–Yamakawa blobs: the "
    "filament's own nonlocal drag and the two-way coupling of sphere and filament; with the interaction "
    "terms switched off it is the paper's model to round-off. The table sets the paper's numbers side by "
    "side, each computed here with and without the interactions at the same N, Δt and scheme (the "
    "thresholds move with N by as much as the interactions move them, so only the shift at equal N is "
    "meaningful). What holds at N = 51 and 101 (docs/hydrodynamics.md): the oscillating window moves to "
    "lower μ̄ as a whole, by ≈ 15 % at μ̄_cri1 and 11–13 % at μ̄_cri2; the oscillation at a given μ̄ is "
    "larger (the filament bends further); the best swimming speed falls by a factor 2.5–3 and μ̄_opt moves "
    "with the window. The rigid-rod threshold changes by −4 … +4.5 % over the α of Appendix C. The "
    "swimming speeds with interactions are still uncertain by perhaps 15–20 % at N = 101 (they move "
    "25–57 % from N = 51 to 101), the shift of the window and the drop of the swimming are the robust "
    "statements."
)
