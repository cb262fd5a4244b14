"""Write the corpus of malformed inputs under ``tests/corpus/`` (deterministically).

Every file is built byte by byte from a few small valid exports (an NVGate text export with one
and with two tracks, UFF 58 ASCII double/single and 58b little/big endian, CSV, a campaign
manifest), then broken in one precise way: a truncation at a structural boundary, a bit flip
in a header field, a wrong count, a mixed separator, a stray byte, a duplicated header line, a
wrong encoding. ``tests/corpus/EXPECTED.json`` maps each file to the error it must raise (the
:class:`~validate.errors.ValidateError` subclass and a regular expression for the message,
which names the place: line, dataset/record, track, section/key). Files that are readable
despite a defect are listed under ``tolerated`` with the values they must read back.

Run ``python tools/make_corpus.py [OUTDIR]`` (default ``tests/corpus``); the output is the
same on every run and every machine, and ``tests/test_corpus.py`` checks that the committed
corpus is what this script writes. Enormous files (a 10 MB line) are not committed: the test
writes them into a temporary folder.
"""

from __future__ import annotations

import json
import math
import shutil
import struct
import sys
from pathlib import Path

N = 40
"""Samples per channel in the base files."""
FS_NVGATE = 2048.0
FS_UFF = 1024.0
COEF_A_G = 1.0 / 9.80665

WAVE = [round(1.5 * math.sin(0.7 * k) + 0.2 * math.cos(2.3 * k), 6) for k in range(N)]
WAVE2 = [round(0.8 * math.cos(0.45 * k) - 0.1, 6) for k in range(N)]

BAD: dict[str, dict[str, str]] = {}
"""Relative path -> {"error": class name, "match": regex, "call": read|load_manifest|ingest}."""
TOLERATED: dict[str, dict[str, object]] = {}
"""Relative path -> what reading it must give."""
FILES: dict[str, bytes] = {}


def bad(name: str, data: bytes, error: str, match: str, call: str = "read") -> None:
    assert name not in FILES, name
    FILES[name] = data
    BAD[name] = {"error": error, "match": match, "call": call}


def tolerated(name: str, data: bytes, expect: dict[str, object]) -> None:
    assert name not in FILES, name
    FILES[name] = data
    TOLERATED[name] = expect


def line_of(data: bytes, needle: bytes, nth: int = 1) -> int:
    """1-based line number of the ``nth`` occurrence of ``needle``."""
    pos = -1
    for _ in range(nth):
        pos = data.index(needle, pos + 1)
    return data[:pos].count(b"\n") + 1


def flip(data: bytes, needle: bytes, offset: int, mask: int) -> bytes:
    """Flip the bits ``mask`` of the byte ``offset`` into the first ``needle``."""
    pos = data.index(needle) + offset
    out = bytearray(data)
    out[pos] ^= mask
    return bytes(out)


# --------------------------------------------------------------------------- NVGate text


def nvgate(
    columns: list[list[float]],
    *,
    sep: str = "\t",
    eol: str = "\n",
    decimal_comma: bool = False,
    unit: str = "g",
    encoding: str = "latin-1",
) -> bytes:
    def num(text: str) -> str:
        return text.replace(".", ",") if decimal_comma else text

    lines = [
        f"Sampling_frequency{sep}{num(f'{FS_NVGATE:.9e}')}",
        f"Number_of_tracks{sep}{len(columns)}",
        f"Number_of_points{sep}{len(columns[0])}",
    ]
    for k in range(len(columns)):
        coef_a = COEF_A_G if unit == "g" else 1.0
        lines += [
            f"Track{sep}{k + 1}",
            f"Name{sep}Input {k + 1}",
            f"Magnitude{sep}Acceleration",
            f"Unit{sep}{unit}",
            f"Coef_A{sep}{num(f'{coef_a:.9e}')}",
            f"Coef_B{sep}{num(f'{0.0:.5e}')}",
            f"Type{sep}ANALOG",
            f"Coupling{sep}AC",
        ]
    lines += ["END_INFO", "BEGIN_DATA"]
    for row in zip(*columns, strict=True):
        lines.append(sep.join(num(f"{v:.6f}") for v in row))
    return (eol.join(lines) + eol).encode(encoding)


