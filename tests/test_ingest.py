"""Ingest into the campaign store: files on disk, idempotence, versions, all-or-nothing, kills."""

from __future__ import annotations

import hashlib
import importlib
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import validate
from _files import nvgate_text, write_text
from conftest import MANIFEST_HEAD, RUNS, make_campaign
from validate.campaign import Store, campaign_status, ingest, load_signal
from validate.campaign.store import StoreLock
from validate.errors import CampaignError, FormatError, StoreError

ingest_module = importlib.import_module("validate.campaign.ingest")


def _snapshot(root: Path) -> dict[str, str]:
    """Every file under ``root`` with the SHA-256 of its bytes."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _catalog(campaign: Path, query: str) -> list[tuple]:
    con = sqlite3.connect(campaign / ".validate" / "catalog.sqlite")
    try:
        return con.execute(query).fetchall()
    finally:
        con.close()


def test_ingest_writes_catalog_and_parquet(campaign):
    raw_before = _snapshot(campaign / "raw")
    result = ingest(campaign)
    assert [r.run_id for r in result.added] == ["v20", "v30", "v40"]
    assert _snapshot(campaign / "raw") == raw_before  # raw files only read

    runs = _catalog(campaign, "SELECT run_id FROM runs ORDER BY run_id")
    assert runs == [("v20",), ("v30",), ("v40",)]
    versions = _catalog(
        campaign,
        "SELECT r.run_id, v.version, v.sha256, v.size, v.format, "
        "v.reader_version, v.channel, v.ingested_at FROM versions v "
        "JOIN runs r ON r.id = v.run_pk ORDER BY r.run_id",
    )
    for (_run_id, version, sha, size, fmt, reader, _channel, when), raw in zip(
        versions, ["run_20.txt", "run_30.uff", "run_40.csv"], strict=True
    ):
        data = (campaign / "raw" / raw).read_bytes()
        assert sha == hashlib.sha256(data).hexdigest()
        assert size == len(data)
        assert version == 1
        assert reader == validate.io.FORMATS[fmt].VERSION
        assert when
    assert [v[4] for v in versions] == ["nvgate", "uff", "csv"]
    assert versions[0][6] == "Input 1"
    # the NVGate file has two tracks: only the manifest's channel is stored
    signals = _catalog(
        campaign,
        "SELECT s.name, s.selected, s.file, s.npts, s.fs FROM signals s "
        "JOIN versions v ON v.id = s.version_id JOIN runs r ON r.id = v.run_pk "
        "WHERE r.run_id = 'v20' ORDER BY s.position",
    )
    assert [(s[0], s[1]) for s in signals] == [("Input 1", 1)]
    assert len(list((campaign / ".validate" / "signals").rglob("*.parquet"))) == 3
    expected = validate.read(campaign / "raw" / "run_20.txt")[:1]
    for (_name, _sel, file, npts, fs), original in zip(signals, expected, strict=True):
        path = campaign / ".validate" / file
        assert path.is_file()
        table = pq.read_table(path)
        np.testing.assert_array_equal(table.column("value").to_numpy(), original.data)
        stored = load_signal(path)
        assert (stored.fs, stored.npts, stored.unit, stored.name) == (
            fs,
            npts,
            original.unit,
            original.name,
        )
        assert stored.meta["original_unit"] == "g"
    assert _catalog(campaign, "SELECT COUNT(*) FROM ingests") == [(1,)]


def test_second_ingest_writes_nothing(campaign):
    ingest(campaign)
    before = _snapshot(campaign / ".validate")
    result = ingest(campaign)
    assert result.added == ()
    assert result.unchanged == ("v20", "v30", "v40")
    assert _snapshot(campaign / ".validate") == before


def test_changed_raw_file_is_a_new_version(campaign):
    ingest(campaign)
    old_files = {p for p in (campaign / ".validate" / "signals").rglob("*.parquet")}
    rng = np.random.default_rng(99)
    write_text(
        campaign / "raw" / "run_20.txt",
        nvgate_text([rng.normal(0, 1, 300), rng.normal(0, 1, 300)], fs=2048.0),
    )
    assert [r.state for r in campaign_status(campaign)] == ["changed", "ingested", "ingested"]
    result = ingest(campaign)
    assert [(r.run_id, r.version) for r in result.added] == [("v20", 2)]
    rows = _catalog(
        campaign,
        "SELECT v.version, v.size FROM versions v JOIN runs r "
        "ON r.id = v.run_pk WHERE r.run_id = 'v20' ORDER BY v.version",
    )
    assert [r[0] for r in rows] == [1, 2]
    assert all(p.is_file() for p in old_files)  # the old version stays
    status = campaign_status(campaign)
    assert status[0].state == "ingested" and status[0].versions == 2 and status[0].npts == 300


def test_failing_ingest_leaves_the_store_as_it_was(campaign):
    ingest(campaign)
    before = _snapshot(campaign / ".validate")
    rng = np.random.default_rng(5)
    write_text(
        campaign / "raw" / "run_20.txt",
        nvgate_text([rng.normal(0, 1, 100), rng.normal(0, 1, 100)], fs=2048.0),
    )
    text = nvgate_text([rng.normal(0, 1, 100)]).replace("\n0.", "\nzz", 1)
    text = text.replace("\n-0.", "\nzz", 1)
    write_text(campaign / "raw" / "bad.txt", text)
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + RUNS + '\n[[runs]]\nid = "bad"\nspeed_kmh = 50\nfile = "raw/bad.txt"\n'
    )
    with pytest.raises(FormatError, match=r"bad\.txt: line \d+: 'zz"):
        ingest(campaign)
    assert _snapshot(campaign / ".validate") == before


def test_failing_first_ingest_creates_no_store(campaign):
    (campaign / "raw" / "run_40.csv").write_text("time [s];acc [m/s^2]\n0;1\n0,001;x\n")
    with pytest.raises(FormatError):
        ingest(campaign)
    assert not (campaign / ".validate").exists()


def test_full_disk_leaves_the_store_as_it_was(campaign, monkeypatch):
    ingest(campaign)
    for name in ("run_20.txt", "run_30.uff"):
        path = campaign / "raw" / name
        path.write_bytes(path.read_bytes() + b"\n")
    before = _snapshot(campaign / ".validate")
    real = ingest_module.write_signal
    calls = []

    def full_disk(sig, path):
        calls.append(path)
        if len(calls) > 1:  # the second run's signal file
            raise OSError(28, "No space left on device")
        real(sig, path)

    monkeypatch.setattr(ingest_module, "write_signal", full_disk)
    with pytest.raises(StoreError, match=r"No space left on device\); nothing was changed"):
        ingest(campaign)
    assert _snapshot(campaign / ".validate") == before


def test_channel_must_be_named_when_a_file_has_several(campaign):
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + RUNS.replace('channel = "Input 1"\n', "")
    )
    with pytest.raises(
        CampaignError,
        match=r"run_20\.txt: holds 2 channels \('Input 1', "
        r"'Input 2'\); name one",
    ):
        ingest(campaign)
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + RUNS.replace('channel = "Input 1"', 'channel = "Input 9"')
    )
    with pytest.raises(CampaignError, match=r"no channel 'Input 9' \(run 'v20'\)"):
        ingest(campaign)


def test_missing_raw_file(campaign):
    (campaign / "raw" / "run_30.uff").unlink()
    with pytest.raises(CampaignError, match=r"run_30\.uff: raw file of run 'v30' not found"):
        ingest(campaign)
    assert [r.state for r in campaign_status(campaign)] == [
        "not_ingested",
        "missing",
        "not_ingested",
    ]


def test_a_pid_in_the_lock_file_blocks_nothing(campaign):
    ingest(campaign)
    unrelated = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (campaign / ".validate" / "lock").write_text(f"{unrelated.pid}\n")
        assert ingest(campaign).added == ()  # a live pid, but it holds no lock
        (campaign / ".validate" / "lock").write_text("")
        assert ingest(campaign).added == ()  # empty: not a lock either
    finally:
        unrelated.kill()
        unrelated.wait()


_HOLD = (
    "import sys, time\n"
    "from validate.campaign import Store\n"
    "from validate.campaign.store import StoreLock\n"
    "with StoreLock(Store(sys.argv[1])):\n"
    "    print('held', flush=True)\n"
    "    time.sleep(float(sys.argv[2]))\n"
)


def test_lock_held_by_another_process_refuses_until_it_ends(campaign):
    ingest(campaign)
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(campaign), "30"], stdout=subprocess.PIPE
    )
    try:
        assert holder.stdout.readline() == b"held\n"
        with pytest.raises(
            StoreError, match=rf"locked by another validate process \(pid {holder.pid}\)"
        ):
            ingest(campaign)
        # the moment between taking the lock and writing the pid: still excluded
        (campaign / ".validate" / "lock").write_text("")
        with pytest.raises(StoreError, match=r"locked by another validate process"):
            ingest(campaign)
    finally:
        holder.kill()  # kill -9: the operating system releases its lock
        holder.wait()
        holder.stdout.close()
    assert ingest(campaign).added == ()


def test_lock_is_exclusive_within_a_process(campaign):
    ingest(campaign)
    with StoreLock(Store(campaign)), pytest.raises(StoreError, match="locked"):
        ingest(campaign)


def _big_campaign(root: Path, n: int = 24) -> Path:
    runs = "".join(
        f'\n[[runs]]\nid = "r{k:02d}"\nspeed_kmh = {20 + k}\nfile = "raw/r{k:02d}.txt"\n'
        for k in range(n)
    )
    make_campaign(root, runs="")
    rng = np.random.default_rng(2)
    for k in range(n):
        write_text(root / "raw" / f"r{k:02d}.txt", nvgate_text([rng.normal(0, 1, 40_000)]))
    (root / "campaign.toml").write_text(MANIFEST_HEAD + runs)
    return root


def _run_ingest(root: Path, **kwargs) -> subprocess.Popen:
    kwargs.setdefault("stderr", subprocess.DEVNULL)
    return subprocess.Popen(
        [sys.executable, "-m", "validate", "ingest", "--quiet", str(root)],
        stdout=subprocess.DEVNULL,
        **kwargs,
    )


def _files_written(root: Path) -> int:
    folder = root / ".validate" / "signals"
    return sum(1 for p in folder.rglob("*.parquet")) if folder.is_dir() else 0


@pytest.mark.slow
def test_kill_at_any_moment_then_rerun_completes(tmp_path):
    root = _big_campaign(tmp_path / "big")
    killed = 0
    # kill when the k-th signal file (temporary or final) appears: before any write, early,
    # half-way, and with every file written (renaming or committing the catalog)
    for threshold in (0, 1, 6, 12, 24):
        proc = _run_ingest(root)
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if _files_written(root) >= threshold:
                break
            time.sleep(0.002)  # a signal file is written every ~50 ms
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            killed += 1
        proc.wait()
        # whatever the moment, the store is readable and holds no partial run
        states = [r.state for r in campaign_status(root)]
        assert set(states) <= {"ingested", "not_ingested"}
        assert all(r.versions <= 1 for r in campaign_status(root))
    assert killed >= 3, "the ingests finished before they could be killed"
    final = _run_ingest(root, stderr=subprocess.PIPE)
    _, err = final.communicate(timeout=120)
    assert final.returncode == 0, err.decode()
    status = campaign_status(root)
    assert [r.state for r in status] == ["ingested"] * 24
    assert [r.versions for r in status] == [1] * 24
    rows = _catalog(root, "SELECT file FROM signals")
    assert len(rows) == 24
    on_disk = {
        p.relative_to(root / ".validate").as_posix()
        for p in (root / ".validate" / "signals").rglob("*")
        if p.is_file()
    }
    assert on_disk == {r[0] for r in rows}  # no orphans, no temporary files
    with StoreLock(Store(root)):  # the killed ingests hold no lock
        pass


def test_raw_file_changing_while_read_is_detected(campaign, monkeypatch):
    from validate.errors import IngestError

    real_read = ingest_module.read
    target = campaign / "raw" / "run_30.uff"

    def read_then_touch(path, **kwargs):
        signals = real_read(path, **kwargs)
        if path == target.resolve():
            data = bytearray(path.read_bytes())
            data[-20] = ord("9") if data[-20] != ord("9") else ord("8")
            path.write_bytes(bytes(data))  # same size; mtime may not move
        return signals

    monkeypatch.setattr(ingest_module, "read", read_then_touch)
    with pytest.raises(IngestError, match=r"run_30\.uff: the file changed while it was read"):
        ingest(campaign)
    assert not (campaign / ".validate").exists()


def _phone_campaign(root: Path, monkeypatch) -> Path:
    """A campaign of one phone log that the fast path reads whole (its threshold lowered)."""
    from _loggers import PHONE_RUN, write_phone_csv

    (root / "raw").mkdir(parents=True)
    (root / "campaign.toml").write_text(MANIFEST_HEAD + PHONE_RUN, encoding="utf-8")
    write_phone_csv(root / "raw" / "phone.csv", seconds=10.0, bumps=(4.0,))
    monkeypatch.setattr(importlib.import_module("validate.io._common"), "FAST_ABOVE_BYTES", 0)
    return root


def _opens_of(path: Path, monkeypatch) -> list[str]:
    """The modes in which anything opens ``path`` from now on (builtins.open and io.open,
    which pathlib uses)."""
    import builtins
    import io

    seen: list[str] = []
    real_open = io.open

    def spy(file, mode="r", *args, **kwargs):
        if isinstance(file, str | os.PathLike) and os.path.realpath(file) == str(path.resolve()):
            seen.append(mode)
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", spy)
    monkeypatch.setattr(io, "open", spy)
    return seen


def _nvgate_campaign(root: Path, tracks: int) -> Path:
    from validate.io import nvgate
    from validate.signal import Signal

    signals = [
        Signal(data=np.sin(np.arange(4096) * 0.01 * (k + 1)), fs=1024.0, name=f"Input {k + 1}")
        for k in range(tracks)
    ]
    (root / "raw").mkdir(parents=True)
    nvgate.write(root / "raw" / "run.txt", signals, unit="g")
    runs = '[[runs]]\nid = "r"\nspeed_kmh = 30\nfile = "raw/run.txt"\nchannel = "Input 1"\n'
    (root / "campaign.toml").write_text(MANIFEST_HEAD + runs, encoding="utf-8")
    return root


@pytest.mark.parametrize(
    "kind", ["csv fast path", "csv general path", "nvgate", "nvgate, 3 tracks"]
)
def test_an_ingest_reads_a_raw_file_once_and_hashes_what_it_parsed(tmp_path, monkeypatch, kind):
    """The sniffer, the header, the data and the checks all read the one snapshot: the file
    is opened once, never hashed from disk, and the recorded SHA-256 is of its bytes."""
    common = importlib.import_module("validate.io._common")
    if kind.startswith("csv"):
        campaign = _phone_campaign(tmp_path / "c", monkeypatch)
        raw = campaign / "raw" / "phone.csv"
        if kind == "csv general path":  # pandas parses it
            monkeypatch.setattr(common, "FAST_ABOVE_BYTES", 1 << 62)
    else:
        campaign = _nvgate_campaign(tmp_path / "c", 3 if "3" in kind else 1)
        raw = campaign / "raw" / "run.txt"
        monkeypatch.setattr(common, "FAST_ABOVE_BYTES", 0)  # one track: the fast path
    hashed_from_disk = []
    real_sha = ingest_module.file_sha256
    monkeypatch.setattr(
        ingest_module, "file_sha256", lambda p: hashed_from_disk.append(p) or real_sha(p)
    )
    opens = _opens_of(raw, monkeypatch)
    ingest(campaign)
    assert opens == ["rb"]
    assert hashed_from_disk == []
    (sha,) = _catalog(campaign, "SELECT sha256 FROM versions")[0]
    assert sha == hashlib.sha256(raw.read_bytes()).hexdigest()


def test_a_uff_file_that_pyuff_opens_itself_is_hashed_again_from_disk(campaign, monkeypatch):
    hashed_from_disk = []
    real_sha = ingest_module.file_sha256
    monkeypatch.setattr(
        ingest_module, "file_sha256", lambda p: hashed_from_disk.append(Path(p).name) or real_sha(p)
    )
    ingest(campaign)
    assert hashed_from_disk == ["run_30.uff"]  # the NVGate and CSV runs: their snapshots


@pytest.mark.parametrize("mtime", ["kept", "moved"])
def test_a_file_rewritten_while_it_is_read_is_stored_as_it_was_hashed(tmp_path, monkeypatch, mtime):
    """Rewritten (same size) after the ingest read it: what is stored and the SHA-256
    recorded are the bytes read, never a mix; a rewrite that moves the mtime is refused."""
    from validate.errors import IngestError

    campaign = _phone_campaign(tmp_path / "c", monkeypatch)
    raw = campaign / "raw" / "phone.csv"
    original = raw.read_bytes()
    twin = _phone_campaign(tmp_path / "twin", monkeypatch)  # the same file, left alone
    ingest(twin)
    real_sniff = ingest_module.sniff

    def rewrite_then_sniff(path):
        stat = raw.stat()
        data = bytearray(original)
        for at in (data.index(b";") + 1, data.rindex(b";") + 1):  # the header, the data
            data[at] = ord("3") if data[at] != ord("3") else ord("4")
        raw.write_bytes(bytes(data))
        if mtime == "kept":
            os.utime(raw, ns=(stat.st_atime_ns, stat.st_mtime_ns))
        return real_sniff(path)

    monkeypatch.setattr(ingest_module, "sniff", rewrite_then_sniff)
    if mtime == "moved":
        with pytest.raises(IngestError, match=r"phone\.csv: the file changed while it was read"):
            ingest(campaign)
        assert not (campaign / ".validate").exists()
        return
    ingest(campaign)
    query = "SELECT sha256 FROM versions"
    assert _catalog(campaign, query) == [(hashlib.sha256(original).hexdigest(),)]
    assert _catalog(campaign, query) == _catalog(twin, query)
    stored, reference = (_stored_signal(c, "phone") for c in (campaign, twin))
    np.testing.assert_array_equal(stored.data, reference.data)


def _stored_signal(campaign: Path, run_id: str):
    with Store(campaign).connect() as con:
        return Store(campaign).versions(con, run_id)[-1].selected.load()


@pytest.mark.slow
def test_two_concurrent_ingests_one_refuses(tmp_path):
    root = _big_campaign(tmp_path / "big")
    go = tmp_path / "go"
    held = (  # the real ingest in its own process, its reads held until the second has run
        "import sys, time\n"
        "import importlib\n"
        "from pathlib import Path\n"
        "m = importlib.import_module('validate.campaign.ingest')\n"
        "real = m.read\n"
        "def held(*a, **k):\n"
        "    deadline = time.monotonic() + 60\n"
        "    while not Path(sys.argv[2]).exists() and time.monotonic() < deadline:\n"
        "        time.sleep(0.005)\n"
        "    return real(*a, **k)\n"
        "m.read = held\n"
        "from validate.cli import main\n"
        "raise SystemExit(main(['ingest', '--quiet', sys.argv[1]]))\n"
    )
    first = subprocess.Popen(
        [sys.executable, "-c", held, str(root), str(go)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    lock = root / ".validate" / "lock"
    deadline = time.monotonic() + 30
    while not lock.exists() and time.monotonic() < deadline and first.poll() is None:
        time.sleep(0.001)
    assert first.poll() is None, "the first ingest finished before the second could start"
    second = _run_ingest(root, stderr=subprocess.PIPE)
    _, err = second.communicate(timeout=60)
    go.touch()
    first.wait(timeout=120)
    assert first.returncode == 0
    assert second.returncode == 2
    line = err.decode().strip()
    assert line.startswith("validate ingest: error: ")
    assert f"locked by another validate process (pid {first.pid})" in line
    status = campaign_status(root)
    assert [r.state for r in status] == ["ingested"] * 24
    assert [r.versions for r in status] == [1] * 24


def test_a_read_only_store_up_to_date_is_read_without_its_lock(campaign, monkeypatch):
    """A reviewer's read-only copy of an ingested campaign: `validate report` ingests nothing
    and compares. Was: refused, the store lock cannot be opened for writing there."""
    ingest_module = importlib.import_module("validate.campaign.ingest")
    ingest(campaign)
    before = {p: p.read_bytes() for p in (campaign / ".validate").rglob("*") if p.is_file()}
    store_dir = campaign / ".validate"

    def access(path, mode):
        return not (Path(path) == store_dir and mode == os.W_OK)

    def no_lock(*_args, **_kwargs):
        raise AssertionError("the lock of a read-only store was taken")

    monkeypatch.setattr(ingest_module.os, "access", access)
    monkeypatch.setattr(ingest_module, "StoreLock", no_lock)
    result = ingest(campaign)
    assert result.added == () and result.ingest_id is None
    assert len(result.unchanged) == 3
    after = {p: p.read_bytes() for p in (campaign / ".validate").rglob("*") if p.is_file()}
    assert after == before
    (campaign / "raw" / "run_40.csv").write_text(
        (campaign / "raw" / "run_40.csv").read_text() + "1,000000;0,5\n"
    )
    with pytest.raises(StoreError, match=r"cannot be written, and run '\w+' is changed"):
        ingest(campaign)
