"""The metric table: every comparison metric declared once.

Each :class:`Metric` names its results-table column, its label and unit, the computation
(:class:`Family`) whose result it reads, and optionally its acceptance criterion. Everything
else derives from :data:`METRICS`: the columns of ``results.csv``/``results.json``, the keys of a
manifest's ``[acceptance]`` table (:data:`ACCEPTANCE_KEYS`), the pass/fail check
(:func:`failed_criteria`), the report's summary columns and its per-run metrics table.

Adding a metric is one :class:`Metric` entry here (and, for a new computation, its function
and one :class:`Family` entry)::

    Metric(column="theil_u", family="errors", attribute="theil_u", label="Theil's U")

Every family is computed from the same aligned pair (:class:`MetricInput`): the measured and the
simulated window, equally sampled, after the same processing chain (the whole-exposure comfort
values read the measured record beside it, the modal identification the model's eigenvalues).
A value a family cannot give is None, and the metric's ``note`` says why.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from validate.comfort import (
    COMFORT_AXES,
    ISO_LOCATIONS,
    ComfortResult,
    ExposureComfort,
    Weighting,
    evaluate,
    evaluate_exposure,
)
from validate.errors import ProcessingError, ValidateError
from validate.iso18571 import iso18571
from validate.metrics import error_metrics, peak_error, russell, sprague_geers
from validate.modes import Mode, free_decay_modes
from validate.units import a_quantity

__all__ = [
    "ACCEPTANCE_KEYS",
    "FAMILIES",
    "METRICS",
    "NOT_ASSESSED",
    "Column",
    "ComfortPair",
    "Criterion",
    "Family",
    "Metric",
    "MetricInput",
    "MetricResults",
    "criterion",
    "evaluate_metrics",
    "failed_criteria",
]

FloatArray = NDArray[np.float64]

NOT_ASSESSED = (
    "not assessed: the time origin is fit by cross-correlation (give the run a bump_time)"
)
"""The note of a phase metric when the pair was aligned by cross-correlation."""


@dataclass(frozen=True, kw_only=True)
class MetricInput:
    """The aligned pair every metric is computed from.

    Attributes
    ----------
    measured, simulated : ndarray
        Equally long windows on one time base (measured = reference first).
    fs : float
        Their sampling frequency (Hz).
    comfort_weighting : str
        ``[processing] comfort_weighting`` (:data:`~validate.comfort.COMFORT_WEIGHTINGS`):
        ``auto``, the weighting ISO 2631-1 Table 1 gives the run's place and axis, or one
        insisted on (:func:`comfort_weighting`).
    location : str
        Where the sensor sits (``[[runs]] location``; empty: not stated): the ride-comfort
        family is evaluated only at the seat, backrest or floor, or when not stated (then
        as on the seat surface).
    axis : str
        The sensor's axis (``[[runs]] axis``; empty: not stated, taken as z): with the
        location it decides the weighting and the factor k (:data:`~validate.comfort.
        COMFORT_AXES`); a ``comfort_weighting`` other than that one is not evaluated.
    phase_assessed : bool
        False when the time origin of the pair was fit by cross-correlation (the comparison's
        alignment): the phase of the simulation was then removed before it could be scored,
        so the phase metrics (:attr:`Metric.phase`) are not assessed (None).
    t0 : float
        Time of the windows' first sample from the bump instant, s (``-window_pre``).
    free_decay_start : float or None
        When the free decay starts on that time base (s): after the last wheel leaves the bump
        and the tire is back on the road. None: not known, no modal identification.
    model_modes : tuple of Mode
        The model's eigenvalues (:func:`~validate.modes.model_modes`): they name the body mode
        and the wheel hop and are shown beside the identified ones.
    record : ndarray or None
        The whole measured record after the same chain, at ``fs``, for the whole-exposure
        comfort values (None: not evaluated).
    exposure_s : float or None
        The exposure the record represents, s (``[[runs]] exposure_s``; None: the record's own
        duration).
    quantity : str
        What the pair measures (:func:`validate.units.quantity_of` of its unit: the channel's,
        which the compared model output must share). ISO 2631-1 weights accelerations: the
        comfort family is not evaluated for another quantity (was: a bond graph's suspension
        travel in m gave an "a_w" and a VDV, in m/s^2 and m/s^1.75).
    """

    measured: FloatArray
    simulated: FloatArray
    fs: float
    comfort_weighting: str = "auto"
    location: str = ""
    axis: str = ""
    phase_assessed: bool = True
    t0: float = 0.0
    free_decay_start: float | None = None
    model_modes: tuple[Mode, ...] = ()
    record: FloatArray | None = None
    exposure_s: float | None = None
    quantity: str = "acceleration"


@dataclass(frozen=True, kw_only=True)
class ComfortPair:
    """ISO 2631-1 evaluation of each side of the pair (the event: the compared window), and of
    the whole exposure from the measured record (None without a record)."""

    measured: ComfortResult
    simulated: ComfortResult
    exposure: ExposureComfort | None = None

    @property
    def exposure_note(self) -> str:
        """Why :attr:`exposure` is None ("" when it is given)."""
        return "" if self.exposure is not None else "no whole record given"


def _comfort(pair: MetricInput) -> ComfortPair:
    if pair.quantity != "acceleration":
        msg = f"ISO 2631-1 weights accelerations, and this run compares {a_quantity(pair.quantity)}"
        raise ProcessingError(msg)
    if pair.location and pair.location not in ISO_LOCATIONS:
        msg = (
            f"the sensor is at the {pair.location}, and ISO 2631-1 (5.3) evaluates comfort at "
            f"the {', '.join(ISO_LOCATIONS)}"
        )
        raise ProcessingError(msg)
    weighting, k = comfort_weighting(pair.comfort_weighting, pair.location, pair.axis)
    exposure = None
    if pair.record is not None:
        exposure = evaluate_exposure(
            pair.record, pair.fs, weighting, exposure_s=pair.exposure_s, k=k
        )
    return ComfortPair(
        measured=evaluate(pair.measured, pair.fs, weighting, k=k),
        simulated=evaluate(pair.simulated, pair.fs, weighting, k=k),
        exposure=exposure,
    )


def comfort_weighting(asked: str, location: str, axis: str) -> tuple[Weighting, float]:
    """The frequency weighting and the factor k of ISO 2631-1 8.2.2 for the sensor's
    ``location`` and ``axis`` (not stated: the seat surface, z): the one its Table 1 gives
    there (:data:`~validate.comfort.COMFORT_AXES`) when ``asked`` is ``"auto"`` or that one;
    ``"band"`` (the plain band limit) with k = 1.

    Raises
    ------
    ProcessingError
        When ``asked`` is not the one Table 1 gives, or Table 1 gives W_c (the seat-back's
        x, not implemented): the comfort figures are then not evaluated. Was: W_d on a
        floor's x axis passed, and a wrong weighting was warned of but its figures filled in.
    """
    if asked == "band":
        return "band", 1.0
    place, direction = location or "seat", axis or "z"
    wanted, k = COMFORT_AXES[(place, direction)]
    unstated = " (where not stated: the seat surface's z)" if not (location and axis) else ""
    if wanted == "Wc":
        msg = (
            "ISO 2631-1 Table 2 weights the x axis at the backrest with W_c, which is not "
            "implemented"
        )
        raise ProcessingError(msg)
    if asked not in ("auto", wanted):
        msg = (
            f"ISO 2631-1 Table 1 weights the {direction} axis at the {place} with {wanted}"
            f"{unstated}, and [processing] comfort_weighting is {asked}"
        )
        raise ProcessingError(msg)
    return ("Wk" if wanted == "Wk" else "Wd"), k


@dataclass(frozen=True, kw_only=True)
class Family:
    """One computation on the aligned pair whose result several metrics read.

    Attributes
    ----------
    name : str
        Key of the result in :attr:`MetricResults.results`.
    title : str
        What it is, in words (used in warnings).
    compute : callable
        ``compute(pair) -> result`` (a frozen dataclass).
    required : bool
        True: a failure (a :class:`~validate.errors.ValidateError`) means the run cannot be
        compared. False: the family's columns stay empty and a warning says why.
    """

    name: str
    title: str
    compute: Callable[[MetricInput], Any]
    required: bool = True


FAMILIES: tuple[Family, ...] = (
    Family(
        name="peak", title="peak error", compute=lambda p: peak_error(p.measured, p.simulated, p.fs)
    ),
    Family(
        name="errors",
        title="error metrics",
        compute=lambda p: error_metrics(p.measured, p.simulated),
    ),
    Family(
        name="iso18571",
        title="ISO/TS 18571 rating",
        compute=lambda p: iso18571(p.measured, p.simulated, p.fs),
    ),
    Family(
        name="sprague_geers",
        title="Sprague-Geers",
        compute=lambda p: sprague_geers(p.measured, p.simulated),
    ),
    Family(name="russell", title="Russell", compute=lambda p: russell(p.measured, p.simulated)),
    Family(name="comfort", title="ride comfort", compute=_comfort, required=False),
    Family(
        name="modes",
        title="modes from the free decay",
        compute=lambda p: free_decay_modes(
            p.measured,
            p.simulated,
            p.fs,
            start=p.free_decay_start,
            t0=p.t0,
            model=p.model_modes,
        ),
        required=False,
    ),
)
"""The computations, in the order they run."""


@dataclass(frozen=True, kw_only=True)
class Criterion:
    """An acceptance criterion: ``value op limit`` (``|value|`` when ``absolute``).

    Attributes
    ----------
    key : str
        Its key in the manifest's ``[acceptance]`` table.
    op : {"<=", ">="}
        How the value must compare with the limit to pass.
    absolute : bool
        Compare ``|value|`` (a signed error).
    label : str
        The value in words, for the failure message.
    at_most : float or None
        Largest limit that makes sense: 1 for a rating in [0, 1] and for a relative error or
        a comparison metric, whose limit is a fraction (0.05 is 5 %: a limit of 5, meant as
        5 %, accepted every run up to 500 %); None: no upper bound.
    """

    key: str
    op: Literal["<=", ">="]
    label: str
    absolute: bool = False
    at_most: float | None = None

    def passes(self, value: float, limit: float) -> bool:
        """Whether ``value`` meets ``limit``."""
        compare = operator.le if self.op == "<=" else operator.ge
        return bool(compare(abs(value) if self.absolute else value, limit))

    def failure(self, value: float, limit: float) -> str:
        """The failure in words, e.g. ``"|peak error| 0.210 not <= 0.2"``: three decimals, or
        as many more as tell the value from the limit (``0.10045 not <= 0.1``; was: ``0.100
        not <= 0.1``)."""
        shown = abs(value) if self.absolute else value
        wrong_side = operator.gt if self.op == "<=" else operator.lt
        text = f"{shown:.3f}"
        for digits in range(4, 18):
            if wrong_side(float(text), limit):
                break
            text = f"{shown:.{digits}f}"
        return f"{self.label} {text} not {self.op} {float(limit)!r}"


@dataclass(frozen=True, kw_only=True)
class Column:
    """A column of the results table.

    Attributes
    ----------
    column : str
        Its name in ``results.csv``.
    label : str
        Header in the report (the unit is added from ``unit``).
    unit : str
        SI unit (``""``: dimensionless).
    text : bool
        A text value (a grade), not a number.
    summary : bool
        Shown in the report's summary table.
    optional : bool
        Shown there only when some run has a value (the full car's, when configured).
    compared : bool
        In the unit of the compared quantity (a peak, an error): ``unit`` is the quarter
        car's, m/s^2; a bond graph's output may be another quantity (:meth:`unit_for`).
    """

    column: str
    label: str
    unit: str = ""
    text: bool = False
    summary: bool = False
    optional: bool = False
    compared: bool = False

    def unit_for(self, compared_unit: str) -> str:
        """This column's SI unit when the compared quantity is in ``compared_unit``."""
        return compared_unit if self.compared else self.unit

    @property
    def header(self) -> str:
        """``label (unit)``, or the label of a dimensionless value."""
        return f"{self.label} ({self.unit})" if self.unit else self.label


@dataclass(frozen=True, kw_only=True)
class Metric(Column):
    """A metric: a column whose value is ``attribute`` of the result of ``family``.

    Attributes
    ----------
    family : str
        Name of the :class:`Family` that computes it.
    attribute : str
        Dotted attribute path in the family's result (``"measured.a_w"``).
    criterion : Criterion or None
        Its acceptance criterion, if it has one.
    per_run : bool
        Shown in the report's per-run metrics table (comfort has a table of its own).
    phase : bool
        A phase or timing metric, or one that holds one: not assessed when the pair was
        aligned by cross-correlation (:attr:`MetricInput.phase_assessed`). The ISO 18571
        rating R and its grade are: R holds 0.2·E_P, and E_P, the score of the time shift
        between the signals, is 1 by construction once the shift is fit (ISO/TS 18571 rates
        signals on their common time origin).
    note : str
        Dotted attribute path of the text that says why the value is None, when the family
        can leave it so (a mode the data do not determine); empty: none.
    """

    family: str
    attribute: str
    criterion: Criterion | None = None
    per_run: bool = True
    phase: bool = False
    note: str = ""

    def read(self, result: Any, attribute: str | None = None) -> Any:
        """This metric's value (or the attribute at another dotted path) in a family result;
        None where the path meets None."""
        value = result
        for name in (self.attribute if attribute is None else attribute).split("."):
            if value is None:
                return None
            value = getattr(value, name)
        return value.item() if isinstance(value, np.generic) else value


_MS2 = "m/s^2"


def _metric(
    column: str, family: str, attribute: str, label: str, unit: str = "", **kw: Any
) -> Metric:
    return Metric(column=column, family=family, attribute=attribute, label=label, unit=unit, **kw)


_COMFORT = {"summary": True, "per_run": False, "optional": True}


def _mode_metrics(key: str, name: str) -> tuple[Metric, ...]:
    """The identified frequency and damping ratio of one mode on each side, and the errors
    (S - M)/M, each with a criterion (shown in the run's table of modes, not per run)."""
    metrics = [
        _metric(
            f"{key}_{quantity}_{side}{suffix}",
            "modes",
            f"{key}.{side}.{attribute}",
            f"{name} {symbol} {side}",
            unit,
            note=f"{key}.{side}.note",
            per_run=False,
        )
        for quantity, attribute, symbol, unit, suffix in (
            ("frequency", "frequency_hz", "f_n", "Hz", "_hz"),
            ("damping", "damping_ratio", "ζ", "", ""),
        )
        for side in ("measured", "simulated")
    ]
    metrics += [
        _metric(
            f"{key}_{quantity}_error",
            "modes",
            f"{key}.{quantity}_error",
            f"{name} {symbol} error (S − M)/M",
            note=f"{key}.note",
            per_run=False,
            criterion=Criterion(
                key=f"{key}_{quantity}_error_max",
                op="<=",
                absolute=True,
                label=f"|{name} {quantity} error|",
                at_most=1.0,
            ),
        )
        for quantity, symbol in (("frequency", "f_n"), ("damping", "ζ"))
    ]
    return tuple(metrics)


METRICS: tuple[Metric, ...] = (
    _metric(
        "measured_peak", "peak", "measured_peak", "measured peak", _MS2,
        summary=True, compared=True,
    ),
    _metric(
        "simulated_peak", "peak", "simulated_peak", "simulated peak", _MS2,
        summary=True, compared=True,
    ),
    _metric("peak_error_abs", "peak", "absolute_error", "peak error S − M", _MS2, compared=True),
    _metric(
        "peak_error_rel", "peak", "relative_error", "peak error (S − M)/M", summary=True,
        criterion=Criterion(
            key="peak_error_max", op="<=", label="|peak error|", absolute=True, at_most=1.0
        ),
    ),
    _metric("peak_time_diff_s", "peak", "time_difference_s", "peak time lag", "s", phase=True),
    _metric("rmse", "errors", "rmse", "RMSE", _MS2, compared=True),
    _metric("nrmse", "errors", "nrmse", "NRMSE"),
    _metric(
        "correlation", "errors", "correlation", "correlation r",
        criterion=Criterion(key="correlation_min", op=">=", label="correlation", at_most=1.0),
    ),
    _metric("theil_u", "errors", "theil_u", "Theil's U"),
    _metric(
        "iso18571", "iso18571", "overall", "ISO 18571 rating R", summary=True, phase=True,
        criterion=Criterion(key="iso18571_min", op=">=", label="ISO 18571 rating", at_most=1.0),
    ),
    _metric("iso18571_grade", "iso18571", "grade", "grade", text=True, summary=True, phase=True),
    _metric("iso18571_corridor", "iso18571", "corridor", "ISO 18571 corridor Z"),
    _metric("iso18571_phase", "iso18571", "phase", "ISO 18571 phase E_P", phase=True),
    _metric("iso18571_magnitude", "iso18571", "magnitude", "ISO 18571 magnitude E_M"),
    _metric("iso18571_slope", "iso18571", "slope", "ISO 18571 slope E_S"),
    _metric("iso18571_shift_s", "iso18571", "shift_s", "ISO 18571 phase shift", "s", phase=True),
    _metric("sprague_geers_m", "sprague_geers", "magnitude", "Sprague–Geers M"),
    _metric("sprague_geers_p", "sprague_geers", "phase", "Sprague–Geers P", phase=True),
    _metric(
        "sprague_geers_c", "sprague_geers", "comprehensive", "Sprague–Geers C", summary=True,
        criterion=Criterion(
            key="sprague_geers_max", op="<=", label="Sprague–Geers C", at_most=1.0
        ),
    ),
    _metric("russell_m", "russell", "magnitude", "Russell RM"),
    _metric("russell_p", "russell", "phase", "Russell RP", phase=True),
    _metric(
        "russell_c", "russell", "comprehensive", "Russell RC",
        criterion=Criterion(key="russell_max", op="<=", label="Russell RC", at_most=1.0),
    ),
    *(
        _metric(f"{q}_{side}", "comfort", f"{side}.{q}", f"{name} {side}", unit, **_COMFORT)
        for q, name, unit in (("a_w", "a_w", _MS2), ("vdv", "VDV", "m/s^1.75"))
        for side in ("measured", "simulated")
    ),
    _metric(
        "a_w_exposure", "comfort", "exposure.a_w", "a_w exposure", _MS2,
        note="exposure_note", per_run=False,
    ),
    _metric(
        "vdv_exposure", "comfort", "exposure.vdv", "VDV exposure", "m/s^1.75",
        note="exposure_note", per_run=False,
    ),
    *_mode_metrics("body", "body mode"),
    *_mode_metrics("wheel_hop", "wheel hop"),
)  # fmt: skip
"""Every metric, in the order of the results table."""

ACCEPTANCE_KEYS: tuple[str, ...] = tuple(m.criterion.key for m in METRICS if m.criterion)
"""The keys a manifest's ``[acceptance]`` table may hold, one per metric with a criterion."""


def criterion(key: str) -> tuple[Metric, Criterion]:
    """The metric and criterion of an ``[acceptance]`` key (KeyError for an unknown one)."""
    for metric in METRICS:
        if metric.criterion is not None and metric.criterion.key == key:
            return metric, metric.criterion
    raise KeyError(key)


@dataclass(frozen=True, kw_only=True, eq=False)
class MetricResults:
    """Every family's result on one aligned pair, and the value of each metric.

    Attributes
    ----------
    results : mapping
        Family name → its result; None for an optional family that could not be computed.
    values : mapping
        Metric column → its value (None where its family is missing, for a phase metric
        that was not assessed, or where the family could not give it), for every metric of
        :data:`METRICS`.
    phase_assessed : bool
        As :attr:`MetricInput.phase_assessed`.
    notes : mapping
        Metric column → why its value is None, for each such metric whose reason is known.
    """

    results: Mapping[str, Any]
    values: Mapping[str, Any]
    phase_assessed: bool = True
    notes: Mapping[str, str] = field(default_factory=dict)

    def __getitem__(self, column: str) -> Any:
        return self.values[column]


def evaluate_metrics(pair: MetricInput) -> tuple[MetricResults, tuple[str, ...]]:
    """Compute every family of :data:`FAMILIES` on ``pair`` and read every metric.

    Returns
    -------
    MetricResults, tuple of str
        The results, and a warning per optional family that could not be computed.

    Raises
    ------
    ValidateError
        When a required family fails (a constant window, too few samples, ...).
    """
    results: dict[str, Any] = {}
    warnings: list[str] = []
    failed: dict[str, str] = {}
    for family in FAMILIES:
        try:
            results[family.name] = family.compute(pair)
        except ValidateError as exc:
            if family.required:
                raise
            results[family.name] = None
            failed[family.name] = f"{family.title} not evaluated: {exc}"
            warnings.append(failed[family.name])
    values: dict[str, Any] = {}
    notes: dict[str, str] = {}
    for m in METRICS:
        result = results[m.family]
        if m.phase and not pair.phase_assessed:
            values[m.column], notes[m.column] = None, NOT_ASSESSED
        elif result is None:
            values[m.column], notes[m.column] = None, failed[m.family]
        else:
            values[m.column] = m.read(result)
            if values[m.column] is None and m.note:
                notes[m.column] = str(m.read(result, m.note) or "")
    metrics = MetricResults(
        results=results, values=values, phase_assessed=pair.phase_assessed, notes=notes
    )
    return metrics, tuple(warnings)


def failed_criteria(
    values: Mapping[str, Any],
    acceptance: Mapping[str, float],
    notes: Mapping[str, str] | None = None,
) -> tuple[str, ...]:
    """The criteria of ``acceptance`` (``[acceptance]`` key → limit) that ``values`` fail.

    A criterion whose metric has no value (its family failed, the data did not determine
    it) fails: a verdict is never given on a metric that was not computed. ``notes``
    (:attr:`MetricResults.notes`) adds why to the failure.
    """
    failures = []
    for key, limit in acceptance.items():
        metric, crit = criterion(key)
        value = values.get(metric.column)
        if value is None:
            why = (notes or {}).get(metric.column, "")
            failures.append(
                f"{crit.label} not computed{f': {why}' if why else ''} "
                f"(criterion {crit.op} {limit:g})"
            )
        elif not crit.passes(float(value), limit):
            failures.append(crit.failure(float(value), limit))
    return tuple(failures)


def _check_table() -> None:
    """Import-time consistency: unique columns and keys, every family known."""
    names = {f.name for f in FAMILIES}
    columns = [m.column for m in METRICS]
    if len(set(columns)) != len(columns) or len(set(ACCEPTANCE_KEYS)) != len(ACCEPTANCE_KEYS):
        raise ProcessingError("the metric table repeats a column or an acceptance key")
    unknown = {m.family for m in METRICS} - names
    if unknown:
        raise ProcessingError(f"metrics of unknown families: {sorted(unknown)}")


_check_table()
