"""OSM building reader, heights and footprint cleaning, on tiny self-written extracts.

Every fixture is written into ``tmp_path`` by :mod:`osm_fixtures` from geometry given in
local metres around (LAT0, LON0), so expected areas are known in closed form.
"""

from __future__ import annotations

import re
import warnings

import pytest
import shapely
from osm_fixtures import LAT0, LON0, MALFORMED_OSM, OSMBuilder, row_of_boxes, write_malformed
from required import require_module

from sparsepilot.cities import Place
from sparsepilot.errors import NoBuildingsError, OSMFileError
from sparsepilot.frame import LocalFrame
from sparsepilot.scene.build import clip_raw_to_fetch_area
from sparsepilot.scene.footprints import footprints_from_raw
from sparsepilot.scene.osm import (
    OSM_DIR_ENV,
    RawBuildings,
    raw_buildings_from_file,
    raw_buildings_from_gdf,
)

#: Relative area tolerance. OSM stores coordinates to 1e-7 deg (~1 cm), which moves the
#: area of a 20 m square by at most ~0.1 %; the frame's scale error is far below that.
AREA_REL = 2e-3
#: The default height passed to footprints_from_raw: distinct from any tag value used.
DEFAULT_H = 7.5

FRAME = LocalFrame(LAT0, LON0)


@pytest.fixture(scope="module")
def scene(params):  # ``params`` (load_params()) comes from conftest.py
    return params.scene


def footprints(raw: RawBuildings, scene_params, default_height_m: float = DEFAULT_H):
    return footprints_from_raw(raw, FRAME, scene_params, default_height_m=default_height_m)


def read(osm: OSMBuilder, tmp_path, name: str = "data.osm", **kwargs) -> RawBuildings:
    return raw_buildings_from_file(osm.write(tmp_path / name, **kwargs))


def parts_of(fp, ref: str):
    return fp.parts[fp.parts["ref"] == ref]


def ref(kind: str, oid: int) -> str:
    return f"{kind}/{oid}"


# --- the fixture helper itself ------------------------------------------------------


def test_fixture_lonlat_inverts_local_frame():
    """The helper's metres round-trip through LocalFrame to OSM precision (~1 cm)."""
    osm = OSMBuilder()
    for x, y in [(0.0, 0.0), (950.0, -720.0), (-1000.0, 1000.0)]:
        back = FRAME.to_local(shapely.Point(*osm.lonlat(x, y)))
        assert back.x == pytest.approx(x, abs=0.012)
        assert back.y == pytest.approx(y, abs=0.012)


# --- simple ways, relations, parts --------------------------------------------------


def test_rectangular_way_with_height(tmp_path, scene):
    osm = OSMBuilder()
    wid = osm.rect(-10, -15, 10, 15, {"building": "yes", "height": "12 m"})
    raw = read(osm, tmp_path)
    assert raw.osm_type == ("way",) and raw.osm_id == (wid,)
    assert raw.tags == ({"building": "yes", "height": "12 m"},)

    fp = footprints(raw, scene)
    assert len(fp.parts) == 1
    row = fp.parts.iloc[0]
    assert row["ref"] == ref("way", wid) and not row["is_part"]
    assert row["area_m2"] == pytest.approx(20 * 30, rel=AREA_REL)
    assert row["footprint"].area == pytest.approx(row["area_m2"])
    assert row["height_m"] == 12.0 and row["base_m"] == 0.0
    assert row["height_source"] == "height"
    assert row["source_material"] == "osm"


