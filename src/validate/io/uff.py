"""Universal File Format dataset 58 (ASCII) and 58b (binary), read through pyuff.

pyuff does the parsing; this module checks what it returns against the file (point counts,
spacing, data type), repairs the defects real files carry, and turns pyuff's generic
exceptions into :class:`~validate.errors.FormatError` messages that name the file and the
dataset.

Record layout of dataset 58 (after the ``-1`` / ``58`` lines): records 1-5 are ID lines (id3
usually the date); record 6 function type (1 = time response), response node and direction;
record 7 ordinate data type (2 real single, 4 real double, 5/6 complex), number of points,
even spacing flag, abscissa minimum and increment; records 8-11 the abscissa, ordinate,
ordinate-denominator and z-axis specific data type (12 acceleration, 17 time), unit
exponents, axis label and units label; then the data. A dataset 58 without a units label is
in SI, or in the units of the dataset 164 before it (its length and force factors: SI = value /
factor, ``mm (milli-newton)`` gives 1000 and 1000).
"""

from __future__ import annotations

import contextlib
import math
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from validate.errors import FormatError
from validate.io._common import convert_to_si, round_sample_rate
from validate.io.raw_bytes import open_binary, read_otherwise
from validate.io.raw_bytes import size as raw_size
from validate.io.timed import TimedColumn, TimedTable
from validate.io.timestamps import time_format
from validate.limits import (
    check_duration,
    check_fits_file,
    check_sample_rate,
    check_samples,
    check_start_time,
)
from validate.signal import Signal
from validate.units import to_si

__all__ = ["NAME", "OPTIONS", "VERSION", "read", "read_timed", "sniff", "write"]

NAME = "uff"
VERSION = f"1.3+pyuff{metadata.version('pyuff')}"
"""1.1: a negative response direction turns the data to the positive axis (was stored as
written: an accelerometer declared -Z read the bump upside down). 1.2: a run's start and end
count from the file's first sample on every dataset (was: from each dataset's own). 1.3: a
speed of 0 between moving readings is a dropout (:func:`validate.speed_track.zero_dropouts`);
the pauses of an uneven abscissa that resampling fills in are kept (``filled_gaps``)."""
OPTIONS: frozenset[str] = frozenset()
"""Keyword options of :func:`read` (none: the file gives its units);
:func:`validate.io.read` refuses others."""

_SPECIFIC_DATA_TYPE = {
    0: "unknown",
    1: "general",
    2: "stress",
    3: "strain",
    5: "temperature",
    6: "heat flux",
    8: "displacement",
    9: "reaction force",
    11: "velocity",
    12: "acceleration",
    13: "excitation force",
    15: "pressure",
    17: "time",
}
_DEFAULT_UNIT = {
    "acceleration": "m/s^2",
    "velocity": "m/s",
    "displacement": "m",
    "pressure": "Pa",
    "reaction force": "N",
    "excitation force": "N",
}
_NONE = {"", "NONE", "none"}


def sniff(head: bytes) -> bool:
    """Return True when ``head`` starts like a UFF file: a ``-1`` line, then a dataset number."""
    lines = head.lstrip(b"\r\n").splitlines()
    if len(lines) < 2 or lines[0].strip() != b"-1":
        return False
    number = lines[1][:6].strip()
    return number.isdigit()


def _truncated(path: Path) -> bool:
    """True when the file does not end with a ``-1`` delimiter (it stops inside a dataset)."""
    with open_binary(path) as fh:
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        fh.seek(max(0, size - 256))
        tail = fh.read()
    return not tail.rstrip().endswith(b"    -1")  # pyuff's delimiter: -1 in columns 5-6


def _after_last_set(path: Path, uff: Any) -> bytes:
    """What follows the closing ``-1`` of the last dataset pyuff found (whitespace when whole).

    pyuff pairs the ``-1`` delimiters; a file cut just after the opening ``-1`` of a further
    dataset (or after a part of it that holds no ``-1``) leaves that part unpaired.
    """
    end = int(uff._block_ind[-1][1]) + 1 + len(b"    -1")
    with open_binary(path) as fh:
        fh.seek(end)
        return fh.read().strip()


