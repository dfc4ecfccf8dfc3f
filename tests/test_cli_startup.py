"""Start-up of the CLI (issue: ``elastoquincke --help`` imports nothing heavy) and its command table."""

from __future__ import annotations

import subprocess
import sys

import click
import pytest
from click.testing import CliRunner

from elastoquincke.cli import COMMANDS, main
from elastoquincke.cli._app import summary

HEAVY = ("matplotlib", "pint", "xarray", "dask", "numba", "scipy", "numpy", "h5py", "elastoquincke.theory",
         "elastoquincke.stability", "elastoquincke.sweep", "elastoquincke.figures",
         "elastoquincke.numerics.fast",
         "elastoquincke.simulation")


def test_help_imports_no_command_module_and_nothing_heavy():
    code = (
        "import sys\n"
        "from elastoquincke.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        f"heavy = {HEAVY!r}\n"
        "print(sorted(m for m in sys.modules if m.startswith(heavy) or m.startswith('elastoquincke.cli.')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "Commands:" in out
    assert out.strip().splitlines()[-1] == "['elastoquincke.cli._app']"


def test_every_row_of_the_table_is_a_command_of_that_name():
    ctx = click.Context(main)
    for name, (module, text) in COMMANDS.items():
        cmd = main.get_command(ctx, name)
        assert cmd is not None and cmd.name == name, (name, module)
        assert sys.modules[f"elastoquincke.cli.{module}"]
        # one short line in `elastoquincke --help`, a whole phrase
        assert len(text) <= 60 and text.endswith(".") and not text.endswith(("Fig.", "eq.")), name
    assert set(main.list_commands(ctx)) == set(COMMANDS)


def test_help_lists_the_table_summaries_on_one_line_each():
    r = CliRunner().invoke(main, ["--help"], prog_name="elastoquincke", terminal_width=100)
    assert r.exit_code == 0
    for name, (_module, text) in COMMANDS.items():
        assert f"{name}  " in r.output and text in r.output, name


@pytest.mark.parametrize(
    ("help_text", "expected"),
    [
        ("Fig. 16a: magnitudes of Omega versus mu. More text.", "Fig. 16a: magnitudes of Omega versus mu."),
        ("A short run (the swimmer of Fig. 7b): writes files. Then more.",
         "A short run (the swimmer of Fig. 7b): writes files."),
        ("Uses eq. hsig and e.g. the full model.\n\nSecond paragraph.",
         "Uses eq. hsig and e.g. the full model."),
    ],
)
def test_summary_of_a_sub_command_is_not_cut_after_an_abbreviation(help_text, expected):
    assert summary(click.Command("x", help=help_text)) == expected


def test_an_unknown_command_is_a_usage_error():
    r = CliRunner().invoke(main, ["no-such-command"], prog_name="elastoquincke")
    assert r.exit_code == 2 and "No such command" in r.output


def test_every_command_module_has_its_rows_in_the_table():
    """A command module that is not in :data:`COMMANDS` would never be imported, its commands lost."""
    from pathlib import Path

    import elastoquincke.cli as cli

    modules = {p.stem for p in Path(cli.__file__).parent.glob("*.py") if not p.stem.startswith("_")}
    assert modules == {module for module, _text in COMMANDS.values()}


def test_a_run_loads_one_stepping_kernel_and_no_asyncio(tmp_path):
    """Start-up of a `run` (issue 12.1): the progress bar is plain tqdm outside a notebook (tqdm.auto
    imports asyncio), and the bdf2 stepper steps through its compiled ``bdf_advance`` only, so numba
    loads one stepping kernel from its cache (``bdf_step`` is compiled into it, never loaded alone)."""
    out = tmp_path / "r.nc"
    args = ["run", "--E", "1.5", "--mu", "825", "--alpha", "0.3", "--n", "31", "--t-end", "0.2", "--out",
            str(out), "--progress"]
    code = (
        "import sys\n"
        "from elastoquincke.cli import main\n"
        f"try:\n    main({args!r})\n"
        "except SystemExit as e:\n    assert not e.code, e.code\n"
        "from elastoquincke.numerics import _bdf2_kernels as k\n"
        "print(sorted(m for m in ('asyncio', 'tqdm.auto', 'tqdm.asyncio', 'tqdm') if m in sys.modules),\n"
        "      len(k.bdf_step.overloads), len(k.bdf_advance.overloads))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "simulating" in res.stderr  # the bar was drawn
    assert res.stdout.strip().splitlines()[-1] == "['tqdm'] 0 1"


def test_import_of_the_package_loads_its_parameters_only():
    """``import elastoquincke`` (issue 12.1): the parameter module and the scheme table, nothing heavy
    and no TOML parser (``load_toml`` imports it when it reads a file)."""
    code = (
        "import sys\n"
        "import elastoquincke\n"
        f"heavy = {HEAVY + ('click', 'tomllib', 'tqdm')!r}\n"
        "print(sorted(m for m in sys.modules if m.startswith(heavy)))\n"
        "print(sorted(m for m in sys.modules if m.startswith('elastoquincke')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    heavy, ours = out.strip().splitlines()[-2:]
    assert heavy == "[]"
    assert ours == str(sorted(["elastoquincke", "elastoquincke._version", "elastoquincke.errors",
                               "elastoquincke.numerics", "elastoquincke.numerics.registry",
                               "elastoquincke.params"]))


def test_a_run_imports_no_library_it_does_not_use(tmp_path):
    """A `run` writes its file with h5py/h5netcdf: no xarray or pandas (no Dataset is built), no
    plotting, units, TOML, sparse matrices, analysis or theory modules (issue 12.1)."""
    out = tmp_path / "r.nc"
    args = ["run", "--E", "1.5", "--mu", "825", "--alpha", "0.3", "--n", "31", "--t-end", "0.1", "--out",
            str(out), "--no-progress"]
    unused = ("xarray", "pandas", "matplotlib", "pint", "dask", "tomllib", "scipy.sparse",
              "scipy.integrate", "scipy.optimize", "elastoquincke.theory", "elastoquincke.analysis",
              "elastoquincke.stability", "elastoquincke.sweep", "elastoquincke.figures",
              "elastoquincke.explore", "elastoquincke.minimal", "elastoquincke.physics.hydro")
    code = (
        "import sys\n"
        "from elastoquincke.cli import main\n"
        f"try:\n    main({args!r})\n"
        "except SystemExit as e:\n    assert not e.code, e.code\n"
        f"print(sorted(m for m in sys.modules if m.startswith({unused!r})))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip().splitlines()[-1] == "[]"
    assert out.exists()


_FREEZE_PROBE = (
    "import gc, sys\n"
    "import __main__\n"
    "from elastoquincke.cli import main\n"
    "from elastoquincke.cli._app import GC_YOUNG_THRESHOLD\n"
    "young = GC_YOUNG_THRESHOLD if {program} else gc.get_threshold()[0]\n"
    "{setup}"
    "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
    "print('frozen', gc.get_freeze_count() > 0, 'young', gc.get_threshold()[0] == young)\n"
)


@pytest.mark.parametrize(
    ("setup", "frozen"),
    [
        # as the console script: its __main__ calls this main, argv[0] is the script `elastoquincke`
        ("__main__.main = main\nsys.argv[0] = '/somewhere/bin/elastoquincke'\n", True),
        # main() called from some other program (a script, a test): the collector is left alone
        ("", False),
        ("__main__.main = main\n", False),
    ],
    ids=["console-script", "other-program", "other-program-named-main"],
)
def test_the_program_tunes_the_garbage_collector_and_other_callers_do_not(setup, frozen):
    """When ``main`` is the program's entry point, the collector's young generation is
    ``GC_YOUNG_THRESHOLD`` while the command runs and its objects are frozen (``gc.freeze``) once it is
    done, so that the interpreter's exit does not walk them (issue 12.1); a ``main`` called from
    another program leaves the garbage collector as it was."""
    code = _FREEZE_PROBE.format(setup=setup, program=frozen)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == f"frozen {frozen} young True"


def test_python_dash_m_is_the_program_and_cli_runner_is_not():
    import gc

    from elastoquincke.cli._app import _is_the_program

    assert not _is_the_program(main)  # pytest's process
    before = gc.get_freeze_count(), gc.get_threshold()
    assert CliRunner().invoke(main, ["--help"]).exit_code == 0
    assert (gc.get_freeze_count(), gc.get_threshold()) == before
    for module in ("elastoquincke", "elastoquincke.cli"):
        code = (
            "import runpy, sys, gc\n"
            "sys.argv = ['x', '--help']\n"
            f"try:\n    runpy.run_module({module!r}, run_name='__main__', alter_sys=True)\n"
            "except SystemExit:\n    pass\n"
            "print('frozen', gc.get_freeze_count() > 0)\n"
        )
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        assert out.strip().splitlines()[-1] == "frozen True", module
