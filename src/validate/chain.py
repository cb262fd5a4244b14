"""The processing chain: thin :class:`~validate.signal.Signal` wrappers around the pure functions
of :mod:`validate.processing`.

:func:`apply_step` and :func:`apply_chain` apply the same functions to a signal and record each
step (name and parameters) in its history, so that a measured recording and a simulated one
(wrapped in a ``Signal`` as well) go through exactly the same chain::

    chain = [
        {"step": "detrend", "method": "linear"},
        {"step": "lowpass", "cutoff": 30.0, "order": 4},
        {"step": "resample", "fs": 1000.0},
    ]
    measured = apply_chain(measured, chain)
    simulated = apply_chain(Signal(data=acc, fs=fs_sim, name="quarter car"), chain)

Chain steps and their parameters (defaults in brackets):

``offset``    ``window`` [None: whole signal] -- subtract the mean of ``[start, end)`` (s)
``detrend``   ``method`` ["linear"; or "constant"]
``lowpass``   ``cutoff`` (Hz), ``order`` [4], ``corner`` ["zero-phase"; or "single-pass"]
``highpass``  ``cutoff`` (Hz), ``order`` [4], ``corner`` ["zero-phase"]
``bandpass``  ``low``, ``high`` (Hz), ``order`` [4], ``corner`` ["zero-phase"]
``resample``  ``fs`` (Hz), ``max_denominator`` [10000]
``trim``      ``start``, ``end`` (s, in the signal's time base)

Event and peak detection live in :mod:`validate.events`.

Importing this module registers :func:`apply_step` with
:func:`validate.signal.register_step_applier`, which is what :meth:`Signal.apply
<validate.signal.Signal.apply>` and :meth:`Signal.filter <validate.signal.Signal.filter>` call:
``signal.py`` is a lower layer and cannot import this module, so the chain hands its step
runner down (dependency inversion) and a method call runs exactly the code of a chain step.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from validate.errors import ProcessingError
from validate.limits import FILTER_CORNER_HZ, SAMPLE_RATE_HZ, check_range
from validate.processing import (
    butter_sos,
    check_fs,
    check_max_denominator,
    check_number,
    check_pair,
    detrend,
    remove_offset,
    resample,
    resample_ratio,
    time_to_index,
    zero_phase,
)
from validate.signal import Signal, Step, register_step_applier

__all__ = ["CHAIN_STEPS", "apply_chain", "apply_step", "validate_chain"]


@dataclass(frozen=True, kw_only=True)
class _StepSpec:
    required: tuple[str, ...]
    optional: Mapping[str, Any]
    run: Callable[[Signal, dict[str, Any]], Signal]


def _run_offset(s: Signal, p: dict[str, Any]) -> Signal:
    return s.with_step(remove_offset(s.data, s.fs, window=p["window"], t0=s.t0), _step("offset", p))


def _run_detrend(s: Signal, p: dict[str, Any]) -> Signal:
    return s.with_step(detrend(s.data, method=p["method"]), _step("detrend", p))


def _filter_runner(btype: Literal["lowpass", "highpass", "bandpass"]) -> Callable[..., Signal]:
    def run(s: Signal, p: dict[str, Any]) -> Signal:
        cut = (p["low"], p["high"]) if btype == "bandpass" else p["cutoff"]
        _, design = butter_sos(s.fs, btype=btype, cutoff=cut, order=p["order"], corner=p["corner"])
        data = zero_phase(s.data, s.fs, btype, cut, p["order"], p["corner"], None)
        return s.with_step(data, _step(btype, p, design_corner=list(design)))

    return run


def _run_resample(s: Signal, p: dict[str, Any]) -> Signal:
    fs_new = check_fs(p["fs"], "resample fs")
    up, down = resample_ratio(s.fs, fs_new, max_denominator=p["max_denominator"])
    data = resample(s.data, s.fs, fs_new, max_denominator=p["max_denominator"])
    return s.with_step(data, _step("resample", p, fs_from=s.fs, up=up, down=down), fs=fs_new)


def _run_trim(s: Signal, p: dict[str, Any]) -> Signal:
    sl = time_to_index(s.npts, s.fs, p["start"], p["end"], s.t0)
    return s.with_step(s.data[sl].copy(), _step("trim", p), t0=s.t0 + sl.start / s.fs)


_FILTER_OPTS = {"order": 4, "corner": "zero-phase"}

CHAIN_STEPS: Mapping[str, _StepSpec] = {
    "offset": _StepSpec(required=(), optional={"window": None}, run=_run_offset),
    "detrend": _StepSpec(required=(), optional={"method": "linear"}, run=_run_detrend),
    "lowpass": _StepSpec(
        required=("cutoff",), optional=_FILTER_OPTS, run=_filter_runner("lowpass")
    ),
    "highpass": _StepSpec(
        required=("cutoff",), optional=_FILTER_OPTS, run=_filter_runner("highpass")
    ),
    "bandpass": _StepSpec(
        required=("low", "high"), optional=_FILTER_OPTS, run=_filter_runner("bandpass")
    ),
    "resample": _StepSpec(required=("fs",), optional={"max_denominator": 10000}, run=_run_resample),
    "trim": _StepSpec(required=("start", "end"), optional={}, run=_run_trim),
}
"""Step name -> required parameters, optional parameters with defaults, runner."""

_NUMERIC = {"cutoff", "low", "high", "fs", "start", "end"}


def _normalise(step: Any, where: str) -> tuple[str, dict[str, Any]]:
    if not isinstance(step, Mapping):
        msg = f"{where}: expected a table like {{'step': 'lowpass', ...}}, found {step!r}"
        raise ProcessingError(msg)
    name = step.get("step")
    if not isinstance(name, str) or name not in CHAIN_STEPS:
        known = ", ".join(sorted(CHAIN_STEPS))
        msg = f"{where}: unknown step {name!r}; known steps: {known}"
        raise ProcessingError(msg)
    spec = CHAIN_STEPS[name]
    given = {k: v for k, v in step.items() if k != "step"}
    allowed = set(spec.required) | set(spec.optional)
    unknown = sorted(set(given) - allowed)
    if unknown:
        msg = (
            f"{where} ({name}): unknown parameter(s) {', '.join(unknown)}; "
            f"allowed: {', '.join(sorted(allowed)) or 'none'}"
        )
        raise ProcessingError(msg)
    missing = [k for k in spec.required if k not in given]
    if missing:
        msg = f"{where} ({name}): missing parameter(s) {', '.join(missing)}"
        raise ProcessingError(msg)
    params = {**spec.optional, **given}
    for key in sorted(_NUMERIC & set(params)):
        params[key] = check_number(params[key], f"{where} ({name}) {key}")
    if name == "offset" and params["window"] is not None:
        params["window"] = list(check_pair(params["window"], f"{where} (offset) window"))
    for key in sorted({"cutoff", "low", "high", "fs"} & set(params)):
        if params[key] <= 0:
            msg = f"{where} ({name}) {key}: must be > 0 Hz, found {params[key]:g}"
            raise ProcessingError(msg)
        limit = SAMPLE_RATE_HZ if key == "fs" else FILTER_CORNER_HZ
        check_range(params[key], limit, key, f"{where} ({name})", error=ProcessingError)
    if name == "bandpass" and params["low"] >= params["high"]:
        msg = (
            f"{where} (bandpass): expected low < high, found low = {params['low']:g} Hz, "
            f"high = {params['high']:g} Hz"
        )
        raise ProcessingError(msg)
    if "max_denominator" in params:
        check_max_denominator(params["max_denominator"], f"{where} ({name}) max_denominator")
    order = params.get("order", 1)
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 12:
        msg = (
            f"{where} ({name}) order: expected an integer from 1 to 12, found "
            f"{params.get('order')!r}"
        )
        raise ProcessingError(msg)
    return name, params


def validate_chain(chain: Sequence[Mapping[str, Any]]) -> tuple[dict[str, Any], ...]:
    """Check a chain without a signal and return it with defaults filled in.

    Each step is a mapping with ``"step"`` (a key of :data:`CHAIN_STEPS`) and that step's
    parameters; see the module docstring for the list.

    Raises
    ------
    ProcessingError
        An unknown step name, an unknown or missing parameter, a non-numeric value, a corner
        outside :data:`validate.limits.FILTER_CORNER_HZ`, a resampling rate outside
        :data:`validate.limits.SAMPLE_RATE_HZ`, a ``max_denominator`` that is not an integer
        from 1 to :data:`validate.limits.MAX_RESAMPLE_TERM`, an order outside 1..12, or a
        band with ``low >= high``. The message gives the step's position (``chain step 2``).
        Limits that depend on the signal's rate (a corner below its Nyquist frequency) are
        checked when the step runs.
    """
    if isinstance(chain, Mapping | str) or not isinstance(chain, Sequence):
        msg = f"processing chain: expected a list of steps, found {type(chain).__name__}"
        raise ProcessingError(msg)
    out = []
    for i, step in enumerate(chain, start=1):
        name, params = _normalise(step, f"chain step {i}")
        out.append({"step": name, **params})
    return tuple(out)


def apply_step(signal: Signal, name: str, **params: Any) -> Signal:
    """Apply one named step to a signal and append it to the history.

    ``apply_step(s, "lowpass", cutoff=30.0)`` is the thin wrapper around :func:`lowpass`; the
    recorded :class:`~validate.signal.Step` holds every parameter (defaults included) and,
    for filters, the design corner, for resampling the ratio ``up/down``.

    Raises
    ------
    ProcessingError
        As :func:`validate_chain`, or as the underlying pure function.
    """
    step_name, p = _normalise({"step": name, **params}, "step")
    return CHAIN_STEPS[step_name].run(signal, p)


def apply_chain(signal: Signal, chain: Sequence[Mapping[str, Any]]) -> Signal:
    """Apply a chain of conditioning steps to a signal, recording each in its history.

    Parameters
    ----------
    signal : Signal
        Measured, or simulated samples wrapped in a ``Signal`` (so both go through the
        very same code).
    chain : sequence of mapping
        Steps such as ``{"step": "lowpass", "cutoff": 30.0, "order": 4}``; see the module
        docstring. Validated as a whole before anything runs.

    Returns
    -------
    Signal
        A new signal; ``history`` gains one step per chain entry.

    Raises
    ------
    ProcessingError
        A bad chain (message names the step position), or a step that cannot run on this
        signal (corner above its Nyquist frequency, window outside it).
    """
    if not isinstance(signal, Signal):
        msg = f"apply_chain: expected a Signal, found {type(signal).__name__}"
        raise ProcessingError(msg)
    steps = validate_chain(chain)
    out = signal
    for i, step in enumerate(steps, start=1):
        params = {k: v for k, v in step.items() if k != "step"}
        try:
            out = CHAIN_STEPS[step["step"]].run(out, params)
        except ProcessingError as exc:
            msg = f"{signal.source or 'signal'} {signal.name!r}, chain step {i}: {exc}"
            raise ProcessingError(msg) from exc
    return out


def _step(name: str, params: Mapping[str, Any], **extra: Any) -> Step:
    return Step(name=name, params={**params, **extra})


register_step_applier(apply_step)  # Signal.apply / Signal.filter run the chain's steps
