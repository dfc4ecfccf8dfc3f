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

    def checkpoint(self, state) -> None:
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
    """Streams a run to a netCDF4 file; see the module docstring for the layout.

    ``mode="w"`` starts a new file; ``mode="a"`` reopens a file for :func:`resume`, truncating the
    series and shapes written after its last checkpoint.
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
    ):
        self.path = Path(path)
        self.model = model
        self.names = ["t"] + series_names(model)
        self.series = _Buffer(self.names)
        self.shape_t: list[float] = []
        self.shapes: list[np.ndarray] = []
        self.has_shapes = s is not None
        if mode == "w":
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path
            self.f = h5netcdf.File(tmp, "w")
            dims: dict[str, int | None] = {"t": None}
            if self.has_shapes:
                dims.update(t_shape=None, s=s.size, component=2)
            self.f.dimensions = dims
            for k in self.names:
                v = self.f.create_variable(k, ("t",), float, chunks=(4096,))
                v.attrs.update(_meta(k))
            if self.has_shapes:
                v = self.f.create_variable("t_shape", ("t_shape",), float, chunks=(256,))
                v.attrs.update(_meta("t_shape"))
                v = self.f.create_variable("s", ("s",), float)
                v[:] = s
                v.attrs.update(_meta("s"))
                v = self.f.create_variable("component", ("component",), dtype=h5py.string_dtype())
                v[:] = np.array(["y", "z"], dtype=object)
                v = self.f.create_variable(
                    "r", ("t_shape", "s", "component"), float, chunks=(16, s.size, 2)
                )
                v.attrs.update(_meta("r"))
            for key, val in run_attrs(params, numerics, model).items():
                self.f.attrs[key] = val
            self.f.flush()
        elif mode == "a":
            self.f = h5netcdf.File(self.path, "a")
            ck = self.f.groups["checkpoint"].attrs
            self.f.resize_dimension("t", int(ck["n_series"]))
            if self.has_shapes:
                self.f.resize_dimension("t_shape", int(ck["n_shapes"]))
            self.f.attrs["status"] = "running"
            self.f.attrs["message"] = ""
            self.f.attrs["t_end"] = numerics.t_end
            self.f.flush()
        else:
            raise ValueError(f"mode must be 'w' or 'a', got {mode!r}")

    def append(self, values: dict[str, float]) -> None:
        self.series.add(values)

    def append_shape(self, t: float, r: np.ndarray) -> None:
        self.shape_t.append(t)
        self.shapes.append(np.array(r, dtype=float))

    def _flush_records(self) -> None:
        data = self.series.take()
        if data.shape[0]:
            n0 = self.f.dimensions["t"].size
            self.f.resize_dimension("t", n0 + data.shape[0])
            for i, k in enumerate(self.names):
                self.f.variables[k][n0:] = data[:, i]
        if self.shapes:
            m0 = self.f.dimensions["t_shape"].size
            m = len(self.shapes)
            self.f.resize_dimension("t_shape", m0 + m)
            self.f.variables["t_shape"][m0:] = np.array(self.shape_t)
            self.f.variables["r"][m0:] = np.array(self.shapes)
            self.shape_t, self.shapes = [], []

    def checkpoint(self, state) -> None:
        """Flush the buffered records, then store the full state (exact float64) next to them."""
        self._flush_records()
        grp = self.f.groups.get("checkpoint") or self.f.create_group("checkpoint")
        save_state(grp, state)
        grp.attrs["n_series"] = self.f.dimensions["t"].size
        grp.attrs["n_shapes"] = self.f.dimensions["t_shape"].size if self.has_shapes else 0
        self.f.flush()

    def finish(self, status: str, message: str) -> None:
        self._flush_records()
        self.f.attrs["status"] = status
        self.f.attrs["message"] = message
        self.f.flush()
        self.f.close()

    def abort(self) -> None:
        try:
            self.f.close()
        except Exception:  # pragma: no cover - closing a broken file
            pass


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


def load_state(path: str | Path):
    """The checkpointed state of a run file."""
    from .numerics.stepper import State

    with h5netcdf.File(path, "r") as f:
        if "checkpoint" not in f.groups:
            raise ValueError(f"{path} has no checkpoint: it cannot be resumed")
        grp = f.groups["checkpoint"]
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
    if lazy is None:
        lazy = path.stat().st_size > LOAD_LIMIT_BYTES
    if lazy:
        return xr.open_dataset(path, engine="h5netcdf")
    return xr.load_dataset(path, engine="h5netcdf")


def finite_or_nan(x: float) -> float:
    return x if math.isfinite(x) else float("nan")
