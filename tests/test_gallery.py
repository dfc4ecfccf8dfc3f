"""The example gallery's builder (docs/build_gallery.py): it runs a script in its own process, keeps
what the script printed and the figures it left open, fails loudly on a failing script, and every
example is listed in the site's navigation. (The examples themselves run when the site is built:
``python docs/build_gallery.py``, in CI.)"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def gallery():
    spec = importlib.util.spec_from_file_location("build_gallery", ROOT / "docs" / "build_gallery.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_runs_a_script_and_keeps_output_and_figures(gallery, tmp_path):
    script = tmp_path / "tiny.py"
    script.write_text('"""A tiny example.\n\nIt draws two figures."""\n'
                      "import matplotlib.pyplot as plt\n"
                      "print('hello from the example')\n"
                      "plt.figure(); plt.plot([0, 1], [1, 0])\n"
                      "plt.figure(); plt.plot([0, 1], [0, 1])\n"
                      "plt.show()\n")
    ok, out, figures, wall, err = gallery.run_example(script, timeout=60, out_dir=tmp_path)
    assert ok, err
    assert out == "hello from the example\n"
    assert figures == ["tiny_1.png", "tiny_2.png"]
    assert all((tmp_path / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in figures)
    assert gallery._docstring(script) == ("A tiny example", "It draws two figures.")


def test_a_failing_script_fails(gallery, tmp_path):
    script = tmp_path / "broken.py"
    script.write_text("print('before')\nraise RuntimeError('this example is broken')\n")
    ok, out, figures, wall, err = gallery.run_example(script, timeout=60, out_dir=tmp_path)
    assert not ok and "RuntimeError: this example is broken" in err and out == "before\n"
    script.write_text("import time\ntime.sleep(30)\n")
    ok, out, figures, wall, err = gallery.run_example(script, timeout=1, out_dir=tmp_path)
    assert not ok and "timed out" in err


def test_every_example_is_in_the_nav_and_has_a_docstring(gallery):
    names = [p.stem for p in sorted((ROOT / "examples").glob("*.py"))]
    assert names, "no examples"
    assert gallery._check_nav(names) == []
    for p in sorted((ROOT / "examples").glob("*.py")):
        title, description = gallery._docstring(p)
        assert title != p.stem and description, f"{p.name}: needs a docstring (title line, then text)"


def test_api_reference_pages_name_importable_public_modules():
    """Each page of docs/api documents a module under its public path (``::: elastoquincke.x``), which
    must import: a module moved without its public name would break the site's build."""
    import importlib
    import re

    names = []
    for page in sorted((ROOT / "docs" / "api").glob("*.md")):
        names += re.findall(r"^::: (\S+)", page.read_text(encoding="utf-8"), flags=re.M)
    assert {"elastoquincke.analysis", "elastoquincke.sweep", "elastoquincke.minimal",
            "elastoquincke.numerics", "elastoquincke.params"} <= set(names)
    for name in names:
        assert name.startswith("elastoquincke.") and not any(p.startswith("_") for p in name.split("."))
        importlib.import_module(name)
