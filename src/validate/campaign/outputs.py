"""Where outputs may be written, and writing them without following a symlink.

Every file ``validate`` writes outside its store goes through :func:`write_file`: the bytes go
to a temporary file in the target folder, are fsynced and renamed over the target, so a
symlink at the target is replaced, never followed, and a reader never sees half a file. The
folders are checked first:

- a report folder (:func:`prepare_report_dir`) must be new, empty, or one that ``validate``
  wrote earlier (it holds :data:`REPORT_MARKER`, or only report folders that do: the overview
  of several campaigns); never a symlink, never inside a campaign's ``raw/`` folder or its
  store ``.validate/``;
- a single output file (:func:`check_output_file`: ``simulate --out``, ``model draw``,
  ``calibrated.toml``, the results files of ``save``) must not be a symlink, a folder, a
  campaign's manifest or a file that a manifest names (a raw file, a road profile), nor lie
  inside ``raw/`` or ``.validate/``; and it replaces an existing file only when that is an
  output of the same kind (:func:`simulated_histories`, :func:`drawn_figure`,
  :func:`calibration_file`, :func:`results_file`: told by its first bytes), never another file.

Campaign folders are found by walking up from the output: a folder with a ``campaign.toml``,
another ``*.toml`` that declares ``[[runs]]`` (a manifest may have any name) or a store
``.validate/``; so an output written anywhere inside any campaign is checked, not only the one
reported. Inside a campaign whose ``campaign.toml`` does not parse nothing is written (the
files it names are not known).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from validate.errors import OutputError
from validate.io.raw_bytes import file_kind
from validate.workers import interrupts_held

__all__ = [
    "PROTECTED_DIRS",
    "REPORT_MARKER",
    "calibration_file",
    "check_output_file",
    "check_output_folder",
    "check_report_dir",
    "drawn_figure",
    "prepare_report_dir",
    "protected_files",
    "results_file",
    "simulated_histories",
    "write_file",
    "write_files",
]

REPORT_MARKER = ".validate-report"
"""Written into every report folder; a non-empty folder without it is never written into."""

PROTECTED_DIRS = ("raw", ".validate")
"""Folders of a campaign that outputs never go into: the raw exports and the store."""

_MANIFEST = "campaign.toml"


@dataclasses.dataclass(frozen=True)
class _Campaign:
    """A campaign folder found near an output: its manifests and the files they name."""

    root: Path
    files: frozenset[Path]
    """The manifests and every file they name (resolved)."""
    broken: Path | None
    """Its ``campaign.toml`` when that does not parse (what it names is then unknown)."""


def _toml(path: Path) -> dict[str, Any] | None:
    """The TOML document at ``path``; None when it cannot be read or parsed."""
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8-sig"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return None


def _declares_runs(doc: dict[str, Any] | None) -> bool:
    """Whether a TOML document holds ``[[runs]]`` (a campaign manifest)."""
    runs = None if doc is None else doc.get("runs")
    return isinstance(runs, list) and any(isinstance(r, dict) for r in runs)


def _manifests(folder: Path) -> dict[Path, dict[str, Any] | None]:
    """The manifests in ``folder``, each read once (None: it does not parse):
    ``campaign.toml``, and any other ``*.toml`` there that declares ``[[runs]]`` (a manifest
    may have any name)."""
    found: dict[Path, dict[str, Any] | None] = {}
    with contextlib.suppress(OSError):
        if (folder / _MANIFEST).is_file():
            found[folder / _MANIFEST] = _toml(folder / _MANIFEST)
        for path in sorted(folder.glob("*.toml")):
            if path.name != _MANIFEST and path.is_file():
                doc = _toml(path)
                if _declares_runs(doc):
                    found[path] = doc
    return found


def _has_store(folder: Path) -> bool:
    """A folder with a store (``.validate/``, made by an ingest) is a campaign's."""
    with contextlib.suppress(OSError):
        return (folder / ".validate").is_dir()
    return False


