"""The result of a run: an xarray Dataset plus a status and a message."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import xarray as xr

__all__ = ["Result", "STATUSES"]

#: ``completed``: reached t_end; ``blown_up``: stopped by the NaN / inextensibility check;
#: ``interrupted``: stopped by the user, a signal or a wall-time limit (resumable).
STATUSES = ("completed", "blown_up", "interrupted")


@dataclass
class Result:
    """What :func:`elastoquincke.simulate` returns.

    Attributes
    ----------
    dataset
        Time series and filament shapes (see docs/conventions.md); for a run written to a file it is
        opened lazily from that file.
    status, message
        One of :data:`STATUSES` and a sentence saying what happened and, on failure, what to change.
    state
        The final :class:`~elastoquincke.numerics.stepper.State` (exact), from which a run continues.
    path
        The netCDF file, when the run was written to one.
    wall_time
        Seconds spent stepping.
    """

    dataset: xr.Dataset
    status: str
    message: str
    state: Any = None
    path: Path | None = None
    wall_time: float = float("nan")

    @property
    def success(self) -> bool:
        return self.status == "completed"

    def summary(self) -> dict[str, Any]:
        """Regime, amplitude, period, growth rate, swim speed … (:func:`elastoquincke.analysis.summarize`)."""
        from .analysis import summarize

        return summarize(self.dataset)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the dataset to a netCDF4 file (h5netcdf engine)."""
        path = Path(path)
        self.dataset.to_netcdf(path, engine="h5netcdf")
        return path

    def __repr__(self) -> str:
        t = self.dataset["t"].values
        span = f"t = {t[0]:g} … {t[-1]:g}" if t.size else "no samples"
        return f"Result(status={self.status!r}, {span}, message={self.message!r})"
