"""Run control: the front door :func:`simulate` and :func:`resume`.

The model (a stepper from :func:`elastoquincke.numerics.registry.make_stepper`) knows the equations and
one time step; this module knows the run: how many steps, what to save when, when to checkpoint,
how to stop (t_end, blow-up, wall-time limit, Ctrl-C / SIGTERM), progress, and where the output goes:
a run owns its output file (lock ``<out>.lock``) and never replaces an existing run unless
``overwrite=True``.

Between two saved samples the run calls the stepper's ``advance(state, n_steps)`` when it has one (many
steps in one call of compiled code), else ``step`` in a plain loop; the numbers are the same bit for bit
either way (see :func:`_advance`). A run written to a file imports neither xarray nor pandas: the
:class:`~elastoquincke.result.Result` is built from the data only when asked for (:class:`RunOutcome`).
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

import numpy as np

from ._files import RunLock
from .io import (
    MemoryWriter,
    NetCDFWriter,
    _dataset_from_parts,
    has_run_data,
    load_state,
    open_run,
    parts_dir,
    read_run_attrs,
)
from .numerics.registry import make_stepper, scheme_info
from .numerics.state import State
from .params import Numerics, ParameterError, Params, check_compatible
from .result import Result

__all__ = ["simulate", "resume", "BlowUp"]

log = logging.getLogger(__name__)


class BlowUp(RuntimeError):
    """Raised inside the loop when the state is no longer trustworthy."""


class RunOutcome:
    """What a run did (status, message, final state, file, wall time), before its data become a Dataset.

    :func:`simulate` and :func:`resume` return ``outcome.result()``; the command line uses the outcome
    itself, so that a run written to a file never imports xarray (with pandas, about half a second)
    unless a summary is asked for.
    """

    def __init__(self, status: str, message: str, state, path: Path | None, wall_time: float, *,
                 dataset=None, pieces=None, attrs=None):
        self.status, self.message, self.state, self.wall_time = status, message, state, wall_time
        self.path = Path(path) if path is not None else None
        self._dataset, self._pieces, self._attrs = dataset, pieces, attrs

    def dataset(self):
        """The run as an :class:`xarray.Dataset`: from the pieces kept in memory, else from its file."""
        if self._dataset is None:
            if self._pieces:
                ds = _dataset_from_parts(self._pieces)
                ds.attrs.update(self._attrs or {})
            else:
                ds = open_run(self.path)
            self._dataset, self._pieces = ds, None
        return self._dataset

    def result(self) -> Result:
        return Result(self.dataset(), self.status, self.message, state=self.state, path=self.path,
                      wall_time=self.wall_time)


def _blow_up_message(params: Params, numerics: Numerics, t: float, what: str) -> str:
    msg = f"numerical blow-up at t = {t:.6g}: {what}. "
    hint = scheme_info(numerics.scheme).stability_hint(params, numerics.dt)
    if hint is not None:
        msg += hint
    else:
        msg += "Reduce dt (e.g. halve it) or increase n; the data up to the last good sample are kept."
    return msg


def _record(stepper, st: State) -> dict[str, float]:
    record = getattr(stepper, "record", None)
    if record is not None:  # the 3D steppers give their own sample (io.series_names of their model)
        return record(st)
    d = stepper.diagnostics(st)
    d.update(
        t=st.t,
        omega=st.omega,
        theta=st.theta,
        y_p=float(st.x_p[0]),
        z_p=float(st.x_p[1]),
        U_y=float(st.U[0]),
        U_z=float(st.U[1]),
        P_Q=st.P_Q,
        P_3=st.P_3,
    )
    return d


def _prepare_output(out: str | Path) -> Path:
    """Check an output path before anything is computed; create its folder. ParameterError if unusable."""
    import os

    if str(out).strip() == "":
        raise ParameterError("out (output file) must be a file name, got ''")
    out = Path(out)
    if out.is_dir():
        raise ParameterError(f"out (output file) {out} is a directory; give a file name such as "
                             f"{out / 'run.nc'}")
    parent = out.parent
    for anc in (parent, *parent.parents):
        if anc.exists():
            if not anc.is_dir():
                raise ParameterError(f"out (output file) {out}: {anc} is a file, not a folder")
            break
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"out (output file) {out}: cannot create its folder {parent}: "
                             f"{exc.strerror or exc}") from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError(f"out (output file) {out}: the folder {parent} is not writable")
    return out


def _lock(path: Path) -> RunLock:
    """Own a run's output for the whole run (one writer per run), or refuse before touching anything."""
    lock = RunLock(path)
    try:
        return lock.acquire()
    except BlockingIOError:
        raise ParameterError(
            f"{path} is being written by another run (it holds {lock.path.name}); wait for it to finish "
            "or choose another output file"
        ) from None