def nvgate_cases() -> None:
    one = nvgate([WAVE])
    two = nvgate([WAVE, WAVE2], eol="\r\n")
    comma = nvgate([WAVE], decimal_comma=True)
    first_data = line_of(one, b"BEGIN_DATA") + 1
    d = "nvgate/"

    bad(
        d + "trunc_in_header.txt",
        one[: one.index(b"Number_of_points") + 12],
        "FormatError",
        r"no END_INFO line",
    )
    end = one.index(b"END_INFO\n") + len(b"END_INFO\n")
    bad(
        d + "trunc_after_end_info.txt",
        one[:end],
        "FormatError",
        rf"no BEGIN_DATA line after END_INFO \(line {first_data - 2}\)",
    )
    begin = one.index(b"BEGIN_DATA\n") + len(b"BEGIN_DATA\n")
    bad(
        d + "trunc_after_begin_data.txt",
        one[:begin],
        "FormatError",
        r"track 1: Number_of_points declares 40 points, the data holds 0 \(truncated",
    )
    # two tracks, cut after the first value of a line (a CRLF file)
    cut = two.index(b"\t", two.index(b"BEGIN_DATA") + 40) + 1
    last = two[:cut].count(b"\n") + 1
    bad(
        d + "trunc_mid_line.txt",
        two[:cut],
        "FormatError",
        rf"line {last}: the file ends without a line end",
    )
    # the last number cut: 40 values are still there
    bad(
        d + "trunc_mid_number.txt",
        one[:-4],
        "FormatError",
        rf"line {first_data + N - 1}: the file ends without a line end",
    )
    lines = one.splitlines(keepends=True)
    bad(
        d + "trunc_at_line_end.txt",
        b"".join(lines[: first_data - 1 + 25]),
        "FormatError",
        r"track 1: Number_of_points declares 40 points, the data holds 25 \(truncated",
    )
    bad(
        d + "bitflip_number_of_points.txt",
        flip(one, b"Number_of_points\t40", 17, 0x01),
        "FormatError",
        r"track 1: Number_of_points declares 50 points, the data holds 40",
    )
    bad(
        d + "bitflip_number_of_points_letter.txt",
        flip(one, b"Number_of_points\t40", 18, 0x40),
        "FormatError",
        r"line 3: Number_of_points must be a number, found '4p'",
    )
    bad(
        d + "bitflip_sampling_frequency.txt",
        flip(one, b"Sampling_frequency\t2.048", 20, 0x01),
        "FormatError",
        r"line 1: Sampling_frequency must be a number, found '2/048",
    )
    bad(
        d + "bitflip_number_of_tracks.txt",
        flip(one, b"Number_of_tracks\t1", 17, 0x02),
        "FormatError",
        r"line 2: Number_of_tracks says 3 but the header has 1 Track blocks",
    )
    row = first_data + 10
    lines = one.splitlines(keepends=True)
    lines[row - 1] = lines[row - 1].rstrip(b"\n") + b"\t0.5\n"
    bad(
        d + "wrong_value_count.txt",
        b"".join(lines),
        "FormatError",
        rf"line {row}: expected 1 values, found 2",
    )
    lines = two.splitlines(keepends=True)
    lines[row - 1 + 8] = lines[row - 1 + 8].rstrip(b"\r\n") + b"\t0.5\r\n"
    bad(
        d + "two_tracks_three_values.txt",
        b"".join(lines),
        "FormatError",
        rf"line {row + 8}: expected 2 values, found 3",
    )
    lines = two.splitlines(keepends=True)
    lines[row - 1 + 8] = lines[row - 1 + 8].replace(b"\t", b";")
    bad(
        d + "mixed_separator_semicolon.txt",
        b"".join(lines),
        "FormatError",
        rf"line {row + 8}, column 1: '[-0-9.;]+' is not a number",
    )
    lines = comma.splitlines(keepends=True)
    lines[row - 1] = lines[row - 1].replace(b",", b".")
    bad(
        d + "mixed_decimal_point_in_comma_file.txt",
        b"".join(lines),
        "FormatError",
        rf"line {row}: '[-0-9.]+' has a decimal point; the file uses decimal commas",
    )
    bad(
        d + "mixed_decimal_comma_in_point_file.txt",
        one.replace(f"{WAVE[12]:.6f}".encode(), f"{WAVE[12]:.6f}".replace(".", ",").encode()),
        "FormatError",
        rf"line {first_data + 12}: '[-0-9,]+' is not a number",
    )
    value = f"{WAVE[5]:.6f}".encode()
    bad(
        d + "nul_in_number.txt",
        one.replace(value, value[:3] + b"\x00" + value[3:]),
        "FormatError",
        rf"line {first_data + 5}: .* is not a number",
    )
    bad(
        d + "ff_after_number.txt",
        one.replace(value, value + b"\xff"),
        "FormatError",
        rf"line {first_data + 5}: .* is not a number",
    )
    bad(
        d + "bom_in_number.txt",
        one.replace(value, value[:2] + b"\xef\xbb\xbf" + value[2:]),
        "FormatError",
        rf"line {first_data + 5}: .* is not a number",
    )
    bad(
        d + "bom_in_header.txt",
        one.replace(b"Coef_B", b"\xef\xbb\xbfCoef_B"),
        "FormatError",
        rf"line {line_of(one, b'Coef_B')}: not a 'Key Value' header line",
    )
    bad(
        d + "nul_in_header.txt",
        one.replace(b"Magnitude", b"Magn\x00itude"),
        "FormatError",
        rf"line {line_of(one, b'Magnitude')}: not a 'Key Value' header line",
    )
    bad(
        d + "two_end_info.txt",
        one.replace(b"END_INFO\n", b"END_INFO\nEND_INFO\n"),
        "FormatError",
        rf"line {first_data - 1}: a second END_INFO \(the first on line "
        rf"{first_data - 2}\)",
    )
    bad(
        d + "two_sampling_frequencies.txt",
        one.replace(b"Number_of_tracks", b"Sampling_frequency\t1.024000000e+03\nNumber_of_tracks"),
        "FormatError",
        r"line 2: Sampling_frequency given twice in the global header "
        r"\(first on line 1\)",
    )
    bad(
        d + "two_unit_lines_in_track.txt",
        one.replace(b"Unit\tg\n", b"Unit\tg\nUnit\tm/s2\n"),
        "FormatError",
        rf"line {line_of(one, b'Unit') + 1}: Unit given twice in track 1",
    )
    track2 = line_of(two, b"Track\t2")
    bad(
        d + "track_number_twice.txt",
        two.replace(b"Track\t2", b"Track\t1"),
        "FormatError",
        rf"line {track2}: Track 1 again \(first on line 4\)",
    )
    bad(
        d + "utf16.txt",
        nvgate([WAVE], encoding="utf-16"),
        "FormatError",
        r"line 1: the file is UTF-16 text",
    )
    bad(
        d + "nan_sample.txt",
        one.replace(value, b"nan"),
        "FormatError",
        rf"line {first_data + 5}: 'nan' is not a finite sample",
    )
    bad(
        d + "overflow_in_si.txt",
        one.replace(value, b"1e308"),
        "FormatError",
        r"track 1: sample 5 \(1e\+308\) is out of range after the conversion to SI",
    )
    bad(
        d + "no_number_of_points.txt",
        one.replace(b"Number_of_points\t40\n", b""),
        "FormatError",
        r"track 1 \(line 3\): no Number_of_points in the header",
    )
    bad(
        d + "fractional_number_of_points.txt",
        one.replace(b"Number_of_points\t40", b"Number_of_points\t40.5"),
        "FormatError",
        r"line 3: track 1: Number_of_points must be a whole number >= 0, found 40.5",
    )
    lines = one.splitlines(keepends=True)
    bad(
        d + "duplicated_data_lines.txt",
        b"".join(lines + lines[-3:]),
        "FormatError",
        r"track 1: Number_of_points declares 40 points, the data holds 43 \(more data",
    )
    bad(
        d + "coef_a_zero.txt",
        one.replace(f"{COEF_A_G:.9e}".encode(), b"0.0"),
        "FormatError",
        r"track 1: Coef_A must be a non-zero number",
    )
    bad(d + "empty.txt", b"", "FormatError", r"the file is empty")

    t = "tolerated/"
    tolerated(
        t + "nvgate_trailing_blank_lines.txt",
        one + b"\n\n  \n",
        _expect([WAVE], FS_NVGATE, scale=9.80665),
    )
    tolerated(
        t + "nvgate_utf8_bom.txt", b"\xef\xbb\xbf" + one, _expect([WAVE], FS_NVGATE, scale=9.80665)
    )
    mixed = two.replace(b"\t", b" ", 3).replace(
        f"{WAVE[7]:.6f}\t".encode(), f"{WAVE[7]:.6f}  ".encode()
    )
    tolerated(
        t + "nvgate_mixed_whitespace.txt", mixed, _expect([WAVE, WAVE2], FS_NVGATE, scale=9.80665)
    )
    tolerated(
        t + "nvgate_unit_in_utf8.txt",
        nvgate([WAVE], unit="m/s²", encoding="utf-8"),
        {**_expect([WAVE], FS_NVGATE), "original_unit": "m/s²"},
    )


