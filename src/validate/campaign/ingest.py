"""``validate ingest``: read every run's raw file into the campaign store, all or nothing.

An ingest never modifies a raw file and never changes what is stored unless every run of the
manifest reads cleanly: signal files are written under temporary names, read back and renamed
into place, then one catalog transaction records them. A failing ingest removes exactly the
files and folders it created itself, nothing else.

A run is up to date when its newest version was read from the same bytes (SHA-256) with the
same reader: format, reader version, reader options (:func:`reader_options`: everything
passed to the reader) and channel. Anything else is a new version; the old versions stay
recorded. A run that is up to date but whose stored signal file is missing or altered
(``damaged`` in ``validate status``) is repaired: the file is re-created from the raw file, in
place under the same name, and its new digest recorded; the version stays the same.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import hashlib
import json
import os
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from validate._version import __version__
from validate.campaign.manifest import Manifest, RunSpec, load_manifest
from validate.campaign.recording import Recording, read_recording
from validate.campaign.store import (
    Store,
    StoreLock,
    VersionRecord,
    read_back,
    write_signal,
)
from validate.errors import CampaignError, FormatError, IngestError, StoreError, ValidateError
from validate.io import FORMATS, read, sniff
from validate.io.raw_bytes import MAX_SNAPSHOT_BYTES, file_kind, snapshot
from validate.signal import Signal

__all__ = [
    "IngestResult",
    "IngestedRun",
    "file_sha256",
    "ingest",
    "is_current",
    "raw_file_kind",
    "reader_options",
]

_CHUNK = 1 << 20


@dataclass(frozen=True, kw_only=True)
class IngestedRun:
    """A run version written (or repaired) by an ingest."""

    run_id: str
    version: int
    sha256: str
    format: str
    channel: str
    npts: int
    fs: float


@dataclass(frozen=True, kw_only=True)
class IngestResult:
    """What an ingest did: the versions it added, the damaged signal files it re-created
    (same version), and the runs it left as they were."""

    added: tuple[IngestedRun, ...]
    unchanged: tuple[str, ...]
    ingest_id: int | None
    repaired: tuple[IngestedRun, ...] = ()


@dataclass(frozen=True, kw_only=True)
class _Pending:
    """A run read and written under a temporary name: what the commit needs (no samples)."""

    run: RunSpec
    version: int
    repair: bool
    sha256: str
    size: int
    mtime_ns: int
    format: str
    reader_version: str
    reader_options: str
    position: int
    name: str
    unit: str
    quantity: str
    fs: float
    t0: float
    npts: int
    meta_json: str
    temp: Path
    final: Path
    file_sha256: str
    file_size: int

    def result(self) -> IngestedRun:
        return IngestedRun(
            run_id=self.run.id,
            version=self.version,
            sha256=self.sha256,
            format=self.format,
            channel=self.name,
            npts=self.npts,
            fs=self.fs,
        )


@dataclass
class _Undo:
    """What this ingest created, so that a failure removes exactly that and nothing else."""

    files: list[Path] = field(default_factory=list)
    folders: list[Path] = field(default_factory=list)
    catalog: Path | None = None
    committed: bool = False

    def mkdir(self, folder: Path) -> None:
        try:
            folder.mkdir()
        except FileExistsError:
            return
        self.folders.append(folder)

    def rollback(self) -> None:
        if self.committed:
            return
        for path in reversed(self.files):
            with contextlib.suppress(OSError):
                path.unlink()
        if self.catalog is not None:
            for path in (self.catalog, self.catalog.with_name(self.catalog.name + "-journal")):
                with contextlib.suppress(OSError):
                    path.unlink()
        for folder in reversed(self.folders):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only when empty


def file_sha256(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes, read in 1 MiB chunks."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def raw_file_kind(path: Path) -> str:
    """``"file"`` for a regular file (or a link to one), ``"missing"``, or what it is instead
    (:func:`validate.io.raw_bytes.file_kind`); never opens it."""
    return file_kind(path)


def reader_options(run: RunSpec) -> dict[str, object]:
    """The reader keys of ``run`` that differ from the defaults (:meth:`ReaderKeys.options
    <validate.campaign.run_keys.ReaderKeys.options>`: ``unit``, ``time_format``, ``axes``,
    ``resample``, ``start``, ...): part of the ingest key, so a change of any of them makes a
    new version."""
    return run.reader.options()


def _options_json(options: dict[str, object]) -> str:
    return json.dumps(options, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def is_current(run: RunSpec, latest: VersionRecord | None, sha: str, fmt: str | None) -> bool:
    """True when ``latest`` was read from the bytes ``sha`` exactly as ``run`` would read
    them now (format ``fmt``, its reader version, the reader options, the channel)."""
    return (
        latest is not None
        and fmt in FORMATS
        and latest.sha256 == sha
        and latest.format == fmt
        and latest.reader_version == FORMATS[fmt].VERSION
        and latest.reader_options == _options_json(reader_options(run))
        and run.channel in (None, latest.channel)
    )


def _now() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


def _select(run: RunSpec, recording: Recording) -> Signal:
    """The signal the run stores: its ``channel``, or the file's only one."""
    names = [s.name for s in recording.signals]
    if run.channel is None:
        if len(names) == 1:
            return recording.signals[0]
        msg = (
            f"{run.path}: holds {len(names)} channels ({', '.join(map(repr, names))}); "
            f"name one with channel = ... in run {run.id!r}"
        )
        raise CampaignError(msg)
    known = list(recording.channels)
    if run.channel not in known:
        msg = (
            f"{run.path}: no channel {run.channel!r} (run {run.id!r}); the file holds "
            f"{', '.join(map(repr, known))}"
        )
        raise CampaignError(msg)
    if run.channel == run.reader.speed_channel:
        msg = (
            f"{run.path}: channel {run.channel!r} is the run's speed_channel (run {run.id!r}); "
            "choose the acceleration channel"
        )
        raise CampaignError(msg)
    return recording.signal(run.channel)


