"""A real browser opens the rendered report from disk and takes a screenshot.

Headless Chromium (Debian package ``chromium``) loads ``file://.../report.html`` with every
network-related service switched off and ``--enable-logging=stderr --v=0``, so that page
console messages reach stderr as ``INFO:CONSOLE`` lines. The test checks the screenshot
(exists, PNG of the window size, not blank) and that Chromium logged nothing about the page.

What of Chromium's stderr is ignored (see :data:`IGNORED_COMPONENTS`): ERROR lines whose
source file is in Chromium's D-Bus, GPU/graphics, sandbox or Bluetooth code. In a container
without a system bus, GPU or user namespace these always appear (``dbus/bus.cc: Failed to
connect to the bus``, ``dbus/object_proxy.cc: Failed to call method``, ``gpu/...``,
``viz/...``) and say nothing about the page. Lines without a ``[pid:tid:date:LEVEL:file]``
prefix (such as the Debian wrapper script's ``/usr/bin/chromium: 9: [: ...: unexpected
operator``) and WARNING/INFO lines are ignored too, except ``CONSOLE`` lines and any line
naming the report file, which always fail the test: the page has no script, so any
console message means something went wrong (a blocked or failed load, a parse error).

Without Chromium the test is skipped, unless ``VALIDATE_REQUIRE_BROWSER=1`` (set by CI),
which turns the skip into a failure.
"""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from _report_fixture import make_comparison
from validate.report import render

WIDTH, HEIGHT = 1280, 2000
IGNORED_COMPONENTS = (
    "dbus/",
    "device/bluetooth/",
    "gpu/",
    "media/gpu/",
    "ui/gl/",
    "ui/ozone/",
    "components/viz/",
    "viz/",
    "sandbox/",
)
"""Chromium source directories whose ERROR lines are environment noise, not page errors."""

_LOG = re.compile(r"^\[[\d:/.]+:(?P<level>[A-Z]+):(?P<where>[^\]]+)\]")


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def page_errors(stderr: str, report: Path) -> list[str]:
    """The lines of Chromium's stderr that are about the page (see the module docstring)."""
    bad = []
    for line in stderr.splitlines():
        if report.name in line or "CONSOLE" in line:
            bad.append(line)
            continue
        m = _LOG.match(line)
        if m is None or m.group("level") not in ("ERROR", "FATAL"):
            continue
        if not m.group("where").startswith(IGNORED_COMPONENTS):
            bad.append(line)
    return bad


def test_page_errors_filter(tmp_path: Path) -> None:
    report = tmp_path / "report.html"
    noise = (
        "/usr/bin/chromium: 9: [: 25276018688: unexpected operator\n"
        "[1:2:1214/021731.357892:ERROR:dbus/bus.cc:405] Failed to connect to the bus\n"
        "[1:2:1214/021731.433558:WARNING:media/gpu/vaapi/vaapi_wrapper.cc:1655] no devices\n"
    )
    assert page_errors(noise, report) == []
    console = '[1:1:1214/1.2:INFO:CONSOLE:1] "boom", source: file:///tmp/x.html (1)'
    other = "[1:1:1214/1.2:ERROR:content/browser/x.cc:1] something else"
    assert page_errors(f"{noise}{console}\n{other}\n", report) == [console, other]


def headless(chromium: str, profile: Path) -> list[str]:
    """Chromium headless and offline (no network, no first-run work), with a throw-away
    profile and the page's console messages on stderr (:func:`page_errors` reads them)."""
    return [
        chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--enable-logging=stderr",
        "--v=0",
    ]


@pytest.fixture(scope="module")
def chromium() -> str:
    path = _chromium()
    if path is None:
        msg = "headless Chromium is not installed (Debian: apt-get install -y chromium)"
        if os.environ.get("VALIDATE_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{msg}, and VALIDATE_REQUIRE_BROWSER=1")
        pytest.skip(msg)
    return path


@pytest.mark.slow
def test_report_in_headless_chromium(chromium: str, tmp_path: Path) -> None:
    report = tmp_path / "report.html"
    report.write_text(render(make_comparison()), encoding="utf-8")
    shot = tmp_path / "report.png"
    cmd = [
        *headless(chromium, tmp_path / "profile"),
        f"--screenshot={shot}",
        f"--window-size={WIDTH},{HEIGHT}",
        report.as_uri(),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert shot.is_file(), proc.stderr[-2000:]

    head = shot.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert head[12:16] == b"IHDR"
    assert struct.unpack(">II", head[16:24]) == (WIDTH, HEIGHT)

    pixels = matplotlib.image.imread(shot)[:, :, :3]
    assert float(pixels.std()) > 0.05  # not a blank page
    ink = np.mean(pixels.mean(axis=2) < 0.6)
    assert ink > 0.01  # text and figures drawn

    assert page_errors(proc.stderr, report) == []
