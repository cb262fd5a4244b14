"""A measured or user-given road profile (distance vs height) and its CSV reader."""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from validate.errors import FormatError, ModelError
from validate.limits import HEIGHT_M, LENGTH_M, MAX_SAMPLES
from validate.model.params import Parameter
from validate.model.road import Road

__all__ = ["PROFILE_FILE", "RoadProfile"]

PROFILE_FILE = Parameter(name="file", quantity="profile file", kind="file")
"""The one manifest key of a profile road: the CSV file, inside the campaign folder."""


@dataclass(frozen=True, eq=False)
class RoadProfile(Road):
    """A measured or user-given profile: heights at distances, linearly interpolated.

    Parameters
    ----------
    distance : array_like
        Distances along the road, m, strictly increasing by at least ``LENGTH_M.lo`` (0.1 mm),
        within ``±LENGTH_M.hi`` (10 km) (:data:`validate.limits.LENGTH_M`).
    height : array_like
        Heights at those distances, m, ``|h| <= HEIGHT_M.hi`` (10 m).
    source : str
        Where the profile came from (a file path), for messages.

    Notes
    -----
    The displacement is taken relative to the height at distance 0 (where the simulation
    starts at rest): ``r = h(x) − h(0)`` for ``x ≥ 0`` and 0 before. Beyond the last point
    the last height is held.
    """

    distance: np.ndarray
    height: np.ndarray
    source: str = ""
    _h0: float = field(init=False, repr=False, default=0.0)

    def __post_init__(self) -> None:
        d = np.asarray(self.distance, dtype=float).ravel()
        h = np.asarray(self.height, dtype=float).ravel()
        where = f" in {self.source}" if self.source else ""
        if d.size != h.size or d.size < 2:
            msg = (
                f"road profile{where} needs at least 2 points with one height per distance, "
                f"got {d.size} distances and {h.size} heights"
            )
            raise ModelError(msg)
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(h))):
            msg = f"road profile{where} holds NaN or infinite values; give finite numbers"
            raise ModelError(msg)
        bad = np.flatnonzero(np.diff(d) <= 0.0)
        if bad.size:
            i = int(bad[0])
            msg = (
                f"road profile{where}: distances must increase strictly, but point {i + 2} "
                f"({d[i + 1]!r} m) follows {d[i]!r} m"
            )
            raise ModelError(msg)
        if d[-1] <= 0.0:
            msg = f"road profile{where} ends at {d[-1]!r} m; it must reach past distance 0"
            raise ModelError(msg)
        _check_limits(d, h, where)
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "height", h)
        object.__setattr__(self, "_h0", float(np.interp(0.0, d, h)))

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """``(PROFILE_FILE,)``: a manifest names the file; the points are read from it."""
        return (PROFILE_FILE,)

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> RoadProfile:
        """The profile read from ``values["file"]`` (a path) by :meth:`from_csv`."""
        return cls.from_csv(values[PROFILE_FILE.name])

    @classmethod
    def describe(cls) -> str:
        return (
            "A measured or given profile: heights h_i at distances x_i read from the profile "
            "file (CSV of distance, height), linear between points and taken relative to the "
            "height at distance 0, r(t) = h(Vt) − h(0) at speed V; the last height is held "
            "after the last point."
        )

    @classmethod
    def from_csv(cls, path: str | Path) -> RoadProfile:
        """Read a two-column profile file: distance (m), height (m).

        Parameters
        ----------
        path : str or Path
            Text file with one ``distance, height`` pair per line, separated by a comma,
            semicolon, tab or spaces. An optional header line (not numeric), blank lines and
            lines starting with ``#`` are skipped. A header naming ``mm`` for a column
            (``height_mm``, ``height [mm]``) scales that column to metres.

        Returns
        -------
        RoadProfile

        Raises
        ------
        FormatError
            If the file cannot be read or a line does not hold two numbers (the message
            names the file and line).
        ModelError
            If distances do not increase strictly (file and line named) or there are fewer
            than two points.
        """
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8-sig")
        except (OSError, UnicodeDecodeError) as exc:
            msg = f"{p}: cannot read road profile: {exc}"
            raise FormatError(msg) from exc
        rows: list[tuple[float, float]] = []
        lines: list[int] = []
        scale = [1.0, 1.0]
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            parts = _split(line)
            try:
                vals = [float(v) for v in parts]
            except ValueError:
                if not rows and not lines:
                    scale = _header_scale(parts)
                    lines.append(0)
                    continue
                msg = f"{p}, line {lineno}: expected two numbers (distance, height), got {raw!r}"
                raise FormatError(msg) from None
            if len(vals) != 2:
                msg = (
                    f"{p}, line {lineno}: expected 2 columns (distance, height), "
                    f"got {len(vals)}: {raw!r}"
                )
                raise FormatError(msg)
            if not all(math.isfinite(v) for v in vals):
                msg = f"{p}, line {lineno}: values must be finite, got {raw!r}"
                raise FormatError(msg)
            if rows and vals[0] * scale[0] <= rows[-1][0]:
                msg = (
                    f"{p}, line {lineno}: distance {vals[0]!r} does not increase "
                    f"(previous {rows[-1][0] / scale[0]!r}); distances must increase strictly"
                )
                raise ModelError(msg)
            rows.append((vals[0] * scale[0], vals[1] * scale[1]))
            lines.append(lineno)
        if len(rows) < 2:
            msg = (
                f"{p}: a road profile needs at least 2 (distance, height) lines, found {len(rows)}"
            )
            raise ModelError(msg)
        arr = np.array(rows)
        return cls(distance=arr[:, 0], height=arr[:, 1], source=str(p))

    @property
    def extent(self) -> float:
        return float(self.distance[-1])

    @property
    def end_height(self) -> float:
        return float(self.height[-1]) - self._h0

    @property
    def max_step_length(self) -> float:
        d = self.distance[self.distance >= 0.0]
        steps = np.diff(np.concatenate([[0.0], d]))
        steps = steps[steps > 0]
        return float(steps.min()) if steps.size else float(self.distance[-1])

    @property
    def resolve_length(self) -> None:
        return None

    @property
    def breakpoints(self) -> tuple[float, ...]:
        inner = self.distance[(self.distance > 0.0)]
        return (0.0, *(float(v) for v in inner))

    def elevation(self, x: np.ndarray) -> np.ndarray:
        """Road displacement (m) relative to distance 0 at distances ``x`` (m)."""
        x = np.asarray(x, dtype=float)
        h = np.interp(x, self.distance, self.height) - self._h0
        return np.where(x < 0.0, 0.0, h)

    def slope(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        g = np.diff(self.height) / np.diff(self.distance)
        i = np.searchsorted(self.distance, x, side="right") - 1
        ok = (i >= 0) & (i < g.size) & (x >= 0.0)
        return np.where(ok, g[np.clip(i, 0, g.size - 1)], 0.0)


def _check_limits(d: np.ndarray, h: np.ndarray, where: str) -> None:
    """Distances, spacing and heights within :mod:`validate.limits` (sorted ``d``)."""
    if d.size > MAX_SAMPLES:  # pragma: no cover - the arrays exist already
        msg = f"road profile{where}: {d.size} points, above the limit of {MAX_SAMPLES}"
        raise ModelError(msg)
    far = float(max(abs(d[0]), abs(d[-1])))
    if far > LENGTH_M.hi:
        msg = (
            f"road profile{where}: distance {far:g} m is beyond the limit of {LENGTH_M.hi:g} m "
            "(distances in mm? name the column 'distance [mm]')"
        )
        raise ModelError(msg)
    steps = np.diff(d)
    i = int(np.argmin(steps))
    if steps[i] < LENGTH_M.lo:
        msg = (
            f"road profile{where}: points {i + 1} and {i + 2} are {steps[i]:g} m apart, "
            f"closer than the limit of {LENGTH_M.lo:g} m"
        )
        raise ModelError(msg)
    j = int(np.argmax(np.abs(h)))
    if abs(h[j]) > HEIGHT_M.hi:
        msg = (
            f"road profile{where}: point {j + 1} has height {h[j]:g} m, beyond the limit of "
            f"±{HEIGHT_M.hi:g} m (heights in mm? name the column 'height [mm]')"
        )
        raise ModelError(msg)


def _split(line: str) -> list[str]:
    if ";" in line:
        return [s.strip() for s in line.split(";")]
    if "," in line:
        return next(csv.reader([line]))
    return line.split()


def _header_scale(parts: list[str]) -> list[float]:
    scale = [1.0, 1.0]
    for i, name in enumerate(parts[:2]):
        if re.search(r"(^|[^a-z])mm([^a-z]|$)", name.lower()):
            scale[i] = 1e-3
    return scale
