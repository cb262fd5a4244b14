"""validate: check a suspension model against road measurements."""

from __future__ import annotations

from validate._version import __version__
from validate.errors import ValidateError
from validate.io import read
from validate.signal import Signal, Step

__all__ = ["Signal", "Step", "ValidateError", "__version__", "read"]