def _check_raw_file(run: RunSpec) -> None:
    kind = raw_file_kind(run.path)
    if kind == "missing":
        msg = f"{run.path}: raw file of run {run.id!r} not found (file = {run.file!r})"
        raise CampaignError(msg)
    if kind != "file":
        msg = (
            f"{run.path}: the raw file of run {run.id!r} is a {kind}, not a regular file "
            f"(file = {run.file!r}); point file = ... at the exported file"
        )
        raise CampaignError(msg)


def ingest(
    campaign_dir: str | os.PathLike[str],
    *,
    progress: Callable[[str], None] | None = None,
    command: str = "",
) -> IngestResult:
    """Ingest every run of a campaign into its store.

    Parameters
    ----------
    campaign_dir : path-like
        The campaign folder holding ``campaign.toml``.
    progress : callable, optional
        Called with the run id after each run is read (for a progress bar).
    command : str
        The command line, recorded in the ingest history.

    Returns
    -------
    IngestResult
        The versions added and the signal files repaired (both empty when nothing changed:
        then nothing is written at all).

    Raises
    ------
    ValidateError
        ``ManifestError`` for a bad manifest, ``CampaignError`` for a missing raw file (or
        one that is not a regular file) or an unknown channel, ``FormatError`` for a
        malformed raw file, ``IngestError`` for a raw file that changed while it was read,
        ``StoreError`` when the store cannot be written (disk full, metadata too large, a
        symbolic link in the store, a damaged catalog) or is locked by another ingest. In
        every case the store is as it was.
    """
    manifest = load_manifest(campaign_dir)
    for run in manifest.runs:
        _check_raw_file(run)
    store = Store(manifest.root)
    store.check()
    if store.exists and not os.access(store.dir, os.W_OK):
        return _read_only(manifest, store, progress)
    undo = _Undo()
    with StoreLock(store) as lock:
        try:
            return _ingest_locked(manifest, store, progress, command, undo)
        except BaseException:
            undo.rollback()
            if lock.created_dir and not undo.committed:
                lock.discard()  # a first ingest that failed leaves no store
            raise


