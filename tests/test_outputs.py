"""Writes are confined: outputs never go into a campaign's raw/ or store, never through a
symlink, never into a folder that validate did not write; and a walk of the filesystem around
a whole session finds nothing written or deleted outside the campaign's store and --out."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

from _campaigns import LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign.outputs import (
    REPORT_MARKER,
    check_output_file,
    check_report_dir,
    write_file,
    write_files,
)
from validate.cli import main
from validate.errors import OutputError


@pytest.fixture(scope="module")
def record():
    return model_record(
        30.0, bump_time=1.5, duration=4.0, rng=np.random.default_rng(5), height=LOW_BUMP_HEIGHT
    )


@pytest.fixture
def root(tmp_path, record) -> Path:
    return write_campaign(
        tmp_path / "camp", [{"id": "v30", "nominal": 30, "data": record}], height=LOW_BUMP_HEIGHT
    )


def snapshot(top: Path) -> dict[str, tuple]:
    """Every entry under ``top``: (kind, size, SHA-256, mtime) of files, link targets."""
    state: dict[str, tuple] = {}
    for folder, dirs, files in os.walk(top, followlinks=False):
        for name in dirs + files:
            path = Path(folder) / name
            rel = str(path.relative_to(top))
            if path.is_symlink():
                state[rel] = ("link", os.readlink(path))
            elif path.is_dir():
                state[rel] = ("dir",)
            else:
                st = path.stat()
                digest = hashlib.sha256(path.read_bytes()).hexdigest()
                state[rel] = ("file", st.st_size, digest, st.st_mtime_ns)
    return state


def changed(before: dict, after: dict) -> set[str]:
    return {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)}


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.mark.parametrize("where", ["raw", ".validate", "raw/sub", "."])
def test_report_refuses_raw_store_and_campaign_folder(root, where, capsys):
    main(["ingest", "--quiet", str(root)])
    capsys.readouterr()
    before = snapshot(root)
    assert main(["report", "--quiet", "--out", str(root / where), str(root)]) == 2
    _one_line_error(capsys, "report folder")
    assert snapshot(root) == before  # not even the store changed: refused before the ingest


def test_report_refuses_a_folder_it_did_not_write(tmp_path, root, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "results.csv").write_text("my own results\n")
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 2
    _one_line_error(capsys, "not written by validate")
    assert (out / "results.csv").read_text() == "my own results\n"
    assert not (root / ".validate").exists()  # nothing ingested for a report that cannot land


def test_report_rewrites_its_own_folder(tmp_path, root):
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert (out / REPORT_MARKER).is_file()
    first = (out / "results.csv").read_bytes()
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert (out / "results.csv").read_bytes() == first
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [REPORT_MARKER, "index.html", "results.csv", "results.json"]
    )


def test_report_never_writes_through_a_symlink(tmp_path, root, capsys):
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    target = tmp_path / "precious.html"
    target.write_text("keep me")
    (out / "index.html").unlink()
    (out / "index.html").symlink_to(target)
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 2
    _one_line_error(capsys, "symbolic link")
    assert target.read_text() == "keep me"
    link = tmp_path / "link-out"
    link.symlink_to(out, target_is_directory=True)
    assert main(["report", "--quiet", "--out", str(link), str(root)]) == 2
    _one_line_error(capsys, "symbolic link")


def test_write_file_replaces_a_symlink_instead_of_following_it(tmp_path):
    target = tmp_path / "target"
    target.write_text("keep me")
    link = tmp_path / "out.txt"
    link.symlink_to(target)
    write_file(link, "new")
    assert target.read_text() == "keep me"
    assert not link.is_symlink() and link.read_text() == "new"


@pytest.mark.parametrize("kind", ["file", "under-file"])
def test_report_out_is_a_file_or_under_one(tmp_path, root, kind, capsys):
    existing = tmp_path / "a-file"
    existing.write_text("x")
    out = existing if kind == "file" else existing / "sub"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 2
    _one_line_error(capsys, str(existing))
    assert existing.read_text() == "x"


def test_simulate_out_is_confined(tmp_path, root, capsys):
    raw_before = snapshot(root / "raw")
    for out in (root / "raw" / "h.csv", root / "raw" / "v30.txt", root / ".validate" / "h.csv"):
        if out.parent.name == ".validate":
            out.parent.mkdir(exist_ok=True)
        code = main(["simulate", "--speed", "30", "--params", str(root), "--out", str(out)])
        assert code == 2
        _one_line_error(capsys)
    assert snapshot(root / "raw") == raw_before
    # a file the manifest names is refused wherever it lies
    (root / "data").mkdir()
    (root / "data" / "run.csv").write_text("t,a\n")
    text = (root / "campaign.toml").read_text().replace("raw/v30.txt", "data/run.csv")
    (root / "campaign.toml").write_text(text)
    with pytest.raises(OutputError, match="replace a file of the campaign"):
        check_output_file(root / "data" / "run.csv")
    target = tmp_path / "target.csv"
    target.write_text("keep")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    assert main(["simulate", "--speed", "30", "--out", str(link)]) == 2
    _one_line_error(capsys, "symbolic link")
    assert target.read_text() == "keep"
    fine = tmp_path / "h.parquet"
    assert main(["simulate", "--speed", "30", "--out", str(fine)]) == 0
    assert fine.stat().st_size > 0


def test_calibrated_toml_symlink_is_neither_read_nor_written(tmp_path, root, capsys):
    outside = tmp_path / "outside.toml"
    outside.write_text("[vehicle]\nsprung_mass = 1.0\n")
    (root / "calibrated.toml").symlink_to(outside)
    assert main(["report", "--quiet", "--out", str(tmp_path / "r"), str(root)]) == 2
    _one_line_error(capsys, "symbolic link")
    with pytest.raises(OutputError, match="symbolic link"):
        check_output_file(root / "calibrated.toml", campaigns=[root])
    assert outside.read_text() == "[vehicle]\nsprung_mass = 1.0\n"


def test_check_report_dir_walks_up_to_any_campaign(tmp_path, root):
    """The campaign being reported is not the only one protected."""
    other = write_campaign(tmp_path / "other", [])
    with pytest.raises(OutputError, match="raw files"):
        check_report_dir(other / "raw" / "r", campaigns=[root])


def test_nothing_outside_the_campaign_and_out_changes(tmp_path, record, capsys):
    """A whole session (ingest, status, report twice, simulate, a refused report) in a tree
    with neighbours: only the store, the report folder and the history file change."""
    world = tmp_path / "world"
    (world / "neighbour").mkdir(parents=True)
    (world / "neighbour" / "results.csv").write_text("somebody else's\n")
    (world / "neighbour" / "index.html").write_text("<p>theirs</p>\n")
    root = write_campaign(
        world / "camp", [{"id": "v30", "nominal": 30, "data": record}], height=LOW_BUMP_HEIGHT
    )
    before = snapshot(world)
    out = world / "reports" / "camp"
    history = world / "h.csv"
    assert main(["ingest", "--quiet", str(root)]) == 0
    assert main(["status", str(root)]) == 0
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert main(["report", "--quiet", "--out", str(world / "neighbour"), str(root)]) == 2
    assert main(["simulate", "--speed", "30", "--params", str(root), "--out", str(history)]) == 0
    capsys.readouterr()
    allowed = ("camp/.validate", "reports", "h.csv")
    touched = changed(before, snapshot(world))
    assert touched, "the session wrote nothing?"
    assert {t for t in touched if not t.startswith(allowed)} == set()


def _moved_run(root: Path, manifest: str = "campaign.toml") -> Path:
    """The campaign's raw file moved to data/run.csv (a run file may lie anywhere inside the
    campaign, and a CSV is what `simulate --out` could replace)."""
    (root / "data").mkdir()
    moved = root / "data" / "run.csv"
    (root / "raw" / "v30.txt").rename(moved)
    text = (root / manifest).read_text().replace("raw/v30.txt", "data/run.csv")
    (root / manifest).write_text(text)
    return moved


def test_nothing_is_written_inside_a_campaign_whose_manifest_does_not_parse(root, capsys):
    """Was: a typo in campaign.toml left its run files unprotected, and `simulate --out`
    replaced one. Now nothing is written inside such a campaign."""
    moved = _moved_run(root)
    before = moved.read_bytes()
    with (root / "campaign.toml").open("a") as fh:
        fh.write("oops = \n")
    for out in (moved, root / "data" / "new.csv", root / "sim.csv"):
        assert main(["simulate", "--speed", "30", "--out", str(out)]) == 2
        _one_line_error(capsys, "campaign.toml does not parse")
    assert moved.read_bytes() == before and not (root / "sim.csv").exists()
    with pytest.raises(OutputError, match="does not parse"):
        check_report_dir(root / "reports" / "r")


def test_a_manifest_of_any_name_protects_its_campaign(root, capsys):
    """Was: with the manifest named setup.toml, raw/ and the files it names were not found
    by the walk up (it looked for campaign.toml only), and `simulate --out` replaced a raw
    file; `report setup.toml --out raw/x` wrote into raw/."""
    (root / "campaign.toml").rename(root / "setup.toml")
    assert main(["simulate", "--speed", "30", "--out", str(root / "raw" / "x.csv")]) == 2
    _one_line_error(capsys, "inside")
    assert not (root / "raw" / "x.csv").exists()
    assert (
        main(["report", "--quiet", "--out", str(root / "raw" / "rep"), str(root / "setup.toml")])
        == 2
    )
    _one_line_error(capsys, "raw files")
    assert not (root / "raw" / "rep").exists()
    moved = _moved_run(root, "setup.toml")
    before = moved.read_bytes()
    assert main(["simulate", "--speed", "30", "--out", str(moved)]) == 2
    _one_line_error(capsys, "replace a file of the campaign")
    assert moved.read_bytes() == before


def test_an_output_replaces_only_an_output_of_its_kind(tmp_path, capsys):
    """Outside every campaign too, an existing file is replaced only when validate wrote it:
    a user's CSV, SVG or results file is never overwritten."""
    mine = tmp_path / "notes.csv"
    mine.write_text("t,a\n0,1\n")
    assert main(["simulate", "--speed", "30", "--out", str(mine)]) == 2
    _one_line_error(capsys, "was not written by validate")
    assert mine.read_text() == "t,a\n0,1\n"
    sim = tmp_path / "sim.csv"
    assert main(["simulate", "--speed", "30", "--out", str(sim)]) == 0
    assert main(["simulate", "--speed", "40", "--out", str(sim)]) == 0  # its own: replaced
    assert sim.read_text().splitlines()[1].startswith("40.0,")
    parquet = tmp_path / "sim.parquet"
    assert main(["simulate", "--speed", "30", "--out", str(parquet)]) == 0
    assert main(["simulate", "--speed", "30", "--out", str(parquet)]) == 0
    drawing = tmp_path / "graph.svg"
    drawing.write_text("<svg xmlns='http://www.w3.org/2000/svg'><circle r='1'/></svg>")
    assert main(["model", "draw", "builtin:quarter-car", "--out", str(drawing)]) == 2
    _one_line_error(capsys, "was not written by validate")
    drawing.unlink()
    assert main(["model", "draw", "builtin:quarter-car", "--out", str(drawing)]) == 0
    assert main(["model", "draw", "builtin:quarter-car", "--out", str(drawing)]) == 0


