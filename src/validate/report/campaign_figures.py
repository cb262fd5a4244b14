"""Campaign-level figures: peak acceleration vs speed (the trend) and repeated-run corridors.

The trend figure improves on the seed thesis' Fig. 6.3: axis labels with units, a legend,
±1σ error bars on the mean of repeated runs, every curve told apart by line style and
marker as well as colour (greyscale print), and the published reference values as their
own markers (filled: measured, open: simulated). Reference sources are not written into the
figure: the legend says ``ref. 1``, ``ref. 2`` ... and the trend table beside it names them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from markupsafe import Markup

from validate.campaign.results import CampaignComparison, Reference, SpeedGroup
from validate.propagation import INPUT_COVERAGE_FACTOR
from validate.report import figure_text
from validate.report.axis_frame import frame
from validate.report.canvas import Canvases, canvas_for, single_axes
from validate.report.figures import COLORS, model_legend, new_figure, report_style, thin, to_svg
from validate.report.format import display_unit, is_missing, quantity_label

__all__ = ["REFERENCE_MARKERS", "group_figure", "reference_keys", "trend_figure"]

REFERENCE_MARKERS = ("D", "P", "X", "*", "h", "p", "<", ">")
"""Marker per reference source, in order of first appearance (cycled)."""


def reference_keys(references: Sequence[Reference]) -> dict[tuple[str, str], int]:
    """Number each (source, kind) pair of the references 1, 2, ... in order of appearance."""
    keys: dict[tuple[str, str], int] = {}
    for ref in references:
        keys.setdefault((ref.source, ref.kind), len(keys) + 1)
    return keys


def _column(table: pd.DataFrame, name: str) -> np.ndarray:
    if name not in table.columns:
        return np.array([], dtype=float)
    values = [np.nan if is_missing(v) else float(v) for v in table[name]]
    return np.asarray(values, dtype=float)


def input_band(comparison: CampaignComparison) -> list[tuple[float, float, float]]:
    """``(speed, S, u_input)`` of each speed group with an input uncertainty, by speed: the
    model's ±1.96·u_input band of the trend, at the mean speed S was simulated at (was: the
    mean driven speed, which with ``speed_source = "nominal"`` put the band 4 km/h off the
    model's curve, the tester's 50 km/h group)."""
    used = {r.run_id: r.speed_used_kmh for r in comparison.runs}
    return sorted(
        (
            float(np.mean([used[i] for i in g.run_ids])),
            g.simulated_peak,
            g.input_uncertainty.u_input,
        )
        for g in comparison.groups
        if g.input_uncertainty is not None
    )


def trend_figure(comparison: CampaignComparison, key: str, *, fast: bool = True) -> Markup:
    """Peak |compared quantity| vs speed: measured runs and means, simulations, references
    (``fast``: axes drawn by :func:`~validate.report.axis_frame.frame`)."""
    trend, table = comparison.trend, comparison.table
    with report_style():
        fig = new_figure(7.6, 4.2, left=0.6, right=2.55, bottom=0.5)
        ax = fig.add_subplot()
        if fast:
            frame(ax)
        if "quarter_car" in trend and len(trend):
            ax.plot(
                trend["speed_kmh"],
                trend["quarter_car"],
                color=COLORS["quarter"],
                lw=1.4,
                ls="--",
                label=f"{model_legend(comparison.graph is not None)}, simulated",
            )
        if "full_car" in trend and trend["full_car"].notna().any():
            ax.plot(
                trend["speed_kmh"],
                trend["full_car"],
                color=COLORS["full"],
                lw=1.4,
                ls="-.",
                label="full car, simulated",
            )
        v_used = _column(table, "speed_used_kmh")
        sim = _column(table, "simulated_peak")
        ok = np.isfinite(v_used) & np.isfinite(sim) if sim.size else np.zeros(0, bool)
        if ok.any():
            ax.plot(
                v_used[ok],
                sim[ok],
                "^",
                color=COLORS["quarter"],
                mfc="white",
                mew=1.3,
                ms=7,
                ls="none",
                label=f"{model_legend(comparison.graph is not None)} at the run speeds",
            )
        band = input_band(comparison)
        if band:
            bx, by, bu = (np.array(c) for c in zip(*band, strict=True))
            k = INPUT_COVERAGE_FACTOR
            ax.errorbar(
                bx,
                by,
                yerr=k * bu,
                fmt="none",
                ecolor=COLORS["quarter"],
                elinewidth=1.0,
                capsize=4,
            )
            ax.fill_between(
                bx,
                by - k * bu,
                by + k * bu,
                color=COLORS["quarter"],
                alpha=0.15,
                lw=0,
                label=f"{model_legend(comparison.graph is not None)} ± {k:.2f}·u_input (95 %)",
            )
        full = [
            (g.driven_speed_kmh, g.full_car_peak)
            for g in comparison.groups
            if not is_missing(g.full_car_peak)
        ]
        if full:
            fx, fy = zip(*full, strict=True)
            ax.plot(
                fx,
                fy,
                "v",
                color=COLORS["full"],
                mfc="white",
                mew=1.3,
                ms=7,
                ls="none",
                label="full car at the run speeds",
            )
        meas = _column(table, "measured_peak")
        v_meas = _column(table, "speed_measured_kmh")
        if v_meas.size == meas.size:  # each run at its measured speed when known
            v_meas = np.where(np.isfinite(v_meas), v_meas, v_used)
        else:
            v_meas = v_used
        aggregated = {run.run_id for run in comparison.runs if run.aggregated}
        okm = np.isfinite(v_meas) & np.isfinite(meas) if meas.size else np.zeros(0, bool)
        if okm.size:  # a cut peak or another unit is no measured peak on this axis
            okm &= np.isin(table["run_id"].to_numpy(dtype=str), list(aggregated))
        if okm.any():
            ax.plot(
                v_meas[okm],
                meas[okm],
                "o",
                color="0.35",
                mfc="0.75",
                ms=5,
                ls="none",
                label="measured, each run",
            )
        reps = [(g, std) for g in comparison.groups if (std := g.measured_peak_std) is not None]
        if reps:
            ax.errorbar(
                [g.driven_speed_kmh for g, _ in reps],  # where the runs were driven
                [g.measured_peak_mean for g, _ in reps],
                yerr=[std for _, std in reps],
                fmt="s",
                color="k",
                ms=6,
                capsize=4,
                elinewidth=1.2,
                label="measured, mean ± 1σ",
            )
        keys = reference_keys(comparison.references)
        for (source, kind), k in keys.items():
            # in m/s², the axis' unit (a reference in another unit is in the table only)
            points = [
                (r.speed_kmh, value)
                for r in comparison.references
                if (r.source, r.kind) == (source, kind) and (value := r.value_si) is not None
            ]
            marker = REFERENCE_MARKERS[(k - 1) % len(REFERENCE_MARKERS)]
            face = COLORS["reference"] if kind == "measured" else "white"
            kind_word = "measured" if kind == "measured" else "simulated"
            ax.plot(
                [speed for speed, _ in points],
                [value for _, value in points],
                marker,
                color=COLORS["reference"],
                mfc=face,
                mec="k",
                mew=1.0,
                ms=8,
                ls="none",
                label=f"ref. {k} ({kind_word})",
            )
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel(
            f"peak |{figure_text.compared_words(comparison)}| "
            f"({display_unit(comparison.compared_unit)})"
        )
        ax.set_ylim(bottom=0.0)
        if ax.get_legend_handles_labels()[0]:
            fig.legend(loc="upper right", bbox_to_anchor=(1.0, 0.98), frameon=False)
        text = figure_text.trend(comparison)
        return to_svg(fig, key, title=text["title"], description=text["description"])


def group_figure(
    group: SpeedGroup,
    measured: Mapping[str, np.ndarray],
    simulated: np.ndarray | None,
    key: str,
    model: str = "quarter car",
    figures: Canvases | None = None,
    unit: str = "m/s^2",
) -> Markup | None:
    """Measured runs of one speed, their mean ± k·σ corridor and the simulation.

    Parameters
    ----------
    group : SpeedGroup
        The group (needs ``corridor``).
    measured : mapping of str to ndarray
        Aligned measured window of each run of the group, by run id.
    simulated : ndarray or None
        The simulated window at this speed.
    key : str
        Unique figure key.
    model : str
        What simulated it, for the legend (``CampaignComparison.model``).
    figures : Canvases, optional
        The report's canvases (one for every group's figure); a new canvas without.
    unit : str
        The SI unit of the histories (``CampaignComparison.compared_unit``).
    """
    band = group.corridor
    if band is None:
        return None
    n = band.mean.size
    t = (
        np.asarray(group.corridor_time, dtype=float)[:n]
        if group.corridor_time is not None
        else np.arange(n, dtype=float)
    )
    idx = thin(t, band.mean, band.upper, band.lower)
    styles = ("-", "--", ":", "-.")
    canvas = canvas_for(figures, single_axes(3.0, "time from the bump (s)", quantity_label(unit)))
    with canvas.drawing() as (ax,):
        ax.fill_between(
            t[idx],
            band.lower[idx],
            band.upper[idx],
            color=COLORS["corridor_outer"],
            lw=0,
            label=f"mean ± {band.k:g}σ corridor",
        )
        for i, data in enumerate(measured.values()):
            k = min(n, data.size)
            j = idx[idx < k]
            ax.plot(
                t[j],
                data[j],
                color="0.45",
                lw=0.8,
                ls=styles[i % len(styles)],
                label="measured runs" if i == 0 else None,
            )
        ax.plot(t[idx], band.mean[idx], color=COLORS["measured"], lw=1.4, label="measured mean")
        if simulated is not None and simulated.size:
            k = min(n, simulated.size)
            j = idx[idx < k]
            ax.plot(t[j], simulated[j], color=COLORS["quarter"], lw=1.4, ls="--", label=model)
        canvas.legend(loc="lower center", ncols=4, frameon=False)
        return canvas.encode(key, **figure_text.group(group, len(measured), unit))
