"""The ``validate`` command line: argparse sub-commands.

This is the only module that prints, exits or picks paths. Exit codes (:data:`EXIT_OK`,
:data:`EXIT_FAILED`, :data:`EXIT_ERROR`): 0 when every run was compared and passed its criteria
(or there are none), 1 when a run failed its criteria or could not be compared (``report``
without ``--allow-fail``), 2 for bad input: every :class:`ValidateError` becomes one line on
stderr (``--debug`` shows the traceback); other failures are bugs and keep their traceback.
``validate demo`` exits 0 whenever the demo ran, whatever the example's verdicts.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import gc
import json
import math
import os
import shlex
import shutil
import sys
import warnings
from collections.abc import Generator, Sequence
from pathlib import Path
from typing import Any, NoReturn, TextIO

from validate._version import __version__
from validate.errors import ValidateError

__all__ = ["main"]

EXIT_OK = 0
"""Every run compared and passed (or no criteria)."""
EXIT_FAILED = 1
"""A run failed its acceptance criteria, lies outside the model's validity domain or could not
be compared."""
EXIT_ERROR = 2
"""Bad input: nothing was stored or changed."""
EXIT_PIPE = 141
"""The reader of standard output went away (``validate inspect FILE | head``), as 128 + SIGPIPE."""
REPORT_FILES = ("index.html", "results.csv", "results.json")
"""What ``validate report`` writes into its folder (besides the marker of
:mod:`validate.campaign.outputs`)."""


def _positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        msg = f"expected a whole number >= 1, found {text!r}"
        raise argparse.ArgumentTypeError(msg) from None
    if value < 1:
        msg = f"expected a whole number >= 1, found {value}"
        raise argparse.ArgumentTypeError(msg)
    return value


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, inf) replaced by None, recursively, so
    that ``--json`` output is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return _finite(value.tolist())
    return value


def _print_json(doc: Any) -> None:
    print(json.dumps(_finite(doc), indent=2, allow_nan=False, default=str))


def _progress_bar(total: int, *, quiet: bool, desc: str) -> Any:
    """A tqdm bar on a terminal; None (no output at all) with --quiet or when not a TTY."""
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="run", file=sys.stderr, leave=False)


def _table(rows: list[list[str]], header: list[str], out: TextIO) -> None:
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=True)]
    for row in (header, *rows):
        out.write("  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
        out.write("\n")


def _fmt(value: Any, spec: str = "") -> str:
    if value is None:
        return "-"
    return format(value, spec) if spec else str(value)


def _cmd_ingest(args: argparse.Namespace) -> int:
    from validate.campaign import ingest, load_manifest

    manifest = load_manifest(args.campaign)
    bar = _progress_bar(len(manifest.runs), quiet=args.quiet, desc="ingest")
    try:
        result = ingest(
            args.campaign,
            progress=(lambda _run: bar.update(1)) if bar else None,
            command=shlex.join(["validate", *args.argv]),
        )
    finally:
        if bar is not None:
            bar.close()
    for run in result.repaired:
        print(
            f"{run.run_id}: version {run.version} re-created from the raw file (its stored "
            "signal was missing or altered)"
        )
    if not result.added and not result.repaired:
        print(
            f"{manifest.name}: nothing to ingest; all {len(result.unchanged)} runs are "
            "up to date (nothing written)"
        )
        return EXIT_OK
    for run in result.added:
        print(
            f"{run.run_id}: version {run.version}, {run.format}, channel {run.channel!r}, "
            f"{run.npts} points at {run.fs:g} Hz, sha256 {run.sha256[:12]}"
        )
    print(
        f"{manifest.name}: ingested {len(result.added)} run version(s), "
        f"{len(result.repaired)} repaired, {len(result.unchanged)} unchanged"
    )
    return EXIT_OK


def _cmd_status(args: argparse.Namespace) -> int:
    from validate.campaign import campaign_status

    runs = campaign_status(args.campaign)
    if args.json:
        _print_json([r.to_dict() for r in runs])
        return EXIT_OK
    rows = [
        [
            r.id,
            r.state,
            _fmt(r.sha256 and r.sha256[:12]),
            _fmt(r.format),
            _fmt(r.channel),
            _fmt(r.fs, "g"),
            _fmt(r.npts),
            _fmt(r.duration, ".3f"),
            _fmt(r.unit),
            str(r.versions),
        ]
        for r in runs
    ]
    _table(
        rows,
        [
            "run",
            "state",
            "sha256",
            "format",
            "channel",
            "fs [Hz]",
            "points",
            "duration [s]",
            "unit",
            "versions",
        ],
        sys.stdout,
    )
    return EXIT_OK


def _reader_keys(args: argparse.Namespace) -> Any:
    """The reader-key flags of ``inspect`` and ``events`` as a ReaderKeys (checked there; a
    refusal names the file and the flags as typed)."""
    from validate.campaign.run_keys import as_flags, keys_from_flags
    from validate.errors import FormatError

    try:
        return keys_from_flags(
            unit=args.unit,
            units=args.units,
            time_column=args.time_column,
            time_format=args.time_format,
            axes=args.axes,
            resample=args.resample,
            max_gap=args.max_gap,
            start=args.start,
            end=args.end,
            speed_channel=args.speed_channel,
            speed_unit=args.speed_unit,
            input_range=args.input_range,
        )
    except FormatError as exc:
        raise FormatError(f"{args.file}: {as_flags(str(exc))}") from None


def _read_with_keys(args: argparse.Namespace) -> Any:
    from validate.campaign.recording import read_recording

    return read_recording(args.file, _reader_keys(args), format=args.format)


def _speed_line(recording: Any) -> str | None:
    track = recording.speed
    if track is None:
        return None
    valid = track.samples - track.invalid
    mean = track.mean(float("-inf"), float("inf"))
    shown = "-" if mean is None else f"{3.6 * mean:.1f} km/h"
    return (
        f"speed channel {track.name!r} ({track.original_unit}): {valid} valid of "
        f"{track.samples} values, mean {shown}"
    )


def _cmd_inspect(args: argparse.Namespace) -> int:
    recording = _read_with_keys(args)
    signals = recording.signals
    fmt = recording.format
    if args.json:
        doc = {
            "file": str(args.file),
            "format": fmt,
            "channels": [
                {
                    "name": s.name,
                    "fs": s.fs,
                    "t0": s.t0,
                    "npts": s.npts,
                    "duration": s.duration,
                    "unit": s.unit,
                    "quantity": s.quantity,
                    "meta": {k: v for k, v in s.meta.items() if k != "speed_channel"},
                    "history": [step.to_dict() for step in s.history],
                    "min": float(s.data.min()),
                    "max": float(s.data.max()),
                }
                for s in signals
            ],
            "speed_channel": None if recording.speed is None else recording.speed.to_dict(),
        }
        _print_json(doc)
        return EXIT_OK
    print(f"{args.file}: {fmt}, {len(signals)} channel(s)")
    rows = [
        [
            s.name,
            f"{s.fs:g}",
            str(s.npts),
            f"{s.duration:.3f}",
            s.unit,
            _fmt(s.meta.get("original_unit")),
            s.quantity,
            f"{s.data.min():.4g}",
            f"{s.data.max():.4g}",
            _fmt(s.meta.get("clipped_samples")),
            _fmt(s.meta.get("saturation", {}).get("samples")),
        ]
        for s in signals
    ]
    _table(
        rows,
        [
            "channel",
            "fs [Hz]",
            "points",
            "duration [s]",
            "unit",
            "file unit",
            "quantity",
            "min",
            "max",
            "clipped",
            "flat top",
        ],
        sys.stdout,
    )
    line = _speed_line(recording)
    if line:
        print(line)
    shown: dict[str, list[str]] = {}  # a step, and the channels it applies to
    for s in signals:
        for step in s.history:
            params = ", ".join(f"{k}={v}" for k, v in step.params.items())
            shown.setdefault(f"{step.name}: {params}", []).append(s.name)
    for text, names in shown.items():  # a step of every channel (resampling, a window) once
        who = "every channel" if len(names) == len(signals) > 1 else ", ".join(names)
        print(f"{who}: {text}")
    header = signals[0].meta.get("header") if signals else None
    if header:
        print("header:")
        for key, value in header.items():
            print(f"  {key} = {value}")
    return EXIT_OK


def _cmd_events(args: argparse.Namespace) -> int:
    from validate.campaign.drive import drive_events

    recording = _read_with_keys(args)
    found = drive_events(recording, args.channel)
    unit = recording.signal(found.channel).unit or "-"  # the channel's (was: m/s^2 always)
    if args.json:
        _print_json({"file": str(args.file), "format": recording.format, **found.to_dict()})
        return EXIT_OK
    print(
        f"{args.file}: channel {found.channel!r}, {found.fs:g} Hz, {found.duration:.1f} s: "
        f"{len(found.events)} event(s) above {found.threshold:.3g} {unit} (noise floor "
        f"{found.noise_floor:.3g}); times in s from the first sample, as [[runs]] start/end"
    )
    rows = [
        [
            str(e.number),
            f"{e.onset:.2f}",
            f"{e.end:.2f}",
            f"{e.peak_time:.2f}",
            f"{e.peak:.3g}",
            f"{e.dominant_frequency:.2f}",
            _fmt(e.speed_kmh, ".1f"),
        ]
        for e in found.events
    ]
    _table(
        rows,
        ["event", "onset", "end", "peak at", f"peak [{unit}]", "dominant [Hz]", "speed [km/h]"],
        sys.stdout,
    )
    return EXIT_OK


def _cmd_simulate(args: argparse.Namespace) -> int:
    import pandas as pd

    from validate.errors import CampaignError
    from validate.model import (
        FullCarParams,
        HalfSineBump,
        QuarterCarParams,
        peak_table,
        simulate,
    )

    sensor, track = None, "both"
    params: QuarterCarParams | FullCarParams
    if args.model not in ("quarter", "full"):
        return _simulate_graph(args)
    manifest = _simulate_manifest(args)
    target = _simulate_target(args, manifest, (".csv", ".parquet"))
    if manifest is not None:
        road = manifest.road_model
        if args.model == "full":
            if manifest.full_car is None:
                msg = f"{manifest.path}: --model full needs a [full_car] section"
                raise CampaignError(msg)
            params = manifest.full_car.params
            sensor, track = manifest.full_car.sensor, manifest.full_car.bump_track
        else:
            from validate.campaign.compared_model import quarter_car

            params = quarter_car(manifest)
        print(f"parameters from {manifest.path}")
        if manifest.tire != "linear":
            print(
                f"note: [model] tire = {manifest.tire!r} is not used here: `validate simulate` "
                "gives the linear model (the lift-off column says where its tire would leave "
                "the road); `validate report` simulates the chosen tire"
            )
    else:
        road = HalfSineBump(height=0.05, length=0.4)
        params = (
            FullCarParams.xuv500() if args.model == "full" else (QuarterCarParams.seed_table_5_1())
        )
        print(
            "no --params given: using the seed thesis' Table 5.1 values "
            f"({'full car' if args.model == 'full' else 'quarter car, m_s = 1513/4 kg'}) "
            "and its 50 mm x 0.4 m half-sine bump"
        )
    options = {"fs": args.fs, "duration": args.duration, "sensor": sensor, "track": track}
    table = peak_table(params, road, args.speed, model=args.model, **options)
    rows = [
        [
            f"{r['speed_kmh']:g}",
            f"{r['peak_sprung_acceleration']:.4f}",
            f"{r['time_of_peak']:.4f}",
            f"{1000 * r['peak_suspension_travel']:.1f}",
            "yes" if r["lift_off"] else "no",
        ]
        for r in table.to_dict(orient="records")
    ]
    _table(
        rows,
        ["speed [km/h]", "peak |a| [m/s^2]", "t_peak [s]", "travel [mm]", "tire lift-off"],
        sys.stdout,
    )
    if table["lift_off"].any():
        print(
            "warning: the tire would leave the road (dynamic tire force > static load): the "
            "linear model is outside its assumptions at the speeds marked 'yes'"
        )
    if target is not None:
        import io

        from validate.campaign.outputs import write_file

        suffix = target.suffix.lower()
        frames = []
        for speed in args.speed:
            frame = simulate(params, road, speed, **options)
            frames.append(frame.reset_index().assign(speed_kmh=speed))
        history = pd.concat(frames, ignore_index=True)
        history = history[["speed_kmh", *[c for c in history.columns if c != "speed_kmh"]]]
        if suffix == ".csv":
            payload = history.to_csv(index=False).encode("utf-8")
        else:
            buffer = io.BytesIO()
            history.to_parquet(buffer, index=False)
            payload = buffer.getvalue()
        write_file(target, payload)
        print(f"time histories of {len(args.speed)} speed(s) written to {args.out}")
    return EXIT_OK


def _load_graph(source: str) -> Any:
    """A bond graph from a file or ``builtin:NAME`` (ModelError naming the file otherwise)."""
    from validate.bondgraph import BUILTIN_PREFIX, load_bond_graph

    return load_bond_graph(source if source.startswith(BUILTIN_PREFIX) else Path(source))


def _same_graph(given: str, source: str, root: Path) -> bool:
    """Whether ``--model given`` is the campaign's ``bond_graph = source`` (in ``root``)."""
    from validate.bondgraph import BUILTIN_PREFIX

    if given.startswith(BUILTIN_PREFIX) or source.startswith(BUILTIN_PREFIX):
        return given == source
    return Path(given).resolve() == (root / source).resolve()


