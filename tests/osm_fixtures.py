"""Tiny OSM extracts written by the tests themselves (no network, no shared data).

Geometry is described in local metres (east, north) around a centre and converted to
WGS84 with the exact inverse of :class:`sparsepilot.frame.LocalFrame`, so areas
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
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

from pyproj import Transformer

from sparsepilot.frame import LocalFrame

__all__ = [
    "LAT0",
    "LON0",
    "MALFORMED_OSM",
    "OSMBuilder",
    "rect_coords",
    "row_of_boxes",
    "write_malformed",
]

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
        default_factory=dict
    )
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

    def way(
        self, coords: Sequence[XY], tags: dict[str, str] | None = None, *, closed: bool = True
    ) -> int:
        """A way through ``coords`` [m]; ``closed`` repeats the first node at the end."""
        refs = [self.node(x, y) for x, y in coords]
        if closed:
            refs.append(refs[0])
        wid = next(self._ids)
        self.ways[wid] = (refs, dict(tags or {}))
        return wid

    def rect(
        self, x0: float, y0: float, x1: float, y1: float, tags: dict[str, str] | None = None
    ) -> int:
        """A closed rectangular way."""
        return self.way(rect_coords(x0, y0, x1, y1), tags)

    def relation(
        self, members: Sequence[tuple[str, int, str]], tags: dict[str, str] | None = None
    ) -> int:
        """A relation of ``(type, ref, role)`` members, type ``"node"``/``"way"``/``"relation"``."""
        rid = next(self._ids)
        self.relations[rid] = (list(members), dict(tags or {}))
        return rid

    def multipolygon(
        self,
        outers: Iterable[Sequence[XY]],
        inners: Iterable[Sequence[XY]] = (),
        tags: dict[str, str] | None = None,
    ) -> int:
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
            rel_xml += [
                f'    <member type="{t}" ref="{r}" role="{role}"/>' for t, r, role in members
            ]
            rel_xml += [*tag_lines(tags), "  </relation>"]
        body = (way_xml + node_xml if ways_first else node_xml + way_xml) + rel_xml
        return "\n".join(
            [
                "<?xml version='1.0' encoding='UTF-8'?>",
                '<osm version="0.6" generator="sparsepilot-tests">',
                *body,
                "</osm>",
                "",
            ]
        )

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


# --- malformed extracts ---------------------------------------------------------------


def row_of_boxes(n: int = 40) -> OSMBuilder:
    """``n`` 20 m buildings in a row: enough data that "half the file" cuts an element."""
    osm = OSMBuilder()
    for i in range(n):
        osm.rect(30 * i, 0, 30 * i + 20, 20, {"building": "yes", "height": str(10 + i)})
    return osm


def _first_node_with(xml: str, attribute: str, value: str) -> str:
    """``xml`` with the first node's ``lat``/``lon`` attribute set to ``value``."""
    return re.sub(rf'{attribute}="[^"]*"', f'{attribute}="{value}"', xml, count=1)


def _cut(data: bytes) -> bytes:
    return data[: len(data) // 2]


def _flip(data: bytes) -> bytes:
    """Bytes in the middle inverted: a corrupted block."""
    mid = len(data) // 2
    return data[:mid] + bytes(b ^ 0xFF for b in data[mid : mid + 64]) + data[mid + 64 :]


_GARBAGE = bytes(range(256)) * 16


def _text(osm: OSMBuilder) -> str:
    return osm.xml()


def _pbf(directory: Path) -> bytes:
    return row_of_boxes().write(directory / "valid.osm.pbf").read_bytes()


#: Malformed extracts by case: ``(file name, contents from (builder, directory))``.
#: Contents are ``str`` (UTF-8), ``bytes``, or ``None`` for "do not create".
MALFORMED_OSM: dict[str, tuple[str, Callable[[OSMBuilder, Path], str | bytes | None]]] = {
    # --- OSM XML
    "missing": ("nowhere.osm.pbf", lambda osm, d: None),
    "empty": ("empty.osm", lambda osm, d: b""),
    "truncated-xml": ("cut.osm", lambda osm, d: _cut(_text(osm).encode())),
    "not-xml": ("notes.osm", lambda osm, d: "these are my notes, not an extract\n"),
    "binary-as-xml": ("noise.osm", lambda osm, d: _GARBAGE),
    "html-page": ("download.osm", lambda osm, d: "<html><body>429 Too Many Requests</body></html>"),
    "old-osm-version": (
        "old.osm",
        lambda osm, d: _text(osm).replace('version="0.6"', 'version="0.5"', 1),
    ),
    "lat-500": ("lat500.osm", lambda osm, d: _first_node_with(_text(osm), "lat", "500.0")),
    "lat-95": ("lat95.osm", lambda osm, d: _first_node_with(_text(osm), "lat", "95.0")),
    "lon-minus-181": ("lon181.osm", lambda osm, d: _first_node_with(_text(osm), "lon", "-181")),
    "lat-not-a-number": ("latabc.osm", lambda osm, d: _first_node_with(_text(osm), "lat", "abc")),
    "lon-empty": ("lonempty.osm", lambda osm, d: _first_node_with(_text(osm), "lon", "")),
    "lat-decimal-comma": ("comma.osm", lambda osm, d: _first_node_with(_text(osm), "lat", "35,0")),
    "node-ref-not-a-number": (
        "ref.osm",
        lambda osm, d: re.sub(r'<nd ref="\d+"', '<nd ref="abc"', _text(osm), count=1),
    ),
    "bad-version-attribute": (
        "version.osm",
        lambda osm, d: _text(osm).replace('version="1"', 'version="x"', 1),
    ),
    "ways-without-nodes": (
        "waysonly.osm",
        lambda osm, d: re.sub(r"  <node [^\n]*\n", "", _text(osm)),
    ),
    # --- PBF
    "truncated-pbf": ("cut.osm.pbf", lambda osm, d: _cut(_pbf(d))),
    "corrupted-pbf": ("flipped.osm.pbf", lambda osm, d: _flip(_pbf(d))),
    "garbage-pbf": ("noise.osm.pbf", lambda osm, d: _GARBAGE),
    "xml-named-pbf": ("xml.osm.pbf", lambda osm, d: _text(osm)),
    # --- bz2
    "not-bz2": ("plain.osm.bz2", lambda osm, d: _text(osm)),
    "garbage-bz2": ("noise.osm.bz2", lambda osm, d: _GARBAGE),
    "truncated-bz2": ("cut.osm.bz2", lambda osm, d: _cut(bz2.compress(_text(osm).encode()))),
    "bz2-of-garbage": ("inner.osm.bz2", lambda osm, d: bz2.compress(_GARBAGE)),
    "bz2-of-truncated-xml": (
        "innercut.osm.bz2",
        lambda osm, d: bz2.compress(_cut(_text(osm).encode())),
    ),
    "bz2-lat-500": (
        "lat500.osm.bz2",
        lambda osm, d: bz2.compress(_first_node_with(_text(osm), "lat", "500.0").encode()),
    ),
}


def write_malformed(directory: str | Path, case: str) -> Path:
    """Write the malformed extract ``case`` of :data:`MALFORMED_OSM` into ``directory``."""
    directory = Path(directory)
    name, contents = MALFORMED_OSM[case]
    data = contents(row_of_boxes(), directory)
    path = directory / name
    if data is not None:
        path.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return path
