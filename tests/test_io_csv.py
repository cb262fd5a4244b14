"""CSV reader: units from the header or the caller, separators, decimal comma, time checks."""

from __future__ import annotations

import numpy as np
import pytest

import validate
from _files import G
from validate.errors import FormatError
from validate.io import csv_table, sniff


def _csv(path, header, rows, sep=",", decimal_comma=False):
    lines = [header]
    for row in rows:
        cells = [f"{v:.9f}" for v in row]
        if decimal_comma:
            cells = [c.replace(".", ",") for c in cells]
        lines.append(sep.join(cells))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture
def rows():
    t = np.arange(200) / 1000.0
    return np.column_stack([t, np.sin(2 * np.pi * 5 * t), np.cos(2 * np.pi * 5 * t)])


@pytest.mark.parametrize(("sep", "comma"), [(",", False), (";", False), (";", True), ("\t", True)])
def test_separators_and_units(tmp_path, rows, sep, comma):
    header = sep.join(["time [s]", "acc FL [m/s^2]", "acc FR (g)"])
    path = _csv(tmp_path / "r.csv", header, rows, sep=sep, decimal_comma=comma)
    assert sniff(path) == "csv"
    fl, fr = validate.read(path)
    assert (fl.name, fr.name) == ("acc FL", "acc FR")
    assert fl.fs == 1000.0 and fr.fs == 1000.0
    np.testing.assert_allclose(fl.data, rows[:, 1], atol=1e-9)
    np.testing.assert_allclose(fr.data, rows[:, 2] * G, atol=1e-8)
    assert fr.meta["original_unit"] == "g"
    assert fl.unit == fr.unit == "m/s^2"


@pytest.mark.parametrize(("sep", "comma"), [(",", False), (";", True), ("\t", False)])
@pytest.mark.parametrize("big", [False, True])
def test_a_separator_at_the_end_of_every_line(tmp_path, rows, sep, comma, big, monkeypatch):
    """Many exports end every line, the header's included, with the separator. Was: refused
    (``'' is not a number``, or ``expected 3 values, found 2`` with tabs). The empty column
    is no channel; a value in it is an error naming its line. ``big``: the compiled path."""
    import validate.io._common as common

    if big:
        monkeypatch.setattr(common, "FAST_ABOVE_BYTES", 0)
    header = sep.join(["time [s]", "acc FL [m/s^2]", "acc FR (g)"]) + sep
    path = _csv(tmp_path / "r.csv", header, rows, sep=sep, decimal_comma=comma)
    text = path.read_text(encoding="utf-8").splitlines()
    path.write_text("\n".join([text[0], *(line + sep for line in text[1:])]) + "\n")
    fl, fr = validate.read(path)
    assert (fl.name, fr.name) == ("acc FL", "acc FR")
    np.testing.assert_allclose(fl.data, rows[:, 1], atol=1e-9)
    np.testing.assert_allclose(fr.data, rows[:, 2] * G, atol=1e-8)
    lines = path.read_text().splitlines()
    lines[7] += "1" + ("," if comma else ".") + "5"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"r\.csv: line 8: a value in column 4, which the header"):
        validate.read(path)


@pytest.mark.parametrize(("sep", "comma"), [(";", True), (",", False), ("\t", False)])
@pytest.mark.parametrize("big", [False, True])
def test_excels_separator_line_names_the_separator(tmp_path, rows, sep, comma, big, monkeypatch):
    """Excel writes ``sep=;`` as the first line of a CSV it saves for another locale (and reads
    it back as the separator). Was: "not a known export format". The header is then line 2,
    and every line number in a message counts the separator line. ``big``: the compiled path.
    """
    import validate.io._common as common

    if big:
        monkeypatch.setattr(common, "FAST_ABOVE_BYTES", 0)
    header = sep.join(["time [s]", "acc FL [m/s^2]", "acc FR (g)"])
    path = _csv(tmp_path / "r.csv", header, rows, sep=sep, decimal_comma=comma)
    path.write_text(f"sep={sep}\r\n" + path.read_text(encoding="utf-8"), encoding="utf-8")
    assert sniff(path) == "csv"
    fl, fr = validate.read(path)
    assert (fl.name, fr.name) == ("acc FL", "acc FR")
    assert fl.fs == pytest.approx(1000.0)
    np.testing.assert_allclose(fl.data, rows[:, 1], atol=1e-9)
    np.testing.assert_allclose(fr.data, rows[:, 2] * G, atol=1e-8)
    assert fl.meta["separator"] == sep and fl.meta["separator_line"] is True
    lines = path.read_text(encoding="utf-8").splitlines()
    cells = lines[4].split(sep)
    bad = [*lines[:4], sep.join([cells[0], "x", cells[2]]), *lines[5:]]
    path.write_text("\n".join(bad) + "\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"r\.csv: line 5, column 2 \('acc FL'\): 'x' is not"):
        validate.read(path)
    lines[1] = sep.join(["time [s]", "acc FL", "acc FR (g)"])
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"r\.csv: line 2: column 2 \('acc FL'\) has no unit"):
        validate.read(path)