def _units_label(path: Path, uff: Any, index: int, fallback: str) -> str:
    """Return record 9's units label decoded as UTF-8, or cp1252 where UTF-8 fails.

    pyuff decodes headers as UTF-8 with replacement characters, which loses ``m/s²`` written
    in cp1252; reread the raw record in that case.
    """
    if "\ufffd" not in fallback:
        return fallback.strip()
    try:
        start = int(uff._block_ind[index][0])
        with open_binary(path) as fh:
            fh.seek(start)
            raw_lines = fh.read(2048).splitlines()
        record = raw_lines[10]
    except Exception:
        return fallback.replace("\ufffd", "").strip()
    for encoding in ("utf-8", "cp1252"):
        try:
            text = record.decode(encoding)
        except UnicodeDecodeError:
            continue
        return text[46:].strip() or text.split()[-1]
    return fallback.replace("\ufffd", "").strip()


_RECORDS = (  # file line in the block -> (record name, field widths, mandatory integer fields)
    (7, "record 6", (5, 10, 5, 10, 11, 10, 4, 11, 10, 4), (0, 1)),
    (8, "record 7", (10, 10, 10, 13, 13, 13), (0, 1, 2)),
    (9, "record 8", (10, 5, 5, 5), (0, 1, 2, 3)),
    (10, "record 9", (10, 5, 5, 5), (0, 1, 2, 3)),
    (11, "record 10", (10, 5, 5, 5), (0, 1, 2, 3)),
    (12, "record 11", (10, 5, 5, 5), (0, 1, 2, 3)),
)


