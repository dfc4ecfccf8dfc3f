"""Result files: self-describing netCDF4 (HDF5) written with h5netcdf, streamed as a run goes.

Layout of a run file (see docs/conventions.md):

* dimension ``t`` (unlimited): time series of the particle, the dipole, the torques, the base tension and
  the inextensibility error;
* dimensions ``t_shape`` (unlimited), ``s``, ``component``: the filament shape ``r``; with several
  filaments (model ``"multi3d"``, ``Params.clamps``) also ``filament``: ``r(t_shape, filament, s,
  component)``, the base tension of each filament as the series ``tension_base_1`` … ``tension_base_K``,
  and the attribute ``clamps`` (the K (clamp_angle, clamp_tangent_angle) pairs, flattened);
* group ``checkpoint``: the full state at the last checkpoint (exact float64), from which
  :func:`elastoquincke.simulate.resume` continues bit for bit;
* global attributes: every parameter, the derived groups, the model, the package version, the status
  and its message.

Records are buffered in memory and flushed to disk at every checkpoint, so memory stays bounded whatever
``t_end`` is, and a run that is killed keeps everything up to its last checkpoint; :func:`open_run`
reads it (attributes ``partial``, ``t_reached``, status ``interrupted``). A run whose records stay under
:data:`KEEP_LIMIT_BYTES` also keeps a copy in memory and writes its final file from it (the same file
as merging its parts gives, without reading them back). The file guarantees (one writer
per run, nothing replaced unless asked, what resume does) are in docs/simulator.md, "Files".
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._files import atomic_path, is_locked
from ._version import __version__
from .params import Numerics, Params

if TYPE_CHECKING:
    import xarray as xr

# h5py, h5netcdf and xarray are imported where they are used: a run imports h5py only (its parts and
# its merged file), and xarray (with pandas) only when a Dataset is built or a file is read

__all__ = [
    "VARIABLES", "series_names", "MemoryWriter", "NetCDFWriter", "run_attrs", "read_run_attrs",
    "open_run", "load_state", "parts_dir", "has_run_data", "NotARunError",
]


class NotARunError(ValueError):
    """A file that is not an elastoquincke run file (e.g. a sweep's ``summary.nc``)."""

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
    # the three-dimensional model (Params(motion="3d"), models "full3d" and "particle3d"): the lab
    # components that the planar model does not have, the body dipole component P_N, the orientation
    # and the derived Euler angles (docs/three_d.md)
    "omega_y": "particle rotation rate vector Omega, y component",
    "omega_z": "particle rotation rate vector Omega, z component (about the field axis)",
    "omega_magnitude": "magnitude |Omega| of the particle rotation rate",
    "x_p": "particle centre, x component",
    "U_x": "particle velocity, x component",
    "P_N": "retarding dipole, e_1 = N component (particle frame; 0 in planar motion)",
    "P_x": "retarding dipole, lab x component",
    "P_y": "retarding dipole, lab y component",
    "P_z": "retarding dipole, lab z component",
    "e_p_x": "particle orientation e_p, x component",
    "e_p_y": "particle orientation e_p, y component",
    "e_p_z": "particle orientation e_p, z component",
    "phi": "Euler angle phi (precession about e_z; derived, singular at theta = 0)",
    "psi": "Euler angle psi (spin about e_p; derived, singular at theta = 0)",
    "torque_elastic_y": "elastic torque of the filament on the particle (y component)",
    "torque_elastic_z": "elastic torque of the filament on the particle (z component)",
    "torque_electric_y": "electric torque P x E on the particle (y component)",
    "torque_electric_z": "electric torque P x E on the particle (z component)",
    "torque_hydro_y": "hydrodynamic torque on the particle (y component)",
    "torque_hydro_z": "hydrodynamic torque on the particle (z component)",
    "clamp_error": "clamp error |r_s(0) + e_p| of the filament base",
    "filament": "filament number k (the k-th pair of the attribute clamps)",
}

#: Model variants of the three-dimensional model: shapes with components x, y, z, 3-vector series.
MODELS_3D = ("full3d", "particle3d", "multi3d")

