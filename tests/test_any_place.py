"""A place of one's own, through every stage.

A ``--bbox`` box over a local OSM file the test writes becomes a scene whose region is
rounded to whole radio-map cells; that scene gets radio maps, a heat map, an evaluation
with a policy trained in another town (of another region size, which the evaluation
warns about) and an episode log. The errors on the way suggest values that work.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from osm_fixtures import LAT0, LON0, OSMBuilder
from typer.testing import CliRunner

from sparsepilot.agents.train import train_method
from sparsepilot.cities import custom_place, snap_half_size, snap_region
from sparsepilot.cli import app
from sparsepilot.errors import CityError, RadioMapError
from sparsepilot.frame import LocalFrame
from sparsepilot.propagation.grid import RadioGrid, cells_fit, grid_misfit

runner = CliRunner()

#: Cheap radio maps, and the one training seed the tiny model has.
SAMPLES = ["--set", "radio.samples_per_tx=4000"]
ONE_SEED = ["--set", "sac.seeds=[0]"]

#: Buildings of the place [m] around (LAT0, LON0): x0, y0, x1, y1, height.
BUILDINGS = [
    (-150, -120, -110, -90, 30),
    (-40, 60, 0, 90, 45),
    (80, -90, 120, -60, 25),
    (120, 110, 160, 140, 35),
    (-120, 130, -80, 160, 20),
]


def _invoke(*args: str):
    result = runner.invoke(app, list(args), env={"COLUMNS": "200"})
    assert "Traceback" not in result.output, result.output
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def _ok(*args: str):
    result = _invoke(*args)
    assert result.exit_code == 0, result.output
    return result


def _text(result) -> str:
    """The output as one line: rich wraps long messages."""
    return " ".join(result.output.split())


def _osm_file(path: Path, buildings=BUILDINGS) -> Path:
    osm = OSMBuilder()
    for x0, y0, x1, y1, height in buildings:
        osm.rect(x0, y0, x1, y1, {"building": "yes", "height": str(height)})
    return osm.write(path)


def _bbox(x0: float, y0: float, x1: float, y1: float) -> str:
    """``S,W,N,E`` [deg] of a local box [m] around (LAT0, LON0)."""
    lon_min, lat_min, lon_max, lat_max = LocalFrame(LAT0, LON0).bounds_to_lonlat((x0, y0, x1, y1))
    return f"{lat_min:.7f},{lon_min:.7f},{lat_max:.7f},{lon_max:.7f}"


def _half_size(artifacts: Path, city: str) -> float:
    return json.loads((artifacts / "scenes" / city / "features.json").read_text())[
        "region_half_size_m"
    ]


# --- the rule --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "half, cell, snapped",
    [
        (182.3875, 5.0, 185.0),
        (185.0, 5.0, 185.0),
        (385.0000001, 5.0, 385.0),
        (0.3, 5.0, 5.0),
        (190.6565, 0.1, 190.7),
        (823.952, 4.0, 824.0),
        (1000.0, 5.0, 1000.0),
        (12.1, 2.5, 12.5),
    ],
)
def test_a_half_size_is_rounded_up_to_whole_cells(half, cell, snapped):
    assert snap_half_size(half, cell) == pytest.approx(snapped)
    grid = RadioGrid(snap_half_size(half, cell), cell, 1.5)  # has a grid: no error
    assert grid.n == round(2 * snapped / cell) and grid.n % 2 == 0


def test_a_bbox_place_is_a_square_of_whole_cells_around_the_box():
    bbox = (42.35, -71.06, 42.36, -71.04)
    raw = custom_place("box", bbox=bbox, default_building_height_m=9)
    place = custom_place("box", bbox=bbox, default_building_height_m=9, cell_size_m=5.0)
    assert place == snap_region(raw, 5.0) and place.center == raw.center
    assert raw.region_half_size_m < place.region_half_size_m < raw.region_half_size_m + 5
    assert place.region_half_size_m % 5 == 0
    # The region holds the whole box.
    x0, y0, x1, y1 = LocalFrame(*place.center).bounds_to_local((bbox[1], bbox[0], bbox[3], bbox[2]))
    assert max(-x0, -y0, x1, y1) <= place.region_half_size_m
    # A place without a region of its own keeps scene.region_half_size_m.
    centred = custom_place("c", center=(42.35, -71.05), default_building_height_m=9)
    assert snap_region(centred, 5.0) is centred
    with pytest.raises(CityError, match="positive"):
        snap_half_size(100.0, 0.0)


@pytest.mark.parametrize(
    "half, cell", [(190.6565, 5.0), (1000.0, 3.0), (182.3875, 5.0), (500.0, 7.0), (12.3, 0.25)]
)
def test_the_grid_error_suggests_values_that_divide(half, cell):
    message = grid_misfit(half, cell)
    with pytest.raises(RadioMapError) as info:
        RadioGrid(half, cell, 1.5)
    assert str(info.value) == message
    sizes = re.search(r"e\.g\. ([\d.]+)(?: or ([\d.]+))?", message)
    suggested = [float(v) for v in sizes.groups() if v is not None]
    assert suggested and all(cells_fit(h, cell) for h in suggested), message
    assert all(abs(h - half) <= cell / 2 for h in suggested)
    other = re.search(r"radio\.cell_size_m=([\d.]+)", message)
    if other is not None:
        assert float(other.group(1)) != cell and cells_fit(half, float(other.group(1)))
    assert grid_misfit(snap_half_size(half, cell), cell) is None


# --- every stage -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def trained(tmp_path_factory, town, small):
    """An artifact root with the test town (a 1 km region) and a tiny SparsePilot model
    trained there: a policy trained elsewhere, on a region of another size."""
    artifacts = tmp_path_factory.mktemp("any-place")
    shutil.copytree(town.directory, artifacts / "scenes" / "town")
    params = small.replace("radio", samples_per_tx=4000)
    train_method("sparsepilot", "town", params, artifacts, seed=0, steps=120)
    return artifacts


def test_a_bbox_place_goes_through_every_stage(trained, tmp_path):
    art = ["--artifacts", str(trained)]
    osm = _osm_file(tmp_path / "corner.osm")
    box = (-170, -140, 175, 180)  # a box 345 m x 320 m around the buildings
    built = _ok(
        "scenes",
        "build",
        "--name",
        "corner",
        "--bbox",
        _bbox(*box),
        "--osm-file",
        str(osm),
        *SAMPLES,
        *art,
    )
    assert "warning" not in built.output
    half = _half_size(trained, "corner")
    assert half % 5 == 0 and 175 <= half < 180 + 5 and half != 500  # whole 5 m cells
    assert f"half-size {half:g}" in _text(built)

    maps = _ok("radiomap", "build", "--city", "corner", *SAMPLES, *art)
    assert "bs1" in maps.output
    manifest = json.loads((trained / "radiomaps" / "corner" / "manifest.json").read_text())
    assert manifest["summary"]["grid"]["n"] == 2 * half / 5

    png = tmp_path / "corner.png"
    shown = _ok(
        "radiomap", "show", "--city", "corner", "--tx", "0,0,120", "--out", str(png), *SAMPLES, *art
    )
    assert png.stat().st_size > 0 and "coverage at" in shown.output

    evaluated = _ok(
        "eval",
        "--city",
        "corner",
        "--method",
        "sparsepilot",
        "--method",
        "static",
        "--episodes",
        "1",
        *SAMPLES,
        *ONE_SEED,
        *art,
    )
    text = _text(evaluated)
    assert "warning:" in text and "trained on a 1000 m one (half-size 500 m" in text
    assert f"'corner' is a {2 * half:g} m region (half-size {half:g} m)" in text
    assert (trained / "eval" / "cross-city" / "episodes.parquet").is_file()

    log = trained / "logs" / "cross-city" / "corner__sparsepilot__default__seed-0.mcap"
    assert log.is_file()
    summary = _text(_ok("logs", "show", str(log)))
    assert "corner" in summary and f"half_size_m │ {half:g}" in summary
    assert "1 episodes" in summary


def test_no_warning_in_the_training_region(trained):
    art = ["--artifacts", str(trained)]
    _ok("radiomap", "build", "--city", "town", *SAMPLES, *art)
    result = _ok(
        "eval",
        "--city",
        "town",
        "--method",
        "sparsepilot",
        "--episodes",
        "1",
        "--no-logs",
        *SAMPLES,
        *ONE_SEED,
        *art,
    )
    assert "warning" not in result.output


# --- the advice on the way works --------------------------------------------------------


def _follow_coverage_hint(tmp_path: Path, osm: Path) -> tuple[Path, bool]:
    """Build around a centre whose 2 km region the data covers too little of, then build
    what the error suggests, then its radio maps."""
    art = ["--artifacts", str(tmp_path / "art")]
    refused = _invoke(
        "scenes",
        "build",
        "--name",
        "wide",
        "--center",
        f"{LAT0},{LON0}",
        "--osm-file",
        str(osm),
        *art,
    )
    assert refused.exit_code == 1 and "covers" in refused.output
    text = _text(refused)
    bbox = re.search(r"--name NAME --bbox (-?[\d.]+,-?[\d.]+,-?[\d.]+,-?[\d.]*\d)", text)
    assert bbox is not None, refused.output
    lower = re.search(r"--set (scene\.min_osm_coverage=[\d.]*\d)", text)
    extra = ["--set", lower.group(1)] if lower else []
    _ok(
        "scenes",
        "build",
        "--name",
        "near",
        "--bbox",
        bbox.group(1),
        "--osm-file",
        str(osm),
        *extra,
        *art,
    )
    _ok("radiomap", "build", "--city", "near", *SAMPLES, *art)
    return tmp_path / "art", bool(extra)


def test_the_coverage_hint_leads_to_a_place_with_radio_maps(tmp_path):
    artifacts, lowered = _follow_coverage_hint(tmp_path, _osm_file(tmp_path / "town.osm"))
    assert not lowered and _half_size(artifacts, "near") % 5 == 0


def test_the_coverage_hint_for_a_strip_of_buildings(tmp_path):
    strip = [(30 * i, 0, 30 * i + 20, 20, 15) for i in range(25)]  # 740 m x 20 m
    artifacts, lowered = _follow_coverage_hint(tmp_path, _osm_file(tmp_path / "strip.osm", strip))
    assert lowered and _half_size(artifacts, "near") % 5 == 0


def test_a_hand_set_region_is_warned_about_and_its_fix_works(tmp_path):
    art = ["--artifacts", str(tmp_path / "art")]
    osm = _osm_file(tmp_path / "town.osm")
    place = ["--name", "hand", "--center", f"{LAT0},{LON0}", "--osm-file", str(osm)]
    built = _ok("scenes", "build", *place, "--set", "scene.region_half_size_m=190.6565", *art)
    assert "warning:" in built.output and "will refuse" in _text(built)
    refused = _invoke("radiomap", "build", "--city", "hand", *SAMPLES, *art)
    assert refused.exit_code == 1
    text = _text(refused)
    assert "scene 'hand'" in text and "e.g. 190 or 192.5" in text
    _ok("scenes", "build", *place, "--set", "scene.region_half_size_m=192.5", *art)
    _ok("radiomap", "build", "--city", "hand", *SAMPLES, *art)


def test_a_bbox_place_fits_the_cell_size_it_is_built_with(tmp_path):
    art = ["--artifacts", str(tmp_path / "art")]
    cell = ["--set", "radio.cell_size_m=4"]
    osm = _osm_file(tmp_path / "town.osm")
    _ok(
        "scenes",
        "build",
        "--name",
        "fine",
        "--bbox",
        _bbox(-170, -140, 175, 180),
        "--osm-file",
        str(osm),
        *cell,
        *art,
    )
    assert _half_size(tmp_path / "art", "fine") % 4 == 0
    _ok("radiomap", "build", "--city", "fine", *cell, *SAMPLES, *art)
