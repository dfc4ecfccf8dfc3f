"""Every CLI command refuses bad values of its options before it computes: exit code 2, one error line
naming the option, no traceback (issue: "every bad input a one-line error").

The table :data:`ROWS` has one row per (command, option): the command line of a valid call (cheap if it
ever ran, but a correct command stops while parsing), the option, and the bad values. Another command
joins as more rows. ``{tmp}`` in a value is the test's temporary folder, where ``file.txt`` is a plain
file, ``dir/`` a folder and ``ro/`` a folder without write permission.
"""

from __future__ import annotations

import os

import pytest
from click.testing import CliRunner

from elastoquincke.cli import main

NUM = ["nan", "inf", "-inf", "abc"]  # never a valid number
POS = NUM + ["0", "-1"]  # for a value that must be > 0
NONNEG = NUM + ["-1"]  # for a value that must be >= 0
INT_POS = ["0", "-1", "nan", "1.5"]  # for a count >= 1
GRID = ["0", "3", "-1", "nan"]  # grid points N >= 9
VALUES_POS = ["nan", "0", "-5", "600,nan", "5:1:1", "1:2:0", "a:b:c", ""]  # value/list/range, > 0
OUT_FILE = ["", "{tmp}/dir", "{tmp}/missing/x.{ext}", "{tmp}/file.txt/x.{ext}", "{tmp}/ro/x.{ext}"]
IMAGE_FILE = OUT_FILE + ["{tmp}/x.xyz", "{tmp}/x"]
OUT_DIR = ["", "{tmp}/file.txt", "{tmp}/file.txt/sub", "{tmp}/ro/sub"]
PHYS = [("--eps", POS + ["0.9"]), ("--R", NONNEG), ("--S", POS)]