def simulate(
    params: Params,
    numerics: Numerics | None = None,
    *,
    out: str | Path | None = None,
    progress: bool = False,
    stop_wall_time: float | None = None,
    callback: Callable[[State], None] | None = None,
    overwrite: bool = False,
    checkpoint_every: float = 5.0,
) -> Result:
    """Run the sphere–filament model (or the lone sphere when ``params.filament`` is False).

    Parameters
    ----------
    params, numerics
        The physical groups and the numerics (defaults: :class:`Numerics`).
    out
        netCDF file to stream the run to. Without it the run is kept in memory. The run owns ``out``
        while it goes (a lock file ``<out>.lock``): a second run to the same file is refused with a
        :class:`ParameterError` before it touches anything.
    progress
        Show a progress bar (simulated time, speed, ETA) on stderr.
    stop_wall_time
        Stop cleanly (status ``"interrupted"``, resumable) after this many seconds of wall time.
    callback
        Called with the state after every saved sample.
    overwrite
        With ``out``: replace an existing run in ``out`` (its file, or the parts a killed run left in
        ``<out>.parts/``). Default False: an existing run is never deleted; a
        :class:`ParameterError` says to pass ``overwrite=True`` or to continue it with :func:`resume`.
    checkpoint_every
        With ``out``: wall-time seconds between checkpoints (a killed run loses at most this much);
        finite and >= 0 (0: a checkpoint at every saved shape, many part files; the CLI wants > 0).

    Returns
    -------
    Result
        ``status`` is ``"completed"``, ``"blown_up"`` (with a message saying what to change; all
        samples up to the blow-up are kept) or ``"interrupted"`` (Ctrl-C, SIGTERM, wall-time limit).
    """
    return _simulate(params, numerics, out=out, progress=progress, stop_wall_time=stop_wall_time,
                     callback=callback, overwrite=overwrite, checkpoint_every=checkpoint_every).result()


def _simulate(params, numerics=None, *, out=None, progress=False, stop_wall_time=None, callback=None,
              overwrite=False, checkpoint_every=5.0) -> RunOutcome:
    """:func:`simulate` without building the Dataset (the command line's ``run``)."""
    numerics = numerics or Numerics()
    if not isinstance(params, Params):
        raise ParameterError(f"params must be an elastoquincke.Params, got {type(params).__name__}")
    if not isinstance(numerics, Numerics):
        raise ParameterError(f"numerics must be an elastoquincke.Numerics, got {type(numerics).__name__}")
    _check_checkpoint_every(checkpoint_every)
    if callback is not None and not callable(callback):
        raise ParameterError(f"callback must be callable, got {type(callback).__name__}")
    lock = None
    if out is not None:
        out = _prepare_output(out)
        lock = _lock(out)
    try:
        if out is not None and has_run_data(out) and not overwrite:
            raise ParameterError(
                f"{out} already holds a run ({_describe(out)}); pass overwrite=True (--overwrite) to "
                f"replace it, or continue it with resume() (--resume {out})"
            )
        check_compatible(params, numerics)  # e.g. motion="3d" has no scheme="bdf2-adaptive"
        stepper = make_stepper(params, numerics)
        s = stepper.grid.s if _has_shapes(stepper) else None
        if out is not None:
            writer = NetCDFWriter(out, params, numerics, stepper.model, s, checkpoint_every=checkpoint_every)
        else:
            writer = MemoryWriter(params, numerics, stepper.model, s)
        st = stepper.initial_state()
        writer.append(_record(stepper, st))
        if s is not None:
            writer.append_shape(st.t, st.r)
        writer.checkpoint(st, force=True)
        return _run(stepper, st, writer, numerics, progress, stop_wall_time, callback, out)
    finally:
        if lock is not None:
            lock.release()


def _check_checkpoint_every(value) -> None:
    try:
        ok = math.isfinite(float(value)) and float(value) >= 0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParameterError(f"checkpoint_every (wall-time seconds between checkpoints) must be finite "
                             f"and >= 0, got {value!r}")