def test_courtyard_multipolygon_has_one_hole(tmp_path, scene):
    osm = OSMBuilder()
    outer = [(0, 0), (40, 0), (40, 40), (0, 40)]
    inner = [(10, 10), (30, 10), (30, 30), (10, 30)]
    rid = osm.multipolygon([outer], [inner], {"building": "yes", "height": "20"})
    raw = read(osm, tmp_path)
    # Only the relation is a building; its untagged member ways are not rows.
    assert raw.osm_type == ("relation",) and raw.osm_id == (rid,)
    assert raw.tags[0] == {"type": "multipolygon", "building": "yes", "height": "20"}

    fp = footprints(raw, scene)
    assert len(fp.parts) == 1
    poly = fp.parts.iloc[0]["footprint"]
    assert poly.geom_type == "Polygon" and poly.is_valid
    assert len(poly.interiors) == 1
    assert poly.area == pytest.approx(40 * 40 - 20 * 20, rel=AREA_REL)
    assert shapely.Polygon(poly.interiors[0]).area == pytest.approx(20 * 20, rel=AREA_REL)
    assert fp.parts.iloc[0]["height_m"] == 20.0


def test_outer_ring_split_over_two_ways_is_assembled(tmp_path, scene):
    """An outer ring drawn as two open ways (common for large buildings) is joined."""
    osm = OSMBuilder()
    a = osm.way([(0, 0), (30, 0), (30, 20)], closed=False)
    b = osm.way([(30, 20), (0, 20), (0, 0)], closed=False)
    rid = osm.relation(
        [("way", a, "outer"), ("way", b, "outer")], {"type": "multipolygon", "building": "yes"}
    )
    raw = read(osm, tmp_path)
    assert raw.osm_id == (rid,)
    assert raw.counts["unassembled_relations"] == 0
    # Open member ways are not building ways: nothing is counted as an unclosed ring.
    assert raw.counts["unclosed_rings"] == 0
    fp = footprints(raw, scene)
    assert fp.parts["area_m2"].tolist() == [pytest.approx(600, rel=AREA_REL)]


def test_multipolygon_with_two_outers_is_exploded(tmp_path, scene):
    osm = OSMBuilder()
    rid = osm.multipolygon(
        [[(0, 0), (20, 0), (20, 20), (0, 20)], [(50, 0), (60, 0), (60, 30), (50, 30)]],
        [],
        {"building": "yes", "building:levels": "2"},
    )
    raw = read(osm, tmp_path)
    assert raw.geometry[0].geom_type == "MultiPolygon"

    fp = footprints(raw, scene)
    assert len(fp.parts) == 2
    assert fp.counts["exploded_multipolygons"] == 1
    assert fp.parts["ref"].tolist() == [ref("relation", rid)] * 2
    assert fp.parts["building_id"].nunique() == 1 and fp.n_buildings == 1
    assert sorted(fp.parts["area_m2"]) == [
        pytest.approx(300, rel=AREA_REL),
        pytest.approx(400, rel=AREA_REL),
    ]
    assert set(fp.parts["height_m"]) == {6.0}
    assert set(fp.parts["height_source"]) == {"levels"}


def _outline_with_two_parts(osm: OSMBuilder) -> tuple[int, int, int]:
    outline = osm.rect(0, 0, 40, 30, {"building": "yes", "height": "30"})
    tall = osm.rect(0, 0, 20, 30, {"building:part": "yes", "height": "50", "min_height": "10"})
    plain = osm.rect(20, 0, 40, 30, {"building:part": "yes"})
    return outline, tall, plain


def test_building_parts_replace_their_outline(tmp_path, scene):
    osm = OSMBuilder()
    outline, tall, plain = _outline_with_two_parts(osm)
    raw = read(osm, tmp_path)
    outline_area = FRAME.to_local(raw.geometry[raw.osm_id.index(outline)]).area

    fp = footprints(raw, scene)
    assert fp.counts["outlines_replaced_by_parts"] == 1
    # The outline leaves nothing uncovered, so only the two parts remain, as one building.
    assert sorted(fp.parts["ref"]) == sorted([ref("way", tall), ref("way", plain)])
    assert fp.parts["is_part"].all()
    assert fp.n_buildings == 1
    # No footprint counted twice: the parts tile the outline exactly.
    assert fp.parts["area_m2"].sum() == pytest.approx(outline_area, rel=1e-3)
    assert shapely.union_all(fp.polygons()).area == pytest.approx(
        fp.parts["area_m2"].sum(), rel=1e-4
    )

    t = parts_of(fp, ref("way", tall)).iloc[0]
    assert (t["base_m"], t["height_m"], t["height_source"]) == (10.0, 50.0, "height")
    p = parts_of(fp, ref("way", plain)).iloc[0]
    assert (p["base_m"], p["height_m"], p["height_source"]) == (0.0, 30.0, "parent")


