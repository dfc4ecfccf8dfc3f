"""Start-up of the package's commands, as a user starts them (issue 12.1), and where the time goes.

Each command is a fresh process (``subprocess``), repeated ``--repeat`` times (default 7) with the
commands interleaved, so that a change of the machine's load hits all of them alike; printed per
command: the median and the minimum of the wall time and the median CPU time of the child (user +
system, from ``os.wait4``), and the load average before and after. Commands:

* ``elastoquincke run --E 1.5 --mu 825 --alpha 0.3 --t-end 0.01 --out <tmp>/X.nc`` (the file removed
  before each run; the progress bar on, its stderr a pipe, not a terminal) — the issue's ≤ 0.8 s;
* ``elastoquincke --help`` and ``python -c "import elastoquincke"`` — the issue's ≤ 0.3 s;
* for the split of the ``run`` row: ``python -c pass``, ``import numpy``, ``import numba``, and
  ``import numba`` followed by numba's one-time set-up of its CPU target
  (``cpu_target.target_context.refresh()``, what loading the first kernel from numba's cache
  triggers; it imports ``scipy.linalg`` for numba's BLAS check) — what no change of the package
  removes —; then the run's stepper (``make_stepper``: the bdf2 kernels loaded from numba's cache, one
  step and its diagnostics), and the same with ``import h5py, h5netcdf``. These are run with the
  garbage-collector settings of the package's program (``cli/_app.py``: the young generation
  ``GC_YOUNG_THRESHOLD``, ``gc.freeze()`` at the end); numba's set-up once more with Python's
  defaults, to show what the collector costs there (mostly at the interpreter's exit).

The package's commands are started with the console script ``elastoquincke`` beside the running
Python (else ``python -m elastoquincke.cli``, the same ``main``). ``--before SRC`` adds the ``run``
and ``--help`` rows of the package found in the folder SRC (the ``src`` of another checkout, e.g. one
at the commit before a change: ``PYTHONPATH=SRC``), interleaved with the others. A first, untimed
round fills numba's cache of each tree.

Run from the repository root: ``python benchmarks/startup.py`` (about a minute;
``--repeat 9``, ``--before SRC``, ``--json``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SETUP = "`import numba` + numba's CPU-target set-up"
KERNELS = "the run's stepper: bdf2 kernels from numba's cache, one step"
H5 = " + `import h5py, h5netcdf`"
DEFAULTS = ", Python's garbage-collector defaults"
RUN_ARGS = ["run", "--E", "1.5", "--mu", "825", "--alpha", "0.3", "--t-end", "0.01", "--out"]

TARGET = "import numba; from numba.core.registry import cpu_target; cpu_target.target_context.refresh()"
STEPPER = ("from elastoquincke import Numerics, Params; "
           "from elastoquincke.numerics.registry import make_stepper; "
           "st = make_stepper(Params(E=1.5, mu=825, alpha=0.3), Numerics(t_end=0.01)); "
           "st.diagnostics(st.advance(st.initial_state(), 1)[0])")


def _as_the_program(code: str) -> str:
    """``code`` with the garbage-collector settings of the package's program around it."""
    from elastoquincke.cli._app import GC_YOUNG_THRESHOLD

    return (f"import gc; gc.set_threshold({GC_YOUNG_THRESHOLD}, *gc.get_threshold()[1:]); {code}; "
            "gc.freeze()")


