"""The bytes of a raw file as an ingest reads them: once, hashed, the same for every reader.

An ingest records the SHA-256 of each raw file beside what the readers parsed from it; the
two must belong together, even when the file changes on disk while it is read (a logger
still writing, a copy under way). Within :func:`snapshot` the file is read once into memory
and hashed in a thread beside the parse (``hashlib`` releases the GIL), and every read this
package's readers make of it goes through this module (:func:`open_binary`,
:func:`open_text`, :func:`read_whole`, :func:`source` for pandas, :func:`size`): the sniffer,
the header, the data and the checks all see those bytes, and the hash is theirs. A reader
that gives the path to a library opening the file itself (pyuff) says so with
:func:`read_otherwise`; the ingest then hashes the file on disk again after the read and
compares. Outside a snapshot (``validate.read``, ``validate inspect``; a file larger than
:data:`MAX_SNAPSHOT_BYTES`) these functions read the file as it is.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import io
import os
import stat
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import BinaryIO, TextIO

__all__ = [
    "MAX_SNAPSHOT_BYTES",
    "Snapshot",
    "file_kind",
    "open_binary",
    "open_text",
    "read_otherwise",
    "read_whole",
    "release",
    "size",
    "snapshot",
    "source",
]

MAX_SNAPSHOT_BYTES = 256 * 1024 * 1024
"""Largest raw file an ingest holds in memory whole; the readers read larger ones in chunks
(:data:`validate.io._common.CHUNKED_ABOVE_BYTES` is this), and the ingest hashes them before
and after the read instead."""


class Snapshot:
    """The bytes of one raw file, read once, with their SHA-256 (computed in a thread)."""

    def __init__(self, path: str | os.PathLike[str], data: bytes, pool: ThreadPoolExecutor):
        self.key = _key(path)
        self.data: bytes | None = data
        """The bytes (None once released: :func:`release`)."""
        self.otherwise = False
        """True once a reader read the file itself (:func:`read_otherwise`)."""
        self._sha256: Future[str] = pool.submit(lambda: hashlib.sha256(data).hexdigest())

    def sha256(self) -> str:
        """The SHA-256 of :attr:`data` (waiting for the thread)."""
        return self._sha256.result()


_ACTIVE: contextvars.ContextVar[Snapshot | None] = contextvars.ContextVar(
    "validate_raw_snapshot", default=None
)


def _key(path: str | os.PathLike[str]) -> str:
    return os.path.realpath(Path(path))


@contextlib.contextmanager
def snapshot(path: str | os.PathLike[str]) -> Iterator[Snapshot]:
    """Read ``path`` once and serve every read of it by this package's readers from those
    bytes within the block.

    Raises
    ------
    OSError
        When the file cannot be read.
    """
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="sha256") as pool:
        with open(path, "rb") as fh:
            served = Snapshot(path, fh.read(), pool)  # no other reference: release frees it
        token = _ACTIVE.set(served)
        try:
            yield served
        finally:
            _ACTIVE.reset(token)


def _served(path: str | os.PathLike[str]) -> bytes | None:
    """The snapshot's bytes of ``path``; None outside a snapshot of it."""
    active = _ACTIVE.get()
    if active is None or active.key != _key(path):
        return None
    if active.data is None:  # released: a later read goes to the disk, which is hashed again
        active.otherwise = True
    return active.data


def release(path: str | os.PathLike[str]) -> None:
    """Within a :func:`snapshot` of ``path``: the readers are done with its bytes, whose
    memory goes as soon as they are hashed (a read after this one reads the file on disk and
    counts as :func:`read_otherwise`)."""
    active = _ACTIVE.get()
    if active is not None and active.key == _key(path):
        active.data = None


def read_whole(path: str | os.PathLike[str]) -> bytes:
    """The bytes of ``path``."""
    data = _served(path)
    if data is not None:
        return data
    with open(path, "rb") as fh:
        return fh.read()


def open_binary(path: str | os.PathLike[str]) -> BinaryIO:
    """``path`` opened for reading bytes (seekable)."""
    data = _served(path)
    if data is not None:
        return io.BytesIO(data)  # shares the bytes until written to
    return open(path, "rb")


def open_text(path: str | os.PathLike[str], *, encoding: str, newline: str | None = None) -> TextIO:
    """``path`` opened for reading text, as ``open(path, encoding=..., newline=...)``."""
    data = _served(path)
    if data is not None:
        return io.TextIOWrapper(io.BytesIO(data), encoding=encoding, newline=newline)
    return open(path, encoding=encoding, newline=newline)


def source(path: str | os.PathLike[str]) -> str | os.PathLike[str] | BinaryIO:
    """What to give a library that reads files or file objects (``pandas.read_csv``)."""
    data = _served(path)
    return io.BytesIO(data) if data is not None else path


def size(path: str | os.PathLike[str]) -> int:
    """The size of ``path`` in bytes."""
    data = _served(path)
    return len(data) if data is not None else os.path.getsize(path)


def read_otherwise(path: str | os.PathLike[str]) -> None:
    """Within a :func:`snapshot` of ``path``: the caller parses the file from a read of its
    own (a library that opens the path), which the snapshot's hash does not vouch for."""
    active = _ACTIVE.get()
    if active is not None and active.key == _key(path):
        active.otherwise = True


def file_kind(path: str | os.PathLike[str]) -> str:
    """``"file"`` for a regular file (or a link to one), ``"missing"``, or what it is instead
    (``"directory"``, ``"FIFO"``, ``"socket"``, ``"device"``); never opens it (a FIFO would
    block the read, a device never end it)."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "missing"
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISDIR(mode):
        return "directory"
    if stat.S_ISFIFO(mode):
        return "FIFO"
    return "socket" if stat.S_ISSOCK(mode) else "device"
