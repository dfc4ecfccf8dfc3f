"""Run every example of ``examples/`` and write its gallery page, ``docs/gallery/<name>.md`` + PNGs.

Usage (from the repository root, before ``mkdocs build`` or ``mkdocs serve``)::

    python docs/build_gallery.py              # run all examples (about 2-3 minutes on 2 cores)
    python docs/build_gallery.py regimes      # only the examples whose name contains "regimes"
    python docs/build_gallery.py --skip-run   # pages without output (a quick look at the site)

Each example runs in its own Python process, in a scratch directory, with ``MPLBACKEND=Agg``;
``plt.show()`` is a no-op there, and every figure still open when the script ends is saved as
``docs/gallery/<name>_<k>.png``. The page shows the example's docstring, its source, what it printed
and its figures. An example that fails (non-zero exit, an exception, over ``--timeout`` seconds) makes
this script exit with status 1 after printing the example's stderr, so the site is never built with a
broken example. Every example must also be listed in the ``nav`` of ``mkdocs.yml`` (checked here).
"""

from __future__ import annotations

import argparse
import ast
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
GALLERY = ROOT / "docs" / "gallery"

#: Runs one example as ``__main__`` and saves its open figures: argv = [script, figure prefix].
_RUNNER = r"""
import runpy, sys, warnings
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
plt.show = lambda *a, **k: None
script, prefix = sys.argv[1], sys.argv[2]
sys.argv = [script]
try:
    runpy.run_path(script, run_name="__main__")
finally:
    for k, num in enumerate(plt.get_fignums(), start=1):
        plt.figure(num).savefig(f"{prefix}_{k}.png", dpi=90, bbox_inches="tight")
        print(f"@@figure {prefix}_{k}.png", file=sys.stderr)
"""


def _docstring(path: Path) -> tuple[str, str]:
    """(title, description) from the example's module docstring."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or path.stem
    first, _, rest = doc.partition("\n")
    return first.strip().rstrip("."), rest.strip()


def _source_without_docstring(path: Path) -> str:
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text)
    body = tree.body
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        lines = text.splitlines()
        text = "\n".join(lines[body[0].end_lineno:])
    return text.strip("\n") + "\n"


def _check_nav(names: list[str]) -> list[str]:
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    return [n for n in names if f"gallery/{n}.md" not in nav]


def run_example(path: Path, timeout: float,
                out_dir: Path = GALLERY) -> tuple[bool, str, list[str], float, str]:
    """Run one example, its figures saved to ``out_dir/<name>_<k>.png``; (ok, stdout, figure file
    names, wall seconds, stderr)."""
    name = path.stem
    for old in out_dir.glob(f"{name}_*.png"):
        old.unlink()
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    env.setdefault("OMP_NUM_THREADS", "1")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"gallery-{name}-") as work:
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _RUNNER, str(path), str(out_dir / name)],
                cwd=work, env=env, capture_output=True, text=True, timeout=timeout,
            )
        except subprocess.TimeoutExpired as exc:
            err = (exc.stderr or b"").decode() if isinstance(exc.stderr, bytes) else (exc.stderr or "")
            return False, "", [], time.perf_counter() - t0, f"timed out after {timeout:g} s\n{err}"
    wall = time.perf_counter() - t0
    figures = [Path(line.split(" ", 1)[1]).name for line in proc.stderr.splitlines()
               if line.startswith("@@figure ")]
    stderr = "\n".join(line for line in proc.stderr.splitlines() if not line.startswith("@@figure "))
    return proc.returncode == 0, proc.stdout, figures, wall, stderr


def write_page(path: Path, stdout: str | None, figures: list[str], wall: float | None) -> None:
    name = path.stem
    title, description = _docstring(path)
    parts = [f"# {title}\n", description + "\n" if description else ""]
    parts.append(f"Run it: `python examples/{path.name}`"
                 + (f" (took {wall:.0f} s when this page was built)." if wall is not None else ".") + "\n")
    parts.append("```python\n" + _source_without_docstring(path) + "```\n")
    if stdout is None:
        parts.append('!!! note\n    This page was written with `--skip-run`: the example was not run.\n')
    else:
        if stdout.strip():
            parts.append("Output:\n\n```text\n" + stdout.rstrip() + "\n```\n")
        for fig in figures:
            parts.append(f"![{title}, figure {fig.rsplit('_', 1)[1][:-4]}]({fig})\n")
    (GALLERY / f"{name}.md").write_text("\n".join(p for p in parts if p), encoding="utf-8")


def _nav_order(paths: list[Path]) -> list[Path]:
    """The examples in the order of the site's navigation (mkdocs.yml)."""
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    return sorted(paths, key=lambda p: nav.find(f"gallery/{p.stem}.md"))


