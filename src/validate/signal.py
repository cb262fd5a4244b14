"""The :class:`Signal` data model: one uniformly sampled channel in SI units.

A signal is immutable in spirit: processing returns a new signal whose ``history`` is the old
one plus one :class:`Step`. Readers return signals with an empty history.

:meth:`Signal.apply` and :meth:`Signal.filter` run the processing chain's steps
(:data:`validate.chain.CHAIN_STEPS`) as methods. This module is the lowest layer of the
package and :mod:`validate.chain` imports it, so it cannot import the chain back; instead it
holds a hook, :func:`register_step_applier`, and :mod:`validate.chain` registers its
:func:`~validate.chain.apply_step` there when it is imported (dependency inversion: the low
layer declares what it needs, the higher one provides it). Taking ``Signal`` or ``read``
from the package root (``validate.Signal``) imports the chain, so the methods work there
without further ado; code that imports only :mod:`validate.signal` gets a
:class:`~validate.errors.ValidateError` from :meth:`Signal.apply` that says what to import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal, Protocol

import numpy as np

from validate.errors import ProcessingError, ValidateError

__all__ = ["FILTER_KINDS", "Signal", "Step", "StepApplier", "register_step_applier"]

FILTER_KINDS = ("lowpass", "highpass", "bandpass")
"""The step names :meth:`Signal.filter` accepts as its ``kind``."""


class StepApplier(Protocol):
    """What :func:`register_step_applier` takes: ``(signal, name, **params) -> Signal``, the
    signature of :func:`validate.chain.apply_step`."""

    def __call__(self, signal: Signal, name: str, **params: Any) -> Signal: ...


_RESERVED = ("step", "signal", "name")
"""Keywords :meth:`Signal.apply` cannot pass on as step parameters: the step's own name, and
the applier's two named arguments (no chain step has a parameter called so)."""


_APPLIER: dict[str, StepApplier] = {}
"""The registered step applier under the key ``"apply"``; empty until
:mod:`validate.chain` is imported."""


def register_step_applier(applier: StepApplier) -> None:
    """Make ``applier`` the function that :meth:`Signal.apply` and :meth:`Signal.filter` call.

    :mod:`validate.chain` calls this with :func:`~validate.chain.apply_step` when it is
    imported, so the methods use the very registry, validation and error messages of a
    campaign's processing chain, while this module (the lowest layer) never imports the
    chain (the layer contract of ``tests/test_layers.py``). A later call replaces the earlier
    applier.

    Parameters
    ----------
    applier : callable
        ``applier(signal, step_name, **params)`` returning a new :class:`Signal` with the
        step appended to its history.
    """
    _APPLIER["apply"] = applier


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

    def apply(self, step: str, /, **params: Any) -> Signal:
        """Return a new signal with one processing step applied and recorded in its history.

        As ObsPy's ``Trace.filter``, but immutable: ``self`` is left as it was. The step is
        one of the processing chain's (:data:`validate.chain.CHAIN_STEPS`: ``offset``,
        ``detrend``, ``lowpass``, ``highpass``, ``bandpass``, ``resample``, ``trim``), run by
        :func:`validate.chain.apply_step`, so a step applied here gives the same samples, the
        same recorded :class:`Step` and the same errors as that step in a campaign's chain.

        Parameters
        ----------
        step : str
            The step's name, e.g. ``"lowpass"``.
        **params
            Its parameters, e.g. ``cutoff=30.0, order=4``; defaults are filled in and recorded.

        Returns
        -------
        Signal
            A new signal whose ``history`` is this one's plus the step.

        Raises
        ------
        ProcessingError
            An unknown step, an unknown, missing or out-of-range parameter, or a step that
            cannot run on this signal (a corner above its Nyquist frequency), as in a chain.
        ValidateError
            When no step applier is registered: :mod:`validate.chain` was never imported
            (take ``Signal`` or ``read`` from the package root, or ``import validate.chain``).

        Notes
        -----
        ``Signal`` cannot import :mod:`validate.chain` (the chain imports ``Signal``); the chain
        registers :func:`~validate.chain.apply_step` through :func:`register_step_applier`
        when it is imported, and this method calls whatever is registered.

        Examples
        --------
        >>> smooth = sig.apply("lowpass", cutoff=30.0)  # doctest: +SKIP
        >>> smooth.history[-1].name  # doctest: +SKIP
        'lowpass'
        """
        applier = _APPLIER.get("apply")
        if applier is None:
            msg = (
                f"{self.source or 'signal'}: channel {self.name!r}: cannot apply step "
                f"{step!r}: no processing steps are registered; import validate.chain (or "
                "take Signal and read from the package root, validate.Signal, which does)"
            )
            raise ValidateError(msg)
        reserved = [key for key in _RESERVED if key in params]
        if reserved:
            msg = (
                f"step ({step}): unknown parameter(s) {', '.join(reserved)}: the step is named "
                "by the first argument, and no step takes a parameter called so"
            )
            raise ProcessingError(msg)
        return applier(self, step, **params)

    def filter(self, kind: Literal["lowpass", "highpass", "bandpass"], /, **params: Any) -> Signal:
        """Return a new signal filtered by a Butterworth low-, high- or band-pass.

        Shorthand for :meth:`apply` with one of :data:`FILTER_KINDS`:
        ``sig.filter("lowpass", cutoff=30.0)`` is ``sig.apply("lowpass", cutoff=30.0)``.

        Parameters
        ----------
        kind : {"lowpass", "highpass", "bandpass"}
            The filter.
        **params
            ``cutoff`` (Hz) for low- and high-pass, ``low`` and ``high`` (Hz) for band-pass;
            ``order`` [4], ``corner`` ["zero-phase"; or "single-pass"].

        Returns
        -------
        Signal
            A new signal whose ``history`` gains the filter step.

        Raises
        ------
        ProcessingError
            ``kind`` is not a filter, or as :meth:`apply`.
        """
        if kind not in FILTER_KINDS:
            msg = (
                f"filter: unknown kind {kind!r}; expected one of {', '.join(FILTER_KINDS)} "
                "(Signal.apply runs the other steps)"
            )
            raise ProcessingError(msg)
        return self.apply(kind, **params)

    def __repr__(self) -> str:
        return (
            f"Signal(name={self.name!r}, npts={self.npts}, fs={self.fs:g}, t0={self.t0:g}, "
            f"unit={self.unit!r}, quantity={self.quantity!r}, steps={len(self.history)})"
        )
