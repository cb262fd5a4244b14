"""Verdicts and exit codes of `validate report`: 0 all compared and passed (or no criteria),
1 a run failed its criteria or could not be compared (0 with --allow-fail), 2 bad input."""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _campaigns import LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign.results import VERDICTS
from validate.cli import main


@pytest.fixture(scope="module")
def records():
    rng = np.random.default_rng(12)
    good = model_record(30.0, bump_time=1.6, duration=4.0, rng=rng, height=LOW_BUMP_HEIGHT)
    noise = 0.02 * rng.standard_normal(good.size)  # no bump: cannot be compared
    return good, noise


def _campaign(root: Path, records, *, acceptance: str = "", noise_run: bool = False) -> Path:
    good, noise = records
    runs = [{"id": "v30", "nominal": 30, "data": good}]
    if noise_run:
        runs.append({"id": "quiet", "nominal": 30, "data": noise})
    extra = f"\n[acceptance]\n{acceptance}\n" if acceptance else ""
    return write_campaign(root, runs, extra=extra, height=LOW_BUMP_HEIGHT)


def _verdicts(out: Path) -> dict[str, str]:
    table = pd.read_csv(out / "results.csv", keep_default_na=False)
    doc = json.loads((out / "results.json").read_text())
    from_json = {r["run_id"]: r["verdict"] for r in doc["runs"]}
    from_csv = dict(zip(table["run_id"], table["verdict"], strict=True))
    assert from_csv == from_json
    assert set(from_csv.values()) <= set(VERDICTS)
    # the passed column follows the verdict in both files: never True outside the validity
    # (was: True where the criteria's numbers held and the verdict was outside_validity)
    follows = {"pass": True, "fail": False}
    assert [r["passed"] for r in doc["runs"]] == [follows.get(r["verdict"]) for r in doc["runs"]]
    csv_passed = {"True": True, "False": False, "": None}
    assert [csv_passed[str(p)] for p in table["passed"]] == [
        follows.get(v) for v in table["verdict"]
    ]
    return from_csv


def test_all_passed_exits_0(tmp_path, records, capsys):
    root = _campaign(tmp_path / "c", records, acceptance="peak_error_max = 0.5")
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert _verdicts(out) == {"v30": "pass"}
    assert "verdicts: 1 pass of 1 runs" in capsys.readouterr().out


def test_no_criteria_exits_0(tmp_path, records):
    root = _campaign(tmp_path / "c", records)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert _verdicts(out) == {"v30": "no_criteria"}


def test_failed_criteria_exit_1_unless_allowed(tmp_path, records, capsys):
    # |peak error| <= 0 cannot hold for a noisy record
    root = _campaign(tmp_path / "c", records, acceptance="peak_error_max = 0.0")
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 1
    assert _verdicts(out) == {"v30": "fail"}
    text = capsys.readouterr().out
    assert "verdicts: 1 fail of 1 runs (exit 1)" in text
    assert (out / "index.html").is_file()  # the report is written all the same
    assert main(["report", "--quiet", "--allow-fail", "--out", str(out), str(root)]) == 0
    assert "--allow-fail" in capsys.readouterr().out


@pytest.mark.parametrize("acceptance", ["", "peak_error_max = 0.5"])
def test_a_run_that_cannot_be_compared_exits_1(tmp_path, records, acceptance, capsys):
    """Was: verdict "no_criteria" and exit 0 although [acceptance] exists."""
    root = _campaign(tmp_path / "c", records, acceptance=acceptance, noise_run=True)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 1
    verdicts = _verdicts(out)
    assert verdicts["quiet"] == "not_compared"
    assert verdicts["v30"] == ("pass" if acceptance else "no_criteria")
    summary = capsys.readouterr().out
    assert "1 not_compared" in summary
    quiet = next(line for line in summary.splitlines() if line.startswith("quiet "))
    assert "nan" not in quiet and quiet.split()[-2:] == ["-", "not_compared"]  # was: nan
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "not_compared" in html


