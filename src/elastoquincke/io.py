"""Result files: self-describing netCDF4 (HDF5) written with h5netcdf, streamed as a run goes.

Layout of a run file (see docs/conventions.md):

* dimension ``t`` (unlimited): time series of the particle, the dipole, the torques, the base tension and
  the inextensibility error;
* dimensions ``t_shape`` (unlimited), ``s``, ``component``: the filament shape ``r``;
* group ``checkpoint``: the full state at the last checkpoint (exact float64), from which
  :func:`elastoquincke.simulate.resume` continues bit for bit;
* global attributes: every parameter, the derived groups, the model, the package version, the status
  and its message.

Records are buffered in memory and flushed to disk at every checkpoint, so memory stays bounded whatever
``t_end`` is, and a run that is killed keeps everything up to its last checkpoint.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import h5netcdf
import h5py
import numpy as np
import xarray as xr

from ._version import __version__
from .params import Numerics, Params

__all__ = ["VARIABLES", "series_names", "MemoryWriter", "NetCDFWriter", "run_attrs", "read_run_attrs"]

#: long names of every output variable (all dimensionless: units "1")
VARIABLES: dict[str, str] = {
    "t": "dimensionless time t/tau_s",
    "omega": "particle rotation rate Omega = d theta/dt",
    "theta": "particle orientation angle theta from e_z",
    "y_p": "particle centre, y component",
    "z_p": "particle centre, z component",
    "U_y": "particle velocity, y component",
    "U_z": "particle velocity, z component",
    "P_Q": "retarding dipole, Q component (rotating frame)",
    "P_3": "retarding dipole, e_3 component (rotating frame)",
    "torque_elastic": "elastic torque of the filament on the particle (x component)",
    "torque_electric": "electric torque P x E on the particle (x component)",
    "torque_hydro": "hydrodynamic torque -eta*Omega on the particle (x component)",
    "tension_base": "line tension at the filament base T(s=0)",
    "inextensibility_error": "max over s of | |r_s| - 1 |",
    "theta1": "minimal model: angle of rod 2 relative to rod 1",
    "omega1": "minimal model: rotation rate of rod 2 relative to rod 1",
    "t_shape": "dimensionless time of the saved filament shapes",
    "s": "arclength along the filament s/L",
    "r": "filament centreline r(s)",
}

_COMMON = [
    "omega", "theta", "y_p", "z_p", "U_y", "U_z", "P_Q", "P_3",
    "torque_elastic", "torque_electric", "torque_hydro",
]


def series_names(model: str) -> list[str]:
    """Time-series variables written for a model (besides ``t``)."""
    if model == "full":
        return _COMMON + ["tension_base", "inextensibility_error"]
    return list(_COMMON)


def run_attrs(params: Params, numerics: Numerics, model: str) -> dict[str, Any]:
    """Global attributes: every parameter, the derived groups, the model and the package version."""
    attrs: dict[str, Any] = {}
    for key, val in {**params.to_dict(), **numerics.to_dict()}.items():
        attrs[key] = int(val) if isinstance(val, bool) else val
    attrs.update(params.derived())
    attrs.update(model=model, elastoquincke_version=__version__, status="running", message="")
    attrs["title"] = "elastoquincke run: Quincke sphere with an elastic filament"
    attrs["references"] = (
        "L. Zhu and H. A. Stone, Harnessing elasticity to generate self-oscillation via an "
        "electrohydrodynamic instability, J. Fluid Mech."
    )
    return attrs


def read_run_attrs(attrs: dict[str, Any]) -> tuple[Params, Numerics, str]:
    """Inverse of :func:`run_attrs`."""
    import dataclasses

    def pick(cls):
        out = {}
        for f in dataclasses.fields(cls):
            if f.name in attrs:
                v = attrs[f.name]
                if isinstance(v, np.generic):
                    v = v.item()
                if isinstance(v, bytes):
                    v = v.decode()
                if f.type in ("bool", bool):
                    v = bool(v)
                if f.name == "n":
                    v = int(v)
                out[f.name] = v
        return cls(**out)

    return pick(Params), pick(Numerics), str(attrs.get("model", "full"))


class _Buffer:
    def __init__(self, names: list[str]):
        self.names = names
        self.rows: list[list[float]] = []

    def add(self, values: dict[str, float]) -> None:
        self.rows.append([values[k] for k in self.names])

    def take(self) -> np.ndarray:
        arr = np.array(self.rows, dtype=float).reshape(-1, len(self.names))
        self.rows = []
        return arr


class MemoryWriter:
    """Keeps a run in memory and builds the :class:`xarray.Dataset` at the end."""

    def __init__(self, params: Params, numerics: Numerics, model: str, s: np.ndarray | None):
        self.attrs = run_attrs(params, numerics, model)
        self.model = model
        self.names = ["t"] + series_names(model)
        self.series = _Buffer(self.names)
        self.shape_t: list[float] = []
        self.shapes: list[np.ndarray] = []
        self.s = s
        self.state = None

    def append(self, values: dict[str, float]) -> None:
        self.series.add(values)

    def append_shape(self, t: float, r: np.ndarray) -> None:
        self.shape_t.append(t)
        self.shapes.append(np.array(r, dtype=float))

    def checkpoint(self, state, *, force: bool = False) -> None:
        self.state = state.copy()

    def finish(self, status: str, message: str) -> xr.Dataset:
        self.attrs.update(status=status, message=message)
        data = self.series.take()
        coords = {"t": ("t", data[:, 0], _meta("t"))}
        vars_ = {k: ("t", data[:, i + 1], _meta(k)) for i, k in enumerate(self.names[1:])}
        if self.s is not None:
            coords["t_shape"] = ("t_shape", np.array(self.shape_t), _meta("t_shape"))
            coords["s"] = ("s", self.s, _meta("s"))
            coords["component"] = ("component", np.array(["y", "z"]))
            shp = np.array(self.shapes).reshape(-1, self.s.size, 2)
            vars_["r"] = (("t_shape", "s", "component"), shp, _meta("r"))
        return xr.Dataset(vars_, coords=coords, attrs=self.attrs)


def _meta(name: str) -> dict[str, str]:
    return {"units": "1", "long_name": VARIABLES[name]}


class NetCDFWriter:
    """Streams a run to disk as atomic part files, merged into one netCDF file at the end.

    While the run goes, records are buffered in memory and, at a checkpoint at most every
    ``checkpoint_every`` seconds of wall time, written as a complete netCDF part file
    ``<name>.parts/part-NNNNN.nc`` (to a temporary name, then renamed: a part is either whole or
    absent). Each part ends with the exact state at its last record (group ``checkpoint``). HDF5 files
    that are being modified when a process is killed can be left unreadable; parts never are, so a
    killed run keeps everything up to its last part, and :func:`open_run` reads the parts of a run that
    never finished. At the end the parts are merged (streaming, one part in memory at a time) into
    ``<name>`` (again via a temporary file and a rename) and removed.

    ``mode="a"`` continues a run for :func:`~elastoquincke.simulation.resume`: its merged file (if
    any) becomes part 0 of a new set of parts.
    """

    def __init__(
        self,
        path: str | Path,
        params: Params,
        numerics: Numerics,
        model: str,
        s: np.ndarray | None,
        *,
        mode: str = "w",
        checkpoint_every: float = 5.0,
    ):
        import shutil
        import time

        self._time = time.perf_counter
        self.path = Path(path)
        self.parts = parts_dir(self.path)
        self.model = model
        self.names = ["t"] + series_names(model)
        self.series = _Buffer(self.names)
        self.shape_t: list[float] = []
        self.shapes: list[np.ndarray] = []
        self.s = s
        self.checkpoint_every = float(checkpoint_every)
        self.attrs = run_attrs(params, numerics, model)
        if mode == "w":
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.parts.exists():
                shutil.rmtree(self.parts)
            if self.path.exists():
                self.path.unlink()
            self.parts.mkdir()
            self.n_parts = 0
        elif mode == "a":
            if self.parts.exists():
                self.n_parts = len(_part_files(self.parts))
            elif self.path.exists():
                self.parts.mkdir()
                os.replace(self.path, self.parts / _part_name(0))
                self.n_parts = 1
            else:
                raise ValueError(f"{self.path} has neither a file nor parts to continue")
            old = _read_attrs(_part_files(self.parts)[-1])
            keep = {k: old[k] for k in ("status", "message") if k in old}
            self.attrs.update(keep)
        else:
            raise ValueError(f"mode must be 'w' or 'a', got {mode!r}")
        self.attrs["status"] = "running"
        self._last_part = -np.inf

    def append(self, values: dict[str, float]) -> None:
        self.series.add(values)

    def append_shape(self, t: float, r: np.ndarray) -> None:
        self.shape_t.append(t)
        self.shapes.append(np.array(r, dtype=float))

    def checkpoint(self, state, *, force: bool = False) -> None:
        """Write a part (records so far + the exact state) if ``checkpoint_every`` seconds have passed."""
        now = self._time()
        if force or now - self._last_part >= self.checkpoint_every:
            self._write_part(state)
            self._last_part = now

    def _write_part(self, state) -> None:
        # keep only what is not later than the checkpointed state (a run interrupted between
        # appending a record and updating its state must not write records the state has not reached)
        data = self.series.take()
        data = data[data[:, 0] <= state.t + 1e-12]
        keep = [i for i, t in enumerate(self.shape_t) if t <= state.t + 1e-12]
        shape_t = np.array([self.shape_t[i] for i in keep], dtype=float)
        shapes = np.array([self.shapes[i] for i in keep], dtype=float)
        self.shape_t, self.shapes = [], []
        final = self.parts / _part_name(self.n_parts)
        tmp = final.with_suffix(".tmp")
        with h5netcdf.File(tmp, "w") as f:
            _write_body(f, self.names, data, shape_t, shapes, self.s, self.attrs)
            save_state(f.create_group("checkpoint"), state)
        os.replace(tmp, final)
        self.n_parts += 1

    def finish(self, status: str, message: str, state=None) -> None:
        """Write the last part, then merge all parts into the final file."""
        self.attrs.update(status=status, message=message)
        if state is not None and (self.series.rows or self.shapes or self.n_parts == 0):
            self._write_part(state)
        merge_parts(self.parts, self.path, attrs=self.attrs)

    def abort(self) -> None:  # nothing is held open between parts
        pass


def parts_dir(path: str | Path) -> Path:
    """Directory of the part files of a run file that is being written (or was killed)."""
    path = Path(path)
    return path.with_name(path.name + ".parts")


def _part_name(i: int) -> str:
    return f"part-{i:05d}.nc"


def _part_files(parts: Path) -> list[Path]:
    return sorted(parts.glob("part-*.nc"))


def _read_attrs(path: Path) -> dict[str, Any]:
    with h5netcdf.File(path, "r") as f:
        return dict(f.attrs)


def _write_body(f, names, data, shape_t, shapes, s, attrs) -> None:
    dims: dict[str, int] = {"t": data.shape[0]}
    if s is not None:
        dims.update(t_shape=shape_t.size, s=s.size, component=2)
    f.dimensions = dims
    for i, k in enumerate(names):
        v = f.create_variable(k, ("t",), float, data=data[:, i] if data.size else np.zeros(0))
        v.attrs.update(_meta(k))
    if s is not None:
        v = f.create_variable("t_shape", ("t_shape",), float, data=shape_t)
        v.attrs.update(_meta("t_shape"))
        v = f.create_variable("s", ("s",), float, data=s)
        v.attrs.update(_meta("s"))
        v = f.create_variable("component", ("component",), dtype=h5py.string_dtype())
        v[:] = np.array(["y", "z"], dtype=object)
        v = f.create_variable("r", ("t_shape", "s", "component"), float,
                              data=shapes.reshape(-1, s.size, 2))
        v.attrs.update(_meta("r"))
    for key, val in attrs.items():
        f.attrs[key] = val


def merge_parts(parts: Path, path: Path, *, attrs: dict[str, Any] | None = None) -> Path:
    """Concatenate the part files of a run into ``path`` (atomically) and remove the parts.

    Streams one part at a time, so memory stays bounded by the largest part.
    """
    import shutil

    files = _part_files(parts)
    if not files:
        raise ValueError(f"no part files in {parts}")
    with h5netcdf.File(files[0], "r") as f0:
        names = [k for k in f0.variables if f0.variables[k].dimensions == ("t",)]
        has_shapes = "r" in f0.variables
        s = np.array(f0.variables["s"][:]) if has_shapes else None
        base_attrs = dict(f0.attrs)
    n_t = n_sh = 0
    for fp in files:
        with h5netcdf.File(fp, "r") as f:
            n_t += f.dimensions["t"].size
            n_sh += f.dimensions["t_shape"].size if has_shapes else 0
    tmp = path.with_name(path.name + ".tmp")
    with h5netcdf.File(tmp, "w") as out:
        dims: dict[str, int] = {"t": n_t}
        if has_shapes:
            dims.update(t_shape=n_sh, s=s.size, component=2)
        out.dimensions = dims
        for k in names:
            out.create_variable(k, ("t",), float, chunks=(min(max(n_t, 1), 65536),)).attrs.update(_meta(k))
        if has_shapes:
            out.create_variable("t_shape", ("t_shape",), float).attrs.update(_meta("t_shape"))
            out.create_variable("s", ("s",), float, data=s).attrs.update(_meta("s"))
            v = out.create_variable("component", ("component",), dtype=h5py.string_dtype())
            v[:] = np.array(["y", "z"], dtype=object)
            out.create_variable("r", ("t_shape", "s", "component"), float,
                                chunks=(max(1, min(n_sh, 64)), s.size, 2)).attrs.update(_meta("r"))
        i = j = 0
        for fp in files:
            with h5netcdf.File(fp, "r") as f:
                m = f.dimensions["t"].size
                for k in names:
                    out.variables[k][i : i + m] = f.variables[k][:]
                i += m
                if has_shapes:
                    q = f.dimensions["t_shape"].size
                    out.variables["t_shape"][j : j + q] = f.variables["t_shape"][:]
                    out.variables["r"][j : j + q] = f.variables["r"][:]
                    j += q
                last = fp
        with h5netcdf.File(last, "r") as f:
            save_state(out.create_group("checkpoint"), _state_from_group(f.groups["checkpoint"]))
        for key, val in {**base_attrs, **(attrs or {})}.items():
            out.attrs[key] = val
    os.replace(tmp, path)
    shutil.rmtree(parts)
    return path


_STATE_SCALARS = ("t", "step", "theta", "theta_prev", "P_Q", "P_3", "omega", "theta_check")


def save_state(grp, state) -> None:
    """Write a :class:`~elastoquincke.numerics.stepper.State` into an h5netcdf group."""
    for k in _STATE_SCALARS:
        val = getattr(state, k)
        grp.attrs[k] = int(val) if k == "step" else float(val)
    grp.attrs["x_p"] = np.asarray(state.x_p, dtype=float)
    grp.attrs["U"] = np.asarray(state.U, dtype=float)
    if state.r is not None:
        n = state.r.shape[0]
        if "node" not in grp.dimensions:
            grp.dimensions = {"node": n, "xyz": 2}
            grp.create_variable("r", ("node", "xyz"), float)
            grp.create_variable("tension", ("node",), float)
        grp.variables["r"][:] = state.r
        grp.variables["tension"][:] = state.tension
    history = getattr(state, "history", None)
    if history is not None:  # multistep schemes (scheme="bdf2"): what they need of step k-1
        if "history" not in grp.variables:
            grp.dimensions["n_history"] = history.size
            grp.create_variable("history", ("n_history",), float)
        grp.variables["history"][:] = history


def _state_from_group(grp):
    from .numerics.stepper import State

    a = {k: grp.attrs[k] for k in _STATE_SCALARS}
    st = State(
        t=float(a["t"]),
        step=int(a["step"]),
        theta=float(a["theta"]),
        theta_prev=float(a["theta_prev"]),
        P_Q=float(a["P_Q"]),
        P_3=float(a["P_3"]),
        omega=float(a["omega"]),
        theta_check=float(a["theta_check"]),
        x_p=np.array(grp.attrs["x_p"], dtype=float),
        U=np.array(grp.attrs["U"], dtype=float),
    )
    if "r" in grp.variables:
        st.r = np.array(grp.variables["r"][:], dtype=float)
        st.tension = np.array(grp.variables["tension"][:], dtype=float)
    if "history" in grp.variables:
        st.history = np.array(grp.variables["history"][:], dtype=float)
    return st


def load_state(path: str | Path):
    """(state, attrs) of the last checkpoint of a run: its part files if it never finished, else its file."""
    path = Path(path)
    parts = parts_dir(path)
    src = _part_files(parts)[-1] if parts.exists() and _part_files(parts) else path
    if not src.exists():
        raise ValueError(f"{path} does not exist")
    with h5netcdf.File(src, "r") as f:
        if "checkpoint" not in f.groups:
            raise ValueError(f"{path} has no checkpoint: it cannot be resumed")
        st = _state_from_group(f.groups["checkpoint"])
        attrs = dict(f.attrs)
    return st, attrs


#: run files smaller than this are loaded into memory (and the file closed); larger ones open lazily
LOAD_LIMIT_BYTES = 256 * 2**20


def open_run(path: str | Path, *, lazy: bool | None = None) -> xr.Dataset:
    """Open a run file as an :class:`xarray.Dataset`.

    Small files are loaded and closed at once, so that the file can be resumed or rewritten in the same
    process; files over :data:`LOAD_LIMIT_BYTES` (or ``lazy=True``) are opened lazily.
    """
    path = Path(path)
    parts = parts_dir(path)
    if parts.exists() and _part_files(parts):
        # a run that is still going or was killed: read its complete parts
        pieces = [xr.load_dataset(fp, engine="h5netcdf") for fp in _part_files(parts)]
        dims = ["t"] + (["t_shape"] if "r" in pieces[0] else [])
        ds = xr.concat(pieces, dim="t", data_vars="minimal", coords="minimal", compat="override",
                       join="outer") if len(dims) == 1 else _concat_two(pieces)
        ds.attrs = dict(pieces[-1].attrs)
        return ds
    if lazy is None:
        lazy = path.stat().st_size > LOAD_LIMIT_BYTES
    if lazy:
        return xr.open_dataset(path, engine="h5netcdf")
    return xr.load_dataset(path, engine="h5netcdf")


def _concat_two(pieces: list[xr.Dataset]) -> xr.Dataset:
    series = xr.concat([p.drop_dims("t_shape") for p in pieces], dim="t")
    shapes = xr.concat([p[["r"]] for p in pieces], dim="t_shape")
    return xr.merge([series, shapes], compat="override", combine_attrs="override")


def finite_or_nan(x: float) -> float:
    return x if math.isfinite(x) else float("nan")