def test_save_checks_the_folder_before_making_it_and_keeps_other_files(tmp_path, root):
    """Was: CampaignComparison.save() made the folder before checking it (empty folders left
    in raw/ and the store) and replaced any results.csv. Now neither."""
    from validate.campaign import ingest
    from validate.campaign.compare import compare

    ingest(root)
    comparison = compare(root)
    for bad in (root / "raw" / "x" / "y", root / ".validate" / "signals" / "zz", root):
        with pytest.raises(OutputError):
            comparison.save(bad)
    assert (
        not (root / "raw" / "x").exists() and not (root / ".validate" / "signals" / "zz").exists()
    )
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "results.csv").write_text("mine\n")
    with pytest.raises(OutputError, match="was not written by validate"):
        comparison.save(folder)
    assert (folder / "results.csv").read_text() == "mine\n"
    assert not (folder / "results.json").exists()  # nothing written when one is refused
    (folder / "results.csv").unlink()
    assert len(comparison.save(folder)) == 2
    assert len(comparison.save(folder)) == 2  # its own files: replaced


def test_a_report_folder_holds_one_campaigns_report(tmp_path, record, capsys):
    """Was: `report A` then `report B` of two campaigns of one name both went to
    reports/<name>, the second replacing the first without a word."""
    runs = [{"id": "v30", "nominal": 30, "data": record}]
    a = write_campaign(tmp_path / "a", runs, height=LOW_BUMP_HEIGHT)
    b = write_campaign(tmp_path / "b", runs, height=LOW_BUMP_HEIGHT)
    out = tmp_path / "reports" / "same"
    assert main(["report", "--quiet", "--allow-fail", "--out", str(out), str(a)]) == 0
    first = (out / "index.html").read_bytes()
    assert main(["report", "--quiet", "--allow-fail", "--out", str(out), str(b)]) == 2
    _one_line_error(capsys, "holds the report of")
    assert (out / "index.html").read_bytes() == first
    assert main(["report", "--quiet", "--allow-fail", "--out", str(out), str(a)]) == 0  # its own


