"""The notebook API: what ``import validate`` gives a script, and the flow of the README's
"From Python" section using only those root names.

Root exports are lazy (PEP 562): ``import validate`` must not load the heavy dependencies,
every name of ``__all__`` must resolve to the object of the module that defines it, and the
whole pipeline (read → load_manifest → ingest → compare → ``_repr_html_`` → save) must run
through ``validate.<name>`` alone.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import textwrap
from html.parser import HTMLParser
from importlib.resources import as_file, files
from pathlib import Path

import numpy as np
import pytest

import validate

HEAVY = ("pandas", "pyarrow", "pyuff", "scipy", "matplotlib", "jinja2")
"""Packages that ``import validate`` must not import."""

KEEP_RUNS = ("v20a", "v30a")
"""The runs of the packaged example kept in the test's copy: one NVGate text, one UFF 58, so
compare takes seconds instead of the eight runs' tens of seconds."""


def _python(code: str) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter (nothing imported yet)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )


# --- the root exports ------------------------------------------------------------------------


def test_import_validate_loads_no_heavy_dependency():
    done = _python(
        """
        import json, sys
        import validate
        print(json.dumps(sorted(sys.modules)))
        """
    )
    assert done.returncode == 0, done.stderr
    loaded = {name.split(".")[0] for name in json.loads(done.stdout)}
    assert loaded.isdisjoint(HEAVY), sorted(loaded & set(HEAVY))


def test_taking_a_name_loads_what_it_needs_and_no_more():
    """The lazy loading really is lazy: the model imports scipy but not jinja2 or matplotlib."""
    done = _python(
        """
        import json, sys
        import validate
        validate.QuarterCarParams
        print(json.dumps(sorted(sys.modules)))
        """
    )
    assert done.returncode == 0, done.stderr
    loaded = {name.split(".")[0] for name in json.loads(done.stdout)}
    assert "scipy" in loaded
    assert loaded.isdisjoint({"jinja2", "matplotlib"})


@pytest.mark.slow
def test_every_exported_name_resolves_in_a_fresh_interpreter():
    done = _python(
        """
        import validate
        for name in validate.__all__:
            value = getattr(validate, name)
            assert value is not None, name
            assert name in dir(validate), name
        print(len(validate.__all__))
        """
    )
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) == len(validate.__all__)


def test_the_exports_are_the_defining_modules_objects():
    from validate._version import __version__
    from validate.campaign import campaign_status, ingest, load_manifest
    from validate.campaign.calibrate import calibrate, write_calibrated_toml
    from validate.campaign.compare import compare
    from validate.campaign.recording import read
    from validate.errors import ValidateError
    from validate.model import (
        FullCarParams,
        HalfSineBump,
        ISO8608Road,
        QuarterCarParams,
        RoadProfile,
        TrapezoidalBump,
        peak_table,
        simulate,
    )
    from validate.report import render
    from validate.signal import Signal, Step

    expected = {
        "FullCarParams": FullCarParams,
        "HalfSineBump": HalfSineBump,
        "ISO8608Road": ISO8608Road,
        "QuarterCarParams": QuarterCarParams,
        "RoadProfile": RoadProfile,
        "Signal": Signal,
        "Step": Step,
        "TrapezoidalBump": TrapezoidalBump,
        "ValidateError": ValidateError,
        "__version__": __version__,
        "calibrate": calibrate,
        "campaign_status": campaign_status,
        "compare": compare,
        "ingest": ingest,
        "load_manifest": load_manifest,
        "peak_table": peak_table,
        "read": read,
        "render": render,
        "simulate": simulate,
        "write_calibrated_toml": write_calibrated_toml,
    }
    assert sorted(validate.__all__) == sorted(expected)
    for name, value in expected.items():
        assert getattr(validate, name) is value, name
    for name in ("compare", "calibrate", "render", "simulate", "read", "ingest"):
        assert callable(getattr(validate, name)) and getattr(validate, name).__name__ == name