def test_covered_outline_is_not_reported_outside_region(tmp_path, scene):
    osm = OSMBuilder()
    _outline_with_two_parts(osm)
    fp = footprints(read(osm, tmp_path), scene)
    assert fp.counts["outlines_replaced_by_parts"] == 1
    # Everything lies well inside the 2 km region; nothing was dropped for being outside.
    assert fp.counts.get("dropped_outside_region", 0) == 0


def test_parts_take_default_height_when_outline_has_none(tmp_path, scene):
    """A part does not inherit the outline's *default* height as if it were a tag."""
    osm = OSMBuilder()
    osm.rect(0, 0, 40, 30, {"building": "yes"})
    part = osm.rect(0, 0, 20, 30, {"building:part": "yes"})
    rest = 40 * 30 - 20 * 30
    fp = footprints(read(osm, tmp_path), scene)
    p = parts_of(fp, ref("way", part)).iloc[0]
    assert (p["height_m"], p["height_source"]) == (DEFAULT_H, "default")
    # The uncovered half of the outline stays, at the outline's height.
    remainder = fp.parts[~fp.parts["is_part"]]
    assert len(remainder) == 1
    assert remainder.iloc[0]["area_m2"] == pytest.approx(rest, rel=AREA_REL)
    assert fp.n_buildings == 1


def test_building_part_no_is_still_an_outline(tmp_path, scene):
    """``building:part=no`` means 'not a part', as the reader's own _is_building reads it."""
    osm = OSMBuilder()
    osm.rect(0, 0, 40, 30, {"building": "yes", "building:part": "no", "height": "30"})
    part = osm.rect(0, 0, 20, 30, {"building:part": "yes"})
    fp = footprints(read(osm, tmp_path), scene)
    assert fp.counts.get("outlines_replaced_by_parts", 0) == 1
    assert fp.parts["area_m2"].sum() == pytest.approx(40 * 30, rel=AREA_REL)
    p = parts_of(fp, ref("way", part)).iloc[0]
    assert (p["height_m"], p["height_source"]) == (30.0, "parent")


def test_type_building_relation_is_skipped_but_its_ways_are_read(tmp_path, scene):
    osm = OSMBuilder()
    outline, tall, plain = _outline_with_two_parts(osm)
    osm.relation(
        [("way", outline, "outline"), ("way", tall, "part"), ("way", plain, "part")],
        {"type": "building", "building": "yes"},
    )
    raw = read(osm, tmp_path)
    assert raw.counts["skipped_type_building_relations"] == 1
    assert raw.osm_type == ("way",) * 3
    assert sorted(raw.osm_id) == sorted([outline, tall, plain])


# --- heights through the whole reader -----------------------------------------------