def test_a_separator_line_naming_another_separator_is_refused(tmp_path, rows):
    """Named as such without format = "csv" too (was: "not a known export format")."""
    path = _csv(tmp_path / "r.csv", "time [s]|acc [g]", rows[:, :2])
    path.write_text("sep=|\n" + path.read_text(encoding="utf-8"), encoding="utf-8")
    with pytest.raises(FormatError, match=r"r\.csv: line 1: 'sep=\|' names a separator other"):
        validate.read(path)


def test_a_padded_separator_line_and_one_without_data(tmp_path, rows):
    """A spreadsheet pads the separator line with separators (``sep=;;``); a separator line
    and a header without data rows is a CSV file without data. Was: both "not a known export
    format"."""
    path = _csv(tmp_path / "r.csv", "time [s];acc [g]", rows[:, :2], sep=";", decimal_comma=True)
    path.write_text("sep=;;\n" + path.read_text(encoding="utf-8"), encoding="utf-8")
    (signal,) = validate.read(path)
    np.testing.assert_allclose(signal.data, rows[:, 1] * G, atol=1e-8)
    path.write_text("sep=;\ntime [s];acc [g]\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"r\.csv: needs at least two data rows, found 0"):
        validate.read(path)


def test_a_decimal_comma_after_the_first_lines_is_found(tmp_path):
    """A record that starts at rest, written ``0`` for 300 lines, then ``0,013``. Was: the
    decimal comma looked for in the first 200 lines only, so "'0,013' is not a number"."""
    path = tmp_path / "late.csv"
    lines = [f"{10 * k};0" for k in range(300)] + [f"{10 * k};0,013" for k in range(300, 310)]
    path.write_text("time [ms];acc [g]\n" + "\n".join(lines) + "\n")
    (signal,) = validate.read(path)
    assert signal.meta["decimal_comma"] is True
    np.testing.assert_allclose(signal.data[300:], 0.013 * G)


def test_line_ends_of_cr_alone_are_named(tmp_path):
    """An old Mac export ("CSV (Macintosh)"). Was: "line 2: expected 402 values, found 2"."""
    path = tmp_path / "mac.csv"
    path.write_bytes(b"time [s];acc [g]\r0;1\r0,01;1\r0,02;1\r")
    with pytest.raises(FormatError, match=r"mac\.csv: line 1: the lines end in CR alone"):
        validate.read(path)


@pytest.mark.parametrize("name", ["Time_ms", "time_ms", "timestamp_ms", "time.msec"])
def test_a_time_column_whose_name_says_ms_is_read_in_ms(tmp_path, name):
    """A phone app's ``Time_ms`` column. Was: read as seconds, a 100 Hz record stored at
    0.1 Hz and 1000 times too long, exit 0."""
    path = tmp_path / "phone.csv"
    path.write_text(f"{name},az [m/s^2]\n" + "".join(f"{10 * k},{k % 7}\n" for k in range(1000)))
    (signal,) = validate.read(path)
    assert signal.fs == pytest.approx(100.0)
    assert signal.npts == 1000 and signal.duration == pytest.approx(10.0)
    with pytest.raises(FormatError, match=r"line 1: the time column's header says 'ms' but"):
        validate.read(path, time_format="s")


def test_a_time_column_whose_name_says_ns_is_refused(tmp_path):
    path = tmp_path / "phone.csv"
    path.write_text("time_ns,az [m/s^2]\n" + "".join(f"{10**7 * k},{k % 7}\n" for k in range(9)))
    with pytest.raises(FormatError, match=r"column 1 must be the time in s or ms, found unit 'ns'"):
        validate.read(path)


def test_unit_from_the_caller(tmp_path, rows):
    path = _csv(tmp_path / "r.csv", "t,acc", rows[:, :2])
    with pytest.raises(FormatError, match=r"r\.csv: line 1: column 2 \('acc'\) has no unit"):
        validate.read(path)
    (signal,) = validate.read(path, unit="g")
    np.testing.assert_allclose(signal.data, rows[:, 1] * G, atol=1e-8)
    assert signal.meta["unit_source"] == "caller"


def test_a_unit_that_no_column_takes_is_refused(tmp_path, rows):
    """The engineer's ``unit = "g"`` for a channel the header calls m/s2 (a logger's wrong
    label). Was: dropped for the header's unit without a word, the peak 9.8x low."""
    path = _csv(tmp_path / "r.csv", "time [s],acc [m/s2]", rows[:, :2])
    with pytest.raises(
        FormatError,
        match=r"r\.csv: line 1: unit 'g' applies to no column: the header gives each its own "
        r"\('acc' in 'm/s2'\)",
    ):
        validate.read(path, unit="g")
    (same,) = validate.read(path, unit="m/s^2")  # the header's own: said twice, no conflict
    np.testing.assert_allclose(same.data, rows[:, 1], atol=1e-9)
    both = _csv(tmp_path / "b.csv", "time [s],acc [m/s2],acc2", rows)
    first, second = validate.read(both, unit="g")  # taken by the column without one
    assert (first.meta["unit_source"], second.meta["unit_source"]) == ("header", "caller")


def test_time_in_ms_and_start_time(tmp_path, rows):
    shifted = rows.copy()
    shifted[:, 0] = (rows[:, 0] + 2.5) * 1000.0
    (fl, _) = validate.read(_csv(tmp_path / "ms.csv", "time (ms),a [m/s2],b [m/s2]", shifted))
    assert fl.fs == pytest.approx(1000.0)
    assert fl.t0 == pytest.approx(2.5)


def test_uneven_step_names_the_row(tmp_path, rows):
    bad = rows.copy()
    bad[50:, 0] += 0.0004  # row 51 of data -> line 52 of the file
    path = _csv(tmp_path / "uneven.csv", "time [s],a [g],b [g]", bad)
    with pytest.raises(FormatError, match=r"uneven\.csv: line 52: uneven time step"):
        validate.read(path)


def test_time_not_increasing(tmp_path, rows):
    bad = rows.copy()
    bad[10, 0] = bad[9, 0]
    with pytest.raises(FormatError, match=r"line 12: time does not increase"):
        validate.read(_csv(tmp_path / "dup.csv", "time [s],a [g],b [g]", bad))


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("time [s],a [g]\n0,1\n0.001,x\n0.002,3\n", "line 3, column 2 ('a'): 'x' is not a number"),
        ("time [s],a [g]\n0,1\n0.001,2,5\n0.002,3\n", "line 3: expected 2 values, found 3"),
        (
            "time [s],a [g]\n0,1\n0.001,nan\n0.002,3\n",
            "line 3, column 2 ('a'): 'nan' is not a finite sample",
        ),
        ("time [s],a [g]\n0,1\n", "needs at least two data rows"),
    ],
)
def test_malformed(tmp_path, text, expect):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(FormatError) as info:
        csv_table.read(path)
    assert str(info.value).startswith(str(path))
    assert expect in str(info.value)