def _read_only(
    manifest: Manifest, store: Store, progress: Callable[[str], None] | None
) -> IngestResult:
    """A store this process may not write (a reviewer's read-only copy of a campaign): nothing
    to do when every run is up to date, as :func:`ingest` would find it (read without its
    lock, which cannot be taken there); else the run that needs ingesting is named. Was: the
    lock refused ``validate report`` on such a copy, though it writes nothing to the store.

    Raises
    ------
    StoreError
        When a run is not up to date (nothing can be written here).
    """
    with store.connect() as con:
        store.check_manifest(con, manifest.path)
        latest = store.latest(con)
    for run in manifest.runs:
        found = _read_hashed(run, latest.get(run.id))
        if found.recording is not None:
            state = "changed" if run.id in latest else "not ingested"
            msg = (
                f"{store.dir}: cannot be written, and run {run.id!r} is {state} (raw file, "
                f"reader or its stored signal); ingest a writable copy of the campaign"
            )
            raise StoreError(msg)
        if progress is not None:
            progress(run.id)
    return IngestResult(added=(), unchanged=tuple(r.id for r in manifest.runs), ingest_id=None)


def _ingest_locked(
    manifest: Manifest,
    store: Store,
    progress: Callable[[str], None] | None,
    command: str,
    undo: _Undo,
) -> IngestResult:
    latest: dict[str, VersionRecord] = {}
    referenced: set[Path] = set()
    if store.exists:
        with store.connect() as con:
            store.check_manifest(con, manifest.path)
            latest = store.latest(con)
            referenced = store.referenced_files(con)
    store.remove_orphans(referenced)
    pending: list[_Pending] = []
    unchanged: list[str] = []
    try:
        for run in manifest.runs:
            item = _prepare(run, latest.get(run.id), store, undo)
            if item is None:
                unchanged.append(run.id)
            else:
                pending.append(item)
            if progress is not None:
                progress(run.id)
        if not pending:
            return IngestResult(added=(), unchanged=tuple(unchanged), ingest_id=None)
        for item in pending:
            if not item.repair:
                if os.path.lexists(item.final):
                    msg = f"{item.final}: exists already; nothing was changed"
                    raise StoreError(msg)
                undo.files.append(item.final)
            os.replace(item.temp, item.final)
        ingest_id = _commit(manifest, store, pending, command, undo)
    except OSError as exc:
        if isinstance(exc, ValidateError):
            raise
        msg = f"{store.dir}: cannot write the store ({exc.strerror or exc}); nothing was changed"
        raise StoreError(msg) from exc
    return IngestResult(
        added=tuple(i.result() for i in pending if not i.repair),
        repaired=tuple(i.result() for i in pending if i.repair),
        unchanged=tuple(unchanged),
        ingest_id=ingest_id,
    )


@dataclass(frozen=True, kw_only=True)
class _Read:
    """A raw file read and hashed (:func:`_read_hashed`)."""

    sha256: str
    format: str
    stat: os.stat_result
    """The file's size and mtime when the read began (recorded)."""
    repair: bool
    """The newest version was read from these bytes alike: its signal file is re-created."""
    recording: Recording | None
    """None when the newest version is up to date and intact: nothing to do."""


