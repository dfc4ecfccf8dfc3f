"""Whole commands as a user runs them (issue 12): a run of the package against a straightforward one,
and the start-up times.

Each command is a fresh process (``subprocess``), repeated ``--repeat`` times (default 5), the
commands interleaved so that a change of the machine's load hits all of them alike; printed: median
and minimum wall time, median CPU time of the child (user + system), and the ratio of medians to the
straightforward run (by wall and by CPU time: on a loaded machine the wall clock also counts other
jobs' time slices). Commands:

* ``elastoquincke run --E 1.5 --mu 825 --alpha 0.3 --t-end 150 --out <tmp>`` with the package's
  defaults (``scheme="bdf2"`` at its default Δt = 0.025 since issue 12.2, before that 5e-3;
  N = 201; no progress bar);
* the same with ``--scheme paper`` (the compiled paper scheme at the same Δt);
* the straightforward paper-scheme run: ``benchmarks/paper_numpy_run.py`` (the package's NumPy
  ``PaperStepper`` at Δt = 5e-3 in a plain Python loop, samples written with NumPy);
* start-up: ``elastoquincke --help``, ``python -c "import elastoquincke"``, and ``run`` with
  ``--t-end 0.01`` (two steps; the numba kernels come from the on-disk cache, which the first,
  untimed, round fills).

Then Ω's amplitude (half the peak-to-peak range) and period (mean spacing of its maxima) over the last
third of each long run, read from its own output, so that the runs can be seen to agree (they are not
compared with a converged value here; see ``work_precision.py``).

Before/after in one run: ``--before SRC`` adds the default run and the ``--t-end 0.01`` run of the
package found in the folder SRC (the ``src`` of another checkout, e.g. one at the commit before a
change; ``PYTHONPATH=SRC``), interleaved with the others; all package commands then start as
``python -m elastoquincke.cli`` so that both trees start the same way.

Run from the repository root: ``python benchmarks/whole_run.py`` (about 5 minutes on 2 loaded cores;
``--repeat 7``, ``--t-end 150``, ``--before SRC``).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PROBLEM = ["--E", "1.5", "--mu", "825", "--alpha", "0.3"]


def _cli() -> list[str]:
    exe = shutil.which("elastoquincke")
    return [exe] if exe else [sys.executable, "-m", "elastoquincke.cli"]


def _timed(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """(wall s, CPU s of the child) of one command; it must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise SystemExit(f"failed ({res.returncode}): {' '.join(cmd)}\n{res.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _amplitude_period(t: np.ndarray, omega: np.ndarray) -> tuple[float, float]:
    keep = t >= t[-1] * 2 / 3
    t, w = t[keep], omega[keep]
    i = np.flatnonzero((w[1:-1] > w[:-2]) & (w[1:-1] >= w[2:])) + 1
    period = float(np.mean(np.diff(t[i]))) if i.size >= 2 else float("nan")
    return 0.5 * float(w.max() - w.min()), period


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--t-end", type=float, default=150.0)
    ap.add_argument("--before", type=Path, default=None, metavar="SRC",
                    help="also time the default and the start-up run of the package in this folder")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="whole_run_"))
    cli = [sys.executable, "-m", "elastoquincke.cli"] if a.before else _cli()
    t_end = f"{a.t_end:g}"
    pkg, pkg_paper, ref = tmp / "package.nc", tmp / "package_paper.nc", tmp / "straightforward.npz"
    quiet = ["--overwrite", "--no-progress"]
    commands = {
        f"elastoquincke run ... --t-end {t_end} (defaults)": [*cli, "run", *PROBLEM, "--t-end", t_end,
                                                            "--out", str(pkg), *quiet],
        f"elastoquincke run ... --t-end {t_end} --scheme paper": [
            *cli, "run", *PROBLEM, "--t-end", t_end, "--scheme", "paper", "--out", str(pkg_paper), *quiet],
        f"straightforward: NumPy PaperStepper, dt = 5e-3, t_end = {t_end}": [
            sys.executable, str(HERE / "paper_numpy_run.py"), *PROBLEM, "--t-end", t_end, "--out", str(ref)],
        "elastoquincke --help": [*cli, "--help"],
        'python -c "import elastoquincke"': [sys.executable, "-c", "import elastoquincke"],
        "elastoquincke run ... --t-end 0.01": [*cli, "run", *PROBLEM, "--t-end", "0.01",
                                               "--out", str(tmp / "short.nc"), *quiet],
    }
    envs: dict[str, dict[str, str]] = {}
    if a.before:
        if not (a.before / "elastoquincke" / "__init__.py").is_file():
            raise SystemExit(f"--before: no package elastoquincke in {a.before}")
        env = dict(os.environ, PYTHONPATH=str(a.before.resolve()))
        for k, sfx in ((f"before: elastoquincke run ... --t-end {t_end} (defaults)", ["--t-end", t_end]),
                       ("before: elastoquincke run ... --t-end 0.01", ["--t-end", "0.01"])):
            commands[k] = [*cli, "run", *PROBLEM, *sfx, "--out", str(tmp / "before.nc"), *quiet]
            envs[k] = env
    try:
        for k in envs:  # the other tree's kernel cache
            _timed(commands[k], envs[k])
        _timed(commands["elastoquincke run ... --t-end 0.01"])  # fills the kernel cache if it is empty
        _timed([*cli, "run", *PROBLEM, "--t-end", "0.01", "--scheme", "paper", "--out",
                str(tmp / "short.nc"), *quiet])
        wall: dict[str, list[float]] = {k: [] for k in commands}
        cpu: dict[str, list[float]] = {k: [] for k in commands}
        for _ in range(a.repeat):
            for k, cmd in commands.items():
                w, c = _timed(cmd, envs.get(k))
                wall[k].append(w)
                cpu[k].append(c)
        load = os.getloadavg()
        ref_key = f"straightforward: NumPy PaperStepper, dt = 5e-3, t_end = {t_end}"
        base, base_cpu = statistics.median(wall[ref_key]), statistics.median(cpu[ref_key])
        print(f"whole processes, medians of {a.repeat} (interleaved); {os.cpu_count()} cores, load average "
              f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (1 / 5 / 15 min) at the end\n")
        print("| command | wall s, median (min) | CPU s, median | straightforward / this: wall, CPU |")
        print("|---|---|---|---|")
        for i, k in enumerate(commands):
            m, c = statistics.median(wall[k]), statistics.median(cpu[k])
            long_run = i < 3 or (k in envs and "0.01" not in k)
            ratio = f"{base / m:.1f}, {base_cpu / c:.1f}" if long_run else "–"  # start-up: not the same work
            print(f"| `{k}` | {m:.2f} ({min(wall[k]):.2f}) | {c:.2f} | {ratio} |")
        import h5py

        print("\n| run | Ω amplitude, last third | Ω period, last third |")
        print("|---|---|---|")
        for name, path in (("package (defaults)", pkg), ("package, --scheme paper", pkg_paper)):
            with h5py.File(path, "r") as f:
                amp, per = _amplitude_period(np.array(f["t"]), np.array(f["omega"]))
            print(f"| {name} | {amp:.6g} | {per:.6g} |")
        d = np.load(ref)
        amp, per = _amplitude_period(d["t"], d["omega"])
        print(f"| straightforward | {amp:.6g} | {per:.6g} |")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