#: Long names of the several-filament model (``"multi3d"``) that differ from the one-filament ones.
_LONG_NAMES_MULTI: dict[str, str] = {
    "torque_elastic": "elastic torque of the filaments on the particle, summed (x component)",
    "torque_elastic_y": "elastic torque of the filaments on the particle, summed (y component)",
    "torque_elastic_z": "elastic torque of the filaments on the particle, summed (z component)",
    "inextensibility_error": "max over s and the filaments of | |r_s| - 1 |",
    "clamp_error": "max over the filaments of the clamp error |r_s(0) - t_k| of the filament base",
    "r": "filament centrelines r(s), one per filament",
}

#: Long names that differ in the files of the 3D model (the same variable, read in 3D).
_LONG_NAMES_3D: dict[str, str] = {
    "omega": "particle rotation rate vector Omega, x component (= d theta/dt in the yz-plane)",
    "theta": "Euler angle theta of the particle orientation e_p from e_z (derived)",
    "P_Q": "retarding dipole, e_2 = Q component (particle frame)",
    "P_3": "retarding dipole, e_3 = e_p component (particle frame)",
    "torque_hydro": "hydrodynamic torque on the particle (x component)",
}

_SERIES_3D = [
    "omega", "omega_y", "omega_z", "omega_magnitude", "theta", "phi", "psi",
    "e_p_x", "e_p_y", "e_p_z", "x_p", "y_p", "z_p", "U_x", "U_y", "U_z",
    "P_N", "P_Q", "P_3", "P_x", "P_y", "P_z",
    "torque_elastic", "torque_elastic_y", "torque_elastic_z",
    "torque_electric", "torque_electric_y", "torque_electric_z",
    "torque_hydro", "torque_hydro_y", "torque_hydro_z",
]


def _components(model: str | None) -> list[str]:
    """Components of the saved filament shapes: y, z (planar) or x, y, z (3D)."""
    return ["x", "y", "z"] if model in MODELS_3D else ["y", "z"]

_COMMON = [
    "omega", "theta", "y_p", "z_p", "U_y", "U_z", "P_Q", "P_3",
    "torque_elastic", "torque_electric", "torque_hydro",
]


def series_names(model: str, n_filaments: int = 1) -> list[str]:
    """Time-series variables written for a model (besides ``t``); ``n_filaments``: the number of
    filaments of the model ``"multi3d"`` (one base tension each)."""
    if model == "multi3d":
        return (_SERIES_3D + [f"tension_base_{k + 1}" for k in range(n_filaments)]
                + ["inextensibility_error", "clamp_error"])
    if model == "full":
        return _COMMON + ["tension_base", "inextensibility_error"]
    if model == "full3d":
        return _SERIES_3D + ["tension_base", "inextensibility_error", "clamp_error"]
    if model == "particle3d":
        return list(_SERIES_3D)
    return list(_COMMON)


def run_attrs(params: Params, numerics: Numerics, model: str) -> dict[str, Any]:
    """Global attributes: every parameter, the derived groups, the model and the package version.

    ``save_spacing`` and ``shape_spacing`` are the time between saved samples and shapes the data
    really have: ``save_every`` and ``shape_every`` as requested, rounded to whole numbers of steps."""
    attrs: dict[str, Any] = {}
    for key, val in {**params.to_dict(), **numerics.to_dict()}.items():
        if key == "clamps":  # only when given (to_dict leaves out None): K pairs as 2K floats
            val = np.asarray(val, dtype=float).reshape(-1)
        attrs[key] = int(val) if isinstance(val, bool) else val
    attrs.update(params.derived())
    # the spacing the data have (save_every and shape_every are rounded to whole numbers of steps)
    attrs.update(save_spacing=numerics.save_stride * numerics.dt,
                 shape_spacing=numerics.shape_stride * numerics.dt)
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
                if f.name == "clamps":  # stored flat, 2K floats
                    v = tuple(map(tuple, np.asarray(v, dtype=float).reshape(-1, 2).tolist()))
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


