"""A sweep in μ̄ and the bifurcation diagram it draws (the paper's Figs. 5–6).

`elastoquincke.sweep.run_sweep` runs one simulation per grid point on the local cores (here 2
worker processes), keeps a small file per finished point in a directory (run it again and only
missing points are computed) and returns the table, one row per point. Plotted: the Ω amplitude of
each point, marked by its regime — stationary below μ̄_cri1, self-oscillating between μ̄_cri1 and
μ̄_cri2, spinning above (|mean Ω| shown). The worker processes import this script, hence the
`if __name__ == "__main__":` guard (as for any script that starts processes). Coarse: N = 31,
t_end = 400, 10 points (the paper's Fig. 5: N = 201, longer runs).
"""

import tempfile

import matplotlib.pyplot as plt
import numpy as np

from elastoquincke.sweep import run_sweep


def main() -> None:
    mus = [float(m) for m in np.geomspace(500, 2500, 10).round()]
    base = {"E": 1.5, "alpha": 0.3, "n": 31, "dt": 1e-2, "t_end": 400.0, "eps_P": 0.05}
    with tempfile.TemporaryDirectory() as out:
        res = run_sweep({"mu": mus}, out, base=base, workers=2)
        print(res.summary_line())
        table = res.table.sort_values("mu")
    if res.failed:  # a gallery page must not show a diagram of failed runs
        raise SystemExit(f"{res.failed} point(s) failed:\n" + table[["mu", "message"]].to_string(index=False))
    cols = ["mu", "regime", "omega_amplitude", "omega_mean", "period", "swim_speed"]
    print(table[cols].to_string(index=False))

    fig, ax = plt.subplots(figsize=(6, 3.6))
    markers = {"stationary": ("o", "C0"), "oscillating": ("s", "C1"), "spinning": ("^", "C2")}
    for regime, group in table.groupby("regime"):
        m, c = markers.get(regime, ("x", "0.4"))
        y = group["omega_mean"].abs() if regime == "spinning" else group["omega_amplitude"].fillna(0.0)
        ax.plot(group["mu"], y, m, color=c, label=regime)
    ax.set(xscale="log", xlabel="μ̄", ylabel="Ω amplitude  (spinning: |mean Ω|)",
           title="Ē = 1.5, α = 0.3 (coarse: N = 31)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    plt.show()


if __name__ == "__main__":
    main()
