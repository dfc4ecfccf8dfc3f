"""Regenerate every paper figure and write ``index.html``: each figure beside the paper's caption, and a
table of the numbers the paper quotes next to ours.

All runs go through the cache (:mod:`elastoquincke.figures.cache`), so ``reproduce`` is restartable:
killed at any point and started again, it recomputes only the runs that had not finished (a run cut
short continues from its checkpoint) and redraws the figures. Timing per figure is printed to stderr
and stored in ``reproduce.json``.
"""

from __future__ import annotations

import datetime
import html
import importlib
import json
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .._version import __version__
from ..sweep import SweepRunner, _atomic_write_text, _json_safe
from .cache import FigureOutput, cache_root
from .captions import (
    ALL_FIGURES,
    CAPTIONS,
    EXTRA_CAPTIONS,
    EXTRA_FIGURES,
    FIGURES,
    HYDRO_TEXT,
    THREE_D_TEXT,
    Number,
)

__all__ = ["reproduce", "figure_id", "figure_module", "write_index", "appendix_c_numbers", "THREE_D_SECTION",
           "HYDRO_SECTION", "EXTRA_SECTIONS", "SECTION_TABLES"]

#: Heading (and anchor ``beyond-3d``) of the page's section on the three-dimensional model.
THREE_D_SECTION = "Beyond the paper: three dimensions"
#: Heading (and anchor ``beyond-hydro``) of the page's section on hydrodynamic interactions.
HYDRO_SECTION = "Beyond the paper: hydrodynamic interactions"
#: The page's section of each figure beyond the paper: id → (anchor, heading, text). The section holds
#: the text, the figure's table (:data:`SECTION_TABLES`) when it has one, and the figure.
EXTRA_SECTIONS: dict[str, tuple[str, str, str]] = {
    "3d": ("beyond-3d", THREE_D_SECTION, THREE_D_TEXT),
    "hydro": ("beyond-hydro", HYDRO_SECTION, HYDRO_TEXT),
}
#: Side-by-side tables of the sections: id → ((key, column head), …); the rows are the figure output's
#: ``table`` (dicts with those keys).
SECTION_TABLES: dict[str, tuple[tuple[str, str], ...]] = {
    "hydro": (("quantity", "quantity"), ("local", "without interactions (the paper's model)"),
              ("rpy", "with RPY interactions"), ("note", "note")),
}


def figure_id(number: int | str) -> int | str:
    """A figure's id: the paper's number as an int (``6``, ``"6"``), or the name of a figure beyond the
    paper (``"3d"``, ``"hydro"``, any case); anything else is a ``ValueError``."""
    text = str(number).strip().lower()
    if text.isdigit() and int(text) in FIGURES:
        return int(text)
    if text in EXTRA_FIGURES:
        return text
    raise ValueError(f"figure must be one of {', '.join(map(str, ALL_FIGURES))}, got {number}")


def figure_module(number: int | str):
    """The module ``elastoquincke.figures.fig<number>`` (``fig3d`` for ``"3d"``, ``fighydro`` for
    ``"hydro"``)."""
    return importlib.import_module(f"{__package__}.fig{figure_id(number)}")


