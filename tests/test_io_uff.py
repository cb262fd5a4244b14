"""UFF 58/58b through pyuff: precisions, byte orders, real-world defects, refusals."""

from __future__ import annotations

import numpy as np
import pytest

import validate
from _files import (
    G,
    geometry_only_uff,
    uff58_ascii_bytes,
    uff58_dict,
    uff58b_bytes,
    write_uff,
)
from validate.errors import FormatError
from validate.io import sniff, uff
from validate.io._common import round_sample_rate


@pytest.fixture
def wave() -> np.ndarray:
    t = np.arange(1000) / 2048.0
    return np.sin(2 * np.pi * 7.0 * t) * 3.0


@pytest.mark.parametrize("double", [True, False])
def test_ascii_single_and_double_with_pyuff_writer(tmp_path, wave, double):
    path = write_uff(
        tmp_path / "a.uff", [uff58_dict(wave, fs=2048.0, double=double)], double=double
    )
    assert sniff(path) == "uff"
    (signal,) = validate.read(path)
    # 6E13.5 keeps 6 significant digits; 4E20.12 keeps 12
    np.testing.assert_allclose(signal.data, wave, rtol=0, atol=5e-6 * 3 if not double else 1e-11)
    assert signal.fs == 2048.0
    assert signal.unit == "m/s^2"
    assert signal.meta["ord_data_type"] == (4 if double else 2)
    assert signal.meta["date"] == "14-Dec-26 10:00:00"
    assert signal.name == "acc FL"


def test_binary_double_with_pyuff_writer(tmp_path, wave):
    path = write_uff(tmp_path / "b.uff", [uff58_dict(wave, fs=2048.0, binary=True)])
    (signal,) = validate.read(path)
    np.testing.assert_array_equal(signal.data, wave)
    assert signal.meta["binary"] is True


@pytest.mark.parametrize("double", [True, False])
@pytest.mark.parametrize("big_endian", [True, False])
def test_binary_byte_orders_and_precisions(tmp_path, wave, double, big_endian):
    path = tmp_path / "b.uff"
    path.write_bytes(uff58b_bytes(wave, fs=2048.0, double=double, big_endian=big_endian))
    (signal,) = validate.read(path)
    expected = wave if double else wave.astype(np.float32).astype(np.float64)
    np.testing.assert_array_equal(signal.data, expected)


def test_extra_crlf_before_closing_delimiter(tmp_path, wave):
    path = tmp_path / "crlf.uff"
    path.write_bytes(uff58b_bytes(wave, fs=2048.0, double=True, big_endian=False, extra_crlf=True))
    (signal,) = validate.read(path)
    np.testing.assert_array_equal(signal.data, wave)


def test_partly_filled_last_line_blank_ids_and_cp1252_unit(tmp_path):
    values = [f"{v:13.5E}" for v in np.arange(1, 8) * 0.5]
    lines = ["".join(values[:6]), values[6]]
    path = tmp_path / "hand.uff"
    path.write_bytes(
        uff58_ascii_bytes(
            lines, n=7, fs=65536.0, double=False, unit_bytes="m/s²".encode("cp1252"), blank_ids=True
        )
    )
    (signal,) = validate.read(path)
    np.testing.assert_array_equal(signal.data, np.arange(1, 8) * 0.5)
    assert signal.meta["original_unit"] == "m/s²"
    assert signal.unit == "m/s^2"
    # the increment is written 1.52588E-05: the rate is 65536 Hz, not 65535.95
    assert signal.fs == 65536.0


def test_utf8_unit_and_g_conversion(tmp_path):
    values = ["".join(f"{v:13.5E}" for v in (0.5, 1.0, -1.0))]
    path = tmp_path / "g.uff"
    path.write_bytes(uff58_ascii_bytes(values, n=3, fs=1024.0, double=False, unit_bytes=b"g"))
    (signal,) = validate.read(path)
    np.testing.assert_allclose(signal.data, np.array([0.5, 1.0, -1.0]) * G, rtol=1e-15)
    path.write_bytes(
        uff58_ascii_bytes(values, n=3, fs=1024.0, double=False, unit_bytes="m/s²".encode())
    )
    assert validate.read(path)[0].meta["original_unit"] == "m/s²"