def write_index(paths: list[Path]) -> None:
    rows = [f"* [{_docstring(p)[0]}]({p.stem}.md) — `examples/{p.name}`" for p in paths]
    text = (
        "# Example gallery\n\n"
        "Short scripts in `examples/` of the repository, each run when this site is built "
        "(`python docs/build_gallery.py`): what a page shows is what its script printed and drew. "
        "They use only the public API (`from elastoquincke import Params, Numerics, simulate`, "
        "`elastoquincke.sweep`, `elastoquincke.stability`, `elastoquincke.theory`, "
        "`elastoquincke.minimal`).\n\n"
        "!!! note \"Small on purpose\"\n"
        "    So that the whole gallery runs in about 2–3 minutes on 2 cores, the examples use a coarse "
        "filament grid (N = 31–51 instead of the paper's 201), a time step of 10⁻² (2·10⁻³ in 3D) "
        "and short runs, "
        "with a larger initial kick ε_P than the paper's to reach the long-time state sooner. The "
        "regimes and the trends are those of the paper, the numbers are not: the coarse grid moves "
        "them (at Ē = 1.5, α = 0.3, μ̄ = 2000 the spin rate is 0.40 at N = 31 and 0.49 at N = 51). "
        "`elastoquincke figure N` makes the paper's figures at full resolution.\n\n"
        + "\n".join(rows) + "\n\n"
        "To add an example: a script in `examples/` that starts with a docstring (a title line, a blank "
        "line, then what it shows and how coarse it is), uses only the public API, keeps its figures open "
        "(`plt.show()` is a no-op here) and is listed under *Examples* in the `nav` of `mkdocs.yml`; a "
        "script that starts processes (a sweep) needs the `if __name__ == \"__main__\":` guard.\n"
    )
    (GALLERY / "index.md").write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("only", nargs="*", help="run only examples whose name contains one of these")
    ap.add_argument("--skip-run", action="store_true", help="write the pages without running the examples")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds allowed per example (default 600)")
    args = ap.parse_args(argv)

    paths = sorted(EXAMPLES.glob("*.py"))
    if not paths:
        print("build_gallery: no examples in examples/", file=sys.stderr)
        return 1
    missing = _check_nav([p.stem for p in paths])
    if missing:
        print(f"build_gallery: add to the nav of mkdocs.yml: {', '.join(f'gallery/{m}.md' for m in missing)}",
              file=sys.stderr)
        return 1
    paths = _nav_order(paths)
    GALLERY.mkdir(parents=True, exist_ok=True)
    write_index(paths)
    failed = []
    t_all = time.perf_counter()
    for path in paths:
        selected = not args.only or any(s in path.stem for s in args.only)
        if args.skip_run or not selected:
            if args.skip_run or not (GALLERY / f"{path.stem}.md").exists():
                write_page(path, None, [], None)
            continue
        print(f"build_gallery: running examples/{path.name} …", file=sys.stderr, flush=True)
        ok, out, figures, wall, err = run_example(path, args.timeout)
        if not ok:
            failed.append(path.name)
            print(f"build_gallery: examples/{path.name} FAILED after {wall:.1f} s:\n{err}", file=sys.stderr)
            continue
        write_page(path, out, figures, wall)
        print(f"build_gallery:   ok in {wall:.1f} s, {len(figures)} figure(s)", file=sys.stderr, flush=True)
    print(f"build_gallery: {len(paths)} example(s) in {time.perf_counter() - t_all:.0f} s", file=sys.stderr)
    if failed:
        print(f"build_gallery: {len(failed)} example(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
