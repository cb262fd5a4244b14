"""The :class:`Signal` data model: one uniformly sampled channel in SI units.

A signal is immutable in spirit: processing returns a new signal whose ``history`` is the old
one plus one :class:`Step`. Readers return signals with an empty history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from validate.errors import ValidateError

__all__ = ["Signal", "Step"]


@dataclass(frozen=True, kw_only=True)
class Step:
    """One processing step applied to a signal.

    Parameters
    ----------
    name : str
        The step's name, e.g. ``"lowpass"``.
    params : dict
        The parameters it was called with (JSON-serialisable values).
    """

    name: str
    params: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": ..., "params": {...}}`` for JSON and Parquet metadata."""
        return {"name": self.name, "params": dict(self.params)}


@dataclass(frozen=True, kw_only=True, eq=False)
class Signal:
    """A uniformly sampled channel in SI units.

    Parameters
    ----------
    data : numpy.ndarray
        1-D float64 samples in SI units (``unit``). Must be finite.
    fs : float
        Sampling frequency in Hz, finite and > 0.
    t0 : float
        Time of the first sample in seconds.
    name : str
        Channel name as found in the file (e.g. ``"Input 1"``).
    unit : str
        Normalised SI unit string (``"m/s^2"``, ``"m"``, ``"Pa"``, ...).
    quantity : str
        Physical quantity (``"acceleration"``, ``"displacement"``, ``"unknown"``, ...).
    source : str
        Path of the file the signal was read from (empty when synthetic).
    meta : dict
        Original unit, conversion applied (``scale``, ``offset`` with
        ``SI = raw * scale + offset``), format-specific header fields, range peak, clipping.
    history : tuple of Step
        Processing steps applied since reading; empty when read.

    Raises
    ------
    ValidateError
        If ``data`` is not 1-D, holds NaN or inf, or ``fs`` is not finite and positive.

    Notes
    -----
    The time of sample ``i`` is ``t0 + i / fs``.
    """

    data: np.ndarray
    fs: float
    t0: float = 0.0
    name: str = ""
    unit: str = ""
    quantity: str = "unknown"
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    history: tuple[Step, ...] = ()

    def __post_init__(self) -> None:
        data = np.asarray(self.data, dtype=np.float64)
        where = f"{self.source or 'signal'}: channel {self.name!r}"
        if data.ndim != 1:
            msg = f"{where}: expected 1-D samples, found shape {data.shape}"
            raise ValidateError(msg)
        if not np.all(np.isfinite(data)):
            bad = int(np.flatnonzero(~np.isfinite(data))[0])
            msg = f"{where}: sample {bad} is {float(data[bad])}; samples must be finite"
            raise ValidateError(msg)
        fs = float(self.fs)
        if not math.isfinite(fs) or fs <= 0:
            msg = f"{where}: sampling frequency must be finite and > 0, found {self.fs!r}"
            raise ValidateError(msg)
        if not math.isfinite(float(self.t0)):
            msg = f"{where}: start time must be finite, found {self.t0!r}"
            raise ValidateError(msg)
        data.setflags(write=False)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "fs", fs)
        object.__setattr__(self, "t0", float(self.t0))
        object.__setattr__(self, "history", tuple(self.history))

    @property
    def npts(self) -> int:
        """Number of samples."""
        return int(self.data.size)

    @property
    def dt(self) -> float:
        """Sample interval in seconds, ``1 / fs``."""
        return 1.0 / self.fs

    @property
    def duration(self) -> float:
        """Duration in seconds, ``npts / fs``."""
        return self.npts / self.fs

    @property
    def time(self) -> np.ndarray:
        """Sample times in seconds, ``t0 + arange(npts) / fs``."""
        return self.t0 + np.arange(self.npts) / self.fs

    def with_step(self, data: np.ndarray, step: Step, **changes: Any) -> Signal:
        """Return a copy with new ``data`` and ``step`` appended to the history.

        Parameters
        ----------
        data : numpy.ndarray
            The processed samples.
        step : Step
            The step that produced them.
        **changes
            Other fields to replace (``fs`` after resampling, ``t0`` after trimming).
        """
        return replace(self, data=data, history=(*self.history, step), **changes)

    def __repr__(self) -> str:
        return (
            f"Signal(name={self.name!r}, npts={self.npts}, fs={self.fs:g}, t0={self.t0:g}, "
            f"unit={self.unit!r}, quantity={self.quantity!r}, steps={len(self.history)})"
        )