def _campaigns(path: Path, extra: Iterable[Path] = ()) -> list[_Campaign]:
    """The campaigns holding ``path`` (walking up: a folder with a manifest or a store), plus
    ``extra`` (campaign folders or manifest files)."""
    given: dict[Path, list[Path]] = {}
    for item in extra:
        resolved = Path(item).resolve()
        if resolved.is_file():  # a manifest given by its file
            given.setdefault(resolved.parent, []).append(resolved)
        else:
            given.setdefault(resolved, [])
    found = [_campaign(root, _manifests(root), named) for root, named in given.items()]
    for parent in (path, *path.parents):
        if parent not in given:
            manifests = _manifests(parent)
            if manifests or _has_store(parent):
                found.append(_campaign(parent, manifests, []))
    return found


def _campaign(
    root: Path, manifests: dict[Path, dict[str, Any] | None], named: list[Path]
) -> _Campaign:
    """The campaign at ``root`` from its ``manifests`` (:func:`_manifests`) and the manifest
    files given by name."""
    docs = {**manifests, **{m: _toml(m) for m in named if m not in manifests}}
    files: set[Path] = set()
    broken = None
    for manifest, doc in docs.items():
        files.add(manifest.resolve())
        if doc is None:
            if manifest.name == _MANIFEST or manifest in named:
                broken = manifest
        else:
            files |= _named_files(root, doc)
    return _Campaign(root=root, files=frozenset(files), broken=broken)


def protected_files(root: Path) -> set[Path]:
    """The resolved files of the campaign at ``root`` that no output may replace: its
    manifests (:func:`_manifests`), every ``[[runs]] file`` and ``[road] file`` they name."""
    resolved = root.resolve()
    return set(_campaign(resolved, _manifests(resolved), []).files)


def _named_files(root: Path, doc: dict[str, Any]) -> set[Path]:
    """The files a manifest document names (resolved against ``root``)."""
    named: list[object] = []
    runs = doc.get("runs")
    if isinstance(runs, list):
        named += [r.get("file") for r in runs if isinstance(r, dict)]
    road = doc.get("road")
    if isinstance(road, dict):
        named.append(road.get("file"))
    files = set()
    for name in named:
        if isinstance(name, str) and name and "\x00" not in name:
            with contextlib.suppress(OSError, RuntimeError, ValueError):
                files.add((root / name).resolve())
    return files


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _guard(campaigns: Iterable[_Campaign], what: str) -> Callable[[Path], None]:
    """A check that refuses a target inside a campaign's protected folders, equal to one of
    its protected files, or anywhere inside a campaign whose ``campaign.toml`` does not parse;
    each manifest is read once, however many targets are checked."""
    found = list(campaigns)

    def check(target: Path) -> None:
        for campaign in found:
            root = campaign.root
            for name in PROTECTED_DIRS:
                if _inside(target, root / name):
                    msg = (
                        f"{target}: {what} would be written inside {root / name} (a campaign's "
                        f"{'raw files' if name == 'raw' else 'store'}); give a folder outside it"
                    )
                    raise OutputError(msg)
            if target in campaign.files:
                msg = f"{target}: {what} would replace a file of the campaign {root}; refused"
                raise OutputError(msg)
            if campaign.broken is not None and _inside(target, root):
                msg = (
                    f"{target}: {what} would be written inside the campaign {root}, whose "
                    f"{campaign.broken.name} does not parse, so the files it names are not "
                    "known; mend it or write outside the campaign"
                )
                raise OutputError(msg)

    return check


def _resolve(path: Path, what: str) -> Path:
    if path.is_symlink():
        msg = f"{path}: {what} is a symbolic link; give a real path (links are never followed)"
        raise OutputError(msg)
    try:
        return path.resolve()
    except (OSError, RuntimeError) as exc:
        msg = f"{path}: {what} cannot be resolved ({exc})"
        raise OutputError(msg) from None


def _check_parents(path: Path, what: str) -> None:
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            msg = f"{path}: {what} lies under {parent}, which is a file, not a folder"
            raise OutputError(msg)


def _only_reports(folder: Path) -> bool:
    """Whether every entry of ``folder`` is a report folder that validate wrote (a real folder
    holding :data:`REPORT_MARKER`): ``reports/`` after single-campaign reports, which the
    overview of several campaigns then joins."""
    for entry in folder.iterdir():
        marker = entry / REPORT_MARKER
        if entry.is_symlink() or not entry.is_dir() or marker.is_symlink() or not marker.is_file():
            return False
    return True