def _describe(path: Path) -> str:
    """One phrase saying what a run on disk is: its status and how far it got."""
    try:
        st, attrs = load_state(path)
    except Exception:  # noqa: BLE001 - only for a message
        return "unreadable or not a run"
    status = attrs.get("status", "?")
    if status == "running" and parts_dir(path).is_dir():
        status = "killed"
    return f"status {status}, t = {st.t:g} of t_end = {attrs.get('t_end', float('nan')):g}"


def resume(
    path: str | Path,
    *,
    t_end: float | None = None,
    progress: bool = False,
    stop_wall_time: float | None = None,
    callback: Callable[[State], None] | None = None,
    checkpoint_every: float = 5.0,
) -> Result:
    """Continue a run from the checkpoint of its file, appending to the same file.

    The continued run is the same, step for step, as one that was never interrupted: the checkpoint
    holds the exact state and the series written after it are discarded. ``t_end`` extends (or
    restates) the final time; it may not be earlier than the time the run already reached.

    * an interrupted or killed run (its parts, ``<path>.parts/``) continues to ``t_end`` (default: its
      own);
    * a finished run with no later ``t_end`` is "nothing to do": status ``completed``, the file is not
      touched;
    * a blown-up run is refused (:class:`ParameterError`): resuming would repeat the blow-up; start a
      new run with the change its message suggests (``overwrite=True``);
    * a run that another process is writing is refused (one writer per run).
    """
    return _resume(path, t_end=t_end, progress=progress, stop_wall_time=stop_wall_time,
                   callback=callback, checkpoint_every=checkpoint_every).result()


def _resume(path, *, t_end=None, progress=False, stop_wall_time=None, callback=None,
            checkpoint_every=5.0) -> RunOutcome:
    """:func:`resume` without building the Dataset (the command line's ``run --resume``)."""
    path = Path(path)
    if not has_run_data(path):
        raise ParameterError(f"cannot resume: {path} does not exist (nor parts of a killed run)")
    if t_end is not None:
        try:
            t_end = float(t_end)
        except (TypeError, ValueError):
            raise ParameterError(f"t_end (final time) must be a number, got {t_end!r}") from None
    _check_checkpoint_every(checkpoint_every)
    lock = _lock(path)
    try:
        try:
            st, attrs = load_state(path)
        except (OSError, ValueError) as exc:
            raise ParameterError(f"cannot resume {path}: {exc}") from None
        params, numerics, model = read_run_attrs(attrs)
        status = str(attrs.get("status", "running"))
        merged = not parts_dir(path).is_dir()
        if status == "blown_up":
            raise ParameterError(
                f"cannot resume {path}: it blew up at t = {st.t:.6g} and resuming would repeat it "
                f"({attrs.get('message', '')}). Start a new run with that change and overwrite=True "
                "(--overwrite)"
            )
        if t_end is not None:
            asked = numerics.replace(t_end=t_end)
            if asked.n_steps < st.step:
                raise ParameterError(
                    f"t_end (final time) must not be before the time {path} already reached, "
                    f"t = {st.t:.6g}; got {t_end:g}"
                )
            numerics = asked
        decided = t_end is None and numerics.stop != "t_end" and "t_stopped" in attrs
        if (st.step >= numerics.n_steps or decided) and merged and status == "completed":
            msg = (f"nothing to do: {path} already reached t = {st.t:g}; give a later t_end "
                   "(--t-end) to continue it")
            return RunOutcome("completed", msg, st, path, 0.0)
        stepper = make_stepper(params, numerics)
        s = stepper.grid.s if _has_shapes(stepper) else None
        writer = NetCDFWriter(path, params, numerics, model, s, mode="a", checkpoint_every=checkpoint_every)
        wall_before = float(attrs.get("wall_time_s", 0.0) or 0.0)
        return _run(stepper, st, writer, numerics, progress, stop_wall_time, callback, path,
                    wall_before=wall_before)
    finally:
        lock.release()


