"""The same sweep on a Dask cluster (here a local one with 2 worker processes).

`run_sweep(..., scheduler=cluster)` sends each grid point to the cluster as one task; the workers
write the point files themselves, so on a real cluster (dask-jobqueue on SLURM/PBS, see the Sweeps
page) the directory must be on a shared file system. The table is the same as with local cores:
checked below against a local-core run of the same grid, point for point. Coarse: N = 31, t_end = 150.
"""

import tempfile

import numpy as np
from distributed import LocalCluster

from elastoquincke.sweep import run_sweep

axes = {"mu": [600.0, 2000.0], "E": [1.2, 1.5]}
base = {"alpha": 0.3, "n": 31, "dt": 1e-2, "t_end": 150.0, "eps_P": 0.05}

if __name__ == "__main__":  # Dask's worker processes import this file: start the cluster only once
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            tempfile.TemporaryDirectory() as d1, tempfile.TemporaryDirectory() as d2:
        print(f"cluster: {cluster.scheduler_address}, {len(cluster.workers)} workers")
        on_dask = run_sweep(axes, d1, base=base, scheduler=cluster)
        print(on_dask.summary_line())
        local = run_sweep(axes, d2, base=base, workers=2)
        cols = ["E", "mu", "regime", "omega_mean", "omega_amplitude"]
        a = on_dask.table.sort_values(["E", "mu"])[cols].reset_index(drop=True)
        b = local.table.sort_values(["E", "mu"])[cols].reset_index(drop=True)
        print(a.to_string(index=False))
        same = (a["regime"] == b["regime"]).all() and np.allclose(a["omega_mean"], b["omega_mean"], rtol=0, atol=0)
        print(f"same table as on local cores: {bool(same)}")