def test_a_chain_that_fails_on_a_record_is_not_compared(tmp_path, records):
    """Was: exit 2 after the report had already ingested a new version: a low-pass above the
    record's Nyquist frequency passes the manifest check (the rate is not known there)."""
    root = _campaign(tmp_path / "c", records)
    text = (root / "campaign.toml").read_text()
    (root / "campaign.toml").write_text(
        text + '\n[processing]\nchain = [{ step = "lowpass", cutoff = 5000.0 }]\n'
    )
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 1
    assert _verdicts(out) == {"v30": "not_compared"}
    doc = json.loads((out / "results.json").read_text())
    assert "Nyquist" in doc["runs"][0]["warnings"]


@pytest.mark.parametrize("jobs", ["0", "-3", "x"])
def test_jobs_must_be_positive(tmp_path, records, jobs, capsys):
    root = _campaign(tmp_path / "c", records)
    for command in ("report", "calibrate"):
        with pytest.raises(SystemExit) as exc:
            main([command, "--jobs", jobs, str(root)])
        assert exc.value.code == 2
        assert "expected a whole number >= 1" in capsys.readouterr().err
    assert not (root / ".validate").exists()


def test_report_jobs_runs_in_worker_processes(tmp_path, records, pool_sizes):
    """Was: `--jobs` never reached compare(); the runs went serially."""
    pools = pool_sizes
    good, _ = records
    runs = [{"id": f"v30{k}", "nominal": 30, "data": good} for k in "ab"]
    root = write_campaign(tmp_path / "c", runs, height=LOW_BUMP_HEIGHT)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--jobs", "2", "--out", str(out), str(root)]) == 0
    assert pools == [1]  # --jobs 2: this process and one worker
    assert _verdicts(out) == {"v30a": "no_criteria", "v30b": "no_criteria"}


