"""The corpus of malformed inputs (``tests/corpus/``, written by ``tools/make_corpus.py``).

Each bad file must raise the exact :class:`~validate.errors.ValidateError` subclass listed in
``tests/corpus/EXPECTED.json``, with a message that starts with the file's path and names the
place (line, dataset and record, track, section and key). Files under ``tolerated/`` carry a
defect that does not change what they hold: they must read back the listed values.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

import validate
import validate.errors
from validate.campaign import ingest, load_manifest
from validate.io import FORMATS

CORPUS = Path(__file__).parent / "corpus"
TOOL = Path(__file__).parents[1] / "tools" / "make_corpus.py"
EXPECTED = json.loads((CORPUS / "EXPECTED.json").read_text(encoding="utf-8"))
BAD = EXPECTED["bad"]
TOLERATED = EXPECTED["tolerated"]


def _generator():
    spec = importlib.util.spec_from_file_location("make_corpus", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_corpus_is_what_the_generator_writes():
    files = _generator().build()
    on_disk = {
        p.relative_to(CORPUS).as_posix(): p.read_bytes() for p in CORPUS.rglob("*") if p.is_file()
    }
    assert sorted(on_disk) == sorted(files), "run: python tools/make_corpus.py"
    changed = [name for name, data in files.items() if on_disk[name] != data]
    assert not changed, f"stale corpus files {changed}; run: python tools/make_corpus.py"


def test_corpus_size_and_coverage():
    sizes = [p.stat().st_size for p in CORPUS.rglob("*") if p.is_file()]
    assert sum(sizes) < 2 * 1024 * 1024
    per_kind = {}
    for name in BAD:
        per_kind[name.split("/")[0]] = per_kind.get(name.split("/")[0], 0) + 1
    assert per_kind["nvgate"] + per_kind["uff"] + per_kind["csv"] >= 30
    assert per_kind["manifest"] >= 10
    assert any(e["call"] == "ingest" for e in BAD.values())


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_file_raises_the_expected_error(name, tmp_path):
    expected = BAD[name]
    error = getattr(validate.errors, expected["error"])
    path = CORPUS / name
    if expected["call"] == "read":
        call, prefix = (lambda: validate.read(path)), str(path)
    elif expected["call"] == "load_manifest":
        call, prefix = (lambda: load_manifest(path)), str(path)
    else:
        campaign = tmp_path / "campaign"
        campaign.mkdir()
        shutil.copyfile(path, campaign / "campaign.toml")
        manifest = load_manifest(campaign)  # the manifest itself is fine
        missing = next(r for r in manifest.runs if not r.path.is_file())
        call, prefix = (lambda: ingest(campaign)), str(missing.path)
    with pytest.raises(error) as info:
        call()
    assert type(info.value) is error
    message = str(info.value)
    assert message.startswith(prefix), message
    assert re.search(expected["match"], message), (message, expected["match"])
    assert "\n" not in message


@pytest.mark.parametrize("name", sorted(TOLERATED))
def test_tolerated_file_reads_back(name):
    expected = TOLERATED[name]
    path = CORPUS / name
    if "manifest" in expected:
        manifest = load_manifest(path)
        assert manifest.name == expected["manifest"]["name"]
        assert [r.id for r in manifest.runs] == expected["manifest"]["runs"]
        return
    signals = validate.read(path)
    assert len(signals) == len(expected["signals"])
    for signal, want in zip(signals, expected["signals"], strict=True):
        assert signal.npts == want["npts"]
        assert signal.fs == want["fs"]
        assert signal.unit == want["unit"]
        np.testing.assert_allclose(
            [signal.data[0], signal.data[-1], signal.data.sum()],
            [want["first"], want["last"], want["sum"]],
            rtol=1e-5,
            atol=1e-5,
        )
    if "original_unit" in expected:  # of the first channel
        assert signals[0].meta["original_unit"] == expected["original_unit"]


@pytest.mark.parametrize("name", sorted(n for n in {**BAD, **TOLERATED} if "manifest" not in n))
def test_sniffers_never_raise_on_the_corpus(name):
    head = (CORPUS / name).read_bytes()[:4096]
    for module in FORMATS.values():
        assert module.sniff(head) in (True, False)


TEN_MB = 10 * 1024 * 1024


def _nvgate_head(points: int = 3) -> bytes:
    return (
        b"Sampling_frequency\t1.024e+03\nNumber_of_tracks\t1\nNumber_of_points\t"
        + str(points).encode()
        + b"\nTrack\t1\nName\tInput 1\nUnit\tm/s2\nCoef_A\t1\nEND_INFO\nBEGIN_DATA\n"
    )


@pytest.mark.parametrize(
    ("kind", "make", "expect"),
    [
        (
            "nvgate_digits",
            lambda: _nvgate_head() + b"0.5\n0.25\n" + b"1" * TEN_MB,
            r"line 12: the file ends without a line end",
        ),
        (
            "nvgate_values",
            lambda: _nvgate_head() + b"0.5\n" + b"0.25\t" * (TEN_MB // 5) + b"\n0.1\n",
            r"line 11: expected 1 values, found \d+",
        ),
        (
            "nvgate_header",
            lambda: (
                _nvgate_head().replace(b"Name\tInput 1", b"Name\t" + b"x" * TEN_MB)[:-1]
                + b"\n0.1\n0.2\n0.3"
            ),
            r"line 12: the file ends without a line end",
        ),
        (
            "nvgate_header_key",
            lambda: _nvgate_head().replace(b"Name\tInput 1", b"\xff" * TEN_MB) + b"0.1\n",
            r"line 5: not a 'Key Value' header line",
        ),
        (
            "csv",
            lambda: b"time [s],a [g]\n0,1\n0.001," + b"9" * TEN_MB + b"\n",
            r"line 3, column 2 \('a'\): '9{20,}' is not a finite sample",
        ),
        (
            "uff",
            lambda: (
                (CORPUS / "tolerated" / "uff_single_partly_filled_last_line.uff")
                .read_bytes()
                .replace(b"\n    -1\n", b"  1.00000E+00" * (TEN_MB // 13) + b"\n    -1\n", 1)
            ),
            r"dataset 1 \(type 58\): record 7 declares 40 points, the data holds \d+ \(more",
        ),
    ],
)
def test_enormous_line_is_refused_quickly(tmp_path, kind, make, expect):
    path = tmp_path / f"{kind}.dat"
    path.write_bytes(make())
    start = time.perf_counter()
    with pytest.raises(validate.errors.FormatError) as info:
        validate.read(path)
    assert time.perf_counter() - start < 30
    message = str(info.value)
    assert message.startswith(str(path))
    assert re.search(expect, message), message
    assert len(message) < 1000
