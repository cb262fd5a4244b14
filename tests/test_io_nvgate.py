"""NVGate text export reader: values, rates and units exact; every malformed variant refused."""

from __future__ import annotations

import numpy as np
import pytest

import validate
from _files import COEF_A_G, G, nvgate_text, write_text
from validate.errors import FormatError, ValidateError
from validate.io import nvgate, sniff


@pytest.fixture
def raw_g() -> np.ndarray:
    rng = np.random.default_rng(1)
    return np.round(rng.uniform(-2, 2, 500), 9)


@pytest.mark.parametrize("sep", ["\t", " ", "  \t "])
@pytest.mark.parametrize("eol", ["\n", "\r\n"])
@pytest.mark.parametrize("decimal_comma", [False, True])
def test_layout_variants_read_exact(tmp_path, raw_g, sep, eol, decimal_comma):
    path = write_text(
        tmp_path / "run.txt",
        nvgate_text([raw_g], fs=4096.0, sep=sep, eol=eol, decimal_comma=decimal_comma),
    )
    assert sniff(path) == "nvgate"
    (signal,) = validate.read(path)
    # SI = (value - Coef_B) / Coef_A, Coef_A = 1/9.80665 for g
    np.testing.assert_allclose(signal.data, raw_g * G, rtol=1e-9, atol=1e-12)
    assert signal.fs == 4096.0
    assert signal.unit == "m/s^2"
    assert signal.quantity == "acceleration"
    assert signal.name == "Input 1"
    assert signal.meta["original_unit"] == "g"
    assert signal.history == ()
    assert signal.source == str(path)


def test_file_coefficients_win_over_the_unit_table(tmp_path, raw_g):
    # OROS' own example writes Coef_A = 1.01937e-001 (1/9.81): the file's coefficient is used
    path = write_text(tmp_path / "run.txt", nvgate_text([raw_g], coef_a=[0.101937], coef_b=[0.05]))
    (signal,) = validate.read(path)
    np.testing.assert_allclose(signal.data, (raw_g - 0.05) / 0.101937, rtol=1e-12)


def test_several_tracks_and_units(tmp_path, raw_g):
    other = raw_g[::-1].copy()
    path = write_text(
        tmp_path / "run.txt",
        nvgate_text([raw_g, other], units=["g", "m/s2"], names=["FL strut", "RR strut"]),
    )
    first, second = validate.read(path)
    assert (first.name, second.name) == ("FL strut", "RR strut")
    np.testing.assert_allclose(first.data, raw_g * G, rtol=1e-9)
    np.testing.assert_allclose(second.data, other, rtol=1e-12)
    assert second.unit == "m/s^2"


def test_tracks_at_different_rates(tmp_path):
    fast = np.arange(8) * 0.5
    slow = np.arange(4) * 0.25
    text = (
        "Sampling_frequency 1.024e+003\nNumber_of_tracks 2\nTrack 1\nName fast\nUnit m/s2\n"
        "Coef_A 1\nNumber_of_points 8\nTrack 2\nName slow\nUnit m/s2\nCoef_A 1\n"
        "Sampling_frequency 5.12e+002\nNumber_of_points 4\nEND_INFO\nBEGIN_DATA\n"
        + "".join(f"{f}\t{s}\n" for f, s in zip(fast[:4], slow, strict=True))
        + "".join(f"{f}\n" for f in fast[4:])
    )
    a, b = validate.read(write_text(tmp_path / "rates.txt", text))
    assert (a.fs, a.npts, b.fs, b.npts) == (1024.0, 8, 512.0, 4)
    np.testing.assert_array_equal(b.data, slow)


def test_range_peak_flags_clipping(tmp_path):
    raw = np.array([0.1, 1.0, 2.0, -2.0, 0.3])  # in g; range 2 g = 19.6133 m/s^2
    path = write_text(tmp_path / "clip.txt", nvgate_text([raw], range_peak=2 * G))
    (signal,) = validate.read(path)
    assert signal.meta["range_peak"] == pytest.approx(2 * G)
    assert signal.meta["clipped_samples"] == 2
    assert signal.meta["clipped"] is True


def test_header_fields_kept(tmp_path, raw_g):
    (signal,) = validate.read(write_text(tmp_path / "r.txt", nvgate_text([raw_g])))
    header = signal.meta["header"]
    assert header["Coupling"] == "AC"
    assert header["Coef_A"] == pytest.approx(COEF_A_G)


def _bad(tmp_path, text: str | bytes, name: str = "bad.txt"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode("latin-1"))
    return path


