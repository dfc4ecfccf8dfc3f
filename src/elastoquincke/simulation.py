"""Run control: the front door :func:`simulate` and :func:`resume`.

The model (:mod:`elastoquincke.numerics.stepper`) knows the equations and one time step; this module
knows the run: how many steps, what to save when, when to checkpoint, how to stop (t_end, blow-up,
wall-time limit, Ctrl-C / SIGTERM), progress, and where the output goes.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .io import MemoryWriter, NetCDFWriter, load_state, open_run, read_run_attrs
from .numerics.stepper import State, make_stepper
from .params import Numerics, ParameterError, Params
from .result import Result

__all__ = ["simulate", "resume", "BlowUp"]

log = logging.getLogger(__name__)


class BlowUp(RuntimeError):
    """Raised inside the loop when the state is no longer trustworthy."""


def _blow_up_message(params: Params, numerics: Numerics, t: float, what: str) -> str:
    bdt = params.beta_p * numerics.dt
    msg = f"numerical blow-up at t = {t:.6g}: {what}. "
    if params.filament and numerics.scheme == "paper" and bdt > 0.5:
        msg += (
            f"The paper's lagged-tension scheme is stable only for beta_p*dt <~ 0.5 (here "
            f"beta_p*dt = {bdt:.3g}): reduce dt to <= {0.5 / params.beta_p:.3g}."
        )
    else:
        msg += "Reduce dt (e.g. halve it) or increase n; the data up to the last good sample are kept."
    return msg


def _record(stepper, st: State) -> dict[str, float]:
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


def simulate(
    params: Params,
    numerics: Numerics | None = None,
    *,
    out: str | Path | None = None,
    progress: bool = False,
    stop_wall_time: float | None = None,
    callback: Callable[[State], None] | None = None,
    overwrite: bool = True,
    checkpoint_every: float = 5.0,
) -> Result:
    """Run the sphere–filament model (or the lone sphere when ``params.filament`` is False).

    Parameters
    ----------
    params, numerics
        The physical groups and the numerics (defaults: :class:`Numerics`).
    out
        netCDF file to stream the run to. Without it the run is kept in memory.
    progress
        Show a progress bar (simulated time, speed, ETA) on stderr.
    stop_wall_time
        Stop cleanly (status ``"interrupted"``, resumable) after this many seconds of wall time.
    callback
        Called with the state after every saved sample.
    checkpoint_every
        With ``out``: wall-time seconds between checkpoints (a killed run loses at most this much).

    Returns
    -------
    Result
        ``status`` is ``"completed"``, ``"blown_up"`` (with a message saying what to change; all
        samples up to the blow-up are kept) or ``"interrupted"`` (Ctrl-C, SIGTERM, wall-time limit).
    """
    numerics = numerics or Numerics()
    if not isinstance(params, Params):
        raise ParameterError(f"params must be an elastoquincke.Params, got {type(params).__name__}")
    if not isinstance(numerics, Numerics):
        raise ParameterError(f"numerics must be an elastoquincke.Numerics, got {type(numerics).__name__}")
    stepper = make_stepper(params, numerics)
    s = stepper.grid.s if stepper.model == "full" else None
    if out is not None:
        out = Path(out)
        if out.exists() and not overwrite:
            raise ParameterError(f"output file {out} exists; pass overwrite=True or resume it")
        writer = NetCDFWriter(out, params, numerics, stepper.model, s, checkpoint_every=checkpoint_every)
    else:
        writer = MemoryWriter(params, numerics, stepper.model, s)
    st = stepper.initial_state()
    writer.append(_record(stepper, st))
    if s is not None:
        writer.append_shape(st.t, st.r)
    writer.checkpoint(st, force=True)
    return _run(stepper, st, writer, numerics, progress, stop_wall_time, callback, out)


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
    restates) the final time.
    """
    from .io import parts_dir

    path = Path(path)
    if not path.exists() and not parts_dir(path).exists():
        raise ParameterError(f"cannot resume: {path} does not exist")
    try:
        st, attrs = load_state(path)
    except (OSError, ValueError) as exc:
        raise ParameterError(f"cannot resume {path}: {exc}") from None
    params, numerics, model = read_run_attrs(attrs)
    if t_end is not None:
        numerics = numerics.replace(t_end=float(t_end))
    stepper = make_stepper(params, numerics)
    s = stepper.grid.s if stepper.model == "full" else None
    writer = NetCDFWriter(path, params, numerics, model, s, mode="a", checkpoint_every=checkpoint_every)
    if st.step >= numerics.n_steps:
        writer.finish("completed", f"nothing to do: the run already reached t = {st.t:g}")
        ds = open_run(path)
        return Result(ds, "completed", ds.attrs["message"], state=st, path=path, wall_time=0.0)
    return _run(stepper, st, writer, numerics, progress, stop_wall_time, callback, path)


def _run(stepper, st, writer, numerics, progress, stop_wall_time, callback, path) -> Result:
    params = stepper.params
    n_steps = numerics.n_steps
    save_stride, shape_stride = numerics.save_stride, numerics.shape_stride
    has_shapes = stepper.model == "full"
    max_err = numerics.max_inextensibility_error
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=round(numerics.t_end, 10), initial=round(st.t, 10), unit="t", unit_scale=False,
            desc="simulating", dynamic_ncols=True, mininterval=0.5,
            bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}, {rate_fmt}]",
        )
    status, message = "completed", ""
    t0 = time.perf_counter()
    last_bar = st.t
    good = st
    try:
        while st.step < n_steps:
            new = stepper.step(st)
            if not (math.isfinite(new.omega) and (new.r is None or np.isfinite(new.r).all())):
                raise BlowUp(_blow_up_message(params, numerics, new.t, "the solution is no longer finite"))
            st = new
            if st.step % save_stride == 0 or st.step == n_steps:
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
                if st.step % shape_stride == 0 or st.step == n_steps:
                    writer.checkpoint(st)
                    if bar is not None:
                        bar.update(st.t - last_bar)
                        last_bar = st.t
                    if stop_wall_time is not None and time.perf_counter() - t0 > stop_wall_time:
                        raise KeyboardInterrupt("wall-time limit")
        message = f"reached t_end = {numerics.t_end:g} in {st.step} steps"
    except BlowUp as exc:
        status, message = "blown_up", str(exc)
        log.warning(message)
    except KeyboardInterrupt as exc:
        status = "interrupted"
        why = str(exc) or "interrupted"
        message = f"{why} at t = {good.t:.6g}; continue with resume() / --resume"
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    # the last good sample is consistent: checkpoint it so that nothing finished is lost
    if isinstance(writer, NetCDFWriter):
        ds = writer.finish(status, message, state=good)
        if ds is None:
            ds = open_run(path)
    else:
        writer.checkpoint(good)
        ds = writer.finish(status, message)
    ds.attrs["wall_time_s"] = wall
    log.info("%s: %s (%.2f s)", status, message, wall)
    return Result(ds, status, message, state=good, path=Path(path) if path else None, wall_time=wall)
