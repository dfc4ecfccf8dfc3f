"""The result of a run of any model: an xarray Dataset plus a status and a message.

Every front door returns a :class:`Result`: :func:`elastoquincke.simulate` and
:func:`elastoquincke.resume` (the sphere–filament model and the lone sphere), the two-rod minimal
model (§5) and the prescribed-oscillation run (§4.2, Table 1). Which model made it is the dataset's
``model`` attribute (``"full"``, ``"particle"``, ``"minimal"``, ``"prescribed"``); :meth:`Result.summary`
hands the dataset to :func:`elastoquincke.analysis.summarize`, which picks the summary of that
model, so one run has one summary whichever path computed it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # xarray is only needed once a Result exists
    import xarray as xr

__all__ = ["Result", "STATUSES"]

#: ``completed``: reached t_end; ``blown_up``: stopped by the NaN / inextensibility check (or the
#: integrator failed); ``interrupted``: stopped by the user, a signal or a wall-time limit (resumable).
STATUSES = ("completed", "blown_up", "interrupted")


@dataclass(frozen=True)
class Result:
    """What every front door returns (frozen: build a new one instead of editing it).

    Attributes
    ----------
    dataset
        Time series (and, for the full model, filament shapes; see docs/conventions.md); for a run
        written to a file it is opened lazily from that file. ``dataset.attrs["model"]`` names the
        model.
    status, message
        One of :data:`STATUSES` and a sentence saying what happened and, on failure, what to change.
    state
        The final state from which a run continues: a :class:`~elastoquincke.numerics.state.State`
        for the full model, a dict of the state variables for the minimal model, ``None`` when the
        model keeps none.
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
    wall_time: float = math.nan

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")

    @property
    def success(self) -> bool:
        """True when the run reached its final time."""
        return self.status == "completed"

    @property
    def model(self) -> str:
        """The model that made the run: the dataset's ``model`` attribute (``"full"`` if absent)."""
        m = self.dataset.attrs.get("model", "full")
        return m.decode() if isinstance(m, bytes) else str(m)

    def summary(self, **options: Any) -> dict[str, Any]:
        """Regime, amplitude, period, growth rate, swim speed … of the run, by model.

        :func:`elastoquincke.analysis.summarize` on the dataset (keywords pass through); the status
        and message are this Result's.
        """
        from .analysis import summarize

        attrs = self.dataset.attrs
        if attrs.get("status") == self.status and attrs.get("message") == self.message:
            return summarize(self.dataset, **options)
        return summarize(self.dataset.assign_attrs(status=self.status, message=self.message), **options)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the dataset to a netCDF4 file (h5netcdf engine)."""
        path = Path(path)
        self.dataset.to_netcdf(path, engine="h5netcdf")
        return path

    def __repr__(self) -> str:
        t = self.dataset["t"].values if "t" in self.dataset.variables else ()
        span = f"t = {t[0]:g} … {t[-1]:g}" if len(t) else "no samples"
        return f"Result(model={self.model!r}, status={self.status!r}, {span}, message={self.message!r})"
