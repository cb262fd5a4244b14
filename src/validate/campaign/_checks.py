"""Checks shared by the manifest parsers: each failure names the file and the place."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any

from validate.errors import ManifestError, ValidateError
from validate.limits import Range, short_repr

__all__ = ["build", "check_keys", "fail", "inside", "number", "string", "table"]


def fail(path: Path, where: str, problem: str) -> ManifestError:
    """``ManifestError("<file>: <where>: <problem>")``."""
    return ManifestError(f"{path}: {where}: {problem}")


def check_keys(
    path: Path,
    where: str,
    mapping: dict[str, Any],
    allowed: Iterable[str],
    required: Iterable[str] = (),
) -> None:
    """Refuse keys outside ``allowed`` (naming the known ones) and missing ``required`` keys."""
    allowed = set(allowed)
    for key in mapping:
        if key not in allowed:
            known = ", ".join(sorted(allowed))
            raise fail(path, where, f"unknown key {key!r} (known keys: {known})")
    for key in required:
        if key not in mapping:
            raise fail(path, where, f"missing required key {key!r}")


def table(path: Path, where: str, value: Any) -> dict[str, Any]:
    """``value`` if it is a TOML table."""
    if not isinstance(value, dict):
        raise fail(path, where, "must be a table")
    return value


def number(
    path: Path,
    where: str,
    key: str,
    value: Any,
    *,
    positive: bool = True,
    allow_zero: bool = False,
    limit: Range | None = None,
) -> float:
    """A finite number (> 0 when ``positive``, or >= 0 with ``allow_zero``) whose magnitude
    lies in ``limit`` (one of :mod:`validate.limits`; 0 is accepted with ``allow_zero``)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fail(path, where, f"{key} must be a number, found {short_repr(value)}")
    try:
        value = float(value)
    except OverflowError:  # a TOML integer beyond the float range
        raise fail(
            path, where, f"{key} must be finite, found an integer of {len(str(value))} digits"
        ) from None
    if not math.isfinite(value):
        raise fail(path, where, f"{key} must be finite, found {value!r}")
    if positive and (value < 0 or (value == 0 and not allow_zero)):
        bound = ">= 0" if allow_zero else "> 0"
        raise fail(path, where, f"{key} must be {bound}, found {value:g}")
    if limit is not None and not (value == 0 and allow_zero) and value not in limit:
        allowed = ("0 or within " if allow_zero else "within ") + limit.text()
        raise fail(path, where, f"{key} must be {allowed}, found {value:g}")
    return value


def string(path: Path, where: str, key: str, value: Any) -> str:
    """A string."""
    if not isinstance(value, str):
        raise fail(path, where, f"{key} must be a string, found {short_repr(value)}")
    return value


def inside(path: Path, root: Path, where: str, file: str) -> Path:
    """Resolve ``file`` relative to ``root``; refuse absolute paths and paths that leave it."""
    if not file.strip():
        raise fail(path, where, "file must not be empty")
    if "\x00" in file:
        raise fail(path, where, f"file {file!r} holds a NUL character")
    if PurePosixPath(file).is_absolute() or PureWindowsPath(file).is_absolute():
        raise fail(
            path, where, f"file {file!r} is absolute; give a path inside the campaign folder"
        )
    try:
        resolved = (root / file).resolve()
    except (OSError, RuntimeError) as exc:  # a symlink loop, a name the system refuses
        raise fail(path, where, f"file {file[:80]!r} cannot be resolved ({exc})") from None
    try:
        resolved.relative_to(root.resolve())
    except ValueError:
        raise fail(path, where, f"file {file!r} leaves the campaign folder {root}") from None
    try:
        resolved.is_file()  # Path.is_file raises for a name the system refuses
    except OSError as exc:
        raise fail(path, where, f"file {file[:80]!r} cannot be used ({exc.strerror})") from None
    return resolved


def build(path: Path, where: str, factory: Callable[..., Any], kwargs: dict[str, Any]) -> Any:
    """Call ``factory(**kwargs)``; its validation errors become manifest errors."""
    try:
        return factory(**kwargs)
    except ValidateError as exc:
        raise fail(path, where, str(exc)) from None