@pytest.mark.parametrize(
    ("mutate", "expect"),
    [
        (lambda t: t.rsplit("\n", 4)[0] + "\n", "declares 500 points, the data holds 497"),
        (
            lambda t: t.replace("Number_of_points\t500", "Number_of_points\t400"),
            "declares 400 points, the data holds 500",
        ),
        (lambda t: t.replace("\n0.", "\nabc", 1).replace("\n-0.", "\nabc", 1), "is not a number"),
        (lambda t: _replace_line(t, 30, "nan"), "line 30: 'nan' is not a finite sample"),
        (lambda t: _replace_line(t, 31, "inf"), "line 31: 'inf' is not a finite sample"),
        (lambda t: t.replace("END_INFO\n", ""), "no END_INFO"),
        (lambda t: t.replace("BEGIN_DATA\n", ""), "expected BEGIN_DATA after END_INFO"),
        (
            lambda t: t.replace("Sampling_frequency\t2.048000000e+03", "Sampling_frequency\t0"),
            "Sampling_frequency must be > 0",
        ),
        (
            lambda t: t.replace("Sampling_frequency\t2.048000000e+03", "Sampling_frequency\t-2048"),
            "Sampling_frequency must be > 0",
        ),
        (
            lambda t: t.replace("Sampling_frequency\t2.048000000e+03", "Sampling_frequency\tfast"),
            "Sampling_frequency must be a number",
        ),
        (lambda t: _replace_line(t, 40, "0.1\t0.2"), "line 40: expected 1 values, found 2"),
        (
            lambda t: t.replace("Number_of_tracks\t1", "Number_of_tracks\t2"),
            "Number_of_tracks says 2 but the header has 1 Track blocks",
        ),
    ],
    ids=[
        "truncated",
        "count-mismatch",
        "non-numeric",
        "nan",
        "inf",
        "no-end-info",
        "no-begin-data",
        "fs-zero",
        "fs-negative",
        "fs-text",
        "columns",
        "track-count",
    ],
)
def test_malformed_variants(tmp_path, raw_g, mutate, expect):
    path = _bad(tmp_path, mutate(nvgate_text([raw_g])))
    with pytest.raises(FormatError) as info:
        validate.read(path)
    message = str(info.value)
    assert message.startswith(str(path))
    assert expect in message
    assert isinstance(info.value, ValidateError)
    assert isinstance(info.value, ValueError)


def test_bad_token_names_its_line(tmp_path, raw_g):
    text = nvgate_text([raw_g])
    path = _bad(tmp_path, _replace_line(text, 25, "1.2.3"))
    with pytest.raises(FormatError, match=r"line 25: '1\.2\.3' is not a number"):
        validate.read(path)


def test_empty_and_garbage_files(tmp_path):
    with pytest.raises(FormatError, match="the file is empty"):
        validate.read(_bad(tmp_path, b"", "empty.txt"))
    with pytest.raises(FormatError, match="empty"):
        nvgate.read(_bad(tmp_path, b"", "empty2.txt"))
    garbage = bytes(np.random.default_rng(3).integers(0, 256, 4000, dtype=np.uint8))
    with pytest.raises(FormatError, match="not a known export format"):
        validate.read(_bad(tmp_path, garbage, "garbage.bin"))
    with pytest.raises(FormatError, match=r"garbage2\.txt"):
        nvgate.read(_bad(tmp_path, b"Sampling_frequency 10\n" + garbage, "garbage2.txt"))


def test_sniffer_never_raises():
    rng = np.random.default_rng(4)
    for size in (0, 1, 10, 4096):
        assert nvgate.sniff(bytes(rng.integers(0, 256, size, dtype=np.uint8))) in (True, False)


def test_missing_file(tmp_path):
    with pytest.raises(FormatError, match="no such file"):
        validate.read(tmp_path / "nope.txt")


def _replace_line(text: str, number: int, new: str) -> str:
    lines = text.split("\n")
    lines[number - 1] = new
    return "\n".join(lines)


def test_a_decimal_comma_after_a_first_value_without_one(tmp_path):
    """A track at rest first, written ``0``, then ``0,0101``. Was: the first data line alone
    decided the decimal comma: "'0,0101' is not a number"."""
    head = [
        "Sampling_frequency\t1.00000e+02",
        "Number_of_tracks\t1",
        "Number_of_points\t4",
        "Track\t1",
        "Name\tInput 1",
        "Unit\tm/s2",
        "END_INFO",
        "BEGIN_DATA",
    ]
    path = tmp_path / "rest.txt"
    path.write_text("\n".join([*head, "0", "0,0101", "0,02", "-0,5"]) + "\n")
    (signal,) = validate.read(path)
    np.testing.assert_allclose(signal.data, [0.0, 0.0101, 0.02, -0.5])
