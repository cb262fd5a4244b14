"""Ctrl-C in `validate report --jobs 2`: exit 130, one line, and no process left behind.

Was: a worker (or the fork server, during its imports) printed a traceback of its own, 1
interrupt in 14 hung the command for good in the pool's shutdown, and one that landed while
numba loaded a cached kernel (a ctypes callback, which drops the exception) let the report run
to its end and exit 0."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from _campaigns import model_record, write_campaign

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT")


def _group(pgid: int) -> list[str]:
    """The processes of the group ``pgid`` (ps), one line each."""
    out = subprocess.run(
        ["ps", "-ww", "-o", "pid=,stat=,args=", "-g", str(pgid)], capture_output=True
    )
    return [line for line in out.stdout.decode().splitlines() if line.strip()]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """24 runs, ingested, over a bump that lifts the wheel, with the unilateral tire: each run
    simulates its contact loss event by event, so the work lasts far longer than it takes the
    workers to start, however busy the machine."""
    from validate.campaign import ingest

    rng = np.random.default_rng(3)
    runs = [
        {"id": f"v{k}", "nominal": 30,
         "data": model_record(30.0, bump_time=1.6, duration=4.0, rng=rng)}
        for k in range(24)
    ]  # fmt: skip
    root = write_campaign(
        tmp_path_factory.mktemp("interrupt") / "c", runs, extra='\n[model]\ntire = "unilateral"\n'
    )
    ingest(root)
    return root


@pytest.mark.parametrize("when", ["during the imports", "while the workers compare"])
@pytest.mark.slow
def test_ctrl_c_stops_everything_with_exit_130(tmp_path, campaign, when):
    root = campaign
    command = [sys.executable, "-m", "validate", "report", "--quiet", "--jobs", "2"]
    proc = subprocess.Popen(
        [*command, "--out", str(tmp_path / "out"), str(root)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # a group of its own, as a terminal's foreground job
    )
    # the command, then multiprocessing's resource tracker and the fork server, then a worker
    # (counted, not told by their command lines, which ps may cut)
    wanted = 3 if when == "during the imports" else 4
    deadline = time.monotonic() + 60
    while len(_group(proc.pid)) < wanted and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.3 if when == "during the imports" else 0.2)  # the server imports for a second
    assert proc.poll() is None, "the command ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)  # once: one that numba's callbacks swallow counts
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert stderr.decode().splitlines() == ["validate report: interrupted"]
    for _ in range(100):  # the fork server leaves once its imports are done
        if not _group(proc.pid):
            break
        time.sleep(0.1)
    assert _group(proc.pid) == []


_SERVER_UNDER_FIRE = """
import os, signal, sys, time
import multiprocessing.forkserver as forkserver
from validate.workers import start_early

signal.signal(signal.SIGINT, lambda *_: print("caller interrupted", flush=True))
start_early()
pid = forkserver._forkserver._forkserver_pid
for _ in range(40):  # from its first instant, through its imports of multiprocessing and on
    os.kill(pid, signal.SIGINT)
    time.sleep(0.005)
time.sleep(0.5)
assert os.waitpid(pid, os.WNOHANG) == (0, 0), "the fork server died of an interrupt"
print("server alive", flush=True)
"""


@pytest.mark.skipif(sys.platform != "linux", reason="the fork server's start, timed")
def test_the_fork_server_ignores_ctrl_c_from_its_first_instant():
    """An interrupt sent to the fork server while its interpreter still imports
    multiprocessing, before its first module can ignore it, is held until then, not a traceback
    (CI saw one when Ctrl-C landed in that window); the caller's own handler is untouched."""
    done = subprocess.run(
        [sys.executable, "-c", _SERVER_UNDER_FIRE], capture_output=True, timeout=120
    )
    assert done.stderr.decode() == ""
    assert done.stdout.decode().splitlines() == ["server alive"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