def _simulate_manifest(args: argparse.Namespace) -> Any:
    """The manifest of ``simulate --params`` (None without it)."""
    if not args.params:
        return None
    from validate.campaign import load_manifest

    return load_manifest(args.params)


def _simulate_target(
    args: argparse.Namespace, manifest: Any, suffixes: tuple[str, ...], model: str = ""
) -> Path | None:
    """``simulate --out``, checked before anything is simulated or printed (was: after the
    whole simulation and its table): its suffix, and the file as an output (not in the
    ``--params`` campaign's raw/ or store, nor another file of the user's); None without
    --out."""
    if not args.out:
        return None
    from validate.campaign.outputs import check_output_file, simulated_histories
    from validate.errors import CampaignError

    if args.out.suffix.lower() not in suffixes:
        msg = f"{args.out}: --out must end in {' or '.join(suffixes)}{model}"
        raise CampaignError(msg)
    campaigns = [manifest.root] if manifest is not None else []
    return check_output_file(args.out, campaigns=campaigns, own=simulated_histories)


def _simulate_graph(args: argparse.Namespace) -> int:
    """``validate simulate --model FILE.toml``: the graph's declared outputs at each speed."""
    import numpy as np
    import pandas as pd

    from validate.model import HalfSineBump, simulate

    manifest = _simulate_manifest(args)
    target = _simulate_target(args, manifest, (".csv",), " for a bond graph")
    graph = _load_graph(args.model)
    if manifest is not None:
        road = manifest.road_model
        own = manifest.model.graph
        if own is not None and _same_graph(args.model, manifest.model.bond_graph, manifest.root):
            graph = own  # with its [model.parameters] (was: the file's values, silently)
            print(f"the model of {manifest.path} with its [model.parameters], and its road")
        elif own is not None:
            print(
                f"note: the model of {manifest.path} is {manifest.model.bond_graph!r}, not "
                f"{args.model}: its [model.parameters] are not applied; its road is"
            )
    else:
        road = HalfSineBump(height=0.05, length=0.4)
        print("no --params given: the seed thesis' 50 mm x 0.4 m half-sine bump")
    frames = {
        speed: simulate(graph, road, speed, fs=args.fs, duration=args.duration)
        for speed in args.speed
    }
    rows = []
    for speed, frame in frames.items():
        cells = [f"{speed:g}"]
        for name in graph.outputs:
            values = frame[name].to_numpy()
            cells.append(f"{float(np.max(np.abs(values))):.5g}")
        rows.append(cells)
    print(
        f"bond graph {graph.name!r}, {frames[args.speed[0]].attrs.get('solver', '')}: peak |output|"
    )
    _table(rows, ["speed [km/h]", *graph.outputs], sys.stdout)
    if target is not None:
        from validate.campaign.outputs import write_file

        history = pd.concat(
            [f.reset_index().assign(speed_kmh=v) for v, f in frames.items()], ignore_index=True
        )
        history = history[["speed_kmh", "time", *graph.outputs]]
        write_file(target, history.to_csv(index=False).encode("utf-8"))
        print(f"time histories of {len(frames)} speed(s) written to {args.out}")
    return EXIT_OK