def n_filaments_of(attrs: dict[str, Any]) -> int:
    """Number of filaments of a run from its attributes: K of ``clamps`` for the model ``"multi3d"``,
    else 1 (the shapes then have no ``filament`` dimension)."""
    if str(attrs.get("model", "full")) != "multi3d" or attrs.get("clamps") is None:
        return 1
    return int(np.asarray(attrs["clamps"]).size // 2)


def _shape_dims(attrs: dict[str, Any], s: np.ndarray) -> tuple[int, ...]:
    """The shape of one saved filament shape: (N, components), or (K, N, 3) with several filaments."""
    k = n_filaments_of(attrs)
    comps = len(_components(attrs.get("model")))
    return (s.size, comps) if k == 1 else (k, s.size, comps)


class _Writer:
    """What both writers share: the buffered records and shapes of a run."""

    def __init__(self, params: Params, numerics: Numerics, model: str, s: np.ndarray | None):
        self.attrs = run_attrs(params, numerics, model)
        self.model = model
        self.names = ["t"] + series_names(model, n_filaments_of(self.attrs))
        self.series = _Buffer(self.names)
        self.shape_t: list[float] = []
        self.shapes: list[np.ndarray] = []
        self.s = s

    def append(self, values: dict[str, float]) -> None:
        self.series.add(values)

    def append_shape(self, t: float, r: np.ndarray) -> None:
        self.shape_t.append(t)
        self.shapes.append(np.array(r, dtype=float))


class MemoryWriter(_Writer):
    """Keeps a run in memory and builds the :class:`xarray.Dataset` at the end."""

    state = None

    def checkpoint(self, state, *, force: bool = False) -> None:
        self.state = state.copy()

    def finish(self, status: str, message: str) -> xr.Dataset:
        self.attrs.update(status=status, message=message)
        piece = {"names": self.names, "series": self.series.take(), "attrs": self.attrs}
        if self.s is not None:
            piece.update(s=self.s, shape_t=np.array(self.shape_t, dtype=float),
                         shapes=np.array(self.shapes, dtype=float).reshape(
                             -1, *_shape_dims(self.attrs, self.s)))
        return _dataset_from_parts([piece])


def _meta(name: str, model: str | None = None) -> dict[str, str]:
    if name.startswith("tension_base_"):  # the model "multi3d": one per filament
        return {"units": "1", "long_name": f"line tension at the base of filament {name[13:]}, T(s=0)"}
    long_name = _LONG_NAMES_3D.get(name, VARIABLES[name]) if model in MODELS_3D else VARIABLES[name]
    if model == "multi3d":
        long_name = _LONG_NAMES_MULTI.get(name, long_name)
    return {"units": "1", "long_name": long_name}


class NetCDFWriter(_Writer):
    """Streams a run to disk as atomic part files, merged into one netCDF file at the end.

    While the run goes, records are buffered in memory and, at a checkpoint at most every
    ``checkpoint_every`` seconds of wall time, written as a part file ``<name>.parts/part-NNNNN.h5``
    (plain HDF5: the records, the shapes and the exact state at the last record, group
    ``checkpoint``), written to a temporary name and then renamed: a part is either whole or absent.
    HDF5 files that are being modified when a process is killed can be left unreadable; parts never
    are, so a killed run keeps everything up to its last part, and :func:`open_run` reads the parts of
    a run that never finished. At the end the parts are merged (streaming, one part in memory at a time)
    into the netCDF file ``<name>`` (again via a temporary file and a rename) and removed — or, while
    the run is smaller than :data:`KEEP_LIMIT_BYTES`, the same file is written from the copy of the
    parts' content kept in memory (and the last records, which then need no part of their own).

    ``mode="a"`` continues a run for :func:`~elastoquincke.simulation.resume`: the content of its
    merged file (if any) becomes part 0 of a new set of parts.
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

        super().__init__(params, numerics, model, s)
        self._time = time.perf_counter
        self.path = Path(path)
        self.parts = parts_dir(self.path)
        self.checkpoint_every = float(checkpoint_every)
        if mode == "w":
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.parts.exists():
                shutil.rmtree(self.parts)
            if self.path.exists():
                self.path.unlink()
            self.parts.mkdir()
            self.n_parts = 0
        elif mode == "a":
            if self.parts.exists() and _part_files(self.parts):
                self.n_parts = len(_part_files(self.parts))
            elif self.path.exists():
                self.parts.mkdir(exist_ok=True)
                _netcdf_to_part(self.path, self.parts / _part_name(0))
                self.n_parts = 1
            else:
                raise ValueError(f"{self.path} has neither a file nor parts to continue")
        else:
            raise ValueError(f"mode must be 'w' or 'a', got {mode!r}")
        self.attrs["status"] = "running"
        self._last_part = -np.inf
        # what the parts of this run hold, also kept in memory while it is small (and every part was
        # written here: not a continued run), so that finish() writes the file without reading them back
        self._kept: list[dict[str, Any]] | None = [] if mode == "w" else None
        self._kept_bytes = 0
        self._kept_state = None

    def checkpoint(self, state, *, force: bool = False) -> None:
        """Write a part (records so far + the exact state) if ``checkpoint_every`` seconds have passed."""
        now = self._time()
        if force or now - self._last_part >= self.checkpoint_every:
            self._write_part(state)
            self._last_part = now

    def _take_piece(self, state) -> dict[str, Any]:
        """The records and shapes buffered since the last part, up to ``state`` (as a part holds them)."""
        # keep only what is not later than the checkpointed state (a run interrupted between
        # appending a record and updating its state must not write records the state has not reached)
        data = self.series.take()
        data = data[data[:, 0] <= state.t + 1e-12]
        keep = [i for i, t in enumerate(self.shape_t) if t <= state.t + 1e-12]
        shape_t = np.array([self.shape_t[i] for i in keep], dtype=float)
        shapes = np.array([self.shapes[i] for i in keep], dtype=float)
        self.shape_t, self.shapes = [], []
        piece: dict[str, Any] = {"names": list(self.names), "series": data.reshape(-1, len(self.names))}
        if self.s is not None:
            piece.update(s=self.s, shape_t=shape_t.reshape(-1),
                         shapes=shapes.reshape(-1, *_shape_dims(self.attrs, self.s)))
        return piece

    def _write_part(self, state) -> None:
        piece = self._take_piece(state)
        self._save_piece(piece, state)
        self._keep(piece, state)

    def _save_piece(self, piece: dict[str, Any], state) -> None:
        _write_raw_part(self.parts / _part_name(self.n_parts), self.names, piece["series"],
                        piece.get("shape_t"), piece.get("shapes"), self.s, self.attrs, state)
        self.n_parts += 1

    def _keep(self, piece: dict[str, Any], state) -> bool:
        """Keep a piece in memory (with the attributes and state its part holds) while the run's pieces
        stay under :data:`KEEP_LIMIT_BYTES`; False (and nothing kept any more) beyond."""
        if self._kept is None:
            return False
        self._kept_bytes += sum(piece[k].nbytes for k in ("series", "shape_t", "shapes") if k in piece)
        if self._kept_bytes > KEEP_LIMIT_BYTES:
            self._kept = self._kept_state = None
            return False
        # a part's attributes as they read back from it: HDF5 lists them by name
        piece["attrs"] = {k: self.attrs[k] for k in sorted(self.attrs)}
        self._kept.append(piece)
        self._kept_state = state.copy()
        return True

    def finish(self, status: str, message: str, state=None) -> list[dict[str, Any]] | None:
        """Write the final file: from memory when the whole run is kept there, else by merging its parts.

        Returns the content of the parts (without reading the final file back) when the run is small,
        else None; ``_dataset_from_parts(pieces)`` with :attr:`attrs` makes the Dataset of it (importing
        xarray only then). The file is the same either way (variables, attributes, values, layout):
        what :func:`merge_parts` would make of the parts that the run would have written.
        """
        import shutil

        self.attrs.update(status=status, message=message)
        unsaved = None  # the last piece, when it is in memory only
        if state is not None and (self.series.rows or self.shapes or self.n_parts == 0):
            piece = self._take_piece(state)
            if self._keep(piece, state):
                unsaved = piece
            else:  # too large for memory (or a continued run): a last part, merged below
                self._save_piece(piece, state)
        if self._kept:  # every piece of the run is in memory: one file, no parts read back
            pieces = self._kept
            try:
                _write_run_file(self.path, pieces[-1]["names"], pieces, self.s,
                                {**pieces[-1]["attrs"], **self.attrs}, self._kept_state)
            except BaseException:  # e.g. a full disk or a second Ctrl-C: keep the end as a part if possible
                if unsaved is not None:
                    with contextlib.suppress(Exception):
                        self._save_piece(unsaved, state)
                raise
            shutil.rmtree(self.parts)
            return pieces
        files = _part_files(self.parts)
        pieces = None
        if sum(fp.stat().st_size for fp in files) < LOAD_LIMIT_BYTES:
            pieces = [_read_raw_part(fp) for fp in files]
        merge_parts(self.parts, self.path, attrs=self.attrs)
        return pieces


#: A run whose records and shapes stay under this size is also kept in memory while it goes: its final
#: file is then written from memory at the end instead of reading its parts back (the same file).
KEEP_LIMIT_BYTES = 32 * 2**20


def parts_dir(path: str | Path) -> Path:
    """Directory of the part files of a run file that is being written (or was killed)."""
    path = Path(path)
    return path.with_name(path.name + ".parts")


def has_run_data(path: str | Path) -> bool:
    """Whether a run file exists, or the part files of a run in progress (or killed) do."""
    path = Path(path)
    parts = parts_dir(path)
    return path.exists() or (parts.is_dir() and bool(_part_files(parts)))


def _part_name(i: int) -> str:
    return f"part-{i:05d}.h5"


def _part_files(parts: Path) -> list[Path]:
    return sorted(parts.glob("part-*.h5"))


def _attrs_dict(obj) -> dict[str, Any]:
    """HDF5 attributes as plain Python values (netCDF stores scalars as 1-element arrays)."""
    out = {}
    for k, v in obj.attrs.items():
        if k.startswith("_"):  # netCDF's own attributes (_NCProperties, …): never copied, never rewritten
            continue
        if isinstance(v, bytes):
            v = v.decode()
        elif isinstance(v, np.ndarray) and v.size == 1 and k not in ("x_p", "U"):
            v = v.reshape(-1)[0]
            v = v.decode() if isinstance(v, bytes) else v.item() if isinstance(v, np.generic) else v
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def _write_raw_part(final: Path, names, data, shape_t, shapes, s, attrs, state) -> None:
    """One part: plain HDF5 (fast to write), under a temporary name, then renamed.

    Whatever fails while writing (a full disk, Ctrl-C), the temporary file is removed: a part is whole
    or absent.
    """
    import json

    import h5py

    with atomic_path(final) as tmp, h5py.File(tmp, "w") as f:
        d = f.create_dataset("series", data=data.reshape(-1, len(names)))
        d.attrs["names"] = json.dumps(list(names))
        if s is not None:
            f.create_dataset("s", data=s)
            f.create_dataset("shape_t", data=shape_t.reshape(-1))
            f.create_dataset("shapes", data=shapes.reshape(-1, *_shape_dims(attrs, s)))
        for key, val in attrs.items():
            f.attrs[key] = val
        _save_state_h5py(f.create_group("checkpoint"), state)


def _read_raw_part(path: Path) -> dict[str, Any]:
    import json

    import h5py

    with h5py.File(path, "r") as f:
        out = {
            "names": json.loads(f["series"].attrs["names"]),
            "series": np.array(f["series"]),
            "attrs": _attrs_dict(f),
        }
        if "shapes" in f:
            out.update(s=np.array(f["s"]), shape_t=np.array(f["shape_t"]), shapes=np.array(f["shapes"]))
    return out


def _netcdf_to_part(path: Path, part: Path) -> None:
    """The content of a merged run file as part 0 of a continued run."""
    import h5py

    with h5py.File(path, "r") as f:
        attrs = _attrs_dict(f)
        model = str(attrs.get("model", "full"))
        names = ["t"] + series_names(model, n_filaments_of(attrs))
        data = np.stack([np.array(f[k]) for k in names], axis=1) if f["t"].size else np.zeros((0, len(names)))
        has_shapes = "r" in f
        s = np.array(f["s"]) if has_shapes else None
        shape_t = np.array(f["t_shape"]) if has_shapes else None
        shapes = np.array(f["r"]) if has_shapes else None
        state = _state_from_h5(f["checkpoint"])
    _write_raw_part(part, names, data, shape_t, shapes, s, attrs, state)


def _netcdf_variables(out, names, n_t, s, n_sh, model: str | None = None, n_filaments: int = 1,
                      data: dict[str, np.ndarray] | None = None) -> None:
    """Create the dimensions and variables of a run file; ``data``: the values of some variables (all of
    them at once; the others are written afterwards)."""
    import h5py

    data = data or {}
    comps = _components(model)
    dims: dict[str, int] = {"t": n_t}
    if s is not None:
        dims.update(t_shape=n_sh, s=s.size, component=len(comps))
        if n_filaments > 1:
            dims["filament"] = n_filaments
    out.dimensions = dims
    for k in names:
        out.create_variable(k, ("t",), float, data=data.get(k),
                            chunks=(min(max(n_t, 1), 65536),)).attrs.update(_meta(k, model))
    if s is not None:
        out.create_variable("t_shape", ("t_shape",), float, data=data.get("t_shape")).attrs.update(
            _meta("t_shape"))
        out.create_variable("s", ("s",), float, data=s).attrs.update(_meta("s"))
        v = out.create_variable("component", ("component",), dtype=h5py.string_dtype())
        v[:] = np.array(comps, dtype=object)
        if n_filaments > 1:  # the model "multi3d": r(t_shape, filament, s, component)
            out.create_variable("filament", ("filament",), np.int64,
                                data=np.arange(1, n_filaments + 1)).attrs.update(_meta("filament"))
            out.create_variable("r", ("t_shape", "filament", "s", "component"), float, data=data.get("r"),
                                chunks=(max(1, min(n_sh, 64)), n_filaments, s.size, len(comps))
                                ).attrs.update(_meta("r", model))
            return
        out.create_variable("r", ("t_shape", "s", "component"), float, data=data.get("r"),
                            chunks=(max(1, min(n_sh, 64)), s.size, len(comps))).attrs.update(_meta("r"))


def merge_parts(parts: Path, path: Path, *, attrs: dict[str, Any] | None = None) -> Path:
    """Concatenate the part files of a run into the netCDF file ``path`` (atomically), remove the parts.

    Streams one part at a time, so memory stays bounded by the largest part.
    """
    import shutil

    import h5py

    files = _part_files(parts)
    if not files:
        raise ValueError(f"no part files in {parts}")
    n_t = n_sh = 0
    for fp in files:
        with h5py.File(fp, "r") as f:
            n_t += f["series"].shape[0]
            n_sh += f["shape_t"].shape[0] if "shapes" in f else 0
            names = __import__("json").loads(f["series"].attrs["names"])
            s = np.array(f["s"]) if "s" in f else None
            base_attrs = _attrs_dict(f)
    with h5py.File(files[-1], "r") as f:
        state = _state_from_h5(f["checkpoint"])
    _write_run_file(path, names, (_read_raw_part(fp) for fp in files), s, {**base_attrs, **(attrs or {})},
                    state, n_t=n_t, n_sh=n_sh)
    shutil.rmtree(parts)
    return path


def _write_run_file(path: Path, names, pieces, s, attrs: dict[str, Any], state, *, n_t: int | None = None,
                    n_sh: int | None = None) -> None:
    """Write a run file (atomically): the one writer of a run's netCDF file.

    ``pieces``: the run's records and shapes in order, as its parts hold them (:func:`_read_raw_part`):
    a list (all in memory: each variable is created with its values), or an iterator with the numbers
    of records ``n_t`` and shapes ``n_sh`` (streamed, one piece in memory at a time); ``attrs``: the
    global attributes, in the order given; ``state``: the checkpoint.
    """
    import h5netcdf

    model, n_fil = str(attrs.get("model", "full")), n_filaments_of(attrs)
    with atomic_path(path) as tmp, h5netcdf.File(tmp, "w") as out:
        if n_t is None:  # everything at hand
            series = np.concatenate([p["series"] for p in pieces], axis=0)
            data = {k: series[:, col] for col, k in enumerate(names)}
            if s is not None:
                data.update(t_shape=np.concatenate([p["shape_t"] for p in pieces]),
                            r=np.concatenate([p["shapes"] for p in pieces], axis=0))
            _netcdf_variables(out, names, series.shape[0], s, data["t_shape"].size if s is not None else 0,
                              model, n_fil, data)
        else:
            _netcdf_variables(out, names, n_t, s, n_sh, model, n_fil)
            i = j = 0
            for part in pieces:
                m = part["series"].shape[0]
                for col, k in enumerate(names):
                    out.variables[k][i : i + m] = part["series"][:, col]
                i += m
                if s is not None:
                    q = part["shape_t"].size
                    out.variables["t_shape"][j : j + q] = part["shape_t"]
                    out.variables["r"][j : j + q] = part["shapes"]
                    j += q
        save_state(out.create_group("checkpoint"), state)
        for key, val in attrs.items():
            out.attrs[key] = val


_STATE_SCALARS = ("t", "step", "theta", "theta_prev", "P_Q", "P_3", "omega", "theta_check")


#: The vectors of a 3D state (:class:`~elastoquincke.numerics.three_d.State3D`), stored as attributes
#: (q, q_prev, q_check: quaternions; P: body components; omega, x_p, U: lab 3-vectors).
_STATE_VECTORS_3D = ("q", "q_prev", "q_check", "P", "omega", "x_p", "U")


def _is_3d(state) -> bool:
    return hasattr(state, "q")


def _state_attrs(grp, state) -> None:
    if _is_3d(state):  # the 3D model: t, step and the exact vectors (a checkpoint resumes bit for bit)
        grp.attrs["t"] = float(state.t)
        grp.attrs["step"] = int(state.step)
        for k in _STATE_VECTORS_3D:
            grp.attrs[k] = np.asarray(getattr(state, k), dtype=float)
        return
    for k in _STATE_SCALARS:
        val = getattr(state, k)
        grp.attrs[k] = int(val) if k == "step" else float(val)
    grp.attrs["x_p"] = np.asarray(state.x_p, dtype=float)
    grp.attrs["U"] = np.asarray(state.U, dtype=float)


def save_state(grp, state) -> None:
    """Write a :class:`~elastoquincke.numerics.stepper.State` into an h5netcdf group."""
    _state_attrs(grp, state)
    if state.r is not None:
        n = state.r.shape[0]
        if "node" not in grp.dimensions:
            grp.dimensions = {"node": n, "xyz": state.r.shape[1]}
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


def _save_state_h5py(grp, state) -> None:
    _state_attrs(grp, state)
    if state.r is not None:
        grp.create_dataset("r", data=state.r)
        grp.create_dataset("tension", data=state.tension)
    history = getattr(state, "history", None)
    if history is not None:
        grp.create_dataset("history", data=history)


def _state_from_h5(grp):
    """A State from a checkpoint group (h5py; the netCDF groups of merged files read the same)."""
    from .numerics.stepper import State

    if "q" in grp.attrs:  # a 3D state
        from .numerics.three_d import State3D

        st3 = State3D(t=float(np.asarray(grp.attrs["t"]).reshape(-1)[0]),
                      step=int(np.asarray(grp.attrs["step"]).reshape(-1)[0]),
                      **{k: np.array(grp.attrs[k], dtype=float).reshape(-1) for k in _STATE_VECTORS_3D})
        if "r" in grp:
            st3.r = np.array(grp["r"], dtype=float)
            st3.tension = np.array(grp["tension"], dtype=float)
        if "history" in grp:  # scheme="bdf2" in 3D (numerics/three_d_bdf2.py)
            st3.history = np.array(grp["history"], dtype=float)
        return st3
    # netCDF attributes read back through h5py are 1-element arrays
    a = {k: np.asarray(grp.attrs[k]).reshape(-1)[0] for k in _STATE_SCALARS}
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
    if "r" in grp:
        st.r = np.array(grp["r"], dtype=float)
        st.tension = np.array(grp["tension"], dtype=float)
    if "history" in grp:
        st.history = np.array(grp["history"], dtype=float)
    return st


def load_state(path: str | Path):
    """(state, attrs) of the last checkpoint of a run: its part files if it never finished, else its file."""
    import h5py

    path = Path(path)
    parts = parts_dir(path)
    src = _part_files(parts)[-1] if parts.exists() and _part_files(parts) else path
    if not src.exists():
        raise ValueError(f"{path} does not exist")
    with h5py.File(src, "r") as f:
        if "checkpoint" not in f:
            raise ValueError(f"{path} has no checkpoint: it cannot be resumed")
        st = _state_from_h5(f["checkpoint"])
        attrs = _attrs_dict(f)
    return st, attrs


#: run files smaller than this are loaded into memory (and the file closed); larger ones open lazily
LOAD_LIMIT_BYTES = 256 * 2**20


def open_run(path: str | Path, *, lazy: bool | None = None) -> xr.Dataset:
    """Open a run file as an :class:`xarray.Dataset`.

    Small files are loaded and closed at once, so that the file can be resumed or rewritten in the same
    process; files over :data:`LOAD_LIMIT_BYTES` (or ``lazy=True``) are opened lazily.

    A run that is still going, or was killed, has no merged file yet: it is read from its part files
    ``<path>.parts/`` (everything up to its last checkpoint). Its attributes then say so: ``partial = 1``,
    ``t_reached`` (the last time kept), ``status = "running"`` while a live process still writes it,
    else ``"interrupted"`` (it was killed), and a ``message`` saying how far it got and how to continue.

    Raises :class:`FileNotFoundError` when neither the file nor parts exist, and :class:`NotARunError`
    for a netCDF file that is not a run (no ``t`` and ``omega``).
    """
    import xarray as xr

    path = Path(path)
    parts = parts_dir(path)
    if parts.is_dir() and _part_files(parts):
        ds = _dataset_from_parts([_read_raw_part(fp) for fp in _part_files(parts)])
        _mark_partial(ds, path)
        return ds
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist (nor parts of a killed run, {parts.name}/)")
    if path.is_dir():
        raise NotARunError(f"{path} is a directory, not a run file")
    if lazy is None:
        lazy = path.stat().st_size > LOAD_LIMIT_BYTES
    try:
        ds = xr.open_dataset(path, engine="h5netcdf") if lazy else xr.load_dataset(path, engine="h5netcdf")
    except (OSError, ValueError) as exc:
        raise NotARunError(f"{path} is not a readable netCDF run file: {exc}") from None
    if "t" not in ds.variables or "omega" not in ds.variables:
        ds.close()
        raise NotARunError(
            f"{path} is not an elastoquincke run file (no t and omega variables"
            + ("; it looks like a sweep table" if "point" in ds.dims else "") + ")"
        )
    return ds


def _mark_partial(ds: xr.Dataset, path: Path) -> None:
    """Attributes of a run read from its parts: how far it got, whether it is live or was killed."""
    t = ds["t"].values
    t_reached = float(t[-1]) if t.size else float("nan")
    t_end = ds.attrs.get("t_end", float("nan"))
    ds.attrs["partial"] = 1
    ds.attrs["t_reached"] = t_reached
    if ds.attrs.get("status") != "running":  # an interrupted or blown-up run whose merge did not finish
        return
    if is_locked(path):
        ds.attrs["message"] = (
            f"still running (another process is writing it): data up to t = {t_reached:.6g} of "
            f"t_end = {t_end:g} so far"
        )
    else:
        ds.attrs["status"] = "interrupted"
        ds.attrs["message"] = (
            f"killed before it finished: data up to its last checkpoint, t = {t_reached:.6g} of "
            f"t_end = {t_end:g}, kept in {parts_dir(path).name}/; continue with resume() / --resume"
        )


def _dataset_from_parts(pieces: list[dict[str, Any]]) -> xr.Dataset:
    import xarray as xr

    names = pieces[0]["names"]
    data = np.concatenate([p["series"] for p in pieces], axis=0)
    model = str(pieces[-1]["attrs"].get("model", "full"))
    coords: dict[str, Any] = {"t": ("t", data[:, 0], _meta("t"))}
    vars_ = {k: ("t", data[:, i + 1], _meta(k, model)) for i, k in enumerate(names[1:])}
    if "shapes" in pieces[0]:
        s = pieces[0]["s"]
        coords["t_shape"] = ("t_shape", np.concatenate([p["shape_t"] for p in pieces]), _meta("t_shape"))
        coords["s"] = ("s", s, _meta("s"))
        coords["component"] = ("component", np.array(_components(model)))
        shapes = np.concatenate([p["shapes"] for p in pieces], axis=0)
        if shapes.ndim == 4:  # several filaments (model "multi3d")
            coords["filament"] = ("filament", np.arange(1, shapes.shape[1] + 1), _meta("filament"))
            vars_["r"] = (("t_shape", "filament", "s", "component"), shapes, _meta("r", model))
        else:
            vars_["r"] = (("t_shape", "s", "component"), shapes, _meta("r"))
    return xr.Dataset(vars_, coords=coords, attrs=dict(pieces[-1]["attrs"]))

