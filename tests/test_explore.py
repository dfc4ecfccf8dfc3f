"""The live explorer (``elastoquincke explore``): its server endpoints, its simulation, and the page in a
real headless Chromium (Playwright for Python).

The browser test skips with a reason where Playwright (``pip install -e ".[browser]"``) or a Chromium
binary is absent; it never downloads a browser (it uses the system's Chromium, which ``.ci/run``
installs). Physics here is only what the page must show: at Ē = 1.5, α = 0.3 the stationary state is
stable at μ̄ = 600 and the object spins at μ̄ = 2000 (paper Figs. 3 and 6: μ̄_cri1 ≈ 635, μ̄_cri2 ≈ 1000
at this Ē, α; at the coarse N = 31 used here the same holds, the spin rate being 0.40 instead of the
0.49 of N = 51).
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from elastoquincke import Numerics, ParameterError, Params, load_toml
from elastoquincke.cli import main
from elastoquincke.explore import Explorer, make_server, to_command, to_toml

SMALL = Numerics(n=31, dt=1e-2, t_end=1000.0, eps_P=0.05)


def _get(url: str, timeout: float = 10.0):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.status, r.headers.get("Content-Type", ""), r.read()


def _post(url: str, obj, timeout: float = 10.0) -> tuple[int, dict]:
    data = obj if isinstance(obj, bytes) else json.dumps(obj).encode()
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def _wait(pred, timeout: float, step: float = 0.1):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = pred()
        if value:
            return value
        time.sleep(step)
    return pred()


@pytest.fixture()
def server():
    srv = make_server(Explorer(Params(E=1.5, mu=600.0, alpha=0.3), SMALL, speed=1e4), port=0)
    srv.serve_in_thread()
    try:
        yield srv
    finally:
        srv.close()


def _state(srv) -> dict:
    return json.loads(_get(srv.url + "state")[2])


def _params_of_command(command: str) -> tuple[Params, Numerics]:
    """What ``elastoquincke run`` would run for this command line (its own option parsing)."""
    from elastoquincke.cli.run import params_from_flags, run

    args = shlex.split(command)
    assert args[:2] == ["elastoquincke", "run"]
    ctx = run.make_context("run", args[2:])
    own = {"config", "out", "overwrite", "resume_file", "progress", "checkpoint_every", "as_json"}
    return params_from_flags(ctx.params["config"], {k: v for k, v in ctx.params.items() if k not in own})


# ---- server, no browser ----------------------------------------------------------------------------------

def test_page_events_and_state(server):
    status, ctype, body = _get(server.url)
    assert status == 200 and ctype.startswith("text/html")
    assert b'<canvas id="view"' in body and b"EventSource" in body
    with urllib.request.urlopen(server.url + "events", timeout=10) as r:
        assert r.headers["Content-Type"] == "text/event-stream"
        frames = []
        while len(frames) < 3:
            line = r.readline()
            if line.startswith(b"data: "):
                frames.append(json.loads(line[6:]))
    f = frames[-1]
    assert len(f["y"]) == len(f["z"]) == SMALL.n
    # the filament leaves the sphere at the surface: |r(0) - x_p| = alpha (eq. nonbr_s0), to rounding
    assert math.hypot(f["y"][0], f["z"][0]) == pytest.approx(0.3, abs=2e-5)
    assert f["params"] == {"E": 1.5, "mu": 600.0, "alpha": 0.3}
    assert frames[0]["seq"] < frames[1]["seq"] < frames[2]["seq"]
    assert sum(len(fr["trace"]) for fr in frames) > 0
    assert all(b[0] > a[0] for fr in frames for a, b in zip(fr["trace"], fr["trace"][1:]))


def test_bad_input_is_refused_and_the_server_keeps_running(server):
    status, body = _post(server.url + "control", {"action": "set", "values": {"mu": "-5"}})
    assert status == 400 and body["ok"] is False
    assert body["error"] == "mu (elasto-electro-viscous number) must be > 0, got -5"
    status, body = _post(server.url + "control", {"action": "set", "values": {"E": "abc"}})
    assert status == 400
    assert "E (field strength / Quincke threshold field) must be a real number" in body["error"]
    status, body = _post(server.url + "control", {"action": "set", "values": {"gamma": 1}})
    assert status == 400 and "unknown setting 'gamma'" in body["error"]
    status, body = _post(server.url + "control", {"action": "explode"})
    assert status == 400 and "unknown action" in body["error"]
    status, body = _post(server.url + "control", b"{not json")
    assert status == 400 and "not a JSON object" in body["error"]
    status, body = _post(server.url + "control", {"action": "set", "values": {"speed": "fast"}})
    assert status == 400 and "speed" in body["error"]
    # nothing changed, and the simulation still advances
    s1 = _state(server)
    assert s1["params"]["mu"] == 600.0 and s1["params"]["E"] == 1.5
    assert _wait(lambda: _state(server)["t"] > s1["t"], 10)


def test_steering_stationary_to_spinning(server):
    # μ̄ = 600 is below μ̄_cri1: the perturbation decays (stationary); μ̄ = 2000 spins (module docstring)
    assert _wait(lambda: _state(server)["metrics"].get("regime") == "stationary", 25), _state(server)
    t_change = _state(server)["t"]
    status, body = _post(server.url + "control", {"action": "set", "values": {"mu": "2000"}})
    assert status == 200 and body["settings"]["params"]["mu"] == 2000.0
    assert _wait(lambda: _state(server)["metrics"].get("regime") == "spinning", 25), _state(server)
    s = _state(server)
    assert s["t"] > t_change and abs(s["metrics"]["omega_mean"]) > 0.3  # N = 31: |Ω| ≈ 0.40


def test_two_quick_changes_both_hold(server):
    server.explorer.pause()  # both commands wait in the queue: the second must not undo the first
    server.explorer.set({"E": "1.6"})
    server.explorer.set({"mu": 700})
    server.explorer.resume()
    assert _wait(lambda: _state(server)["params"]["mu"] == 700.0, 5)
    assert _state(server)["params"]["E"] == 1.6


def test_pause_reset_perturb(server):
    _post(server.url + "control", {"action": "pause"})
    time.sleep(0.3)
    t1 = _state(server)["t"]
    time.sleep(0.3)
    s = _state(server)
    assert s["paused"] and s["t"] == t1
    _post(server.url + "control", {"action": "reset"})
    assert _wait(lambda: _state(server)["t"] == 0.0, 5)
    _post(server.url + "control", {"action": "perturb"})
    _post(server.url + "control", {"action": "resume"})
    assert _wait(lambda: _state(server)["t"] > 0.0 and not _state(server)["paused"], 5)


def test_export_round_trips_through_run_and_load_toml(server, tmp_path):
    _post(server.url + "control", {"action": "set", "values": {"mu": "1234.5", "E": 1.7}})
    assert _wait(lambda: _state(server)["params"]["mu"] == 1234.5, 5)
    body = json.loads(_get(server.url + "export")[2])
    want_p, want_n = Params(E=1.7, mu=1234.5, alpha=0.3), SMALL
    assert _params_of_command(body["command"]) == (want_p, want_n)
    status, ctype, toml_bytes = _get(server.url + "export.toml")
    assert toml_bytes.decode() == body["toml"]
    path = tmp_path / "explore.toml"
    path.write_bytes(toml_bytes)
    assert load_toml(path) == (want_p, want_n)


def test_export_puts_samples_on_the_time_grid(tmp_path):
    p = Params(E=1.2, mu=700.0, alpha=0.25, eps=0.02, filament=True)
    n = Numerics(n=41, dt=0.03, t_end=90.0)  # save_every 0.05 is not a multiple of dt: 2 steps = 0.06
    (tmp_path / "x.toml").write_text(to_toml(p, n))
    p2, n2 = load_toml(tmp_path / "x.toml")
    assert p2 == p and (n2.n, n2.dt, n2.save_every, n2.shape_every) == (41, 0.03, 0.06, 0.48)
    assert n2.save_stride == n.save_stride and n2.shape_stride == n.shape_stride
    assert _params_of_command(to_command(p, n)) == (p2, n2)


def test_a_failing_step_pauses_with_a_message_and_reset_recovers(server):
    ex = server.explorer

    def broken(state):
        raise FloatingPointError("singular matrix")

    ex._stepper.step = broken  # the stepping thread's next step fails
    assert _wait(lambda: _state(server)["paused"], 5)
    s = _state(server)
    assert "blew up" in s["message"] and "FloatingPointError: singular matrix" in s["message"]
    assert _get(server.url + "state")[0] == 200  # the server keeps answering
    _post(server.url + "control", {"action": "reset"})  # a new stepper, and running again
    running = lambda st: not st["paused"] and st["t"] > 0 and not st["message"]  # noqa: E731
    assert _wait(lambda: running(_state(server)), 5)


def test_explorer_rejects_bad_settings_without_queueing():
    ex = Explorer(Params(E=1.5, mu=600.0, alpha=0.3), SMALL)
    with pytest.raises(ParameterError, match="alpha"):
        ex.set({"alpha": 0})
    with pytest.raises(ParameterError, match="n"):
        ex.set({"n": "3"})
    assert ex._commands.empty()
    with pytest.raises(ParameterError, match="speed"):
        Explorer(speed=-1)


# ---- the 3D mode (Params(motion="3d"); engine and server, no browser) -------------------------------------

P3 = Params(E=1.5, mu=1000.0, alpha=0.3, motion="3d")


def test_3d_frames_carry_3d_coordinates():
    # a 3D run uses the paper scheme at its stable step (Δt ≤ 5e-3, engine.DT_3D) and its frames the
    # filament in x, y, z; ε_out = 0.05 takes it out of the yz-plane at once
    from elastoquincke.explore.engine import DT_3D, SCHEME_3D
    from elastoquincke.explore.server import _dumps

    ex = Explorer(P3, SMALL.replace(eps_P_out=0.05), speed=1e4).start()
    try:
        assert (ex.numerics.scheme, ex.numerics.dt) == (SCHEME_3D, DT_3D) == ("paper", 5e-3)
        assert _wait(lambda: ex.snapshot()["t"] > 2.0, 20), ex.snapshot()
        f = ex.wait_frame(0)
        d = json.loads(_dumps(ex.frame_dict(f, ex.samples_since(0)[1])))
    finally:
        ex.stop()
    assert d["mode"] == {"motion": "3d", "eps_P_out": 0.05, "scheme": "paper"}
    assert len(d["x"]) == len(d["y"]) == len(d["z"]) == SMALL.n and len(d["x_p"]) == 3
    r = np.stack([d["x"], d["y"], d["z"]], axis=1)
    # the clamp: r(0) − x_p = −α e_p (eq. nonbr_s0, the radial clamp), to the frame's rounding (1e-5)
    np.testing.assert_allclose(r[0], -0.3 * np.array(d["e_p"]), atol=2e-5)
    assert np.linalg.norm(d["e_p"]) == pytest.approx(1.0, abs=1e-12)
    assert np.max(np.abs(r[:, 0])) > 1e-4  # out of the yz-plane
    # the filament keeps its length 1 (inextensible; chord sum of N − 1 segments, rounding 1e-5)
    assert np.sum(np.linalg.norm(np.diff(r, axis=0), axis=1)) == pytest.approx(1.0, abs=5e-3)
    assert d["omega"] == pytest.approx(np.linalg.norm(d["omega_vec"]), rel=1e-12)
    assert all(w >= 0 for _, w in d["trace"])  # the trace is |Ω|(t)


def test_3d_metrics_are_the_3d_classifier():
    # the measurements of a 3D run are classify_3d of the recent history (one function with analyze)
    from elastoquincke.analysis.three_d import classify_3d

    ex = Explorer(P3, SMALL.replace(eps_P_out=0.05), speed=1e4).start()
    try:
        assert _wait(lambda: ex.snapshot()["t"] > 5.0, 20)
        ex.pause()
        assert _wait(lambda: ex.snapshot()["paused"], 5)  # applied by the stepping thread: no more steps
        h = ex.history()
        m = ex.metrics()
    finally:
        ex.stop()
    c = classify_3d(h[:, 0], h[:, 5:8], h[:, 8:11], h[:, 2:5], quincke_rate=P3.quincke_rate, kappa=P3.kappa)
    assert h.shape[1] == 11 and (m["regime"], m["reason"]) == (c["regime"], c["reason"])
    # from the rest state along E a single dipole kick (ε_P, ε_out) keeps the motion in the plane that
    # contains E and the kick (the O(2) symmetry about E): out_of_plane ≈ 0 (round-off √ε ≈ 1.5e-8)
    assert m["out_of_plane"] == c["out_of_plane"] <= 1e-7


def test_switching_motion_restarts_and_keeps_settings_consistent(server):
    assert _wait(lambda: _state(server)["t"] > 1.0, 10)
    status, body = _post(server.url + "control", {"action": "set", "values": {"motion": "3d",
                                                                              "eps_P_out": "1e-3"}})
    assert status == 200, body
    num = body["settings"]["numerics"]
    assert (body["settings"]["params"]["motion"], num["scheme"], num["dt"], num["eps_P_out"]) == \
        ("3d", "paper", 5e-3, 1e-3)
    # a restart: a new history of 3D samples from t = 0, and frames in 3D
    ex = server.explorer
    assert _wait(lambda: _state(server)["params"]["motion"] == "3d", 5)
    assert _wait(lambda: (lambda h: h.shape[1] == 11 and h[0, 0] == 0.0)(ex.history()), 5)
    assert _wait(lambda: "x" in ex.frame_dict(ex.wait_frame(0), []), 5)
    # back to planar: the explorer's own scheme and Δt, ε_out = 0 (a planar run refuses it)
    status, body = _post(server.url + "control", {"action": "set", "values": {"motion": "planar"}})
    num = body["settings"]["numerics"]
    assert status == 200 and (num["scheme"], num["dt"], num["eps_P_out"]) == (SMALL.scheme, SMALL.dt, 0.0)
    assert _wait(lambda: _state(server)["params"]["motion"] == "planar", 5)
    assert _wait(lambda: (lambda h: h.shape[1] == 4 and h[0, 0] == 0.0)(ex.history()), 5)
    assert _wait(lambda: "x" not in ex.frame_dict(ex.wait_frame(0), []), 5)
    # bad input: a clear message, nothing changed
    status, body = _post(server.url + "control", {"action": "set", "values": {"eps_P_out": "0.01"}})
    assert status == 400 and body["error"].startswith("eps_P_out (3D initial condition) must be 0 with "
                                                      "motion='planar'")
    status, body = _post(server.url + "control", {"action": "set", "values": {"motion": "4d"}})
    assert status == 400 and "motion" in body["error"] and "'4d'" in body["error"]
    assert _state(server)["params"]["motion"] == "planar"


def test_export_of_a_3d_run_round_trips(tmp_path):
    from elastoquincke.explore.export import export_numerics

    ex = Explorer(P3, SMALL.replace(eps_P_out=1e-3))
    want = (P3, export_numerics(ex.numerics))
    assert want[1].scheme == "paper" and want[1].eps_P_out == 1e-3
    command = to_command(ex.params, ex.numerics)
    assert "--motion 3d" in command and "--eps-P-out 0.001" in command and "--scheme paper" in command
    assert _params_of_command(command) == want
    (tmp_path / "x.toml").write_text(to_toml(ex.params, ex.numerics))
    assert load_toml(tmp_path / "x.toml") == want


def test_cli_explore_errors_are_one_line(tmp_path):
    runner = CliRunner()
    r = runner.invoke(main, ["explore", "--help"])
    assert r.exit_code == 0 and "--port" in r.output and "--open" in r.output
    r = runner.invoke(main, ["explore", "--mu", "-5", "--port", "0"])
    assert r.exit_code == 2 and "mu (elasto-electro-viscous number) must be > 0" in r.output
    assert "Traceback" not in r.output
    srv = make_server(Explorer(Params(E=1.5, mu=600.0, alpha=0.3), SMALL), port=0)
    try:
        port = srv.server_address[1]
        r = runner.invoke(main, ["explore", "--port", str(port), "--n", "21"])
        assert r.exit_code == 2 and f"--port {port} is in use" in r.output
    finally:
        srv.close()


# ---- the page in a real browser ----------------------------------------------------------------------------

def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None


CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--no-first-run", "--disable-component-update", "--disable-sync"]

#: JavaScript: how many pixels of the view canvas have the filament's colour (#e65100)
_FILAMENT_PIXELS = """() => {
  const c = document.getElementById("view");
  const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (d[i] > 180 && d[i + 1] > 40 && d[i + 1] < 130 && d[i + 2] < 60) n++;
  }
  return n;
}"""


_MESSAGE_HAS = "() => document.getElementById('message').textContent.includes('%s')"


@pytest.fixture()
def app():
    """``elastoquincke explore`` in a subprocess on a free port; yields (its URL, the process, the
    Playwright sync API, the Chromium binary) — or skips, before starting anything, with the reason."""
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="Playwright is not installed (pip install -e '.[browser]')")
    chromium = _chromium()
    if chromium is None:
        pytest.skip("no Chromium binary found (apt-get install chromium); the test never downloads one")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "elastoquincke", "explore", "--port", "0", "--mu", "600", "--n", "31",
         "--speed", "1000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )
    try:
        line = proc.stdout.readline()
        m = re.search(r"serving on (http://\S+)", line)
        assert m, f"no address printed: {line!r} {proc.stderr.read() if proc.poll() is not None else ''}"
        yield m.group(1), proc, sync_api, chromium
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_explorer_in_headless_chromium(app):
    url, proc, sync_api, chromium = app
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.goto(url)
            # frames arrive and the filament is drawn
            page.wait_for_function("() => window.explore.frames() > 5", timeout=15000)
            assert page.evaluate(_FILAMENT_PIXELS) > 100
            assert page.input_value("#mu") == "600"
            # μ̄ 600 → 2000: stationary, then spinning
            page.wait_for_function("() => document.getElementById('regime').textContent === 'stationary'",
                                   timeout=20000)
            page.fill("#mu", "2000")
            page.press("#mu", "Enter")
            page.wait_for_function("() => document.getElementById('regime').textContent === 'spinning'",
                                   timeout=20000)
            assert page.evaluate("() => window.explore.last().params.mu") == 2000.0
            # the exported command and TOML reproduce the parameters
            page.click("#export")
            page.wait_for_function("() => document.getElementById('command').textContent.length > 0")
            command = page.text_content("#command")
            assert _params_of_command(command) == (Params(E=1.5, mu=2000.0, alpha=0.3), SMALL)
            assert "mu = 2000.0" in page.text_content("#toml")
            # bad input: a clear message in the page, and the server keeps running
            page.fill("#mu", "-5")
            page.press("#mu", "Enter")
            page.wait_for_function(_MESSAGE_HAS % "must be > 0")
            assert page.text_content("#message") == "mu (elasto-electro-viscous number) must be > 0, got -5"
            page.fill("#alpha", "abc")
            page.press("#alpha", "Enter")
            page.wait_for_function(_MESSAGE_HAS % "real number")
            n = page.evaluate("() => window.explore.frames()")
            page.wait_for_function(f"() => window.explore.frames() > {n + 5}", timeout=10000)
            assert proc.poll() is None
            last = page.evaluate("() => window.explore.last().params")
            assert last == {"E": 1.5, "mu": 2000.0, "alpha": 0.3}
        finally:
            browser.close()


def test_explorer_3d_mode_in_headless_chromium(app):
    # the motion control switches the page to its 3D view: the filament is drawn in the rotatable
    # projection, the 3D measurements appear, and the export is the 3D run's
    url, proc, sync_api, chromium = app
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.goto(url)
            page.wait_for_function("() => window.explore.frames() > 5", timeout=15000)
            assert page.is_hidden("#out_of_plane")
            page.fill("#mu", "1000")
            page.press("#mu", "Enter")
            page.select_option("#motion", "3d")
            page.wait_for_function("() => { const f = window.explore.last(); return f.mode.motion === '3d' "
                                   "&& Array.isArray(f.x) && f.t > 1; }", timeout=20000)
            page.fill("#eps_P_out", "0.05")
            page.press("#eps_P_out", "Enter")
            page.wait_for_function("() => window.explore.last().mode.eps_P_out === 0.05 && "
                                   "window.explore.last().t > 1", timeout=20000)
            assert page.evaluate(_FILAMENT_PIXELS) > 100
            assert page.is_visible("#out_of_plane") and page.text_content("#omega_label") == "|Ω|"
            page.wait_for_function("() => document.getElementById('out_of_plane').textContent !== '–'",
                                   timeout=20000)
            # the projection turns with the view angles (paused: the same frame drawn twice)
            page.click("#pause")
            page.wait_for_function("() => window.explore.last().paused", timeout=10000)
            shot = "() => document.getElementById('view').toDataURL()"
            page.evaluate("() => { window.explore.view(0, 0); }")
            page.mouse.move(200, 200)
            box = page.locator("#view").bounding_box()
            page.mouse.move(box["x"] + 200, box["y"] + 200)
            page.mouse.down()
            page.mouse.move(box["x"] + 260, box["y"] + 230)
            page.mouse.up()
            turned = page.evaluate("() => window.explore.view()")
            assert turned[0] != 0 and turned[1] != 0
            a = page.evaluate(shot)
            page.evaluate("() => { window.explore.view(0, 0); }")
            page.dblclick("#view")
            assert page.evaluate(shot) != a and page.evaluate(_FILAMENT_PIXELS) > 100
            # the export is the 3D run
            page.click("#export")
            page.wait_for_function(
                "() => document.getElementById('command').textContent.includes('--motion 3d')")
            p, n = _params_of_command(page.text_content("#command"))
            assert (p.motion, p.mu, n.scheme, n.eps_P_out, n.dt) == ("3d", 1000.0, "paper", 0.05, 5e-3)
            assert 'motion = "3d"' in page.text_content("#toml")
            assert proc.poll() is None
        finally:
            browser.close()