def _cmd_model_check(args: argparse.Namespace) -> int:
    from validate.bondgraph.summary import summary_lines

    for line in summary_lines(_load_graph(args.file)):
        print(line)
    return EXIT_OK


def _cmd_model_draw(args: argparse.Namespace) -> int:
    from validate.campaign.outputs import check_output_file, drawn_figure, write_file
    from validate.errors import CampaignError
    from validate.report.bondgraph_figure import bond_graph_figure

    if args.out.suffix.lower() != ".svg":
        msg = f"{args.out}: --out must end in .svg"
        raise CampaignError(msg)
    graph = _load_graph(args.file)
    svg = str(bond_graph_figure(graph, "bond-graph"))
    if "xmlns=" not in svg[:200]:  # inline SVG in the report; a file needs the namespace
        svg = svg.replace("<svg ", '<svg xmlns="http://www.w3.org/2000/svg" ', 1)
    target = check_output_file(args.out, own=drawn_figure)
    write_file(target, svg.encode("utf-8"))
    print(f"bond graph {graph.name!r} drawn to {args.out}")
    return EXIT_OK


def _compare_campaigns(
    campaigns: Sequence[Path],
    *,
    quiet: bool,
    argv: list[str],
    jobs: int,
    scheduler: str | None = None,
    rendered: bool = False,
) -> Generator[tuple[int, Any, tuple[str | None, ...]], None, None]:
    """Ingest the campaigns, then compare the runs of all of them at once, in this process,
    ``jobs`` worker processes or on the Dask cluster at ``scheduler``; yield ``(index,
    comparison, sections)`` as each campaign completes. The progress bar counts the run
    comparisons of every campaign as they complete. ``rendered``: the caller renders the
    reports next, so the report package is imported while the workers compare, and the report
    section of each run is drawn as its comparison completes (``sections``, for
    :func:`validate.report.render`; None for each that ``render`` draws: with ``jobs=1``, a
    calibrated batch): by this process, or with two workers or more by the process that
    compared the run (:func:`validate.workers.workers_draw`)."""
    from validate.campaign import ingest
    from validate.campaign.compare import prepare
    from validate.campaign.fleet import compare_fleet
    from validate.workers import freeze_imported

    if rendered and scheduler is None:  # drawn here too: imported before the freeze
        import validate.report.render  # noqa: F401
    freeze_imported()
    command = shlex.join(["validate", *argv])
    with contextlib.ExitStack() as stack:
        client = None
        if scheduler is not None:  # before ingest: an unreachable scheduler changes nothing
            from validate.campaign.executors import connect

            client = stack.enter_context(connect(scheduler))
        for campaign in campaigns:
            ingest(campaign, command=command)  # writes nothing when every run is up to date
        works = [prepare(campaign) for campaign in campaigns]
        total = sum(work.comparisons for work in works)
        bar = _progress_bar(total, quiet=quiet, desc="compare")
        if bar is not None:
            stack.callback(bar.close)
        then: list[Any] | None = None
        if rendered and client is not None:
            _import_meanwhile("validate.report")  # while this process waits for the cluster
        if rendered and (jobs > 1 or client is not None):
            from validate.workers import ByName

            then = []
            for work in works:  # a section per run of each nominal comparison (first batch)
                ids = tuple(task[0] for task in work.tasks)
                then += [ByName("validate.report.render", "run_section", (ids,))]
                then += [None] * (work.calibrated is not None)  # its calibrated batch
        yield from compare_fleet(
            works,
            jobs=jobs,
            client=client,
            progress=(lambda _run: bar.update(1)) if bar else None,
            command=command,
            then=then,
        )