def test_unknown_names_and_submodules():
    with pytest.raises(AttributeError, match="has no attribute 'comapre'"):
        _ = validate.comapre
    from validate import cli  # a submodule is still found by the import system

    assert callable(cli.main)


# --- the notebook flow -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def example(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the packaged example campaign with only :data:`KEEP_RUNS`."""
    campaign = tmp_path_factory.mktemp("notebook") / "campaign"
    with as_file(files("validate") / "examples" / "xuv500") as source:
        shutil.copytree(source, campaign, ignore=shutil.ignore_patterns(".validate"))
    manifest = campaign / "campaign.toml"
    head, *runs = manifest.read_text(encoding="utf-8").split("[[runs]]\n")
    kept = [run for run in runs if any(f'id = "{k}"' in run for k in KEEP_RUNS)]
    assert len(kept) == len(KEEP_RUNS)
    manifest.write_text(head + "".join(f"[[runs]]\n{run}" for run in kept), encoding="utf-8")
    return campaign


class _Rows(HTMLParser):
    """The text of each cell of each table row."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None and self.rows:
            self.rows[-1].append(" ".join("".join(self._cell).split()))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def test_read_load_ingest_compare_show_save(example, tmp_path):
    manifest = validate.load_manifest(example)
    assert [run.id for run in manifest.runs] == list(KEEP_RUNS)

    ingested = validate.ingest(example)
    assert [run.run_id for run in ingested.added] == list(KEEP_RUNS)
    assert [s.state for s in validate.campaign_status(example)] == ["ingested"] * 2

    comparison = validate.compare(example)
    assert [run.run_id for run in comparison.runs] == list(KEEP_RUNS)
    assert comparison.table["run_id"].tolist() == list(KEEP_RUNS)

    html = comparison._repr_html_()
    parser = _Rows()
    parser.feed(html)
    for run in comparison.runs:
        rows = [row for row in parser.rows if run.run_id in row]
        assert len(rows) == 1, (run.run_id, parser.rows)
        assert run.verdict in rows[0], (run.run_id, run.verdict, rows[0])

    out = tmp_path / "out"
    comparison.save(out)
    assert (out / "results.json").is_file()
    with (out / "results.csv").open(newline="", encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    assert [row["run_id"] for row in table] == list(KEEP_RUNS)
    assert [row["verdict"] for row in table] == [run.verdict for run in comparison.runs]
    doc = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert [row["run_id"] for row in doc["runs"]] == list(KEEP_RUNS)

    page = validate.render(comparison)
    assert page.lstrip().lower().startswith("<!doctype html")
    assert all(run_id in page for run_id in KEEP_RUNS)


def test_read_and_process_a_raw_file(example):
    [sig] = validate.read(example / "raw" / "v20a_20kmh.txt")
    assert isinstance(sig, validate.Signal)
    assert sig.unit == "m/s^2"
    assert sig.history == ()

    smooth = sig.apply("lowpass", cutoff=30.0)
    assert smooth is not sig and sig.history == ()
    assert [(s.name, s.params["cutoff"], s.params["order"]) for s in smooth.history] == [
        ("lowpass", 30.0, 4)
    ]
    filtered = sig.filter("lowpass", cutoff=30.0)
    np.testing.assert_array_equal(filtered.data, smooth.data)
    assert filtered.history == smooth.history

    chained = smooth.apply("resample", fs=512.0).filter("highpass", cutoff=0.5)
    assert [s.name for s in chained.history] == ["lowpass", "resample", "highpass"]
    assert chained.fs == 512.0
    with pytest.raises(validate.ValidateError, match="unknown step 'smooth'"):
        sig.apply("smooth")


def test_simulate_from_the_root():
    params = validate.QuarterCarParams(
        sprung_mass=378.25,
        unsprung_mass=38.42,
        suspension_stiffness=14900.0,
        suspension_damping=475.0,
        tire_stiffness=150000.0,
    )
    assert params == validate.QuarterCarParams.seed_table_5_1()
    road = validate.HalfSineBump(height=0.05, length=0.4)
    history = validate.simulate(params, road, 30.0, fs=1000.0, duration=3.0)
    assert len(history) == 3000
    assert history.index.name == "time"
    [peaks] = validate.peak_table(params, road, [30.0], fs=1000.0, duration=3.0).to_dict(
        orient="records"
    )
    peak = float(np.max(np.abs(history["sprung_acceleration"])))
    assert peak == pytest.approx(peaks["peak_sprung_acceleration"])
    assert peak > 1.0  # m/s², a 50 mm bump at 30 km/h is felt


# --- validate.read with the reader keys ----------------------------------------------------


PHONE_KEYS = {
    "time_format": "%H:%M:%S:%f",
    "unit": "g",
    "axes": ["gFx", "gFy", "gFz"],
    "resample": 200.0,
    "max_gap": 0.5,
    "start": 2.0,
    "end": 30.0,
}
"""A phone log's keys as a notebook writes them (a list, numbers)."""