@pytest.mark.parametrize(
    ("tags", "height", "source", "repaired"),
    [
        ({"height": "40'"}, 40 * 0.3048, "height", 0),
        ({"height": "12;15"}, 15.0, "height", 0),
        ({"building:height": "18 ft"}, 18 * 0.3048, "building:height", 0),
        ({"building:levels": "4", "roof:levels": "1"}, 15.0, "levels", 0),
        ({}, DEFAULT_H, "default", 0),
        ({"height": "abc"}, DEFAULT_H, "default", 1),
        ({"height": "abc", "building:levels": "3"}, 9.0, "levels", 1),
        ({"height": "-5"}, DEFAULT_H, "default", 1),
        ({"height": "0"}, DEFAULT_H, "default", 1),
        ({"height": "5000"}, DEFAULT_H, "default", 1),
    ],
    ids=[
        "feet",
        "semicolon-max",
        "building-height-ft",
        "levels+roof",
        "no-tags",
        "abc",
        "abc-then-levels",
        "negative",
        "zero",
        "absurd",
    ],
)
def test_height_tags(tmp_path, scene, tags, height, source, repaired):
    assert scene.level_height_m == 3.0  # the levels cases assume 3 m per level
    osm = OSMBuilder()
    osm.rect(0, 0, 20, 20, {"building": "yes", **tags})
    fp = footprints(read(osm, tmp_path), scene)
    row = fp.parts.iloc[0]
    assert row["height_m"] == pytest.approx(height, abs=1e-9)
    assert row["height_source"] == source
    assert row["base_m"] == 0.0
    assert fp.counts.get("repaired_tag_height", 0) == repaired


def test_repaired_heights_are_counted_per_building(tmp_path, scene):
    osm = OSMBuilder()
    for i, h in enumerate(["abc", "-5", "5000", "12"]):
        osm.rect(30 * i, 0, 30 * i + 20, 20, {"building": "yes", "height": h})
    fp = footprints(read(osm, tmp_path), scene)
    assert fp.counts["repaired_tag_height"] == 3
    assert fp.height_sources == {"default": 3, "height": 1}


# --- broken geometry ----------------------------------------------------------------


def test_unclosed_way_is_counted_and_dropped(tmp_path, scene):
    osm = OSMBuilder()
    good = osm.rect(0, 0, 20, 20, {"building": "yes"})
    bad = osm.way([(50, 0), (70, 0), (70, 20), (50, 20)], {"building": "yes"}, closed=False)
    raw = read(osm, tmp_path)
    assert raw.counts["unclosed_rings"] == 1
    # The reader keeps the row (so it can be reported) but without geometry.
    assert raw.geometry[raw.osm_id.index(bad)] is None
    fp = footprints(raw, scene)
    assert fp.parts["ref"].tolist() == [ref("way", good)]
    assert fp.counts["dropped_no_geometry"] == 1


def test_way_with_missing_node_is_counted_and_dropped(tmp_path, scene):
    osm = OSMBuilder()
    good = osm.rect(0, 0, 20, 20, {"building": "yes"})
    bad = osm.rect(50, 0, 70, 20, {"building": "yes"})
    del osm.nodes[osm.ways[bad][0][1]]  # a clipped extract: a node is not in the file
    raw = read(osm, tmp_path)
    assert raw.counts["missing_nodes"] == 1
    assert raw.geometry[raw.osm_id.index(bad)] is None
    fp = footprints(raw, scene)
    assert fp.parts["ref"].tolist() == [ref("way", good)]


def test_relation_with_missing_member_is_unassembled(tmp_path, scene):
    osm = OSMBuilder()
    good = osm.rect(0, 0, 20, 20, {"building": "yes"})
    rid = osm.relation([("way", 999_999, "outer")], {"type": "multipolygon", "building": "yes"})
    raw = read(osm, tmp_path)
    assert raw.counts["unassembled_relations"] == 1
    assert raw.geometry[raw.osm_id.index(rid)] is None
    assert footprints(raw, scene).parts["ref"].tolist() == [ref("way", good)]


def test_bow_tie_way_is_repaired(tmp_path, scene):
    osm = OSMBuilder()
    # A closed 20 m x 20 m "bow tie": two triangles of 100 m^2 meeting at (10, 10).
    wid = osm.way([(0, 0), (20, 20), (20, 0), (0, 20)], {"building": "yes", "height": "9"})
    raw = read(osm, tmp_path)
    # The reader keeps the invalid ring for the cleaning step instead of losing it.
    assert raw.geometry[0] is not None and not raw.geometry[0].is_valid

    fp = footprints(raw, scene)
    assert fp.counts["repaired_invalid_geometry"] >= 1
    assert len(fp.parts) == 2
    assert all(p.is_valid and p.geom_type == "Polygon" for p in fp.polygons())
    assert fp.parts["ref"].tolist() == [ref("way", wid)] * 2
    assert fp.n_buildings == 1
    assert fp.parts["area_m2"].tolist() == [pytest.approx(100, rel=AREA_REL)] * 2
    assert set(fp.parts["height_m"]) == {9.0}