def _import_meanwhile(module: str) -> None:
    """Import ``module`` in a background thread: it runs while this process waits for its
    workers, and the later import finds it done (an error there is raised again by the later
    import, in the main thread)."""
    import importlib
    import threading

    def load() -> None:
        with contextlib.suppress(Exception):
            importlib.import_module(module)

    threading.Thread(target=load, name=f"import {module}", daemon=True).start()


def _compare_with_progress(
    campaign: Path,
    *,
    quiet: bool,
    argv: list[str],
    jobs: int,
    scheduler: str | None = None,
    rendered: bool = False,
) -> tuple[Any, tuple[str | None, ...]]:
    """Ingest and compare one campaign (:func:`_compare_campaigns`): its comparison and the
    runs' report sections drawn by the workers."""
    campaigns = _compare_campaigns(
        [campaign], quiet=quiet, argv=argv, jobs=jobs, scheduler=scheduler, rendered=rendered
    )
    with contextlib.closing(campaigns) as results:
        ((_, comparison, sections),) = results
    return comparison, sections


def _manifest_file(campaign: Path) -> Path:
    """The manifest of ``campaign`` (its folder, or the manifest itself)."""
    return campaign if campaign.is_file() else campaign / "campaign.toml"


def _check_report_dir(out: Path, campaign: Path) -> None:
    """Refuse a report folder before anything is ingested or computed."""
    from validate.campaign.outputs import check_report_dir

    check_report_dir(out, campaigns=[campaign], names=REPORT_FILES, owner=_manifest_file(campaign))


def _check_fleet_dirs(out: Path, manifests: Sequence[Any]) -> list[Path]:
    """Refuse the overview folder ``out`` or a campaign's report folder ``out/NAME`` before
    anything is ingested or computed; return the report folders, one per campaign."""
    from validate.campaign.outputs import check_report_dir
    from validate.report.overview import OVERVIEW_FILES

    roots = [m.root for m in manifests]
    check_report_dir(
        out, campaigns=roots, names=OVERVIEW_FILES, overview_of=[m.path for m in manifests]
    )
    folders = []
    for manifest in manifests:  # a name ([a-z0-9_-]+) never is one of the overview's files
        folder = out / manifest.name
        check_report_dir(folder, campaigns=roots, names=REPORT_FILES, owner=manifest.path)
        folders.append(folder)
    return folders


def _write_report(
    comparison: Any, out: Path, campaign: Path, sections: tuple[str | None, ...] = ()
) -> Path:
    from validate.campaign.outputs import prepare_report_dir, write_files
    from validate.campaign.results import results_files
    from validate.report import render

    page = render(comparison, sections=sections or None)
    files = {"index.html": page.encode("utf-8"), **results_files(comparison)}
    fresh = not out.exists()
    folder = prepare_report_dir(
        out, campaigns=[campaign], names=files, owner=_manifest_file(campaign)
    )
    try:
        write_files(folder, files)  # all or none (was: one after another)
    except BaseException:
        if fresh:  # made for this report: not left holding its marker alone
            shutil.rmtree(folder, ignore_errors=True)
        raise
    return out / "index.html"