def _read_hashed(run: RunSpec, latest: VersionRecord | None) -> _Read:
    """The raw file of ``run`` read and hashed.

    A file of at most :data:`~validate.io.raw_bytes.MAX_SNAPSHOT_BYTES` is read once into
    memory (:func:`~validate.io.raw_bytes.snapshot`) and every reader parses those bytes, so
    the hash is of what was parsed; for a reader that opens the file itself (pyuff), and for
    a larger file, the file is hashed before and after the read instead, and the two must
    agree. Either way a file whose size or mtime changed meanwhile is refused.

    Raises
    ------
    IngestError
        For a file that changed while it was read, or of no known format.
    """
    before = run.path.stat()
    with contextlib.ExitStack() as stack:
        snap = None
        if before.st_size <= MAX_SNAPSHOT_BYTES:
            snap = stack.enter_context(snapshot(run.path))
            sha = ""  # hashed beside the parse; waited for first only where needed
        else:
            sha = file_sha256(run.path)
        fmt = run.format or sniff(run.path)
        current = False
        if latest is not None and latest.size == before.st_size:  # may be up to date
            if snap is not None:  # the snapshot's hash, waited for before the parse
                sha = snap.sha256()
            current = is_current(run, latest, sha, fmt)
            if current and latest.selected.problem() is None:
                return _Read(sha256=sha, format=str(fmt), stat=before, repair=True, recording=None)
        if fmt is None:
            msg = f"{run.path}: not a known export format (run {run.id!r}); set format = ..."
            read(run.path)  # raises the reader's own, more precise reason
            raise IngestError(msg)
        try:
            recording = read_recording(
                run.path, run.reader, format=fmt, select=run.channel, reader=read
            )
        except FormatError as exc:  # several runs may read one file, each its own window
            raise type(exc)(f"{exc} (run {run.id!r})") from None
        if snap is not None:
            sha = snap.sha256()
        read_again = snap is None or snap.otherwise
    after = run.path.stat()
    # a reader that opened the file itself: the file hashed again must be the bytes hashed
    # (a rewrite within the mtime granularity keeps size and mtime)
    if (after.st_size, after.st_mtime_ns) != (before.st_size, before.st_mtime_ns) or (
        read_again and file_sha256(run.path) != sha
    ):
        msg = f"{run.path}: the file changed while it was read (run {run.id!r}); ingest again"
        raise IngestError(msg)
    # the bytes read are those hashed first (else the check above refused the file)
    return _Read(sha256=sha, format=fmt, stat=before, repair=current, recording=recording)


def _prepare(
    run: RunSpec, latest: VersionRecord | None, store: Store, undo: _Undo
) -> _Pending | None:
    found = _read_hashed(run, latest)
    recording = found.recording
    if recording is None:
        return None
    sha, repair = found.sha256, found.repair
    options = reader_options(run)
    signal = _select(run, recording)
    position = recording.position(signal.name)
    del recording  # only the selected channel is stored
    if repair and latest is not None:
        version, final = latest.version, latest.selected.file
    else:
        version = (latest.version + 1) if latest is not None else 1
        final = store.run_folder(run.id) / f"v{version}-{sha[:12]}-{position}.parquet"
    try:
        undo.mkdir(store.signals_dir)
        undo.mkdir(final.parent)
    except OSError as exc:
        msg = (
            f"{store.signals_dir}: cannot create the signal folder of run {run.id[:60]!r} "
            f"({exc.strerror or exc}); nothing was changed"
        )
        raise StoreError(msg) from None
    temp = final.with_name(f".tmp-{os.getpid()}-{final.name}")
    undo.files.append(temp)
    write_signal(signal, temp)
    try:
        digest = read_back(temp)
    except StoreError as exc:
        msg = (
            f"{run.path}: the stored signal of run {run.id!r} cannot be read back ({exc}); "
            "nothing was changed"
        )
        raise StoreError(msg) from None
    return _Pending(
        run=run,
        version=version,
        repair=repair,
        sha256=sha,
        size=found.stat.st_size,
        mtime_ns=found.stat.st_mtime_ns,
        format=found.format,
        reader_version=FORMATS[found.format].VERSION,
        reader_options=_options_json(options),
        position=position,
        name=signal.name,
        unit=signal.unit,
        quantity=signal.quantity,
        fs=signal.fs,
        t0=signal.t0,
        npts=signal.npts,
        meta_json=json.dumps(signal.meta, default=str),
        temp=temp,
        final=final,
        file_sha256=digest.sha256,
        file_size=digest.size,
    )