def _stop_rule(numerics, writer, st, path):
    """The stopping rule of ``Numerics.stop`` (``"decided"`` or ``"growth"``; None for ``"t_end"``)
    with the samples up to ``st`` (the run's own history when resumed, read from its file by the
    rule's ``SERIES``). The rule is that of the run's model (:func:`~.analysis.stopping.rule_for`: Ω
    for the planar models; Ω and e_p, 3-vectors, for the 3D model; ``"growth"``: the classifier, then
    the growth fit of the summary, planar only); the loop feeds it every saved state (``add_state``)."""
    if numerics.stop == "t_end":
        return None
    from .analysis.stopping import rule_for

    try:  # the classifier (and growth fit) of the run's own summary (planar or 3D)
        rule = rule_for(writer.attrs, numerics.stop)
    except ValueError as exc:
        raise ParameterError(f"stop={numerics.stop!r}: {exc}") from None
    if st.step > 0 and path is not None:  # resumed: classify the whole run, not only the new part
        ds = open_run(path)
        t = np.asarray(ds["t"].values, dtype=float)
        keep = t <= st.t
        checked = np.rint(t[keep] / numerics.dt).astype(np.int64) % numerics.shape_stride == 0
        rule.extend_series({k: np.asarray(ds[k].values, dtype=float)[keep] for k in rule.SERIES}, checked)
    else:
        rule.add_state(st)
    return rule


def _run_prebuilt(stepper, numerics: Numerics, writer, *, callback=None, stop_wall_time=None) -> Result:
    """Run a stepper built elsewhere, in memory, with the loop of :func:`simulate`.

    For a model that is not a :class:`Params` run of :func:`make_stepper`: the prescribed-oscillation
    run (:func:`~elastoquincke.numerics.prescribed.run_prescribed`). ``stepper`` has ``params``,
    ``model``, ``initial_state``, ``step`` (or ``advance``) and ``diagnostics`` (or ``record``);
    ``writer`` takes the records (:func:`_record`) as :class:`~elastoquincke.io.MemoryWriter` does
    (``append``, ``append_shape``, ``checkpoint``, ``attrs``, ``finish(status, message) -> Dataset``).
    The same blow-up checks, steps per call, Ctrl-C handling (status ``"interrupted"``, the samples so
    far kept) and :class:`Result` as :func:`simulate`; nothing to resume (no file).
    """
    st = stepper.initial_state()
    writer.append(_record(stepper, st))
    if _has_shapes(stepper):
        writer.append_shape(st.t, st.r)
    writer.checkpoint(st, force=True)
    return _run(stepper, st, writer, numerics, False, stop_wall_time, callback, None,
                resumable=False).result()


def _run(stepper, st, writer, numerics, progress, stop_wall_time, callback, path, *,
         wall_before: float = 0.0, resumable: bool = True) -> RunOutcome:
    params = stepper.params
    n_steps = numerics.n_steps
    save_stride, shape_stride = numerics.save_stride, numerics.shape_stride
    has_shapes = _has_shapes(stepper)
    max_err = numerics.max_inextensibility_error
    bar = None
    if progress:
        if "IPython" in sys.modules:  # a notebook's widget bar (tqdm.auto also imports asyncio, ~20 ms)
            from tqdm.auto import tqdm
        else:
            from tqdm import tqdm

        bar = tqdm(
            total=round(numerics.t_end, 10), initial=round(st.t, 10), unit="t", unit_scale=False,
            desc="simulating", dynamic_ncols=True, mininterval=0.5,
            bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}, {rate_fmt}]",
        )
    status, message = "completed", ""
    decider = _stop_rule(numerics, writer, st, path)  # Numerics.stop "decided"/"growth", else None
    t0 = time.perf_counter()
    last_bar = st.t
    good = st
    try:
        while st.step < n_steps:
            # every step up to the next saved sample in one go (advance, or a plain loop of step)
            st = _advance(stepper, st, min(save_stride - st.step % save_stride, n_steps - st.step),
                          numerics)
            rec = _record(stepper, st)
            err = rec.get("inextensibility_error", 0.0)
            if not err <= max_err:
                raise BlowUp(_blow_up_message(
                    params, numerics, st.t,
                    f"inextensibility error {err:.3g} exceeds max_inextensibility_error = {max_err:g} "
                    "(the filament is collapsing)",
                ))
            # order matters for a consistent checkpoint if interrupted here: the writer drops
            # records and shapes later than the state it checkpoints
            if has_shapes and (st.step % shape_stride == 0 or st.step == n_steps):
                writer.append_shape(st.t, st.r)
            writer.append(rec)
            good = st
            if callback is not None:
                callback(st)
            if decider is not None:
                decider.add_state(st)
            if st.step % shape_stride == 0 or st.step == n_steps:
                writer.checkpoint(st)
                if decider is not None and st.step < n_steps and decider.check().decided:
                    break  # at a checkpointed shape sample
                if bar is not None and st.step < n_steps:  # the last one: close() shows it, once
                    bar.update(st.t - last_bar)
                    last_bar = st.t
                if stop_wall_time is not None and time.perf_counter() - t0 > stop_wall_time:
                    raise KeyboardInterrupt("wall-time limit")
        message = f"reached t_end = {numerics.t_end:g} in {st.step} steps"
        if hasattr(stepper, "step_counts"):  # adaptive scheme: st.step counts Δt grid units
            acc, rej = stepper.step_counts(st)
            message = (f"reached t_end = {numerics.t_end:g} in {acc} accepted steps ({rej} rejected) "
                       "under step-size control")
        if decider is not None and decider.decision.decided:
            writer.attrs.update(stopped_when_decided=decider.decision.summary(), t_stopped=st.t)
            message = (f"stopped_when_decided: {decider.decision.summary()} (at t = {st.t:g} of "
                       f"t_end = {numerics.t_end:g}, {st.step} steps)")
    except BlowUp as exc:
        status, message = "blown_up", str(exc)
        log.warning(message)
    except KeyboardInterrupt as exc:
        status = "interrupted"
        why = str(exc) or "interrupted"
        message = f"{why} at t = {good.t:.6g}"
        if resumable:
            message += "; continue with resume() / --resume"
    finally:
        if bar is not None:
            bar.n = round(good.t, 10)  # set, not update(): close() then prints the final line only once
            bar.close()
    wall = time.perf_counter() - t0
    # recorded in the file too (summed over the segments of a resumed run)
    writer.attrs["wall_time_s"] = wall_before + wall
    # the last good sample is consistent: checkpoint it so that nothing finished is lost
    if isinstance(writer, NetCDFWriter):
        pieces = writer.finish(status, message, state=good)
        outcome = RunOutcome(status, message, good, path, wall, pieces=pieces, attrs=dict(writer.attrs))
    else:
        writer.checkpoint(good)
        outcome = RunOutcome(status, message, good, path, wall, dataset=writer.finish(status, message))
    log.info("%s: %s (%.2f s)", status, message, wall)
    return outcome


