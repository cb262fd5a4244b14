"""Signal.apply / Signal.filter: the chain's steps as methods returning a new Signal.

They must run exactly the code of a campaign chain step (:func:`validate.chain.apply_step`,
registered with :func:`validate.signal.register_step_applier`), record the step, leave the
original alone and fail with the chain's own errors.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import validate
from conftest import MANIFEST_HEAD
from validate import signal as signal_module
from validate.chain import CHAIN_STEPS, apply_chain, apply_step, validate_chain
from validate.errors import ManifestError, ProcessingError, ValidateError

FS = 1000.0

STEPS = [
    ("offset", {}),
    ("detrend", {"method": "constant"}),
    ("lowpass", {"cutoff": 30.0}),
    ("lowpass", {"cutoff": 30.0, "order": 2, "corner": "single-pass"}),
    ("highpass", {"cutoff": 1.0, "order": 2}),
    ("bandpass", {"low": 1.0, "high": 40.0}),
    ("resample", {"fs": 250.0}),
    ("trim", {"start": 0.5, "end": 1.5}),
]


@pytest.fixture
def sig() -> validate.Signal:
    rng = np.random.default_rng(7)
    t = np.arange(2000) / FS
    data = np.sin(2 * np.pi * 3.0 * t) + 0.3 * np.sin(2 * np.pi * 90.0 * t) + 0.05 * t
    data = data + rng.normal(0.0, 0.01, t.size)
    first = validate.Step(name="read-back", params={"note": "a step already in the history"})
    return validate.Signal(data=data, fs=FS, t0=0.25, name="acc", history=(first,))


def test_every_chain_step_is_covered():
    assert {name for name, _ in STEPS} == set(CHAIN_STEPS)


@pytest.mark.parametrize(("step", "params"), STEPS, ids=lambda v: str(v))
def test_apply_equals_the_chain_step(sig, step, params):
    out = sig.apply(step, **params)
    ref = apply_step(sig, step, **params)
    np.testing.assert_array_equal(out.data, ref.data)
    assert (out.fs, out.t0, out.npts) == (ref.fs, ref.t0, ref.npts)
    assert out.history == ref.history
    # the same step in a chain gives the same samples and the same record
    chained = apply_chain(sig, [{"step": step, **params}])
    np.testing.assert_array_equal(out.data, chained.data)
    assert out.history == chained.history


@pytest.mark.parametrize(("step", "params"), STEPS, ids=lambda v: str(v))
def test_history_grows_by_one_step_with_its_params(sig, step, params):
    out = sig.apply(step, **params)
    assert len(out.history) == len(sig.history) + 1
    assert out.history[:-1] == sig.history
    recorded = out.history[-1]
    assert recorded.name == step
    assert params.items() <= recorded.params.items()
    # defaults are recorded too
    assert set(CHAIN_STEPS[step].optional) <= set(recorded.params)


def test_the_original_signal_is_unchanged(sig):
    data, history, fs, t0 = sig.data.copy(), sig.history, sig.fs, sig.t0
    out = sig.apply("resample", fs=250.0).apply("lowpass", cutoff=30.0)
    assert out is not sig
    np.testing.assert_array_equal(sig.data, data)
    assert (sig.history, sig.fs, sig.t0) == (history, fs, t0)
    assert [s.name for s in out.history] == ["read-back", "resample", "lowpass"]


def test_filter_is_the_shorthand_of_apply(sig):
    low = sig.filter("lowpass", cutoff=30.0)
    np.testing.assert_array_equal(low.data, sig.apply("lowpass", cutoff=30.0).data)
    assert low.history[-1].name == "lowpass"
    assert low.history[-1].params["cutoff"] == 30.0
    band = sig.filter("bandpass", low=1.0, high=40.0, order=2)
    assert band.history == apply_step(sig, "bandpass", low=1.0, high=40.0, order=2).history
    # the 90 Hz tone is gone, the 3 Hz one stays
    assert np.std(low.data[200:-200] - sig.data[200:-200]) == pytest.approx(0.3 / 2**0.5, rel=0.1)


@pytest.mark.parametrize("kind", ["resample", "detrend", "smooth", "Lowpass"])
def test_filter_refuses_what_is_not_a_filter(sig, kind):
    with pytest.raises(ProcessingError, match=rf"unknown kind '{kind}'; expected one of lowpass"):
        sig.filter(kind, cutoff=30.0)


BAD = [
    ("smooth", {"cutoff": 3.0}, "unknown step 'smooth'"),
    ("lowpass", {"cutof": 3.0}, "unknown parameter(s) cutof"),
    ("lowpass", {}, "missing parameter(s) cutoff"),
    ("lowpass", {"cutoff": "fast"}, "expected a number"),
    ("lowpass", {"cutoff": 3.0, "order": 2.5}, "integer from 1 to 12"),
    ("lowpass", {"cutoff": -3.0}, "must be > 0 Hz"),
    ("bandpass", {"low": 40.0, "high": 1.0}, "expected low < high"),
    ("resample", {"fs": 0.0}, "must be > 0 Hz"),
]


@pytest.mark.parametrize(("step", "params", "text"), BAD, ids=lambda v: str(v))
def test_bad_steps_raise_the_chains_error(sig, step, params, text):
    with pytest.raises(ProcessingError) as method:
        sig.apply(step, **params)
    with pytest.raises(ProcessingError) as chain:
        validate_chain([{"step": step, **params}])
    assert text in str(method.value)
    # the same message but for where it happened: "step: ..." vs "chain step 1: ..."
    assert str(method.value).removeprefix("step") == str(chain.value).removeprefix("chain step 1")


def test_bad_step_in_a_campaign_manifest_gives_the_same_message(tmp_path, sig):
    runs = '\n[[runs]]\nid = "r1"\nspeed_kmh = 20.0\nfile = "raw/r1.txt"\n'
    chain = '\n[processing]\nchain = [{ step = "lowpass", cutof = 20.0 }]\n'
    (tmp_path / "campaign.toml").write_text(MANIFEST_HEAD + chain + runs, encoding="utf-8")
    with pytest.raises(ProcessingError) as method:
        sig.apply("lowpass", cutof=20.0)
    with pytest.raises(ManifestError) as manifest:
        validate.load_manifest(tmp_path)
    detail = str(method.value).removeprefix("step")
    assert "unknown parameter(s) cutof" in detail
    assert detail in str(manifest.value)


def test_a_step_that_cannot_run_on_this_signal(sig):
    with pytest.raises(ProcessingError, match="Nyquist") as method:
        sig.apply("lowpass", cutoff=600.0)
    with pytest.raises(ProcessingError) as chain:
        apply_chain(sig, [{"step": "lowpass", "cutoff": 600.0}])
    assert str(method.value) in str(chain.value)


@pytest.mark.parametrize("key", ["step", "signal", "name"])
def test_keywords_that_cannot_be_step_parameters(sig, key):
    """``step``, ``signal`` and ``name`` would collide with the step's name or with
    ``apply_step``'s arguments: refused as unknown parameters, never a TypeError."""
    with pytest.raises(ProcessingError, match=rf"step \(lowpass\): unknown parameter\(s\) {key}"):
        sig.apply("lowpass", cutoff=30.0, **{key: "x"})
    assert not any(key in (*s.required, *s.optional) for s in CHAIN_STEPS.values())