def _commit(
    manifest: Manifest, store: Store, pending: list[_Pending], command: str, undo: _Undo
) -> int:
    now = _now()
    if not store.exists:
        undo.catalog = store.catalog
    with store.connect(create=True) as con:
        con.execute("BEGIN IMMEDIATE")
        try:
            store.migrate(con)
            store.claim_manifest(con, manifest.path)
            con.execute(
                "INSERT OR IGNORE INTO campaigns (name, title, created_at) VALUES (?,?,?)",
                (manifest.name, manifest.title, now),
            )
            campaign_id = con.execute(
                "SELECT id FROM campaigns WHERE name = ?", (manifest.name,)
            ).fetchone()[0]
            added = sum(not item.repair for item in pending)
            cur = con.execute(
                "INSERT INTO ingests (campaign_id, started_at, finished_at, tool_version, "
                "command, versions_added) VALUES (?,?,?,?,?,?)",
                (campaign_id, now, _now(), __version__, command, added),
            )
            ingest_id = _inserted_id(cur)
            for item in pending:
                if item.repair:
                    _record_repair(con, store, item)
                else:
                    _record_version(con, store, item, campaign_id, ingest_id, now)
            con.execute("COMMIT")
            undo.committed = True
        except BaseException:
            with contextlib.suppress(Exception):
                con.execute("ROLLBACK")
            raise
    return ingest_id


def _inserted_id(cur: sqlite3.Cursor) -> int:
    """The id of the row that the INSERT just run on ``cur`` added."""
    if cur.lastrowid is None:
        msg = "the store's catalog gave no row id for an INSERT"
        raise StoreError(msg)
    return cur.lastrowid


def _record_version(
    con: sqlite3.Connection,
    store: Store,
    item: _Pending,
    campaign_id: int,
    ingest_id: int,
    now: str,
) -> None:
    con.execute(
        "INSERT OR IGNORE INTO runs (campaign_id, run_id) VALUES (?,?)",
        (campaign_id, item.run.id),
    )
    run_pk = con.execute(
        "SELECT id FROM runs WHERE campaign_id = ? AND run_id = ?",
        (campaign_id, item.run.id),
    ).fetchone()[0]
    cur = con.execute(
        "INSERT INTO versions (run_pk, version, raw_path, sha256, size, mtime_ns, format, "
        "reader_version, reader_options, channel, speed_kmh, ingest_id, ingested_at) "
        "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)",
        (
            run_pk,
            item.version,
            item.run.file,
            item.sha256,
            item.size,
            item.mtime_ns,
            item.format,
            item.reader_version,
            item.reader_options,
            item.name,
            item.run.speed_kmh,
            ingest_id,
            now,
        ),
    )
    con.execute(
        "INSERT INTO signals (version_id, position, name, selected, unit, quantity, fs, t0, "
        "npts, file, meta_json, sha256, bytes) VALUES (?,?,?,1,?,?,?,?,?,?,?,?,?)",
        (
            _inserted_id(cur),
            item.position,
            item.name,
            item.unit,
            item.quantity,
            item.fs,
            item.t0,
            item.npts,
            item.final.relative_to(store.dir).as_posix(),
            item.meta_json,
            item.file_sha256,
            item.file_size,
        ),
    )


def _record_repair(con: sqlite3.Connection, store: Store, item: _Pending) -> None:
    cur = con.execute(
        "UPDATE signals SET name = ?, unit = ?, quantity = ?, fs = ?, t0 = ?, npts = ?, "
        "meta_json = ?, sha256 = ?, bytes = ? WHERE file = ?",
        (
            item.name,
            item.unit,
            item.quantity,
            item.fs,
            item.t0,
            item.npts,
            item.meta_json,
            item.file_sha256,
            item.file_size,
            item.final.relative_to(store.dir).as_posix(),
        ),
    )
    if cur.rowcount != 1:
        msg = f"{item.final}: not in the catalog any more; ingest again"
        raise StoreError(msg)