def test_several_sets_and_skipped_geometry(tmp_path, wave):
    import pyuff

    path = tmp_path / "multi.uff"
    geo = pyuff.prepare_15(
        node_nums=[1], def_cs=[0], disp_cs=[0], color=[1], x=[0.0], y=[0.0], z=[0.0]
    )
    write_uff(
        path,
        [geo, uff58_dict(wave, fs=2048.0, name="FL"), uff58_dict(2 * wave, fs=2048.0, name="FR")],
    )
    fl, fr = validate.read(path)
    assert (fl.name, fr.name) == ("FL", "FR")
    np.testing.assert_allclose(fr.data, 2 * wave, atol=1e-11)


def test_geometry_only_file_is_an_error(tmp_path):
    path = geometry_only_uff(tmp_path / "geo.uff")
    with pytest.raises(FormatError, match=r"geo\.uff: no time signal .* found datasets 15"):
        validate.read(path)


def test_truncated_file_is_an_error(tmp_path, wave):
    path = write_uff(tmp_path / "t.uff", [uff58_dict(wave, fs=2048.0)])
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match=r"t\.uff: the file ends inside dataset 1 .*truncated"):
        validate.read(path)


def test_point_count_larger_than_data_is_an_error(tmp_path):
    values = ["".join(f"{v:13.5E}" for v in (1.0, 2.0, 3.0))]
    path = tmp_path / "short.uff"
    path.write_bytes(uff58_ascii_bytes(values, n=5, fs=1024.0, double=False))
    with pytest.raises(
        FormatError,
        match=r"dataset 1 \(type 58\): record 7 declares 5 points, "
        r"the data holds 3 \(truncated\)",
    ):
        validate.read(path)


def test_complex_data_refused(tmp_path):
    import pyuff

    f = np.linspace(0, 100, 11)
    d = pyuff.prepare_58(
        func_type=4,
        rsp_node=1,
        rsp_dir=3,
        ref_node=1,
        ref_dir=3,
        ord_data_type=6,
        num_pts=11,
        abscissa_spacing=1,
        abscissa_min=0.0,
        abscissa_inc=10.0,
        abscissa_spec_data_type=18,
        ordinate_spec_data_type=12,
        orddenom_spec_data_type=13,
        z_axis_spec_data_type=0,
        data=(1 + 1j) * f,
        x=f,
    )
    path = write_uff(tmp_path / "frf.uff", [d])
    with pytest.raises(FormatError, match=r"frf\.uff: dataset 1 \(type 58\): holds complex"):
        validate.read(path)


def test_binary_garbage_and_broken_header(tmp_path):
    path = tmp_path / "junk.uff"
    path.write_bytes(b"    -1\n    58\n" + bytes(range(256)) * 4 + b"\n    -1\n")
    with pytest.raises(FormatError, match=r"junk\.uff: dataset 1"):
        validate.read(path)


def test_round_sample_rate_against_e13_5_fields():
    for fs in (65536.0, 51200.0, 2048.0, 1000.0, 12800.0, 25600.0, 2560.5):
        written = float(f"{1.0 / fs:13.5e}")
        assert round_sample_rate(1.0 / written) == fs
    # six significant digits cannot tell 1234.567891 Hz from 1234.57 Hz; twelve can
    assert round_sample_rate(1234.567891) == 1234.57
    assert round_sample_rate(1234.567891, rel_tol=1e-12) == 1234.567891


def test_sniffer_never_raises():
    rng = np.random.default_rng(5)
    for size in (0, 1, 7, 100, 4096):
        assert uff.sniff(bytes(rng.integers(0, 256, size, dtype=np.uint8))) in (True, False)


