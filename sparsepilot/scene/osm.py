"""OpenStreetMap building data: fetched with osmnx, or read from a local extract.

Both ways end in the same raw table, :class:`RawBuildings`: one row per OSM way or
relation tagged ``building`` or ``building:part``, with its tags and its polygon in
WGS84 longitude/latitude. Local files (``.osm``, ``.osm.bz2``, ``.osm.pbf``) are read with
pyosmium in three passes (relations, ways, nodes), so files in any element order work
(ways before nodes included); rings are assembled here, not by libosmium, so that
self-intersecting rings reach the cleaning step and get repaired instead of being lost.
"""

from __future__ import annotations

import bz2
import json
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.ops import polygonize, unary_union

from ..errors import NoBuildingsError, OSMFileError, OSMUnavailableError
from ..frame import LocalFrame

__all__ = [
    "OSM_SUFFIXES",
    "OSM_DIR_ENV",
    "RawBuildings",
    "raw_buildings_from_file",
    "raw_buildings_from_osmnx",
    "raw_buildings_from_gdf",
    "osm_file_for_city",
]

#: File suffixes a local OSM extract may have, in lookup order.
OSM_SUFFIXES = (".osm.pbf", ".osm", ".osm.bz2")
#: Environment variable naming a directory of extracts named ``<city>.<suffix>``.
OSM_DIR_ENV = "SPARSEPILOT_OSM_DIR"

_BUILDING_KEYS = ("building", "building:part")
# Overpass/osmnx columns that are not OSM tags.
_NON_TAG_COLUMNS = {
    "geometry",
    "nodes",
    "ways",
    "members",
    "element",
    "id",
    "element_type",
    "osmid",
}


@dataclass(frozen=True)
class RawBuildings:
    """Building and building-part polygons as OSM holds them, before any cleaning.

    Attributes
    ----------
    osm_type
        ``"way"`` or ``"relation"`` per row.
    osm_id
        OSM element id per row.
    tags
        One dict of OSM tags per row.
    geometry
        Polygon or MultiPolygon per row, WGS84 (lon, lat) [deg]; ``None`` where the
        rings could not be assembled.
    source
        Where the data came from (a file path with its hash, or an Overpass query).
    counts
        What the reader saw and dropped (unclosed rings, missing nodes, ...).
    """

    osm_type: tuple[str, ...]
    osm_id: tuple[int, ...]
    tags: tuple[dict[str, str], ...]
    geometry: tuple[Polygon | MultiPolygon | None, ...]
    source: dict[str, Any] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.osm_id)

    @property
    def extent(self) -> tuple[float, float, float, float] | None:
        """``(lon_min, lat_min, lon_max, lat_max)`` of the assembled geometry [deg]."""
        geoms = [g for g in self.geometry if g is not None]
        if not geoms:
            return None
        lon_min, lat_min, lon_max, lat_max = (
            float(v) for v in shapely.total_bounds(np.array(geoms, dtype=object))
        )
        return lon_min, lat_min, lon_max, lat_max

    def to_frame(self) -> pd.DataFrame:
        """The table as written to ``buildings_raw.parquet`` (geometry as WKB)."""
        wkb = [None if g is None else shapely.to_wkb(g, output_dimension=2) for g in self.geometry]
        return pd.DataFrame(
            {
                "osm_type": list(self.osm_type),
                "osm_id": np.asarray(self.osm_id, dtype=np.int64),
                "tags": [json.dumps(t, sort_keys=True, ensure_ascii=False) for t in self.tags],
                "geometry": wkb,
            }
        )

    @classmethod
    def from_frame(
        cls,
        frame: pd.DataFrame,
        source: dict[str, Any] | None = None,
        counts: dict[str, int] | None = None,
    ) -> RawBuildings:
        geoms = tuple(None if b is None else shapely.from_wkb(b) for b in frame["geometry"])
        return cls(
            osm_type=tuple(frame["osm_type"]),
            osm_id=tuple(int(i) for i in frame["osm_id"]),
            tags=tuple(json.loads(t) for t in frame["tags"]),
            geometry=geoms,
            source=dict(source or {}),
            counts=dict(counts or {}),
        )

    def coverage_of(self, frame: LocalFrame, half_size_m: float) -> float:
        """Share of the square region ``[-h, h]^2`` (local ENU) that the data's extent covers."""
        extent = self.extent
        if extent is None:
            return 0.0
        box = shapely.box(*frame.bounds_to_local(extent))
        region = shapely.box(-half_size_m, -half_size_m, half_size_m, half_size_m)
        return float(box.intersection(region).area / region.area)


def _is_building(tags: dict[str, str]) -> bool:
    return any(tags.get(k, "no") != "no" for k in _BUILDING_KEYS)


