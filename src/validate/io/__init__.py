"""Readers for the analyzer's export formats.

Each format is one module with ``NAME``, ``VERSION``, ``OPTIONS`` (the keyword options its
reader takes), ``sniff(head: bytes) -> bool`` (never raises) and
``read(path, **options) -> list[Signal]``. :func:`read` sniffs the first bytes of a
file and dispatches through :data:`FORMATS`; a new format is one new module and one line here.
"""

from __future__ import annotations

import importlib
import os
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from validate.errors import FormatError
from validate.io.raw_bytes import file_kind, open_binary
from validate.signal import Signal

__all__ = ["FORMATS", "FORMAT_NAMES", "SNIFF_BYTES", "formats", "read", "sniff"]

_READERS = {
    "nvgate": "validate.io.nvgate",
    "uff": "validate.io.uff",
    "csv": "validate.io.csv_table",
}
"""Format name -> the module of its reader, in the order the sniffers are tried."""

FORMAT_NAMES: tuple[str, ...] = tuple(_READERS)
"""The format names, known without importing a reader (``validate --help`` lists them; the
readers import pandas and pyuff)."""


@cache
def formats() -> dict[str, ModuleType]:
    """Format name -> reader module (imported on the first call), in sniffing order."""
    return {name: importlib.import_module(module) for name, module in _READERS.items()}


if TYPE_CHECKING:
    FORMATS: dict[str, ModuleType]
    """Format name -> reader module: :func:`formats`, as a module attribute."""


def __getattr__(name: str) -> object:
    """``FORMATS``, the readers imported when it is first asked for (PEP 562)."""
    if name == "FORMATS":
        return formats()
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)


SNIFF_BYTES = 4096
"""How many leading bytes the sniffers see."""


def sniff(path: str | os.PathLike[str]) -> str | None:
    """Return the name of the format of ``path``, or None when no sniffer claims it.

    Never raises for content; an unreadable file raises :class:`FormatError`.
    """
    try:
        with open_binary(path) as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError as exc:
        msg = f"{path}: cannot open: {exc.strerror or exc}"
        raise FormatError(msg) from exc
    for name, module in formats().items():
        if module.sniff(head):
            return name
    return None


def _utf16(head: bytes) -> bool:
    """True when ``head`` starts with a UTF-16 byte-order mark or is ASCII text in UTF-16."""
    if head.startswith((b"\xff\xfe", b"\xfe\xff")):
        return True
    sample = head[:64]
    return len(sample) >= 8 and (
        sample[1::2].count(0) == len(sample[1::2]) or sample[0::2].count(0) == len(sample[0::2])
    )


def read(
    path: str | os.PathLike[str], format: str | None = None, **options: object
) -> list[Signal]:
    """Read every signal a file holds.

    Parameters
    ----------
    path : path-like
        The exported file. It is only read, never modified.
    format : {"nvgate", "uff", "csv"}, optional
        Skip sniffing and use this reader.
    **options
        Passed to the reader (e.g. ``unit="g"`` for a CSV without units in its header); an
        option the reader does not take (its ``OPTIONS``) is an error, never ignored. The
        reader keys of a run (``resample``, ``axes``, ``time_format``, ...) are
        :func:`validate.read`'s, which reads the file with this function and applies them.

    Returns
    -------
    list of Signal
        One signal per channel, samples in SI units, empty processing history.

    Raises
    ------
    FormatError
        If the file is missing, of no known format, or malformed, or an option is not one the
        format's reader takes; the message names the file and, where known, the line or record.
    """
    path = Path(path)
    kind = file_kind(path)
    if kind != "file":  # was "no such file" for a folder, a FIFO or a device too
        msg = f"{path}: no such file" if kind == "missing" else f"{path}: is a {kind}, not a file"
        raise FormatError(msg)
    if format is None:
        format = sniff(path)
        if format is None:
            with open_binary(path) as fh:
                head = fh.read(SNIFF_BYTES)
            if not head:
                msg = f"{path}: the file is empty"
            elif _utf16(head):
                msg = (
                    f"{path}: line 1: the file is UTF-16 text; the readers expect ASCII, "
                    "UTF-8 or Latin-1: export or save it again in one of those"
                )
            else:
                msg = f"{path}: not a known export format (expected {', '.join(FORMAT_NAMES)})"
            raise FormatError(msg)
    elif format not in FORMAT_NAMES:
        msg = f"{path}: unknown format {format!r} (expected one of {', '.join(FORMAT_NAMES)})"
        raise FormatError(msg)
    reader = formats()[format]
    from validate.io.reader_keys import READER_KEYS  # here: it loads pyarrow for time formats

    unknown = sorted(set(options) - set(reader.OPTIONS))
    keys = [k for k in unknown if k in READER_KEYS]
    if keys:
        what = "is a reader key" if len(keys) == 1 else "are reader keys"
        msg = (
            f"{path}: {', '.join(keys)} {what}: validate.read takes them "
            "(validate.io.read reads a file as it is)"
        )
        raise FormatError(msg)
    if unknown:
        takes = ", ".join(sorted(reader.OPTIONS)) or "none"
        msg = (
            f"{path}: the {format} reader takes no option {', '.join(map(repr, unknown))} "
            f"(its options: {takes})"
        )
        raise FormatError(msg)
    return reader.read(path, **options)