def _diagnose(path: Path, uff: Any, index: int) -> str | None:
    """Name the record or data line of a dataset 58 that pyuff could not parse, if found.

    Returns ``"line N (record 7): field 5 '9.76562e-0u' is not a number"`` or None.
    """
    try:
        start, end = (int(v) for v in uff._block_ind[index])
        with open_binary(path) as fh:
            before = fh.read(start).count(b"\n")
            block = fh.read(end - start + 1)
    except Exception:  # pragma: no cover - pyuff found the block a moment ago
        return None
    lines = block.splitlines()
    if len(lines) < 13:
        return f"the header ends after {len(lines)} lines; records 1-11 need 13"
    binary = lines[1][6:7].lower() == b"b"
    checks = [(1, "the 58b line", (6, 1, 6, 6, 12, 12), (2, 3, 4, 5))] if binary else []
    for offset, record, widths, integers in [*checks, *_RECORDS]:
        text = lines[offset].decode("latin-1").ljust(80)
        bounds = np.cumsum((0, *widths))
        for k in range(len(widths)):
            cell = text[bounds[k] : bounds[k + 1]].strip(" ")
            try:
                if k in integers:
                    int(cell)
                elif record == "record 7":
                    float(cell)
            except ValueError:
                return (
                    f"line {before + offset + 1} ({record}): field {k + 1} {cell!r} is not "
                    f"{'an integer' if k in integers else 'a number'}"
                )
    cell = lines[8][:10].decode("latin-1")
    ord_type = int(cell) if cell.strip().isdigit() and cell.strip().isascii() else None
    if ord_type not in (2, 4, 5, 6):
        return (
            f"line {before + 9} (record 7): ordinate data type {cell.strip()!r} is not 2 (real "
            "single) or 4 (real double)"
        )
    if binary:
        return None
    width = 13 if ord_type == 2 else 20
    for offset in range(13, len(lines)):
        text = lines[offset].decode("latin-1")
        for k in range(len(text) // width):
            cell = text[k * width : (k + 1) * width]
            if cell.strip() == "" and offset == len(lines) - 1:
                continue
            try:
                float(cell)
            except ValueError:
                return f"line {before + offset + 1} (data): {cell.strip()[:40]!r} is not a number"
    return None


_BYTES_PER_POINT = {  # (binary, ordinate data type) -> fewest bytes one point takes
    (False, 2): 13,  # 6E13.5
    (False, 4): 20,  # 4E20.12
    (True, 2): 4,
    (True, 4): 8,
}


def _check_point_count(path: Path, uff: Any, index: int) -> None:
    """Record 7's point count against the limits and the dataset's size, before pyuff parses it.

    Reads record 7 from the raw block; a record that cannot be read is left to pyuff (and
    :func:`_diagnose`).

    Raises
    ------
    FormatError
        When the count exceeds :data:`validate.limits.MAX_SAMPLES` or needs more bytes than
        the dataset holds (``count x 13`` for ASCII single precision, ``x 20`` double, ``x 4``
        or ``x 8`` binary).
    """
    try:
        start, end = (int(v) for v in uff._block_ind[index])
        with open_binary(path) as fh:
            fh.seek(start)
            head = fh.read(min(end - start + 1, 4096)).splitlines()
        binary = head[1][6:7].lower() == b"b"
        ord_type = int(head[8][:10])
        declared = int(head[8][10:20])
    except (OSError, IndexError, ValueError):
        return
    per_point = _BYTES_PER_POINT.get((binary, {5: 2, 6: 4}.get(ord_type, ord_type)))
    if per_point is None or declared < 0:
        return  # refused with its own message after parsing
    where = f"{path}: dataset {index + 1} (type 58): record 7"
    check_samples(declared, "the point count", where, error=FormatError)
    check_fits_file(
        declared,
        end - start + 1,
        "the point count",
        where,
        error=FormatError,
        bytes_per_value=per_point,
    )


def _label(value: object) -> str:
    text = str(value or "").strip()
    return "" if text in _NONE else text


def read(path: str | os.PathLike[str], **options: object) -> list[Signal]:
    """Read every real time-response dataset 58/58b of a UFF file.

    Parameters
    ----------
    path : path-like
        The file (``.uff``, ``.unv``).
    **options
        Not used.

    Returns
    -------
    list of Signal
        One signal per dataset 58 holding a real, evenly spaced function; other datasets
        (geometry 15, 2411, 2412, ...) are skipped. ``meta`` holds the ID lines, node and
        direction, data type, the units label as written and the conversion to SI.

    Raises
    ------
    FormatError
        When pyuff cannot parse the file or a dataset, a dataset is complex, a point count in
        record 7 does not match the data present (a truncated file), the spacing is uneven or
        the increment is not positive, or the file holds no time signal at all.

    Notes
    -----
    Real-world defects handled: an extra CRLF between a binary block and its ``-1`` (pyuff
    drops the stray bytes; the point count is checked), a partly filled last data line, blank
    ID lines, increments rounded by the ``E13.5`` field (:func:`round_sample_rate`: an
    increment written ``1.52588E-05`` gives 65536 Hz), units labels in UTF-8 or cp1252.
    """
    del options  # validate.io.read refuses every option OPTIONS does not list
    path = Path(path)
    signals = [_to_signal(path, found) for found in _datasets(path)]
    return signals


def read_timed(path: str | os.PathLike[str]) -> TimedTable | None:
    """The time-response datasets of a UFF file on their common abscissa, when one of them is
    unevenly spaced (record 7 spacing 0, explicit abscissa values); None when all are even.

    Returns
    -------
    TimedTable or None
        ``time`` the abscissa values (s, as written), one column per dataset (``number`` the
        dataset), samples in SI; rows are points (``"point 1"`` is the first). Evenly spaced
        datasets take part when their abscissa is the same as the uneven one's.

    Raises
    ------
    FormatError
        As :func:`read` (but for the uneven spacing), and when the datasets lie on different
        abscissae (naming the first two).
    """
    path = Path(path)
    found = list(_datasets(path))
    uneven = [d for d in found if d.x is not None and not d.nearly_even]
    if not uneven:
        return None
    ref = uneven[0]
    assert ref.x is not None
    step = float(np.median(np.diff(ref.x)))
    columns = []
    for d in found:
        x = d.x if d.x is not None else d.t0 + np.arange(d.data.size) / d.fs
        if x.size != ref.x.size or np.max(np.abs(x - ref.x)) > 1e-6 * step:
            msg = (
                f"{path}: datasets {ref.number} and {d.number} lie on different time axes "
                f"({ref.x.size} points from {ref.x[0]:g} s, {x.size} points from "
                f"{x[0]:g} s); resample needs one abscissa for the whole file"
            )
            raise FormatError(msg)
        columns.append(
            TimedColumn(
                name=d.name,
                number=d.number,
                data=d.data,
                unit=d.unit,
                quantity=d.quantity,
                meta=d.meta,
            )
        )
    return TimedTable(
        path=path,
        time=ref.x,
        origin=0.0,
        time_format=time_format("s"),
        time_name="abscissa",
        columns=tuple(columns),
        meta={"abscissa_spacing": 0, "uneven_datasets": [d.number for d in uneven]},
        first_line=1,
        row_name="point",
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class _Dataset:
    """A checked time-response dataset 58: samples in SI, its abscissa, what to record."""

    number: int
    data: np.ndarray
    t0: float
    fs: float
    increment: float  # as written (even), or the mean step
    x: np.ndarray | None  # explicit abscissa values (spacing 0), else None
    nearly_even: bool  # explicit values within 1e-3 of their mean step: read as even
    worst_step: int  # the step farthest from the mean (for the uneven message)
    name: str
    unit: str
    quantity: str
    meta: dict[str, object]


def _to_signal(path: Path, found: _Dataset) -> Signal:
    if found.x is not None and not found.nearly_even:
        steps = np.diff(found.x)
        row = found.worst_step
        msg = (
            f"{path}: dataset {found.number} (type 58): uneven abscissa: step {row + 1} is "
            f"{steps[row]:g} s, the mean is {found.increment:g} s; irregular time stamps "
            "need resample = FS (Hz) in the run (--resample FS)"
        )
        raise FormatError(msg)
    return Signal(
        data=found.data,
        fs=found.fs,
        t0=found.t0,
        name=found.name,
        unit=found.unit,
        quantity=found.quantity,
        source=str(path),
        meta=found.meta,
    )


def _datasets(path: Path) -> Iterator[_Dataset]:
    """Every real time-response dataset 58 of the file, checked (see :func:`read`)."""
    if raw_size(path) == 0:
        msg = f"{path}: the file is empty"
        raise FormatError(msg)
    with open_binary(path) as fh:
        head = fh.read(4096)
    if not sniff(head):  # format = "uff" forced on another file
        msg = f"{path}: not a UFF file: it does not begin with a -1 line and a dataset number"
        raise FormatError(msg)
    try:
        import pyuff  # here, not at the top: sniffing (validate status) needs no parser

        read_otherwise(path)  # pyuff opens the file itself
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:
        msg = f"{path}: not a readable UFF file ({exc})"
        raise FormatError(msg) from None
    if _truncated(path):
        msg = (
            f"{path}: the file ends inside dataset {len(types) + 1} (no closing -1): "
            "it is truncated"
        )
        raise FormatError(msg)
    if not types:
        msg = f"{path}: no UFF dataset found (no -1 delimited blocks)"
        raise FormatError(msg)
    if _after_last_set(path, uff):
        msg = (
            f"{path}: the file ends inside dataset {len(types) + 1} (after the closing -1 of "
            f"dataset {len(types)}, an unclosed block): it is truncated"
        )
        raise FormatError(msg)
    count = 0
    units: _Units | None = None  # the last dataset 164 before a 58: its units
    for index, set_type in enumerate(types):
        if set_type == 164:
            units = _units(path, uff, index)
        if set_type != 58:
            continue
        _check_point_count(path, uff, index)
        try:
            # pyuff computes the abscissa min + k * increment: a huge header value overflows
            # there (a RuntimeWarning); the values are checked against the limits below
            with np.errstate(over="ignore", invalid="ignore"):
                dset = uff.read_sets(index)
        except Exception as exc:
            place = _diagnose(path, uff, index) or f"pyuff cannot parse it ({exc})"
            msg = f"{path}: dataset {index + 1} (type 58): {place}"
            raise FormatError(msg) from None
        if not isinstance(dset, dict) or "data" not in dset:
            msg = f"{path}: dataset {index + 1} (type 58): pyuff returned no data"
            raise FormatError(msg)
        found = _dataset(path, uff, index, dset, units)
        if found is not None:
            count += 1
            yield found
    if not count:
        kinds = ", ".join(str(t) for t in sorted(set(types)))
        msg = (
            f"{path}: no time signal (dataset 58, function type 1) in the file; "
            f"found datasets {kinds}"
        )
        raise FormatError(msg)


@dataclass(frozen=True)
class _Units:
    """A dataset 164: the file's units, and the factors that convert them to SI (SI = value /
    factor, by the standard's definition of the dataset)."""

    description: str
    length: float
    force: float


_UNIT_FACTOR = {  # quantity -> (length exponent, force exponent) of its unit
    "acceleration": (1, 0),
    "velocity": (1, 0),
    "displacement": (1, 0),
    "reaction force": (0, 1),
    "excitation force": (0, 1),
    "pressure": (-2, 1),
}


def _units(path: Path, uff: Any, index: int) -> _Units:
    try:
        doc = uff.read_sets(index)
        units = _Units(
            description=_label(doc.get("units_description")),
            length=float(doc["length"]),
            force=float(doc["force"]),
        )
    except Exception:
        msg = f"{path}: dataset {index + 1} (type 164, units): pyuff cannot read its factors"
        raise FormatError(msg) from None
    for name, factor in (("length", units.length), ("force", units.force)):
        if not (math.isfinite(factor) and factor > 0):
            msg = f"{path}: dataset {index + 1} (type 164, units): {name} factor {factor!r}"
            raise FormatError(msg + " is not a positive number")
    return units


def _dataset(
    path: Path, uff: Any, index: int, dset: dict[str, Any], units: _Units | None = None
) -> _Dataset | None:
    where = f"{path}: dataset {index + 1} (type 58)"
    ord_type = int(dset.get("ord_data_type", 0))
    if ord_type in (5, 6) or np.iscomplexobj(dset["data"]):
        msg = (
            f"{where}: holds complex data (ordinate data type {ord_type}); only real "
            "time histories can be validated"
        )
        raise FormatError(msg)
    if ord_type not in (2, 4):
        msg = (
            f"{where}: record 7 ordinate data type {ord_type} is not 2 (real single) "
            "or 4 (real double)"
        )
        raise FormatError(msg)
    func_type = int(dset.get("func_type", 0))
    abscissa_type = int(dset.get("abscissa_spec_data_type", 0))
    if func_type not in (0, 1) or abscissa_type not in (0, 17):
        return None
    data = np.asarray(dset["data"], dtype=np.float64)
    declared = int(dset.get("num_pts", -1))
    if data.size != declared:
        kind = "truncated" if data.size < declared else "more data than declared"
        msg = f"{where}: record 7 declares {declared} points, the data holds {data.size} ({kind})"
        raise FormatError(msg)
    if declared <= 0:
        msg = f"{where}: record 7 declares {declared} points"
        raise FormatError(msg)
    if not np.all(np.isfinite(data)):
        bad = int(np.flatnonzero(~np.isfinite(data))[0])
        msg = f"{where}: sample {bad} is {float(data[bad])}; samples must be finite"
        raise FormatError(msg)
    if dset.get("binary"):
        _check_58b_header(where, dset, declared, ord_type)
    even = int(dset.get("abscissa_spacing", 1))
    if even not in (0, 1):
        msg = f"{where}: record 7 abscissa spacing must be 0 (uneven) or 1 (even), found {even}"
        raise FormatError(msg)
    x = None
    nearly_even, worst = True, 0
    if even == 1:
        increment = float(dset.get("abscissa_inc", 0.0))
        t0 = float(dset.get("abscissa_min", 0.0))
    else:
        x = np.asarray(dset.get("x"), dtype=np.float64)
        if x.size != declared:
            msg = f"{where}: record 7 declares {declared} points, the abscissa holds {x.size}"
            raise FormatError(msg)
        if not np.all(np.isfinite(x)):
            msg = f"{where}: the abscissa (time) values must be finite"
            raise FormatError(msg)
        with np.errstate(over="ignore", invalid="ignore"):
            steps = np.diff(x)
            increment = float(np.mean(steps)) if steps.size else 0.0
        if not (np.all(np.isfinite(steps)) and math.isfinite(increment)):
            msg = f"{where}: the abscissa steps overflow (time from {x[0]:g} to {x[-1]:g} s)"
            raise FormatError(msg)
        if steps.size:
            worst = int(np.argmax(np.abs(steps - increment)))
            nearly_even = bool(abs(steps[worst] - increment) <= 1e-3 * abs(increment))
        t0 = float(x[0]) if x.size else 0.0
    if not math.isfinite(increment) or increment <= 0:
        msg = f"{where}: record 7 abscissa increment must be > 0, found {increment!r}"
        raise FormatError(msg)
    if not math.isfinite(t0):
        msg = f"{where}: record 7 abscissa minimum (start time) must be finite, found {t0!r}"
        raise FormatError(msg)
    check_start_time(t0, "record 7 abscissa minimum (start time)", where, error=FormatError)
    # record 7 stores the increment as text (E13.5) even in 58b files
    with np.errstate(over="ignore"):
        fs = round_sample_rate(1.0 / increment)
    if not math.isfinite(fs):
        msg = f"{where}: record 7 abscissa increment {increment:g} s gives no finite rate"
        raise FormatError(msg)
    check_sample_rate(
        fs,
        f"the sampling rate from the abscissa increment {increment:g} s",
        where,
        error=FormatError,
    )
    check_duration(declared / fs, f"{declared} points at {fs:g} Hz", where, error=FormatError)
    if x is not None and not nearly_even:
        span = float(x[-1] - x[0])
        check_duration(span, "the abscissa (time) values", where, error=FormatError)
    units_label = _units_label(path, uff, index, str(dset.get("ordinate_axis_units_lab", "")))
    units_label = "" if units_label in _NONE else units_label
    quantity = _SPECIFIC_DATA_TYPE.get(int(dset.get("ordinate_spec_data_type", 0)), "unknown")
    unit = units_label or _DEFAULT_UNIT.get(quantity, "")
    conversion = to_si(unit)
    source = "units label" if units_label else "specific data type (SI assumed)"
    scale = conversion.scale
    declared = units is not None and (units.length, units.force) != (1.0, 1.0)
    if not units_label and declared and quantity in _UNIT_FACTOR:
        # no label: the data is in the units dataset 164 declares (was: taken as SI, a file
        # in mm read 1000 times too large)
        assert units is not None
        length, force = _UNIT_FACTOR[quantity]
        scale = scale / (units.length**length * units.force**force)
        source = f"specific data type, in the units of dataset 164 ({units.description!r})"
    if scale != 1.0:
        data = convert_to_si(data, scale, 0.0, where)
    node = int(dset.get("rsp_node", 0))
    direction = int(dset.get("rsp_dir", 0))
    name = _label(dset.get("id1")) or f"node {node} dir {direction:+d}"
    if direction < 0:  # record 6: measured along the negative axis; the model's is positive
        data = -data
    meta: dict[str, object] = {
        "format": NAME,
        "dataset": index + 1,
        "binary": bool(dset.get("binary", 0)),
        "ord_data_type": ord_type,
        "original_unit": units_label or None,
        "unit_source": source,
        "conversion": {"scale": scale, "offset": 0.0},
        "ids": [_label(dset.get(f"id{i}")) for i in range(1, 6)],
        "date": _label(dset.get("id3")),
        "rsp_node": node,
        "rsp_dir": direction,
        "sign": -1.0 if direction < 0 else 1.0,  # applied: the data are along +|rsp_dir|
        "func_type": func_type,
        "abscissa_inc_written": increment,
        "ordinate_axis_lab": _label(dset.get("ordinate_axis_lab")),
    }
    if dset.get("binary"):
        meta["byte_ordering"] = int(dset.get("byte_ordering", 0) or 0)
    if conversion.quantity != "unknown":
        quantity = conversion.quantity
    return _Dataset(
        number=index + 1,
        data=data,
        t0=t0,
        fs=fs,
        increment=increment,
        x=x,
        nearly_even=nearly_even,
        worst_step=worst,
        name=name,
        unit=conversion.si,
        quantity=quantity,
        meta=meta,
    )


def _check_58b_header(where: str, dset: dict[str, Any], declared: int, ord_type: int) -> None:
    """The ``58b`` line's byte order, float format and byte count against record 7.

    pyuff reads the binary block whatever these fields say (any byte order but 1 as big
    endian, the byte count ignored); a corrupted field must not pass as a plausible signal.
    """
    order = dset.get("byte_ordering")
    if order not in (1, 2):
        msg = f"{where}: 58b byte ordering must be 1 (little endian) or 2 (big), found {order}"
        raise FormatError(msg)
    fp_format = dset.get("fp_format")
    if fp_format != 2:
        msg = f"{where}: 58b floating-point format must be 2 (IEEE 754), found {fp_format}"
        raise FormatError(msg)
    uneven = int(dset.get("abscissa_spacing", 1)) == 0
    per_value = 4 if ord_type == 2 else 8
    expected = declared * (2 if uneven else 1) * per_value
    n_bytes = dset.get("n_bytes")
    # pyuff's writer declares only the ordinate's bytes for an uneven abscissa (and writes
    # both): accepted, as the point counts of both are checked after parsing
    if n_bytes != expected and not (uneven and n_bytes == declared * per_value):
        msg = (
            f"{where}: the 58b line declares {n_bytes} bytes, record 7's {declared} points "
            f"of type {ord_type} need {expected}"
        )
        raise FormatError(msg)


def write(
    path: str | os.PathLike[str],
    signals: list[Signal],
    *,
    binary: bool = False,
    double: bool = True,
    unit: str = "m/s2",
) -> None:
    """Write signals (SI) as UFF datasets 58 (ASCII) or 58b (binary) with pyuff's writer.

    Parameters
    ----------
    path : path-like
        The file to write (replaced).
    signals : list of Signal
        One dataset per signal; samples are written divided by the scale of ``unit``.
    binary : bool
        Write 58b. pyuff writes 58b in the machine's byte order and always in double
        precision, whatever the declared type, so ``binary=True`` requires ``double=True``.
    double : bool
        Double (``4E20.12``) or single (``6E13.5``) precision ASCII.
    unit : str
        The units label of record 9.
    """
    import pyuff

    if binary and not double:
        msg = f"{path}: pyuff writes 58b only in double precision"
        raise FormatError(msg)
    scale = to_si(unit).scale
    target = Path(path)
    with contextlib.suppress(FileNotFoundError):
        target.unlink()  # pyuff's 'overwrite' mode loses the 58b header; append to a new file
    sets = []
    for k, signal in enumerate(signals, start=1):
        sets.append(
            pyuff.prepare_58(
                binary=int(binary),
                id1=signal.name or f"channel {k}",
                id2="NONE",
                id3="NONE",
                id4="NONE",
                id5="NONE",
                func_type=1,
                rsp_node=k,
                rsp_dir=3,
                ref_node=0,
                ref_dir=0,
                ord_data_type=4 if double else 2,
                num_pts=signal.npts,
                abscissa_spacing=1,
                abscissa_min=signal.t0,
                abscissa_inc=1.0 / signal.fs,
                abscissa_spec_data_type=17,
                abscissa_axis_units_lab="s",
                ordinate_spec_data_type=12,
                ordinate_axis_units_lab=unit,
                orddenom_spec_data_type=0,
                z_axis_spec_data_type=0,
                data=np.asarray(signal.data) / scale,
                x=signal.time,
            )
        )
    with warnings.catch_warnings():
        # pyuff's 58b writer leaves a file handle open, which CPython's reference counting
        # closes as the writer returns, inside this filter (no cycle holds it: a collection
        # here, once made to be sure, found nothing, and cost ~0.3 s in a process holding a
        # large heap)
        warnings.simplefilter("ignore", ResourceWarning)
        pyuff.UFF(str(target)).write_sets(sets, mode="add", force_double=double)
