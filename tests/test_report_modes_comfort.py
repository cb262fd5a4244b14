"""What a reviewer reads in a run's section about spectra, modes and comfort: the dominant
frequency to the spectrum's resolution, the table of modes (values ± u, the model's
eigenvalues, the errors, a note where a mode is not determined), and the whole-exposure
ISO 2631-1 values with the only comfort label. One synthetic run of the report fixture, its
metrics recomputed with what a campaign comparison adds (free-decay start, eigenvalues, the
whole record, a seat)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from _report_fixture import default_specs, make_run
from validate.campaign.results import RunComparison
from validate.metric_table import MetricInput, evaluate_metrics, failed_criteria
from validate.model import QuarterCarParams, state_space
from validate.modes import model_modes
from validate.report.format import format_number, format_uncertain
from validate.report.render import render_run

CRITERIA = {"body_damping_error_max": 0.5, "wheel_hop_frequency_error_max": 0.5}


def _with_metrics(run: RunComparison, **given: object) -> RunComparison:
    c = run.compared
    assert c is not None and run.detected is not None
    pair = MetricInput(
        measured=c.measured.data,
        simulated=c.simulated.data,
        fs=c.measured.fs,
        t0=c.measured.t0,
        free_decay_start=0.15,
        model_modes=model_modes(state_space(QuarterCarParams.seed_table_5_1())),
        **given,  # type: ignore[arg-type]
    )
    metrics, _ = evaluate_metrics(pair)
    failures = failed_criteria(metrics.values, CRITERIA, metrics.notes)
    return dataclasses.replace(
        run,
        location=str(given.get("location", "")),
        compared=dataclasses.replace(c, metrics=metrics),
        failures=failures,
        passed=not failures,
    )


@pytest.fixture(scope="module")
def base() -> RunComparison:
    spec = default_specs()[0]
    return make_run(spec, 0, QuarterCarParams.seed_table_5_1(), None, np.random.default_rng(1))


@pytest.fixture(scope="module")
def seat(base: RunComparison) -> RunComparison:
    assert base.detected is not None
    return _with_metrics(
        base, location="seat", record=base.detected.conditioned.data, exposure_s=3600.0
    )


def test_modes_table(seat: RunComparison) -> None:
    """The 1 s window holds less than a period of the body mode: dashes and the reason; the
    wheel hop's values ± u, the eigenvalue and the error in % are shown; the criterion on the
    missing body-mode damping fails with the reason."""
    part = render_run(seat, "run-x")
    modes = seat.compared.metrics.results["modes"]
    hop, body = modes.wheel_hop, modes.body
    assert hop.measured.frequency_hz is not None and body.measured.frequency_hz is None
    row = part[part.index('data-mode="wheel hop f_n"') :].split("</tr>")[0]
    assert format_uncertain(hop.measured.frequency_hz, hop.measured.frequency_u_hz) in row
    assert format_number(hop.model.frequency_hz) in row
    assert f"{format_uncertain(100 * hop.frequency_error, 100 * hop.frequency_error_u)} %" in row
    assert "not resolved" in part and "body mode: measured: not resolved" in part.replace(
        "&#39;", "'"
    )
    span = f"{format_number(modes.start, 3)} – {format_number(modes.end, 3)} s after the bump"
    assert span in part
    failure = next(f for f in seat.failures if f.startswith("|body mode damping error|"))
    assert "not computed: " in failure and "not resolved" in failure
    assert failure.split(": ")[0] in part


def test_dominant_frequency_to_the_resolution(seat: RunComparison) -> None:
    """Printed as value ± half of 1/T (one digit): no four digits at 1 Hz resolution."""
    part = render_run(seat, "run-x")
    for peaks in (seat.compared.extras.peaks_measured, seat.compared.extras.peaks_simulated):
        shown = format_uncertain(peaks.dominant_frequency, peaks.dominant_frequency_u, 1)
        assert f'<span class="dominant">{shown} Hz</span>' in part
        assert len(shown.split(" ± ")[1]) <= 3  # "0.5"
    assert "rectangular window" in part and "|X(f)| (m/s)" in part


def test_exposure_values_and_the_only_comfort_label(seat: RunComparison) -> None:
    """The exposure's duration, method, a_w, VDV and its Annex C label are shown; the label is
    printed once, in the exposure table, not for the event."""
    part = render_run(seat, "run-x")
    comfort = seat.compared.comfort
    exposure = comfort.exposure
    assert exposure is not None and exposure.declared
    table = part[part.index('class="comfort exposure"') : part.index("The event (compared window)")]
    assert f'<td class="comfort-label">{exposure.comfort}' in table
    assert part.count(exposure.comfort) == 1
    assert format_number(3600.0) in table and format_number(exposure.vdv) in table
    assert format_number(exposure.evdv) in table and format_number(exposure.a_w) in table
    assert f"Over {exposure.method}." in part
    assert ("indicative only" in table) == (not exposure.basic_method_enough)
    event = part[part.index("The event (compared window)") :]
    assert format_number(comfort.measured.vdv) in event and "no ISO 2631-1 Annex C" in event


def test_no_record_no_exposure(base: RunComparison) -> None:
    part = render_run(_with_metrics(base, location="seat"), "run-x")
    assert "Not evaluated: no whole record given; no exposure values and no comfort label" in part
    assert "comfort-label" not in part


def test_a_strut_top_has_no_comfort_at_all(base: RunComparison) -> None:
    assert base.detected is not None
    run = _with_metrics(base, location="strut", record=base.detected.conditioned.data)
    assert run.compared.comfort is None
    part = render_run(run, "run-x")
    assert "Ride comfort" not in part and "Modes from the free decay" in part