def test_sliver_is_dropped(tmp_path, scene):
    osm = OSMBuilder()
    good = osm.rect(0, 0, 20, 20, {"building": "yes"})
    # 20 m^2 passes the area threshold; 0.5 m is below min_footprint_width_m.
    osm.rect(50, 0, 50.5, 40, {"building": "yes"})
    assert scene.min_footprint_width_m > 0.5 and scene.min_footprint_area_m2 < 20
    fp = footprints(read(osm, tmp_path), scene)
    assert fp.counts["dropped_slivers"] == 1
    assert fp.parts["ref"].tolist() == [ref("way", good)]


def test_nothing_left_after_cleaning_raises(tmp_path, scene):
    osm = OSMBuilder()
    osm.rect(0, 0, 0.5, 40, {"building": "yes"})
    raw = read(osm, tmp_path)
    with pytest.raises(NoBuildingsError):
        footprints(raw, scene)


def test_region_edge_clips_and_drops(tmp_path, params):
    small = params.replace("scene", region_half_size_m=200.0).scene
    assert small.region_bounds == (-200.0, -200.0, 200.0, 200.0)
    osm = OSMBuilder()
    inside = osm.rect(-20, -20, 20, 20, {"building": "yes"})
    straddling = osm.rect(180, 0, 230, 20, {"building": "yes"})  # 20 m of 50 m inside
    osm.rect(300, 0, 320, 20, {"building": "yes"})  # fully outside
    fp = footprints(read(osm, tmp_path), small)
    assert fp.counts["clipped_at_region_edge"] == 1
    assert fp.counts["dropped_outside_region"] == 1
    assert sorted(fp.parts["ref"]) == sorted([ref("way", inside), ref("way", straddling)])
    clipped = parts_of(fp, ref("way", straddling)).iloc[0]
    assert clipped["area_m2"] == pytest.approx(20 * 20, rel=AREA_REL)
    assert clipped["footprint"].bounds[2] == pytest.approx(200.0, abs=1e-3)


# --- file formats and element order -------------------------------------------------


def _mixed_city() -> OSMBuilder:
    """Ways, a courtyard, a two-outer relation and parts, all valid and closed."""
    osm = OSMBuilder()
    osm.rect(0, 0, 20, 30, {"building": "yes", "height": "12"})
    osm.multipolygon(
        [[(100, 0), (140, 0), (140, 40), (100, 40)]],
        [[(110, 10), (130, 10), (130, 30), (110, 30)]],
        {"building": "yes"},
    )
    osm.multipolygon(
        [[(200, 0), (220, 0), (220, 20), (200, 20)], [(250, 0), (270, 0), (270, 20), (250, 20)]],
        [],
        {"building": "apartments", "name": "Zwilling Höfe"},
    )
    _outline_with_two_parts(osm)
    osm.rect(-200, -100, -170, -60, {"building": "yes", "building:levels": "5"})
    return osm


def _same_raw(a: RawBuildings, b: RawBuildings, tol: float) -> None:
    assert a.osm_type == b.osm_type
    assert a.osm_id == b.osm_id
    assert a.tags == b.tags
    for ga, gb in zip(a.geometry, b.geometry):
        assert ga.normalize().equals_exact(gb.normalize(), tolerance=tol)


