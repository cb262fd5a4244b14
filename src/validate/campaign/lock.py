"""The store lock: one ingest at a time in a campaign store.

``.validate/lock`` is locked with ``fcntl.flock(LOCK_EX | LOCK_NB)`` (``msvcrt.locking`` on
Windows). The operating system holds that lock for the open file and drops it when the holder
exits, however it exits (``kill -9`` included): there is no stale lock to detect and no
takeover to race, and a pid left in the file by a process that is gone (or by an older
validate) blocks nothing. The lock file is never removed while the store exists; the one
exception is a first ingest that fails, which removes the store folder it created, lock file
included, while it still holds the lock. A process that has locked a file which is no longer
the one at the path (removed that way) lets it go and tries again on the new one.

The holder writes its pid into the file after it holds the lock, only for the message of a
process that finds the store locked; the pid never decides anything (it stays in the file
after the holder is gone).
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
import time
from typing import TYPE_CHECKING

from validate.errors import StoreError

if sys.platform == "win32":  # pragma: no cover - exercised on Windows only
    import msvcrt
else:
    import fcntl

if TYPE_CHECKING:
    from validate.campaign.store import Store

__all__ = ["StoreLock"]

_ATTEMPTS = 5
_PID_WAIT_S = 0.2
"""How long a process that finds the store locked waits for the holder's pid to appear."""
_PID_WIDTH = 12
_WINDOWS_OFFSET = 1 << 30
"""The byte locked on Windows: past the pid text, since a Windows lock also bars reading."""


class StoreLock:
    """An exclusive lock on a store, held for the duration of a ``with`` block.

    Parameters
    ----------
    store : Store
        The store to lock; its folder is created when missing (``created_dir`` tells).

    Raises
    ------
    StoreError
        On entering, when another process (or another ``StoreLock`` in this process) holds
        the lock, or when the store path or the lock file is unusable (a symbolic link, a
        folder, ...).
    """

    def __init__(self, store: Store) -> None:
        self.store = store
        self.path = store.lock_path
        self.created_dir = False
        self._fd: int | None = None

    def __enter__(self) -> StoreLock:
        try:
            os.mkdir(self.store.dir)
            self.created_dir = True
        except FileExistsError:
            pass
        except OSError as exc:
            msg = f"{self.store.dir}: cannot create the store folder ({exc.strerror or exc})"
            raise StoreError(msg) from None
        self.store.check()
        for _ in range(_ATTEMPTS):
            fd = self._open()
            if not _try_lock(fd, self.path):
                holder = _holder(fd)
                os.close(fd)
                pid = "unknown" if holder is None else str(holder)
                msg = (
                    f"{self.path}: the store is locked by another validate process "
                    f"(pid {pid}); wait for it to finish"
                )
                raise StoreError(msg)
            if _same_file(fd, self.path):
                _write_pid(fd)
                self._fd = fd
                return self
            _unlock(fd)  # a failed first ingest removed this file: try the new one
            os.close(fd)
        msg = f"{self.path}: could not take the store lock (the lock file kept changing); try again"
        raise StoreError(msg)

    def __exit__(self, *exc: object) -> None:
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        with contextlib.suppress(OSError):
            _unlock(fd)
        os.close(fd)

    def discard(self) -> None:
        """Remove the lock file, and the store folder when this lock created it and it is
        empty, while the lock is still held (a first ingest that failed leaves no store)."""
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        if self.created_dir:
            with contextlib.suppress(OSError):
                self.store.dir.rmdir()

    def _open(self) -> int:
        flags = os.O_RDWR | os.O_CREAT
        for name in ("O_NOFOLLOW", "O_CLOEXEC", "O_BINARY"):
            flags |= getattr(os, name, 0)
        try:
            fd = os.open(self.path, flags, 0o644)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                msg = f"{self.path}: is a symbolic link; remove it (the lock must be a plain file)"
            elif isinstance(exc, IsADirectoryError):
                msg = f"{self.path}: is a folder, not a regular file; remove it and run again"
            else:
                msg = f"{self.path}: cannot open the store lock ({exc.strerror or exc})"
            raise StoreError(msg) from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            msg = f"{self.path}: is not a regular file; remove it and run again"
            raise StoreError(msg)
        return fd


def _try_lock(fd: int, path: os.PathLike[str]) -> bool:
    """Take the lock without waiting; False when another open file holds it."""
    try:
        if sys.platform == "win32":  # pragma: no cover
            os.lseek(fd, _WINDOWS_OFFSET, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        else:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if sys.platform == "win32" or exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        os.close(fd)
        msg = f"{path}: cannot lock the store ({exc.strerror or exc})"
        raise StoreError(msg) from None
    return True


def _unlock(fd: int) -> None:
    if sys.platform == "win32":  # pragma: no cover
        os.lseek(fd, _WINDOWS_OFFSET, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)


def _same_file(fd: int, path: os.PathLike[str]) -> bool:
    """True when ``fd`` is still the file at ``path`` (it has not been removed meanwhile)."""
    try:
        at_path = os.stat(path, follow_symlinks=False)
    except OSError:
        return False
    held = os.fstat(fd)
    return (held.st_dev, held.st_ino) == (at_path.st_dev, at_path.st_ino)


def _write_pid(fd: int) -> None:
    """Overwrite the pid in one write of fixed width (a reader never sees it half written or
    empty); the previous holder's pid stays until then and is only ever shown, never used."""
    text = f"{os.getpid():>{_PID_WIDTH - 1}}\n".encode()
    os.lseek(fd, 0, os.SEEK_SET)
    os.write(fd, text)
    os.ftruncate(fd, len(text))


def _holder(fd: int) -> int | None:
    """The pid the holder wrote, waiting briefly for it (it writes right after locking)."""
    deadline = time.monotonic() + _PID_WAIT_S
    while True:
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            text = os.read(fd, _PID_WIDTH).decode("ascii", "replace").strip()
        except OSError:
            return None
        if text:
            return int(text) if text.isdigit() else None
        if time.monotonic() > deadline:
            return None
        time.sleep(0.005)
