"""A built city's maps, read through its caches: one transmitter's map, and the BS maps
of the radio-map stage.

BS maps live in the radio-map stage's cache (``artifacts/radiomaps/<city>``), any other
transmitter's in the UAV-map memo (``artifacts/uav-maps/<city>``); positions are in the
local frame [m], maps ``[n_y, n_x]`` over the scene's grid.
"""

from __future__ import annotations

from pathlib import Path
from typing import get_args, get_type_hints

from ..artifacts import ArtifactLayout
from ..config import RadioParams
from ..scene.export import SceneArtifact, read_scene
from .cache import RadioMapCache
from .factory import bs_transmitters, grid_for, scene_grid, solver_for
from .geometry import geometry_from_scene
from .radiomap import RadioMap
from .transmitter import Transmitter

__all__ = ["FIDELITIES", "TRANSMITTER_KINDS", "radio_map_for", "bs_maps_for"]

#: The fidelities a map is computed at (``radio.fidelity``): the paper's Monte-Carlo
#: estimator, or converged.
FIDELITIES: tuple[str, ...] = get_args(get_type_hints(RadioParams)["fidelity"])
#: The kinds of transmitter :func:`radio_map_for` draws; the kind decides the antenna's
#: orientation (:mod:`.antenna`).
TRANSMITTER_KINDS = ("uav", "bs")


def radio_map_for(
    artifacts: Path,
    city: str,
    position: tuple[float, float, float],
    kind: str,
    radio: RadioParams,
    fidelity: str,
    seed: int = 0,
    engine: str = "embree",
) -> tuple[RadioMap, SceneArtifact]:
    """One transmitter's map over a built scene, through the city's cache (BS maps with
    the BS maps, any other kind with the UAV maps); and the scene."""
    layout = ArtifactLayout(artifacts)
    scene = read_scene(layout.require_scene(city))
    geometry = geometry_from_scene(scene)
    x, y, z = position
    tx = Transmitter(
        f"{kind}-show",
        (float(x), float(y), float(z)),
        kind,
        radio.tx_power_dbm,
        radio.antenna_pattern,
        radio.polarization,
    )
    cache_dir = layout.radiomaps(city) if kind == "bs" else layout.uav_maps(city)
    radio_map = RadioMapCache(cache_dir).get(
        solver_for(engine, radio, fidelity), geometry, tx, scene_grid(scene, radio), seed
    )
    return radio_map, scene


def bs_maps_for(
    layout: ArtifactLayout, city: str, scene, radio: RadioParams
) -> tuple[RadioMap, ...] | None:
    """The BS maps of ``city``'s scene under ``radio`` from the radio-map stage's cache or
    the memo, to send to a stage's tasks by value; None if some are in neither (a task
    computes those into its memo)."""
    geometry = geometry_from_scene(scene)
    grid = grid_for(scene.half_size_m, radio)
    solver = solver_for("embree", radio, radio.fidelity)
    caches = [RadioMapCache(layout.radiomaps(city)), RadioMapCache(layout.uav_maps(city))]
    maps = []
    for tx in bs_transmitters(scene, radio):
        found = next(
            (m for c in caches if (m := c.find(solver, geometry, tx, grid)) is not None), None
        )
        if found is None:
            return None
        maps.append(found)
    return tuple(maps)
