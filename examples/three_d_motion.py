"""Three-dimensional motion: a start slightly out of the plane.

The planar model of the paper is the restriction of its general equations (Euler angles, the three
dipole components of eqs. non-PN, non-PQ, non-P3) to the yz-plane; `Params(motion="3d")` solves the
unrestricted ones (see the 3D page). Here, at Ē = 1.5, μ̄ = 1000, α = 0.3, the object starts tilted
by θ₀ = 0.01 with a small out-of-plane dipole perturbation ε_P,out = 10⁻³: the motion leaves the
plane, and the analysis of the run (`Result.summary()`) names the final state and how far from a
plane it is. Coarse and short: N = 31, t_end = 200 (the paper's scheme, Δt = 2·10⁻³, as the 3D
stepper needs).
"""

import matplotlib.pyplot as plt

from elastoquincke import Numerics, Params, simulate

params = Params(E=1.5, mu=1000.0, alpha=0.3, motion="3d")
numerics = Numerics(scheme="paper", n=31, dt=2e-3, t_end=200.0, theta0=0.01, eps_P_out=1e-3)
result = simulate(params, numerics)
s = result.summary()
print(f"{result.status}: regime {s['regime']!r}")
print(f"  mean |Omega| = {s['omega_magnitude_mean']:.4g}, out of plane = {s['out_of_plane']:.3g} "
      f"(0: a planar motion), mean |Omega_hat . e_p| = {s['axial_alignment']:.4g} (1: about the filament)")

ds = result.dataset
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.4))
for name, label in (("omega", "Ω_x"), ("omega_y", "Ω_y"), ("omega_z", "Ω_z"), ("omega_magnitude", "|Ω|")):
    ax1.plot(ds["t"], ds[name], lw=0.9, label=label)
ax1.set(xlabel="t", ylabel="Ω", title=f"rotation: {s['regime']}")
ax1.legend(fontsize=8)
for name in ("e_p_x", "e_p_y", "e_p_z"):
    ax2.plot(ds["t"], ds[name], lw=0.9, label=name)
ax2.set(xlabel="t", ylabel="e_p (lab components)", title="orientation of the sphere")
ax2.legend(fontsize=8)
fig.tight_layout()
plt.show()