def appendix_c_numbers() -> list[Number]:
    """Appendix C table: the rigid-rod threshold Ē_cri^rod(α) (ε_sl = 0.01)."""
    paper = {0.1: "5.278", 0.3: "1.803", 0.5: "1.348", 0.7: "1.202", 0.9: "1.136"}
    from ..theory.rigid_rod import critical_field

    out = []
    for a, p in paper.items():
        out.append(Number("App. C", f"Ē_cri^rod at α = {a:g}", p, f"{critical_field(a):.3f}", "ε_sl = 0.01"))
    return out


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.15em; margin-top: 2em; border-bottom: 1px solid #ccc; }
figure { margin: 0.5em 0 1.5em 0; display: flex; gap: 1.2em; align-items: flex-start; flex-wrap: wrap; }
figure img { max-width: 760px; width: 100%; border: 1px solid #ddd; }
figcaption { flex: 1 1 300px; font-size: 0.92em; line-height: 1.4; }
blockquote { margin: 0.3em 0 0.6em 0; padding-left: 0.8em; border-left: 3px solid #bbb; color: #444; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; } .fast { color: #b00; } .error { color: #b00; white-space: pre-wrap; }
.notes { font-size: 0.85em; color: #555; } .timing { font-size: 0.85em; color: #777; }
"""

# Sets data-images on <body> and the document title once every image has loaded (or failed), so that a
# headless browser can tell from --dump-dom whether any image is broken.
_CHECK = """
function elastoquinckeCheckImages() {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (im) { return !(im.complete && im.naturalWidth > 0); });
  document.body.setAttribute('data-images', bad.length ? 'broken' : 'ok');
  document.body.setAttribute('data-images-loaded', String(imgs.length - bad.length));
  document.body.setAttribute('data-images-total', String(imgs.length));
  document.title = (bad.length ? 'BROKEN IMAGES: ' +
      bad.map(function (im) { return im.getAttribute('src'); }).join(' ') :
      'all ' + imgs.length + ' images loaded') + ' - elastoquincke reproduce';
}
window.addEventListener('load', elastoquinckeCheckImages);
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _section(k: str, result: dict[str, Any]) -> list[str]:
    """The head of the page's section of the figure ``k`` beyond the paper: heading, text and its
    side-by-side table (:data:`EXTRA_SECTIONS`, :data:`SECTION_TABLES`)."""
    anchor, heading, text = EXTRA_SECTIONS.get(k, (f"beyond-{k}", f"Beyond the paper: {k}", ""))
    out = [f'<h2 id="{_e(anchor)}">{_e(heading)}</h2>' + (f"<p>{_e(text)}</p>" if text else "")]
    cols = SECTION_TABLES.get(k)
    rows = result.get("table") or []
    if cols and rows:
        out.append(
            f'<table id="{_e(anchor)}-table"><tr>'
            + "".join(f"<th>{_e(head)}</th>" for _, head in cols) + "</tr>"
            + "".join("<tr>" + "".join(f"<td>{_e(row.get(key, ''))}</td>" for key, _ in cols) + "</tr>"
                      for row in rows)
            + "</table>"
        )
    return out


def write_index(
    out_dir: str | Path,
    results: Sequence[dict[str, Any]],
    *,
    fast: bool,
    total_s: float,
    extra_numbers: Sequence[Number] = (),
) -> Path:
    """Write ``out_dir/index.html`` from the per-figure results (see :func:`reproduce`)."""
    out_dir = Path(out_dir)
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>elastoquincke reproduce</title>",
        f"<style>{_STYLE}</style>",
        f"<script>{_CHECK}</script>",
        "</head><body>",
        "<h1>Zhu &amp; Stone, <i>Harnessing elasticity to generate self-oscillation via an "
        "electrohydrodynamic instability</i> (J. Fluid Mech.) — figures regenerated by elastoquincke</h1>",
        f"<p>elastoquincke {_e(__version__)}, {now}; {len(results)} figure(s) in {total_s:.1f} s.</p>",
    ]
    if fast:
        parts.append(
            '<p class="fast"><b>Fast version</b>: coarse grids (N = 21), runs of a few time units and '
            "few points; the pictures check the pipeline, not the physics. Run "
            "<code>elastoquincke reproduce --out DIR</code> without <code>--fast</code> for the paper's "
            "figures.</p>"
        )
    # the numbers table
    rows = []
    for r in results:
        rows += [n for n in r.get("numbers", [])]
    rows += [n.to_dict() for n in extra_numbers]
    parts.append('<h2 id="numbers">Numbers quoted in the paper, next to ours</h2>')
    parts.append(
        "<table><tr><th>figure</th><th>quantity</th><th>paper</th><th>elastoquincke</th><th>note</th></tr>"
    )
    for n in rows:
        parts.append(
            f"<tr><td>{_e(n['figure'])}</td><td>{_e(n['quantity'])}</td><td>{_e(n['paper'])}</td>"
            f"<td>{_e(n['ours'])}</td><td>{_e(n.get('note', ''))}</td></tr>"
        )
    parts.append("</table>")
    # the figures
    parts.append("<h2>Figures</h2>")
    parts.append(
        "<table><tr><th>figure</th><th>status</th><th>time (s)</th></tr>"
        + "".join(
            f'<tr><td><a href="#fig{r["figure"]}">Fig. {r["figure"]}</a></td><td>{_e(r["status"])}</td>'
            f"<td>{r['elapsed_s']:.1f}</td></tr>"
            for r in results
        )
        + "</table>"
    )
    paper = [r for r in results if r["figure"] not in EXTRA_FIGURES]
    extra = [r for r in results if r["figure"] in EXTRA_FIGURES]
    for r in paper + extra:
        k = r["figure"]
        if k in EXTRA_FIGURES:
            parts += _section(k, r)
        parts.append(f'<h2 id="fig{k}">Figure {k}</h2><figure>')
        if r["status"] == "ok":
            parts.append(f'<img src="fig{k}.png" alt="Figure {k} regenerated by elastoquincke">')
        else:
            parts.append(f'<p class="error">Figure {k} failed:\n{_e(r.get("error", ""))}</p>')
        if k in EXTRA_FIGURES:
            parts.append(f"<figcaption><b>Figure {k} (beyond the paper):</b> {_e(EXTRA_CAPTIONS.get(k, ''))}")
        else:
            parts.append(
                f"<figcaption><b>Paper, Figure {k}:</b><blockquote>“{_e(CAPTIONS.get(k, ''))}”</blockquote>"
            )
        notes = r.get("notes") or []
        if notes:
            parts.append(
                '<div class="notes"><b>Notes:</b><ul>'
                + "".join(f"<li>{_e(x)}</li>" for x in notes)
                + "</ul></div>"
            )
        parts.append(
            f'<p class="timing">regenerated in {r["elapsed_s"]:.1f} s; '
            f"<code>elastoquincke figure {k}{' --fast' if fast else ''}</code></p></figcaption></figure>"
        )
    parts.append("</body></html>")
    path = out_dir / "index.html"
    _atomic_write_text(path, "\n".join(parts) + "\n")
    return path


def reproduce(
    out_dir: str | Path,
    *,
    fast: bool = False,
    cache_dir: str | Path | None = None,
    figures: Sequence[int | str] | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    scheduler_file: str | None = None,
    progress: bool = False,
    echo: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Regenerate ``figures`` (default: all of :data:`ALL_FIGURES`, the paper's, ``"3d"`` and ``"hydro"``)
    into ``out_dir`` and write ``index.html`` (each figure beyond the paper in a section of its own).

    A figure that fails is reported in the page and in the result (``status``), the others go on.
    Returns ``{"index": path, "figures": [...], "total_s": …, "failed": [...]}``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    echo = echo or (lambda s: print(s, file=sys.stderr, flush=True))
    figures = [figure_id(f) for f in (figures or ALL_FIGURES)]
    for f in figures:
        figure_module(f)  # validate early
    if workers is None and scheduler is None and scheduler_file is None:
        workers = 1 if fast else None
    runner = SweepRunner(workers, scheduler=scheduler, scheduler_file=scheduler_file)
    results: list[dict[str, Any]] = []
    t_all = time.perf_counter()
    echo(
        f"reproduce: {len(figures)} figure(s) into {out_dir} ({'fast' if fast else 'full'} version), cache "
        f"{cache_root(cache_dir)}, runs on {runner.describe()}"
    )
    try:
        for f in figures:
            t0 = time.perf_counter()
            try:
                out: FigureOutput = figure_module(f).make(
                    out_dir, fast=fast, cache_dir=cache_dir, runner=runner, progress=progress
                )
                res = {"figure": f, "status": "ok", **out.to_dict()}
                res["numbers"] = [n.to_dict() for n in out.numbers]
            except KeyboardInterrupt:
                raise
            except Exception as exc:
                res = {
                    "figure": f,
                    "status": "failed",
                    "error": f"{type(exc).__name__}: {exc}\n" + traceback.format_exc(limit=6),
                    "numbers": [],
                    "notes": [],
                }
            res["elapsed_s"] = time.perf_counter() - t0
            results.append(res)
            echo(
                f"  fig {f!s:>2}: {res['elapsed_s']:8.1f} s  {res['status']}"
                + ("" if res["status"] == "ok" else "  " + res["error"].splitlines()[0])
            )
    finally:
        runner.close()
    total = time.perf_counter() - t_all
    index = write_index(out_dir, results, fast=fast, total_s=total, extra_numbers=appendix_c_numbers())
    summary = {
        "index": str(index),
        "fast": fast,
        "total_s": total,
        "figures": results,
        "failed": [r["figure"] for r in results if r["status"] != "ok"],
    }
    _atomic_write_text(out_dir / "reproduce.json", json.dumps(_json_safe(summary), indent=1))
    echo(f"reproduce: {len(results)} figure(s) in {total:.1f} s; wrote {index}")
    if summary["failed"]:
        echo(f"reproduce: failed: {', '.join(map(str, summary['failed']))}")
    return summary