_NOT_FINITE = "the solution is no longer finite"


def _finite(st: State) -> bool:
    om = st.omega  # a number (planar) or a 3-vector (3D model)
    ok = math.isfinite(om) if isinstance(om, float) else bool(np.isfinite(om).all())
    return ok and (st.r is None or bool(np.isfinite(st.r).all()))


def _has_shapes(stepper) -> bool:
    """Whether the model has a filament whose shapes r(s) are saved (planar or 3D)."""
    return stepper.model in ("full", "full3d", "multi3d")


def _reraise_interrupt(exc: SystemError) -> NoReturn:
    """Ctrl-C or SIGTERM (``KeyboardInterrupt``, see ``_signals``) that arrived while compiled code ran
    reaches Python as numba's ``SystemError("... returned a result with an exception set")`` caused by
    the ``KeyboardInterrupt``: raise that, so that the run stops cleanly at its last saved sample."""
    cause = exc.__cause__ or exc.__context__
    if isinstance(cause, KeyboardInterrupt):
        raise cause from None
    raise exc


def _advance(stepper, st: State, n: int, numerics: Numerics) -> State:
    """``n`` steps from ``st``: one call of the stepper's ``advance`` if it has one, else ``step`` n times.

    ``advance(state, n_steps) -> (state, n_done)`` (the compiled steppers) takes the steps in compiled
    code and stops after the first step whose Ω or r is not finite (``n_done < n_steps``), returning
    that step's state; its numbers are those of ``n_done`` calls of ``step``, bit for bit. The plain
    loop checks every step. Either way a blow-up is reported at the very step where it happened.
    """
    advance = getattr(stepper, "advance", None)
    if advance is not None:
        try:
            new, done = advance(st, n)
        except SystemError as exc:
            _reraise_interrupt(exc)
        if not _finite(new):
            raise BlowUp(_blow_up_message(stepper.params, numerics, new.t, _NOT_FINITE))
        if done != n:
            raise RuntimeError(f"{type(stepper).__name__}.advance took {done} of {n} steps with a finite "
                               "solution")
        return new
    for _ in range(n):
        try:
            new = stepper.step(st)
        except SystemError as exc:
            _reraise_interrupt(exc)
        if not _finite(new):
            raise BlowUp(_blow_up_message(stepper.params, numerics, new.t, _NOT_FINITE))
        st = new
    return st