LSA = ["lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "600,700"]
CRITICAL = ["critical", "--E", "1.5", "--alpha", "0.3"]
RIGID = ["rigid-rod", "--alpha", "0.3"]
STAB = ["stability", "--E", "1.5", "--alpha", "0.3", "--mu", "600"]
CONT = ["continue", "--E", "1.5", "--alpha", "0.3", "--mu", "500:700", "--branch", "stationary",
        "--out", "{tmp}/b.nc"]
EHD = ["ehd-validate", "--case", "1", "--n", "21"]
FIG = ["figure", "3", "--fast", "--no-progress", "--out", "{tmp}/figs", "--cache", "{tmp}/cache"]
REPRO = ["reproduce", "--fast", "--no-progress", "--out", "{tmp}/site", "--cache", "{tmp}/cache"]
REPORT = ["stability-report", "critical", "--out", "{tmp}/report"]
DESIGN = ["design"]
# commands of other areas: only the options their own tests leave out (see test_every_command_is_covered)
ANALYZE = ["analyze", "{tmp}/r.nc"]
PLOT = ["plot", "{tmp}/r.nc", "--out", "{tmp}/r.png"]
ANIMATE = ["animate", "{tmp}/r.nc", "--out", "{tmp}/r.gif", "--no-progress"]
DEMO = ["demo", "--out", "{tmp}/demo", "--no-progress"]
SWEEP = ["sweep", "--E", "1.5", "--mu", "600", "--alpha", "0.3", "--n", "21", "--t-end", "0.05",
         "--out", "{tmp}/sw", "--no-progress"]
THRESH = ["thresholds", "--E", "1.5", "--mu", "600,700", "--alpha", "0.3", "--n", "21", "--t-end", "0.05",
          "--out", "{tmp}/th", "--no-progress"]
M_RUN = ["minimal", "run", "--E", "1.5", "--alpha", "0.3", "--mu", "3000", "--t-end", "1",
         "--out", "{tmp}/m.nc"]
M_LSA = ["minimal", "lsa", "--E", "1.5", "--alpha", "0.3", "--mu", "3000"]
M_CRIT = ["minimal", "critical", "--E", "1.5", "--alpha", "0.3"]
M_DIAG = ["minimal", "diagram", "--E", "1.5", "--alpha", "0.3", "--fast", "--out", "{tmp}/d.png",
          "--no-progress"]

#: (valid command line, option or argument, bad values, extension for output paths)
ROWS: list[tuple[list[str], str, list[str], str]] = [
    (LSA, "--E", NONNEG, ""),
    (LSA, "--alpha", POS, ""),
    (LSA, "--mu", VALUES_POS, ""),
    (LSA, "--model", ["bogus", ""], ""),
    (LSA, "--plot", IMAGE_FILE, "png"),
    *[(LSA, o, v, "") for o, v in PHYS],
    (CRITICAL, "--E", ["nan", "-1", "1,nan", "abc"], ""),
    (CRITICAL, "--alpha", VALUES_POS, ""),
    (CRITICAL, "--model", ["bogus"], ""),
    (CRITICAL, "--plot", IMAGE_FILE, "pdf"),
    *[(CRITICAL, o, v, "") for o, v in PHYS],
    (RIGID, "--alpha", POS, ""),
    (RIGID, "--E", NONNEG, ""),
    *[(RIGID, o, v, "") for o, v in PHYS],
    (DESIGN, "--viscosity", ["nan mPa*s", "-3 mPa*s", "0 Pa*s", "3 m", "abc", ""], ""),
    (DESIGN, "--field", ["inf V/m", "-1 MV/m", "2 s"], ""),
    (DESIGN, "--solvent-permittivity", ["nan", "-2", "3 m"], ""),
    (DESIGN, "--model", ["bogus"], ""),
    (STAB, "--E", NONNEG, ""),
    (STAB, "--alpha", POS, ""),
    (STAB, "--mu", VALUES_POS, ""),
    (STAB, "--n", GRID, ""),
    (STAB, "--spectrum", ["-1", "nan"], ""),
    (STAB, "--frame", ["bogus"], ""),
    *[(STAB, o, v, "") for o, v in PHYS],
    (CONT, "--E", NONNEG, ""),
    (CONT, "--alpha", POS, ""),
    (CONT, "--mu", ["700:500", "0:500", "nan:500", "500", "500:inf", "500:700:0", "a:b"], ""),
    (CONT, "--branch", ["bogus", "stationary,bogus"], ""),
    (CONT, "--n", GRID, ""),
    (CONT, "--dt", POS, ""),
    (CONT, "--points", ["0", "1", "nan"], ""),
    (CONT, "--mu-start", POS, ""),
    (CONT, "--sim", VALUES_POS[:-1], ""),
    (CONT, "--t-end", POS, ""),
    (CONT, "--out", OUT_FILE + ["{tmp}/b.txt"], "nc"),
    (CONT, "--plot", IMAGE_FILE, "png"),
    *[(CONT, o, v, "") for o, v in PHYS],
    (EHD, "--case", ["0", "7", "1,9", "abc"], ""),
    (EHD, "--n", GRID, ""),
    (EHD, "--dt", POS, ""),
    (EHD, "--fit-periods", INT_POS, ""),
    (EHD, "--plot", OUT_DIR, ""),
    (FIG, "NUMBER", ["99", "0", "abc"], ""),
    (FIG, "--out", OUT_DIR, ""),
    (FIG, "--cache", OUT_DIR, ""),
    (FIG, "--workers", INT_POS, ""),
    (FIG, "--scheduler-file", ["{tmp}/missing.json", "{tmp}/dir"], ""),
    (REPRO, "--out", OUT_DIR, ""),
    (REPRO, "--only", ["99", "3,abc", "abc"], ""),
    (REPRO, "--cache", OUT_DIR, ""),
    (REPRO, "--workers", INT_POS, ""),
    (REPORT, "WHAT", ["bogus"], ""),
    (REPORT, "--out", OUT_DIR, ""),
    (ANALYZE, "PATH", ["{tmp}/dir"], ""),
    (PLOT, "PATH", ["{tmp}/dir"], ""),
    (PLOT, "--out", IMAGE_FILE, "png"),
    (ANIMATE, "PATH", ["{tmp}/dir"], ""),
    (ANIMATE, "--out", OUT_FILE + ["{tmp}/x.png"], "gif"),
    (ANIMATE, "--fps", ["nan", "-1", "1000", "abc"], ""),
    (ANIMATE, "--max-frames", ["-1", "nan"], ""),
    (DEMO, "--out", OUT_DIR, ""),
    (SWEEP, "--E", ["nan", "-1", "1.5,abc"], ""),
    (SWEEP, "--alpha", ["0", "nan"], ""),
    (SWEEP, "--n", ["3", "nan", "21.5"], ""),
    (SWEEP, "--save-every", ["0", "nan"], ""),
    (SWEEP, "--scheme", ["bogus"], ""),
    (SWEEP, "--stop", ["bogus"], ""),
    (SWEEP, "--model", ["bogus"], ""),
    (SWEEP, "--max-inextensibility-error", ["0", "nan"], ""),
    (SWEEP, "--stream-min-steps", ["-1", "nan"], ""),
    (SWEEP, "--scheduler-file", ["{tmp}/missing.json", "{tmp}/dir"], ""),
    (SWEEP, "--config", ["{tmp}/missing.toml", "{tmp}/dir"], ""),
    (THRESH, "--E", ["nan", "-1"], ""),
    (THRESH, "--mu", VALUES_POS[:-1], ""),  # "" gives "axis mu has no values", without the option
    (THRESH, "--alpha", ["0", "nan"], ""),
    (THRESH, "--dt", POS, ""),
    (THRESH, "--rounds", ["-1", "nan"], ""),
    (THRESH, "--per-round", INT_POS, ""),
    (THRESH, "--mu-tol", POS, ""),
    (THRESH, "--fit-points", ["-1", "nan", "1.5"], ""),  # 0: use the runs that exist
    (THRESH, "--workers", INT_POS, ""),
    (THRESH, "--out", OUT_DIR, ""),
    (M_RUN, "--E", NUM, ""),
    (M_RUN, "--theta0", NUM, ""),
    (M_RUN, "--eps-P", NUM, ""),
    (M_RUN, "--save-every", POS, ""),
    (M_RUN, "--initial", ["bogus"], ""),
    *[(M_RUN, o, v, "") for o, v in PHYS],
    (M_LSA, "--method", ["bogus"], ""),
    (M_LSA, "--alpha", POS, ""),
    *[(M_LSA, o, v, "") for o, v in PHYS],
    (M_CRIT, "--alpha", POS, ""),
    (M_CRIT, "--t-end", POS, ""),
    (M_CRIT, "--initial", ["bogus"], ""),
    (M_CRIT, "--S", ["abc", "nan", "0"], ""),
    (M_DIAG, "--mu-cri2", POS, ""),
    (M_DIAG, "--out", IMAGE_FILE, "png"),
]

# index of the positional argument a row replaces
_POSITIONAL = {"figure": 1, "stability-report": 1, "analyze": 1, "plot": 1, "animate": 1}


def _command_path(args: list[str]) -> str:
    """``run`` or ``minimal run``: the words before the first option or argument value."""
    return " ".join(args[:2]) if args[0] == "minimal" else args[0]


def _cases():
    for base, opt, values, ext in ROWS:
        for v in values:
            yield pytest.param(base, opt, v, ext, id=f"{_command_path(base)} {opt}={v!r}")


def _command_line(base: list[str], opt: str, value: str, tmp: str, ext: str) -> list[str]:
    fill = lambda s: s.replace("{tmp}", tmp).replace("{ext}", ext)  # noqa: E731
    args = [fill(a) for a in base]
    value = fill(value)
    if not opt.startswith("-"):  # a positional argument: replace it
        args[_POSITIONAL[args[0]]] = value
        return args
    if opt in args:
        args[args.index(opt) + 1] = value
        return args
    return [*args, opt, value]


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad-input")
    (d / "file.txt").write_text("a file, not a folder\n")
    (d / "dir").mkdir()
    (d / "ro").mkdir()
    (d / "ro").chmod(0o500)
    yield str(d)
    (d / "ro").chmod(0o700)


@pytest.mark.parametrize(("base", "opt", "value", "ext"), list(_cases()))
def test_bad_value_is_a_one_line_usage_error(base, opt, value, ext, tmp):
    if "{tmp}/ro" in value and os.geteuid() == 0:
        pytest.skip("running as root: every folder is writable")
    args = _command_line(base, opt, value, tmp, ext)
    before = _files(tmp)
    r = CliRunner().invoke(main, args, prog_name="elastoquincke")
    out = r.output
    assert r.exit_code == 2, f"{args}: exit {r.exit_code}\n{out}\n{r.exception!r}"
    assert "Traceback" not in out
    errors = [ln for ln in out.splitlines() if ln.startswith("Error:")]
    assert len(errors) == 1, out
    # the one error line names the option (or the argument), or the parameter of that name when the
    # value went through Params/Numerics ("E (field strength ...) must be ..., got -1")
    param = opt.lstrip("-").replace("-", "_")
    assert opt in errors[0] or any(f"Error: {param} {w}" in errors[0] for w in ("(", "must")), errors[0]
    # the hint points to the command's own help, not the top-level one
    cmd = _command_path(args)
    assert f"elastoquincke {cmd} -h" in out or f"elastoquincke {cmd} --help" in out, out
    # nothing was written where the bad value pointed
    # nothing was written (an output folder made while parsing may stay, empty)
    assert _files(tmp) == before, sorted(_files(tmp) - before)


def _files(folder: str) -> set[str]:
    return {os.path.join(d, f) for d, _, files in os.walk(folder) for f in files}


#: Commands whose bad-input test lives beside their other tests (rows here add only what they leave out)
ELSEWHERE = {
    "run": "test_cli_run.py::test_bad_values_of_every_run_option",
    "explore": "test_explore.py::test_explorer_rejects_bad_settings_without_queueing",
}


def test_every_command_is_covered():
    """Every command (and every ``minimal`` subcommand) has bad-input rows here or a named test
    elsewhere (issue 11: "a test that runs every CLI command with a set of bad values")."""
    from elastoquincke.cli import COMMANDS, main

    covered = {base[0] for base, *_ in ROWS}
    assert covered <= set(COMMANDS)
    assert covered | set(ELSEWHERE) == set(COMMANDS), set(COMMANDS) - covered - set(ELSEWHERE)
    here = os.path.dirname(__file__)
    for where in ELSEWHERE.values():
        name, func = where.split("::")
        with open(os.path.join(here, name), encoding="utf-8") as f:
            assert f"def {func}(" in f.read(), where
    minimal = main.get_command(None, "minimal")
    assert {base[1] for base, *_ in ROWS if base[0] == "minimal"} == set(minimal.commands)


def test_image_extensions_are_those_matplotlib_saves():
    """The extensions accepted for figures (checked without importing matplotlib) are ones its
    ``savefig`` writes."""
    import matplotlib.pyplot as plt

    from elastoquincke.cli._options import IMAGE

    fig = plt.figure()
    try:
        supported = set(fig.canvas.get_supported_filetypes())
    finally:
        plt.close(fig)
    assert {e.lstrip(".") for e in IMAGE} <= supported
