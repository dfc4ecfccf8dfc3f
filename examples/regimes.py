"""The three regimes of §3: stationary, self-oscillating, steady spinning.

At Ē = 1.5 and α = 0.3 (the paper's Figs. 3–4), a stiff filament (small μ̄) holds the sphere still,
an intermediate μ̄ makes the object beat and swim (self-oscillation, a Hopf bifurcation at μ̄_cri1),
and a floppy one (large μ̄) lets it spin steadily (Quincke rotation, past μ̄_cri2). Each run starts
from the perturbed dipole of eq. bp_perturb; N = 51 and t_end = 400 (the paper: N = 201, longer runs).
"""

import matplotlib.pyplot as plt

from elastoquincke import Numerics, Params, simulate

numerics = Numerics(n=51, dt=1e-2, t_end=400.0, eps_P=0.05, shape_every=0.5)
cases = {"stationary": 600.0, "oscillating": 825.0, "spinning": 2000.0}

fig, axes = plt.subplots(2, 3, figsize=(11, 6), gridspec_kw={"height_ratios": [1, 1.3]})
for k, (expected, mu) in enumerate(cases.items()):
    result = simulate(Params(E=1.5, mu=mu, alpha=0.3), numerics)
    s = result.summary()
    print(f"mu = {mu:6.0f}: {result.status}, regime {s['regime']!r} (expected {expected!r}), "
          f"Omega amplitude {s['omega_amplitude']:.3g}, swim speed {s['swim_speed']:.3g}")
    ds = result.dataset
    axes[0, k].plot(ds["t"], ds["omega"], lw=0.8)
    axes[0, k].set(title=f"μ̄ = {mu:g}: {s['regime']}", xlabel="t", ylabel="Ω")
    # the filament over the last 30 time units, in the frame of the sphere's centre
    shapes = ds["r"].sel(t_shape=slice(numerics.t_end - 30, None))
    for j in range(0, shapes.sizes["t_shape"], 6):
        r = shapes.isel(t_shape=j).values
        xp = ds[["y_p", "z_p"]].sel(t=float(shapes["t_shape"][j]), method="nearest")
        axes[1, k].plot(r[:, 0] - float(xp["y_p"]), r[:, 1] - float(xp["z_p"]), lw=0.7, color="C1")
    axes[1, k].add_patch(plt.Circle((0, 0), 0.3, color="0.6"))
    axes[1, k].set(aspect="equal", xlim=(-1.4, 1.4), ylim=(-1.4, 1.4), xlabel="y − y_p", ylabel="z − z_p")
fig.tight_layout()
plt.show()
