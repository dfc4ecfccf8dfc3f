"""The design calculator: from laboratory quantities with units to the paper's groups.

`elastoquincke.theory.design.design` takes dimensional inputs (pint quantities or strings with units)
— solvent viscosity, conductivities and permittivities, the field, the sphere and filament sizes and
the filament's Young's modulus — and returns the dimensionless groups Ē, μ̄, α, ε, R, S, the times τ_s
and τ_MW, the Quincke field E_cri and the predicted behaviour (the LSA of §4). The inputs below are
illustrative (a hexadecane-like solvent, a soft elastomer filament), not measured data. The field is
then scanned to show where the object starts to beat.
"""

import matplotlib.pyplot as plt
import numpy as np

from elastoquincke.theory.design import design, example_inputs

inputs = example_inputs()
for name, value in inputs.items():
    print(f"  {name:22s} {value}")
res = design(**inputs)
print(f"tau_s = {res.tau_s:.3g} s, tau_MW = {res.tau_MW:.3g} s, E_cri = {res.E_cri:.3g} V/m")
print(f"E = {res.E:.3f}, mu = {res.mu:.4g}, alpha = {res.alpha:.3g}, eps = {res.eps:.3g}, "
      f"mu_cri1 = {res.mu_cri1:.4g}")
print(f"predicted: {res.regime} ({res.behaviour})")

fields = np.linspace(0.6, 1.2, 13)  # MV/m
rows = [design(**dict(inputs, field=f"{f:.3f} MV/m")) for f in fields]
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(fields, [r.mu for r in rows], "o-", label="μ̄ of the object (fixed by the filament)")
ax.plot(fields, [r.mu_cri1 for r in rows], "s-", label="μ̄_cri1(Ē) (LSA, onset of beating)")
ax.set(xlabel="applied field (MV/m)", ylabel="μ̄", yscale="log",
       title="the object beats where μ̄ > μ̄_cri1")
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()
