"""The scene commands end to end on a small OSM file the test writes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from pyproj import Transformer
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.frame import LocalFrame
from sparsepilot.scene.export import read_scene

LAT0, LON0 = 35.0, -80.0
runner = CliRunner()


def _osm_file(path: Path, boxes: list[tuple[float, float, float, float, dict]]) -> Path:
    """Write one closed way per box (x0, y0, x1, y1 [m] around the centre, tags)."""
    to_lonlat = Transformer.from_crs(LocalFrame(LAT0, LON0).proj4, "EPSG:4326", always_xy=True)
    nodes, ways = [], []
    nid = 1
    for k, (x0, y0, x1, y1, tags) in enumerate(boxes):
        refs = []
        for x, y in [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]:
            lon, lat = to_lonlat.transform(x, y)
            nodes.append(f'<node id="{nid}" lat="{lat:.9f}" lon="{lon:.9f}"/>')
            refs.append(nid)
            nid += 1
        nds = "".join(f'<nd ref="{r}"/>' for r in refs + refs[:1])
        tag_xml = "".join(f'<tag k="{k_}" v="{v}"/>' for k_, v in tags.items())
        ways.append(f'<way id="{100 + k}">{nds}{tag_xml}</way>')
    path.write_text(
        '<?xml version="1.0"?><osm version="0.6">' + "".join(nodes) + "".join(ways) + "</osm>"
    )
    return path


BOXES = [
    (-300, -200, -250, -150, {"building": "yes", "height": "30"}),
    (100, 100, 140, 160, {"building": "office", "building:levels": "10"}),
    (500, -400, 520, -380, {"building": "yes"}),
    (-50, 300, 0, 340, {"building": "yes", "height": "abc", "building:levels": "2"}),
]


def _invoke(*args: str, env: dict | None = None):
    return runner.invoke(app, list(args), env=env or {}, catch_exceptions=False)


@pytest.fixture()
def osm(tmp_path) -> Path:
    return _osm_file(tmp_path / "town.osm", BOXES)


def _build(tmp_path, osm, artifacts="art"):
    return _invoke(
        "scenes",
        "build",
        "--name",
        "town",
        "--center",
        f"{LAT0},{LON0}",
        "--osm-file",
        str(osm),
        "--artifacts",
        str(tmp_path / artifacts),
        "--default-height",
        "9",
        "--set",
        "scene.region_half_size_m=600",
    )


def test_build_writes_every_artifact(tmp_path, osm):
    result = _build(tmp_path, osm)
    assert result.exit_code == 0, result.output
    scene_dir = tmp_path / "art" / "scenes" / "town"
    for name in (
        "scene.ply",
        "scene.xml",
        "meshes/ground.ply",
        "meshes/wall.ply",
        "meshes/roof.ply",
        "buildings.parquet",
        "features.json",
        "base_stations.json",
        "preview.png",
        "manifest.json",
    ):
        assert (scene_dir / name).is_file(), name
    scene = read_scene(scene_dir)
    parts = scene.footprints.parts.sort_values("ref")
    assert list(parts["height_m"]) == pytest.approx([30.0, 30.0, 9.0, 6.0])
    assert list(parts["height_source"]) == ["height", "levels", "default", "levels"]
    assert list(parts["area_m2"]) == pytest.approx([2500, 2400, 400, 2000], rel=1e-3)
    assert scene.features["built_up_ratio"] == pytest.approx(7300 / 1200**2, rel=1e-3)
    manifest = scene.manifest
    assert manifest["summary"]["counts"]["repaired_tag_height"] == 1
    assert manifest["inputs"]["source"]["kind"] == "osm"
    assert manifest["params"]["scene"]["region_half_size_m"] == 600.0
    buildings = trimesh.load(scene_dir / "meshes" / "wall.ply", process=False)
    assert len(buildings.faces) == 4 * 8  # four boxes, four walls of two triangles
    combined = scene.mesh()
    solid = trimesh.Trimesh(combined.vertices, combined.faces[combined.material > 0], process=False)
    assert solid.is_watertight  # boxes: no pinches, so trimesh's strict check holds
    assert solid.volume == pytest.approx(2500 * 30 + 2400 * 30 + 400 * 9 + 2000 * 6, rel=1e-3)
    # The cached raw fetch is an artifact of its own.
    raw = json.loads((tmp_path / "art" / "osm" / "town" / "manifest.json").read_text())
    assert raw["inputs"]["source"]["kind"] == "file" and raw["summary"]["elements"] == 4


def test_rebuild_is_byte_identical(tmp_path, osm):
    assert _build(tmp_path, osm, "a").exit_code == 0
    assert _build(tmp_path, osm, "b").exit_code == 0
    a, b = tmp_path / "a" / "scenes" / "town", tmp_path / "b" / "scenes" / "town"
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    for rel in files:  # the manifest too: DVC must see the same hash
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_show_and_list(tmp_path, osm):
    assert _build(tmp_path, osm).exit_code == 0
    result = _invoke("scenes", "show", "--city", "town", "--artifacts", str(tmp_path / "art"))
    assert result.exit_code == 0 and "buildings / parts" in result.output
    assert "preview.png" in result.output
    listing = _invoke("scenes", "list")
    assert listing.exit_code == 0 and "raleigh" in listing.output and "boston" in listing.output


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--city", "gotham"], "unknown city 'gotham'"),
        (["--name", "../x", "--center", "35,-80"], "safe file name"),
        (["--name", "x", "--center", "35"], "--center"),
        (["--name", "x", "--center", "10,10"], "covers 0%"),
    ],
)
def test_bad_input_exits_1_and_writes_nothing(tmp_path, osm, args, fragment):
    result = _invoke(
        "scenes", "build", *args, "--osm-file", str(osm), "--artifacts", str(tmp_path / "art")
    )
    assert result.exit_code == 1
    assert fragment in " ".join(result.output.split())
    assert not (tmp_path / "art" / "scenes").exists()


def test_truncated_osm_file_is_an_error(tmp_path, osm):
    broken = tmp_path / "broken.osm"
    broken.write_bytes(osm.read_bytes()[: len(osm.read_bytes()) // 2])
    result = _invoke(
        "scenes",
        "build",
        "--name",
        "town",
        "--center",
        f"{LAT0},{LON0}",
        "--osm-file",
        str(broken),
        "--artifacts",
        str(tmp_path / "art"),
    )
    assert result.exit_code == 1 and "cannot be read" in result.output
    assert not (tmp_path / "art" / "osm").exists()


def test_no_network_and_no_file_says_both_ways_out(tmp_path, monkeypatch):
    import osmnx

    def offline(*args, **kwargs):
        raise ConnectionError("no route to overpass-api.de")

    monkeypatch.setattr(osmnx, "features_from_point", offline)
    result = _invoke("scenes", "fetch", "--city", "raleigh", "--artifacts", str(tmp_path))
    text = " ".join(result.output.split())
    assert result.exit_code == 1
    assert "--osm-file" in text and "SPARSEPILOT_OSM_DIR" in text and "internet" in text


def test_osm_directory_from_the_environment(tmp_path, osm):
    directory = tmp_path / "extracts"
    directory.mkdir()
    (directory / "town.osm").write_bytes(osm.read_bytes())
    result = _invoke(
        "scenes",
        "build",
        "--name",
        "town",
        "--center",
        f"{LAT0},{LON0}",
        "--artifacts",
        str(tmp_path / "art"),
        env={"SPARSEPILOT_OSM_DIR": str(directory)},
    )
    assert result.exit_code == 0, result.output
    assert read_scene(tmp_path / "art" / "scenes" / "town").footprints.n_buildings == 4


def test_base_stations_stand_on_roofs(tmp_path, osm):
    assert _build(tmp_path, osm).exit_code == 0
    scene = read_scene(tmp_path / "art" / "scenes" / "town")
    assert len(scene.base_stations) == 2
    for bs in scene.base_stations:
        assert np.isfinite(bs.z_m) and bs.z_m >= 5.0


def test_version():
    from sparsepilot import __version__

    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"sparsepilot {__version__}"


# --- help texts and output ------------------------------------------------------------

WIDE = {"COLUMNS": "400", "NO_COLOR": "1"}


def _commands(command, path=()):
    """(argv, click command) of every command and group under ``command``."""
    yield list(path), command
    for name, sub in getattr(command, "commands", {}).items():
        yield from _commands(sub, (*path, name))


def _literal(text: str | None) -> str:
    """A help text as written (the CLI escapes rich markup in it)."""
    return (text or "").replace("\\[", "[")


def test_every_help_prints_its_brackets_as_written():
    """Rich markup would eat ``[ray]`` of ``sparsepilot[ray]`` or a ``[default: ...]``;
    every bracketed piece of every help text, and every computed default, is printed."""
    import typer

    checked = 0
    for argv, command in _commands(typer.main.get_command(app)):
        result = runner.invoke(app, [*argv, "--help"], env=WIDE)
        assert result.exit_code == 0, result.output
        printed = " ".join(result.output.replace("│", " ").split())
        texts = [_literal(command.help)]
        texts += [_literal(getattr(p, "help", None)) for p in command.params]
        expected = [m for text in texts for m in re.findall(r"\[[^\]]*\]", text)]
        expected += [
            f"[default: ({p.show_default})]"
            for p in command.params
            if isinstance(getattr(p, "show_default", None), str)
        ]
        for fragment in expected:
            assert " ".join(fragment.split()) in printed, (argv, fragment)
        checked += len(expected)
    assert checked >= 20  # sparsepilot[ray] on every executor option, units, defaults


def test_the_ray_extra_and_a_computed_default_are_printed():
    def printed(*argv: str) -> str:
        return " ".join(runner.invoke(app, [*argv, "--help"], env=WIDE).output.split())

    assert "needs sparsepilot[ray]." in printed("eval")
    assert "[default: (the scene source of pipeline/run.yaml)]" in printed("quickstart")
    assert "[m]" in printed("radiomap", "show")


def test_renamed_seed_options():
    """Each seed option says what it seeds; the old --seed is gone."""

    def options(*argv: str) -> str:
        return runner.invoke(app, [*argv, "--help"], env=WIDE).output

    assert "--train-seed" in options("train")
    assert "--first-episode-seed" in options("eval")
    for command in (("radiomap", "build"), ("radiomap", "show"), ("radiomap", "compare")):
        assert "--estimator-seed" in options(*command)
    for command in (("train",), ("eval",), ("radiomap", "build")):
        assert not re.search(r"--seed\b", options(*command)), command