def test_unsorted_file_reads_like_sorted(tmp_path):
    osm = _mixed_city()
    sorted_raw = read(osm, tmp_path, "sorted.osm")
    unsorted_raw = read(osm, tmp_path, "unsorted.osm", ways_first=True)
    assert (tmp_path / "unsorted.osm").read_text().index("<way") < (
        tmp_path / "unsorted.osm"
    ).read_text().index("<node")
    _same_raw(sorted_raw, unsorted_raw, tol=0.0)
    assert sorted_raw.counts == unsorted_raw.counts


@pytest.mark.parametrize("suffix", [".osm.bz2", ".osm.pbf"])
@pytest.mark.parametrize("ways_first", [False, True], ids=["sorted", "unsorted"])
def test_compressed_formats_read_like_xml(tmp_path, suffix, ways_first):
    osm = _mixed_city()
    xml_raw = read(osm, tmp_path, "city.osm")
    other = read(osm, tmp_path, "city" + suffix, ways_first=ways_first)
    assert other.source["path"].endswith(suffix)
    assert other.source["sha256"] != xml_raw.source["sha256"]
    # Both carry 1e-7 deg fixed-point coordinates; allow one unit of rounding.
    _same_raw(xml_raw, other, tol=1.5e-7)
    assert other.counts == xml_raw.counts


def test_raw_table_round_trips_through_frame(tmp_path):
    raw = read(_mixed_city(), tmp_path)
    back = RawBuildings.from_frame(raw.to_frame(), raw.source, raw.counts)
    _same_raw(raw, back, tol=0.0)
    assert back.extent == raw.extent


# --- the osmnx path -----------------------------------------------------------------


