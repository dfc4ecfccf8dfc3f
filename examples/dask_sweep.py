"""The same kind of sweep on a Dask cluster (here a local one with 2 worker processes).

`run_sweep(..., scheduler=cluster)` sends each grid point to the cluster as one task; the workers
write the point files themselves, so on a real cluster (dask-jobqueue on SLURM/PBS, see the Sweeps
page) the directory must be on a shared file system. A point is the same deterministic run wherever
it is computed: checked below against the same run in this process, bit for bit. Coarse: N = 31,
t_end = 200, 4 points.
"""

import tempfile

from distributed import LocalCluster

from elastoquincke import Numerics, Params, simulate
from elastoquincke.sweep import run_sweep

axes = {"mu": [600.0, 2000.0], "E": [1.2, 1.5]}
base = {"alpha": 0.3, "n": 31, "dt": 1e-2, "t_end": 200.0, "eps_P": 0.05}

if __name__ == "__main__":  # Dask's worker processes import this file: start the cluster only once
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            tempfile.TemporaryDirectory() as out:
        print(f"cluster: {cluster.scheduler_address}, {len(cluster.workers)} workers")
        res = run_sweep(axes, out, base=base, scheduler=cluster)
        print(res.summary_line())
        table = res.table.sort_values(["E", "mu"])
        if res.failed:  # a gallery page must not show failed runs
            failed = table[["E", "mu", "message"]].to_string(index=False)
            raise SystemExit(f"{res.failed} point(s) failed:\n{failed}")
        print(table[["E", "mu", "regime", "omega_mean", "omega_amplitude"]].to_string(index=False))
    row = table[(table["E"] == 1.5) & (table["mu"] == 2000.0)].iloc[0]
    here = simulate(Params(E=1.5, mu=2000.0, alpha=0.3),
                    Numerics(**{k: v for k, v in base.items() if k != "alpha"})).summary()
    print(f"E = 1.5, mu = 2000 on the cluster: {row['regime']}, mean Omega {float(row['omega_mean'])!r}; "
          f"in this process: {here['regime']}, {here['omega_mean']!r}; "
          f"identical: {row['regime'] == here['regime'] and row['omega_mean'] == here['omega_mean']}")