@pytest.mark.slow
def test_an_overview_and_a_campaigns_report_never_share_a_folder(tmp_path, record, capsys):
    """Was: `report A B --out X` over X holding C's report replaced its page and left C's
    results.csv beside the overview; `report C --out F` over an overview left the overview's
    campaigns.csv and report folders beside C's page. Now both are refused, as is an overview
    over one of other campaigns (whose report folders would be left behind); the same
    campaigns, or more, may rewrite theirs."""
    runs = [{"id": "v30", "nominal": 30, "data": record}]
    a, b, c = (write_campaign(tmp_path / n, runs, height=LOW_BUMP_HEIGHT) for n in "abc")
    for root in (a, b, c):
        manifest = root / "campaign.toml"
        manifest.write_text(manifest.read_text().replace('"synthetic"', f'"{root.name}"'))
    report = ["report", "--quiet", "--allow-fail", "--out"]
    single, fleet = tmp_path / "single", tmp_path / "fleet"
    assert main([*report, str(single), str(c)]) == 0
    before = {p.name: p.read_bytes() for p in single.iterdir()}
    assert main([*report, str(single), str(a), str(b)]) == 2
    _one_line_error(capsys, "holds the report of", "for the overview")
    assert {p.name: p.read_bytes() for p in single.iterdir()} == before
    assert main([*report, str(fleet), str(a), str(b)]) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in fleet.iterdir() if p.is_file()}
    assert main([*report, str(fleet), str(c)]) == 2
    _one_line_error(capsys, "holds the overview of 2 campaigns")
    assert main([*report, str(fleet), str(a), str(c)]) == 2
    _one_line_error(capsys, "holds the overview of", "b/campaign.toml")
    assert {p.name: p.read_bytes() for p in fleet.iterdir() if p.is_file()} == before
    assert main([*report, str(fleet), str(a), str(b), str(c)]) == 0  # one more: its own