#: osmium's marker of a node without coordinates (``Location.x`` when undefined).
_UNDEFINED_COORDINATE = 2**31 - 1
_AGAIN = "download or export the extract again, or pass another --osm-file"


def _apply(path: Path, entity: Any) -> Iterable[Any]:
    """The file's objects of one kind; every error osmium raises reading it becomes an
    :class:`OSMFileError`. Only osmium runs inside the ``try`` (the caller's loop body
    does not), so no error of ours is relabelled."""
    import osmium

    try:
        yield from osmium.FileProcessor(str(path), entity)
    except osmium.InvalidLocationError as exc:
        # A coordinate that is no number, or beyond osmium's fixed-point range (|x| > 214).
        at = _located(path, rf"""\b(lat|lon)\s*=\s*["'][^"']*{re.escape(_quoted(exc))}["']""")
        raise OSMFileError(
            f"OSM file {str(path)!r} has a node with an unreadable coordinate ({exc}{at}); "
            f"coordinates are decimal degrees, latitude in -90..90 and longitude in "
            f"-180..180. Fix or delete that node; otherwise {_AGAIN}."
        ) from exc
    except ValueError as exc:
        # pyosmium's attribute parsers: "illegal id: 'x1'", "illegal version: 'x'",
        # "can not parse timestamp: 'yesterday'", ...
        value = _quoted(exc)
        at = _located(path, rf"""=\s*["']{re.escape(value)}["']""") if value else ""
        raise OSMFileError(
            f"OSM file {str(path)!r} has an element with an invalid attribute ({exc}{at}); "
            f"ids, versions, changesets and uids are whole numbers, timestamps ISO 8601. "
            f"Fix that element; otherwise {_AGAIN}."
        ) from exc
    except (RuntimeError, OSError) as exc:
        # libosmium's xml_error, pbf_error, bzip2_error, io_error, format_version_error.
        raise OSMFileError(
            f"OSM file {str(path)!r} cannot be read ({exc}): "
            f"{_what_is_wrong(path, str(exc))}; {_AGAIN}."
        ) from exc


def _what_is_wrong(path: Path, message: str) -> str:
    if path.name.endswith(".osm.pbf"):
        return "it is truncated, corrupted or not an OSM PBF file"
    if "bzip2" in message:
        return "it is truncated or not a bzip2 file"
    if "version" in message:
        return "it is not OSM XML version 0.6"
    if path.name.endswith(".osm.bz2"):
        return "its content is truncated or not OSM XML"
    return "it is truncated or not OSM XML"


def _quoted(exc: Exception) -> str:
    """The value osmium quotes at the end of its message (``...: 'abc'``), or ''."""
    match = re.search(r"'(.*)'\s*$", str(exc))
    return match.group(1) if match else ""


def _located(path: Path, pattern: str, *, element: bool = True) -> str:
    """``", node 12 at line 3"``: where the first line matching ``pattern`` is, in an XML
    extract (plain or bz2); ``element`` names the element that line opens, if any.

    Only for error messages: reads the file again; '' for PBF files or if nothing matches.
    """
    if path.name.endswith(".osm.pbf"):
        return ""
    regex = re.compile(pattern)
    opener = bz2.open if path.name.endswith(".bz2") else open
    try:
        with opener(path, "rt", encoding="utf-8", errors="replace") as lines:
            for number, line in enumerate(lines, start=1):
                if regex.search(line):
                    opened = (
                        re.search(
                            r"""<(node|way|relation)\s[^>]*?\bid\s*=\s*["']"""
                            r"""([^"']*)""",
                            line,
                        )
                        if element
                        else None
                    )
                    name = f", {opened.group(1)} {opened.group(2)}" if opened else ""
                    return f"{name} at line {number}"
    except (OSError, EOFError, ValueError):  # a bz2 stream that is itself broken
        pass
    return ""


def _ring_polygons(lines: list[LineString]) -> list[Polygon]:
    return [p for p in polygonize(lines) if p.area > 0]