def test_osmnx_gdf_matches_file_reader(tmp_path, scene):
    """``features_from_xml`` + ``raw_buildings_from_gdf`` gives the same elements and areas.

    osmnx turns an unclosed building way into a LineString, which
    ``raw_buildings_from_gdf`` drops, while the file reader keeps it as a row without
    geometry; so the fixture holds no unclosed way. The bow tie is kept: osmnx repairs
    it itself with make_valid, to the same two triangles.
    """
    osmnx = require_module("osmnx")
    osm = _mixed_city()
    osm.way([(500, 0), (520, 20), (520, 0), (500, 20)], {"building": "yes"})  # bow tie
    osm.node(600, 600, {"building": "yes"})  # a building mapped as a point: no footprint
    path = osm.write(tmp_path / "city.osm")

    from_file = raw_buildings_from_file(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gdf = osmnx.features_from_xml(path, tags={"building": True, "building:part": True})
    from_gdf = raw_buildings_from_gdf(gdf, source={"kind": "test", "path": str(path)})

    assert from_gdf.counts["dropped_non_polygons"] == 1
    assert from_gdf.osm_type == from_file.osm_type
    assert from_gdf.osm_id == from_file.osm_id
    assert from_gdf.tags == from_file.tags

    fp_file = footprints(from_file, scene)
    fp_gdf = footprints(from_gdf, scene)
    assert fp_gdf.parts["ref"].tolist() == fp_file.parts["ref"].tolist()
    assert fp_gdf.parts["building_id"].tolist() == fp_file.parts["building_id"].tolist()
    assert fp_gdf.parts["area_m2"].to_numpy() == pytest.approx(
        fp_file.parts["area_m2"].to_numpy(), rel=1e-6
    )
    assert fp_gdf.parts["height_m"].tolist() == fp_file.parts["height_m"].tolist()


# --- bad input ----------------------------------------------------------------------


AGAIN = "download or export the extract again, or pass another --osm-file"
#: What each malformed extract of osm_fixtures.MALFORMED_OSM must be told as: what is
#: wrong, and the fix.
BAD_FILES = {
    "missing": ("does not exist", "check the path"),
    "empty": ("is empty", "download it again"),
    "truncated-xml": ("unclosed token): it is truncated or not OSM XML", AGAIN),
    "not-xml": ("syntax error): it is truncated or not OSM XML", AGAIN),
    "binary-as-xml": ("not well-formed", AGAIN),
    "html-page": ("Unknown top-level element: html", AGAIN),
    "old-osm-version": ("it is not OSM XML version 0.6", AGAIN),
    "lat-500": (
        "a node with an unreadable coordinate (wrong format for coordinate: '500.0', "
        "node 1 at line 3)",
        "Fix or delete that node; otherwise " + AGAIN,
    ),
    "lat-95": ("node 1 at line 3 with latitude 95.0000000", "Fix or delete that node"),
    "lon-minus-181": (
        "longitude -181.0000000, outside -90..90 / -180..180",
        "Fix or delete that node",
    ),
    "lat-not-a-number": (
        "unreadable coordinate (wrong format for coordinate: 'abc', node 1",
        "Fix or delete that node",
    ),
    "lon-empty": ("wrong format for coordinate: '', node 1 at line 3", "Fix or delete that node"),
    "lat-decimal-comma": ("characters after coordinate: ',0', node 1", "decimal degrees"),
    "node-ref-not-a-number": (
        "invalid attribute (illegal id: 'abc' at line ",
        "Fix that element; otherwise " + AGAIN,
    ),
    "bad-version-attribute": ("illegal version: 'x', node 1 at line 3", "Fix that element"),
    "ways-without-nodes": (
        "40 buildings but none of them can be drawn: their ways use 160 "
        "nodes that are not in the file",
        "--strategy complete_ways",
    ),
    "truncated-pbf": ("unexpected EOF): it is truncated, corrupted or not an OSM PBF file", AGAIN),
    "corrupted-pbf": ("it is truncated, corrupted or not an OSM PBF file", AGAIN),
    "garbage-pbf": ("PBF error", AGAIN),
    "xml-named-pbf": ("not an OSM PBF file", AGAIN),
    "not-bz2": ("bzip2 error", "it is truncated or not a bzip2 file; " + AGAIN),
    "garbage-bz2": ("it is truncated or not a bzip2 file", AGAIN),
    "truncated-bz2": ("it is truncated or not a bzip2 file", AGAIN),
    "bz2-of-garbage": ("its content is truncated or not OSM XML", AGAIN),
    "bz2-of-truncated-xml": ("unclosed token): its content is truncated or not OSM XML", AGAIN),
    "bz2-lat-500": (
        "wrong format for coordinate: '500.0', node 1 at line 3",
        "Fix or delete that node",
    ),
}


def test_every_malformed_case_has_an_expected_message():
    assert set(BAD_FILES) == set(MALFORMED_OSM)


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_malformed_files_raise_one_clear_osm_file_error(tmp_path, case):
    """Whatever is wrong with the file, one OSMFileError that names it, says what is
    wrong and how to fix it: never osmium's own exception (InvalidLocationError, ...)."""
    path = write_malformed(tmp_path, case)
    with pytest.raises(OSMFileError) as info:
        raw_buildings_from_file(path)
    message = str(info.value)
    what, fix = BAD_FILES[case]
    assert f"OSM file {str(path)!r}" in message
    assert what in message
    assert fix in message
    assert "\n" not in message


def test_directory_and_unknown_suffix_raise_osm_file_error(tmp_path):
    folder = tmp_path / "a-folder.osm"
    folder.mkdir()
    with pytest.raises(OSMFileError, match="is a directory; pass the extract file itself"):
        raw_buildings_from_file(folder)
    other = row_of_boxes().write(tmp_path / "buildings.osm")
    renamed = other.rename(tmp_path / "buildings.geojson")
    with pytest.raises(OSMFileError, match="unknown suffix"):
        raw_buildings_from_file(renamed)


def test_node_without_coordinates_is_missing_not_an_error(tmp_path):
    """A node with no lat/lon at all (as in a history file) counts as missing, like a node
    outside a clipped extract; only coordinates present and wrong are errors."""
    osm = row_of_boxes(3)
    text = re.sub(r' lat="[^"]*" lon="[^"]*"', "", osm.xml(), count=1)
    path = tmp_path / "nocoords.osm"
    path.write_text(text)
    raw = raw_buildings_from_file(path)
    assert raw.counts["missing_nodes"] == 1
    assert sum(g is not None for g in raw.geometry) == 2


@pytest.mark.parametrize("case", ["lat-500", "truncated-pbf", "not-bz2"])
def test_cli_reports_a_malformed_file_in_one_line(tmp_path, case):
    from typer.testing import CliRunner

    from sparsepilot.cli import app

    path = write_malformed(tmp_path, case)
    artifacts = tmp_path / "artifacts"
    result = CliRunner().invoke(
        app,
        [
            "scenes",
            "build",
            "--name",
            "myplace",
            "--bbox",
            "34.999,-80.001,35.001,-79.999",
            "--osm-file",
            str(path),
            "--artifacts",
            str(artifacts),
        ],
        env={OSM_DIR_ENV: ""},
    )
    assert result.exit_code == 1, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and str(path) in errors[0], result.output
    assert "Traceback" not in result.output
    assert not isinstance(result.exception, OSMFileError)  # handled: a SystemExit(1)
    assert not artifacts.exists() or not any(artifacts.rglob("*.parquet"))


def test_file_without_buildings_raises_no_buildings(tmp_path):
    osm = OSMBuilder()
    osm.rect(0, 0, 20, 20, {"landuse": "grass"})
    osm.rect(30, 0, 50, 20, {"building": "no", "amenity": "parking"})
    osm.node(5, 5, {"building": "yes"})  # a point carries no footprint and is not read
    path = osm.write(tmp_path / "park.osm.pbf")
    with pytest.raises(NoBuildingsError) as info:
        raw_buildings_from_file(path)
    assert str(path) in str(info.value)


# --- coverage of the region ---------------------------------------------------------


def _place(osm: OSMBuilder, x: float, y: float) -> Place:
    lon, lat = osm.lonlat(x, y)
    return Place(
        name="test-place",
        display_name="Test",
        area="",
        center=(lat, lon),
        default_building_height_m=DEFAULT_H,
    )


def _spread_city() -> OSMBuilder:
    osm = OSMBuilder()
    for x, y in [(-150, -150), (130, -150), (-150, 130), (130, 130), (0, 0)]:
        osm.rect(x, y, x + 20, y + 20, {"building": "yes"})
    return osm


def test_region_far_from_data_raises_with_extent(tmp_path, params):
    osm = _spread_city()
    raw = read(osm, tmp_path)
    place = _place(osm, 0.0, 10_000.0)
    with pytest.raises(OSMFileError) as info:
        clip_raw_to_fetch_area(raw, place, params.scene)
    lon_min, lat_min, lon_max, lat_max = osm.lonlat_extent()
    message = str(info.value)
    assert f"lat {lat_min:.5f}..{lat_max:.5f}, lon {lon_min:.5f}..{lon_max:.5f}" in message
    assert "covers 0%" in message
    assert raw.source["path"] in message


def test_region_on_data_passes_and_drops_far_elements(tmp_path, params):
    small = params.replace("scene", region_half_size_m=200.0).scene
    osm = _spread_city()
    far = osm.rect(900, 900, 920, 920, {"building": "yes"})  # beyond region + fetch margin
    raw = read(osm, tmp_path)
    kept = clip_raw_to_fetch_area(raw, _place(osm, 0.0, 0.0), small)
    assert far not in kept.osm_id
    assert sorted(kept.osm_id) == sorted(i for i in raw.osm_id if i != far)
    assert kept.counts["outside_fetch_area"] == 1
    # The data's extent box runs from -150 m (west/south) to 920 m: it covers
    # [-150, 200]^2 of the [-200, 200]^2 region.
    assert kept.counts["region_coverage_permille"] == round(1000 * (350 / 400) ** 2)
    assert kept.source == raw.source