def _expect(columns: list[list[float]], fs: float, scale: float = 1.0) -> dict[str, object]:
    return {
        "signals": [
            {
                "npts": len(c),
                "fs": fs,
                "unit": "m/s^2",
                "first": c[0] * scale,
                "last": c[-1] * scale,
                "sum": sum(c) * scale,
            }
            for c in columns
        ]
    }


# --------------------------------------------------------------------------- UFF 58 / 58b


def uff_header(n: int, *, ord_type: int, binary: str | None = None) -> list[str]:
    return [
        "    -1",
        binary or "    58",
        f"{'acc FL':<80}",
        f"{'NONE':<80}",
        f"{'14-Dec-26 10:00:00':<80}",
        f"{'NONE':<80}",
        f"{'NONE':<80}",
        "    1         0    0         0       NONE         7   3       NONE         0   0",
        f"{ord_type:10d}{n:10d}{1:10d}{0.0:13.5e}{1.0 / FS_UFF:13.5e}{0.0:13.5e}",
        f"{17:10d}{0:5d}{0:5d}{0:5d} {'Time':<20} {'s':<20}",
        f"{12:10d}{0:5d}{0:5d}{0:5d} {'Acceleration':<20} {'m/s2':<20}",
        f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20} {'NONE':<20}",
        f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20} {'NONE':<20}",
    ]


