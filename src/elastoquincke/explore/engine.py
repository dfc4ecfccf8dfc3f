"""The explorer's simulation: one run stepped in a background thread, paced, steerable while it runs.

:class:`Explorer` owns a stepper of the simulator (the compiled one of :mod:`elastoquincke.numerics`,
through :mod:`._stepper`) and its :class:`~elastoquincke.numerics.state.State`. A thread advances the
state in slices of one frame (1/``fps`` s of wall time): in each slice it steps until the simulated
time has advanced by ``speed`` × (1/``fps``) — or until 90 % of the slice is spent, when the machine
cannot keep up — then publishes a :class:`Frame` (the filament r(s), the sphere, Ω, the new samples of
the Ω(t) trace and the current measurements) and sleeps for the rest of the slice. ``speed`` is the
simulated (dimensionless, in units of τ_s) time per second of wall time; ``rate`` is the one measured.

Commands from other threads (:meth:`Explorer.set`, :meth:`pause`, :meth:`reset`, :meth:`perturb`) are
queued and applied by the stepping thread between two steps, so the state is only touched by it.

Changing parameters while running continues from the current state, as turning a knob of an
experiment would (a new stepper is built for the new parameters):

* Ē (field): the state is kept; the dipole relaxes to the new field at the Maxwell–Wagner rate κ
  (eqs. non-PQ, non-P3).
* μ̄ (through the stiffness D, μ̄ = 8πμL⁴/(Dτ_s), eq. barmu) and α (through the sphere radius A): the
  dipole is measured in units of D/(L E_cri) and grows with the sphere's volume, so its dimensionless
  components P_Q, P_3 are rescaled by η̄_new/η̄_old (η̄ = α³μ̄, eq. bareta) — the physical dipole is
  continuous. With α the clamp point moves (r(0) = x_p + α r_s(0), eq. nonbr_s0): the filament is
  shifted with it along r_s(0).
* The multistep history of the BDF2 scheme is dropped at every change (the next step is backward
  Euler, as at the start of a run).

Motion (``motion``: ``"planar"``, the paper's restriction, or ``"3d"``, ``Params(motion="3d")``,
``docs/three_d.md``) and the out-of-plane perturbation ``eps_P_out`` restart the run. A 3D run uses
the paper scheme (``scheme="paper"``, whatever the planar scheme is) at Δt ≤ :data:`DT_3D` (its
stability limit); back in planar the explorer's own scheme and Δt return, and ``eps_P_out`` is set to
0 (a planar run refuses it, :func:`~elastoquincke.params.check_compatible`). A 3D frame carries
r(s) − x_p in x, y, z, e_p, Ω and x_p as 3-vectors; the kick of :meth:`Explorer.perturb` then goes in
a random direction of the body's (P_N, P_Q) plane, and a change of α shifts the filament along −e_p
(the radial clamp). From the rest state along E one kick (ε_P with ε_out) keeps the motion in the plane
that contains E and the kick (the symmetry about E, ``docs/three_d.md``); a later kick in another
direction (:meth:`Explorer.perturb`) takes it out of that plane.

The measurements (:meth:`Explorer.metrics`) are those of the package's own analysis of a finished run
— :func:`elastoquincke.analysis.classify`, :func:`~elastoquincke.analysis.periodic_state`,
:func:`~elastoquincke.analysis.swim_speed` — applied to the recent history: the samples since the last
change of parameters (or reset), at most the last ``window`` time units. They are therefore
conservative: "undecided — still growing: run longer" until the recent history has settled. In 3D
they are :func:`~elastoquincke.analysis.three_d.classify_3d` (the 3D regimes, |Ω|, ``out_of_plane``,
the swimming velocity) on the same recent history.
"""

from __future__ import annotations

import collections
import math
import queue
import random
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import Numerics, ParameterError, Params
from ._stepper import base_tangent, build_stepper

__all__ = ["Explorer", "Frame", "DEFAULT_PARAMS", "DEFAULT_NUMERICS", "STEERABLE", "RESTARTING", "MOTIONS",
           "SCHEME_3D", "parse_value"]