@pytest.fixture(scope="module")
def phone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from _loggers import write_phone_csv

    path = tmp_path_factory.mktemp("phone") / "phone.csv"
    write_phone_csv(path, seconds=32.0)
    return path


def test_read_takes_the_reader_keys_of_a_run(phone):
    """``validate.read`` with the keys gives what ``[[runs]]`` and ``validate inspect`` give:
    one declaration of the keys, read three ways."""
    from validate.campaign.recording import read_recording
    from validate.campaign.run_keys import keys_from_flags, parse_run_keys
    from validate.io.reader_keys import reader_keys

    [vertical] = validate.read(phone, channel="vertical", **PHONE_KEYS)
    entry = {**PHONE_KEYS, "channel": "vertical"}
    from_manifest = parse_run_keys(Path("campaign.toml"), "run 'p'", entry)
    from_flags = keys_from_flags(
        unit="g",
        units=None,
        time_column=None,
        time_format="%H:%M:%S:%f",
        axes="gFx,gFy,gFz",
        resample=200.0,
        max_gap=0.5,
        start=2.0,
        end=30.0,
        speed_channel=None,
        speed_unit=None,
    )
    assert reader_keys(**PHONE_KEYS) == from_manifest == from_flags
    stored = read_recording(phone, from_manifest, select="vertical").signal("vertical")
    np.testing.assert_array_equal(vertical.data, stored.data)
    assert (vertical.name, vertical.fs, vertical.unit) == ("vertical", 200.0, "m/s^2")
    assert vertical.t0 == pytest.approx(2.0, abs=0.01)
    assert [s.name for s in vertical.history] == ["window", "resample_irregular", "vertical"]
    # without channel: every channel, the vertical last
    assert [s.name for s in validate.read(phone, **PHONE_KEYS)] == ["gFx", "gFy", "gFz", "vertical"]


@pytest.mark.parametrize(
    ("keys", "problem"),
    [
        ({"resampel": 200.0}, r"no reader key 'resampel' \(the reader keys: axes, end, "),
        ({"axes": "gFx,gFy,gFz"}, r"axes must be three channel names"),
        ({"resample": "200"}, r"resample must be a number, found '200'"),
        ({"units": ["g"]}, r"units must map column names to units"),
        ({**PHONE_KEYS, "channel": "gFw"}, r"no channel 'gFw' \(it holds 'gFx', 'gFy', 'gFz', "),
        ({"time_format": "%H:%M:%S:%f", "unit": "g"}, r"line \d+: uneven time step .*resample"),
        ({"unit": "g"}, r"line 2, column 1 \('time'\): '23:59:50:0000' is not a number"),
    ],
)
def test_read_refuses_bad_keys_naming_the_file(phone, keys, problem):
    with pytest.raises(validate.ValidateError, match=rf"^{phone}: .*{problem}"):
        validate.read(phone, **keys)


def test_the_plain_reader_points_to_validate_read(phone):
    with pytest.raises(validate.ValidateError, match=r"resample is a reader key: .*validate\.read"):
        validate.io.read(phone, unit="g", resample=200.0)
