"""Writers of synthetic export files for the tests, independent of validate's own writers."""

from __future__ import annotations

import struct
import warnings
from pathlib import Path

import numpy as np
import pyuff

G = 9.80665
COEF_A_G = 1.0 / G


def nvgate_text(
    columns: list[np.ndarray],
    *,
    fs: float = 2048.0,
    units: list[str] | None = None,
    coef_a: list[float] | None = None,
    coef_b: list[float] | None = None,
    range_peak: float | None = None,
    names: list[str] | None = None,
    sep: str = "\t",
    eol: str = "\n",
    decimal_comma: bool = False,
    npts: int | None = None,
    end_info: bool = True,
) -> str:
    """NVGate text export holding ``columns`` (values as written, in the file's unit)."""
    n = len(columns)
    units = units or ["g"] * n
    coef_a = coef_a or [COEF_A_G if u == "g" else 1.0 for u in units]
    coef_b = coef_b or [0.0] * n
    names = names or [f"Input {k + 1}" for k in range(n)]

    def num(x: float) -> str:
        s = f"{x:.9e}"
        return s.replace(".", ",") if decimal_comma else s

    lines = [
        f"Sampling_frequency{sep}{num(fs)}",
        f"Number_of_tracks{sep}{n}",
        f"Number_of_points{sep}{len(columns[0]) if npts is None else npts}",
    ]
    for k in range(n):
        lines += [
            f"Track{sep}{k + 1}",
            f"Name{sep}{names[k]}",
            f"Magnitude{sep}Acceleration",
            f"Unit{sep}{units[k]}",
            f"Coef_A{sep}{num(coef_a[k])}",
            f"Coef_B{sep}{num(coef_b[k])}",
            f"Type{sep}ANALOG",
        ]
        if range_peak is not None:
            lines.append(f"RangePeak{sep}{num(range_peak)}")
        lines.append(f"Coupling{sep}AC")
    if end_info:
        lines.append("END_INFO")
    lines.append("BEGIN_DATA")
    for row in zip(*columns, strict=True):
        cells = [f"{v:.9f}" for v in row]
        if decimal_comma:
            cells = [c.replace(".", ",") for c in cells]
        lines.append(sep.join(cells))
    return eol.join(lines) + eol


def write_text(path: Path, text: str) -> Path:
    path.write_bytes(text.encode("latin-1"))
    return path


def uff58_dict(
    data: np.ndarray,
    *,
    fs: float | None = None,
    unit: str = "m/s2",
    name: str = "acc FL",
    double: bool = True,
    binary: bool = False,
    t0: float = 0.0,
    x: np.ndarray | None = None,
) -> dict:
    """A pyuff dataset-58 dict of a time response (ordinate type 4 double / 2 single), evenly
    sampled at ``fs`` from ``t0``, or at the explicit abscissa values ``x`` (spacing flag 0:
    uneven). A velocity (``unit = "m/s"``) is ordinate type 11, anything else 12."""
    even = x is None
    if even:
        if fs is None:
            msg = "give fs (an even abscissa) or x (uneven)"
            raise ValueError(msg)
        x = t0 + np.arange(data.size) / fs
    return pyuff.prepare_58(
        binary=int(binary),
        id1=name,
        id2="NONE",
        id3="14-Dec-26 10:00:00",
        id4="NONE",
        id5="NONE",
        func_type=1,
        rsp_node=7,
        rsp_dir=3,
        ref_node=0,
        ref_dir=0,
        ord_data_type=4 if double else 2,
        num_pts=data.size,
        abscissa_spacing=1 if even else 0,
        abscissa_min=t0 if even else float(x[0]),
        abscissa_inc=1.0 / fs if even and fs is not None else 0.0,
        abscissa_spec_data_type=17,
        abscissa_axis_units_lab="s",
        ordinate_spec_data_type=11 if unit == "m/s" else 12,
        ordinate_axis_units_lab=unit,
        orddenom_spec_data_type=0,
        z_axis_spec_data_type=0,
        data=np.asarray(data, dtype=float),
        x=x,
    )


def write_uff(path: Path, sets: list[dict], *, double: bool = True) -> Path:
    """Write datasets with pyuff's writer (a new file; pyuff's 'overwrite' breaks 58b)."""
    if path.exists():
        path.unlink()
    with warnings.catch_warnings():
        # pyuff's 58b writer leaves a file handle open, closed by reference counting as the
        # writer returns, inside this filter (as in validate.io.uff.write_uff)
        warnings.simplefilter("ignore", ResourceWarning)
        pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=double)
    return path


def uff58b_bytes(
    data: np.ndarray,
    *,
    fs: float,
    double: bool,
    big_endian: bool,
    unit: str = "m/s2",
    extra_crlf: bool = False,
) -> bytes:
    """A 58b dataset built by hand: pyuff's ASCII header, binary data in the given layout.

    pyuff's writer always writes native-order doubles, so single precision and big endian
    need this.
    """
    header_text = _ascii_header(data.size, fs=fs, double=double, unit=unit)
    nbytes = data.size * (8 if double else 4)
    order = 2 if big_endian else 1
    header_text[1] = f"    58b{order:6d}{2:6d}{11:12d}{nbytes:12d}{0:6d}{0:6d}{0:12d}{0:12d}"
    fmt = (">" if big_endian else "<") + ("d" if double else "f") * data.size
    payload = struct.pack(fmt, *data)
    tail = b"\r\n" if extra_crlf else b""
    return ("\n".join(header_text) + "\n").encode() + payload + tail + b"    -1\n"


def _ascii_header(n: int, *, fs: float, double: bool, unit: str) -> list[str]:
    return [
        "    -1",
        "    58",
        f"{'acc FL':<80}",
        f"{'NONE':<80}",
        f"{'14-Dec-26 10:00:00':<80}",
        f"{'NONE':<80}",
        f"{'NONE':<80}",
        "    1         0    0         0       NONE         7   3       NONE         0   0",
        f"{4 if double else 2:10d}{n:10d}{1:10d}{0.0:13.5e}{1.0 / fs:13.5e}{0.0:13.5e}",
        f"{17:10d}{0:5d}{0:5d}{0:5d} {'Time':<20} {'s':<20}",
        f"{12:10d}{0:5d}{0:5d}{0:5d} {'Acceleration':<20} {unit:<20}",
        f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20} {'NONE':<20}",
        f"{0:10d}{0:5d}{0:5d}{0:5d} {'NONE':<20} {'NONE':<20}",
    ]


def uff58_ascii_bytes(
    values_text: list[str],
    *,
    n: int,
    fs: float,
    double: bool,
    unit_bytes: bytes = b"m/s2",
    blank_ids: bool = False,
) -> bytes:
    """A dataset 58 ASCII written by hand, with data lines given literally."""
    lines = _ascii_header(n, fs=fs, double=double, unit="UNIT")
    if blank_ids:
        for i in range(2, 7):
            lines[i] = ""
    head = "\n".join(lines).encode().replace(b"UNIT".ljust(20), unit_bytes.ljust(20))
    return head + b"\n" + "\n".join(values_text).encode() + b"\n    -1\n"


def geometry_only_uff(path: Path) -> Path:
    """A UFF file with only a dataset 15 (nodes): no time data."""
    d = pyuff.prepare_15(
        node_nums=[1, 2],
        def_cs=[0, 0],
        disp_cs=[0, 0],
        color=[1, 1],
        x=[0.0, 1.0],
        y=[0.0, 0.0],
        z=[0.0, 0.0],
    )
    if path.exists():
        path.unlink()
    pyuff.UFF(str(path)).write_sets(d, mode="add")
    return path
