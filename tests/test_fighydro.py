"""The figure of the paper's numbers with and without hydrodynamic interactions (figures/fighydro.py)
and the reproduce page's section "Beyond the paper: hydrodynamic interactions".

One fast version (N = 21, runs of t = 10: ≈ 15 s on one core) is made for the module and read by every
test; a second pass through ``reproduce`` finds everything in the cache.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.figures import fighydro
from elastoquincke.figures.captions import (
    ALL_FIGURES,
    EXTRA_CAPTIONS,
    EXTRA_FIGURES,
    HYDRO_TEXT,
    THREE_D_TEXT,
)
from elastoquincke.figures.reproduce import (
    HYDRO_SECTION,
    THREE_D_SECTION,
    figure_id,
    figure_module,
    reproduce,
    write_index,
)
from elastoquincke.sweep import Store

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    """The fast figure made once through the CLI: (cache, out dir, its JSON)."""
    root = tmp_path_factory.mktemp("fighydro")
    cache, out = root / "cache", root / "out"
    args = ["figure", "hydro", "--fast", "--cache", str(cache), "--out", str(out), "--no-progress", "--json"]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    return cache, out, json.loads(r.stdout.strip().splitlines()[-1])


def test_figure_id_and_registration():
    assert figure_id("hydro") == "hydro" and figure_id("HYDRO") == "hydro"
    assert figure_module("hydro").__name__.endswith(".fighydro")
    assert "hydro" in EXTRA_FIGURES and ALL_FIGURES[-1] == "hydro" and "hydro" in EXTRA_CAPTIONS
    # the caption states the cost of the interacting step that sets N (docs/hydrodynamics.md, "Cost")
    assert "1.3 ms at N = 101 and 5 ms at N = 201" in EXTRA_CAPTIONS["hydro"]


def test_fast_figure_is_drawn(fast):
    import numpy as np
    from PIL import Image

    _, out, info = fast
    png = out / "fighydro.png"
    assert png.read_bytes()[:8] == PNG_MAGIC and Path(info["path"]).name == "fighydro.png"
    assert info["figure"] == "hydro" and info["fast"] is True and (out / "fighydro.json").exists()
    with Image.open(png) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    h, w = rgb.shape[:2]
    sat = rgb.max(axis=2) - rgb.min(axis=2) > 80
    # panel (a) (left third) holds both models' Ē_cri^rod curves in colour; panel (b) (middle third) the
    # μ̄_cri1 lines of the exact stability of both models and the coloured run symbols
    for name, (x0, x1) in {"a": (0.03, 0.32), "b": (0.36, 0.64)}.items():
        n = int(sat[int(0.08 * h):int(0.85 * h), int(x0 * w):int(x1 * w)].sum())
        assert n >= 150, f"panel ({name}) has no coloured data ({n} pixels)"
    # the side-by-side table: every row has both columns filled
    assert len(info["table"]) == 11
    for row in info["table"]:
        assert set(row) == {"quantity", "local", "rpy", "note"} and row["local"] and row["rpy"]
        assert "N = " in row["local"] + row["note"] or "blobs" in row["note"]


def test_rigid_rod_thresholds_against_independent_computations(fast):
    from elastoquincke.physics.hydro import rod_critical_field

    values = fast[2]["values"]
    local, rpy = values["rod"]["local"], values["rod"]["rpy"]
    for a, e_local in zip(fighydro.ROD_ALPHAS, local, strict=True):
        # the blob code with the interaction terms off is Appendix C's closed form to round-off
        # (docs/hydrodynamics.md, "Sphere + rigid rod": for odd N)
        off = rod_critical_field(a, 0.01, 201, filament="local", coupling=False)
        assert e_local == pytest.approx(off, rel=1e-12)
    # Appendix C as printed (paper, 3 decimals)
    assert [round(x, 3) for x in local] == [5.278, 1.803, 1.348, 1.202, 1.136]
    # with interactions at α = 0.3 (docs/hydrodynamics.md, "Sphere + rigid rod"): 1.8371 Richardson-
    # extrapolated from 401, 801 blobs, 201 blobs within 4e-4 (relative) of it; and 1.83639, what
    # `rigid-rod --alpha 0.3 --hydrodynamics rpy` prints at its default 201 blobs (6 digits)
    assert rpy[1] == pytest.approx(1.8371, rel=4e-4)
    assert rpy[1] == pytest.approx(1.83639, abs=5e-6)


def test_local_and_rpy_runs_never_share_a_cache_entry(fast):
    cache, _, info = fast
    runs = info["values"]["runs"]
    keys = {m: {r["key"] for r in runs[m].values()} for m in fighydro.MODELS}
    assert keys["local"] and keys["rpy"] and not keys["local"] & keys["rpy"]
    # the same μ̄ in both models: different points, each stored with its own model
    assert set(runs["local"]) & set(runs["rpy"]) >= {"635", "825", "2000"}
    store = Store(cache / "store")
    for m in fighydro.MODELS:
        for k in keys[m]:
            assert store.read_row(k)["hydrodynamics"] == m
    assert len(list(store.points_dir.glob("*.nc"))) == len(keys["local"]) + len(keys["rpy"])
    pts = fighydro.points(True)
    assert pts["local", 825.0].key != pts["rpy", 825.0].key


def test_reproduce_page_has_the_hydro_section_from_the_cache(fast, tmp_path):
    cache, _, _ = fast
    stamps = {p: p.stat().st_mtime_ns for p in (cache / "store").rglob("*.nc")}
    res = reproduce(tmp_path, fast=True, cache_dir=cache, figures=["hydro"], echo=lambda s: None)
    assert res["failed"] == []
    # restartable: the second pass finds every run in the cache and only redraws
    assert {p: p.stat().st_mtime_ns for p in (cache / "store").rglob("*.nc")} == stamps
    page = (tmp_path / "index.html").read_text()
    head = page.index(f'<h2 id="beyond-hydro">{HYDRO_SECTION}</h2>')
    table = page.index('<table id="beyond-hydro-table">')
    assert head < table < page.index('src="fighydro.png"')
    assert HYDRO_TEXT[:60] in page and "Figure hydro (beyond the paper)" in page
    for col in ("without interactions (the paper&#x27;s model)", "with RPY interactions"):
        assert f"<th>{col}</th>" in page
    assert "μ̄_cri1 (Hopf onset)" in page and "Ē_cri^rod at α = 0.3 (Appendix C)" in page
    assert "<code>elastoquincke figure hydro --fast</code>" in page


def test_three_d_section_is_unchanged_beside_the_hydro_one(tmp_path):
    results = [
        {"figure": 6, "status": "ok", "elapsed_s": 1.0, "numbers": [], "notes": []},
        {"figure": "3d", "status": "ok", "elapsed_s": 2.0, "numbers": [], "notes": []},
        {"figure": "hydro", "status": "ok", "elapsed_s": 2.0, "numbers": [], "notes": [],
         "table": [{"quantity": "q", "local": "1.0", "rpy": "2.0", "note": "n"}]},
    ]
    page = write_index(tmp_path, results, fast=True, total_s=5.0).read_text()
    # the 3D section as before: heading and text, then the figure; no table
    three = (f'<h2 id="beyond-3d">{html.escape(THREE_D_SECTION)}</h2><p>{html.escape(THREE_D_TEXT)}</p>\n'
             '<h2 id="fig3d">Figure 3d</h2>')
    assert three in page
    assert page.index("beyond-3d") < page.index("beyond-hydro") < page.index('src="fighydro.png"')
    assert "<td>1.0</td><td>2.0</td>" in page and page.count("<table") == 3


class _FakeContext:
    """Runs whose regime is set by a threshold: oscillating below ``cri2``, spinning above."""

    def __init__(self, cri2: float):
        self.cri2, self.calls = cri2, []

    def rows(self, points, desc=""):
        out = {}
        for p in points:
            self.calls.append(p.params.mu)
            out[p.key] = {"status": "completed",
                          "regime": "oscillating" if p.params.mu < self.cri2 else "spinning"}
        return out


@pytest.mark.parametrize(("cri2", "bracket", "runs"), [
    (897.0, (890.0, 905.0), 2),        # the seeds bracket it (docs/hydrodynamics.md, N = 101)
    (950.0, (941.2, 978.848), 4),      # above the seeds: the bracket moves up by 4 %, twice
    (880.0, (872.2, 890.0), 4),        # below: it moves down by 4 %, then one bisection
])
def test_cri2_bisection_from_the_seeds(cri2, bracket, runs):
    nm = fighydro.numerics(True)
    ctx = _FakeContext(cri2)
    rows = {("rpy", mu): {"status": "completed", "regime": "oscillating" if mu < cri2 else "spinning"}
            for mu in fighydro.CRI2_SEEDS["rpy"]}
    got, used, _ = fighydro._cri2(ctx, "rpy", rows, nm)
    assert got == pytest.approx(bracket) and used == runs == len(ctx.calls) + 2