def _timed(cmd: list[str], env: dict[str, str], cwd: str) -> tuple[float, float]:
    """(wall s, CPU s of the child: user + system) of one command; it must succeed."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace")
    proc.stderr.close()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {err[-2000:]}")
    return wall, usage.ru_utime + usage.ru_stime


def _commands(before: str | None, out: Path) -> list[tuple[str, list[str], dict[str, str]]]:
    py = sys.executable
    env = dict(os.environ)
    script = Path(py).with_name("elastoquincke")
    cli = [str(script)] if script.exists() else [py, "-m", "elastoquincke.cli"]
    rows = [
        ("`elastoquincke run ... --t-end 0.01`", cli + RUN_ARGS + [str(out)], env),
        ("`elastoquincke --help`", cli + ["--help"], env),
        ('`python -c "import elastoquincke"`', [py, "-c", "import elastoquincke"], env),
    ]
    if before:
        old = dict(env, PYTHONPATH=os.pathsep.join([before, env.get("PYTHONPATH", "")]).rstrip(os.pathsep))
        rows += [
            ("`elastoquincke run ... --t-end 0.01`, before", cli + RUN_ARGS + [str(out)], old),
            ("`elastoquincke --help`, before", cli + ["--help"], old),
        ]
    rows += [
        ("`python -c pass`", [py, "-c", "pass"], env),
        ("`import numpy`", [py, "-c", _as_the_program("import numpy")], env),
        ("`import numba`", [py, "-c", _as_the_program("import numba")], env),
        (SETUP, [py, "-c", _as_the_program(TARGET)], env),
        (SETUP + DEFAULTS, [py, "-c", TARGET], env),
        (KERNELS, [py, "-c", _as_the_program(STEPPER)], env),
        (KERNELS + H5, [py, "-c", _as_the_program(STEPPER + "; import h5py, h5netcdf")], env),
    ]
    return rows


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="timed rounds (default 7)")
    ap.add_argument("--before", default=None, help="the src folder of another tree to compare with")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "X.nc"
        rows = _commands(args.before, out)
        times: dict[str, list[tuple[float, float]]] = {name: [] for name, _, _ in rows}
        load0 = os.getloadavg()
        for k in range(args.repeat + 1):  # round 0: untimed (fills numba's cache of each tree)
            for name, cmd, env in rows:
                out.unlink(missing_ok=True)
                wall, cpu = _timed(cmd, env, tmp)
                if k:
                    times[name].append((wall, cpu))
        load1 = os.getloadavg()

    result = {
        "repeat": args.repeat,
        "load_before": load0,
        "load_after": load1,
        "rows": {name: {"wall_median": statistics.median(w for w, _ in v), "wall_min": min(w for w, _ in v),
                        "cpu_median": statistics.median(c for _, c in v)} for name, v in times.items()},
    }
    if args.json:
        print(json.dumps(result))
        return result
    print(f"{args.repeat} interleaved rounds; load average (1/5/15 min) "
          f"{'/'.join(f'{x:.1f}' for x in load0)} before, {'/'.join(f'{x:.1f}' for x in load1)} after\n")
    print("| command | wall s, median (min) | CPU s (user + sys), median |")
    print("|---|---|---|")
    for name, r in result["rows"].items():
        print(f"| {name} | {r['wall_median']:.3f} ({r['wall_min']:.3f}) | {r['cpu_median']:.3f} |")
    rr = {k: v["cpu_median"] for k, v in result["rows"].items()}
    run, setup = rr["`elastoquincke run ... --t-end 0.01`"], rr[SETUP]
    kernels, h5 = rr[KERNELS], rr[KERNELS + H5]
    print(f"\nsplit of the run, CPU medians (s): python {rr['`python -c pass`']:.3f}, numpy "
          f"{rr['`import numpy`'] - rr['`python -c pass`']:.3f}, numba's import "
          f"{rr['`import numba`'] - rr['`import numpy`']:.3f}, numba's target set-up "
          f"{setup - rr['`import numba`']:.3f}; the package's numerics and the loading of its kernels "
          f"{kernels - setup:.3f}; h5py + h5netcdf imports {h5 - kernels:.3f}; the rest {run - h5:.3f} (the "
          f"command line, parameters, the file, the progress bar). Python's collector defaults would add "
          f"{rr[SETUP + DEFAULTS] - setup:.3f} to numba's set-up")
    return result


if __name__ == "__main__":
    main()