def check_report_dir(
    out: str | os.PathLike[str],
    *,
    campaigns: Iterable[Path] = (),
    names: Iterable[str] = (),
    owner: Path | None = None,
    overview_of: Sequence[Path] | None = None,
) -> Path:
    """Check ``out`` as a report folder without writing anything; return it resolved.

    Parameters
    ----------
    out : path-like
        The folder asked for.
    campaigns : iterable of paths
        Campaign folders whose ``raw/`` and store are off limits besides those found above
        ``out`` (the campaign being reported).
    names : iterable of str
        File names that will be written into the folder: none may be a symlink or a folder.
    owner : path, optional
        The manifest whose report goes into the folder: a folder whose marker names another
        manifest holds another campaign's report, and is refused, as is an overview's folder.
    overview_of : sequence of paths, optional
        The manifests whose overview goes into the folder (``validate report A B``): a folder
        that holds one campaign's report, or the overview of a campaign not among these
        (whose report folder would be left behind), is refused.

    Raises
    ------
    OutputError
        When ``out`` is a symlink or a file, lies under a file, is a campaign folder or inside
        a campaign's ``raw/`` or ``.validate/``, is not empty and holds neither
        :data:`REPORT_MARKER` nor only report folders that hold it, holds a symlink or
        folder under one of ``names``, or holds a report that is not ``owner``'s (or an
        overview of more than ``overview_of``).
    """
    out = Path(out)
    resolved, check = _output_folder(out, "the report folder", campaigns)
    if resolved.is_dir():
        entries = [p.name for p in resolved.iterdir()]
        if entries and REPORT_MARKER not in entries and not _only_reports(resolved):
            msg = (
                f"{out}: exists, is not empty and was not written by validate (no "
                f"{REPORT_MARKER}); give a new or empty folder"
            )
            raise OutputError(msg)
        for name in (REPORT_MARKER, *names):
            target = resolved / name
            if target.is_symlink() or target.is_dir():
                kind = "a symbolic link" if target.is_symlink() else "a folder"
                msg = f"{target}: is {kind}; refused (the report never writes through one)"
                raise OutputError(msg)
            check(target)
        _check_owner(out, _marker_owners(resolved / REPORT_MARKER), owner, overview_of)
    _check_writable(out, resolved)
    return resolved


def _check_writable(out: Path, resolved: Path) -> None:
    """Refuse a folder this process could not write (or create) before anything is ingested
    or computed: was refused only at the end, after the whole comparison."""
    existing = resolved
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not os.access(existing, os.W_OK | os.X_OK):
        msg = f"{out}: cannot be written ({existing} is read-only for this process)"
        raise OutputError(msg)


def _check_owner(
    out: Path,
    found: tuple[str, set[str]] | None,
    owner: Path | None,
    overview_of: Sequence[Path] | None,
) -> None:
    """Refuse a folder whose marker names another report than the one to be written."""
    if found is None:  # no report yet, or a marker older than the owner lines
        return
    kind, held = found
    if owner is not None:
        mine = str(owner.resolve())
        if kind == _OVERVIEW:
            msg = (
                f"{out}: holds the overview of {len(held)} campaigns; give another folder for "
                f"the report of {owner} (or remove that one)"
            )
            raise OutputError(msg)
        if held != {mine}:
            msg = (
                f"{out}: holds the report of {min(held)}; give another folder for the report "
                f"of {owner} (or remove that one)"
            )
            raise OutputError(msg)
    if overview_of is not None:
        mine_all = {str(p.resolve()) for p in overview_of}
        if kind != _OVERVIEW:
            msg = (
                f"{out}: holds the report of {min(held)}; give another folder for the overview "
                "(or remove that one)"
            )
            raise OutputError(msg)
        if not held <= mine_all:
            msg = (
                f"{out}: holds the overview of {min(held - mine_all)}, which is not among these "
                "campaigns (its report would be left behind); give another folder"
            )
            raise OutputError(msg)


_OWNER = "campaign: "
"""The line of :data:`REPORT_MARKER` that names the manifest whose report the folder holds."""

_OVERVIEW = "overview: "
"""The lines of :data:`REPORT_MARKER` that name the manifests whose overview it holds."""


