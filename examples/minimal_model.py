"""The two-rod minimal model of §5: its regimes and its linear stability.

The minimal model replaces the filament by two rigid rods joined by a torsional spring (Appendix D);
`elastoquincke.simulate_minimal` runs it, `elastoquincke.theory.minimal_lsa` gives its growth rates
and critical numbers. At Ē = 1.5, α = 0.3 the onset μ̆_cri1 comes from the LSA; runs below, just
above and far above it are stationary, oscillating and spinning, as in the paper's Fig. 16.
"""

import matplotlib.pyplot as plt

from elastoquincke import Params, simulate_minimal
from elastoquincke.minimal import MinimalNumerics
from elastoquincke.theory import minimal_lsa

E, alpha = 1.5, 0.3
mu_c = minimal_lsa.critical_mu1(E, alpha)
print(f"LSA: mu_cri1 = {mu_c:.4g} (two-rod model, E = {E}, alpha = {alpha})")

fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), sharey=True)
for ax, factor in zip(axes, (0.8, 1.3, 6.0)):
    p = Params(E=E, mu=factor * mu_c, alpha=alpha)
    sigma = minimal_lsa.leading_growth_rate(p)
    result = simulate_minimal(p, MinimalNumerics(t_end=1000.0, eps_P=0.05))
    s = result.summary()
    print(f"mu = {p.mu:8.4g}: leading sigma = {sigma.real:+.3g}{sigma.imag:+.3g}i, "
          f"simulated regime {s['regime']!r}")
    ds = result.dataset
    ax.plot(ds["t"], ds["omega"], lw=0.8)
    ax.set(title=f"μ̆ = {factor:g} μ̆_cri1: {s['regime']}", xlabel="t")
axes[0].set_ylabel("Ω")
fig.tight_layout()
plt.show()