#: What the explorer starts with: the swimmer of the paper's Fig. 7b.
DEFAULT_PARAMS = Params(E=1.5, mu=825.0, alpha=0.3)
#: N = 51 and Δt = 0.01 (BDF2: 0.01 % off the N = 201 growth rate at Δt = 5e-3 would need 20 times
#: the work; at N = 51 the regimes and thresholds of Figs. 3–6 are those of the paper within a few %).
#: ``t_end`` is not used by the explorer (it runs until stopped); it is the ``t_end`` of the export.
DEFAULT_NUMERICS = Numerics(n=51, dt=1e-2, t_end=1000.0, eps_P=0.05)
#: Parameters that may be changed while running (the rest of Params is fixed at start-up).
STEERABLE = ("E", "mu", "alpha")
#: Settings that may be changed and restart the run: numerics, the motion (a Params field) and the
#: out-of-plane perturbation (a Numerics field, 3D only).
RESTARTING = ("n", "dt", "motion", "eps_P_out")
#: Values of ``motion`` (:data:`elastoquincke.params` ``Params.motion``).
MOTIONS = ("planar", "3d")
#: The scheme of the explorer's 3D runs and its largest Δt (module docstring): the paper's lagged-tension
#: scheme is stable for β_p Δt ≲ 0.5, Δt ≤ 5e-3 at the default β_p (its own default step).
SCHEME_3D = "paper"
DT_3D = 5e-3
#: Columns of a 3D sample (a planar one is (t, Ω, y_p, z_p)).
_COLUMNS_3D = ("t", "omega_magnitude", "x_p", "y_p", "z_p", "omega_x", "omega_y", "omega_z", "e_p_x",
               "e_p_y", "e_p_z")


def parse_value(name: str, value: Any) -> Any:
    """A value from the page: a number, or text that reads as one; other text is passed on unchanged,
    for :class:`Params` / :class:`Numerics` to refuse with their own message."""
    if name == "motion":
        return str(value).strip().lower()
    if isinstance(value, str):
        text = value.strip()
        try:
            return int(text) if name == "n" and text.lstrip("+-").isdigit() else float(text)
        except ValueError:
            return value
    return value


@dataclass
class Frame:
    """What the page draws: one published state (see :meth:`Explorer.frame_dict`)."""

    seq: int
    t: float
    #: Ω (planar) or |Ω| (3D)
    omega: float
    #: θ (planar) or the tilt of e_p from E, arccos(e_p·e_z) (3D)
    theta: float
    #: (y_p, z_p) or (x_p, y_p, z_p)
    x_p: tuple
    #: r(s), shape (N, 2) or (N, 3)
    r: np.ndarray
    paused: bool
    message: str
    rate: float
    #: index of the first sample not yet in the trace before this frame
    n_samples: int = 0
    metrics: dict = field(default_factory=dict)
    #: 3D only: Ω and e_p (lab 3-vectors)
    omega_vec: tuple | None = None
    e_p: tuple | None = None