def test_sniffer_never_raises():
    rng = np.random.default_rng(6)
    for size in (0, 3, 50, 4096):
        assert csv_table.sniff(bytes(rng.integers(0, 256, size, dtype=np.uint8))) in (True, False)
    assert csv_table.sniff(b"time [s],acc [g]\n0,1\n")
    assert not csv_table.sniff(b"Sampling_frequency 10\nNumber_of_tracks 1\n")


def test_a_unicode_minus_is_named_as_written(tmp_path):
    """Was: the cell shown as its UTF-8 bytes read as latin-1, 'â\\x88\\x920,062667'."""
    path = tmp_path / "minus.csv"
    path.write_bytes("time [s];acc [g]\n0;0,01\n0,01;\u22120,062667\n0,02;0,01\n".encode())
    with pytest.raises(
        FormatError,
        match="line 3, column 2 \\('acc'\\): '\u22120,062667' is not a number \\(a Unicode",
    ):
        validate.read(path)


def test_two_swapped_rows_are_named_by_distinct_times(tmp_path, rows):
    """Stamps 0.1 ms apart, swapped. Was: "the time goes back from 1.465 s to 1.465 s"."""
    import re

    t = np.arange(200) / 10240.0
    swapped = np.column_stack([t, rows[:, 1]])
    swapped[[150, 151], 0] = swapped[[151, 150], 0]
    path = _csv(tmp_path / "r.csv", "time [s],acc [m/s2]", swapped)
    with pytest.raises(FormatError) as caught:
        validate.read(path)
    found = re.search(
        r"goes back from ([\d.]+) s from the first sample to ([\d.]+) s", str(caught.value)
    )
    assert found is not None, caught.value
    assert float(found.group(1)) > float(found.group(2))