def _summary(comparison: Any) -> None:
    from validate.report.format import format_beside

    limit = comparison.acceptance.get("peak_error_max")
    rows = []
    for row in comparison.table.itertuples():

        def num(value: Any, spec: str) -> str:
            return "-" if value is None or value != value else format(value, spec)

        verdict = "FAIL" if row.verdict == "fail" else str(row.verdict)
        rows.append(
            [
                row.run_id,
                f"{row.speed_kmh:g}",
                num(row.speed_measured_kmh, ".1f"),
                num(row.measured_peak, ".3f"),
                num(row.simulated_peak, ".3f"),
                # one decimal, or as many as tell it from the limit (was: +5.0 FAIL at 5 %)
                "-"
                if row.peak_error_rel is None or row.peak_error_rel != row.peak_error_rel
                else format_beside(
                    row.peak_error_rel, limit, percent=True, signed=True, absolute=True, decimals=1
                ),
                num(row.iso18571, ".3f"),
                grade if isinstance(grade := row.iso18571_grade, str) and grade else "-",
                verdict,
            ]
        )
    _table(
        rows,
        [
            "run",
            "km/h",
            "measured km/h",
            "peak meas.",
            "peak sim.",
            "error %",
            "ISO 18571",
            "grade",
            "verdict",
        ],
        sys.stdout,
    )


def _verdict_counts(comparison: Any) -> dict[str, int]:
    from validate.campaign.results import VERDICTS

    counts = dict.fromkeys(VERDICTS, 0)
    for run in comparison.runs:
        counts[run.verdict] += 1
    return counts


def _exit_code(comparison: Any) -> int:
    """:data:`EXIT_OK` when every run's verdict is in ``EXIT_VERDICTS_OK``, else
    :data:`EXIT_FAILED`."""
    from validate.campaign.results import EXIT_VERDICTS_OK

    ok = all(run.verdict in EXIT_VERDICTS_OK for run in comparison.runs)
    return EXIT_OK if ok else EXIT_FAILED


def _verdict_line(comparison: Any) -> str:
    counts = _verdict_counts(comparison)
    return (
        ", ".join(f"{n} {name}" for name, n in counts.items() if n)
        + f" of {len(comparison.runs)} runs"
    )


def _cmd_report(args: argparse.Namespace) -> int:
    if args.scheduler is not None and args.jobs_given:  # even 1 (was: taken as not given)
        from validate.errors import ClusterError

        msg = (
            f"--jobs {args.jobs} and --scheduler {args.scheduler}: give one of the two (with a "
            "scheduler, the cluster's workers compare the runs)"
        )
        raise ClusterError(msg)
    if len(args.campaign) > 1:
        return _report_fleet(args)
    (campaign,) = args.campaign
    out = args.out or Path("reports") / _campaign_name(campaign)
    _check_report_dir(out, campaign)
    comparison, sections = _compare_with_progress(
        campaign,
        quiet=args.quiet,
        argv=args.argv,
        jobs=args.jobs,
        scheduler=args.scheduler,
        rendered=True,
    )
    index = _write_report(comparison, out, campaign, sections)
    _summary(comparison)
    print(f"report: {index}")
    code = _exit_code(comparison)
    line = f"verdicts: {_verdict_line(comparison)}"
    return _report_exit(code, line, allow_fail=args.allow_fail)


def _report_exit(code: int, line: str, *, allow_fail: bool) -> int:
    """Print the verdict line and return the exit code of ``validate report``."""
    if code != EXIT_OK and allow_fail:
        print(f"{line} (exit 0: --allow-fail)")
        return EXIT_OK
    print(f"{line}{' (exit 1)' if code != EXIT_OK else ''}")
    return code


def _report_fleet(args: argparse.Namespace) -> int:
    """``validate report A B ...``: each campaign's report in ``OUT/NAME/``, the overview in
    ``OUT/`` (default ``reports/``); every campaign is checked before anything is computed."""
    from validate.campaign.fleet import load_fleet
    from validate.campaign.outputs import prepare_report_dir, write_files
    from validate.report.overview import OVERVIEW_FILES, campaign_row, overview_files

    manifests = load_fleet(args.campaign)
    out = args.out or Path("reports")
    folders = _check_fleet_dirs(out, manifests)
    roots = [m.root for m in manifests]
    rows: list[Any] = [None] * len(manifests)
    codes = [EXIT_OK] * len(manifests)
    lines = [""] * len(manifests)
    results = _compare_campaigns(
        roots,
        quiet=args.quiet,
        argv=args.argv,
        jobs=args.jobs,
        scheduler=args.scheduler,
        rendered=True,
    )
    folder: Path | None = None
    with contextlib.closing(results):
        for k, comparison, sections in results:
            if folder is None:  # marked before the first campaign's report goes into it
                folder = prepare_report_dir(
                    out,
                    campaigns=roots,
                    names=OVERVIEW_FILES,
                    overview_of=[m.path for m in manifests],
                )
            index = _write_report(comparison, folders[k], manifests[k].path, sections)
            link = f"{manifests[k].name}/{REPORT_FILES[0]}"  # a name is [a-z0-9_-]+
            rows[k] = campaign_row(comparison, link=link)
            codes[k] = _exit_code(comparison)
            lines[k] = f"{manifests[k].name}: {_verdict_line(comparison)}: {index}"
    assert folder is not None  # a fleet has campaigns, and each yields once
    files = overview_files(rows, command=shlex.join(["validate", *args.argv]))
    write_files(folder, files)
    for line in lines:
        print(line)
    print(f"overview: {out / REPORT_FILES[0]}")
    counts = [(v, sum(dict(row.verdicts)[v] for row in rows)) for v, _ in rows[0].verdicts]
    tally = ", ".join(f"{n} {v}" for v, n in counts if n)
    runs = sum(row.runs for row in rows)
    summary = f"verdicts: {tally} of {runs} runs in {len(rows)} campaigns"
    return _report_exit(max(codes), summary, allow_fail=args.allow_fail)


def _campaign_name(campaign: Path) -> str:
    from validate.campaign import load_manifest

    return load_manifest(campaign).name


def _demo_dir() -> Path:
    base = Path.cwd() / "validate-demo"
    candidate, k = base, 1
    while candidate.exists():
        k += 1
        candidate = base.with_name(f"validate-demo-{k}")
    return candidate