class Explorer:
    """A live, steerable simulation (module docstring). Thread-safe front: :meth:`set`, :meth:`pause`,
    :meth:`resume`, :meth:`reset`, :meth:`perturb`, :meth:`wait_frame`, :meth:`samples_since`,
    :meth:`snapshot`; :meth:`start` / :meth:`stop` the stepping thread."""

    def __init__(self, params: Params = DEFAULT_PARAMS, numerics: Numerics = DEFAULT_NUMERICS, *,
                 speed: float = 10.0, fps: float = 30.0, window: float = 400.0,
                 metrics_every: float = 0.5) -> None:
        if not (speed > 0 and math.isfinite(speed)):
            raise ParameterError(f"speed (simulated time per second) must be > 0, got {speed!r}")
        if not (1 <= fps <= 120):
            raise ParameterError(f"fps (frames per second) must be between 1 and 120, got {fps!r}")
        self._planar = ({"scheme": numerics.scheme, "dt": numerics.dt} if params.motion != "3d"
                        else {"scheme": DEFAULT_NUMERICS.scheme, "dt": DEFAULT_NUMERICS.dt})
        if params.motion == "3d":
            numerics = numerics.replace(scheme=SCHEME_3D, dt=min(numerics.dt, DT_3D))
        self.params, self.numerics = params, numerics
        self.speed, self.fps = float(speed), float(fps)
        self.window, self.metrics_every = window, metrics_every
        self._commands: queue.SimpleQueue = queue.SimpleQueue()
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._paused = False
        self._halted = False  # paused because the run blew up (reset resumes)
        self._message = ""
        self._rate = 0.0
        self._max_rate = math.nan
        self._metrics: dict = {}
        self._seq = 0
        self._frame: Frame | None = None
        n_keep = int(math.ceil(2 * window / numerics.save_every)) + 1
        self._samples: collections.deque = collections.deque(maxlen=n_keep)  # (t, Ω, y_p, z_p) or 3D
        self._n_samples = 0
        self._segment_start = 0  # sample index of the last change of parameters
        self._build(reset=True)

    # ---- set-up -----------------------------------------------------------------------------------
    def _build(self, *, reset: bool) -> None:
        self._stepper = build_stepper(self.params, self.numerics)
        if reset:
            self._state = self._stepper.initial_state()
            self._samples.clear()
            self._segment_start = self._n_samples
            self._record()
            self._message = ""
        self._last_change_t = self._state.t

    # ---- the thread-safe front ----------------------------------------------------------------------
    def start(self) -> Explorer:
        """Start the stepping thread (idempotent); returns self."""
        if self._thread is None:
            self._publish()
            self._thread = threading.Thread(target=self._loop, name="elastoquincke-explore", daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the stepping thread and wake every waiting client."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout)

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    @property
    def three_d(self) -> bool:
        """Whether the run is the 3D model (``params.motion == "3d"``)."""
        return self.params.motion == "3d"

    def _restart_settings(self, params: Params, numerics: Numerics, p_changes: dict,
                          n_changes: dict) -> tuple[Params, Numerics]:
        """``params``, ``numerics`` with the restarting changes (motion, eps_P_out, n, dt) applied and
        made consistent (module docstring: the 3D scheme; eps_P_out = 0 in planar), checked by
        :func:`~elastoquincke.params.check_compatible` (ParameterError)."""
        from ..params import check_compatible

        old, motion = params.motion, p_changes.get("motion", params.motion)
        if not isinstance(motion, str) or motion not in MOTIONS:
            raise ParameterError(f"motion must be one of {', '.join(MOTIONS)}, got {motion!r}")
        planar = {"scheme": numerics.scheme, "dt": numerics.dt} if old != "3d" else self._planar
        params = params.replace(**p_changes) if p_changes else params
        numerics = numerics.replace(**n_changes) if n_changes else numerics
        if motion == "3d" and old != "3d":
            dt = numerics.dt if "dt" in n_changes else min(numerics.dt, DT_3D)
            numerics = numerics.replace(scheme=SCHEME_3D, dt=dt)
        elif motion != "3d" and old == "3d":
            keep = {} if "eps_P_out" in n_changes else {"eps_P_out": 0.0}
            back = {k: v for k, v in planar.items() if k not in n_changes}
            numerics = numerics.replace(phi0=0.0, **back, **keep)
        check_compatible(params, numerics)
        return params, numerics

    def set(self, values: dict[str, Any]) -> dict[str, Any]:
        """Change parameters (``E``, ``mu``, ``alpha``), settings that restart the run (``n``, ``dt``,
        ``motion``, ``eps_P_out``) or ``speed``. Validated here with :class:`Params` / :class:`Numerics`
        (``ParameterError`` with their message, nothing changed); applied by the stepping thread.
        Returns the new settings."""
        values = dict(values)
        unknown = sorted(set(values) - set(STEERABLE) - set(RESTARTING) - {"speed"})
        if unknown:
            raise ParameterError(
                f"unknown setting {unknown[0]!r}: the explorer steers {', '.join(STEERABLE)}, "
                f"{', '.join(RESTARTING)} and speed"
            )
        parsed = {k: parse_value(k, v) for k, v in values.items()}
        speed = parsed.pop("speed", None)
        if speed is not None:
            if isinstance(speed, str) or isinstance(speed, bool) or not (
                    isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
                raise ParameterError(f"speed (simulated time per second) must be a number > 0, got {speed!r}")
        p_changes = {k: v for k, v in parsed.items() if k in STEERABLE or k == "motion"}
        n_changes = {k: v for k, v in parsed.items() if k in RESTARTING and k != "motion"}
        # validated now (the error goes to the caller); applied later on top of whatever the stepping
        # thread has by then, so that two quick changes of different parameters both hold
        new_params = self.params.replace(**p_changes) if p_changes else None
        new_numerics = self.numerics.replace(**n_changes) if n_changes else None
        if n_changes or "motion" in p_changes:
            new_params, new_numerics = self._restart_settings(self.params, self.numerics, p_changes,
                                                              n_changes)
        self._commands.put(("set", p_changes, n_changes, speed))
        return {
            "params": (new_params or self.params).to_dict(),
            "numerics": (new_numerics or self.numerics).to_dict(),
            "speed": float(speed) if speed is not None else self.speed,
        }

    def pause(self) -> None:
        self._commands.put(("pause",))

    def resume(self) -> None:
        self._commands.put(("resume",))

    def toggle_pause(self) -> None:
        self._commands.put(("toggle",))

    def reset(self) -> None:
        """Back to t = 0: the initial state of eq. bp_perturb with the current parameters."""
        self._commands.put(("reset",))

    def perturb(self, size: float = 0.05) -> None:
        """Kick the dipole: P_Q += ±size × |P^∞| (|P^∞| = κη̄Ē, eq. base-dipole), a random sign; in 3D
        (P_N, P_Q) += size × |P^∞| × a random unit vector of that plane."""
        self._commands.put(("perturb", float(size)))

    def wait_frame(self, after_seq: int, timeout: float = 1.0) -> Frame | None:
        """The newest frame once its sequence number exceeds ``after_seq`` (None on time-out / stop)."""
        with self._cond:
            self._cond.wait_for(lambda: self._stop.is_set() or (self._frame is not None
                                                                 and self._frame.seq > after_seq), timeout)
            f = self._frame
        return f if f is not None and f.seq > after_seq else None

    def samples_since(self, index: int) -> tuple[int, list[tuple[float, float]]]:
        """(next index, [(t, Ω), …]) of the trace samples with index ≥ ``index`` still held."""
        with self._cond:
            n = self._n_samples
            held = list(self._samples)
        first = n - len(held)
        start = max(index, first)
        return n, [(s[0], s[1]) for s in held[start - first:]]

    def snapshot(self) -> dict[str, Any]:
        """Parameters, numerics, speed, state summary and measurements, as plain JSON types."""
        with self._cond:
            f = self._frame
            return {
                "params": self.params.to_dict(),
                "numerics": self.numerics.to_dict(),
                "speed": self.speed,
                "fps": self.fps,
                "t": f.t if f else 0.0,
                "omega": f.omega if f else 0.0,
                "paused": self._paused,
                "message": self._message,
                "rate": self._rate,
                "max_rate": self._max_rate,
                "metrics": dict(self._metrics),
                "seq": f.seq if f else 0,
            }

    # ---- the stepping thread --------------------------------------------------------------------------
    def _apply(self, cmd: tuple) -> None:
        kind = cmd[0]
        if kind == "pause":
            self._paused = True
        elif kind == "resume":
            self._paused = False
        elif kind == "toggle":
            self._paused = not self._paused
        elif kind == "reset":
            self._build(reset=True)
            self._metrics = {}
            if self._halted:  # paused by a blow-up: the new run starts running
                self._paused = self._halted = False
        elif kind == "perturb":
            p, st = self.params, self._state.copy()
            size = cmd[1] * p.kappa * p.eta * max(p.E, 1e-12)
            if self.three_d:  # body components (P_N, P_Q, P_3)
                a = random.uniform(0.0, 2.0 * math.pi)
                st.P[0] += size * math.cos(a)
                st.P[1] += size * math.sin(a)
            else:
                st.P_Q += random.choice((-1.0, 1.0)) * size
            st.history = None
            self._state = st
            self._new_segment()
        elif kind == "set":
            _, p_changes, n_changes, speed = cmd
            if speed is not None:
                self.speed = float(speed)
            new_params = self.params.replace(**p_changes) if p_changes else None
            if n_changes or "motion" in p_changes:
                if not self.three_d:  # what the planar run comes back to (module docstring)
                    self._planar = {"scheme": self.numerics.scheme, "dt": self.numerics.dt}
                self.params, self.numerics = self._restart_settings(self.params, self.numerics, p_changes,
                                                                    n_changes)
                self._samples = collections.deque(
                    maxlen=int(math.ceil(2 * self.window / self.numerics.save_every)) + 1)
                self._build(reset=True)
                self._metrics = {}
            elif new_params is not None and new_params != self.params:
                self._change_params(new_params)

    def _change_params(self, new: Params) -> None:
        old, st = self.params, self._state.copy()
        scale = new.eta / old.eta
        if self.three_d:
            st.P = st.P * scale
            if new.alpha != old.alpha and st.r is not None:
                st.r = st.r - (new.alpha - old.alpha) * st.e_p[None, :]
        else:
            st.P_Q *= scale
            st.P_3 *= scale
        if not self.three_d and new.alpha != old.alpha and st.r is not None:
            st.r = st.r + (new.alpha - old.alpha) * base_tangent(st.theta)[None, :]
        st.history = None
        self.params = new
        self._state = st
        self._build(reset=False)
        self._message = ""
        self._new_segment()

    def _new_segment(self) -> None:
        self._segment_start = self._n_samples - 1  # the current sample starts the new history
        self._metrics = {}
        self._last_metrics = 0.0

    def _record(self) -> None:
        st = self._state
        if self.three_d:
            om, ep, xp = np.asarray(st.omega, float), st.e_p, st.x_p
            row = (st.t, float(np.linalg.norm(om)), *map(float, xp), *map(float, om), *map(float, ep))
        else:
            row = (st.t, st.omega, float(st.x_p[0]), float(st.x_p[1]))
        with self._cond:
            self._samples.append(row)
            self._n_samples += 1

    def _blown(self, why: str) -> None:
        self._paused = self._halted = True
        self._message = (f"the simulation blew up at t = {self._state.t:.5g} ({why}); "
                         "reset, or change the parameters and reset")

    def _loop(self) -> None:
        slice_s = 1.0 / self.fps
        self._last_metrics = 0.0
        rate_t, rate_sim = time.perf_counter(), self._state.t
        last_publish = 0.0
        while not self._stop.is_set():
            t0 = time.perf_counter()
            applied = False
            while True:
                try:
                    cmd = self._commands.get_nowait()
                except queue.Empty:
                    break
                applied = True
                try:
                    self._apply(cmd)
                except Exception as exc:  # a stepper that cannot be built for these numbers: say so
                    self._paused = True
                    self._message = f"{type(exc).__name__}: {exc}"
            if not self._paused:
                try:
                    self._advance(t0 + 0.9 * slice_s)
                except Exception as exc:  # e.g. a singular solve: stop stepping, keep serving
                    self._blown(f"{type(exc).__name__}: {exc}")
            now = time.perf_counter()
            if now - rate_t >= 1.0 or self._paused:
                if not self._paused:
                    self._rate = (self._state.t - rate_sim) / (now - rate_t)
                else:
                    self._rate = 0.0
                rate_t, rate_sim = now, self._state.t
            running = not self._paused
            if (running or applied) and now - self._last_metrics >= self.metrics_every:
                self._last_metrics = now
                try:
                    self._metrics = self.metrics()
                except Exception as exc:  # never let a measurement stop the simulation
                    self._metrics = {"regime": "undecided", "reason": f"analysis failed: {exc}"}
            if running or applied or now - last_publish >= 0.5:  # paused: two frames a second
                self._publish()
                last_publish = now
            time.sleep(max(0.0, t0 + slice_s - time.perf_counter()))

    def _advance(self, deadline: float) -> None:
        dt = self.numerics.dt
        goal = self._state.t + self.speed / self.fps
        stride = self.numerics.save_stride
        max_err = self.numerics.max_inextensibility_error
        step, stepper = self._stepper.step, self._stepper
        n_steps, t_start = 0, time.perf_counter()
        while self._state.t < goal - 1e-9 * dt:
            new = step(self._state)
            n_steps += 1
            if not np.all(np.isfinite(new.omega)):
                self._blown("Ω is no longer finite")
                return
            self._state = new
            if new.step % stride == 0:
                if new.r is not None and not np.isfinite(new.r).all():
                    self._blown("the filament is no longer finite")
                    return
                err = stepper.diagnostics(new).get("inextensibility_error", 0.0)
                if not err <= max_err:
                    self._blown(f"inextensibility error {err:.3g} > {max_err:g}: the filament collapses")
                    return
                self._record()
            if time.perf_counter() > deadline:
                break
        wall = time.perf_counter() - t_start
        if n_steps >= 10 and wall > 0:
            self._max_rate = n_steps * dt / wall

    def _publish(self) -> None:
        st = self._state
        extra: dict[str, Any] = {}
        if self.three_d:
            om, ep = np.asarray(st.omega, float), st.e_p
            r = st.r if st.r is not None else np.zeros((0, 3))
            omega, theta = float(np.linalg.norm(om)), float(math.acos(max(-1.0, min(1.0, float(ep[2])))))
            x_p = tuple(float(c) for c in st.x_p)
            extra = {"omega_vec": tuple(float(c) for c in om), "e_p": tuple(float(c) for c in ep)}
        else:
            r = st.r if st.r is not None else np.zeros((0, 2))
            omega, theta, x_p = st.omega, st.theta, (float(st.x_p[0]), float(st.x_p[1]))
        with self._cond:
            self._seq += 1
            self._frame = Frame(seq=self._seq, t=st.t, omega=omega, theta=theta, x_p=x_p, r=r.copy(),
                                paused=self._paused, message=self._message, rate=self._rate,
                                n_samples=self._n_samples, metrics=self._metrics, **extra)
            self._cond.notify_all()

    # ---- measurements ----------------------------------------------------------------------------------
    def history(self) -> np.ndarray:
        """The samples since the last change, at most the last ``window``: (t, Ω, y_p, z_p), shape (k, 4),
        or in 3D (t, |Ω|, x_p, y_p, z_p, Ω_x, Ω_y, Ω_z, e_p_x, e_p_y, e_p_z), shape (k, 11)."""
        with self._cond:
            n = self._n_samples
            held = list(self._samples)
        first = n - len(held)
        rows = held[max(0, self._segment_start - first):]
        a = np.array(rows, dtype=float).reshape(-1, len(_COLUMNS_3D) if self.three_d else 4)
        if a.size:
            a = a[a[:, 0] >= a[-1, 0] - self.window - 1e-9]
        return a

    def metrics(self) -> dict[str, Any]:
        """Regime, Ω amplitude, period and swimming speed of the recent history (module docstring)."""
        from ..analysis import classify, periodic_state, swim_speed

        h = self.history()
        p = self.params
        out: dict[str, Any] = {"regime": "undecided", "reason": "", "omega_amplitude": math.nan,
                               "omega_mean": math.nan, "period": math.nan, "swim_speed": math.nan,
                               "history": float(h[-1, 0] - h[0, 0]) if len(h) else 0.0}
        if len(h) < 20:
            out["reason"] = "too few samples yet"
            return out
        if self.three_d:
            return self._metrics_3d(h, out)
        t, om, y, z = h.T
        cls = classify(t, om, quincke_rate=p.quincke_rate, kappa=p.kappa)
        out["regime"], out["reason"] = cls.regime, cls.reason
        ps = None
        if cls.regime == "oscillating":
            ps = periodic_state(t, om)
            out.update(omega_amplitude=ps.amplitude, omega_mean=ps.mean, period=ps.period)
        elif cls.regime in ("spinning", "stationary"):
            k = t >= t[-1] - 0.1 * (t[-1] - t[0])
            out.update(omega_amplitude=0.5 * float(om[k].max() - om[k].min()), omega_mean=float(om[k].mean()))
        if cls.regime != "undecided":
            sw = swim_speed(t, y, z, om, regime=cls.regime,
                            phase_times=ps.phase_times if ps is not None else None)
            out["swim_speed"] = sw.speed
        else:  # a running estimate while undecided: half the range of Ω over the last 10 % (documented)
            k = t >= t[-1] - 0.1 * (t[-1] - t[0])
            out["omega_amplitude_running"] = 0.5 * float(om[k].max() - om[k].min())
        return out

    def _metrics_3d(self, h: np.ndarray, out: dict[str, Any]) -> dict[str, Any]:
        """:func:`~elastoquincke.analysis.three_d.classify_3d` of the recent 3D history."""
        from ..analysis.three_d import classify_3d

        p = self.params
        c = classify_3d(h[:, 0], h[:, 5:8], h[:, 8:11], h[:, 2:5], quincke_rate=p.quincke_rate,
                        kappa=p.kappa)
        out.update(regime=c["regime"], reason=c["reason"], omega_amplitude=c["omega_amplitude"],
                   omega_mean=c["omega_magnitude_mean"], omega_magnitude_mean=c["omega_magnitude_mean"],
                   period=c["period"], swim_speed=c["swim_speed"], swim_velocity=c["swim_velocity"],
                   out_of_plane=c["out_of_plane"])
        if c["regime"] == "undecided":  # running estimates (documented as for the planar Ω)
            k = h[:, 0] >= h[-1, 0] - 0.1 * (h[-1, 0] - h[0, 0])
            out["omega_amplitude_running"] = 0.5 * float(np.ptp(h[k, 1]))
        return out

    def frame_dict(self, frame: Frame, trace: list[tuple[float, float]]) -> dict[str, Any]:
        """A frame as the JSON object sent to the page (numbers rounded for size). A 3D frame has
        ``x`` too (r(s) − x_p has three components), ``x_p`` with three, ``omega`` = |Ω|,
        ``omega_vec`` = Ω, ``e_p``, ``theta`` = the tilt of e_p from E, and the trace is |Ω|(t).
        ``mode`` = {``motion``, ``eps_P_out``, ``scheme``} in both."""
        r = frame.r
        mode = {"motion": self.params.motion, "eps_P_out": self.numerics.eps_P_out,
                "scheme": self.numerics.scheme}
        if r.ndim == 2 and r.shape[1] == 3:
            xp = frame.x_p
            return {
                "seq": frame.seq, "t": frame.t, "omega": frame.omega, "theta": frame.theta,
                "x_p": list(xp), "alpha": self.params.alpha,
                "x": np.round(r[:, 0] - xp[0], 5).tolist(),
                "y": np.round(r[:, 1] - xp[1], 5).tolist(),
                "z": np.round(r[:, 2] - xp[2], 5).tolist(),
                "omega_vec": list(frame.omega_vec or ()), "e_p": list(frame.e_p or ()),
                "trace": [[round(a, 4), round(b, 6)] for a, b in trace],
                "paused": frame.paused, "message": frame.message, "rate": frame.rate,
                "max_rate": self._max_rate, "speed": self.speed,
                "params": {k: getattr(self.params, k) for k in STEERABLE}, "mode": mode,
                "metrics": frame.metrics,
            }
        return {
            "seq": frame.seq,
            "t": frame.t,
            "omega": frame.omega,
            "theta": frame.theta,
            "x_p": list(frame.x_p),
            "alpha": self.params.alpha,
            "y": np.round(r[:, 0] - frame.x_p[0], 5).tolist(),
            "z": np.round(r[:, 1] - frame.x_p[1], 5).tolist(),
            "trace": [[round(a, 4), round(b, 6)] for a, b in trace],
            "paused": frame.paused,
            "message": frame.message,
            "rate": frame.rate,
            "max_rate": self._max_rate,
            "speed": self.speed,
            "params": {k: getattr(self.params, k) for k in STEERABLE},
            "mode": mode,
            "metrics": frame.metrics,
        }