def _marker_owners(marker: Path) -> tuple[str, set[str]] | None:
    """What a report folder's marker names: ``(_OWNER, {manifest})`` or ``(_OVERVIEW,
    {manifests})``; None for none (or a marker older than these lines)."""
    lines = _head(marker).decode("utf-8", "replace").splitlines()
    for kind in (_OWNER, _OVERVIEW):
        held = {line.removeprefix(kind) for line in lines if line.startswith(kind)}
        if held:
            return kind, held
    return None


def prepare_report_dir(
    out: str | os.PathLike[str],
    *,
    campaigns: Iterable[Path] = (),
    names: Iterable[str] = (),
    owner: Path | None = None,
    overview_of: Sequence[Path] | None = None,
) -> Path:
    """:func:`check_report_dir`, then create the folder and mark it as written by ``validate``
    (:data:`REPORT_MARKER`, naming ``owner``, the manifest whose report it holds, or the
    manifests ``overview_of`` whose overview it holds); return it resolved.

    Raises
    ------
    OutputError
        As :func:`check_report_dir`, or when the folder cannot be created.
    """
    resolved = check_report_dir(
        out, campaigns=campaigns, names=names, owner=owner, overview_of=overview_of
    )
    try:
        resolved.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f"{out}: cannot create the report folder ({exc.strerror or exc})"
        raise OutputError(msg) from None
    text = "Written by `validate report`; validate may overwrite this folder's report files.\n"
    if owner is not None:
        text += f"{_OWNER}{owner.resolve()}\n"
    for manifest in overview_of or ():
        text += f"{_OVERVIEW}{manifest.resolve()}\n"
    marker = resolved / REPORT_MARKER
    with contextlib.suppress(OSError, UnicodeDecodeError):
        if not marker.is_symlink() and marker.read_text(encoding="utf-8") == text:
            return resolved  # as it was: not written again
    write_file(marker, text)
    return resolved


def check_output_file(
    path: str | os.PathLike[str],
    *,
    campaigns: Iterable[Path] = (),
    own: Callable[[Path], bool] | None = None,
) -> Path:
    """Check that one output file may be written at ``path`` and return it resolved.

    Parameters
    ----------
    path : path-like
        The file to write.
    campaigns : iterable of paths
        Campaign folders (or manifest files) to protect besides those found above ``path``.
    own : callable, optional
        Whether an existing file at ``path`` is one that this output wrote (its docstring
        says what such a file holds): only such a file is replaced.

    Raises
    ------
    OutputError
        When ``path`` is a symlink or a folder, lies under a file or in a missing folder, is a
        campaign's manifest or a file it names, lies inside ``raw/`` or ``.validate/`` or
        inside a campaign whose ``campaign.toml`` does not parse, or exists and ``own`` says
        it is not such an output.
    """
    path = Path(path)
    what = "the output file"
    resolved = _resolve(path, what)
    _check_parents(resolved, what)
    if resolved.is_dir():
        msg = f"{path}: {what} is a folder"
        raise OutputError(msg)
    if not resolved.parent.is_dir():
        msg = f"{path}: the folder {resolved.parent} does not exist"
        raise OutputError(msg)
    _guard(_campaigns(resolved.parent, campaigns), what)(resolved)
    kind = file_kind(resolved)
    if kind not in ("file", "missing"):  # was: opened to be read, a FIFO blocked for ever
        msg = f"{path}: {what} is a {kind}, not a file"
        raise OutputError(msg)
    if resolved.exists() and own is not None and not own(resolved):
        msg = (
            f"{path}: exists and was not written by validate ({own.__doc__ or 'another file'}"
            "); remove it or give another name"
        )
        raise OutputError(msg)
    return resolved


def check_output_folder(folder: str | os.PathLike[str]) -> Path:
    """Check that output files may be put into ``folder`` (made when missing) and return it
    resolved: not a symlink or a file, not under a file, not a campaign folder nor inside
    its ``raw/`` or ``.validate/`` (the files themselves: :func:`check_output_file`).

    Raises
    ------
    OutputError
        As said.
    """
    return _output_folder(Path(folder), "the output folder", ())[0]


