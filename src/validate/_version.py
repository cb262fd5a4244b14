"""The package version, read once from the installed distribution's metadata (pyproject.toml
is the one place it is written)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]

try:
    __version__ = version("validate")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
