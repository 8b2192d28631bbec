"""What the stages and the environment build from the parameters and a scene: the
solver, the radio grid, the transmitters and the UAV-map provider.

Positions are in the local frame (:mod:`sparsepilot.frame`: east, north, up [m], origin
at the city's centre). A grid covers ``[-half_size_m, half_size_m]`` in x and y with
cells of ``radio.cell_size_m`` at ``radio.rx_height_m``; its maps are ``[n_y, n_x]``.
"""

from __future__ import annotations

from ..config import RadioParams
from ..errors import RadioMapError
from .cache import RadioMapCache
from .engines import solver_for
from .geometry import SceneGeometry
from .grid import RadioGrid
from .transmitter import Transmitter
from .uav import UAVMapProvider

__all__ = [
    "solver_for",
    "grid_for",
    "scene_grid",
    "bs_transmitters",
    "uav_transmitter",
    "uav_provider",
]


def grid_for(half_size_m: float, radio: RadioParams) -> RadioGrid:
    """The radio grid over ``[-half_size_m, half_size_m]^2`` [m] at ``radio``'s cell size
    and receiver height."""
    return RadioGrid(half_size_m, radio.cell_size_m, radio.rx_height_m)


def scene_grid(scene, radio: RadioParams) -> RadioGrid:
    """The radio grid over a scene's region; an error names the scene. A ``--bbox`` scene
    built with this ``radio.cell_size_m`` always has one
    (:func:`sparsepilot.cities.snap_region`)."""
    try:
        return grid_for(scene.half_size_m, radio)
    except RadioMapError as exc:
        raise RadioMapError(f"scene {scene.name!r}: {exc}") from None


def bs_transmitters(scene, radio: RadioParams) -> list[Transmitter]:
    """The scene's base stations as transmitters, at ``radio``'s power and antenna."""
    return [
        Transmitter(
            bs.name,
            bs.position,
            "bs",
            radio.tx_power_dbm,
            radio.antenna_pattern,
            radio.polarization,
        )
        for bs in scene.base_stations
    ]


def uav_transmitter(
    position: tuple[float, float, float], radio: RadioParams, name: str = "uav"
) -> Transmitter:
    """A UAV transmitter at ``position`` [m], at ``radio``'s power and antenna."""
    x, y, z = position
    return Transmitter(
        name,
        (float(x), float(y), float(z)),
        "uav",
        radio.tx_power_dbm,
        radio.antenna_pattern,
        radio.polarization,
    )


def uav_provider(
    geometry: SceneGeometry,
    grid: RadioGrid,
    radio: RadioParams,
    fidelity: str,
    cache: RadioMapCache | None,
    seed: int = 0,
    engine: str = "embree",
) -> UAVMapProvider:
    """The UAV maps of a scene on the lattice of ``radio.uav_lattice_*``."""
    return UAVMapProvider(
        solver_for(engine, radio, fidelity),
        geometry,
        grid,
        uav_transmitter((0.0, 0.0, 100.0), radio),
        cache,
        radio.uav_lattice_xy_m,
        radio.uav_lattice_z_m,
        seed=seed,
    )