def _output_folder(
    folder: Path, what: str, campaigns: Iterable[Path]
) -> tuple[Path, Callable[[Path], None]]:
    """``folder`` resolved, checked as a place for outputs (not a symlink or a file, not
    under a file, not a campaign folder, not inside a protected one), and the check of the
    files to go into it (:func:`_guard`)."""
    resolved = _resolve(folder, what)
    _check_parents(resolved, what)
    if resolved.exists() and not resolved.is_dir():
        msg = f"{folder}: {what} exists and is not a folder"
        raise OutputError(msg)
    found = _campaigns(resolved, campaigns)
    check = _guard(found, what)
    check(resolved)
    if any(resolved == c.root for c in found):
        msg = f"{folder}: {what} is the campaign folder itself; give a folder of its own"
        raise OutputError(msg)
    return resolved, check


def _head(path: Path, size: int = 4096) -> bytes:
    """The first ``size`` bytes of ``path`` (empty when it cannot be read)."""
    try:
        with path.open("rb") as fh:
            return fh.read(size)
    except OSError:
        return b""


def simulated_histories(path: Path) -> bool:
    """time histories of `validate simulate --out` (columns speed_kmh, time, ...)"""
    if path.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        try:
            return pq.read_schema(path).names[:2] == ["speed_kmh", "time"]
        except (OSError, ValueError, TypeError, pq.lib.ArrowException):
            return False
    return _head(path).startswith(b"speed_kmh,time,")


def drawn_figure(path: Path) -> bool:
    """an SVG figure drawn by `validate model draw`"""
    head = _head(path, 1024)
    return head.startswith(b"<svg ") and b'class="figure"' in head


def calibration_file(path: Path) -> bool:
    """the parameters written by `validate calibrate --write`"""
    return _head(path).startswith(b"# calibrated.toml: model parameters fitted by `validate")


def results_file(path: Path) -> bool:
    """results.csv or results.json of a comparison"""
    head = _head(path)
    if path.suffix.lower() == ".json":
        return head.startswith(b'{\n  "campaign": ')
    return head.startswith(b"run_id,")


def write_file(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` atomically: a temporary file beside it, fsync, rename.

    The rename replaces a symlink at ``path`` instead of writing through it.

    Raises
    ------
    OutputError
        When the file cannot be written (the target is then unchanged).
    """
    write_files(path.parent, {path.name: data})


def write_files(folder: Path, files: Mapping[str, bytes | str]) -> None:
    """Write ``files`` (name: content) into ``folder`` together: each is first written to a
    temporary file beside its target and synced (:func:`write_file`'s way), then all are
    renamed into place with Ctrl-C held until the last. An error while writing (a full disk,
    a file size limit) or an interrupt leaves every target as it was; only a kill among the
    renames, which write nothing, or a rename refused midway (a file held open on Windows)
    can leave old and new side by side, and the error then names the files replaced. Was: a
    report's files were written one after the other, so a full disk at ``results.json``
    left a new ``index.html`` beside old results, and said "nothing was changed".

    Raises
    ------
    OutputError
        When a file cannot be written (every target then unchanged, unless the message
        names those replaced).
    """
    staged: list[tuple[Path, Path]] = []
    path = folder
    try:
        for name, data in files.items():
            path = folder / name
            staged.append((_staged(path, data), path))
    except OSError as exc:
        _unstage(staged)
        msg = f"{path}: cannot write ({exc.strerror or exc}); nothing was changed"
        raise OutputError(msg) from None
    except BaseException:
        _unstage(staged)
        raise
    done: list[str] = []
    with interrupts_held():
        for temp, path in staged:
            try:
                os.replace(temp, path)
            except OSError as exc:
                _unstage(staged)
                changed = f"{', '.join(done)} replaced already" if done else "nothing was changed"
                msg = f"{path}: cannot replace ({exc.strerror or exc}); {changed}"
                raise OutputError(msg) from None
            done.append(path.name)


def _staged(path: Path, data: bytes | str) -> Path:
    """``data`` written and synced to a temporary file beside ``path``; its path."""
    payload = data.encode("utf-8") if isinstance(data, str) else data
    temp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with contextlib.suppress(FileNotFoundError):
        temp.unlink()
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o644)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        with contextlib.suppress(OSError):
            temp.unlink()
        raise
    return temp


def _unstage(staged: list[tuple[Path, Path]]) -> None:
    for temp, _ in staged:
        with contextlib.suppress(OSError):
            temp.unlink()


_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
