"""Several campaigns in one `validate report`, and the runs on a Dask cluster (--scheduler):
the overview page, the checks before anything is computed, results equal to --jobs 1, a lost
worker's task run again."""

from __future__ import annotations

import json
import multiprocessing
import multiprocessing.forkserver
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _campaigns import LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign import ingest, load_manifest
from validate.campaign.compare import compare, compare_runs, ingested_runs
from validate.campaign.outputs import REPORT_MARKER, check_report_dir
from validate.campaign.results import VERDICTS, results_files
from validate.cli import main
from validate.errors import ClusterError, OutputError
from validate.report.overview import CampaignMean, CampaignRow, render_overview

FAST = "\n[processing]\nwindow_post = 0.4\n"
"""A short compared window: the ISO 18571 DTW costs ~0.1 s a run instead of ~1.5 s."""


@pytest.fixture(scope="module")
def record():
    rng = np.random.default_rng(16)
    return model_record(30.0, bump_time=0.6, duration=1.5, rng=rng, height=LOW_BUMP_HEIGHT)


def _campaign(root: Path, name: str, record, *, runs: int = 1, acceptance: str = "") -> Path:
    extra = FAST + (f"\n[acceptance]\n{acceptance}\n" if acceptance else "")
    data = [
        {"id": f"v30{k}", "nominal": 30, "data": record, "bump_time": 0.6} for k in "abc"[:runs]
    ]  # with the trigger at the bump: the ISO 18571 rating (and the overview's mean) assessed
    write_campaign(root, data, extra=extra, height=LOW_BUMP_HEIGHT)
    manifest = root / "campaign.toml"
    manifest.write_text(manifest.read_text().replace('"synthetic"', f'"{name}"', 1))
    return root


@pytest.fixture(scope="module")
def client():
    """One local cluster of two worker processes for the module.

    The workers are forked from a fork server that imported validate once (Dask's
    ``multiprocessing-method = forkserver``; started here with validate in its preload list)
    instead of spawned, each importing validate again (~2 s of CPU a worker): measured on this
    machine, the workers' import, start and stop cost ~0.3 s instead of ~6 s, and a killed
    worker comes back at once. Dask is imported here, not at collection (~1.5 s in every
    pytest worker)."""
    import dask
    from distributed import Client, LocalCluster

    from validate.workers import preload

    context = multiprocessing.get_context("forkserver")  # the server of --jobs, and Dask's too
    context.set_forkserver_preload(preload(render=True, extra=("distributed",)))
    multiprocessing.forkserver.ensure_running()
    with (
        dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}),
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def _without_timestamp(payload: bytes) -> dict:
    doc = json.loads(payload)
    doc.pop("created_at")
    return doc


@pytest.mark.slow
def test_fleet_on_a_cluster_equals_serial_with_an_overview(client, tmp_path, record, capsys):
    alpha = _campaign(tmp_path / "a", "alpha", record, acceptance="peak_error_max = 0.5")
    beta = _campaign(tmp_path / "b", "beta", record, acceptance="peak_error_max = 0.0")
    out = tmp_path / "out"
    address = client.scheduler.address
    argv = ["report", "--quiet", "--scheduler", address, "--out", str(out), str(alpha), str(beta)]
    assert main(argv) == 1  # the worst campaign: beta fails |peak error| <= 0
    text = capsys.readouterr().out
    assert f"alpha: 1 pass of 1 runs: {out / 'alpha' / 'index.html'}" in text
    assert "beta: 1 fail of 1 runs" in text
    assert f"overview: {out / 'index.html'}" in text
    assert "verdicts: 1 pass, 1 fail of 2 runs in 2 campaigns (exit 1)" in text

    for name, root in (("alpha", alpha), ("beta", beta)):
        serial = results_files(compare(root, jobs=1))["results.json"]
        written = (out / name / "results.json").read_bytes()
        assert _without_timestamp(written) == _without_timestamp(serial)
        assert (out / name / "index.html").is_file()

    # the overview's numbers, recomputed from each campaign's own results.csv
    table = pd.read_csv(out / "campaigns.csv", keep_default_na=False)
    assert list(table["campaign"]) == ["alpha", "beta"]
    for row in table.to_dict(orient="records"):
        runs = pd.read_csv(out / row["campaign"] / "results.csv", keep_default_na=False)
        assert row["runs"] == len(runs)
        for verdict in VERDICTS:
            assert row[verdict] == int((runs["verdict"] == verdict).sum())
        mean_peak = runs["peak_error_rel"].abs().mean()
        assert row["mean_abs_peak_error_rel"] == pytest.approx(mean_peak, rel=1e-9)
        assert row["mean_iso18571"] == pytest.approx(runs["iso18571"].mean(), rel=1e-9)
        assert (out / row["report"]).is_file()
    doc = json.loads((out / "campaigns.json").read_text())
    assert [c["campaign"] for c in doc["campaigns"]] == ["alpha", "beta"]
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.index('href="beta/index.html"') < page.index('href="alpha/index.html"')
    assert "1 of 2 campaigns with every run accepted" in page
    assert (out / REPORT_MARKER).is_file()