def test_demo_out_is_checked_before_anything_is_copied(root, capsys):
    """Was: `demo --out CAMPAIGN/raw/demo` copied and ingested the example there, then failed."""
    for out in (root / "raw" / "demo", root / ".validate" / "demo"):
        assert main(["demo", "--quiet", "--out", str(out)]) == 2
        _one_line_error(capsys, "inside")
        assert not out.exists()


def test_two_manifests_in_one_folder_do_not_share_its_store(root, capsys):
    """Was: a second manifest beside campaign.toml ingested into the same store, and each
    then read the other's recordings as its own. Now the store belongs to one manifest."""
    assert main(["ingest", str(root)]) == 0
    other = root / "alt.toml"
    other.write_text(
        (root / "campaign.toml").read_text().replace('name = "synthetic"', 'name = "alt"')
    )
    catalog = (root / ".validate" / "catalog.sqlite").read_bytes()
    for command in (
        ["ingest", str(other)],
        ["status", str(other)],
        ["report", "--quiet", "--out", str(root.parent / "r"), str(other)],
    ):
        assert main(command) == 2
        _one_line_error(capsys, "a folder holds one campaign's store")
    assert (root / ".validate" / "catalog.sqlite").read_bytes() == catalog
    assert main(["status", str(root)]) == 0


def _failing_at(monkeypatch, name: str, error: BaseException) -> None:
    """Writing a file called ``name`` (staged beside its target) raises ``error``."""
    from validate.campaign import outputs

    staged = outputs._staged

    def staging(path, data):
        if path.name == name:
            raise error
        return staged(path, data)

    monkeypatch.setattr(outputs, "_staged", staging)


@pytest.mark.parametrize(
    "error", [OSError(28, "No space left on device"), KeyboardInterrupt()], ids=["full", "ctrl-c"]
)
def test_files_written_together_are_all_new_or_all_old(tmp_path, monkeypatch, error):
    """Was: one after another, so a full disk (or Ctrl-C) at the last left the first ones new
    beside old ones, and the message said "nothing was changed"."""
    write_files(tmp_path, {"a": b"old a", "b": b"old b", "c": b"old c"})
    before = snapshot(tmp_path)
    _failing_at(monkeypatch, "c", error)
    with pytest.raises(type(error) if isinstance(error, KeyboardInterrupt) else OutputError) as e:
        write_files(tmp_path, {"a": b"new a", "b": b"new b", "c": b"new c"})
    if isinstance(error, OSError):
        assert (
            str(e.value)
            == f"{tmp_path / 'c'}: cannot write (No space left on device); nothing was changed"
        )
    assert snapshot(tmp_path) == before  # no temporary file left either