def uff_ascii(values: list[float], *, double: bool) -> bytes:
    per_line, spec = (4, "20.12E") if double else (6, "13.5E")
    lines = uff_header(len(values), ord_type=4 if double else 2)
    for i in range(0, len(values), per_line):
        lines.append("".join(format(v, spec) for v in values[i : i + per_line]))
    lines.append("    -1")
    return ("\n".join(lines) + "\n").encode("ascii")


def uff_binary(values: list[float], *, double: bool, big_endian: bool, tail: bytes = b"") -> bytes:
    size = 8 if double else 4
    nbytes = len(values) * size
    head = f"    58b{2 if big_endian else 1:6d}{2:6d}{11:12d}{nbytes:12d}{0:6d}{0:6d}{0:12d}{0:12d}"
    lines = uff_header(len(values), ord_type=4 if double else 2, binary=head)
    fmt = (">" if big_endian else "<") + ("d" if double else "f") * len(values)
    payload = struct.pack(fmt, *values)
    assert b"    -1" not in payload
    return ("\n".join(lines) + "\n").encode("ascii") + payload + tail + b"    -1\n"


def uff_cases() -> None:
    asc = uff_ascii(WAVE, double=True)
    single = uff_ascii(WAVE, double=False)
    b_le = uff_binary(WAVE, double=True, big_endian=False)
    b_be = uff_binary(WAVE, double=False, big_endian=True)
    d = "uff/"
    trunc = r"the file ends inside dataset 1 \(no closing -1\): it is truncated"
    bad(d + "trunc_in_id_records.uff", asc[: asc.index(b"14-Dec-26") + 5], "FormatError", trunc)
    rec7 = asc.index(b"         4        40")
    bad(d + "trunc_in_record7.uff", asc[: rec7 + 25], "FormatError", trunc)
    bad(d + "trunc_in_data.uff", asc[: len(asc) // 2 + 7], "FormatError", trunc)
    bad(d + "trunc_in_data_single.uff", single[: len(single) - 100], "FormatError", trunc)
    bad(d + "trunc_in_binary_block.uff", b_le[: len(b_le) - 60], "FormatError", trunc)
    bad(d + "trunc_in_binary_block_be.uff", b_be[: len(b_be) - 30], "FormatError", trunc)
    bad(d + "trunc_before_closing.uff", asc[: asc.rindex(b"    -1")], "FormatError", trunc)
    bad(d + "trunc_binary_before_closing.uff", b_le[: b_le.rindex(b"    -1")], "FormatError", trunc)
    two = asc + single
    bad(
        d + "trunc_after_second_opening.uff",
        two[: len(asc) + 7],
        "FormatError",
        r"the file ends inside dataset 2",
    )
    bad(
        d + "trunc_in_second_header.uff",
        two[: len(asc) + 300],
        "FormatError",
        r"the file ends inside dataset 2 \(no closing -1\)",
    )
    bad(
        d + "bitflip_record7_points.uff",
        flip(asc, b"         4        40", 19, 0x08),
        "FormatError",
        r"dataset 1 \(type 58\): record 7 declares 48 points, the data holds 40 "
        r"\(truncated\)",
    )
    bad(
        d + "bitflip_record7_points_58b.uff",
        flip(b_le, b"         4        40", 18, 0x02),
        "FormatError",
        r"dataset 1 \(type 58\): record 7 declares 60 points, the data holds 40",
    )
    bad(
        d + "bitflip_58b_byte_count.uff",
        flip(b_le, b"         320", 10, 0x01),
        "FormatError",
        r"dataset 1 \(type 58\): the 58b line declares 330 bytes, record 7's 40 points of "
        r"type 4 need 320",
    )
    bad(
        d + "bitflip_58b_byte_order.uff",
        flip(b_le, b"    58b     1", 12, 0x02),
        "FormatError",
        r"dataset 1 \(type 58\): 58b byte ordering must be 1 .* found 3",
    )
    bad(
        d + "bitflip_record7_increment.uff",
        flip(asc, b"9.76562e-04", 7, 0x10),
        "FormatError",
        r"dataset 1 \(type 58\): line 9 \(record 7\): field 5 '9.76562u-04' is not a number",
    )
    bad(
        d + "bitflip_record7_ordinate_type.uff",
        flip(asc, b"         4        40", 9, 0x04),
        "FormatError",
        r"dataset 1 \(type 58\): line 9 \(record 7\): ordinate data type '0' is not 2",
    )
    value = format(WAVE[9], "20.12E").encode()
    bad(
        d + "garbage_in_data.uff",
        asc.replace(value, value[:8] + b"X" + value[9:]),
        "FormatError",
        rf"dataset 1 \(type 58\): line {line_of(asc, value)} \(data\): .* is not a number",
    )
    bad(
        d + "nan_in_data.uff",
        asc.replace(value, b"NaN".rjust(20)),
        "FormatError",
        r"dataset 1 \(type 58\): sample 9 is nan; samples must be finite",
    )
    lines = asc.splitlines(keepends=True)
    bad(
        d + "extra_data_line.uff",
        b"".join([*lines[:-1], lines[-2], lines[-1]]),
        "FormatError",
        r"dataset 1 \(type 58\): record 7 declares 40 points, the data holds 44 \(more data",
    )
    bad(
        d + "increment_zero.uff",
        asc.replace(b"9.76562e-04", b"0.00000e+00"),
        "FormatError",
        r"dataset 1 \(type 58\): record 7 abscissa increment must be > 0",
    )

    t = "tolerated/"
    tolerated(
        t + "uff_58b_extra_crlf_before_closing.uff",
        uff_binary(WAVE, double=True, big_endian=False, tail=b"\r\n"),
        _expect([WAVE], FS_UFF),
    )
    tolerated(t + "uff_single_partly_filled_last_line.uff", single, _expect([WAVE], FS_UFF))
    tolerated(
        t + "uff_two_datasets.uff", asc + b_be, {"signals": _expect([WAVE], FS_UFF)["signals"] * 2}
    )


# --------------------------------------------------------------------------- CSV


def csv(
    rows: list[tuple[float, ...]],
    *,
    sep: str = ",",
    decimal_comma: bool = False,
    header: str | None = None,
    encoding: str = "utf-8",
) -> bytes:
    header = header or sep.join(["time [s]", "acc FL [m/s^2]", "acc FR (g)"])
    lines = [header]
    for row in rows:
        cells = [f"{v:.6f}" for v in row]
        lines.append(sep.join(c.replace(".", ",") if decimal_comma else c for c in cells))
    return ("\n".join(lines) + "\n").encode(encoding)


def csv_cases() -> None:
    rows = [(k / 1000.0, WAVE[k], WAVE2[k]) for k in range(N)]
    base = csv(rows)
    semi = csv(rows, sep=";", decimal_comma=True)
    d = "csv/"
    row = 12  # the 12th data line is line 13
    line = row + 1
    bad(
        d + "trunc_mid_line.csv",
        base[: base.index(b",", base.index(b"0.030000")) + 1],
        "FormatError",
        r"line 32: the file ends without a line end",
    )
    bad(
        d + "trunc_mid_number.csv",
        base[:-3],
        "FormatError",
        rf"line {N + 1}: the file ends without a line end",
    )
    lines = base.splitlines(keepends=True)
    lines[line - 1] = lines[line - 1].rstrip(b"\n") + b",0.5\n"
    bad(
        d + "wrong_value_count.csv",
        b"".join(lines),
        "FormatError",
        rf"line {line}: expected 3 values, found 4",
    )
    lines = base.splitlines(keepends=True)
    lines[line - 1] = lines[line - 1].replace(b",", b";")
    bad(
        d + "mixed_separator.csv",
        b"".join(lines),
        "FormatError",
        rf"line {line}: expected 3 values, found 1",
    )
    lines = semi.splitlines(keepends=True)
    lines[line - 1] = lines[line - 1].replace(b",", b".")
    bad(
        d + "mixed_decimal.csv",
        b"".join(lines),
        "FormatError",
        rf"line {line}, column 1 \('time'\): '[-0-9.]+' has a decimal point; the file uses "
        "decimal commas",
    )
    value = f"{WAVE[row - 1]:.6f}".encode()
    bad(
        d + "nul_in_number.csv",
        base.replace(value, value[:3] + b"\x00" + value[3:]),
        "FormatError",
        rf"line {line}, column 2 \('acc FL'\): .* is not a number",
    )
    bad(
        d + "ff_in_number.csv",
        base.replace(value, value[:3] + b"\xff" + value[3:]),
        "FormatError",
        rf"line {line}, column 2 \('acc FL'\): .* is not a number",
    )
    bad(
        d + "bom_in_number.csv",
        base.replace(value, b"\xef\xbb\xbf" + value),
        "FormatError",
        rf"line {line}, column 2 \('acc FL'\): .* is not a number",
    )
    lines = base.splitlines(keepends=True)
    bad(
        d + "header_repeated.csv",
        b"".join([*lines[:20], lines[0], *lines[20:]]),
        "FormatError",
        r"line 21, column 1 \('time'\): 'time \[s\]' is not a number",
    )
    bad(
        d + "utf16.csv",
        csv(rows, encoding="utf-16"),
        "FormatError",
        r"line 1: the file is UTF-16 text",
    )
    uneven = [(t + (0.0004 if k >= 20 else 0.0), a, b) for k, (t, a, b) in enumerate(rows)]
    bad(
        d + "uneven_time_step.csv",
        csv(uneven),
        "FormatError",
        r"line 22: uneven time step 0.0014 s",
    )
    back = list(rows)
    back[15] = (back[14][0], *back[15][1:])
    bad(d + "time_not_increasing.csv", csv(back), "FormatError", r"line 17: time does not increase")
    bad(
        d + "time_in_minutes.csv",
        csv(rows, header="time [min],acc FL [m/s^2],acc FR (g)"),
        "FormatError",
        r"line 1: column 1 must be the time in s or ms, found unit 'min'",
    )
    bad(
        d + "overflow_in_si.csv",
        base.replace(f"{WAVE2[3]:.6f}".encode(), b"1e308"),
        "FormatError",
        r"column 3 \('acc FR'\): sample 3 \(1e\+308\) is out of range",
    )
    bad(
        d + "channel_without_unit.csv",
        csv(rows, header="time [s],acc FL [m/s^2],acc FR"),
        "FormatError",
        r"line 1: column 3 \('acc FR'\) has no unit",
    )
    bad(
        d + "nan_sample.csv",
        base.replace(value, b"nan"),
        "FormatError",
        rf"line {line}, column 2 \('acc FL'\): 'nan' is not a finite sample",
    )

    t = "tolerated/"
    expect = {
        "signals": [
            {
                "npts": N,
                "fs": 1000.0,
                "unit": "m/s^2",
                "first": WAVE[0],
                "last": WAVE[-1],
                "sum": sum(WAVE),
            },
            {
                "npts": N,
                "fs": 1000.0,
                "unit": "m/s^2",
                "first": WAVE2[0] * 9.80665,
                "last": WAVE2[-1] * 9.80665,
                "sum": sum(WAVE2) * 9.80665,
            },
        ]
    }
    tolerated(t + "csv_utf8_bom.csv", b"\xef\xbb\xbf" + base, expect)
    tolerated(
        t + "csv_latin1_unit.csv",
        csv(
            rows,
            header="time [s];acc FL [m/s²];acc FR (g)",
            sep=";",
            decimal_comma=True,
            encoding="latin-1",
        ),
        {**expect, "original_unit": "m/s²"},
    )
    tolerated(
        t + "csv_crlf_trailing_blank_lines.csv", base.replace(b"\n", b"\r\n") + b"\r\n", expect
    )


# --------------------------------------------------------------------------- manifests

MANIFEST = """\
[campaign]
name = "corpus"
title = "Corpus campaign"

[vehicle]
sprung_mass = 378.25
unsprung_mass = 38.42
suspension_stiffness = 14900.0
suspension_damping = 475.0
tire_stiffness = 150000.0

[road]
type = "half_sine_bump"
height = 0.05
length = 0.4

[processing]
chain = [{ step = "detrend", method = "constant" }, { step = "lowpass", cutoff = 20.0 }]
detection = { threshold_factor = 8.0 }

[acceptance]
peak_error_max = 0.15
iso18571_min = 0.8

[[reference]]
source = "Thesis Table 6.1"
speed_kmh = 20
value = "2.40"
kind = "measured"

[[runs]]
id = "v20"
speed_kmh = 20.0
file = "raw/run_20.txt"
channel = "Input 1"

[[runs]]
id = "v30"
speed_kmh = 30.0
file = "raw/run_30.uff"
"""
"""A valid manifest (its raw files need not exist for parsing)."""


def manifest_cases() -> None:
    m = MANIFEST
    d = "manifest/"

    def case(
        name: str,
        text: str | bytes,
        match: str,
        error: str = "ManifestError",
        call: str = "load_manifest",
    ) -> None:
        assert text != m, name
        bad(d + name, text.encode() if isinstance(text, str) else text, error, match, call)

    def sub(old: str, new: str) -> str:
        assert m.count(old) == 1, old
        return m.replace(old, new)

    case(
        "missing_key.toml",
        sub("tire_stiffness = 150000.0\n", ""),
        r"\[vehicle\]: missing required key 'tire_stiffness'",
    )
    case(
        "wrong_type.toml",
        sub("sprung_mass = 378.25", 'sprung_mass = "heavy"'),
        r"\[vehicle\]: sprung_mass must be a number, found 'heavy'",
    )
    case(
        "unknown_key.toml",
        sub("peak_error_max", "peak_eror_max"),
        r"\[acceptance\]: unknown key 'peak_eror_max'",
    )
    case(
        "unknown_key_in_run.toml",
        sub('channel = "Input 1"', 'chanel = "Input 1"'),
        r"\[\[runs\]\] #1 \(id 'v20'\): unknown key 'chanel'",
    )
    case(
        "duplicate_run_id.toml",
        sub('id = "v30"', 'id = "v20"'),
        r"\[\[runs\]\] #2 \(id 'v20'\): duplicate run id 'v20' \(first used by run #1\)",
    )
    case(
        "path_escapes_campaign.toml",
        sub('"raw/run_30.uff"', '"raw/../../outside.uff"'),
        r"\[\[runs\]\] #2 \(id 'v30'\): file 'raw/../../outside.uff' leaves the campaign",
    )
    case(
        "path_absolute.toml",
        sub('"raw/run_30.uff"', '"/etc/passwd"'),
        r"\[\[runs\]\] #2 \(id 'v30'\): file '/etc/passwd' is absolute",
    )
    case(
        "path_with_nul.toml",
        sub('"raw/run_30.uff"', '"raw/run\\u0000.uff"'),
        r"\[\[runs\]\] #2 \(id 'v30'\): file .* holds a NUL character",
    )
    case("bad_toml.toml", sub("[road]", "[road"), r"not valid TOML: .*\(at line 12, column 6\)")
    case(
        "deep_nesting.toml",
        m + "x = " + "[" * 3000 + "]" * 3000 + "\n",
        r"not valid TOML: arrays or tables nested too deeply",
    )
    case(
        "speed_zero.toml",
        sub("speed_kmh = 30.0", "speed_kmh = 0"),
        r"\[\[runs\]\] #2 \(id 'v30'\): speed_kmh must be > 0, found 0",
    )
    case(
        "acceptance_out_of_range.toml",
        sub("iso18571_min = 0.8", "iso18571_min = 8"),
        r"\[acceptance\]: iso18571_min must be <= 1, found 8",
    )
    case(
        "integer_beyond_float.toml",
        sub("sprung_mass = 378.25", "sprung_mass = " + "9" * 400),
        r"\[vehicle\]: sprung_mass must be finite, found an integer of 400 digits",
    )
    case(
        "reference_bad_kind.toml",
        sub('kind = "measured"', 'kind = "guessed"'),
        r"\[\[reference\]\] #1: kind must be 'measured' or 'simulated', found 'guessed'",
    )
    case(
        "reference_value_nan.toml",
        sub('value = "2.40"', 'value = "nan"'),
        r"\[\[reference\]\] #1: value 'nan' is not a number",
    )
    case(
        "chain_unknown_step.toml",
        sub('step = "lowpass", cutoff = 20.0', 'step = "smooth"'),
        r"\[processing\] chain: chain step 2: unknown step 'smooth'",
    )
    case(
        "chain_bad_parameter.toml",
        sub("cutoff = 20.0", 'cutoff = "fast"'),
        r"\[processing\] chain: chain step 2 \(lowpass\) cutoff: expected a number",
    )
    case(
        "chain_not_a_list.toml",
        sub(
            'chain = [{ step = "detrend", method = "constant" }, '
            '{ step = "lowpass", cutoff = 20.0 }]',
            'chain = "lowpass"',
        ),
        r"\[processing\]: chain must be a list of tables",
    )
    case(
        "detection_unknown_key.toml",
        sub("threshold_factor = 8.0", "treshold_factor = 8.0"),
        r"\[processing\] detection: unknown key 'treshold_factor'",
    )
    case(
        "campaign_name.toml",
        sub('name = "corpus"', 'name = "Corpus 1"'),
        r"\[campaign\]: name 'Corpus 1' must match",
    )
    case(
        "road_unknown_type.toml",
        sub('type = "half_sine_bump"', 'type = "pothole"'),
        r"\[road\]: unknown type 'pothole'",
    )
    case(
        "latin1_unit.toml",
        (
            m + '\n[[reference]]\nsource = "x"\nspeed_kmh = 30\nvalue = 2.0\n'
            'kind = "simulated"\nunit = "m/s²"\n'
        ).encode("latin-1"),
        rf"line {m.count(chr(10)) + 7}: not UTF-8 text",
    )
    case("utf16.toml", m.encode("utf-16"), r"line 1: not UTF-8 text")
    case(
        "missing_raw_file.toml",
        sub('"raw/run_20.txt"', '"raw/missing.txt"'),
        r"raw file of run 'v20' not found \(file = 'raw/missing.txt'\)",
        "CampaignError",
        "ingest",
    )

    tolerated(
        "tolerated/manifest_utf8_bom.toml",
        b"\xef\xbb\xbf" + m.encode(),
        {"manifest": {"name": "corpus", "runs": ["v20", "v30"]}},
    )


def build() -> dict[str, bytes]:
    """Every corpus file (relative path -> bytes) and ``EXPECTED.json``."""
    FILES.clear()
    BAD.clear()
    TOLERATED.clear()
    nvgate_cases()
    uff_cases()
    csv_cases()
    manifest_cases()
    expected = {
        "about": "written by tools/make_corpus.py; do not edit by hand",
        "bad": dict(sorted(BAD.items())),
        "tolerated": dict(sorted(TOLERATED.items())),
    }
    files = dict(FILES)
    files["EXPECTED.json"] = (json.dumps(expected, indent=1, ensure_ascii=False) + "\n").encode()
    return files


def write(out: Path) -> dict[str, bytes]:
    """Replace ``out`` with the corpus."""
    files = build()
    if out.exists():
        shutil.rmtree(out)
    for name, data in files.items():
        path = out / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    return files


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(__file__).resolve().parents[1]
    out = Path(argv[0]) if argv else root / "tests" / "corpus"
    files = write(out)
    total = sum(len(v) for v in files.values())
    print(f"{out}: {len(BAD)} bad, {len(TOLERATED)} tolerated files, {total / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