def _cmd_demo(args: argparse.Namespace) -> int:
    from validate.campaign.outputs import check_output_folder
    from validate.errors import CampaignError

    out = args.out or _demo_dir()
    if out.is_symlink() or (out.exists() and (not out.is_dir() or any(out.iterdir()))):
        msg = f"{out}: exists and is not empty (or not a folder); give --out a new or empty folder"
        raise CampaignError(msg)
    campaign = out / "campaign"
    check_output_folder(out)  # not inside another campaign's raw/ or store: before the copy
    _check_report_dir(out / "report", campaign)
    _copy_example(campaign)
    print(f"example campaign (SYNTHETIC data) copied to {campaign}")
    comparison, sections = _compare_with_progress(
        campaign, quiet=args.quiet, argv=args.argv, jobs=args.jobs, rendered=True
    )
    index = _write_report(comparison, out / "report", campaign, sections)
    _summary(comparison)
    print(f"report: {index}")
    print(
        f"verdicts: {_verdict_line(comparison)} (the demo exits 0 whatever the example's "
        "verdicts; `validate report` exits 1 when a run fails, is outside_validity or "
        "is not compared)"
    )
    return EXIT_OK


def _copy_example(campaign: Path) -> None:
    """Copy the bundled example campaign to ``campaign`` whole, or leave nothing: it is
    copied beside its place and renamed there (was: a full disk left a campaign whose raw
    files were cut short, which `validate status` took for one never ingested, and a
    traceback).

    Raises
    ------
    OutputError
        When it cannot be copied (nothing it made is left).
    """
    from importlib.resources import as_file, files

    from validate.errors import OutputError

    made = [p for p in (campaign.parent,) if not p.exists()]
    staging = campaign.with_name(f".{campaign.name}.tmp-{os.getpid()}")
    try:
        with as_file(files("validate") / "examples" / "xuv500") as source:
            shutil.copytree(source, staging, ignore=shutil.ignore_patterns(".validate"))
        staging.rename(campaign)
    except BaseException as exc:  # an interrupt too: nothing half-copied is left
        shutil.rmtree(staging, ignore_errors=True)
        for folder in made:
            shutil.rmtree(folder, ignore_errors=True)
        if not isinstance(exc, OSError):  # shutil.Error is one
            raise
        reason = exc.args[0][0][2] if isinstance(exc, shutil.Error) else exc.strerror or exc
        msg = f"{campaign}: cannot copy the example campaign ({reason}); nothing was left"
        raise OutputError(msg) from None


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from validate.campaign.calibrate import (
        DEFAULT_PARAMS,
        calibrate,
        summary_lines,
        write_calibrated_toml,
    )
    from validate.campaign.calibrate_result import check_calibrated_writable

    if args.params is None:
        names = DEFAULT_PARAMS
    else:
        names = tuple(n.strip() for n in args.params.split(",") if n.strip())
    show = not args.quiet and sys.stderr.isatty()
    if args.write:  # before the fit, not after it
        check_calibrated_writable(args.campaign)

    def progress(iteration: int, cost: float) -> None:
        if show:
            print(f"calibrate: iteration {iteration}, cost {cost:.6g}", file=sys.stderr)

    result = calibrate(
        args.campaign, params=names, progress=progress, max_nfev=args.max_nfev, jobs=args.jobs
    )
    written = write_calibrated_toml(result, args.campaign) if args.write else None
    if args.json:
        doc = result.to_json_dict()
        doc["written"] = None if written is None else str(written)
        _print_json(doc)
    else:
        for line in summary_lines(result):
            print(line)
        if written is not None:
            print(f"wrote {written}")
    return EXIT_OK  # a fit that did not converge says so (a line; JSON "converged": false)


def _cmd_uncertainty(args: argparse.Namespace) -> int:
    from validate.campaign import load_manifest
    from validate.campaign.input_uncertainty import declares_uncertainty
    from validate.campaign.uncertainty_summary import (
        NOTHING_DECLARED,
        uncertainty_document,
        uncertainty_lines,
    )
    from validate.errors import CampaignError

    manifest = load_manifest(args.campaign)
    if not declares_uncertainty(manifest):  # say so before comparing anything
        raise CampaignError(f"{manifest.path}: {NOTHING_DECLARED}")
    comparison, _ = _compare_with_progress(
        args.campaign, quiet=args.quiet, argv=args.argv, jobs=args.jobs
    )
    if args.json:
        _print_json(uncertainty_document(comparison))
    else:
        for line in uncertainty_lines(comparison):
            print(line)
    return EXIT_OK


def _jobs_argument(p: argparse.ArgumentParser, *, help: str, default: int = 1) -> None:
    """``--jobs/-j N``: how many runs are compared at once (this process and N - 1 workers).
    Parsed as None when not given (:func:`_given_jobs` sets the default and ``jobs_given``:
    an explicit ``--jobs 1`` beside ``--scheduler`` is refused as any other)."""
    p.add_argument("--jobs", "-j", type=_positive_int, default=None, metavar="N", help=help)
    p.set_defaults(jobs_default=default)


