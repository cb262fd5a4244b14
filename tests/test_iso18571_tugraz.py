"""ISO/TS 18571 against an independent implementation: the TU Graz one
(``objective-rating-metrics`` 1.3, in the test extra so that CI runs this).

The other ISO 18571 tests compare with hand-worked values, a step-by-step numpy oracle and
the implementation this one replaced; this module checks the five ratings against the
published package, and the one documented difference (the DTW band half-width) exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from objective_rating_metrics.rating import ISO18571

from validate.dtw_kernel import dtw_path_sums
from validate.iso18571 import EPS_M, ISO18571_FS, KM, W_M, iso18571

RATINGS = ("overall", "corridor", "phase", "magnitude", "slope")


def _pair(n: int, gain: float, decay: float, freq: float, phase: float, seed: int):
    """A measured-like reference (a decaying 1.5 Hz response with noise) and a model-like
    comparison (another gain, decay, frequency and phase) at 10 kHz."""
    t = np.arange(n) / ISO18571_FS
    rng = np.random.default_rng(seed)
    reference = np.exp(-2.0 * t) * np.sin(2 * np.pi * 1.5 * t) + rng.normal(0, 0.01, n)
    comparison = gain * np.exp(-decay * t) * np.sin(2 * np.pi * freq * t + phase)
    return reference, comparison


def _tugraz(reference: np.ndarray, comparison: np.ndarray) -> tuple[dict[str, float], int]:
    """The five ratings (unrounded) and |shift| of objective-rating-metrics."""
    t = np.arange(reference.size) / ISO18571_FS
    rated = ISO18571(np.column_stack([t, reference]), np.column_stack([t, comparison]))
    values = {
        "overall": rated.overall_rating(ndigits=-1),
        "corridor": rated.corridor_rating(ndigits=-1),
        "phase": rated.phase_rating(ndigits=-1),
        "magnitude": rated.magnitude_rating(ndigits=-1),
        "slope": rated.slope_rating(ndigits=-1),
    }
    return {k: float(v) for k, v in values.items()}, abs(int(rated._n_eps))


CASES = {
    # (n, gain, decay, frequency, phase, seed): the shifted length N_s is not a multiple of 10
    "close": (1503, 1.1, 2.1, 1.55, 0.1, 1),
    "lagging": (2207, 0.9, 1.8, 1.45, -0.35, 2),
    "leading, poor": (3001, 1.3, 2.5, 1.7, 0.3, 3),
}


@pytest.mark.slow
def test_the_ratings_equal_the_tu_graz_implementation():
    """On pairs whose DTW band is the same in both, every rating agrees to 1e-12; where the
    bands differ, the difference is the documented one (:func:`_band_difference`). One test,
    since the package compiles its DTW kernels (~10 s) in each process that calls it."""
    overall = set()
    for name, case in CASES.items():
        reference, comparison = _pair(*case)
        ours = iso18571(reference, comparison, ISO18571_FS)
        theirs, shift = _tugraz(reference, comparison)
        assert abs(ours.shift_samples) == shift, name
        assert (reference.size - shift) % 10 != 0, name  # the case is one of equal bands
        for key in RATINGS:
            assert getattr(ours, key) == pytest.approx(theirs[key], abs=1e-12), (name, key)
        overall.add(round(theirs["overall"], 2))
    assert len(overall) == len(CASES)  # the cases rate differently
    _band_difference()


def _band_difference() -> None:
    """When N_s is a multiple of 10, TU Graz's band half-width is ceil(0.1 N_s) - 1 =
    0.1 N_s - 1 against this package's floor(0.1 N_s): the magnitude rating computed here with
    their band equals theirs, and the other ratings agree as before."""
    reference, comparison = _pair(2500, 0.7, 1.5, 1.3, -0.4, 4)
    ours = iso18571(reference, comparison, ISO18571_FS)
    theirs, shift = _tugraz(reference, comparison)
    n_s = reference.size - shift
    assert n_s % 10 == 0
    for key in ("corridor", "phase", "slope"):
        assert getattr(ours, key) == pytest.approx(theirs[key], abs=1e-12), key
    if ours.shift_samples >= 0:
        t_s, c_s = reference[:n_s], comparison[shift:]
    else:
        t_s, c_s = reference[shift:], comparison[:n_s]
    band = math.ceil(0.1 * n_s) - 1
    sum_diff, sum_ref = dtw_path_sums(t_s, c_s, band)
    e_mag = sum_diff / sum_ref
    magnitude = 0.0 if e_mag >= EPS_M else ((EPS_M - e_mag) / EPS_M) ** KM
    assert magnitude == pytest.approx(theirs["magnitude"], abs=1e-12)
    assert ours.magnitude != pytest.approx(theirs["magnitude"], abs=1e-6)  # the bands differ
    difference = ours.overall - theirs["overall"]
    assert difference == pytest.approx(W_M * (ours.magnitude - theirs["magnitude"]), abs=1e-12)
