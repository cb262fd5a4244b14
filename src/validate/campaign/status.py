"""``validate status``: the state of every manifest run against the store."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from typing import Any, Literal, get_args

from validate.campaign.ingest import file_sha256, is_current, raw_file_kind
from validate.campaign.manifest import load_manifest
from validate.campaign.store import Store, VersionRecord
from validate.io import sniff

__all__ = ["STATES", "RunState", "RunStatus", "campaign_status"]

RunState = Literal["not_ingested", "ingested", "changed", "damaged", "missing", "not_a_file"]
STATES: tuple[RunState, ...] = get_args(RunState)
"""The values of :attr:`RunStatus.state`. ``changed``: the raw file, or the way the manifest
reads it (format, reader version, reader options such as ``unit``, channel), differs from the
newest ingested version; ``damaged``: the raw file is unchanged but the stored signal file of
the newest version is missing or does not match its SHA-256 (``validate ingest`` re-creates
it); ``missing``: the raw file is gone; ``not_a_file``: the raw path is a folder, a FIFO or a
device instead of a file."""


@dataclass(frozen=True, kw_only=True)
class RunStatus:
    """The state of one manifest run; the signal fields describe the newest stored version."""

    id: str
    state: RunState
    file: str
    sha256: str | None
    format: str | None
    channel: str | None
    fs: float | None
    npts: int | None
    duration: float | None
    unit: str | None
    versions: int

    def to_dict(self) -> dict[str, Any]:
        """The JSON object ``validate status --json`` prints for this run."""
        return asdict(self)


def campaign_status(campaign_dir: str | os.PathLike[str]) -> list[RunStatus]:
    """Return the state of every run of the manifest, in manifest order.

    A run's raw file is hashed to tell ``ingested`` from ``changed``, and the stored signal
    file of its newest version to tell ``ingested`` from ``damaged``; nothing is written.

    Raises
    ------
    StoreError
        When the store is unusable: a symbolic link or a file where a store folder belongs,
        a damaged catalog (the message says how to recover), a catalog of a newer validate.
    """
    manifest = load_manifest(campaign_dir)
    store = Store(manifest.root)
    versions: dict[str, list[VersionRecord]] = {}
    if store.exists:
        with store.connect() as con:
            store.check_manifest(con, manifest.path)
            for record in store.versions(con):
                versions.setdefault(record.run_id, []).append(record)
    result = []
    for run in manifest.runs:
        stored = versions.get(run.id, [])
        latest = stored[-1] if stored else None
        kind = raw_file_kind(run.path)
        state: RunState
        if kind == "missing":
            state = "missing"
        elif kind != "file":
            state = "not_a_file"
        elif latest is None:
            state = "not_ingested"
        elif not is_current(run, latest, file_sha256(run.path), run.format or sniff(run.path)):
            state = "changed"
        elif latest.selected.problem() is not None:
            state = "damaged"
        else:
            state = "ingested"
        signal = latest.selected if latest is not None else None
        result.append(
            RunStatus(
                id=run.id,
                state=state,
                file=run.file,
                sha256=latest.sha256 if latest else None,
                format=latest.format if latest else None,
                channel=latest.channel if latest else None,
                fs=signal.fs if signal else None,
                npts=signal.npts if signal else None,
                duration=signal.duration if signal else None,
                unit=signal.unit if signal else None,
                versions=len(stored),
            )
        )
    return result