def raw_buildings_from_file(path: str | Path) -> RawBuildings:
    """Read the buildings of a local OSM extract.

    Parameters
    ----------
    path
        An ``.osm``, ``.osm.bz2`` or ``.osm.pbf`` file.

    Raises
    ------
    OSMFileError
        If the file is missing, empty, malformed or truncated, not of its suffix's format,
        has a coordinate or attribute that is no valid value (a latitude of 500 or 95, an
        id ``abc``), or its buildings' nodes are all missing. Whatever osmium raises
        reading it becomes one; the message names the file, what is wrong (with the line,
        for XML) and the fix.
    NoBuildingsError
        If it holds no building.
    """
    import osmium

    path = Path(path)
    if path.is_dir():
        raise OSMFileError(
            f"OSM file {str(path)!r} is a directory; pass the extract file "
            f"itself (.osm, .osm.bz2 or .osm.pbf)."
        )
    if not path.is_file():
        raise OSMFileError(f"OSM file {str(path)!r} does not exist; check the path.")
    if not any(path.name.endswith(s) for s in OSM_SUFFIXES):
        raise OSMFileError(
            f"OSM file {str(path)!r} has an unknown suffix; expected one of "
            f"{', '.join(OSM_SUFFIXES)}."
        )
    if path.stat().st_size == 0:
        raise OSMFileError(f"OSM file {str(path)!r} is empty; download it again.")

    # Pass 1: building relations and the ways they use.
    relations: dict[int, tuple[dict[str, str], list[tuple[int, str]]]] = {}
    member_ways: set[int] = set()
    skipped_building_relations = 0
    for rel in _apply(path, osmium.osm.RELATION):
        tags = dict(rel.tags)
        if not _is_building(tags):
            continue
        if tags.get("type") != "multipolygon":
            # type=building relations group an outline and its parts; those ways carry
            # their own building/building:part tags and are read as ways.
            skipped_building_relations += 1
            continue
        members = [(m.ref, m.role) for m in rel.members if m.type == "w"]
        relations[rel.id] = (tags, members)
        member_ways.update(ref for ref, _ in members)

    # Pass 2: building ways and relation members, with their node ids.
    ways: dict[int, tuple[dict[str, str] | None, list[int]]] = {}
    for way in _apply(path, osmium.osm.WAY):
        tags = dict(way.tags)
        building = _is_building(tags)
        if building or way.id in member_ways:
            ways[way.id] = (tags if building else None, [n.ref for n in way.nodes])
    needed = {ref for _, refs in ways.values() for ref in refs}

    # Pass 3: locations of the nodes those ways use.
    nodes: dict[int, tuple[float, float]] = {}
    for node in _apply(path, osmium.osm.NODE):
        if node.id not in needed:
            continue
        loc = node.location
        if loc.valid():
            nodes[node.id] = (loc.lon, loc.lat)
        elif loc.x != _UNDEFINED_COORDINATE or loc.y != _UNDEFINED_COORDINATE:
            # Well-formed but out of range (e.g. lat 95): as wrong as lat="500.0", which
            # osmium itself refuses; a node without coordinates counts as missing.
            at = _located(path, rf"""<node\s[^>]*?\bid\s*=\s*["']{node.id}["']""", element=False)
            raise OSMFileError(
                f"OSM file {str(path)!r} has node {node.id}{at} with latitude "
                f"{loc.lat_without_check():.7f} and longitude {loc.lon_without_check():.7f}, "
                f"outside -90..90 / -180..180 degrees. Fix or delete that node; otherwise "
                f"{_AGAIN}."
            )

    counts = {
        "unclosed_rings": 0,
        "missing_nodes": 0,
        "unassembled_relations": 0,
        "skipped_type_building_relations": skipped_building_relations,
    }

    def line(refs: list[int]) -> LineString | None:
        coords = [nodes[r] for r in refs if r in nodes]
        if len(coords) < len(refs):
            counts["missing_nodes"] += 1
            return None
        return LineString(coords) if len(coords) >= 2 else None

    osm_type: list[str] = []
    osm_id: list[int] = []
    tag_list: list[dict[str, str]] = []
    geometry: list[Polygon | MultiPolygon | None] = []
    for wid in sorted(ways):
        way_tags, refs = ways[wid]
        if way_tags is None:
            continue
        geom = None
        if len(refs) >= 4 and refs[0] == refs[-1]:
            ring = line(refs)
            if ring is not None:
                # Not polygonize: a self-intersecting ring must survive to be repaired.
                geom = Polygon(ring.coords)
        else:
            counts["unclosed_rings"] += 1
        osm_type.append("way")
        osm_id.append(wid)
        tag_list.append(way_tags)
        geometry.append(geom)
    for rid in sorted(relations):
        tags, members = relations[rid]
        lines: dict[str, list[LineString]] = {"outer": [], "inner": []}
        for ref, role in members:
            if ref in ways and (seg := line(ways[ref][1])) is not None:
                lines["inner" if role == "inner" else "outer"].append(seg)
        outers = _ring_polygons(lines["outer"])
        geom = None
        if outers:
            geom = unary_union(outers)
            inners = _ring_polygons(lines["inner"])
            if inners:
                geom = geom.difference(unary_union(inners))
        else:
            counts["unassembled_relations"] += 1
        osm_type.append("relation")
        osm_id.append(rid)
        tag_list.append(tags)
        geometry.append(geom)

    if osm_id and all(g is None for g in geometry) and counts["missing_nodes"]:
        raise OSMFileError(
            f"OSM file {str(path)!r} has {len(osm_id)} buildings but none of them can be "
            f"drawn: their ways use {len(needed) - len(nodes)} nodes that are not in the file; "
            f"export the extract with the nodes of its ways (osmium extract --strategy "
            f"complete_ways, or Overpass 'out body; >; out skel qt;'), or pass another "
            f"--osm-file."
        )
    if not osm_id:
        raise NoBuildingsError(
            f"OSM file {str(path)!r} holds no element tagged building or "
            f"building:part; pick an extract that contains buildings."
        )
    from ..artifacts import sha256_file

    source = {
        "kind": "file",
        "path": str(path.resolve()),
        "sha256": sha256_file(path),
        "reader": f"pyosmium {_pyosmium_version()}",
    }
    return RawBuildings(
        tuple(osm_type), tuple(osm_id), tuple(tag_list), tuple(geometry), source, counts
    )


