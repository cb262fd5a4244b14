"""ISO 2631-1 over a whole exposure: a_w and VDV of the record against hand computation on the
weighted signal and closed forms, the VDV scaled to a declared exposure, BS 6841's estimate,
the 6.3.3 ratio checks, and the ``[[runs]] exposure_s`` key."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from conftest import make_campaign
from validate.campaign import load_manifest
from validate.comfort import (
    EXPOSURE_S,
    comfort_label,
    evaluate,
    evaluate_exposure,
    frequency_response,
    weight,
)
from validate.errors import ManifestError, ProcessingError
from validate.metric_table import MetricInput, evaluate_metrics

FS = 512.0


def sine(seconds: float, amp: float = 1.0, f: float = 4.0) -> np.ndarray:
    t = np.arange(int(seconds * FS)) / FS
    return amp * np.sin(2 * math.pi * f * t)


def test_exposure_values_by_hand():
    """A 20 s record of a 4 Hz sine standing for one hour: a_w and VDV computed here from the
    weighted samples (a_w = sqrt(mean a_w²), VDV = (T_e/T Σ a_w⁴ Δt)^¼, eVDV = 1.4 a_w T_e^¼),
    and against the sine's closed forms |W| A/√2 and |W| A (3 T_e/8)^¼ to 1 %."""
    x = sine(20.0, amp=0.5)
    exposure = evaluate_exposure(x, FS, "Wk", exposure_s=3600.0)
    aw = weight(x, FS, "Wk")
    a_w = math.sqrt(float(np.mean(aw**2)))
    T = x.size / FS
    vdv = (3600.0 / T * float(np.sum(aw**4)) / FS) ** 0.25
    assert exposure.a_w == pytest.approx(a_w, rel=1e-12)
    assert exposure.vdv == pytest.approx(vdv, rel=1e-12)
    assert exposure.evdv == pytest.approx(1.4 * a_w * 3600.0**0.25, rel=1e-12)
    assert exposure.record.duration == pytest.approx(T)
    gain = abs(frequency_response(4.0, "Wk"))
    assert exposure.a_w == pytest.approx(gain * 0.5 / math.sqrt(2), rel=0.01)
    assert exposure.vdv == pytest.approx(gain * 0.5 * (3 * 3600.0 / 8) ** 0.25, rel=0.01)
    # a sine (crest factor √2, the estimate applies): VDV = √2 a_w (3T/8)^¼ = 1.107 a_w T^¼,
    # so eVDV = 1.4 a_w T^¼ reads 1.26 times the VDV
    assert exposure.evdv / exposure.vdv == pytest.approx(
        1.4 / (math.sqrt(2) * 0.375**0.25), rel=0.01
    )
    assert exposure.evdv_valid and exposure.basic_method_enough
    assert exposure.declared and exposure.exposure_s == 3600.0
    assert exposure.comfort == comfort_label(exposure.a_w)
    assert "(T_e/T)^(1/4)" in exposure.method and "3600 s" in exposure.method


def test_without_a_declared_exposure_the_record_is_the_exposure():
    x = sine(10.0)
    exposure = evaluate_exposure(x, FS)
    record = evaluate(x, FS)
    assert not exposure.declared
    assert exposure.exposure_s == pytest.approx(10.0)
    assert exposure.vdv == pytest.approx(record.vdv, rel=1e-12)
    assert exposure.a_w == record.a_w
    assert "whole record of 10 s" in exposure.method


def test_ratio_checks_of_an_impulsive_record():
    """One shock in 30 s of light vibration: MTVV/a_w and VDV/(a_w T^¼) exceed 1.5 and 1.75
    (6.3.3), so a_w alone is not enough and its label only indicative; the crest factor
    exceeds 6, so BS 6841's estimate does not apply. The ratio of VDV is the record's: the
    scaling to T_e does not change it."""
    x = sine(30.0, amp=0.05, f=6.0)
    t = np.arange(x.size) / FS
    x += (
        8.0
        * np.exp(-12.0 * np.clip(t - 10.0, 0, None))
        * np.sin(2 * math.pi * 5 * (t - 10.0))
        * (t >= 10.0)
    )
    exposure = evaluate_exposure(x, FS, exposure_s=8 * 3600.0)
    r = exposure.record
    assert r.mtvv_exceeded and r.vdv_exceeded and r.crest_factor > 6
    assert not exposure.basic_method_enough and not exposure.evdv_valid
    assert exposure.vdv / (exposure.a_w * exposure.exposure_s**0.25) == pytest.approx(r.vdv_ratio)


@pytest.mark.parametrize("bad", [0.0, -5.0, 1e6, math.nan])
def test_exposure_duration_is_checked(bad):
    with pytest.raises(ProcessingError, match="exposure_s"):
        evaluate_exposure(sine(5.0), FS, exposure_s=bad)


def test_the_manifest_key(tmp_path: Path):
    runs = (
        '\n[[runs]]\nid = "v20"\nspeed_kmh = 20.0\nfile = "raw/run_20.txt"\nchannel = "Input 1"\n'
    )
    root = make_campaign(tmp_path / "c", runs + "exposure_s = 1800\n")
    (run,) = load_manifest(root).runs
    assert run.exposure_s == 1800.0
    for bad, needle in (('"1 h"', "must be a number"), ("-3", "> 0"), ("1e9", EXPOSURE_S.text())):
        make_campaign(tmp_path / "c", runs + f"exposure_s = {bad}\n")
        with pytest.raises(ManifestError, match="exposure_s") as err:
            load_manifest(root)
        assert needle in str(err.value) and "v20" in str(err.value)


def test_metric_columns_of_the_exposure():
    """At a seat the whole record gives a_w_exposure and vdv_exposure; at a strut top nothing
    (ISO 2631-1 5.3), with the comfort family's warning."""
    record = sine(20.0, amp=0.5)
    window = record[: int(0.5 * FS)]
    pair = MetricInput(
        measured=window, simulated=0.9 * window, fs=FS, location="seat", record=record,
        exposure_s=3600.0,
    )  # fmt: skip
    results, warnings = evaluate_metrics(pair)
    exposure = evaluate_exposure(record, FS, exposure_s=3600.0)
    assert results["a_w_exposure"] == pytest.approx(exposure.a_w)
    assert results["vdv_exposure"] == pytest.approx(exposure.vdv)
    assert results.results["comfort"].exposure.comfort == exposure.comfort
    strut, warnings = evaluate_metrics(
        MetricInput(measured=window, simulated=window, fs=FS, location="strut", record=record)
    )
    assert strut["a_w_exposure"] is None and warnings[0].startswith("ride comfort not evaluated")
