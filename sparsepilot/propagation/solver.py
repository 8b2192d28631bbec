"""The engine contract: :class:`RadioSolver`, and what every engine shares.

An engine is a callable ``solver(geometry, tx, grid, seed) -> RadioMap`` returning an
immutable result (:class:`~.radiomap.RadioMap`, path gain ``[n_y, n_x]`` over the grid
at ground-user height, local frame [m]), plus :meth:`~RadioSolver.rss_at` for receivers
anywhere and :meth:`~RadioSolver.cache_key`, what of the solver decides its maps (the
radio-map cache hashes it, and knows no engine by name). Engines are found by name in
the registry, :mod:`.engines`. Fidelity ``"paper"`` is Sionna's Monte-Carlo estimator at
``samples_per_tx``; ``"converged"`` evaluates the paths at each cell centre (each engine
says how).

This module imports no engine and not the cache: an engine reads maps through a
:class:`MapSource`, which the cache (:class:`~.cache.RadioMapCache`) is.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .geometry import SceneGeometry
from .grid import RadioGrid
from .radiomap import RadioMap
from .transmitter import Transmitter

__all__ = ["MapSource", "RadioSolver", "check_transmitter", "map_rss_at", "radio_key"]


@runtime_checkable
class RadioSolver(Protocol):
    """What an engine is to the rest of the package (the stages, the cache, the
    environment).

    Attributes
    ----------
    radio
        The radio parameters (the cache reads ``rss_clip_dbm`` from them).
    mode
        The fidelity in effect, ``"paper"`` or ``"converged"``.
    seeded
        Whether a map depends on the seed (the cache key holds it only then).
    """

    @property
    def radio(self) -> RadioParams: ...

    @property
    def mode(self) -> str: ...

    @property
    def seeded(self) -> bool: ...

    def __call__(
        self, geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid, seed: int = 0
    ) -> RadioMap:
        """The map of ``tx`` over ``grid``."""
        ...

    def rss_at(
        self,
        geometry: SceneGeometry,
        tx: Transmitter,
        points: np.ndarray,
        grid: RadioGrid,
        seed: int = 0,
        cache: MapSource | None = None,
    ) -> np.ndarray:
        """RSS [dBm] at receivers ``points`` [m, 3]; a map it reads comes from ``cache``
        (computed into it if absent) where one is given."""
        ...

    def cache_key(self) -> dict[str, Any]:
        """Everything of the solver that decides its maps, as JSON-able data: the engine
        and its version, the fidelity, the radio parameters that matter to the path
        gain, and any engine-specific setting. Must not change for a solver whose maps
        do not (existing cache entries are found by it)."""
        ...

    def with_fidelity(self, fidelity: str) -> RadioSolver: ...


class MapSource(Protocol):
    """Where an engine's :meth:`~RadioSolver.rss_at` reads a map from: the radio-map
    cache (:class:`~.cache.RadioMapCache`), or anything with its ``get``."""

    def get(
        self,
        solver: RadioSolver,
        geometry: SceneGeometry,
        tx: Transmitter,
        grid: RadioGrid,
        seed: int = 0,
    ) -> RadioMap:
        """The map of ``tx`` by ``solver``: stored, or computed (and stored)."""
        ...


def radio_key(radio: RadioParams, mode: str) -> dict[str, Any]:
    """The radio parameters that decide a map's path gain at fidelity ``mode`` (what
    :meth:`RadioSolver.cache_key` of every engine holds under ``"radio"``)."""
    key = asdict(radio)
    # Power and clipping change the RSS read from a map, not the path gain it stores.
    for name in ("fidelity", "uav_lattice_xy_m", "uav_lattice_z_m", "tx_power_dbm", "rss_clip_dbm"):
        key.pop(name)
    key.pop("samples_per_tx" if mode != "paper" else "converged_subsamples")
    return key


def map_rss_at(
    solver: RadioSolver,
    geometry: SceneGeometry,
    tx: Transmitter,
    points: np.ndarray,
    grid: RadioGrid,
    seed: int = 0,
    cache: MapSource | None = None,
) -> np.ndarray:  # [m] [dBm]
    """RSS at ``points`` read from the cell each lies in, of the solver's map of ``tx``:
    from ``cache`` (computed and stored there if absent), or computed where no cache is
    given."""
    radio_map = (
        cache.get(solver, geometry, tx, grid, seed)
        if cache is not None
        else solver(geometry, tx, grid, seed)
    )
    return radio_map.rss_at(points)


def check_transmitter(geometry: SceneGeometry, tx: Transmitter, grid: RadioGrid) -> None:
    """Refuse a transmitter outside the region or inside a building."""
    x, y, z = tx.position
    h = grid.half_size_m
    if not (-h <= x <= h and -h <= y <= h) or not np.isfinite(z) or z <= 0:
        raise RadioMapError(
            f"transmitter {tx.name!r} at {tx.position} lies outside the "
            f"region x, y in [{-h:g}, {h:g}] m, z > 0; move it inside."
        )
    if geometry.indoor_mask(np.array([tx.position], float))[0]:
        raise RadioMapError(
            f"transmitter {tx.name!r} at {tx.position} is inside a building; "
            f"raise it above the roof or move it."
        )