def test_apply_without_a_registered_applier(sig, monkeypatch):
    monkeypatch.setattr(signal_module, "_APPLIER", {})
    with pytest.raises(ValidateError, match=r"channel 'acc'.*import validate\.chain"):
        sig.apply("lowpass", cutoff=30.0)
    with pytest.raises(ValidateError, match="no processing steps are registered"):
        sig.filter("lowpass", cutoff=30.0)


def test_the_applier_is_the_chains_apply_step():
    assert signal_module._APPLIER["apply"] is apply_step


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )


@pytest.mark.slow
def test_registration_happens_when_the_chain_is_imported():
    """In a fresh interpreter: validate.signal alone has no steps; importing validate.chain,
    or taking Signal from the package root, registers them."""
    done = _run(
        """
        import numpy as np
        from validate.errors import ValidateError
        from validate.signal import Signal

        s = Signal(data=np.zeros(100), fs=100.0, name="x")
        try:
            s.apply("detrend")
        except ValidateError as exc:
            print("refused:", exc)
        import validate.chain

        print("applied:", s.apply("detrend").history[-1].name)
        """
    )
    assert done.returncode == 0, done.stderr
    assert "refused: signal: channel 'x': cannot apply step 'detrend'" in done.stdout
    assert "applied: detrend" in done.stdout
    done = _run(
        """
        import sys
        import validate

        assert "validate.chain" not in sys.modules
        s = validate.Signal(data=[0.0, 1.0, 2.0, 3.0], fs=100.0)
        print("applied:", s.apply("detrend").history[-1].name)
        """
    )
    assert done.returncode == 0, done.stderr
    assert "applied: detrend" in done.stdout