@pytest.mark.parametrize("jobs", ["2", "3"])
def test_report_jobs_draws_every_run_section_as_jobs_1_does(tmp_path, records, monkeypatch, jobs):
    """Each run's report section is drawn as its comparison completes (by this process with
    one worker, by the process that compared it with more); the page is the one that --jobs
    1 draws in the main process, byte for byte (but for the dates and the command)."""
    import validate.report

    real_render = validate.report.render
    given: list = []

    def spy(comparison, **kwargs):
        given.append(kwargs.get("sections"))
        return real_render(comparison, **kwargs)

    monkeypatch.setattr(validate.report, "render", spy)
    good, _ = records
    runs = [{"id": f"v30{k}", "nominal": 30, "data": good} for k in "abc"]
    root = write_campaign(tmp_path / "c", runs, height=LOW_BUMP_HEIGHT)
    pages = {}
    for n in ("1", jobs):
        out = tmp_path / f"out-{n}"
        assert main(["report", "--quiet", "--jobs", n, "--out", str(out), str(root)]) == 0
        html = (out / "index.html").read_text(encoding="utf-8")
        html = re.sub(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", "TIME", html)  # report, ingest
        html = html.replace(f"--jobs {n} --out {out}", "ARGS")
        pages[n] = [line for line in html.splitlines() if "@bottom-left" not in line]
    serial, parallel = given
    assert serial is None or all(s is None for s in serial)  # drawn by render itself
    assert parallel is not None and len(parallel) == 3
    assert all(isinstance(s, str) and 'class="run' in s for s in parallel)
    assert pages[jobs] == pages["1"]


def _drawn_by(_task: int, _run: object) -> int:
    return os.getpid()


@pytest.mark.parametrize("jobs", [2, 3])
def test_with_one_worker_this_process_draws_every_section(tmp_path, records, jobs):
    """With --jobs 2 the worker never draws (nor imports the report: the command draws the
    campaign's figures anyway); with two workers or more each process draws its own runs'."""
    from validate.campaign import ingest
    from validate.campaign.compare import iter_compare, prepare
    from validate.campaign.executors import worker_pool

    good, _ = records
    runs = [{"id": f"v30{k}", "nominal": 30, "data": good} for k in "abcdef"]
    root = write_campaign(tmp_path / "c", runs, height=LOW_BUMP_HEIGHT)
    ingest(root)
    batches = prepare(root).batches()
    with worker_pool(jobs) as pool:
        assert len(set(pool.map(_slow_pid, [0.2] * (jobs - 1)))) == jobs - 1  # started, ready
        got = list(iter_compare(batches, jobs=jobs, then=[_drawn_by] * len(batches), pool=pool))
    drawn = {extra for *_, extra in got}
    assert len(got) == len(runs)
    if jobs == 2:
        assert drawn == {os.getpid()}
    else:
        assert os.getpid() in drawn and len(drawn) >= 2  # here and in a worker


def _slow_pid(pause: float) -> int:
    time.sleep(pause)
    return os.getpid()


@pytest.mark.slow
def test_report_jobs_draws_the_sections_of_a_fleet_with_a_calibration(
    tmp_path, records, monkeypatch
):
    """Two campaigns in one call, the first compared with its calibrated.toml as well (a batch
    of runs whose sections are not drawn): each page is the one --jobs 1 draws."""
    import validate.report

    real_render = validate.report.render
    given: list = []

    def spy(comparison, **kwargs):
        given.append((comparison.name, kwargs.get("sections")))
        return real_render(comparison, **kwargs)

    monkeypatch.setattr(validate.report, "render", spy)
    good, _ = records
    roots = []
    for name, ids in (("alpha", "ab"), ("beta", "cde")):
        runs = [{"id": f"v30{k}", "nominal": 30, "data": good} for k in ids]
        root = write_campaign(tmp_path / name, runs, height=LOW_BUMP_HEIGHT)
        manifest = root / "campaign.toml"
        manifest.write_text(
            manifest.read_text().replace('name = "synthetic"', f'name = "{name}"'),
            encoding="utf-8",
        )
        roots.append(root)
    vehicle = "\n".join(
        line
        for line in (roots[0] / "campaign.toml").read_text().split("[road]")[0].splitlines()
        if line.startswith(("[vehicle]", "sprung", "unsprung", "suspension", "tire", "wheel"))
    )
    (roots[0] / "calibrated.toml").write_text(
        vehicle.replace("suspension_damping = 475.0", "suspension_damping = 520.0") + "\n",
        encoding="utf-8",
    )
    pages = {}
    for jobs in ("1", "2"):
        out = tmp_path / f"out-{jobs}"
        argv = ["report", "--quiet", "--jobs", jobs, "--out", str(out), *map(str, roots)]
        assert main(argv) == 0
        for name in ("alpha", "beta"):
            html = (out / name / "index.html").read_text(encoding="utf-8")
            html = re.sub(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", "TIME", html)
            html = html.replace(f"--jobs {jobs} --out {out}", "ARGS")
            pages[jobs, name] = [line for line in html.splitlines() if "@bottom-left" not in line]
    assert "calibrated.toml" in "\n".join(pages["1", "alpha"])  # compared with it as well
    assert "calibrated.toml" not in "\n".join(pages["1", "beta"])
    drawn = dict(given[2:])  # --jobs 2: what was drawn as the comparisons arrived, by campaign
    assert {name: len(sections) for name, sections in drawn.items()} == {"alpha": 2, "beta": 3}
    assert all(s is None or isinstance(s, str) for sections in drawn.values() for s in sections)
    assert any(isinstance(s, str) for sections in drawn.values() for s in sections)
    for name in ("alpha", "beta"):
        assert pages["2", name] == pages["1", name]


@pytest.fixture(scope="module")
def lifting_record():
    """A record of the linear quarter car over the 5 cm bump, where its tire would leave the
    road (unloading 9.3 kN against a static 4.1 kN at 30 km/h)."""
    return model_record(30.0, bump_time=1.6, duration=4.0, rng=np.random.default_rng(4))


@pytest.fixture(scope="module")
def linear_report(tmp_path_factory, lifting_record):
    """The lifting record compared with the default (linear) tire: (exit code, out folder)."""
    base = tmp_path_factory.mktemp("linear")
    root = _lifting_campaign(base / "c", lifting_record)
    out = base / "out"
    return main(["report", "--quiet", "--out", str(out), str(root)]), out, root


def _lifting_campaign(root: Path, record, model: str = "") -> Path:
    extra = (  # a 1 s window holds the lift-off (at 0.1 s) and keeps the tire's runs short
        "\n[acceptance]\npeak_error_max = 0.5\n\n[processing]\nwindow_post = 1.0\n"
        + (f"\n[model]\n{model}\n" if model else "")
    )
    return write_campaign(root, [{"id": "v30", "nominal": 30, "data": record}], extra=extra)


def test_lift_off_under_the_linear_tire_is_outside_validity(linear_report, capsys):
    """Was: "pass" (exit 0) with a warning, although the linear tire pulled the wheel down in
    the compared window. Now the verdict is outside_validity, exit 1 (0 with --allow-fail), and
    the summary, results files and exit code agree."""
    code, out, root = linear_report
    assert code == 1
    assert _verdicts(out) == {"v30": "outside_validity"}
    html = (out / "index.html").read_text(encoding="utf-8")
    assert 'data-verdict="outside_validity"><span class="n">1</span>' in html  # the verdict box
    assert "inside the compared window" in html
    assert main(["report", "--quiet", "--allow-fail", "--out", str(out), str(root)]) == 0
    assert "1 outside_validity" in capsys.readouterr().out


@pytest.mark.parametrize("tire", ["unilateral", "auto"])
def test_a_tire_that_may_leave_the_road_is_inside_its_validity(
    tmp_path, lifting_record, linear_report, tire
):
    """With [model] tire = "unilateral" or "auto" the wheel's contact loss is simulated, the
    run is compared against its criteria, and the simulated peak differs from the linear one
    (the unilateral tire cannot pull: the thesis' example drops 13 % at 30 km/h)."""
    _, linear_out, _ = linear_report
    other = _lifting_campaign(tmp_path / tire, lifting_record, f'tire = "{tire}"')
    assert main(["report", "--quiet", "--out", str(tmp_path / "o2"), str(other)]) == 0
    assert _verdicts(tmp_path / "o2") == {"v30": "pass"}
    peaks = [
        pd.read_csv(folder / "results.csv")["simulated_peak"].iloc[0]
        for folder in (linear_out, tmp_path / "o2")
    ]
    assert peaks[1] < 0.95 * peaks[0]
    html = (tmp_path / "o2" / "index.html").read_text(encoding="utf-8")
    assert "unilateral tire" in html


def test_an_unknown_tire_is_bad_input(tmp_path, lifting_record, capsys):
    root = _lifting_campaign(tmp_path / "c", lifting_record, 'tire = "rigid"')
    assert main(["report", "--quiet", "--out", str(tmp_path / "out"), str(root)]) == 2
    err = capsys.readouterr().err
    assert "campaign.toml" in err and "tire must be one of linear, unilateral, auto" in err


def test_simulate_says_which_tire_it_simulates(tmp_path, lifting_record, capsys):
    """[model] tire reaches `validate report`; `validate simulate --params` gives the linear
    model and says so rather than ignoring the key silently."""
    root = _lifting_campaign(tmp_path / "c", lifting_record, 'tire = "unilateral"')
    assert main(["simulate", "--speed", "30", "--params", str(root)]) == 0
    assert "tire = 'unilateral' is not used here" in capsys.readouterr().out
    linear = _lifting_campaign(tmp_path / "lin", lifting_record)
    assert main(["simulate", "--speed", "30", "--params", str(linear)]) == 0
    assert "is not used here" not in capsys.readouterr().out
