"""The command line's honesty on hostile input: strict JSON, a closed pipe, warnings that do
not precede the error line, text from files that cannot reorder or hide the report's text."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from _campaigns import LOW_BUMP_HEIGHT, model_record, write_campaign
from _files import nvgate_text, write_text
from validate import cli
from validate.alignment import align
from validate.cli import main
from validate.errors import FormatError, ProcessingError


def _strict(text: str):
    def refuse(name: str):
        msg = f"not JSON: {name}"
        raise AssertionError(msg)

    return json.loads(text, parse_constant=refuse)


def test_inspect_json_is_strict_json(tmp_path, capsys):
    """Was: `"RangePeak": NaN` in the output, which JSON parsers refuse."""
    text = nvgate_text([np.sin(np.arange(256) / 5)], fs=1024.0)
    path = write_text(tmp_path / "r.txt", text.replace("Coupling", "RangePeak\tnan\nCoupling"))
    assert main(["inspect", "--json", str(path)]) == 0
    doc = _strict(capsys.readouterr().out)
    assert doc["channels"][0]["meta"]["header"]["RangePeak"] is None


def test_a_closed_pipe_is_not_a_traceback(tmp_path):
    """Was: `validate inspect FILE | head` ended in a BrokenPipeError traceback."""
    columns = [np.full(64, float(k)) for k in range(400)]
    path = write_text(tmp_path / "wide.txt", nvgate_text(columns, fs=512.0))
    script = (
        f"{sys.executable} -m validate inspect --json {path} | head -n 1; "
        'echo "rc=${PIPESTATUS[0]}" >&2'
    )
    done = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=120)
    assert done.stdout == "{\n"
    assert "Traceback" not in done.stderr and "BrokenPipeError" not in done.stderr
    assert f"rc={cli.EXIT_PIPE}" in done.stderr


def test_warnings_never_precede_the_error_line(monkeypatch, tmp_path, capsys):
    """Was: RuntimeWarnings printed before the one-line error."""

    def noisy(args):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        msg = f"{args.file}: broken"
        raise FormatError(msg)

    monkeypatch.setattr(cli, "_cmd_inspect", noisy)  # _parser() looks the name up
    assert main(["inspect", str(tmp_path / "x.txt")]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"validate inspect: error: {tmp_path / 'x.txt'}: broken\n"


def test_a_constant_simulated_window_is_named_as_such():
    """Was: "the measured record is constant" when the simulation was."""
    rng = np.random.default_rng(0)
    measured = rng.standard_normal(60)
    simulated = np.concatenate([np.zeros(59), np.ones(41)])  # varies only past the record
    with pytest.raises(ProcessingError, match="simulated window is constant"):
        align(measured, simulated, 100.0, onset_index=0, max_lag_s=0.0)


def test_control_and_bidi_characters_never_reach_the_report(tmp_path):
    """Was: a NUL and U+202E (right-to-left override) from the title in index.html."""
    record = model_record(
        30.0, bump_time=1.5, duration=4.0, rng=np.random.default_rng(2), height=LOW_BUMP_HEIGHT
    )
    root = write_campaign(
        tmp_path / "c", [{"id": "v30", "nominal": 30, "data": record}], height=LOW_BUMP_HEIGHT
    )
    manifest = root / "campaign.toml"
    evil = "Synthetic\\u0000 runs \\u202Efdp.exe\\u2066x\\u0007"
    manifest.write_text(manifest.read_text().replace("Synthetic runs from the quarter car", evil))
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    html = (out / "index.html").read_text(encoding="utf-8")
    for bad in ("\x00", "\u202e", "\u2066", "\x07"):
        assert bad not in html
    assert "Synthetic\ufffd runs \ufffdfdp.exe" in html


def test_a_damaged_store_is_shown_and_repaired_by_ingest(campaign, capsys):
    """Was: a deleted Parquet left `status` = ingested and ingest "up to date"."""
    assert main(["ingest", "--quiet", str(campaign)]) == 0
    stored = sorted((campaign / ".validate" / "signals" / "v30").glob("*.parquet"))
    assert len(stored) == 1
    stored[0].unlink()
    capsys.readouterr()
    assert main(["status", "--json", str(campaign)]) == 0
    states = {r["id"]: r["state"] for r in _strict(capsys.readouterr().out)}
    assert states == {"v20": "ingested", "v30": "damaged", "v40": "ingested"}
    assert main(["ingest", "--quiet", str(campaign)]) == 0
    out = capsys.readouterr().out
    assert "v30: version 1 re-created from the raw file" in out
    assert "0 run version(s), 1 repaired, 2 unchanged" in out
    assert main(["status", "--json", str(campaign)]) == 0
    assert {r["state"] for r in _strict(capsys.readouterr().out)} == {"ingested"}


def test_readers_refuse_options_they_do_not_take(campaign, capsys):
    """Was: `read(p, unti="g")` passed, and `unit` on an NVGate or UFF run was ignored."""
    from validate import read
    from validate.io import FORMATS
    from validate.io import read as read_as_it_is

    raw = campaign / "raw"
    for name, fmt in [("run_20.txt", "nvgate"), ("run_30.uff", "uff"), ("run_40.csv", "csv")]:
        with pytest.raises(FormatError, match=f"the {fmt} reader takes no option 'unti'"):
            read_as_it_is(raw / name, unti="g")
        with pytest.raises(FormatError, match=f"{name}: no reader key 'unti'"):
            read(raw / name, unti="g")  # validate.read takes the reader keys of [[runs]]
        assert set(FORMATS[fmt].OPTIONS) <= {"unit"}
    assert read(raw / "run_40.csv", unit="m/s^2")[0].unit == "m/s^2"
    manifest = campaign / "campaign.toml"
    manifest.write_text(
        manifest.read_text().replace('channel = "Input 1"', 'channel = "Input 1"\nunit = "g"')
    )
    assert main(["ingest", "--quiet", str(campaign)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nvgate reader takes no option 'unit'" in err
    assert not (campaign / ".validate" / "catalog.sqlite").exists()


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (
            ["inspect", "x.csv", "--bogus"],
            "validate inspect: error: unrecognized arguments: --bogus",
        ),
        (["report", "--jobs", "0", "c"], "validate report: error: argument --jobs/-j: expected"),
        (["model", "check", "builtin:quarter-car", "--zz"], "validate model check: error: unrec"),
        (["frob"], "validate: error: argument COMMAND: invalid choice: 'frob'"),
    ],
)
def test_a_usage_error_is_one_line_naming_the_command(argv, line):
    """Was: argparse's usage block first (2-4 lines), and an unknown flag of a command blamed
    on validate's own usage."""
    done = subprocess.run(
        [sys.executable, "-m", "validate", *argv], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 2
    (only,) = done.stderr.splitlines()
    assert only.startswith(line), only


def test_debug_and_quiet_go_before_the_command_too(tmp_path, capsys):
    assert cli.main(["--quiet", "status", str(tmp_path)]) == 2
    assert "no campaign manifest here" in capsys.readouterr().err


@pytest.mark.skipif(sys.platform != "linux", reason="/dev/full")
def test_an_output_that_cannot_be_written_is_one_line(tmp_path):
    """A full disk behind stdout, and a closed stdout. Was: a traceback, exit 1."""
    path = tmp_path / "r.txt"
    write_text(path, nvgate_text([np.zeros(64)], fs=2048.0))
    command = [sys.executable, "-m", "validate", "inspect", str(path)]
    with open("/dev/full", "w") as full:
        done = subprocess.run(command, stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "validate inspect: error: cannot write the output (No space left on device)"
    ]
    done = subprocess.run(
        [*command], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=60,
        preexec_fn=lambda: __import__("os").close(1),
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.splitlines() == ["validate inspect: error: standard output is closed"]


def test_a_fifo_is_no_file_to_read_or_write(tmp_path, capsys):
    """Was: read as "no such file" (a folder, a FIFO, a device), and a FIFO at an output path
    opened to be read, which blocked for ever."""
    import os

    os.mkfifo(tmp_path / "f.csv")
    assert cli.main(["inspect", str(tmp_path / "f.csv")]) == 2
    assert "f.csv: is a FIFO, not a file" in capsys.readouterr().err
    assert cli.main(["inspect", str(tmp_path)]) == 2
    assert "is a directory, not a file" in capsys.readouterr().err
    out = tmp_path / "f.csv"
    assert cli.main(["simulate", "--speed", "20", "--out", str(out)]) == 2
    assert "the output file is a FIFO, not a file" in capsys.readouterr().err


@pytest.mark.skipif(sys.platform != "linux", reason="FIFOs and SIGALRM")
@pytest.mark.parametrize(
    "argv",
    [
        ["inspect", "{fifo}"],
        ["events", "{fifo}"],
        ["model", "check", "{fifo}"],
        ["simulate", "--speed", "20", "--model", "{fifo}"],
        ["simulate", "--speed", "20", "--out", "{fifo}.csv"],
        ["status", "{campaign}"],
    ],
)
def test_no_command_opens_a_path_that_is_not_a_regular_file(tmp_path, capsys, argv):
    """The class of the CLI tester's hangs: a FIFO (or a device) wherever a command reads or
    writes a file is refused in one line, never opened (a FIFO blocks the open for ever, a
    device never ends the read). Watched by an alarm: a hang fails the test."""
    import os
    import signal

    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    os.mkfifo(tmp_path / "f.csv")
    campaign = tmp_path / "c"
    campaign.mkdir()
    os.mkfifo(campaign / "campaign.toml")
    args = [a.format(fifo=fifo, campaign=campaign) for a in argv]

    class Hung(BaseException):  # not an OSError, which a reader would turn into its error
        pass

    def hang(*_):
        raise Hung(f"validate {' '.join(argv)} blocked on a FIFO")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(20)
    try:
        code = cli.main(args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(tmp_path) in err, err
