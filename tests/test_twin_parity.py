"""The twin-parity study (``sparsepilot.studies.twin_parity``): the per-map metrics against
exact oracles, the UAV positions, the original scene traced in our frame, and the study
end to end on a tiny synthetic scene imported from a shifted "original" XML (Sionna RT
where it can run)."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely
from required import skip_or_fail

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.cities import BSSite, Place
from sparsepilot.errors import ArtifactError, ConfigError, RadioMapError
from sparsepilot.executor import ProcessExecutor, SerialExecutor
from sparsepilot.propagation.factory import grid_for, uav_transmitter
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.original_scene import (
    ShiftedSionnaScenes,
    original_geometry,
    original_scene,
    original_solver,
)
from sparsepilot.propagation.parity import PARITY_COLUMNS, map_parity, samples_label
from sparsepilot.propagation.radiomap import RadioMap
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.mesh import SceneMesh, ply_bytes, read_ply
from sparsepilot.scene.stage import import_scene
from sparsepilot.studies.registry import run_study
from sparsepilot.studies.result import StudyRequest
from sparsepilot.studies.twin_parity import ROW_KEYS, draw_positions

#: (dx, dy) [m] the synthetic original's frame is ours shifted by: no whole number of cells.
SHIFT = (12.3, -7.9)
THRESHOLD = -90.0


# --- the per-map metrics, against exact oracles -----------------------------------------


def _map(gain: np.ndarray, indoor: np.ndarray) -> RadioMap:
    """A map of ``gain`` ``[20, 20]`` over a 100 m grid, the transmitter at 44 dBm."""
    grid = RadioGrid(50.0, 5.0, 1.5)
    tx = Transmitter("uav", (0.0, 0.0, 100.0), "uav", 44.0, "iso", "V")
    return RadioMap(grid, tx, gain, indoor, (-140.0, -20.0))


@pytest.fixture
def scene_map() -> RadioMap:
    """Some cells unreached, some indoor, RSS on both sides of the threshold."""
    rng = np.random.default_rng(0)
    rss = rng.uniform(-130, -60, (20, 20))  # [dBm]
    gain = 10 ** ((rss - 44.0) / 10)
    gain[rng.random((20, 20)) < 0.3] = 0.0
    indoor = np.zeros((20, 20), bool)
    indoor[5:8, 5:9] = True
    return _map(gain, indoor)


@pytest.mark.parametrize("against", ["seeds", "mean"])
def test_identical_maps_are_in_full_parity(scene_map, against):
    parity = map_parity(scene_map, [scene_map, scene_map], THRESHOLD, against=against)
    outdoor = ~scene_map.indoor
    assert parity.reach == parity.ref_reach == (scene_map.path_gain[outdoor] > 0).mean()
    assert parity.reach_diff_pp == parity.coverage_diff_pp == 0.0
    assert parity.ref_reach_std == parity.ref_coverage_std == 0.0
    assert parity.agreement == parity.ref_agreement == 1.0
    assert parity.median_abs_db == parity.p90_abs_db == 0.0
    assert parity.ref_median_abs_db == parity.ref_p90_abs_db == 0.0
    assert parity.cells_both == int(((scene_map.path_gain > 0) & outdoor).sum())
    assert tuple(dataclasses.asdict(parity)) == PARITY_COLUMNS


def test_dropped_cells_give_the_known_reach_difference(scene_map):
    gain, outdoor = scene_map.path_gain.copy(), ~scene_map.indoor
    reached = np.flatnonzero((gain > 0) & outdoor)
    dropped = reached[::4]  # every fourth reached outdoor cell
    covered = (scene_map.rss_dbm.reshape(-1)[dropped] >= THRESHOLD).sum()
    gain.reshape(-1)[dropped] = 0.0
    gain[scene_map.indoor] = 0.0  # indoor cells count for nothing
    parity = map_parity(
        _map(gain, scene_map.indoor), [scene_map, scene_map], THRESHOLD, against="mean"
    )
    n = outdoor.sum()
    assert parity.reach_diff_pp == pytest.approx(-100 * len(dropped) / n)
    assert parity.coverage_diff_pp == pytest.approx(-100 * covered / n)
    assert parity.agreement == pytest.approx(1 - covered / n)
    assert parity.median_abs_db == parity.p90_abs_db == 0.0  # the rest is the same
    assert parity.cells_both == len(reached) - len(dropped)


def test_the_references_spread_is_each_seed_against_the_others(scene_map):
    # Two seeds that differ on known cells: each is the other's "mean of the others".
    gain, outdoor = scene_map.path_gain.copy(), ~scene_map.indoor
    reached = np.flatnonzero((gain > 0) & outdoor)
    weak = reached[scene_map.rss_dbm.reshape(-1)[reached] >= THRESHOLD][:7]
    gain.reshape(-1)[weak] *= 10 ** (-60 / 10)  # 60 dB down: below the threshold
    gone = reached[scene_map.rss_dbm.reshape(-1)[reached] < THRESHOLD][:5]
    gain.reshape(-1)[gone] = 0.0
    other = _map(gain, scene_map.indoor)
    parity = map_parity(scene_map, [scene_map, other], THRESHOLD, against="seeds")
    n = outdoor.sum()
    assert parity.ref_agreement == pytest.approx(1 - 7 / n)
    assert parity.ref_reach_std == pytest.approx((5 / n) / np.sqrt(2))
    assert parity.ref_coverage_std == pytest.approx((7 / n) / np.sqrt(2))
    # Against the seeds' mean single-map reach: half the dropped cells.
    assert parity.reach_diff_pp == pytest.approx(100 * 2.5 / n)
    with pytest.raises(ValueError, match="at least two seeds"):
        map_parity(scene_map, [scene_map], THRESHOLD, against="mean")


def test_sample_counts_are_labelled_short():
    assert [samples_label(n) for n in (20_000, 100_000, 1_000_000, 10_000_000, 2_500_000)] == [
        "20k",
        "100k",
        "1M",
        "10M",
        "2.5M",
    ]


# --- the positions ----------------------------------------------------------------------


def test_positions_are_reproducible_and_never_in_or_under_a_building(town, small):
    tp = dataclasses.replace(small.twin_parity, positions_per_city=40, z_range_m=(20.0, 70.0))
    positions = draw_positions(town, tp)
    assert positions.shape == (40, 3)
    np.testing.assert_array_equal(positions, draw_positions(town, tp))
    first = draw_positions(town, dataclasses.replace(tp, positions_per_city=5))
    np.testing.assert_array_equal(first, positions[:5])  # the first k do not depend on n
    assert not np.array_equal(positions, draw_positions(town, dataclasses.replace(tp, seed=1)))
    assert not np.array_equal(positions, draw_positions(town, tp, city="elsewhere"))
    h = town.half_size_m
    assert (np.abs(positions[:, :2]) <= h).all()
    assert ((positions[:, 2] >= 20.0) & (positions[:, 2] <= 70.0)).all()
    parts = town.footprints.parts
    over = 0
    for x, y, z in positions:
        for polygon, top in zip(parts["footprint"], parts["height_m"]):
            if polygon.intersects(shapely.Point(x, y)):
                over += 1
                assert z >= top + tp.roof_clearance_m
    assert over > 0  # some stand over the lower buildings, clear of their roofs
    assert not geometry_from_scene(town).indoor_mask(positions).any()
    # With a clearance no building reaches, none stands over a footprint at all.
    clear = draw_positions(town, dataclasses.replace(tp, roof_clearance_m=1000.0))
    footprints = shapely.union_all(list(parts["footprint"]))
    assert not shapely.intersects(footprints, shapely.points(clear[:, :2])).any()


# --- the original scene, its study, and their errors ------------------------------------


def _import_shifted(root: Path, town, params) -> ArtifactLayout:
    """The town written as an "original" XML whose frame is ours shifted by ``-SHIFT``,
    and imported from it into ``root`` (as the shared scenes are)."""
    original = root / "original"
    (original / "meshes").mkdir(parents=True)
    for path in sorted((town.directory / "meshes").glob("*.ply")):
        mesh = read_ply(path)
        if path.stem.startswith("roof"):
            # Our roof meshes hold the floors too, which an export has not: left as they
            # are, a floor would coincide with its roof, and the importer keep the first.
            faces = mesh.vertices[mesh.faces][:, :, 2].min(axis=1) > 0.1
            mesh = SceneMesh(mesh.vertices, mesh.faces[faces], mesh.material[faces])
        moved = dataclasses.replace(mesh, vertices=mesh.vertices - np.array([*SHIFT, 0.0]))
        (original / "meshes" / path.name).write_bytes(ply_bytes(moved, with_material=False))
    shutil.copy(town.directory / "scene.xml", original / "scene.xml")
    place = Place(
        "town",
        "Town",
        "test",
        (35.0, -80.0),
        10.0,
        (BSSite("bs1", -225.0, -140.0), BSSite("bs2", 250.0, 250.0)),
    )
    layout = ArtifactLayout(root / "artifacts")
    import_scene(place, params.scene, layout, original / "scene.xml")
    return layout


@pytest.fixture(scope="module")
def shifted(tmp_path_factory, town, small) -> ArtifactLayout:
    return _import_shifted(tmp_path_factory.mktemp("twin-parity"), town, small)


@pytest.fixture(scope="module")
def tiny(small):
    """2 positions, 2 seeds, 20k samples: the study in seconds."""
    return small.replace(
        "twin_parity",
        positions_per_city=2,
        paper_samples=[20_000],
        paper_seeds=2,
        reference_samples=20_000,
        reference_seeds=2,
    )


def test_the_import_records_the_original_and_its_shift(shifted):
    scene = read_scene(shifted.scene("town"))
    original = original_scene(scene.manifest["inputs"]["source"])
    assert original is not None and original.had_ground
    assert original.shift_m == pytest.approx(SHIFT, abs=1e-3)
    assert set(original.files) >= {"scene.xml", "meshes/wall.ply", "meshes/roof.ply"}
    original.verify()


def test_a_city_without_an_original_scene_is_refused(town, tiny):
    layout = ArtifactLayout(town.directory.parents[1])  # the town, made by hand ("test")
    for params, request, named in (
        (tiny.replace("twin_parity", cities=["town"]), StudyRequest("twin-parity"), "twin_parity"),
        (tiny, StudyRequest("twin-parity", cities=("town",)), "--city"),
    ):
        with pytest.raises(ConfigError) as info:
            run_study(params, layout, SerialExecutor(), request)
        message = str(info.value)
        assert message.startswith(
            f"{named}{'.cities' * (named == 'twin_parity')} names 'town', which has no "
            f"original Sionna scene"
        ), message
        assert "was made from 'test' input" in message
        assert "sparsepilot scenes fetch --city town --source scene" in message
        assert "\n" not in message
    assert not layout.eval("twin-parity").exists()


def test_an_original_changed_since_its_import_is_refused(tmp_path, town, small, tiny):
    layout = _import_shifted(tmp_path, town, small)
    (tmp_path / "original" / "meshes" / "roof.ply").write_bytes(b"ply\n")
    with pytest.raises(ArtifactError, match=r"roof.ply' has changed since the scene was"):
        run_study(tiny, layout, SerialExecutor(), StudyRequest("twin-parity", cities=("town",)))
    (tmp_path / "original" / "meshes" / "roof.ply").unlink()
    with pytest.raises(ArtifactError, match=r"roof.ply' is missing; the scene was imported"):
        run_study(tiny, layout, SerialExecutor(), StudyRequest("twin-parity", cities=("town",)))


def test_the_study_reads_only_its_cities():
    with pytest.raises(ConfigError, match="the twin-parity study takes no episodes"):
        run_study(None, None, None, StudyRequest("twin-parity", episodes=3))  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def sionna_ready():
    from sparsepilot.propagation.sionna_engine import check_sionna

    try:
        check_sionna()
    except RadioMapError as exc:
        skip_or_fail(str(exc))


def test_sionna_on_the_shifted_original_is_sionna_on_our_scene(shifted, town, small, sionna_ready):
    from sparsepilot.propagation.sionna_engine import SionnaSolver

    radio = dataclasses.replace(small.radio, specular_reflection=False, refraction=False)
    ours = geometry_from_scene(town)
    grid = grid_for(town.half_size_m, radio)
    tx = uav_transmitter((-60.0, 35.0, 90.0), radio)
    plain = SionnaSolver(radio, "paper")(ours, tx, grid).path_gain
    scene = read_scene(shifted.scene("town"))
    original = original_scene(scene.manifest["inputs"]["source"])
    assert original is not None
    imported = geometry_from_scene(scene)
    solver = original_solver(radio, radio.samples_per_tx, ShiftedSionnaScenes(original.shift_m))
    moved = solver(original_geometry(imported, original), tx, grid).path_gain
    # Line of sight is deterministic: the same rays land in the same cells (float32 in
    # Sionna: a ray grazing a cell's edge, or a roof's, may land next door).
    assert np.mean((plain > 0) != (moved > 0)) < 2e-3
    both = (plain > 0) & (moved > 0)
    d = np.abs(10 * np.log10(plain[both] / moved[both]))
    assert np.median(d) < 0.01
    # Without the shift, the map is of another place.
    unshifted = original_solver(radio, radio.samples_per_tx, ShiftedSionnaScenes())
    wrong = unshifted(original_geometry(imported, original), tx, grid).path_gain
    assert np.mean((plain > 0) != (wrong > 0)) > 10 * np.mean((plain > 0) != (moved > 0))


def test_the_study_writes_its_table_and_reads_its_maps_back(shifted, tiny, sionna_ready):
    request = StudyRequest("twin-parity", cities=("town",))
    result = run_study(tiny, shifted, SerialExecutor(), request)
    out = shifted.eval("twin-parity")
    assert result.directory == out
    frame = pd.read_parquet(out / "positions.parquet")
    assert list(frame.columns) == [*ROW_KEYS, *PARITY_COLUMNS]
    assert len(frame) == 2 * 2  # 2 positions x (paper 20k, converged)
    assert list(frame["map"]) == ["paper 20k", "converged"] * 2
    assert list(frame["position"]) == [0, 0, 1, 1]
    np.testing.assert_array_equal(
        frame.drop_duplicates("position")[["x_m", "y_m", "z_m"]].to_numpy(),
        draw_positions(read_scene(shifted.scene("town")), tiny.twin_parity, "town"),
    )
    assert frame[list(PARITY_COLUMNS)].notna().all().all()
    assert frame["reach"].between(0, 1).all() and frame["agreement"].between(0, 1).all()
    summary = pd.read_csv(out / "summary.csv")
    assert list(zip(summary["city"], summary["map"])) == [
        ("town", "paper 20k"),
        ("town", "converged"),
    ]
    assert (summary["positions"] == 2).all()
    for _, row in summary.iterrows():
        part = frame[frame["map"] == row["map"]]
        assert row["reach_diff_pp_median"] == pytest.approx(part["reach_diff_pp"].median())
        worst = part["reach_diff_pp"].to_numpy()[np.argmax(part["reach_diff_pp"].abs())]
        assert row["reach_diff_pp_worst"] == pytest.approx(worst)
        assert row["agreement_worst"] == pytest.approx(part["agreement"].min())
    [(caption, table)] = result.tables
    assert "Twin parity" in caption and list(table["map"]) == ["paper 20k", "converged"]
    assert "| town | original | paper 20k |" in (out / "table.md").read_text()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["stage"] == "twin-parity"
    assert manifest["params"]["twin_parity"]["positions_per_city"] == 2
    assert manifest["inputs"]["originals"]["town"]["shift_m"] == pytest.approx(SHIFT, abs=1e-3)
    # Per position: ours in both modes, Sionna's two seeds at 20k once (the converged
    # reference is the same maps).
    assert manifest["summary"]["maps"] == {"read": 0, "computed": 2 * 4}
    # Again: every map is read from the memo, and the table is the same.
    run_study(tiny, shifted, SerialExecutor(), request)
    again = json.loads((out / "manifest.json").read_text())
    assert again["summary"]["maps"] == {"read": 2 * 4, "computed": 0}
    pd.testing.assert_frame_equal(pd.read_parquet(out / "positions.parquet"), frame)


def test_worker_processes_return_the_maps_the_driver_stores(
    tmp_path, town, small, tiny, sionna_ready
):
    layout = _import_shifted(tmp_path, town, small)
    request = StudyRequest("twin-parity", cities=("town",))
    run_study(tiny, layout, ProcessExecutor(2), request)
    out = layout.eval("twin-parity")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["summary"]["maps"] == {"read": 0, "computed": 2 * 4}
    assert manifest["summary"]["executor"] == {"kind": "processes", "workers": 2}
    assert len(list(layout.uav_maps("town").glob("*.json"))) == 2 * 4  # stored by the driver
    frame = pd.read_parquet(out / "positions.parquet")
    run_study(tiny, layout, SerialExecutor(), request)  # every map read back in this process
    assert json.loads((out / "manifest.json").read_text())["summary"]["maps"]["read"] == 2 * 4
    pd.testing.assert_frame_equal(pd.read_parquet(out / "positions.parquet"), frame)


def test_the_summary_counts_positions_within_each_target():
    """Paper maps are judged on reach (``reach_target_pp``), converged maps on coverage and
    on agreement against Sionna's self-agreement minus ``agreement_margin_pp``; a target a
    map does not have is no share (NaN)."""
    from sparsepilot.studies.twin_parity import summarise

    base = {"city": "raleigh", "surfaces": "original", "coverage_target_pp": 3.0}
    base |= {"ref_reach_std": 0.0004}
    base |= {"ref_coverage_std": 0.0004, "median_abs_db": 0.1, "p90_abs_db": 1.0}
    paper = [
        {**base, "map": "paper 100k", "reach_diff_pp": d, "coverage_diff_pp": d}
        | {"reach_target_pp": 0.2, "agreement_margin_pp": np.nan}
        | {"agreement": 0.9, "ref_agreement": 0.99}
        for d in (0.05, -0.15, 0.3, -0.25)
    ]
    converged = [
        {**base, "map": "converged", "reach_diff_pp": 5.0, "coverage_diff_pp": c}
        | {"reach_target_pp": np.nan, "agreement_margin_pp": 2.0}
        | {"agreement": a, "ref_agreement": 0.96}
        for c, a in ((1.0, 0.95), (4.0, 0.93), (-2.0, 0.941))
    ]
    summary = summarise(pd.DataFrame(paper + converged)).set_index("map")
    assert summary.loc["paper 100k", "within_reach_target"] == pytest.approx(0.5)
    assert np.isnan(summary.loc["paper 100k", "agreement_within_target"])
    assert np.isnan(summary.loc["converged", "within_reach_target"])
    assert summary.loc["converged", "within_target"] == pytest.approx(2 / 3)
    assert summary.loc["converged", "agreement_within_target"] == pytest.approx(2 / 3)
