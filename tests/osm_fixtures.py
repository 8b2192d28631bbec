"""Tiny OSM extracts written by the tests themselves (no network, no shared data).

Geometry is described in local metres (east, north) around a centre and converted to
WGS84 with the exact inverse of :class:`sparsepilot.scene.frame.LocalFrame`, so areas
computed back in that frame match the metres given here (up to the 1e-7 deg precision of
OSM coordinates, about 1 cm).

Example
-------
>>> osm = OSMBuilder()
>>> wid = osm.rect(0, 0, 20, 10, {"building": "yes", "height": "12"})
>>> path = osm.write(tmp_path / "one.osm.pbf")
"""

from __future__ import annotations

import bz2
import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

from pyproj import Transformer

from sparsepilot.scene.frame import LocalFrame

__all__ = ["LAT0", "LON0", "OSMBuilder", "rect_coords"]

LAT0 = 35.0
LON0 = -80.0

XY = tuple[float, float]


def rect_coords(x0: float, y0: float, x1: float, y1: float) -> list[XY]:
    """Corners of an axis-aligned rectangle, counter-clockwise, not repeated."""
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


@dataclass
class OSMBuilder:
    """Collects nodes, ways and multipolygon relations; writes .osm, .osm.bz2, .osm.pbf.

    Nodes are shared by coordinate: two ways through the same (x, y) use the same node,
    as in real OSM data where a building part shares its corners with its outline.
    """

    lat0: float = LAT0
    lon0: float = LON0
    nodes: dict[int, tuple[float, float]] = field(default_factory=dict)  # id -> (lon, lat)
    ways: dict[int, tuple[list[int], dict[str, str]]] = field(default_factory=dict)
    relations: dict[int, tuple[list[tuple[str, int, str]], dict[str, str]]] = field(
        default_factory=dict)
    node_tags: dict[int, dict[str, str]] = field(default_factory=dict)
    _node_at: dict[tuple[float, float], int] = field(default_factory=dict, repr=False)
    _ids: itertools.count = field(default_factory=lambda: itertools.count(1), repr=False)

    def __post_init__(self) -> None:
        self.frame = LocalFrame(self.lat0, self.lon0)
        self._inverse = Transformer.from_crs(self.frame.proj4, "EPSG:4326", always_xy=True)

    # --- geometry -------------------------------------------------------------------
    def lonlat(self, x: float, y: float) -> tuple[float, float]:
        """WGS84 (lon, lat) [deg] of local (x, y) [m], rounded to OSM's 1e-7 deg."""
        lon, lat = self._inverse.transform(x, y)
        return round(float(lon), 7), round(float(lat), 7)

    def node(self, x: float, y: float, tags: dict[str, str] | None = None) -> int:
        """The node at local (x, y) [m]; a tagged node is always a new one."""
        key = (float(x), float(y))
        if tags is None and key in self._node_at:
            return self._node_at[key]
        nid = next(self._ids)
        self.nodes[nid] = self.lonlat(x, y)
        if tags is None:
            self._node_at[key] = nid
        else:
            self.node_tags[nid] = dict(tags)
        return nid

    def way(self, coords: Sequence[XY], tags: dict[str, str] | None = None, *,
            closed: bool = True) -> int:
        """A way through ``coords`` [m]; ``closed`` repeats the first node at the end."""
        refs = [self.node(x, y) for x, y in coords]
        if closed:
            refs.append(refs[0])
        wid = next(self._ids)
        self.ways[wid] = (refs, dict(tags or {}))
        return wid

    def rect(self, x0: float, y0: float, x1: float, y1: float,
             tags: dict[str, str] | None = None) -> int:
        """A closed rectangular way."""
        return self.way(rect_coords(x0, y0, x1, y1), tags)

    def relation(self, members: Sequence[tuple[str, int, str]],
                 tags: dict[str, str] | None = None) -> int:
        """A relation of ``(type, ref, role)`` members, type ``"node"``/``"way"``/``"relation"``."""
        rid = next(self._ids)
        self.relations[rid] = (list(members), dict(tags or {}))
        return rid

    def multipolygon(self, outers: Iterable[Sequence[XY]], inners: Iterable[Sequence[XY]] = (),
                     tags: dict[str, str] | None = None) -> int:
        """A ``type=multipolygon`` relation; each ring is one untagged closed member way."""
        members = [("way", self.way(r), "outer") for r in outers]
        members += [("way", self.way(r), "inner") for r in inners]
        return self.relation(members, {"type": "multipolygon", **(tags or {})})

    def lonlat_extent(self) -> tuple[float, float, float, float]:
        """``(lon_min, lat_min, lon_max, lat_max)`` [deg] of all nodes written."""
        lon = [c[0] for c in self.nodes.values()]
        lat = [c[1] for c in self.nodes.values()]
        return min(lon), min(lat), max(lon), max(lat)

    # --- writing --------------------------------------------------------------------
    def xml(self, *, ways_first: bool = False) -> str:
        """OSM XML 0.6; ``ways_first`` puts ways before nodes, like an Overpass export."""
        def tag_lines(tags: dict[str, str]) -> list[str]:
            return [f"    <tag k={quoteattr(k)} v={quoteattr(v)}/>" for k, v in tags.items()]

        node_xml: list[str] = []
        for nid, (lon, lat) in self.nodes.items():
            head = f'  <node id="{nid}" version="1" lat="{lat:.7f}" lon="{lon:.7f}"'
            tags = self.node_tags.get(nid)
            if tags:
                node_xml += [head + ">", *tag_lines(tags), "  </node>"]
            else:
                node_xml.append(head + "/>")
        way_xml: list[str] = []
        for wid, (refs, tags) in self.ways.items():
            way_xml.append(f'  <way id="{wid}" version="1">')
            way_xml += [f'    <nd ref="{r}"/>' for r in refs]
            way_xml += [*tag_lines(tags), "  </way>"]
        rel_xml: list[str] = []
        for rid, (members, tags) in self.relations.items():
            rel_xml.append(f'  <relation id="{rid}" version="1">')
            rel_xml += [f'    <member type="{t}" ref="{r}" role="{role}"/>'
                        for t, r, role in members]
            rel_xml += [*tag_lines(tags), "  </relation>"]
        body = (way_xml + node_xml if ways_first else node_xml + way_xml) + rel_xml
        return "\n".join(["<?xml version='1.0' encoding='UTF-8'?>",
                          '<osm version="0.6" generator="sparsepilot-tests">', *body,
                          "</osm>", ""])

    def write(self, path: str | Path, *, ways_first: bool = False) -> Path:
        """Write ``path``; the format follows its suffix (.osm, .osm.bz2, .osm.pbf)."""
        path = Path(path)
        text = self.xml(ways_first=ways_first)
        if path.name.endswith(".osm.bz2"):
            path.write_bytes(bz2.compress(text.encode("utf-8")))
        elif path.name.endswith(".osm.pbf"):
            xml_path = path.with_name(path.name[: -len(".pbf")] + ".src.osm")
            xml_path.write_text(text, encoding="utf-8")
            to_pbf(xml_path, path)
        else:
            path.write_text(text, encoding="utf-8")
        return path


def to_pbf(xml_path: Path, pbf_path: Path) -> Path:
    """Convert an OSM XML file to PBF with pyosmium, keeping the element order."""
    import osmium

    if pbf_path.exists():
        pbf_path.unlink()  # SimpleWriter refuses to overwrite
    writer = osmium.SimpleWriter(str(pbf_path))
    try:
        for obj in osmium.FileProcessor(str(xml_path)):
            writer.add(obj)
    finally:
        writer.close()
    return pbf_path
