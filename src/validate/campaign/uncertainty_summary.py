"""``validate uncertainty``: a compared campaign's input-uncertainty budget as lines of text or
one JSON document (the caller prints them)."""

from __future__ import annotations

from typing import Any

from validate.campaign.input_uncertainty import InputUncertainty
from validate.campaign.results import CampaignComparison, group_record, inputs_record
from validate.errors import CampaignError

__all__ = ["NOTHING_DECLARED", "uncertainty_document", "uncertainty_lines"]

NOTHING_DECLARED = (
    "no input uncertainty to propagate (no [uncertainty] table, no [sensor] "
    "sensitivity_uncertainty)"
)


def _assessed(comparison: CampaignComparison) -> InputUncertainty:
    inputs = comparison.input_uncertainty
    if inputs is None:
        why = comparison.input_uncertainty_note
        what = (
            f"nothing declared in [uncertainty] could be propagated ({why})"
            if why
            else NOTHING_DECLARED
        )
        msg = f"campaign {comparison.name!r}: {what}"
        raise CampaignError(msg)
    return inputs


def uncertainty_document(comparison: CampaignComparison) -> dict[str, Any]:
    """``{"campaign", "input_uncertainty": {"inputs", "correlated", "seed", "samples",
    "not_assessed", "runs"}, "groups": [...]}``: the fields of ``results.json`` that hold the
    propagation (each group with its V&V 20 check and budget).

    Raises
    ------
    CampaignError
        When nothing is declared to propagate.
    """
    _assessed(comparison)
    return {
        "campaign": comparison.name,
        "input_uncertainty": inputs_record(comparison.input_uncertainty),
        "groups": [group_record(g) for g in comparison.groups],
    }


def _row(cells: list[str], widths: list[int]) -> str:
    return "  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip()


def uncertainty_lines(comparison: CampaignComparison) -> list[str]:
    """The budget per speed group (one line per input: value, u, sensitivity, contribution,
    share, Sobol' index), the u_input of each run's simulated peak, what was not assessed and
    every warning (prefixed ``warning:``).

    Raises
    ------
    CampaignError
        When nothing is declared to propagate.
    """
    inputs = _assessed(comparison)
    lines = [
        f"input uncertainty of {comparison.name}: {len(inputs.inputs)} inputs, "
        f"{inputs.samples} Sobol' points (seed {inputs.seed}); u_input by sampling, "
        "first order in brackets"
    ]
    header = ["input", "value", "u(x)", "dist", "dS/dx", "|c|u(x)", "share", "Sobol"]
    unit = comparison.compared_unit  # of S and u_input (was: m/s^2 for a graph's metres too)
    warnings: list[str] = []
    for g in comparison.groups:
        p = g.input_uncertainty
        if p is None:
            continue
        check = ""
        if g.uncertainty is not None:
            check = f"; V&V 20: E = {g.uncertainty.error:+.3g}, {g.uncertainty.verdict}"
        lines.append(
            f"S at {g.speed_kmh:g} km/h = {p.nominal:.4g} {unit}: u_input {p.u_input:.2g} "
            f"({p.u_first_order:.2g}) {unit}{check}"
        )
        rows = [
            [
                b.name,
                f"{b.value:.5g} {b.unit}".strip(),
                f"{b.u:.2g} {b.unit}".strip(),
                b.dist,
                f"{b.sensitivity:.3g}",
                f"{b.contribution:.2g}",
                f"{100 * b.share:.1f} %",
                "-" if b.sobol_first is None else f"{b.sobol_first:.2f}",
            ]
            for b in p.budget
        ]
        widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
        lines += ["  " + _row(r, widths) for r in [header, *rows]]
        warnings += p.warnings
    for run_id, p in inputs.runs.items():
        lines.append(
            f"run {run_id}: simulated peak {p.nominal:.4g} {unit}, u_input {p.u_input:.2g} "
            f"({p.u_first_order:.2g}) {unit}"
        )
    lines += [f"not assessed: {text}" for text in inputs.not_assessed]
    lines += [f"warning: {w}" for w in dict.fromkeys(warnings)]
    return lines
