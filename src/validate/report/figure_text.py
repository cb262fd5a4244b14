"""The accessible name and description of each report figure, for screen readers.

Each function returns ``{"title": ..., "description": ...}`` for
:func:`validate.report.figures.to_svg` (``to_svg(fig, key, **raw(run))``): what the figure
shows in words and its main numbers, so that a reader who cannot see it still gets what it
says. Built from our own words and computed numbers only, never a string from a file (run
ids, channel names, sources): the figures carry none (:mod:`validate.report.figures`).
"""

from __future__ import annotations

import numpy as np

from validate.campaign.results import CampaignComparison, RunComparison, SpeedGroup
from validate.report.format import (
    display_unit,
    format_number,
    format_percent,
    quantity_label,
    spectrum_unit,
)

__all__ = ["compared_words", "group", "iso", "overlay", "raw", "spectrum", "trend"]


def compared_words(comparison: CampaignComparison) -> str:
    """What the campaign compares, in our words: the quarter car's ``sprung-mass
    acceleration``, or the quantity of a bond graph's output (``displacement``; the output's
    name comes from a file, and figures carry none)."""
    if comparison.graph is None:
        return "sprung-mass acceleration"
    quantity = comparison.compared_quantity
    return "value" if quantity == "unknown" else quantity


def _text(title: str, *sentences: str) -> dict[str, str]:
    return {"title": title, "description": " ".join(s for s in sentences if s)}


def raw(run: RunComparison) -> dict[str, str]:
    """The stored record with the detected events, axle hits and the aligned bump instant."""
    rec = run.raw
    events = run.detected.detection.events if run.detected is not None else ()
    hits = sum(len(e.hits) for e in events)
    found = (
        f"{len(events)} bump event(s) detected, the first from "
        f"{format_number(events[0].onset)} s to {format_number(events[0].end)} s; "
        f"{hits} axle hit(s) marked."
        if events
        else "No bump event detected."
    )
    bump = (
        f"The aligned bump instant is at {format_number(run.compared.windows.bump_time_s)} s."
        if run.compared is not None
        else ""
    )
    label = quantity_label(run.unit)
    return _text(
        "Raw record and detected event",
        f"{label[0].upper()}{label[1:]} against time over {format_number(rec.duration)} s at "
        f"{format_number(rec.fs)} Hz, as stored, before processing.",
        found,
        bump,
    )


def overlay(run: RunComparison) -> dict[str, str]:
    """Aligned measured and simulated windows with their peaks, and the residual."""
    if run.compared is None:
        return _text("Measured and simulated record")
    c = run.compared
    unit = display_unit(run.unit)
    p = c.peak
    n = min(c.measured.npts, c.simulated.npts)
    residual = np.asarray(c.measured.data[:n]) - np.asarray(c.simulated.data[:n])
    largest = float(np.max(np.abs(residual))) if n else float("nan")
    full = c.extras.full_car_peak
    return _text(
        "Measured and simulated record, and their residual",
        f"Conditioned, aligned window of {format_number(n / c.measured.fs)} s from the bump. "
        f"Peak magnitude: measured {format_number(p.measured_peak)} {unit}, simulated "
        f"{format_number(p.simulated_peak)} {unit} (peak error "
        f"{format_percent(p.relative_error)} %).",
        f"Full car: peak {format_number(full)} m/s²." if full is not None else "",
        f"Below, the residual measured − simulated, largest |residual| {format_number(largest)} "
        f"{unit}.",
    )


def iso(run: RunComparison) -> dict[str, str]:
    """The ISO/TS 18571 corridors with the measured and simulated signals at 10 kHz."""
    if run.compared is None:
        return _text("ISO/TS 18571 corridors")
    r = run.compared.iso18571
    values = run.compared.metrics.values  # the metric table's: R not assessed without a trigger
    rating = (
        f"overall rating R = {format_number(values['iso18571'])} ({values['iso18571_grade']})"
        if values["iso18571"] is not None
        else f"overall rating R {run.compared.metrics.notes.get('iso18571', 'not assessed')}"
    )
    return _text(
        "ISO/TS 18571 corridors",
        "Measured (reference) and simulated (comparison) signals resampled to 10 kHz, with the "
        "inner (±5 % of max|T|) and outer (±50 %) corridors.",
        f"Corridor score Z = {format_number(r.corridor)}; {rating}.",
    )


def spectrum(run: RunComparison) -> dict[str, str]:
    """The Fourier-transform magnitudes of both windows."""
    if run.compared is None:
        return _text("Spectra of the event")
    pm, ps = run.compared.extras.peaks_measured, run.compared.extras.peaks_simulated
    return _text(
        "Spectra of the event",
        f"Fourier-transform magnitude |X(f)| ({spectrum_unit(run.unit)}) of the measured and "
        "simulated windows "
        "(rectangular window).",
        f"Largest peak above 0.5 Hz: measured {format_number(pm.dominant_frequency, 3)} Hz, "
        f"simulated {format_number(ps.dominant_frequency, 3)} Hz.",
    )


def trend(comparison: CampaignComparison) -> dict[str, str]:
    """Peak acceleration against speed: runs, repeated-run means, simulations, references."""
    speeds = [float(v) for v in comparison.trend.get("speed_kmh", [])]
    span = (
        f" from {format_number(min(speeds))} to {format_number(max(speeds))} km/h" if speeds else ""
    )
    quantity = comparison.compared_quantity
    return _text(
        f"Peak {'value' if quantity == 'unknown' else quantity} against speed",
        f"Peak |{compared_words(comparison)}| ({display_unit(comparison.compared_unit)}) "
        f"against speed (km/h){span}: the simulated "
        f"curves, {len(comparison.runs)} measured run(s), the means of repeated runs and "
        f"{len(comparison.references)} published reference value(s).",
        "The table beside the figure gives the same numbers.",
    )


def group(group: SpeedGroup, runs: int, unit: str = "m/s^2") -> dict[str, str]:
    """The repeated runs of one speed (histories in ``unit``), their corridor and the
    simulation."""
    band = group.corridor
    inside = (
        f" {format_number(100 * group.simulation_inside)} % of the simulated samples lie "
        "inside the corridor."
        if group.simulation_inside is not None
        else ""
    )
    k = f"{format_number(band.k)}σ" if band is not None else "kσ"
    return _text(
        f"Repeated runs at {format_number(group.speed_kmh)} km/h",
        f"{runs} aligned measured histories ({display_unit(unit)} against time from the bump), "
        "their mean "
        f"and its mean ± {k} corridor, and the simulation.{inside}",
    )
