"""[sensor] in campaign.toml: the recorded channel's analogue chain goes on the simulation too,
so a record that carries AC coupling is compared like for like."""

from __future__ import annotations

import numpy as np
import pytest

from _campaigns import FS, model_record, write_campaign
from validate.campaign import ingest, load_manifest
from validate.campaign.compare import compare
from validate.errors import ManifestError
from validate.sensor import SensorSpec, sensor_filter

AC = SensorSpec(coupling="AC", ac_corner_hz=0.5)
SECTION = '\n[sensor]\ncoupling = "AC"\nac_corner_hz = 0.5\n'


@pytest.fixture(scope="module")
def coupled_record():
    """The quarter car's response (zero before the bump) through a 0.5 Hz AC coupling."""
    clean = model_record(30.0, bump_time=1.5, duration=5.0, rng=np.random.default_rng(8), noise=0.0)
    return sensor_filter(clean, FS, AC) + 0.005 * np.random.default_rng(9).standard_normal(
        clean.size
    )


def _compare(root, record, extra=""):
    write_campaign(root, [{"id": "v30", "nominal": 30, "data": record}], extra=extra)
    ingest(root)
    return compare(root).runs[0]


def test_the_sensor_chain_goes_on_the_simulation(tmp_path, coupled_record):
    """Was: the data carried AC coupling the simulation lacked (a few points of peak error).
    With [sensor] the simulation goes through the same causal filter and the error vanishes."""
    without = _compare(tmp_path / "without", coupled_record)
    with_sensor = _compare(tmp_path / "with", coupled_record, SECTION)
    error_without = abs(without.compared.metrics["peak_error_rel"])
    error_with = abs(with_sensor.compared.metrics["peak_error_rel"])
    assert error_with < 0.002
    assert error_without > 5 * error_with
    steps = [s.name for s in with_sensor.compared.simulated.history]
    assert steps.index("simulate") < steps.index("sensor") < steps.index("lowpass")
    sensed = next(s for s in with_sensor.compared.simulated.history if s.name == "sensor")
    assert sensed.params["coupling"] == "AC" and sensed.params["ac_corner_hz"] == 0.5
    assert "sensor" not in [s.name for s in without.compared.simulated.history]


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ('coupling = "AC"\n', "ac_corner_hz"),
        ('coupling = "XY"\n', "coupling"),
        ('coupling = "DC"\nsensitivity = -1.0\n', "sensitivity"),
        ('coupling = "DC"\ngain = 2.0\n', "gain"),
        ('coupling = "AC"\nac_corner_hz = "0.5"\n', "ac_corner_hz must be a number"),
    ],
)
def test_a_bad_sensor_section_names_the_file_and_the_key(tmp_path, section, message):
    run = {"id": "v30", "nominal": 30, "data": np.zeros(64)}
    root = write_campaign(tmp_path / "c", [run], extra=f"\n[sensor]\n{section}")
    with pytest.raises(ManifestError, match=message) as info:
        load_manifest(root)
    assert "campaign.toml" in str(info.value) and "[sensor]" in str(info.value)
