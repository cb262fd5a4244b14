"""The figures of one run's section: raw record, overlay and residual, ISO 18571, spectra.

Each builder takes a :class:`~validate.campaign.results.RunComparison` and a unique key and
returns inline SVG markup (:func:`validate.report.figures.to_svg`), or None when the run
lacks what the figure needs. Line styles and markers differ as well as colours, so the
figures read in greyscale print.

Each kind's axes are set up once per report: pass the builders one
:class:`~validate.report.canvas.Canvases` (``render`` does), whose canvas of each kind is drawn
again for every run; without, each call builds its figure afresh (the same SVG, slower).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from markupsafe import Markup
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from validate.campaign.results import RunComparison
from validate.events import EventPeaks
from validate.model import QuarterCarParams
from validate.report import figure_text
from validate.report.canvas import Canvases, Setup, canvas_for, single_axes
from validate.report.figures import COLORS, model_legend, new_figure, thin
from validate.report.format import display_unit, quantity_label, spectrum_unit
from validate.spectra import fourier_magnitude

__all__ = ["iso_figure", "overlay_figure", "raw_figure", "spectrum_figure"]

BAND_POINTS = 400
"""Vertices per corridor edge in the ISO 18571 figure (the lines keep more)."""


def model_label(simulated: Any) -> str:
    """:func:`~validate.report.figures.model_legend` of the model a simulated Signal records
    in ``meta["model"]`` (:func:`validate.campaign.simulated.model_id`)."""
    meta = getattr(simulated, "meta", None) or {}
    quarter_car = QuarterCarParams.__name__  # model_id of the quarter car
    return model_legend(meta.get("model", quarter_car) != quarter_car)


def raw_figure(run: RunComparison, key: str, figures: Canvases | None = None) -> Markup:
    """The stored record with the detected event(s), axle hits and aligned start marked."""
    raw = run.raw
    t = raw.time
    idx = thin(t, raw.data)
    canvas = canvas_for(figures, single_axes(2.7, "time (s)", quantity_label(run.unit)))
    with canvas.drawing() as (ax,):
        ax.plot(t[idx], raw.data[idx], color=COLORS["raw"], lw=0.6, label="raw record")
        events = run.detected.detection.events if run.detected is not None else ()
        for i, ev in enumerate(events):
            first = i == 0
            ax.axvspan(
                *ev.window,
                color=COLORS["event"],
                alpha=0.25,
                lw=0,
                label="event window" if first else None,
            )
            ax.axvline(ev.onset, color="k", lw=1.0, ls="-", label="onset" if first else None)
            ax.axvline(ev.end, color="k", lw=1.0, ls=":", label="end" if first else None)
        hits = [h.peak_time for ev in events for h in ev.hits]
        if hits:
            top = float(np.max(raw.data)) if raw.npts else 0.0
            ax.plot(
                hits, [top] * len(hits), "v", color=COLORS["event"], mec="k", ms=6, label="axle hit"
            )
        if run.compared is not None:
            ax.axvline(
                run.compared.windows.bump_time_s,
                color=COLORS["quarter"],
                lw=1.0,
                ls="-.",
                label="bump (aligned t = 0)",
            )
        canvas.legend(loc="lower center", ncols=6, frameon=False)
        return canvas.encode(key, **figure_text.raw(run))


def _peak_marks(ax: Axes, peaks: EventPeaks | None, marker: str, color: str, label: str) -> None:
    """Mark the positive and the negative peak of a window."""
    if peaks is None:
        return
    ax.plot(
        [peaks.positive_time, peaks.negative_time],
        [peaks.positive, peaks.negative],
        marker,
        color=color,
        mfc="white",
        mew=1.3,
        ms=7,
        ls="none",
        label=label,
    )


@functools.cache
def _overlay_axes(unit: str) -> Setup:
    """The overlay's axes and the residual's, for values in ``unit``."""

    def setup() -> tuple[Figure, list[Axes]]:
        fig = new_figure(7.6, 4.0, left=0.85, bottom=0.45)
        top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.3))
        top.set_ylabel(quantity_label(unit))
        bottom.set_ylabel(f"residual\nM − S ({display_unit(unit)})")
        bottom.set_xlabel("time from the bump (s)")
        return fig, [top, bottom]

    return setup


def overlay_figure(run: RunComparison, key: str, figures: Canvases | None = None) -> Markup | None:
    """Aligned measured vs simulated (and full car), peaks marked; residual below."""
    if run.compared is None:
        return None
    c = run.compared
    m, s = c.measured, c.simulated
    n = min(m.npts, s.npts)
    t = m.time[:n]
    md, sd = m.data[:n], s.data[:n]
    full = c.extras.simulated_full_car
    curves = [md, sd] + ([full.data[: min(n, full.npts)]] if full is not None else [])
    idx = thin(t, *[c for c in curves if c.size == n])
    canvas = canvas_for(figures, _overlay_axes(run.unit))
    with canvas.drawing() as (top, bottom):
        top.plot(t[idx], md[idx], color=COLORS["measured"], lw=1.3, label="measured")
        top.plot(t[idx], sd[idx], color=COLORS["quarter"], lw=1.3, ls="--", label=model_label(s))
        if full is not None:
            k = min(n, full.npts)
            fidx = idx[idx < k]
            top.plot(
                full.time[:k][fidx],
                full.data[:k][fidx],
                color=COLORS["full"],
                lw=1.2,
                ls="-.",
                label="full car",
            )
        _peak_marks(top, c.extras.peaks_measured, "o", COLORS["measured"], "measured peaks")
        _peak_marks(top, c.extras.peaks_simulated, "s", COLORS["quarter"], "simulated peaks")
        canvas.legend(top, loc="upper right", ncols=2, framealpha=0.9)
        res = md - sd
        bottom.plot(t[idx], res[idx], color=COLORS["measured"], lw=0.9)
        bottom.axhline(0.0, color="0.4", lw=0.6)
        return canvas.encode(key, **figure_text.overlay(run))


def iso_figure(run: RunComparison, key: str, figures: Canvases | None = None) -> Markup | None:
    """ISO/TS 18571 corridors around the measured (reference) signal, 10 kHz arrays."""
    if run.compared is None:
        return None
    iso = run.compared.iso18571
    if iso.time.size == 0:
        return None
    idx = thin(iso.time, iso.reference, iso.comparison)
    t = iso.time[idx]
    # the corridors are smooth offsets of the reference: fewer vertices (filled paths
    # are not simplified by matplotlib's SVG backend)
    b = thin(iso.time, iso.reference, max_points=BAND_POINTS)
    canvas = canvas_for(
        figures, single_axes(2.9, "time (s), resampled to 10 kHz", quantity_label(run.unit))
    )
    with canvas.drawing() as (ax,):
        ax.fill_between(
            iso.time[b],
            iso.outer_lower[b],
            iso.outer_upper[b],
            lw=0,
            color=COLORS["corridor_outer"],
            label="outer corridor",
        )
        ax.fill_between(
            iso.time[b],
            iso.inner_lower[b],
            iso.inner_upper[b],
            lw=0,
            color=COLORS["corridor_inner"],
            label="inner corridor",
        )
        ax.plot(
            t, iso.reference[idx], color=COLORS["measured"], lw=1.2, label="measured (reference)"
        )
        ax.plot(
            t,
            iso.comparison[idx],
            color=COLORS["quarter"],
            lw=1.2,
            ls="--",
            label="simulated (comparison)",
        )
        canvas.legend(loc="lower center", ncols=4, frameon=False)
        return canvas.encode(key, **figure_text.iso(run))


def _fmax(freq: np.ndarray, *amps: np.ndarray, share: float = 0.01) -> float:
    """Highest frequency where any spectrum is above ``share`` of the largest peak."""
    top = max(float(np.max(a)) for a in amps)
    if not math.isfinite(top) or top <= 0:
        return float(freq[-1])
    above = np.flatnonzero(np.any([a > share * top for a in amps], axis=0))
    f = float(freq[above[-1]]) * 1.2 if above.size else float(freq[-1])
    return float(min(freq[-1], max(f, 10.0)))


def spectrum_figure(run: RunComparison, key: str, figures: Canvases | None = None) -> Markup | None:
    """Fourier-transform magnitudes |X(f)| (m/s for windows in m/s^2) of the aligned measured
    and simulated windows: the whole event with a rectangular window, as a transient asks (a
    Hann window would weight the impact at the window's start by almost nothing); dotted, the
    model's natural frequencies (body mode, wheel hop) inside the plotted band."""
    if run.compared is None:
        return None
    m, s = run.compared.measured, run.compared.simulated
    if m.npts < 4 or s.npts < 4:
        return None
    res = min(0.25, m.fs / m.npts)
    sm = fourier_magnitude(m.data, m.fs, resolution=res)
    ss = fourier_magnitude(s.data, s.fs, resolution=res)
    k = min(sm.frequency.size, ss.frequency.size)
    f = sm.frequency[:k]
    am, asim = sm.value[:k], ss.value[:k]
    keep = f <= _fmax(f, am, asim)
    f, am, asim = f[keep], am[keep], asim[keep]
    idx = thin(f, am, asim)
    canvas = canvas_for(
        figures,
        single_axes(2.4, "frequency (Hz)", f"|X(f)| ({spectrum_unit(run.unit)})", bottom=0.45),
    )
    with canvas.drawing() as (ax,):
        ax.plot(f[idx], am[idx], color=COLORS["measured"], lw=1.2, label="measured")
        ax.plot(f[idx], asim[idx], color=COLORS["quarter"], lw=1.2, ls="--", label=model_label(s))
        modes = run.compared.metrics.results.get("modes")
        natural = [] if modes is None else [p.model for p in modes.pairs if p.model is not None]
        for i, mode in enumerate(m_ for m_ in natural if f.size and m_.frequency_hz <= f[-1]):
            ax.axvline(
                mode.frequency_hz,
                color="0.35",
                lw=0.9,
                ls=":",
                label="model's natural frequencies" if i == 0 else None,
            )
        ax.set_xlim(0.0, float(f[-1]) if f.size else 1.0)
        canvas.legend(ax, loc="upper right", framealpha=0.9)
        return canvas.encode(key, **figure_text.spectrum(run))
