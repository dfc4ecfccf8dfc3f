"""The figure of the three-dimensional model (figures/fig3d.py) and the reproduce page's section
"Beyond the paper: three dimensions"."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.figures.captions import ALL_FIGURES, EXTRA_CAPTIONS, FIGURES, THREE_D_TEXT
from elastoquincke.figures.reproduce import THREE_D_SECTION, figure_id, figure_module, write_index

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_figure_ids():
    assert figure_id("3d") == "3d" and figure_id("3D") == "3d" and figure_id(6) == 6 and figure_id("16") == 16
    assert figure_module("3d").__name__.endswith(".fig3d")
    assert ALL_FIGURES == FIGURES + ("3d", "hydro")
    for bad in ("2", "4d", "", 17):
        with pytest.raises(ValueError, match="figure must be one of"):
            figure_id(bad)


def test_cli_rejects_an_unknown_figure_in_one_line(tmp_path):
    r = CliRunner().invoke(main, ["reproduce", "--fast", "--only", "3,4d", "--out", str(tmp_path)])
    assert r.exit_code == 2
    assert "no figure 4d" in r.output and "Traceback" not in r.output


def test_reproduce_page_has_the_three_d_section(tmp_path):
    results = [
        {"figure": 6, "status": "ok", "elapsed_s": 1.0, "numbers": [], "notes": []},
        {"figure": "3d", "status": "ok", "elapsed_s": 2.0, "numbers": [
            {"figure": "3D", "quantity": "axial spin rate", "paper": "—", "ours": "0.78597", "note": ""}],
         "notes": ["a note"]},
    ]
    page = write_index(tmp_path, results, fast=True, total_s=3.0).read_text()
    head = page.index(f'<h2 id="beyond-3d">{THREE_D_SECTION}</h2>')
    # the section comes after the paper's figures and holds the 3D figure, its caption and the answer
    assert page.index('src="fig6.png"') < head < page.index('src="fig3d.png"')
    assert "Figure 3d (beyond the paper)" in page and EXTRA_CAPTIONS["3d"][:60] in page
    assert "axial spinning" in THREE_D_TEXT and THREE_D_TEXT[:60] in page
    assert "0.78597" in page and "<code>elastoquincke figure 3d --fast</code>" in page


@pytest.mark.slow
def test_fast_fig3d_writes_a_png_with_drawn_panels(tmp_path):
    # ≈ 20 s: 12 short runs (N = 21, t = 40) + a transient run, the stability tools at N = 21
    import numpy as np
    from PIL import Image

    cache, out = tmp_path / "cache", tmp_path / "out"
    args = ["figure", "3d", "--fast", "--cache", str(cache), "--out", str(out), "--no-progress", "--json"]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    png = out / "fig3d.png"
    assert png.read_bytes()[:8] == PNG_MAGIC
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["figure"] == "3d" and info["fast"] is True and Path(info["path"]).name == "fig3d.png"
    with Image.open(png) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    h, w = rgb.shape[:2]
    sat = rgb.max(axis=2) - rgb.min(axis=2) > 80
    # the five panels (a: top left two thirds, b: top right, c, d, e: bottom row), inside their frames,
    # each hold coloured data (curves, symbols, shapes)
    boxes = {"a": (0.06, 0.47, 0.05, 0.62), "b": (0.06, 0.47, 0.68, 0.97), "c": (0.52, 0.9, 0.05, 0.32),
             "d": (0.52, 0.9, 0.36, 0.6), "e": (0.52, 0.9, 0.68, 0.95)}
    for name, (y0, y1, x0, x1) in boxes.items():
        n = int(sat[int(y0 * h):int(y1 * h), int(x0 * w):int(x1 * w)].sum())
        assert n >= 40, f"panel ({name}) has no coloured data ({n} pixels)"
    # physics: the axial spinning's rate is the lone sphere's up to the scheme's −0.27Δt
    # (docs/three_d.md: 0.785970 at Δt = 5e-3, independent of N, the filament being straight)
    rate = [x for x in info["numbers"] if x["quantity"].startswith("axial spin rate")]
    assert rate and float(rate[0]["ours"]) == pytest.approx(0.785970, abs=2e-6)
    # a second call finds every run and every stability result in the cache: it only redraws
    stamps = {p: p.stat().st_mtime_ns for p in (cache / "store").rglob("*.nc")}
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    assert {p: p.stat().st_mtime_ns for p in (cache / "store").rglob("*.nc")} == stamps