def _given_jobs(args: argparse.Namespace) -> None:
    """``args.jobs`` its default where not given, and ``args.jobs_given``."""
    if hasattr(args, "jobs_default"):
        args.jobs_given = args.jobs is not None
        if args.jobs is None:
            args.jobs = args.jobs_default


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, ``validate CMD: error: ...``, exit 2
    (was: argparse's usage block first, and an unknown flag of a command blamed on
    ``validate``'s own usage); ``validate CMD --help`` still prints the usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="validate", description="Check a suspension model against road measurements."
    )
    parser.add_argument("--version", action="version", version=f"validate {__version__}")
    # before the command as well as after it (`validate --debug status C`)
    parser.add_argument("--debug", dest="debug_first", action="store_true", help="show tracebacks")
    parser.add_argument("--quiet", "-q", dest="quiet_first", action="store_true", help="quiet")
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    common.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )

    p = sub.add_parser(
        "ingest", parents=[common], help="read a campaign's raw files into its store"
    )
    p.add_argument("campaign", metavar="CAMPAIGN_DIR")
    p.set_defaults(func=_cmd_ingest)

    p = sub.add_parser("status", parents=[common], help="state of every run of a campaign")
    p.add_argument("campaign", metavar="CAMPAIGN_DIR")
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    p.set_defaults(func=_cmd_status)

    reader = _reader_flags()
    p = sub.add_parser("inspect", parents=[common, reader], help="what an exported file holds")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    p.set_defaults(func=_cmd_inspect)

    p = sub.add_parser(
        "events",
        parents=[common, reader],
        help="the events of a recording (a long drive): onset, end, peak, frequency, speed",
    )
    p.add_argument("file", metavar="FILE")
    p.add_argument("--channel", help="the channel (default: vertical with --axes, or the only one)")
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    p.set_defaults(func=_cmd_events)

    p = sub.add_parser(
        "simulate", parents=[common], help="simulate the model over the bump at given speeds"
    )
    p.add_argument(
        "--speed",
        type=float,
        action="append",
        required=True,
        metavar="KMH",
        help="speed in km/h (repeat for several)",
    )
    p.add_argument(
        "--model",
        default="quarter",
        metavar="MODEL",
        help="quarter (default), full, or a bond-graph file (FILE.toml or builtin:NAME)",
    )
    p.add_argument(
        "--params",
        type=Path,
        metavar="CAMPAIGN",
        help="campaign folder or campaign.toml with [vehicle], [road], [full_car]",
    )
    p.add_argument("--fs", type=float, default=1000.0, help="output sample rate, Hz")
    p.add_argument("--duration", type=float, default=3.0, help="seconds from the bump")
    p.add_argument("--out", type=Path, help="time histories to .csv or .parquet")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("model", parents=[common], help="check or draw a bond-graph model file")
    model_sub = p.add_subparsers(
        dest="model_command", required=True, metavar="ACTION", parser_class=_Parser
    )
    q = model_sub.add_parser(
        "check",
        parents=[common],
        help="states, inputs, outputs, causality and equations of a bond graph (exit 2 if refused)",
    )
    q.add_argument("file", metavar="FILE", help="a bond-graph .toml file, or builtin:NAME")
    q.set_defaults(func=_cmd_model_check)
    q = model_sub.add_parser("draw", parents=[common], help="draw a bond graph as SVG")
    q.add_argument("file", metavar="FILE", help="a bond-graph .toml file, or builtin:NAME")
    q.add_argument("--out", type=Path, required=True, metavar="X.svg", help="the SVG to write")
    q.set_defaults(func=_cmd_model_draw)

    p = sub.add_parser(
        "report",
        parents=[common],
        help="ingest, compare every run with the model, write the HTML report",
    )
    p.add_argument(
        "campaign",
        metavar="CAMPAIGN_DIR",
        type=Path,
        nargs="+",
        help="a campaign folder; with several, an overview of their reports as well",
    )
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="report folder (default reports/<campaign name>/); with several campaigns the "
        "overview folder (default reports/): DIR/index.html and DIR/<campaign name>/",
    )
    _jobs_argument(p, help="compare N runs at once: this process and N-1 workers (same results)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="compare the runs on a Dask cluster, the address of its scheduler "
        "(tcp://host:8786; needs validate[dask]; not with --jobs; same results)",
    )
    p.add_argument(
        "--allow-fail",
        action="store_true",
        help="exit 0 even when a run fails its criteria, is outside the model's validity "
        "domain or is not compared (default: exit 1)",
    )
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser(
        "demo",
        parents=[common],
        help="the whole pipeline on the bundled (synthetic) example campaign",
    )
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="new folder for the campaign copy and its report (default ./validate-demo, -2, ...)",
    )
    _jobs_argument(p, default=2, help="compare N runs at once (default 2)")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser(
        "calibrate", parents=[common], help="fit quarter-car parameters to all runs of a campaign"
    )
    p.add_argument("campaign", metavar="CAMPAIGN_DIR", type=Path)
    p.add_argument(
        "--params",
        metavar="NAME,NAME,...",
        help="parameters to fit, any of sprung_mass, unsprung_mass, "
        "suspension_stiffness, suspension_damping, tire_stiffness "
        "(default suspension_stiffness,suspension_damping); with [model] bond_graph, the "
        "graph's parameter names (required)",
    )
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    p.add_argument(
        "--write",
        action="store_true",
        help="write calibrated.toml beside campaign.toml (never edited)",
    )
    p.add_argument(
        "--max-nfev",
        type=_positive_int,
        default=100,
        metavar="N",
        help="most residual evaluations of the solver (default 100)",
    )
    _jobs_argument(p, help="compare runs before/after the fit N at a time (same results)")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser(
        "uncertainty",
        parents=[common],
        help="the input-uncertainty budget of a campaign's V&V 20 check, without a report",
    )
    p.add_argument("campaign", metavar="CAMPAIGN_DIR", type=Path)
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    _jobs_argument(p, help="compare N runs at once: this process and N-1 workers (same results)")
    p.set_defaults(func=_cmd_uncertainty)
    return parser


def _reader_flags() -> _Parser:
    """The reader keys of ``[[runs]]`` as flags (``inspect``, ``events``)."""
    parser = _Parser(add_help=False)
    g = parser.add_argument_group("reader keys (as in [[runs]])")
    g.add_argument("--format", choices=sorted(_formats()), help="skip format sniffing")
    g.add_argument("--unit", help="unit of CSV channels whose header gives none")
    g.add_argument("--units", metavar="NAME=UNIT,...", help="unit per CSV column")
    g.add_argument("--time-column", metavar="NAME", help="the CSV time column (default: first)")
    g.add_argument(
        "--time-format",
        metavar="FORMAT",
        help="s, ms, unix (seconds since 1970) or a strptime pattern such as %%H:%%M:%%S:%%f",
    )
    g.add_argument("--axes", metavar="X,Y,Z", help="build the channel 'vertical' from three axes")
    g.add_argument("--resample", type=float, metavar="FS", help="irregular stamps onto FS Hz")
    g.add_argument("--max-gap", type=float, metavar="S", help="longest pause allowed (1 s)")
    g.add_argument("--start", type=float, metavar="S", help="window start, s from the first sample")
    g.add_argument("--end", type=float, metavar="S", help="window end, s from the first sample")
    g.add_argument("--speed-channel", metavar="NAME", help="a speed channel (mean per event)")
    g.add_argument("--speed-unit", metavar="UNIT", help="its unit when the file gives none")
    g.add_argument(
        "--input-range", metavar="RANGE", help="the sensor's full scale, such as '2 g': clipping"
    )
    return parser