def test_relative_campaign_paths_reach_workers_in_another_folder(
    client, tmp_path, record, monkeypatch
):
    """Was: `report c/alpha --scheduler ...` sent the relative path to the workers, which ran
    elsewhere: exit 2, "no campaign manifest here". The files a worker reads go absolute."""
    root = _campaign(tmp_path / "c", "relative", record, acceptance="peak_error_max = 0.5")
    elsewhere = tmp_path / "worker-home"
    elsewhere.mkdir()
    homes = client.run(os.getcwd)
    client.run(os.chdir, str(elsewhere))
    try:
        monkeypatch.chdir(tmp_path)
        argv = ["report", "--quiet", "--scheduler", client.scheduler.address, "--out", "o", "c"]
        assert main(argv) == 0
    finally:
        for worker, home in homes.items():
            client.run(os.chdir, home, workers=[worker])
    serial = results_files(compare(root, jobs=1))["results.json"]
    written = (tmp_path / "o" / "results.json").read_bytes()
    assert _without_timestamp(written) == _without_timestamp(serial)


def _kill_first_task(marker: Path):
    """A worker plugin that kills the worker process starting the first task, once (the marker
    file remembers; the class is local, so the workers get it by value)."""
    from distributed import WorkerPlugin

    class KillFirstTask(WorkerPlugin):
        def transition(self, key, start, finish, **kwargs) -> None:
            if finish != "executing":
                return
            try:
                os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            except FileExistsError:
                return
            os._exit(1)

    return KillFirstTask()


def test_a_lost_worker_is_retried(client, tmp_path, record):
    root = _campaign(tmp_path / "c", "lost", record, runs=2)
    ingest(root)
    manifest = load_manifest(root)
    tasks, _ = ingested_runs(manifest)
    marker = tmp_path / "killed"
    client.register_plugin(_kill_first_task(marker), name="kill-first-task")
    done: list[str] = []
    try:
        remote = compare_runs(manifest, tasks, client=client, progress=done.append)
    finally:
        client.unregister_worker_plugin("kill-first-task")
    assert marker.exists()  # a worker did die under a task
    assert sorted(done) == ["v30a", "v30b"]  # the progress callback, once per run
    serial = compare_runs(manifest, tasks, jobs=1)
    assert [r.run_id for r in remote] == ["v30a", "v30b"]  # task order, not completion order
    pd.testing.assert_frame_equal(
        pd.DataFrame([r.row for r in remote]), pd.DataFrame([r.row for r in serial])
    )


def test_a_worker_of_another_version_is_refused(client, tmp_path, record, monkeypatch):
    import validate.campaign.executors as executors

    root = _campaign(tmp_path / "c", "other", record)
    ingest(root)
    manifest = load_manifest(root)
    tasks, _ = ingested_runs(manifest)
    monkeypatch.setattr(executors, "__version__", "0.0.0")  # this client, as the workers see it
    with pytest.raises(ClusterError, match=r"worker runs validate \S+, this client 0\.0\.0"):
        compare_runs(manifest, tasks, client=client)


def test_a_bad_campaign_is_refused_before_anything_is_written(tmp_path, record, capsys):
    good = _campaign(tmp_path / "good", "good", record)
    bad = _campaign(tmp_path / "bad", "bad", record)
    (bad / "raw" / "v30a.txt").unlink()
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(good), str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(bad / "raw" / "v30a.txt") in err and "not found" in err
    assert not (good / ".validate").exists()  # not even ingested
    assert not out.exists()

    (bad / "campaign.toml").write_text("[campaign]\nname = 'bad'\n")
    assert main(["report", "--quiet", "--out", str(out), str(good), str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad / "campaign.toml") in err
    assert not (good / ".validate").exists() and not out.exists()


def test_duplicate_names_are_refused(tmp_path, record, capsys):
    one = _campaign(tmp_path / "one", "same", record)
    two = _campaign(tmp_path / "two", "same", record)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(one), str(two)]) == 2
    err = capsys.readouterr().err
    assert f"{two / 'campaign.toml'}: campaign name 'same' is also that of {one}" in err
    for again in (one, one / "campaign.toml", tmp_path / "one" / ".." / "one"):
        assert main(["report", "--quiet", "--out", str(out), str(one), str(again)]) == 2
        err = capsys.readouterr().err  # was: "give each campaign a name of its own"
        assert "is given twice; give it once" in err and "name of its own" not in err
    assert not out.exists() and not (one / ".validate").exists()


