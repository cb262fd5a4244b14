"""The three ways in to the reader keys (a ``[[runs]]`` table, the command line's flags,
``validate.read``'s keyword arguments) accept and refuse the same values, with a clear error.

Was: each entry point checked the types itself; ``validate.read(resample=10**400)`` leaked an
``OverflowError``, and ``resample = -5`` was refused in a manifest but taken by
``validate.read`` and ``validate inspect --resample -5`` (the range check took |value|).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validate.campaign.run_keys import keys_from_flags, parse_run_keys
from validate.errors import FormatError, ManifestError
from validate.io.reader_keys import reader_keys

NUMERIC = ("resample", "max_gap", "start", "end")
MANIFEST = Path("campaign.toml")

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, -5, 10**400, -(10**400), True, False, 1e9, 200, 1e-4]),
    st.text(max_size=5),
    st.none(),
)


def _python(key: str, value: object) -> object:
    try:
        return reader_keys(**{key: value})
    except FormatError as exc:
        return ("refused", str(exc))


def _manifest(key: str, value: object) -> object:
    try:
        return parse_run_keys(MANIFEST, "[[runs]] #1", {key: value})
    except ManifestError as exc:
        return ("refused", str(exc))


def _flags(key: str, value: float) -> object:
    flags: dict[str, object] = {"units": None, "axes": None, "max_gap": None}
    flags[key] = value
    try:
        return keys_from_flags(**flags)  # type: ignore[arg-type]
    except FormatError as exc:
        return ("refused", str(exc))


@settings(max_examples=150, deadline=None)
@given(key=st.sampled_from(NUMERIC), value=values)
def test_the_manifest_and_the_python_api_agree_on_every_value(key, value):
    if value is None:  # a key left out of a table is not given
        return
    python, manifest = _python(key, value), _manifest(key, value)
    if isinstance(python, tuple):
        assert isinstance(manifest, tuple), (key, value, manifest)
        assert python[1] in manifest[1]  # the same problem, the manifest's place in front
        assert manifest[1].startswith("campaign.toml: [[runs]] #1: ")
        assert "\n" not in python[1] and key in python[1]
    else:
        assert manifest == python, (key, value)
        assert math.isfinite(getattr(python, key))


@settings(max_examples=100, deadline=None)
@given(key=st.sampled_from(NUMERIC), value=st.floats(allow_nan=True, allow_infinity=True))
def test_the_command_line_and_the_python_api_agree_on_every_number(key, value):
    assert _flags(key, value) == _python(key, value)


@pytest.mark.parametrize("key", NUMERIC)
def test_values_every_entry_point_refuses(key):
    for value in (-5.0, math.nan, math.inf, 10**400, True, "3"):
        refused = _python(key, value)
        assert isinstance(refused, tuple), (key, value)
        assert refused[1].startswith(key), refused
