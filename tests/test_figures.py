"""Every paper figure in its fast version (CLI), and the reproduce page in headless Chromium.

The fast versions (N = 21, N = 31 for Fig. 8; short runs, a few points each) check the whole pipeline — runs
through the sweep cache, analysis, theory, drawing — in seconds; they are not the paper's numbers. All
tests share one cache, so each run is computed once for the whole module.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from elastoquincke.cli import main
from elastoquincke.figures.captions import ALL_FIGURES, CAPTIONS, FIGURES

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


def _assert_drawn(png: Path) -> None:
    """The image is saved at the fast version's 90 dpi, and data are drawn in colour in its panels:
    below the red title line of the fast version and above the grey notes, at least 150 pixels are
    saturated colours (curves, symbols), which blank axes, grey notes, grey "undecided" crosses and
    black text never are (the empty fast Fig. 6 of before had none)."""
    import numpy as np
    from PIL import Image

    with Image.open(png) as im:
        assert im.info.get("dpi", (90, 90))[0] == pytest.approx(90, abs=1)
        assert im.width >= 400 and im.height >= 300
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    h = rgb.shape[0]
    body = rgb[int(0.06 * h) : int(0.85 * h)]
    saturation = body.max(axis=2) - body.min(axis=2)
    assert int((saturation > 80).sum()) >= 150, f"{png.name}: no coloured data in the panels"


@pytest.mark.parametrize("number", FIGURES)
def test_figure_fast_writes_a_png(number, cache, tmp_path):
    r = CliRunner().invoke(
        main,
        [
            "figure",
            str(number),
            "--fast",
            "--cache",
            str(cache),
            "--out",
            str(tmp_path),
            "--no-progress",
            "--json",
        ],
    )
    assert r.exit_code == 0, r.output
    png = tmp_path / f"fig{number}.png"
    assert png.read_bytes()[:8] == PNG_MAGIC
    _assert_drawn(png)
    info = json.loads(r.stdout.strip().splitlines()[-1])
    # the JSON names the file and says it is the fast version
    assert info["figure"] == number and info["fast"] is True and Path(info["path"]).name == png.name
    assert (tmp_path / f"fig{number}.json").exists()


def _store_files(cache: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(cache)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in (cache / "store").rglob("*") if p.is_file()}


def test_figure_uses_the_cache_from_the_environment(cache, tmp_path, monkeypatch):
    monkeypatch.setenv("ELASTOQUINCKE_CACHE", str(cache))
    args = ["figure", "5", "--fast", "--no-progress"]
    r = CliRunner().invoke(main, [*args, "--out", str(tmp_path / "a")])
    assert r.exit_code == 0, r.output
    before = _store_files(cache)
    assert any(k.endswith(".nc") for k in before), sorted(before)  # the runs of Fig. 5 are stored there
    r = CliRunner().invoke(main, [*args, "--out", str(tmp_path / "b")])
    assert r.exit_code == 0, r.output
    # the second call found every run in that cache: no run was computed or rewritten
    assert _store_files(cache) == before
    assert (tmp_path / "b" / "fig5.png").exists()


def test_fast_fig8_shows_the_onset_and_the_jump(cache, tmp_path):
    """Issue 11 ("a fast mode must still show the figure's shape"): the fast Fig. 8 (N = 31) places
    Ē_cri1 at every μ̄ and Ē_cri2 at μ̄ = 500 and 2000 (stationary, oscillating and spinning runs).
    Source: the full version's Ē_cri1 ≈ 1.58, 1.27, 1.17 and Ē_cri2 ≈ 1.8, 1.4 (docs/figures.md);
    tolerance: the fast brackets (measured (1.4, 1.7), (1.2, 1.4), (1.15, 1.2) and (1.7, 1.8),
    (1.4, 1.5)) must contain them to within 0.1, less than the fast grid spacing."""
    r = CliRunner().invoke(main, ["figure", "8", "--fast", "--cache", str(cache), "--out", str(tmp_path),
                                  "--no-progress", "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout.strip().splitlines()[-1])
    full = {"500": (1.58, 1.8), "2000": (1.27, 1.4), "8000": (1.17, None)}
    for n in info["numbers"]:
        mu = n["quantity"].rsplit("=", 1)[1]
        for text, ref in zip(n["ours"].split("; "), full[mu]):
            if ref is None:
                continue
            lo, hi = (float(x) for x in re.search(r"\(([\d.]+), ([\d.]+)\)", text).groups())
            assert lo - 0.1 <= ref <= hi + 0.1, (mu, text, ref)


def test_sigterm_stops_a_figure_like_ctrl_c(monkeypatch, tmp_path):
    """``figure`` turns SIGTERM into a clean interruption (exit 130, one message) only while it works:
    the handler before it is back afterwards."""
    import os
    import signal

    from elastoquincke.figures import reproduce as figures_reproduce

    seen = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))  # a safe guard
    try:

        class Killed:
            @staticmethod
            def make(*args, **kwargs):
                os.kill(os.getpid(), signal.SIGTERM)
                raise AssertionError("SIGTERM did not interrupt the figure")

        monkeypatch.setattr(figures_reproduce, "figure_module", lambda number: Killed)
        r = CliRunner().invoke(main, ["figure", "3", "--fast", "--no-progress", "--out", str(tmp_path),
                                      "--cache", str(tmp_path / "cache")])
        assert r.exit_code == 130, r.output
        assert "interrupted: finished runs are kept in the cache" in r.output and not seen
        assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL and not seen
        os.kill(os.getpid(), signal.SIGTERM)  # the guard is back in place
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, previous)


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_reproduce_page_loads_in_headless_chromium(cache, tmp_path):
    site = tmp_path / "site"
    r = CliRunner().invoke(
        main, ["reproduce", "--fast", "--cache", str(cache), "--out", str(site), "--no-progress"]
    )
    assert r.exit_code == 0, r.output
    # one timing line per figure on stderr (the paper's and the 3D figure beyond it)
    for n in ALL_FIGURES:
        assert re.search(rf"fig\s+{n}:\s+[\d.]+ s\s+ok", r.stderr), r.stderr
    index = site / "index.html"
    page = index.read_text()
    # every figure is there, beside the paper's caption (quoted), and the table of quoted numbers
    for n in FIGURES:
        assert f'src="fig{n}.png"' in page and (site / f"fig{n}.png").exists()
        assert CAPTIONS[n][:40].replace("&", "&amp;") in page
    assert "≈ 6×10⁻³" in page and "∈ (600, 635)" in page and "≈ 2513" in page and "1.803" in page
    # the section beyond the paper, with the 3D figure
    assert 'id="beyond-3d"' in page and 'src="fig3d.png"' in page and (site / "fig3d.png").exists()
    chromium = _chromium()
    if chromium is None:
        pytest.skip("Chromium not found (install Debian's `chromium` package to run this check)")
    profile = tmp_path / "chromium-profile"
    cmd = [
        chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--virtual-time-budget=10000",
        "--dump-dom",
        index.resolve().as_uri(),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    body = re.search(r"<body[^>]*>", res.stdout)
    assert body, res.stdout[:2000]
    # the page's own script ran after every image had loaded (or failed) and found none broken
    assert 'data-images="ok"' in body.group(0), body.group(0)
    assert f'data-images-total="{len(ALL_FIGURES)}"' in body.group(0)
    assert f'data-images-loaded="{len(ALL_FIGURES)}"' in body.group(0)
