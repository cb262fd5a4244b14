"""Modes: identification from a free decay, the model's eigenvalues, and the comparison of
both sides of a run.

- :mod:`validate.modes.identify`: :func:`identify_modes` (damped sinusoids by matrix pencil
  and variable projection, with standard uncertainties) and :func:`model_modes`
  (eigenvalues of a state matrix);
- :mod:`validate.modes.free_decay`: :func:`free_decay_modes`, the body mode and the wheel
  hop of the measured and the simulated window after the bump, against the model's
  eigenvalues (the metric table's ``modes`` family).
"""

from __future__ import annotations

from validate.modes.free_decay import (
    BODY_HOP_SPLIT_HZ,
    MAX_RESIDUAL,
    MIN_PERIODS,
    MIN_SIGNIFICANCE,
    FreeDecayModes,
    ModeEstimate,
    ModePair,
    free_decay_modes,
)
from validate.modes.identify import ModalFit, Mode, identify_modes, model_modes

__all__ = [
    "BODY_HOP_SPLIT_HZ",
    "MAX_RESIDUAL",
    "MIN_PERIODS",
    "MIN_SIGNIFICANCE",
    "FreeDecayModes",
    "ModalFit",
    "Mode",
    "ModeEstimate",
    "ModePair",
    "free_decay_modes",
    "identify_modes",
    "model_modes",
]
