"""A manifest as a worker process receives it: its path, its quarter car and its graph's values.

A worker of ``--jobs`` (or of a Dask cluster) reloads the manifest from its file and puts back
the values the caller compares with (the manifest's own, or fitted ones from
``calibrated.toml``), so that its results equal those of the caller.
"""

from __future__ import annotations

from dataclasses import replace

from validate.campaign.manifest import Manifest, load_manifest
from validate.model import QuarterCarParams

__all__ = ["Portable", "portable", "rebuilt", "with_vehicle"]

Portable = tuple[str, dict[str, float], dict[str, float] | None]
"""(manifest path, ``[vehicle]`` values, bond-graph parameters or None): picklable."""


def with_vehicle(manifest: Manifest, vehicle: dict[str, float]) -> Manifest:
    """``manifest`` with the quarter car of ``vehicle`` (its five parameters; other keys such
    as ``wheelbase`` are ignored)."""
    if manifest.quarter_car is None:  # a [model] bond_graph campaign without [vehicle]
        return manifest
    params = {k: float(vehicle[k]) for k in manifest.vehicle}
    return replace(manifest, vehicle=params, quarter_car=QuarterCarParams(**params))


def portable(manifest: Manifest) -> Portable:
    """What a worker needs to rebuild ``manifest`` (:func:`rebuilt`)."""
    graph = manifest.model.graph
    return (
        str(manifest.path),
        dict(manifest.vehicle),
        None if graph is None else graph.set_parameters,
    )


def rebuilt(
    path: str, vehicle: dict[str, float], graph_parameters: dict[str, float] | None
) -> Manifest:
    """The manifest at ``path`` with ``vehicle`` as its quarter car and ``graph_parameters``
    as its bond graph's.

    Loaded afresh at each call, never cached: a Dask worker outlives a command, and the
    manifest or a file it names (a road profile, a bond graph) may have changed since.
    """
    manifest = with_vehicle(load_manifest(path), vehicle)
    graph = manifest.model.graph
    if graph is not None and graph_parameters is not None:
        model = replace(manifest.model, graph=graph.with_parameters(graph_parameters))
        manifest = replace(manifest, model=model)
    return manifest