def test_jobs_with_a_scheduler_and_an_unreachable_scheduler(tmp_path, record, capsys):
    root = _campaign(tmp_path / "c", "c", record)
    for jobs in ("2", "1"):  # an explicit 1 too (was: taken as no --jobs at all)
        assert (
            main(["report", "--quiet", "--jobs", jobs, "--scheduler", "tcp://x:1", str(root)]) == 2
        )
        assert "give one of the two" in capsys.readouterr().err
    import dask
    import distributed  # noqa: F401  (its config defaults first: leaving a dask.config.set made
    # before them would drop the whole "distributed" section, and a later LocalCluster with it)

    with dask.config.set({"distributed.comm.timeouts.connect": "0.2s"}):
        argv = ["--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:1", str(root)]
        assert main(["report", "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert "tcp://127.0.0.1:1: cannot connect to the Dask scheduler" in err
    assert len(err.strip().splitlines()) == 1
    assert not (root / ".validate").exists()  # nothing ingested


def test_a_scheduler_address_where_another_service_answers(tmp_path, record, capsys):
    """Was: after ~65 s a traceback ending in "Unable to allocate 3.01 EiB" (an HTTP reply
    read as a Dask message) and exit 1, as if a run had failed. Now one line, exit 2."""
    import socket
    import threading

    import dask
    import distributed  # noqa: F401  (its config defaults first, as above)

    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def answer() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            with conn:
                conn.recv(65536)
                conn.sendall(b"HTTP/1.0 400 Bad Request\r\n\r\n<html>bad</html>\r\n" * 4)

    threading.Thread(target=answer, daemon=True).start()
    root = _campaign(tmp_path / "c", "c", record)
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": "5s"}):
            argv = ["--out", str(tmp_path / "o"), "--scheduler", f"tcp://127.0.0.1:{port}"]
            assert main(["report", "--quiet", *argv, str(root)]) == 2
    finally:
        server.close()
    err = capsys.readouterr().err
    assert f"127.0.0.1:{port}: cannot connect to the Dask scheduler" in err
    assert len(err.strip().splitlines()) == 1
    assert not (root / ".validate").exists()


def test_without_distributed_the_scheduler_says_what_to_install(
    tmp_path, record, capsys, monkeypatch
):
    root = _campaign(tmp_path / "c", "c", record)
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    argv = ["--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:1", str(root)]
    assert main(["report", "--quiet", *argv]) == 2
    assert "pip install 'validate[dask]'" in capsys.readouterr().err
    assert not (root / ".validate").exists()


def test_reports_folder_of_single_campaign_reports_takes_the_overview(tmp_path):
    reports = tmp_path / "reports"
    (reports / "alpha").mkdir(parents=True)
    (reports / "alpha" / REPORT_MARKER).write_text("")
    assert check_report_dir(reports) == reports.resolve()
    (reports / "notes.txt").write_text("mine")  # a file validate did not write
    with pytest.raises(OutputError, match="was not written by validate"):
        check_report_dir(reports)


def _row(name: str, title: str, *, accepted: int, runs: int, peak: float | None) -> CampaignRow:
    verdicts = {v: 0 for v in VERDICTS}
    verdicts["pass"], verdicts["fail"] = accepted, runs - accepted
    means = (
        CampaignMean(
            column="peak_error_rel", label="|peak error|", absolute=True, mean=peak,
            runs=runs if peak is not None else 0, percent=True, grade=None,
        ),
        CampaignMean(
            column="iso18571", label="ISO 18571 rating R", absolute=False, mean=0.9,
            runs=runs, percent=False, grade="good",
        ),
    )  # fmt: skip
    return CampaignRow(
        name=name,
        title=title,
        link=f"{name}/index.html",
        runs=runs,
        verdicts=tuple(verdicts.items()),
        accepted=accepted,
        means=means,
    )


def test_overview_page_escapes_and_orders():
    rows = [
        _row("ok", "Bumps <b>&</b> \u202eevil", accepted=2, runs=2, peak=0.0512345),
        _row("bad", "Second", accepted=1, runs=3, peak=None),
    ]
    page = render_overview(rows, created_at="2026-01-01T00:00:00+00:00")
    assert "<b>" not in page and "Bumps &lt;b&gt;&amp;&lt;/b&gt; \ufffdevil" in page
    assert page.index('data-campaign="bad"') < page.index('data-campaign="ok"')
    assert '<td class="num" data-col="peak_error_rel">5.123</td>' in page  # percent, 4 digits
    assert '<td class="num" data-col="peak_error_rel">—</td>' in page  # no run with a value
    assert "3 of 5 runs accepted" in page and "1 of 2 campaigns" in page
    assert "<script" not in page and "<link" not in page and "src=" not in page
