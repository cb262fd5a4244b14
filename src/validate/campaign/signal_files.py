"""Signal files of the campaign store: one Parquet file per stored signal, and its digest.

A signal file holds the samples in the column ``value`` (float64, byte stream split and
zstd, row groups of :data:`ROW_GROUP` samples) and everything else (name, unit, fs, t0,
source, the reader's metadata, the processing history) as JSON in the schema metadata, at
most :data:`MAX_METADATA_BYTES` of it. The catalog records each file's size and SHA-256;
:meth:`SignalRecord.load` checks the bytes it reads against them before it parses them.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from validate.errors import StoreError
from validate.signal import Signal, Step

__all__ = [
    "MAX_METADATA_BYTES",
    "ROW_GROUP",
    "SIGNAL_NAME",
    "FileDigest",
    "SignalRecord",
    "load_signal",
    "read_back",
    "write_signal",
]

_META_KEY = b"validate.signal"
ROW_GROUP = 1 << 20
"""Samples per Parquet row group (8 MiB of float64)."""
MAX_METADATA_BYTES = 1 << 20
"""Largest JSON metadata (header fields, history, ...) stored with one signal: 1 MiB. The
Parquet footer that holds it must stay far below the size Parquet readers accept."""
SIGNAL_NAME = re.compile(r"v\d+-[0-9a-f]{12}-\d+\.parquet")
"""The name of a signal file in ``signals/<run>/``: version, raw-file SHA-256 prefix,
the channel's position in the raw file."""


@dataclass(frozen=True, kw_only=True)
class FileDigest:
    """A file's SHA-256 (hex) and size in bytes."""

    sha256: str
    size: int


@dataclass(frozen=True, kw_only=True)
class SignalRecord:
    """One stored signal as the catalog describes it, with the file's expected digest."""

    run_id: str
    campaign: Path
    name: str
    selected: bool
    position: int
    unit: str
    quantity: str
    fs: float
    t0: float
    npts: int
    file: Path
    sha256: str | None
    size: int | None
    meta: dict[str, Any]

    @property
    def duration(self) -> float:
        """Duration in seconds, ``npts / fs``."""
        return self.npts / self.fs

    def problem(self) -> str | None:
        """What is wrong with the file (``"is missing"``, ...), or None when it matches the
        catalog's size and SHA-256. Hashes the file; reads nothing into memory."""
        try:
            fd = _open_stored(self.file)
        except _Refused as exc:
            return str(exc)
        digest = hashlib.sha256()
        with os.fdopen(fd, "rb") as fh:
            while chunk := fh.read(1 << 20):
                digest.update(chunk)
            size = fh.tell()
        return self._mismatch(FileDigest(sha256=digest.hexdigest(), size=size))

    def load(self) -> Signal:
        """Read the signal, checking the bytes read against the catalog's size and SHA-256.

        Raises
        ------
        StoreError
            When the file is missing, a symbolic link, altered or damaged; the message names
            the file and the run and says how to re-create it.
        """
        try:
            fd = _open_stored(self.file)
        except _Refused as exc:
            raise StoreError(self._message(str(exc))) from None
        with os.fdopen(fd, "rb") as fh:
            data = fh.read()
        problem = self._mismatch(
            FileDigest(sha256=hashlib.sha256(data).hexdigest(), size=len(data))
        )
        if problem is not None:
            raise StoreError(self._message(problem))
        return _parse(data, self.file)

    def _mismatch(self, found: FileDigest) -> str | None:
        if self.sha256 is None or self.size is None:
            return "has no checksum in the catalog (stored by an older validate)"
        if (found.sha256, found.size) != (self.sha256, self.size):
            return "is altered or damaged (its size or SHA-256 differs from the catalog's)"
        return None

    def _message(self, problem: str) -> str:
        return (
            f"{self.file}: the stored signal of run {self.run_id!r} {problem}; run "
            f"`validate ingest {self.campaign}` to re-create it from the raw file"
        )


class _Refused(Exception):
    """A stored file that cannot be opened as one (internal: the text is the problem)."""


def _open_stored(path: Path) -> int:
    """Open a stored file for reading without following a symbolic link."""
    try:
        if stat.S_ISLNK(os.lstat(path.parent).st_mode):
            msg = "lies in a folder that is a symbolic link"
            raise _Refused(msg)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        msg = "is missing"
        raise _Refused(msg) from None
    except OSError as exc:
        msg = "is a symbolic link" if os.path.islink(path) else f"cannot be read ({exc.strerror})"
        raise _Refused(msg) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        msg = "is not a regular file"
        raise _Refused(msg)
    return fd