def _formats() -> list[str]:
    from validate.io import FORMAT_NAMES  # the names only: the readers stay unimported

    return list(FORMAT_NAMES)


def run() -> NoReturn:
    """The ``validate`` console script and ``python -m validate``: :func:`main`, then the exit
    without the interpreter's teardown.

    A command's work is done when :func:`main` returns: its files are written and closed,
    its worker pools shut down. What is left is the ``atexit`` handlers, which run here, the
    output, which is flushed here, and the interpreter's teardown of every module it
    imported (numpy, scipy, pandas, numba, matplotlib: ~0.35 s of a ``validate report``,
    measured), which frees nothing the operating system does not free anyway and is skipped
    (:func:`os._exit`). The process computes with one BLAS thread, as its workers do
    (:func:`validate.workers.one_blas_thread`)."""
    import multiprocessing

    from validate.workers import interrupted, notice_interrupts, one_blas_thread

    one_blas_thread()
    notice_interrupts()
    try:
        code = main()
    except BaseException:
        # before the command began (its own handler says which), or an interrupt that an
        # import turned into an ImportError ("initialization failed")
        if not interrupted():
            raise
        print("validate: interrupted", file=sys.stderr)
        code = 130
    if interrupted():  # no worker left for the exit handlers to wait for
        for child in multiprocessing.active_children():
            child.kill()
            child.join(timeout=2.0)
    try:
        atexit._run_exitfuncs()  # first: what a handler prints is flushed below
    except KeyboardInterrupt:  # Ctrl-C while the work is ending is an interrupt all the same
        code = 130
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):  # closed, or None
            stream.flush()
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 a run failed or was not compared,
    2 bad input, 130 interrupted, 141 standard output closed early)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # the command's own, not validate's: "validate inspect: error: ..."
        prog = f"validate {args.command}"
        if getattr(args, "model_command", None):
            prog += f" {args.model_command}"
        parser.exit(
            EXIT_ERROR,
            f"{prog}: error: unrecognized arguments: {' '.join(extra)} (see {prog} --help)\n",
        )
    args.argv = argv
    args.debug = args.debug or args.debug_first
    if hasattr(args, "quiet"):
        args.quiet = args.quiet or args.quiet_first
    _given_jobs(args)
    if getattr(args, "jobs", 1) > 1 and getattr(args, "scheduler", None) is None:
        from validate.workers import start_early, workers_draw

        # the workers' imports run beside this process's own (with the report's, for the
        # commands whose workers draw the runs' report sections)
        start_early(render=args.command in ("report", "demo") and workers_draw(args.jobs))
    try:
        return _command(args)
    finally:
        gc.unfreeze()  # what the command froze (freeze_imported): a process running several
        # commands (a notebook, the tests) frees what each left in cycles
        if isinstance(sys.stdout, _WatchedOutput):  # its own stdout back, for the next one
            sys.stdout = sys.stdout.stream


class _WatchedOutput:
    """Standard output that remembers whether a write to it failed (:func:`_command` then
    says so in one line; any other OSError is a defect, shown whole)."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.failed = False

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except OSError:
            self.failed = True
            raise

    def flush(self) -> None:
        try:
            self.stream.flush()
        except OSError:
            self.failed = True
            raise

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def _stdout_fails() -> bool:
    """Whether a write to standard output failed (:class:`_WatchedOutput`)."""
    return isinstance(sys.stdout, _WatchedOutput) and sys.stdout.failed


def _discard_stdout() -> None:
    """Standard output to the null device, so that Python's exit-time flush does not raise
    again."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def _command(args: argparse.Namespace) -> int:
    """:func:`main` once the arguments are parsed."""
    from validate.workers import check_interrupt, interrupted

    if sys.stdout is None:  # `validate ... >&-` (was: a traceback at the first table row)
        print(f"validate {args.command}: error: standard output is closed", file=sys.stderr)
        return EXIT_ERROR
    if not isinstance(sys.stdout, _WatchedOutput):
        sys.stdout = _WatchedOutput(sys.stdout)

    try:
        if args.debug:
            code = int(args.func(args))
            sys.stdout.flush()
            return code
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")  # each warning once per place
            try:
                code = int(args.func(args))
                sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
                check_interrupt()  # a Ctrl-C that compiled code swallowed is one all the same
            except ValidateError:
                caught.clear()  # the one error line says what went wrong: no warnings first
                raise
        for warning in caught:
            print(f"validate {args.command}: warning: {warning.message}", file=sys.stderr)
        return code
    except ValidateError as exc:
        if args.debug:
            raise
        message = " ".join(str(exc).split())
        print(f"validate {args.command}: error: {message}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"validate {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`| head`): stop quietly, and keep Python's exit-time flush of
        # stdout from raising again
        _discard_stdout()
        return EXIT_PIPE
    except OSError as exc:
        if not _stdout_fails():  # another file's error: a defect, shown whole
            raise
        # was: a traceback (a full disk, `> /dev/full`)
        reason = exc.strerror or exc
        print(
            f"validate {args.command}: error: cannot write the output ({reason})", file=sys.stderr
        )
        _discard_stdout()
        return EXIT_ERROR
    except Exception:
        if not interrupted():  # else an interrupt that an import made an ImportError
            raise
        print(f"validate {args.command}: interrupted", file=sys.stderr)
        return 130