def test_a_report_that_cannot_be_written_whole_changes_nothing(tmp_path, root, monkeypatch, capsys):
    out = tmp_path / "out"
    _failing_at(monkeypatch, "results.json", OSError(28, "No space left on device"))
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 2
    _one_line_error(capsys, "results.json: cannot write (No space left on device)")
    assert not out.exists()  # a folder made for it is not left holding its marker alone
    monkeypatch.undo()
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    before = snapshot(out)
    (root / "campaign.toml").write_text(
        (root / "campaign.toml").read_text() + "\n[acceptance]\npeak_error_max = 1e-9\n"
    )
    _failing_at(monkeypatch, "results.json", OSError(28, "No space left on device"))
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 2
    capsys.readouterr()
    assert snapshot(out) == before  # the old report whole: no new index.html beside it


def test_a_demo_that_cannot_be_copied_leaves_nothing(tmp_path):
    """A file size limit (a full disk) while the example is copied. Was: a traceback, exit 1,
    and a campaign whose raw files were cut short left behind."""
    import resource
    import subprocess
    import sys

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (300 * 1024, 300 * 1024))

    done = subprocess.run(
        [sys.executable, "-m", "validate", "demo", "--quiet"],
        cwd=tmp_path,
        capture_output=True,
        preexec_fn=limit,
        timeout=120,
    )
    assert done.returncode == 2
    (line,) = done.stderr.decode().splitlines()
    assert "cannot copy the example campaign" in line and "nothing was left" in line
    assert list(tmp_path.iterdir()) == []


def test_an_output_that_cannot_be_written_is_refused_before_any_work(
    tmp_path, root, monkeypatch, capsys
):
    """Was: a read-only --out refused after the whole ingest and comparison, and calibrate
    --write refused a user's calibrated.toml after the whole fit."""
    from validate.campaign import calibrate as calibrate_module
    from validate.campaign import outputs

    out = tmp_path / "ro"
    real = os.access
    monkeypatch.setattr(outputs.os, "access", lambda p, m: Path(p) != tmp_path and real(p, m))
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 2
    _one_line_error(capsys, f"{out}: cannot be written ({tmp_path} is read-only")
    assert not (root / ".validate").exists()  # nothing ingested
    monkeypatch.undo()

    (root / "calibrated.toml").write_text("# my own notes\n")

    def no_fit(*_args, **_kwargs):
        raise AssertionError("fitted before the output was checked")

    monkeypatch.setattr(calibrate_module, "calibrate", no_fit)
    assert main(["calibrate", "--write", str(root)]) == 2
    _one_line_error(capsys, "calibrated.toml")
    assert (root / "calibrated.toml").read_text() == "# my own notes\n"


def test_a_rename_refused_midway_names_what_was_replaced(tmp_path, monkeypatch):
    """A file held open on Windows refuses its replace after others were replaced. Was:
    "nothing was changed" all the same (reviewer)."""
    from validate.campaign import outputs

    write_files(tmp_path, {"a": b"old", "b": b"old", "c": b"old"})
    replace = os.replace

    def refusing(src, dst):
        if Path(dst).name == "b":
            raise PermissionError(13, "Permission denied")
        replace(src, dst)

    monkeypatch.setattr(outputs.os, "replace", refusing)
    with pytest.raises(OutputError) as caught:
        write_files(tmp_path, {"a": b"new", "b": b"new", "c": b"new"})
    assert str(caught.value) == (
        f"{tmp_path / 'b'}: cannot replace (Permission denied); a replaced already"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "c"]  # no temporary left


def test_an_interrupt_without_signal_masks_waits_for_the_block_end():
    """Windows has no signal masks: the block notes Ctrl-C and raises it once it is done."""
    import signal

    from validate import workers

    done = []
    before = signal.getsignal(signal.SIGINT)
    try:
        with pytest.raises(KeyboardInterrupt):
            for _ in workers._noted_interrupts():
                signal.raise_signal(signal.SIGINT)
                done.append("the whole block")
        assert workers.interrupted()  # as the command's own handler says it
    finally:
        workers._INTERRUPTED.clear()  # else this test process's later comparisons stop
    assert done == ["the whole block"]
    assert signal.getsignal(signal.SIGINT) is before