def test_format_uff_forced_on_another_file_says_so(tmp_path):
    """Was: "the file ends inside dataset 1 (no closing -1): it is truncated" for a CSV."""
    path = tmp_path / "log.csv"
    path.write_text("time [s],az [m/s^2]\n0.0,0.1\n0.001,0.2\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"log\.csv: not a UFF file: it does not begin with"):
        validate.read(path, format="uff")


UNITS_164_MM = (
    "    -1\n   164\n         5   mm (milli-newton)         1\n"
    "   1.0000000000000000D+03   1.0000000000000000D+03   1.0000000000000000D+00\n"
    "   2.7314999999999998D+02\n    -1\n"
)
"""A units dataset 164: millimetres and millinewtons (SI = value / 1000)."""


@pytest.mark.parametrize(("label", "scale"), [("NONE", 1e-3), ("m/s2", 1.0)])
def test_the_units_of_a_dataset_164_apply_where_no_label_says(tmp_path, label, scale):
    """A dataset 58 without a units label after a 164 that declares mm is in mm/s². Was: read
    as m/s² (SI assumed), the peak 1000 times too large. A label says its own unit."""
    from validate.signal import Signal

    data = np.sin(np.arange(512) / 9.0) * 1000.0
    plain = tmp_path / "plain.uff"
    uff.write(plain, [Signal(data=data, fs=1024.0, name="acc", quantity="acceleration")])
    lines = plain.read_text().split("\n")
    lines[10] = lines[10].replace("m/s2  ", f"{label:<6}")  # record 11's units label
    path = tmp_path / "mm.uff"
    path.write_text(UNITS_164_MM + "\n".join(lines))
    (signal,) = validate.io.read(path)
    assert signal.unit == "m/s^2"
    np.testing.assert_allclose(signal.data, data * scale, rtol=1e-6)
    if label == "NONE":
        assert "dataset 164 ('mm (milli-newton)')" in signal.meta["unit_source"]


def test_a_negative_response_direction_turns_the_data_to_the_positive_axis(tmp_path):
    """Record 6's response direction -3 is a measurement along -Z (an accelerometer mounted
    upside down and declared so): the data are turned to +Z, as the model's upward
    acceleration is, and the metadata and the run say so. Was: stored as written, so the bump
    read upside down (correlation -1) with no word."""
    from validate.campaign.record_checks import record_warnings

    wave = np.sin(np.linspace(0.0, 6.0, 512))
    up = validate.read(write_uff(tmp_path / "up.uff", [uff58_dict(wave, fs=1024.0)]))
    d = uff58_dict(wave, fs=1024.0)
    d["rsp_dir"] = -3
    (down,) = validate.read(write_uff(tmp_path / "down.uff", [d]))
    np.testing.assert_array_equal(down.data, -up[0].data)
    assert down.meta["rsp_dir"] == -3 and down.meta["sign"] == -1.0
    assert up[0].meta["sign"] == 1.0 and record_warnings(up[0], None) == []
    (said,) = record_warnings(down, None)
    assert "UFF response direction -3 (the negative axis)" in said and "+3" in said


def test_a_window_counts_from_the_files_first_sample_whatever_the_dataset(tmp_path):
    """Was: ``start``/``end`` counted from each dataset's own first sample, so on a dataset
    starting 5 s into the file a run's window 97-103.5 s compared the pass at 105.5 s (the
    tester's two-bump drive), while ``validate events`` listed it at 100 s."""
    from validate.campaign.recording import read_recording
    from validate.io.reader_keys import ReaderKeys

    fs = 64.0
    early = uff58_dict(np.zeros(round(120 * fs)), fs=fs, name="acc1")
    late = uff58_dict(np.zeros(round(115 * fs)), fs=fs, name="acc2", t0=5.0)
    path = write_uff(tmp_path / "drive.uff", [early, late])
    keys = ReaderKeys(start=97.0, end=103.5)
    for name in ("acc1", "acc2"):
        recording = read_recording(path, keys, select=name)
        signal = recording.signal(name)
        assert recording.origin == 0.0
        assert signal.t0 == pytest.approx(97.0, abs=1 / fs)  # in the file's time, as listed
        assert signal.t0 + (signal.npts - 1) / fs == pytest.approx(103.5, abs=1 / fs)
