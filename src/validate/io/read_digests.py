"""The SHA-256 of the bytes a reader parsed, for an ingest that must know them.

An ingest records the SHA-256 of each raw file and refuses a file that changed while it was
read: it hashes the file before reading it and checks, after the read, that the bytes the
reader parsed are those bytes. A reader that reads a whole file into memory at once (the
fast path of :func:`validate.io._common.load_table`) calls :func:`read_whole`; within
:func:`collecting`, that hashes the very bytes it returns, in a thread beside the parse
(``hashlib`` releases the GIL), so the check needs no second pass over the file. Outside
:func:`collecting` (``validate.read``, ``validate inspect``) :func:`read_whole` only reads.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import os
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

__all__ = ["ReadDigests", "collecting", "read_otherwise", "read_whole"]


class ReadDigests:
    """The digests of the whole-file reads made while :func:`collecting` was active."""

    def __init__(self) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sha256")
        self._futures: dict[str, list[Future[str]]] = {}
        self._otherwise: set[str] = set()

    def add(self, path: str | os.PathLike[str], data: bytes) -> None:
        """Hash ``data``, read whole from ``path``, in the background."""
        future = self._pool.submit(lambda: hashlib.sha256(data).hexdigest())
        self._futures.setdefault(_key(path), []).append(future)

    def read_otherwise(self, path: str | os.PathLike[str]) -> None:
        """Note that ``path`` is (also) parsed from another read than :func:`read_whole`."""
        self._otherwise.add(_key(path))

    def parsed(self, path: str | os.PathLike[str]) -> tuple[str, ...]:
        """The SHA-256 of each whole read of ``path`` (waiting for them); empty when the
        reader read it otherwise as well (in lines, in chunks, through another library:
        :func:`read_otherwise`), or only otherwise."""
        if _key(path) in self._otherwise:
            return ()
        return tuple(f.result() for f in self._futures.get(_key(path), []))

    def close(self) -> None:
        self._pool.shutdown(wait=True)


_ACTIVE: contextvars.ContextVar[ReadDigests | None] = contextvars.ContextVar(
    "validate_read_digests", default=None
)


def _key(path: str | os.PathLike[str]) -> str:
    return os.path.realpath(Path(path))


@contextlib.contextmanager
def collecting() -> Iterator[ReadDigests]:
    """Hash every whole-file read (:func:`read_whole`) made within the block."""
    digests = ReadDigests()
    token = _ACTIVE.set(digests)
    try:
        yield digests
    finally:
        _ACTIVE.reset(token)
        digests.close()


def read_otherwise(path: str | os.PathLike[str]) -> None:
    """Within :func:`collecting`: the caller parses ``path`` from a read of its own (a
    library that opens the file), so the digests of its whole reads do not vouch for what
    was parsed (:meth:`ReadDigests.parsed` is empty for it)."""
    digests = _ACTIVE.get()
    if digests is not None:
        digests.read_otherwise(path)


def read_whole(path: str | os.PathLike[str]) -> bytes:
    """The bytes of ``path``, read at once (hashed beside the caller within
    :func:`collecting`)."""
    with open(path, "rb") as fh:
        data = fh.read()
    digests = _ACTIVE.get()
    if digests is not None:
        digests.add(path, data)
    return data
