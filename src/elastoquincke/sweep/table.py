"""The table of a sweep: one row per point, written as ``summary.csv`` and ``summary.nc``."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .._files import atomic_path
from .._version import __version__
from .points import (
    _BOOL_FIELDS,
    _TEXT_FIELDS,
    AXIS_NAMES,
    INTEGRATOR_ONLY_NAMES,
    STATUS_COLUMNS,
    SUMMARY_COLUMNS,
    TABLE_COLUMNS,
    Point,
)
from .store import _atomic_write_text, _json_safe

__all__ = ["build_table", "write_table", "load_table", "gridded"]

#: Columns of words (the others are numbers).
_TEXT_COLUMNS = ("regime", "reason", "status", "run_status", "message", "stopped_when_decided", "key",
                 "model") + tuple(
    sorted(_TEXT_FIELDS)
)


def _pending_row(point: Point) -> dict[str, Any]:
    row: dict[str, Any] = {**point.values(), "model": point.model}
    for k in SUMMARY_COLUMNS:
        row[k] = "" if k in ("regime", "reason") else math.nan
    row.update(
        status="pending",
        run_status="",
        message="not computed yet",
        wall_time_s=math.nan,
        t_reached=math.nan,
        t_stopped=math.nan,
        stopped_when_decided="",
        key=point.key,
    )
    return row


def build_table(points: Sequence[Point], rows: Mapping[str, Mapping[str, Any]]):
    """A :class:`pandas.DataFrame` with one row per point (in order) and :data:`TABLE_COLUMNS`; a
    sweep of the minimal model also has the integrator columns that are not fields of ``Numerics``
    (:data:`~.points.INTEGRATOR_ONLY_NAMES`: ``method``, ``max_step``) after the parameters; its
    ``rtol``, ``atol`` columns hold the integrator's tolerances."""
    import pandas as pd

    records = []
    for p in points:
        r = rows.get(p.key)
        if r is None:
            records.append(_pending_row(p))
        else:
            rec = {**p.values(), "model": p.model}
            rec.update({k: r.get(k) for k in SUMMARY_COLUMNS + STATUS_COLUMNS})
            rec["key"] = p.key
            records.append(rec)
    columns = list(TABLE_COLUMNS)
    if any(p.model == "minimal" for p in points):
        i = len(AXIS_NAMES)
        columns = columns[:i] + list(INTEGRATOR_ONLY_NAMES) + columns[i:]
    return pd.DataFrame.from_records(records, columns=columns)


def write_table(
    out_dir: str | os.PathLike, table, *, attrs: Mapping[str, Any] | None = None
) -> tuple[Path, Path]:
    """Write ``summary.csv`` and ``summary.nc`` (dimension ``point``) atomically; return their paths."""
    import xarray as xr

    out_dir = Path(out_dir)
    csv = out_dir / "summary.csv"
    nc = out_dir / "summary.nc"
    text = table.to_csv(index=False, float_format="%.10g")
    if nc.exists() and csv.exists() and csv.read_text() == text:
        return csv, nc  # nothing changed since the last write (a sweep that found every point done)
    _atomic_write_text(csv, text)
    df = table.copy()
    for c in _TEXT_COLUMNS:
        if c in df:
            df[c] = df[c].astype(object).fillna("").astype(str)
    for c in _BOOL_FIELDS:
        if c in df:
            df[c] = df[c].astype(int)
    ds = xr.Dataset.from_dataframe(df.rename_axis("point"))
    for name in ds.data_vars:
        ds[name].attrs["units"] = "1" if ds[name].dtype.kind in "fiu" and name != "wall_time_s" else ""
    ds["wall_time_s"].attrs["units"] = "s"
    ds.attrs.update(
        {
            k: (json.dumps(_json_safe(v)) if isinstance(v, (dict, list)) else v)
            for k, v in (attrs or {}).items()
        }
    )
    ds.attrs["elastoquincke_version"] = __version__
    with atomic_path(nc, hidden=True) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return csv, nc


def load_table(out_dir: str | os.PathLike):
    """The table ``summary.csv`` of a sweep directory as a DataFrame."""
    import pandas as pd

    path = Path(out_dir) / "summary.csv"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run the sweep first")
    df = pd.read_csv(path, keep_default_na=False, na_values=["", "nan", "NaN"])
    for c in _TEXT_COLUMNS:
        if c in df:
            df[c] = df[c].astype(object).fillna("").astype(str)
    # the CSV writes 600.0 as 600: give every parameter its own type back
    for c in AXIS_NAMES + ("rtol", "atol", "max_step"):
        if c not in df:
            continue
        if c == "n":
            df[c] = df[c].astype(int)
        elif c in _BOOL_FIELDS:
            df[c] = df[c].astype(str).str.lower().isin(["true", "1"])
        elif c not in _TEXT_FIELDS:
            df[c] = df[c].astype(float)
    return df


def gridded(table, axes: Sequence[str] | None = None):
    """The table as an :class:`xarray.Dataset` on the swept axes (e.g. ``ds.omega_amplitude.sel(E=1.5)``)."""
    import xarray as xr

    if axes is None:
        axes = [c for c in AXIS_NAMES + INTEGRATOR_ONLY_NAMES if c in table and table[c].nunique() > 1]
    df = table.set_index(list(axes)) if axes else table
    return xr.Dataset.from_dataframe(df)
