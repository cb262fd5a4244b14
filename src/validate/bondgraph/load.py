"""Load a bond graph: from a file, from TOML text or a mapping, or one of the built-in models.

The built-in models are bond-graph files shipped with the package
(``validate/bondgraph/models/*.toml``), named ``builtin:NAME``:

- ``quarter-car``: the seed thesis' Figure 4.6 (the file of issue 14);
- ``quarter-car-unilateral``: the same with the wheel's weight and a tire that only pushes;
- ``full-car``: Figure 4.7, the 7-DOF car (bounce, pitch, roll through TF lever arms, four
  corners with actuator sources set to zero, front and rear anti-roll bars).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from validate.bondgraph.graph import BondGraph, compile_graph
from validate.bondgraph.parse import parse_document, parse_text
from validate.errors import ModelError
from validate.io.raw_bytes import file_kind
from validate.limits import MAX_MODEL_BYTES

__all__ = [
    "BUILTIN_MODELS",
    "BUILTIN_PREFIX",
    "builtin_bond_graph",
    "load_bond_graph",
    "parse_bond_graph",
]

BUILTIN_PREFIX = "builtin:"

BUILTIN_MODELS: Mapping[str, str] = {
    "quarter-car": "quarter_car.toml",
    "quarter-car-unilateral": "quarter_car_unilateral.toml",
    "full-car": "full_car.toml",
}
"""Built-in model names and their files in ``validate/bondgraph/models``."""


def parse_bond_graph(
    text_or_mapping: str | Mapping[str, Any],
    *,
    source: str = "<string>",
    parameters: Mapping[str, Any] | None = None,
) -> BondGraph:
    """Build a :class:`BondGraph` from TOML text or an already parsed mapping.

    Parameters
    ----------
    text_or_mapping : str or mapping
        The file's content.
    source : str
        What error messages call it.
    parameters : mapping, optional
        Values replacing ``[parameters]`` entries of the same name.

    Returns
    -------
    BondGraph

    Raises
    ------
    ModelError
        One line, starting with ``source``, for anything the format refuses (see
        :mod:`validate.bondgraph.parse`), a causal conflict or derivative causality.
    """
    if isinstance(text_or_mapping, str):
        document: Mapping[str, Any] = parse_text(text_or_mapping, source)
    else:
        document = text_or_mapping
    default = Path(source).stem if not source.startswith("<") else "bond-graph"
    spec = parse_document(document, source=source, default_name=default, parameters=parameters)
    return compile_graph(spec)


def builtin_bond_graph(name: str, parameters: Mapping[str, Any] | None = None) -> BondGraph:
    """Load the built-in model ``name`` (``quarter-car``, ``quarter-car-unilateral``,
    ``full-car``), optionally with parameters replaced."""
    file = BUILTIN_MODELS.get(name)
    if file is None:
        msg = f"unknown built-in model {name!r}; built-in models: {', '.join(BUILTIN_MODELS)}"
        raise ModelError(msg)
    return parse_bond_graph(
        builtin_document(name), source=f"{BUILTIN_PREFIX}{name}", parameters=parameters
    )


@cache
def builtin_document(name: str) -> Mapping[str, Any]:
    """The parsed TOML of the built-in model ``name``, read once (the parser only reads it)."""
    file = BUILTIN_MODELS[name]
    text = resources.files("validate.bondgraph").joinpath("models", file).read_text("utf-8")
    return parse_text(text, f"{BUILTIN_PREFIX}{name}")


def load_bond_graph(path: str | Path, parameters: Mapping[str, Any] | None = None) -> BondGraph:
    """Load a bond-graph file (or ``builtin:NAME``).

    Parameters
    ----------
    path : str or Path
        The TOML file, or ``builtin:quarter-car`` etc.
    parameters : mapping, optional
        Values replacing ``[parameters]`` entries of the same name (an unknown name is an
        error).

    Returns
    -------
    BondGraph

    Raises
    ------
    ModelError
        If the file cannot be read or is refused; the message starts with the file's path.
    """
    if isinstance(path, str) and path.startswith(BUILTIN_PREFIX):
        return builtin_bond_graph(path.removeprefix(BUILTIN_PREFIX), parameters)
    file = Path(path)
    kind = file_kind(file)
    if kind != "file":  # a FIFO blocked the read for ever, a device filled the memory
        what = "no such bond-graph file"
        if kind != "missing":
            what = f"the bond-graph file is a {kind}, not a file"
        msg = f"{file}: {what}"
        raise ModelError(msg)
    if file.stat().st_size > MAX_MODEL_BYTES:
        msg = (
            f"{file}: {file.stat().st_size} bytes, above the limit of {MAX_MODEL_BYTES} for a "
            "bond-graph file"
        )
        raise ModelError(msg)
    try:
        text = file.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        msg = f"{file}: not a UTF-8 text file ({exc.reason} at byte {exc.start})"
        raise ModelError(msg) from None
    except OSError as exc:
        msg = f"{file}: cannot read the bond-graph file: {exc.strerror or exc}"
        raise ModelError(msg) from None
    return parse_bond_graph(text, source=str(file), parameters=parameters)