def write_signal(signal: Signal, path: Path) -> None:
    """Write ``signal`` to a Parquet file (column ``value``, the rest as schema metadata)
    and fsync it.

    Raises
    ------
    StoreError
        When the metadata is larger than :data:`MAX_METADATA_BYTES` (the message names the
        raw file and the largest field); nothing is written then.
    """
    info = {
        "name": signal.name,
        "unit": signal.unit,
        "quantity": signal.quantity,
        "fs": signal.fs,
        "t0": signal.t0,
        "source": signal.source,
        "meta": signal.meta,
        "history": [step.to_dict() for step in signal.history],
    }
    text = json.dumps(info, default=_jsonable)
    if len(text.encode()) > MAX_METADATA_BYTES:
        field, size = _largest_field({k: v for k, v in info.items() if k != "meta"} | signal.meta)
        msg = (
            f"{signal.source or path}: header field {field!r} of channel {signal.name[:40]!r} "
            f"holds {size / 2**20:.1f} MiB; the store keeps at most "
            f"{MAX_METADATA_BYTES / 2**20:g} MiB of metadata per signal: shorten that field "
            "in the raw file (or export the file without it)"
        )
        raise StoreError(msg)
    schema = pa.schema([("value", pa.float64())], metadata={_META_KEY: text})
    # one row group per slice: memory stays at one slice, whatever the recording's length
    # float64 samples: no dictionary (a hash of every distinct value, given up after 1 MiB
    # anyway), the bytes of each value split into streams before zstd (exponents and high
    # mantissa bytes compress, the noise does not): a third of the time, 20 % smaller
    with pq.ParquetWriter(
        path, schema, compression="zstd", use_dictionary=False, use_byte_stream_split=True
    ) as writer:
        for start in range(0, max(signal.npts, 1), ROW_GROUP):
            chunk = signal.data[start : start + ROW_GROUP]
            writer.write_table(
                pa.table({"value": pa.array(chunk, type=pa.float64())}, schema=schema)
            )
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def read_back(path: Path) -> FileDigest:
    """Read a file written by :func:`write_signal` back, whole, and return its digest.

    Raises
    ------
    StoreError
        When the file cannot be parsed as a signal file.
    """
    data = Path(path).read_bytes()
    _parse(data, Path(path))
    return FileDigest(sha256=hashlib.sha256(data).hexdigest(), size=len(data))


def load_signal(source: str | os.PathLike[str] | SignalRecord) -> Signal:
    """Read a signal written by :func:`write_signal`.

    Given a :class:`SignalRecord` (what the campaign code passes), the bytes read are checked
    against the catalog (:meth:`SignalRecord.load`); given a path, the file is read as it is
    (a signal file outside any catalog).
    """
    if isinstance(source, SignalRecord):
        return source.load()
    path = Path(source)
    try:
        data = path.read_bytes()
    except OSError as exc:
        msg = f"{path}: cannot read the signal file ({exc.strerror or exc})"
        raise StoreError(msg) from None
    return _parse(data, path)


def _parse(data: bytes, path: Path) -> Signal:
    try:
        table = pq.read_table(pa.BufferReader(data))
        info = json.loads(table.schema.metadata[_META_KEY])
        values = table.column("value").to_numpy()
    except (OSError, KeyError, ValueError, TypeError, pa.ArrowException) as exc:
        msg = f"{path}: not a readable validate signal file ({exc})"
        raise StoreError(msg) from None
    history = tuple(Step(name=s["name"], params=s["params"]) for s in info.get("history", []))
    return Signal(
        data=values,
        fs=info["fs"],
        t0=info["t0"],
        name=info["name"],
        unit=info["unit"],
        quantity=info["quantity"],
        source=info["source"],
        meta=info["meta"],
        history=history,
    )


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    msg = f"cannot store {type(value).__name__} in signal metadata"
    raise TypeError(msg)


def _largest_field(value: Any, prefix: str = "") -> tuple[str, int]:
    """The dotted name and JSON size of the largest leaf field of ``value``."""
    if isinstance(value, dict) and value:
        sizes = {k: len(json.dumps(v, default=_jsonable).encode()) for k, v in value.items()}
        key = max(sizes, key=sizes.__getitem__)
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value[key], dict) and value[key]:
            return _largest_field(value[key], name)
        return name, sizes[key]
    return prefix, len(json.dumps(value, default=_jsonable).encode())
