"""The reader keys of a ``[[runs]]`` entry and of ``validate inspect`` / ``validate events``:
how to read a real, imperfect recording.

``time_column``, ``time_format``, ``unit``, ``units``, ``axes`` (with ``channel =
"vertical"``), ``resample``, ``max_gap``, ``start``, ``end``, ``speed_channel``,
``speed_unit``: :class:`~validate.io.reader_keys.ReaderKeys` holds and checks them (declared
in :mod:`validate.io.reader_keys`, one place for the manifest, the command line and
:func:`validate.read`; re-exported here); :func:`parse_run_keys` reads them from a
``[[runs]]`` table, :func:`keys_from_flags` from the command line;
:mod:`validate.campaign.recording` applies them.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from validate.campaign._checks import build, fail
from validate.errors import FormatError
from validate.io.reader_keys import (
    DEFAULT_MAX_GAP,
    NO_KEYS,
    READER_KEYS,
    VERTICAL,
    ReaderKeys,
    reader_keys,
)

__all__ = [
    "DEFAULT_MAX_GAP",
    "KEY_IN_MESSAGE",
    "NO_KEYS",
    "READER_KEYS",
    "VERTICAL",
    "ReaderKeys",
    "as_flags",
    "keys_from_flags",
    "parse_run_keys",
]


def keys_from_flags(
    *, units: str | None, axes: str | None, max_gap: float | None, **keys: Any
) -> ReaderKeys:
    """The reader keys given as command-line flags: ``units`` as ``NAME=UNIT,NAME=UNIT``,
    ``axes`` as ``X,Y,Z``, the others as the keys themselves (None: not given).

    Raises
    ------
    FormatError
        For ``units`` or ``axes`` not in that form, or a value :class:`ReaderKeys` refuses
        (with the message of :func:`reader_keys`; :func:`as_flags` spells it as typed).
    """
    pairs = []
    for item in (units or "").split(","):
        if not item.strip():
            continue
        name, sep, unit = item.partition("=")
        if not sep or not name.strip() or not unit.strip():
            msg = f"--units {units!r}: expected NAME=UNIT,NAME=UNIT (e.g. gFx=g,speed=m/s)"
            raise FormatError(msg)
        pairs.append((name.strip(), unit.strip()))
    names = None
    if axes is not None:
        names = tuple(a.strip() for a in axes.split(","))
        if len(names) != 3:
            msg = f"--axes {axes!r}: expected three names X,Y,Z"
            raise FormatError(msg)
    return reader_keys(units=dict(pairs), axes=names, max_gap=max_gap, **keys)


KEY_IN_MESSAGE = re.compile(
    r"(?<![\w-])("
    + "|".join(sorted((*READER_KEYS, "unit"), key=len, reverse=True))  # units before unit
    + r")(?=\s(?:must|needs|names|is|cannot|\(|')|$)"
)
"""A reader key named in a :class:`ReaderKeys` message (``start must be ...``, ``end (4 s)
must be after start (8 s)``): the command line spells it as its flag (``--start``)."""


def as_flags(message: str) -> str:
    """``message`` with each reader key it names spelled as its flag (:data:`KEY_IN_MESSAGE`)."""
    return KEY_IN_MESSAGE.sub(lambda m: "--" + m.group(1).replace("_", "-"), message)


def parse_run_keys(path: Path, where: str, entry: dict[str, Any]) -> ReaderKeys:
    """The reader keys of a ``[[runs]]`` table (checked types and values).

    Raises
    ------
    ManifestError
        Naming the manifest, the run and the key; also when ``axes`` is given and
        ``channel`` is not ``"vertical"``.
    """
    if "axes" in entry and entry.get("channel") != VERTICAL:
        channel = entry.get("channel")
        raise fail(
            path,
            where,
            f"axes build the channel {VERTICAL!r}: set channel = {VERTICAL!r}"
            + (f" (found {channel!r})" if channel is not None else ""),
        )
    if "units" in entry and not isinstance(entry["units"], dict):
        raise fail(path, where, 'units must be a table, e.g. units = { gFx = "g" }')
    given = {key: entry[key] for key in (*READER_KEYS, "unit") if key in entry}
    keys: ReaderKeys = build(path, where, reader_keys, given)
    return keys