def test_a_quoted_header_cell_may_hold_the_separator(tmp_path, rows):
    """Was: split inside the quotes, "line 2: expected 3 values, found 2"."""
    path = _csv(tmp_path / "r.csv", '"time [s]","acc, z [g]","acc; x (m/s^2)"', rows)
    z, x = validate.read(path)
    assert (z.name, x.name) == ("acc, z", "acc; x")
    np.testing.assert_allclose(z.data, rows[:, 1] * G, atol=1e-8)
    np.testing.assert_allclose(x.data, rows[:, 2], atol=1e-9)


def test_the_vertical_built_from_axes_keeps_the_pauses_it_fills_in(tmp_path):
    """Was: kept on each column's signal, not on the vertical the axes build, so a pause over
    a phone log's bump went unnoticed and the run failed instead of being outside_validity."""
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.004, 0.006, 2000))
    t = t[(t < 4.0) | (t > 4.3)]  # a 0.3 s pause
    z = 1.0 + 0.01 * rng.standard_normal(t.size)
    rows = np.column_stack(
        [t, 0.01 * rng.standard_normal(t.size), 0.01 * rng.standard_normal(t.size), z]
    )
    path = _csv(tmp_path / "p.csv", "time [s],ax [g],ay [g],az [g]", rows)
    (vertical,) = validate.read(
        path, axes=["ax", "ay", "az"], resample=200.0, channel="vertical", max_gap=1.0
    )
    gaps = vertical.meta["filled_gaps"]
    assert any(b - a > 0.29 and 3.9 < a < 4.1 for a, b in gaps), gaps


def test_a_resample_rate_is_checked_against_the_stamps_it_fills(tmp_path):
    """30 s of uneven stamps. Was: resample = 1e7 Hz passed the 2^31 check and its
    intermediates took 23 GiB until the kernel killed the process; resample = 0.001 Hz left
    one sample, refused later without the file's name."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.004, 0.006, 6000))
    path = _csv(tmp_path / "r.csv", "time [s],a [g]", np.column_stack([t, np.sin(t)]))
    with pytest.raises(FormatError, match=r"r\.csv: resample to 1e\+07 Hz .* above the limit"):
        validate.read(path, resample=1e7)
    with pytest.raises(FormatError, match=r"r\.csv: resample = 0\.001 Hz leaves 1 sample\(s\)"):
        validate.read(path, resample=0.001)
    (signal,) = validate.read(path, resample=200.0)
    assert signal.fs == 200.0


def test_a_channel_name_two_columns_share_is_refused(tmp_path, rows):
    """Was: the first of the two taken, silently (the second, with the bump, never seen)."""
    from validate.cli import main

    path = _csv(tmp_path / "d.csv", "time [s],a [g],a [g]", rows)
    with pytest.raises(FormatError, match=r"d\.csv: channel name 'a' appears 2 times"):
        validate.read(path, channel="a")
    assert len(validate.read(path)) == 2  # each in its place when none is chosen
    assert main(["events", "--quiet", str(path), "--channel", "a"]) == 2  # was: 0, the first
