"""The layer contract of ../shared/DESIGN.md, enforced: imports point down the list, never up;
only report/ imports jinja2 and matplotlib; nothing below the CLI imports the package root.

The check reads every module's imports with :mod:`ast` (function-level imports included, so a
lazy upward import is caught as well)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "validate"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("cli", "__main__"),
    ("report",),
    # workers: the fork server of --jobs; fork_server_first, fork_server: its first and last
    # preloads (standard library only)
    ("campaign", "workers", "fork_server_first", "fork_server"),
    (
        "metric_table",
        "metrics",
        "iso18571",
        "dtw_kernel",
        "alignment",
        "repeated",
        "modes",
        "propagation",
    ),
    ("events", "axle"),
    ("comfort", "chain", "spectra", "sensor"),
    (
        "processing",
        "irregular",  # irregular time stamps: gaps, resampling (pure arrays)
        "orientation",  # a tilted 3-axis sensor: the gravity direction (pure arrays)
        "speed_track",  # a speed channel kept beside a record (pure arrays)
    ),
    ("model",),  # the vehicle models, compiled from the built-in bond graphs
    ("bondgraph",),
    ("system",),  # StateSpace and the DynamicModel protocol, below every model
    ("io",),
    ("signal",),
    ("errors", "units", "limits", "threads", "_version"),
)
"""Top to bottom, as DESIGN.md lists them: a module may import its own layer's and lower ones."""

ONLY_IN = {"jinja2": "report", "markupsafe": "report", "matplotlib": "report"}
"""Third-party packages that only one layer may import."""


def layer(module: str) -> int:
    """Index in :data:`LAYERS` of a module path relative to the package (``"campaign.store"``)."""
    top = module.split(".")[0]
    for index, names in enumerate(LAYERS):
        if top in names:
            return index
    msg = f"module {module!r} is in no layer of the contract: add it to LAYERS (and DESIGN.md)"
    raise AssertionError(msg)


def imports(source: str) -> list[str]:
    """Every module name imported anywhere in ``source`` (relative imports are not used)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.module == "validate":
                found += [f"validate.{alias.name}" for alias in node.names]
            else:
                found.append(node.module)
    return found


def violations(module: str, source: str) -> list[str]:
    """What ``module`` (relative to the package) imports against the contract."""
    own = layer(module)
    problems = []
    for name in imports(source):
        root = name.split(".")[0]
        if root in ONLY_IN and module.split(".")[0] != ONLY_IN[root]:
            problems.append(f"{module} imports {name} (only {ONLY_IN[root]}/ may)")
        if root != "validate":
            continue
        target = name.removeprefix("validate").removeprefix(".")
        if not target or target in ("__version__",):
            if own > 0:
                problems.append(f"{module} imports the package root ({name})")
            continue
        if layer(target) < own:
            problems.append(f"{module} imports {name}, a layer above it")
    return problems


def modules() -> list[tuple[str, Path]]:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts == ("__init__",):
            continue  # the package root re-exports from every layer
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found.append((".".join(parts), path))
    return found


@pytest.mark.parametrize(("module", "path"), modules(), ids=lambda v: str(v))
def test_imports_point_down(module, path):
    assert violations(module, path.read_text(encoding="utf-8")) == []


@pytest.mark.parametrize(
    ("module", "source", "problem"),
    [
        ("model.simulate", "from validate.campaign import ingest", "a layer above"),
        ("io.nvgate", "def f():\n    import validate.report.render\n", "a layer above"),
        ("campaign.compare", "import matplotlib.pyplot as plt", "only report/"),
        ("processing", "import validate", "package root"),
        ("metrics", "from validate import cli", "a layer above"),
    ],
)
def test_the_check_catches_an_upward_import(module, source, problem):
    """The contract test above can fail: each of these sources breaks it."""
    found = violations(module, source)
    assert found and problem in found[0]


def test_every_module_is_in_a_layer():
    for module, _ in modules():
        layer(module)
