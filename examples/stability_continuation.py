"""Exact stability of the discretised model and continuation of its branches.

Beyond the paper's leading-order LSA: `elastoquincke.stability` linearises the same discretised
equations the simulator steps, so its eigenvalues are those of the simulation. Here, at Ē = 1.5,
α = 0.3 and a coarse N = 51 (the paper: 201): the leading eigenvalue σ of the stationary state
against μ̄ (its real part crosses zero with σ_i ≠ 0 at the Hopf point μ̄_cri1), the same from the
LSA of eq. hsig, and the steady-spinning branch continued in μ̄ down to its fold (μ̄_cri2 is near
that fold). Continuation is where N matters most: at N = 31 the spectrum of the spinning state has
spurious large eigenvalues, which N = 51 does not.
"""

import matplotlib.pyplot as plt
import numpy as np

from elastoquincke.stability import diagram, linear
from elastoquincke.theory import dispersion

E, alpha, n = 1.5, 0.3, 51
mus = np.geomspace(300, 3000, 12)
stationary = diagram.stationary_branch(E, alpha, mus, n)
mu_c = linear.critical_mu1(E, alpha, n)
mu_lsa = dispersion.critical_mu1(E, alpha, "leading-order")
print(f"Hopf point mu_cri1: exact (N = {n}) {mu_c:.4g}, leading-order LSA (eq. hsig) {mu_lsa:.4g}")

spinning = diagram.spinning_rows(E, alpha, 300.0, 3000.0, n)
fold = spinning["fold"]
if fold:
    print(f"spinning branch: {len(spinning['rows'])} points, fold at mu = {fold['mu']:.4g}, "
          f"Omega = {fold['omega']:.3g}")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6))
rows = stationary["rows"]
ax1.semilogx([r["mu"] for r in rows], [r["sigma_r"] for r in rows], "o-", label="exact, σ_r")
lsa = [dispersion.growth_rate(E, alpha, m).real for m in mus]
ax1.semilogx(mus, lsa, "--", label="LSA (eq. hsig), σ_r")
ax1.axhline(0, color="0.5", lw=0.6)
ax1.axvline(mu_c, color="C3", lw=0.8, label=f"μ̄_cri1 = {mu_c:.0f}")
ax1.set(xlabel="μ̄", ylabel="σ_r", title="stationary state")
ax1.legend(fontsize=8)
srows = spinning["rows"]
stable = np.array([bool(r["stable"]) for r in srows])
mu_s = np.array([r["mu"] for r in srows])
om_s = np.array([r["omega"] for r in srows])
ax2.semilogx(mu_s[stable], om_s[stable], "o", ms=3, label="spinning, stable")
ax2.semilogx(mu_s[~stable], om_s[~stable], "x", ms=3, label="spinning, unstable")
ax2.set(xlabel="μ̄", ylabel="Ω", title="steady spinning (continuation)")
ax2.legend(fontsize=8)
fig.tight_layout()
plt.show()
