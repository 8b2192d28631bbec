"""The city registry (``pipeline/cities.yaml``) and user-defined places.

A :class:`Place` is everything the scene stage needs to know about an area: its centre,
the default building height, and the base-station sites. The registry's seven cities
are places; ``--center`` / ``--bbox`` with ``--name`` make new ones.

The region of a ``--bbox`` place is a square centred on the box's centre. Its half side
is half the box's larger side (in the local metric frame), rounded up to the next whole
multiple of the radio-map cell (``radio.cell_size_m``) by :func:`snap_region`: the region
covers the whole box, and its radio-map grid has a whole number of cells a side (an
even number: the centre, the frame's origin, lies on a cell corner). ``sparsepilot
scenes build`` / ``scenes fetch`` snap with the cell size of their parameters.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from contextlib import suppress
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from .config import pipeline_file as _pipeline_file
from .errors import CityError, SparsePilotError
from .frame import LocalFrame

__all__ = [
    "BSSite",
    "SceneSource",
    "Place",
    "load_registry",
    "default_registry_path",
    "place_from_registry",
    "custom_place",
    "check_name",
    "snap_half_size",
    "snap_region",
    "display_names",
    "city_label",
]

_SAFE_NAME = re.compile(r"^[a-z0-9][a-z0-9_-]{0,63}$")


@dataclass(frozen=True)
class BSSite:
    """A base-station site: where it stands [m], local ENU; its height comes from the scene."""

    name: str
    x_m: float
    y_m: float
    ref: str = ""


@dataclass(frozen=True)
class SceneSource:
    """Where an existing Sionna/Mitsuba scene of the place is found."""

    folder: str  # folder under the scene directory
    xml: str  # scene XML inside that folder
    origin: str  # provenance, for the manifest


@dataclass(frozen=True)
class Place:
    """An area to build a scene of.

    Attributes
    ----------
    name
        Safe file name (lower case, digits, ``_`` and ``-``).
    center
        ``(lat, lon)`` [deg], WGS84; the origin of the local ENU frame.
    default_building_height_m
        [m], for buildings without height information.
    base_stations
        Fixed sites; empty means "choose them on the scene" (custom places).
    region_half_size_m
        Half side of the square region [m], or None for ``scene.region_half_size_m``.
        A ``--bbox`` place has one; :func:`snap_region` rounds it to whole radio cells.
    """

    name: str
    display_name: str
    area: str
    center: tuple[float, float]
    default_building_height_m: float
    base_stations: tuple[BSSite, ...] = ()
    scene: SceneSource | None = None
    region_half_size_m: float | None = None


#: Slack [cells] below which a half-size counts as a whole number of cells: a box whose
#: half side is 385.0000001 m is 77 cells of 5 m, not 78.
_SNAP_SLACK_CELLS = 1e-6


def snap_half_size(half_size_m: float, cell_size_m: float) -> float:
    """``half_size_m`` rounded up to the next whole multiple of ``cell_size_m`` [m].

    A region ``[-h, h]^2`` with such an ``h`` is tiled by ``2 h / c`` whole cells; at
    least one cell a side is kept, so the result is never below ``cell_size_m``.
    """
    if not (cell_size_m > 0 and math.isfinite(cell_size_m)):
        raise CityError(
            f"radio.cell_size_m = {cell_size_m} m must be a positive number of "
            f"metres to round a region to whole cells."
        )
    if not (half_size_m > 0 and math.isfinite(half_size_m)):
        raise CityError(f"a region half-size of {half_size_m} m must be positive.")
    cells = max(1, math.ceil(half_size_m / cell_size_m - _SNAP_SLACK_CELLS))
    return float(round(cells * cell_size_m, 9))


def snap_region(place: Place, cell_size_m: float) -> Place:
    """``place`` with its own region (a ``--bbox`` place's) rounded up to whole radio cells
    of ``cell_size_m`` (:func:`snap_half_size`); a place without one (registry cities,
    ``--center`` places: ``scene.region_half_size_m``) is returned as it is."""
    if place.region_half_size_m is None:
        return place
    return replace(place, region_half_size_m=snap_half_size(place.region_half_size_m, cell_size_m))


def check_name(name: str) -> str:
    """Return ``name`` if it is a safe file name, else raise CityError."""
    if not isinstance(name, str) or not _SAFE_NAME.match(name):
        raise CityError(
            f"place name {name!r} is not a safe file name: use 1-64 lower-case "
            f"letters, digits, '_' or '-', starting with a letter or digit "
            f"(e.g. 'boston-downtown')."
        )
    return name


def _check_center(lat: float, lon: float, where: str) -> tuple[float, float]:
    if not (-85 <= lat <= 85 and -180 <= lon <= 180):
        raise CityError(
            f"{where}: centre ({lat}, {lon}) is not a valid (lat, lon) in degrees; "
            f"give latitude first, e.g. --center 42.354,-71.085."
        )
    return float(lat), float(lon)


def default_registry_path() -> Path:
    return _pipeline_file("cities.yaml")


def _place_from_entry(name: str, entry: Mapping[str, Any]) -> Place:
    try:
        lat, lon = entry["center"]
        sites = tuple(
            BSSite(str(s["name"]), float(s["x_m"]), float(s["y_m"]), str(s.get("ref", "")))
            for s in entry.get("base_stations", [])
        )
        scene = SceneSource(**entry["scene"]) if entry.get("scene") else None
        return Place(
            name=check_name(name),
            display_name=str(entry["display_name"]),
            area=str(entry.get("area", "")),
            center=_check_center(lat, lon, name),
            default_building_height_m=float(entry["default_building_height_m"]),
            base_stations=sites,
            scene=scene,
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, CityError):
            raise
        raise CityError(
            f"city registry entry {name!r} is malformed ({exc!r}); see the "
            f"header of pipeline/cities.yaml for the fields."
        ) from exc


def load_registry(path: str | Path | None = None) -> dict[str, Place]:
    """The registry's places by name, in file order."""
    path = Path(path) if path is not None else default_registry_path()
    if not path.is_file():
        raise CityError(f"city registry {str(path)!r} does not exist.")
    data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    return {name: _place_from_entry(name, entry) for name, entry in data.items()}


def place_from_registry(name: str, registry: Mapping[str, Place]) -> Place:
    """The registry's place ``name``; an unknown name lists the known ones."""
    if name not in registry:
        raise CityError(
            f"unknown city {name!r}; known cities: {', '.join(registry)}. "
            f"To build another place use --name NAME with --center LAT,LON or "
            f"--bbox SOUTH,WEST,NORTH,EAST."
        )
    return registry[name]


def custom_place(
    name: str,
    *,
    center: tuple[float, float] | None = None,
    bbox: tuple[float, float, float, float] | None = None,
    default_building_height_m: float,
    cell_size_m: float | None = None,
) -> Place:
    """A place outside the registry, from a centre or a (south, west, north, east) box.

    A box sets both the centre and the region: a square centred on the box's centre
    whose half side is half the box's larger side, rounded up to the next whole multiple
    of ``cell_size_m`` (the radio-map cell, ``radio.cell_size_m``) where that is given
    (:func:`snap_region`; the CLI always gives it). A centre alone leaves the region to
    ``scene.region_half_size_m``. Base stations are chosen on the scene (see
    :func:`sparsepilot.scene.sites.auto_bs_sites`).
    """
    check_name(name)
    if (center is None) == (bbox is None):
        raise CityError(
            f"place {name!r}: give exactly one of --center LAT,LON or --bbox SOUTH,WEST,NORTH,EAST."
        )
    half = None
    if bbox is not None:
        south, west, north, east = bbox
        if not (south < north and west < east):
            raise CityError(
                f"place {name!r}: --bbox {bbox} must be SOUTH,WEST,NORTH,EAST "
                f"with south < north and west < east."
            )
        center = ((south + north) / 2, (west + east) / 2)
        xmin, ymin, xmax, ymax = LocalFrame(*center).bounds_to_local((west, south, east, north))
        half = max(xmax - xmin, ymax - ymin) / 2
    assert center is not None  # given, or set from the bbox: exactly one was given
    lat, lon = _check_center(*center, name)
    place = Place(
        name=name,
        display_name=name,
        area="user-defined",
        center=(lat, lon),
        default_building_height_m=default_building_height_m,
        region_half_size_m=half,
    )
    return place if cell_size_m is None else snap_region(place, cell_size_m)


@functools.cache
def display_names() -> dict[str, str]:
    """The registry's display name of each city, in registry order (empty where the
    registry cannot be read: labels then fall back to the keys)."""
    with suppress(SparsePilotError, OSError, KeyError, TypeError, yaml.YAMLError):
        return {name: place.display_name for name, place in load_registry().items()}
    return {}


def city_label(city: str) -> str:
    """The registry's display name of a city (its key, title-cased, for other places)."""
    return display_names().get(city, city.replace("_", " ").title())
