"""Peak memory of a long run streamed to netCDF: it must not grow with t_end.

Each run is a fresh interpreter (so that its peak resident set is its own): Ē = 1.5, μ̄ = 635,
α = 0.3 (the oscillating regime of Fig. 3), the default numerics (N = 201; ``--scheme`` and ``--dt``
to change them), time series every 0.05 and shapes every 0.5, streamed to a temporary netCDF file by
``simulate(..., out=FILE)`` (records are buffered in memory between checkpoints, every
``checkpoint_every`` seconds of wall time — 1 s here, ``--checkpoint-every`` — then written as a part
file; the buffer, at most one interval of records, is what the streaming costs). Reported per run:
resident set after the imports; peak resident set (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) and largest
Python heap traced by ``tracemalloc`` (NumPy arrays included) while the run streams (sampled after
every saved record through ``simulate``'s callback); the same at the end of ``simulate``, which
merges the parts and returns the run as an in-memory Dataset (by design: files under 256 MiB are
returned loaded), so that figure grows like the file; and the size of the file.

Run: ``python benchmarks/memory.py`` (t_end = 500 and 2000; about a minute with the compiled
steppers). ``--t-end 250 1000``, ``--scheme paper``, ``--dt 0.01``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

_CHILD = r"""
import json, os, resource, sys, tempfile, time, tracemalloc
from pathlib import Path
from elastoquincke import Numerics, Params, simulate
from elastoquincke.numerics import fast
fast.load_kernels()
t_end, scheme, dt, ck = float(sys.argv[1]), sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
kw = {} if scheme == "default" else {"scheme": scheme}
if dt > 0:
    kw["dt"] = dt
nm = Numerics(t_end=t_end, save_every=0.05, shape_every=0.5, **kw)
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
with tempfile.TemporaryDirectory() as d:
    f = Path(d) / "run.nc"
    run = {"traced": 0, "rss": 0}

    def watch(st):  # after every saved sample: the high-water marks while the run streams
        run["traced"] = max(run["traced"], tracemalloc.get_traced_memory()[0])
        run["rss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

    tracemalloc.start()
    t0 = time.perf_counter()
    r = simulate(Params(E=1.5, mu=635.0, alpha=0.3), nm, out=f, callback=watch, checkpoint_every=ck)
    wall = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    size = f.stat().st_size
    n_t, n_shape = r.dataset.sizes["t"], r.dataset.sizes["t_shape"]
rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"t_end": t_end, "scheme": nm.scheme, "dt": nm.dt, "n": nm.n, "status": r.status,
                  "rss_after_import_MiB": rss0 / 1024, "peak_rss_MiB": rss1 / 1024,
                  "traced_peak_MiB": peak / 2**20, "run_rss_MiB": run["rss"] / 1024,
                  "run_traced_MiB": run["traced"] / 2**20, "file_MiB": size / 2**20, "wall_s": wall,
                  "n_t": n_t, "n_shapes": n_shape}))
"""


def run_one(t_end: float, scheme: str, dt: float, checkpoint_every: float) -> dict:
    res = subprocess.run([sys.executable, "-c", _CHILD, str(t_end), scheme, str(dt), str(checkpoint_every)],
                         capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, nargs="+", default=[500.0, 2000.0])
    ap.add_argument("--scheme", default="default", help="time scheme (default: the package default)")
    ap.add_argument("--dt", type=float, default=0.0, help="time step (default: the package default)")
    ap.add_argument("--checkpoint-every", type=float, default=1.0,
                    help="wall seconds between part files (simulate's default: 5; here 1, so that even the "
                    "shorter run writes several parts and both show the steady buffer size)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = [run_one(t, args.scheme, args.dt, args.checkpoint_every) for t in args.t_end]
    if args.json:
        print(json.dumps(rows))
        return
    la = os.getloadavg()
    print(f"# peak memory of simulate(..., out=FILE, checkpoint_every={args.checkpoint_every:g}), Ē=1.5 "
          f"μ̄=635 α=0.3; load average {la[0]:.2f}")
    print("# 'while running': high-water marks up to the last saved sample (streaming to part files);")
    print("# 'with the result': also the end of simulate — merging the parts and returning the run as an")
    print("# in-memory Dataset (runs under 256 MiB are returned loaded, so this part grows like the file)")
    print("| t_end | scheme | Δt | N | samples | shapes | RSS after imports | peak RSS while running | "
          "traced heap while running | peak RSS with the result | traced heap with the result | file | "
          "wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['t_end']:g} | {r['scheme']} | {r['dt']:g} | {r['n']} | {r['n_t']} | {r['n_shapes']} | "
              f"{r['rss_after_import_MiB']:.1f} MiB | {r['run_rss_MiB']:.1f} MiB | "
              f"{r['run_traced_MiB']:.1f} MiB | "
              f"{r['peak_rss_MiB']:.1f} MiB | {r['traced_peak_MiB']:.1f} MiB | {r['file_MiB']:.1f} MiB | "
              f"{r['wall_s']:.1f} |")
    if len(rows) >= 2:
        a, b = rows[0], rows[-1]
        print(f"# t_end × {b['t_end'] / a['t_end']:g}: while running, peak RSS {a['run_rss_MiB']:.1f} → "
              f"{b['run_rss_MiB']:.1f} MiB and traced heap {a['run_traced_MiB']:.1f} → "
              f"{b['run_traced_MiB']:.1f} MiB; with the returned result {a['peak_rss_MiB']:.1f} → "
              f"{b['peak_rss_MiB']:.1f} MiB (file {a['file_MiB']:.1f} → {b['file_MiB']:.1f} MiB)")


if __name__ == "__main__":
    main()