def _pyosmium_version() -> str:
    from importlib.metadata import version

    return version("osmium")


def raw_buildings_from_gdf(gdf: Any, source: dict[str, Any]) -> RawBuildings:
    """Convert an osmnx features GeoDataFrame (index ``(element, id)``) to RawBuildings.

    Points (building nodes) and lines (unclosed ways) carry no footprint: dropped, counted.
    """
    counts = {"dropped_non_polygons": 0}
    osm_type: list[str] = []
    osm_id: list[int] = []
    tags: list[dict[str, str]] = []
    geometry: list[Polygon | MultiPolygon | None] = []
    tag_columns = [c for c in gdf.columns if c not in _NON_TAG_COLUMNS]
    rows = gdf[tag_columns].to_dict("records")
    for (element, eid), row, geom in zip(gdf.index, rows, gdf.geometry):
        if not isinstance(geom, (Polygon, MultiPolygon)):
            counts["dropped_non_polygons"] += 1
            continue
        osm_type.append(str(element))
        osm_id.append(int(eid))
        tags.append({k: str(v) for k, v in row.items() if isinstance(v, str) or pd.notna(v)})
        geometry.append(geom)
    order = sorted(range(len(osm_id)), key=lambda i: (osm_type[i] != "way", osm_id[i]))
    return RawBuildings(
        tuple(osm_type[i] for i in order),
        tuple(osm_id[i] for i in order),
        tuple(tags[i] for i in order),
        tuple(geometry[i] for i in order),
        source,
        counts,
    )


def raw_buildings_from_osmnx(
    lat: float, lon: float, dist_m: float, overpass_date: str | None = None
) -> RawBuildings:
    """Download building features around a point with osmnx (Overpass).

    Parameters
    ----------
    lat, lon
        Centre [deg], WGS84.
    dist_m
        Half side of the square fetched [m].
    overpass_date
        Optional ISO 8601 timestamp: query the OSM database as it was then, so that a
        query is reproducible.

    Raises
    ------
    OSMUnavailableError
        If Overpass cannot be reached.
    """
    import osmnx as ox

    tags: dict[str, bool | str | list[str]] = {k: True for k in _BUILDING_KEYS}
    query = {"center": [lat, lon], "dist_m": dist_m, "tags": tags, "overpass_date": overpass_date}
    saved = ox.settings.overpass_settings
    if overpass_date:
        ox.settings.overpass_settings = saved + f'[date:"{overpass_date}"]'
    try:
        gdf = ox.features_from_point((lat, lon), tags=tags, dist=dist_m)
    except ox._errors.InsufficientResponseError as exc:
        raise NoBuildingsError(
            f"Overpass returned no building around ({lat}, {lon}) within "
            f"{dist_m} m; check the centre."
        ) from exc
    except OSError as exc:  # requests' ConnectionError and timeouts are OSErrors
        raise OSMUnavailableError(
            f"cannot reach Overpass ({type(exc).__name__}: {exc}). Either connect to the "
            f"internet, or give a local extract: --osm-file PATH (.osm, .osm.bz2, .osm.pbf) "
            f"or a directory of <city>.<ext> files in ${OSM_DIR_ENV}."
        ) from exc
    finally:
        ox.settings.overpass_settings = saved
    source = {
        "kind": "overpass",
        "query": query,
        "osmnx_version": ox.__version__,
        "overpass_url": ox.settings.overpass_url,
        "downloaded": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
    return raw_buildings_from_gdf(gdf, source)


def osm_file_for_city(city: str, directory: str | Path | None = None) -> Path | None:
    """The extract ``<directory>/<city>.<suffix>``, or None (also when ``directory`` is).

    The CLI passes ``$SPARSEPILOT_OSM_DIR`` as ``directory``; library code reads no
    environment.
    """
    if directory is None:
        return None
    for suffix in OSM_SUFFIXES:
        candidate = Path(directory) / f"{city}{suffix}"
        if candidate.is_file():
            return candidate
    return None
