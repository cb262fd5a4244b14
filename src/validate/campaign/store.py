"""The campaign store: an SQLite catalog and one Parquet file per stored signal.

Layout inside a campaign folder::

    .validate/
      catalog.sqlite          campaigns, runs, versions (raw file SHA-256, size, format,
                              reader version and options, ingest time), signals (each
                              Parquet file's SHA-256 and size), ingests
      signals/<run>/v<N>-<sha12>-<k>.parquet    the channel the run selects (k: its
                              position in the raw file); the other channels are not stored
      lock                    locked by a running ingest (see :mod:`validate.campaign.lock`)

The catalog is the single source of truth: a file in ``signals/`` named like a signal file that
no catalog row names (left by an ingest that was killed before its commit) is ignored and
removed by the next ingest; nothing else is ever removed. Signal files are written under
temporary names, fsynced, read back and renamed into place before the catalog transaction
that names them commits, so a catalog row always points at a complete, readable file.

The store proves its content: every load checks the file's size and SHA-256 against the
catalog, so a missing, altered or swapped file raises :class:`StoreError` instead of giving
values (``validate status`` shows the run as ``damaged``; ``validate ingest`` re-creates the
file from the raw file). Nothing inside the store may be a symbolic link: the store never
reads or writes outside the campaign folder.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import sqlite3
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from validate.campaign.lock import StoreLock
from validate.campaign.signal_files import (
    MAX_METADATA_BYTES,
    SIGNAL_NAME,
    FileDigest,
    SignalRecord,
    load_signal,
    read_back,
    write_signal,
)
from validate.errors import StoreError

__all__ = [
    "MAX_METADATA_BYTES",
    "SIGNAL_NAME",
    "STORE_DIR",
    "FileDigest",
    "SignalRecord",
    "Store",
    "StoreLock",
    "VersionRecord",
    "load_signal",
    "read_back",
    "write_signal",
]

STORE_DIR = ".validate"
SCHEMA_VERSION = 2
"""2: ``versions.reader_options``, ``signals.sha256`` and ``signals.bytes`` (schema 1 catalogs
are migrated by the next ingest; their versions count as read with unknown options)."""
_ADDED_COLUMNS = (  # schema 1 -> 2; NULL means "not known": never up to date, never verified
    ("versions", "reader_options", "TEXT"),
    ("signals", "sha256", "TEXT"),
    ("signals", "bytes", "INTEGER"),
)
_CATALOG_TEMP = re.compile(r"\.catalog-\d+\.sqlite(?:-journal|-wal|-shm)?")
_SIGNAL_TEMP = re.compile(r"\.tmp-\d+-" + SIGNAL_NAME.pattern)
_CORRUPT = (11, 26)  # SQLITE_CORRUPT, SQLITE_NOTADB

MANIFEST_KEY = "manifest"
"""The catalog's ``meta`` key naming the manifest file whose store it is (``campaign.toml``)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS campaigns (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    title TEXT NOT NULL,
    created_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS ingests (
    id INTEGER PRIMARY KEY,
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    started_at TEXT NOT NULL,
    finished_at TEXT NOT NULL,
    tool_version TEXT NOT NULL,
    command TEXT NOT NULL,
    versions_added INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    run_id TEXT NOT NULL,
    UNIQUE (campaign_id, run_id)
);
CREATE TABLE IF NOT EXISTS versions (
    id INTEGER PRIMARY KEY,
    run_pk INTEGER NOT NULL REFERENCES runs(id),
    version INTEGER NOT NULL,
    raw_path TEXT NOT NULL,
    sha256 TEXT NOT NULL,
    size INTEGER NOT NULL,
    mtime_ns INTEGER NOT NULL,
    format TEXT NOT NULL,
    reader_version TEXT NOT NULL,
    channel TEXT NOT NULL,
    speed_kmh REAL NOT NULL,
    ingest_id INTEGER NOT NULL REFERENCES ingests(id),
    ingested_at TEXT NOT NULL,
    reader_options TEXT,
    UNIQUE (run_pk, version)
);
CREATE TABLE IF NOT EXISTS signals (
    id INTEGER PRIMARY KEY,
    version_id INTEGER NOT NULL REFERENCES versions(id),
    position INTEGER NOT NULL,
    name TEXT NOT NULL,
    selected INTEGER NOT NULL,
    unit TEXT NOT NULL,
    quantity TEXT NOT NULL,
    fs REAL NOT NULL,
    t0 REAL NOT NULL,
    npts INTEGER NOT NULL,
    file TEXT NOT NULL UNIQUE,
    meta_json TEXT NOT NULL,
    sha256 TEXT,
    bytes INTEGER,
    UNIQUE (version_id, position)
);
"""


@dataclass(frozen=True, kw_only=True)
class VersionRecord:
    """One ingested version of a run's raw file."""

    run_id: str
    version: int
    raw_path: str
    sha256: str
    size: int
    mtime_ns: int
    format: str
    reader_version: str
    reader_options: str | None
    """The reader options as canonical JSON; None when unknown (a schema 1 catalog)."""
    channel: str
    speed_kmh: float
    ingested_at: str
    signals: tuple[SignalRecord, ...]

    @property
    def selected(self) -> SignalRecord:
        """The signal the run uses (its ``channel``)."""
        for signal in self.signals:
            if signal.selected:
                return signal
        msg = f"run {self.run_id!r} version {self.version}: no selected signal in the catalog"
        raise StoreError(msg)


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISREG, "a file"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "a device"


