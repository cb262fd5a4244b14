"""OROS NVGate text export (``.txt``): header of ``Key Value`` lines, then columns of samples.

Layout (one block per track, repeated for several tracks)::

    Sampling_frequency 4.09600e+003
    Number_of_tracks 1
    Number_of_points 480000
    Track 1
    Name Input 1
    Unit g
    Coef_A 1.01937e-001
    Coef_B 0.00000e+000
    RangePeak 2.00000e+001
    END_INFO
    BEGIN_DATA
    -0.888088584
    ...

Keys and values are separated by whitespace; lines end in LF or CRLF; numbers may use a
decimal comma. ``Coef_A``/``Coef_B`` relate the file's unit to SI: ``Unit = A * SI + B``, so
``SI = (value - B) / A``. A ``Sampling_frequency`` or ``Number_of_points`` inside a track block
overrides the global one for that track (tracks at a lower rate end earlier; their column is
empty below their last point).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from validate.errors import FormatError
from validate.io._common import clipping_meta, convert_to_si, load_numeric_table, parse_number
from validate.io.raw_bytes import open_text
from validate.io.raw_bytes import size as raw_size
from validate.limits import check_duration, check_fits_file, check_sample_rate, check_samples
from validate.signal import Signal
from validate.units import to_si

__all__ = ["NAME", "OPTIONS", "VERSION", "NVGateHeader", "parse_header", "read", "sniff", "write"]

NAME = "nvgate"
VERSION = "1.2"
"""1.1: a speed track's doubtful conversion (a Coef_A off its unit) is kept with the stored
run, for its warning (was: dropped with the track's samples). 1.2: a speed of 0 between moving
readings is a dropout (:func:`validate.speed_track.zero_dropouts`)."""
OPTIONS: frozenset[str] = frozenset()
"""Keyword options of :func:`read` (none: the file gives units and coefficients);
:func:`validate.io.read` refuses others."""

_NUMERIC_KEYS = {
    "Sampling_frequency",
    "Number_of_tracks",
    "Number_of_points",
    "Coef_A",
    "Coef_B",
    "RangePeak",
}
_MAX_HEADER_LINES = 100_000
_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")
_BOM_LATIN1 = "\ufeff".encode().decode("latin-1")  # a UTF-8 BOM read as latin-1


def sniff(head: bytes) -> bool:
    """Return True when ``head`` (the first bytes of a file) looks like an NVGate text export."""
    try:
        text = head.decode("latin-1").lstrip("\ufeff\r\n\t ")
    except Exception:  # pragma: no cover - latin-1 decodes every byte
        return False
    first = text.split(None, 1)[0] if text.split() else ""
    if first in {"Sampling_frequency", "Number_of_tracks", "Number_of_points"}:
        return True
    return "END_INFO" in text and "Number_of_tracks" in text


@dataclass(frozen=True, kw_only=True)
class TrackHeader:
    """The header fields of one track, as written (numbers parsed)."""

    number: int
    line: int
    fields: dict[str, str | float] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class NVGateHeader:
    """A parsed NVGate header: global fields, one :class:`TrackHeader` per track, and layout."""

    fields: dict[str, str | float]
    tracks: tuple[TrackHeader, ...]
    data_line: int
    """Number of lines before the first data line (the ``BEGIN_DATA`` line included)."""
    decimal_comma: bool


def _decimal_comma(path: Path, first: str, skip: int) -> bool:
    """Whether the data write decimal commas: the first comma or point in them decides, from
    the first data line ``first`` on (the lines after the first ``skip``). Was: the first data
    line alone, so ``0`` (a record at rest) then ``0,0101`` read "'0,0101' is not a number"."""
    for mark in _marks(first):
        return mark == ","
    with open_text(path, encoding="latin-1") as fh:
        for _ in range(skip):
            fh.readline()
        for chunk in iter(lambda: fh.read(1 << 24), ""):
            for mark in _marks(chunk):
                return mark == ","
    return False


def _marks(text: str) -> list[str]:
    """The first decimal mark (comma or point) of ``text``, as a list of none or one."""
    found = [i for i in (text.find(","), text.find(".")) if i >= 0]
    return [text[min(found)]] if found else []


def _value(key: str, raw: str, path: Path, number: int, decimal_comma: bool) -> str | float:
    if key not in _NUMERIC_KEYS:
        return raw
    try:
        return parse_number(raw, decimal_comma=decimal_comma or ("," in raw and "." not in raw))
    except ValueError:
        msg = f"{path}: line {number}: {key} must be a number, found {raw[:40]!r}"
        raise FormatError(msg) from None


def _count(path: Path, where: str, key: str, value: str | float, minimum: int) -> int:
    """A header count (``Number_of_tracks``, ``Number_of_points``): a whole number >= minimum."""
    number = float(value)
    if not (math.isfinite(number) and number == int(number) and minimum <= number < 2**53):
        msg = f"{path}: {where}: {key} must be a whole number >= {minimum}, found {number:g}"
        raise FormatError(msg)
    return int(number)


def parse_header(path: str | os.PathLike[str]) -> NVGateHeader:
    """Parse the header of an NVGate text export up to ``BEGIN_DATA``.

    Raises
    ------
    FormatError
        When ``END_INFO`` or ``BEGIN_DATA`` is missing or repeated, a line is not a
        ``Key Value`` line, a key appears twice in the same block (global or one track), two
        blocks have the same track number, a required key is missing or not a number, or the
        track blocks do not match ``Number_of_tracks``.
    """
    path = Path(path)
    fields: dict[str, str | float] = {}
    tracks: list[TrackHeader] = []
    first_seen: dict[tuple[int, str], int] = {}  # (track number or 0, key) -> line
    end_info = None
    data_line = None
    first_data: str | None = None
    with open_text(path, encoding="latin-1") as fh:
        for number, row in enumerate(fh, start=1):
            text = row.strip()
            if number == 1:
                text = text.removeprefix(_BOM_LATIN1).lstrip("\ufeff")
            if data_line is not None:
                if text:
                    first_data = text
                    break
                continue
            if number > _MAX_HEADER_LINES:
                break
            if not text:
                continue
            if text == "END_INFO":
                if end_info is not None:
                    msg = f"{path}: line {number}: a second END_INFO (the first on line {end_info})"
                    raise FormatError(msg)
                end_info = number
                continue
            if text == "BEGIN_DATA":
                data_line = number
                continue
            if end_info is not None:
                msg = (
                    f"{path}: line {number}: expected BEGIN_DATA after END_INFO, "
                    f"found {text[:40]!r}"
                )
                raise FormatError(msg)
            key, _, raw = (
                text.partition(" ") if " " in text.split("\t")[0] else text.partition("\t")
            )
            key, raw = key.strip(), raw.strip()
            if not _KEY.fullmatch(key) or "\x00" in text:
                msg = (
                    f"{path}: line {number}: not a 'Key Value' header line, found "
                    f"{text[:40]!r} (binary data or stray bytes?)"
                )
                raise FormatError(msg)
            if key == "Track":
                try:
                    track_number = int(raw)
                except ValueError:
                    msg = (
                        f"{path}: line {number}: Track must be followed by its number, "
                        f"found {raw[:40]!r}"
                    )
                    raise FormatError(msg) from None
                if (track_number, "Track") in first_seen:
                    first = first_seen[(track_number, "Track")]
                    msg = (
                        f"{path}: line {number}: Track {track_number} again (first on line {first})"
                    )
                    raise FormatError(msg)
                first_seen[(track_number, "Track")] = number
                tracks.append(TrackHeader(number=track_number, line=number, fields={}))
                continue
            block = (tracks[-1].number, key) if tracks else (0, key)
            if block in first_seen:
                place = f"track {tracks[-1].number}" if tracks else "the global header"
                msg = (
                    f"{path}: line {number}: {key} given twice in {place} (first on line "
                    f"{first_seen[block]}); the header is ambiguous"
                )
                raise FormatError(msg)
            first_seen[block] = number
            value = _value(key, raw, path, number, False)
            (tracks[-1].fields if tracks else fields)[key] = value
    if end_info is None:
        msg = f"{path}: no END_INFO line: the header is incomplete or this is not an NVGate export"
        raise FormatError(msg)
    if data_line is None:
        msg = f"{path}: no BEGIN_DATA line after END_INFO (line {end_info})"
        raise FormatError(msg)
    for key in ("Sampling_frequency", "Number_of_tracks"):
        if key not in fields:
            msg = f"{path}: header has no {key} line"
            raise FormatError(msg)
    line = first_seen[(0, "Number_of_tracks")]
    ntracks = _count(path, f"line {line}", "Number_of_tracks", fields["Number_of_tracks"], 1)
    if not tracks:
        tracks = [TrackHeader(number=1, line=0, fields={})]
    if len(tracks) != ntracks:
        msg = (
            f"{path}: line {line}: Number_of_tracks says {ntracks} but the header has "
            f"{len(tracks)} Track blocks"
        )
        raise FormatError(msg)
    for track in tracks:
        declared = track.fields.get("Number_of_points", fields.get("Number_of_points"))
        if declared is None:
            where = f"track {track.number}" + (f" (line {track.line})" if track.line else "")
            msg = (
                f"{path}: {where}: no Number_of_points in the header: the file cannot be "
                "checked for truncation"
            )
            raise FormatError(msg)
        line = (
            first_seen.get((track.number, "Number_of_points"))
            or first_seen[(0, "Number_of_points")]
        )
        _count(path, f"line {line}: track {track.number}", "Number_of_points", declared, 0)
    decimal_comma = first_data is not None and _decimal_comma(path, first_data, data_line or 0)
    return NVGateHeader(
        fields=fields, tracks=tuple(tracks), data_line=data_line, decimal_comma=decimal_comma
    )


def _track_number(track: TrackHeader, key: str, header: NVGateHeader, path: Path) -> float:
    value = track.fields.get(key, header.fields.get(key))
    if value is None:
        msg = f"{path}: track {track.number} (line {track.line}) has no {key}"
        raise FormatError(msg)
    return float(value)


def read(path: str | os.PathLike[str], **options: object) -> list[Signal]:
    """Read every track of an NVGate text export.

    Parameters
    ----------
    path : path-like
        The export.
    **options
        Not used; accepted so that :func:`validate.io.read` can pass options uniformly.

    Returns
    -------
    list of Signal
        One signal per track, in SI units: ``SI = (value - Coef_B) / Coef_A``. ``meta`` holds
        the original unit, the conversion, every header field, the range peak and the number
        of samples at the range (``clipped_samples``).

    Raises
    ------
    FormatError
        On a malformed header (missing ``END_INFO``, a sample rate that is not > 0, ...), a data
        line with the wrong number of values or a token that is not a finite number (the
        message names the line), or fewer or more points than ``Number_of_points`` declares.
    """
    del options  # validate.io.read refuses every option OPTIONS does not list
    path = Path(path)
    if raw_size(path) == 0:
        msg = f"{path}: the file is empty"
        raise FormatError(msg)
    header = parse_header(path)
    ntracks = len(header.tracks)
    rates = [_track_number(t, "Sampling_frequency", header, path) for t in header.tracks]
    for track, fs in zip(header.tracks, rates, strict=True):
        if not math.isfinite(fs) or fs <= 0:
            msg = f"{path}: track {track.number}: Sampling_frequency must be > 0, found {fs:g}"
            raise FormatError(msg)
        check_sample_rate(
            fs, "Sampling_frequency", f"{path}: track {track.number}", error=FormatError
        )
    counts = [
        int(t.fields.get("Number_of_points", header.fields.get("Number_of_points", 0)))
        for t in header.tracks
    ]  # whole numbers: checked by parse_header
    _check_declared(path, header, counts, rates)
    declared_rows = max(counts)
    values = load_numeric_table(
        path,
        skip=header.data_line,
        ncols=ntracks,
        decimal_comma=header.decimal_comma,
        allow_short=ntracks > 1,
        expected_rows=declared_rows or None,
    )
    signals = []
    for j, (track, fs) in enumerate(zip(header.tracks, rates, strict=True)):
        column = values[:, j]
        present = int(np.count_nonzero(np.isfinite(column)))
        declared = track.fields.get("Number_of_points", header.fields.get("Number_of_points"))
        if declared is not None and int(declared) != present:
            kind = "truncated" if present < int(declared) else "more data than declared"
            msg = (
                f"{path}: track {track.number}: Number_of_points declares {int(declared)} "
                f"points, the data holds {present} ({kind}; last data line "
                f"{header.data_line + values.shape[0]})"
            )
            raise FormatError(msg)
        if present == 0:
            msg = (
                f"{path}: track {track.number}: no data after BEGIN_DATA (line {header.data_line})"
            )
            raise FormatError(msg)
        signals.append(_make_signal(path, header, track, fs, column[:present]))
    return signals


def _check_declared(
    path: Path, header: NVGateHeader, declared: list[int], rates: list[float]
) -> None:
    """The declared point counts against the limits and the file size, before any parsing.

    Each value takes at least :data:`validate.limits.MIN_BYTES_PER_VALUE` bytes, so a count
    the file cannot hold is a corrupt header or a truncated file; the table the parser builds
    (the longest track x the tracks) must stay within :data:`validate.limits.MAX_SAMPLES`.
    """
    size = raw_size(path)
    for track, n, fs in zip(header.tracks, declared, rates, strict=True):
        where = f"{path}: track {track.number}"
        check_fits_file(n, size, "Number_of_points", where, error=FormatError)
        check_duration(n / fs, f"{n} points at {fs:g} Hz", where, error=FormatError)
    if len(declared) > 1:
        check_fits_file(
            sum(declared), size, "Number_of_points of all tracks", str(path), error=FormatError
        )
    check_samples(
        max(declared) * len(declared),
        f"the data table ({max(declared)} rows x {len(declared)} tracks)",
        str(path),
        error=FormatError,
    )


def _make_signal(
    path: Path, header: NVGateHeader, track: TrackHeader, fs: float, raw: np.ndarray
) -> Signal:
    fields = {**header.fields, **track.fields}
    unit = _unit_text(str(fields.get("Unit", "")))
    conversion = to_si(unit)
    coef_a = fields.get("Coef_A")
    coef_b = float(fields.get("Coef_B", 0.0))
    where = f"{path}: track {track.number}"
    if not math.isfinite(coef_b):
        msg = f"{where}: Coef_B must be a finite number, found {coef_b}"
        raise FormatError(msg)
    if coef_a is not None:
        coef_a = float(coef_a)
        if coef_a == 0 or not math.isfinite(coef_a):
            msg = f"{where}: Coef_A must be a non-zero number, found {coef_a}"
            raise FormatError(msg)
        with np.errstate(over="ignore"):
            scale, offset = 1.0 / coef_a, -coef_b / coef_a
        if not (math.isfinite(scale) and math.isfinite(offset)):
            msg = (
                f"{where}: Coef_A {coef_a:g} and Coef_B {coef_b:g} give no finite conversion to SI"
            )
            raise FormatError(msg)
    else:
        scale, offset = conversion.scale, 0.0
    data = np.ascontiguousarray(raw, dtype=np.float64)  # a column of the parsed table
    if scale != 1.0 or offset != 0.0:
        # in place: the column belongs to the table this reader has just parsed
        data = convert_to_si(data, scale, offset, where, inplace=True)
    range_peak = fields.get("RangePeak")
    name = str(fields.get("Name", f"Track {track.number}"))
    meta: dict[str, object] = {
        "format": NAME,
        "track": track.number,
        "original_unit": unit,
        "conversion": {
            "scale": scale,
            "offset": offset,
            "rule": "SI = (value - Coef_B) / Coef_A" if coef_a is not None else "unit table",
        },
        "header": {k: v for k, v in fields.items()},
        "decimal_comma": header.decimal_comma,
    }
    if coef_a is not None and conversion.quantity != "unknown" and conversion.scale != 0:
        expected = 1.0 / conversion.scale
        if abs(coef_a - expected) > 1e-3 * abs(expected):
            meta["conversion_warning"] = (
                f"Coef_A {coef_a:g} differs from 1/{conversion.scale:g} expected for unit "
                f"{unit!r}; the file's own coefficient was used"
            )
            meta["conversion_ratio"] = coef_a / expected
    if range_peak is not None:
        meta["range_peak"] = float(range_peak)
        meta.update(clipping_meta(data, float(range_peak)))
    magnitude = str(fields.get("Magnitude", "")).strip().lower()
    quantity = conversion.quantity if conversion.quantity != "unknown" else (magnitude or "unknown")
    return Signal(
        data=data,
        fs=fs,
        t0=0.0,
        name=name,
        unit=conversion.si,
        quantity=quantity,
        source=str(path),
        meta=meta,
    )


def _unit_text(unit: str) -> str:
    """The unit as written: a UTF-8 unit (``m/s²``) read as latin-1 is decoded back."""
    if unit.isascii():
        return unit
    try:
        return unit.encode("latin-1").decode("utf-8")
    except UnicodeError:
        return unit


def write(
    path: str | os.PathLike[str],
    signals: list[Signal],
    *,
    unit: str = "g",
    coef_a: float | None = None,
    range_peak: float | None = None,
    decimal_comma: bool = False,
    line_end: str = "\n",
    sep: str = "\t",
    digits: int = 9,
) -> None:
    """Write signals (SI) as an NVGate text export, as the analyzer would.

    Parameters
    ----------
    path : path-like
        The file to write.
    signals : list of Signal
        Tracks of equal length and sampling frequency, in SI units.
    unit : str
        Unit written in the file; samples are written as ``Coef_A * SI``.
    coef_a : float, optional
        ``Coef_A``; by default ``1 / scale`` of ``unit`` (``1/9.80665`` for g).
    range_peak : float, optional
        ``RangePeak`` in SI.
    decimal_comma, line_end, sep, digits
        Layout variants: decimal comma, ``"\\r\\n"`` line ends, space separators, the number of
        decimals written.

    Notes
    -----
    Used by the example-campaign generator and the tests; the writer never overwrites a raw
    recording of a campaign (callers choose the path).
    """
    if not signals:
        msg = f"{path}: nothing to write"
        raise FormatError(msg)
    npts, fs = signals[0].npts, signals[0].fs
    if any(s.npts != npts or s.fs != fs for s in signals):
        msg = f"{path}: every track must have the same length and sampling frequency"
        raise FormatError(msg)
    a = coef_a if coef_a is not None else 1.0 / to_si(unit).scale

    def num(value: float, spec: str) -> str:
        text = format(value, spec)
        return text.replace(".", ",") if decimal_comma else text

    lines = [
        f"Sampling_frequency{sep}{num(fs, '.5e')}",
        f"Number_of_tracks{sep}{len(signals)}",
        f"Number_of_points{sep}{npts}",
    ]
    for k, signal in enumerate(signals, start=1):
        lines += [
            f"Track{sep}{k}",
            f"Name{sep}{signal.name or f'Input {k}'}",
            f"Magnitude{sep}{signal.quantity.capitalize()}",
            f"Unit{sep}{unit}",
            f"Coef_A{sep}{num(a, '.9e')}",
            f"Coef_B{sep}{num(0.0, '.5e')}",
            f"Type{sep}ANALOG",
        ]
        if range_peak is not None:
            lines.append(f"RangePeak{sep}{num(range_peak, '.5e')}")
        lines.append(f"Coupling{sep}AC")
    lines += ["END_INFO", "BEGIN_DATA"]
    columns = np.column_stack([s.data * a for s in signals])
    body = np.char.mod(f"%.{digits}f", columns)
    rows = [sep.join(row) for row in body]
    text = line_end.join(lines + rows) + line_end
    if decimal_comma:
        head, _, data = text.partition("BEGIN_DATA")
        text = head + "BEGIN_DATA" + data.replace(".", ",")
    with open(path, "w", encoding="latin-1", newline="") as fh:
        fh.write(text)