class Store:
    """The store of one campaign folder.

    Parameters
    ----------
    root : path-like
        The campaign folder; the store lives in ``root/.validate``.

    Notes
    -----
    Opening never creates anything; :meth:`connect` with ``create=True`` does. Every access
    first checks the store path (:meth:`check`).
    """

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        self.dir = self.root / STORE_DIR
        self.catalog = self.dir / "catalog.sqlite"
        self.signals_dir = self.dir / "signals"
        self.lock_path = self.dir / "lock"

    @property
    def exists(self) -> bool:
        """True when a catalog has been written (after :meth:`check`, which may raise)."""
        self.check()
        return self.catalog.is_file()

    def check(self) -> None:
        """Refuse a store path that is unsafe or unusable.

        Raises
        ------
        StoreError
            When ``.validate``, ``signals``, a run folder, the catalog or the lock is a
            symbolic link, ``.validate`` or ``signals`` is not a folder, or the catalog or
            the lock is not a regular file.
        """
        for path, folder in (
            (self.dir, True),
            (self.signals_dir, True),
            (self.catalog, False),
            (self.lock_path, False),
        ):
            try:
                mode = os.lstat(path).st_mode
            except (FileNotFoundError, NotADirectoryError):
                continue
            except OSError as exc:
                msg = f"{path}: cannot be examined ({exc.strerror or exc})"
                raise StoreError(msg) from None
            if stat.S_ISLNK(mode):
                msg = (
                    f"{path}: is a symbolic link; the campaign store must lie inside the "
                    f"campaign folder: replace the link by the {'folder' if folder else 'file'} "
                    "itself"
                )
                raise StoreError(msg)
            if folder and not stat.S_ISDIR(mode):
                msg = (
                    f"{path}: is {_kind(mode)}, not a folder, but the campaign store needs a "
                    f"folder here; move it aside and run `validate ingest {self.root}` again"
                )
                raise StoreError(msg)
            if not folder and not stat.S_ISREG(mode):
                msg = f"{path}: is {_kind(mode)}, not a regular file; remove it and run again"
                raise StoreError(msg)
        with contextlib.suppress(FileNotFoundError), os.scandir(self.signals_dir) as entries:
            for entry in entries:
                if entry.is_symlink():
                    msg = (
                        f"{entry.path}: is a symbolic link; the campaign store must lie inside "
                        "the campaign folder: replace the link by the folder itself"
                    )
                    raise StoreError(msg)

    def run_folder(self, run_id: str) -> Path:
        """The folder of a run's signal files, a direct child of ``signals/``.

        Raises
        ------
        StoreError
            When ``run_id`` would place it anywhere else (``.``, ``..``, a ``/``).
        """
        folder = self.signals_dir / run_id
        if (
            run_id in ("", ".", "..")
            or Path(run_id).name != run_id
            or "/" in run_id
            or "\\" in run_id
            or folder.resolve().parent != self.signals_dir.resolve()
        ):
            msg = (
                f"{folder}: the folder of run {run_id!r} is not a direct child of "
                f"{self.signals_dir}; give the run an id that is a plain name"
            )
            raise StoreError(msg)
        return folder

    @contextlib.contextmanager
    def connect(self, *, create: bool = False) -> Iterator[sqlite3.Connection]:
        """Open the catalog (autocommit mode: the caller runs explicit transactions).

        Raises
        ------
        StoreError
            When there is no catalog (and not ``create``), the catalog is damaged (the
            message says how to recover) or was written by a newer validate.
        """
        if not self.exists:
            if not create:
                msg = f"{self.catalog}: no catalog (run `validate ingest {self.root}` first)"
                raise StoreError(msg)
            try:
                self._create_catalog()
            except (OSError, sqlite3.Error) as exc:
                msg = f"{self.catalog}: cannot create the catalog ({exc})"
                raise StoreError(msg) from None
        try:
            con = sqlite3.connect(self.catalog, isolation_level=None, timeout=30.0)
        except sqlite3.Error as exc:
            msg = f"{self.catalog}: cannot open the catalog ({exc})"
            raise StoreError(msg) from None
        try:
            con.execute("PRAGMA foreign_keys = ON")
            con.execute("PRAGMA synchronous = FULL")
            self._check_schema(con)
            yield con
        except sqlite3.DatabaseError as exc:
            raise self._error(exc) from None
        finally:
            con.close()

    def _error(self, exc: sqlite3.DatabaseError) -> StoreError:
        code = getattr(exc, "sqlite_errorcode", 0) & 0xFF
        text = str(exc)
        if code in _CORRUPT or text.startswith(("no such table", "no such column")):
            return self._damaged(text)
        return StoreError(f"{self.catalog}: catalog error ({text})")

    def _damaged(self, why: str) -> StoreError:
        msg = (
            f"{self.catalog}: the catalog is damaged ({why}): move {self.dir} aside and run "
            f"`validate ingest {self.root}` again; the raw files are untouched"
        )
        return StoreError(msg)

    def _check_schema(self, con: sqlite3.Connection) -> int:
        row = con.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        if row is None or not str(row[0]).isdigit() or int(row[0]) < 1:
            raise self._damaged("no schema version")
        version = int(row[0])
        if version > SCHEMA_VERSION:
            msg = (
                f"{self.catalog}: written by a newer validate (catalog schema {version}; this "
                f"validate reads schema {SCHEMA_VERSION} and older); upgrade validate"
            )
            raise StoreError(msg)
        return version

    def migrate(self, con: sqlite3.Connection) -> None:
        """Bring an older catalog to :data:`SCHEMA_VERSION`, inside the caller's transaction
        (ingest does, when it commits)."""
        if self._check_schema(con) >= SCHEMA_VERSION:
            return
        columns = self._columns(con)
        for table, column, declaration in _ADDED_COLUMNS:
            if column not in columns[table]:
                con.execute(f"ALTER TABLE {table} ADD COLUMN {column} {declaration}")
        con.execute(
            "UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),)
        )

    @staticmethod
    def _columns(con: sqlite3.Connection) -> dict[str, set[str]]:
        return {
            table: {row[1] for row in con.execute(f"PRAGMA table_info({table})")}
            for table in ("versions", "signals")
        }

    def _create_catalog(self) -> None:
        """Write an empty catalog under a temporary name and rename it into place, so that a
        catalog file, once it exists, always holds the whole schema."""
        temp = self.dir / f".catalog-{os.getpid()}.sqlite"
        with contextlib.suppress(FileNotFoundError):
            temp.unlink()
        con = sqlite3.connect(temp, isolation_level=None)
        try:
            con.executescript(_SCHEMA)
            con.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
        finally:
            con.close()
        fd = os.open(temp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(temp, self.catalog)

    def versions(self, con: sqlite3.Connection, run_id: str | None = None) -> list[VersionRecord]:
        """Every stored version (of one run, or all), oldest first."""
        columns = self._columns(con)
        options = "v.reader_options" if "reader_options" in columns["versions"] else "NULL"
        digest = "sha256, bytes" if "sha256" in columns["signals"] else "NULL, NULL"
        query = (
            "SELECT v.id, r.run_id, v.version, v.raw_path, v.sha256, v.size, v.mtime_ns, "
            f"v.format, v.reader_version, {options}, v.channel, v.speed_kmh, v.ingested_at "
            "FROM versions v JOIN runs r ON r.id = v.run_pk"
        )
        args: tuple[Any, ...] = ()
        if run_id is not None:
            query += " WHERE r.run_id = ?"
            args = (run_id,)
        query += " ORDER BY r.run_id, v.version"
        records = []
        for row in con.execute(query, args).fetchall():
            signals = tuple(
                SignalRecord(
                    run_id=row[1],
                    campaign=self.root,
                    name=s[0],
                    selected=bool(s[1]),
                    position=s[2],
                    unit=s[3],
                    quantity=s[4],
                    fs=s[5],
                    t0=s[6],
                    npts=s[7],
                    file=self._signal_path(row[1], s[8]),
                    meta=json.loads(s[9]),
                    sha256=s[10],
                    size=s[11],
                )
                for s in con.execute(
                    "SELECT name, selected, position, unit, quantity, fs, t0, npts, file, "
                    f"meta_json, {digest} FROM signals WHERE version_id = ? ORDER BY position",
                    (row[0],),
                )
            )
            records.append(
                VersionRecord(
                    run_id=row[1],
                    version=row[2],
                    raw_path=row[3],
                    sha256=row[4],
                    size=row[5],
                    mtime_ns=row[6],
                    format=row[7],
                    reader_version=row[8],
                    reader_options=row[9],
                    channel=row[10],
                    speed_kmh=row[11],
                    ingested_at=row[12],
                    signals=signals,
                )
            )
        return records

    def _signal_path(self, run_id: str, file: str) -> Path:
        """The catalog's relative file name as a path, which must be ``signals/<run>/<name>``."""
        name = file.rsplit("/", 1)[-1]
        if file != f"signals/{run_id}/{name}" or not SIGNAL_NAME.fullmatch(name):
            raise self._damaged(f"run {run_id!r} names the signal file {file[:80]!r}")
        return self.run_folder(run_id) / name

    def check_manifest(self, con: sqlite3.Connection, manifest: Path) -> None:
        """Refuse the store to a manifest other than the one whose store it is: two manifests
        in one folder would share it (its runs and versions are by run id), so each would
        read and change the other's recordings.

        Raises
        ------
        StoreError
            When the catalog names another manifest file (of this folder).
        """
        row = con.execute("SELECT value FROM meta WHERE key = ?", (MANIFEST_KEY,)).fetchone()
        if row is not None and row[0] != manifest.name:
            msg = (
                f"{self.dir}: is the store of {self.root / row[0]}, not of {manifest}; a "
                f"folder holds one campaign's store: give {manifest.name} a folder of its own"
            )
            raise StoreError(msg)

    def claim_manifest(self, con: sqlite3.Connection, manifest: Path) -> None:
        """:meth:`check_manifest`, then record ``manifest`` as the store's (in the ingest's
        transaction; a store written before this was recorded takes the first to ingest)."""
        self.check_manifest(con, manifest)
        con.execute("INSERT OR IGNORE INTO meta VALUES (?, ?)", (MANIFEST_KEY, manifest.name))

    def latest(self, con: sqlite3.Connection) -> dict[str, VersionRecord]:
        """The newest version of every run, by run id."""
        newest: dict[str, VersionRecord] = {}
        for record in self.versions(con):
            newest[record.run_id] = record
        return newest

    def referenced_files(self, con: sqlite3.Connection) -> set[Path]:
        """Every signal file the catalog names."""
        return {self.dir / row[0] for row in con.execute("SELECT file FROM signals")}

    def remove_orphans(self, referenced: set[Path]) -> None:
        """Remove what killed ingests left behind (call it holding the lock): temporary
        catalogs, temporary signal files and signal files that no catalog row names. Only
        regular files named like the store's own, in the store's own folders, are removed; a
        symbolic link is never followed nor removed."""
        for entry in _scan(self.dir):
            if _CATALOG_TEMP.fullmatch(entry.name) and entry.is_file(follow_symlinks=False):
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)
        for folder in _scan(self.signals_dir):
            if not folder.is_dir(follow_symlinks=False):
                continue
            for entry in _scan(Path(folder.path)):
                if not entry.is_file(follow_symlinks=False):
                    continue
                orphan = SIGNAL_NAME.fullmatch(entry.name) and Path(entry.path) not in referenced
                if orphan or _SIGNAL_TEMP.fullmatch(entry.name):
                    with contextlib.suppress(OSError):
                        os.unlink(entry.path)


def _scan(folder: Path) -> list[os.DirEntry[str]]:
    try:
        with os.scandir(folder) as entries:
            return list(entries)
    except (FileNotFoundError, NotADirectoryError):
        return []
