"""The radio-map cache, the UAV lattice, and the radiomap commands."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely
from typer.testing import CliRunner

from sparsepilot.cli import app
from sparsepilot.propagation.cache import RadioMapCache, map_key
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.geometry import SceneGeometry
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.materials import RadioMaterial
from sparsepilot.propagation.radiomap import RadioMap
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.propagation.uav import UAVMapProvider
from sparsepilot.scene.mesh import SceneMesh, extrude_parts, ground_plane


@pytest.fixture(scope="module")
def geometry():
    boxes = np.array([shapely.box(-40, -40, -10, 10), shapely.box(20, 5, 45, 60)], dtype=object)
    mesh = SceneMesh.concatenate(
        [
            ground_plane((-100, -100, 100, 100)),
            extrude_parts(boxes, np.zeros(2), np.array([25.0, 40.0])),
        ]
    )
    return SceneGeometry.from_mesh(
        mesh,
        RadioMaterial("itu_medium_dry_ground", 1.0),
        RadioMaterial("itu_concrete", 0.2),
        "scene-hash-1",
    )


GRID = RadioGrid(100.0, 5.0, 1.5)
TX = Transmitter("uav", (0.0, -60.0, 60.0), "uav", 44.0)


def test_hit_returns_the_same_map(tmp_path, geometry, params):
    cache = RadioMapCache(tmp_path)
    solver = EmbreeSolver(dataclasses.replace(params.radio, samples_per_tx=20_000))
    first = cache.get(solver, geometry, TX, GRID, seed=2)
    second = cache.get(solver, geometry, TX, GRID, seed=2)
    assert second.metadata.get("cached") and not first.metadata.get("cached")
    np.testing.assert_allclose(second.path_gain, first.path_gain, rtol=1e-6)  # float32 on disk
    np.testing.assert_array_equal(second.indoor, first.indoor)


def test_keys_change_with_every_input(geometry, params):
    solver = EmbreeSolver(params.radio)
    base = map_key("scene-hash-1", solver, TX, GRID, 0)
    moved = dataclasses.replace(TX, position=(0.0, -60.0, 61.0))
    variants = [
        map_key("scene-hash-2", solver, TX, GRID, 0),
        map_key("scene-hash-1", solver.with_fidelity("converged"), TX, GRID, 0),
        map_key(
            "scene-hash-1",
            EmbreeSolver(dataclasses.replace(params.radio, max_depth=1)),
            TX,
            GRID,
            0,
        ),
        map_key("scene-hash-1", solver, moved, GRID, 0),
        map_key("scene-hash-1", solver, TX, RadioGrid(100.0, 10.0, 1.5), 0),
        map_key("scene-hash-1", solver, TX, GRID, 1),
    ]
    assert len({base, *variants}) == len(variants) + 1
    concrete = (RadioMaterial("itu_medium_dry_ground", 1.0), RadioMaterial("itu_concrete", 0.2))
    thin = (RadioMaterial("itu_medium_dry_ground", 1.0), RadioMaterial("itu_concrete", 0.05))
    assert map_key("h", solver, TX, GRID, 0, concrete) != map_key("h", solver, TX, GRID, 0, thin)
    # Power and clipping change what is read from a map, not the map.
    louder = dataclasses.replace(TX, power_dbm=30.0)
    clipped = EmbreeSolver(dataclasses.replace(params.radio, rss_clip_dbm=(-150.0, 0.0)))
    assert map_key("scene-hash-1", solver, louder, GRID, 0) == base
    assert map_key("scene-hash-1", clipped, TX, GRID, 0) == base
    # The seed and the sample count do not matter to the converged fidelity.
    converged = solver.with_fidelity("converged")
    assert map_key("h", converged, TX, GRID, 0) == map_key("h", converged, TX, GRID, 5)


def test_corrupted_entry_is_recomputed_not_used(tmp_path, geometry, params):
    cache = RadioMapCache(tmp_path)
    solver = EmbreeSolver(params.radio, "converged")
    good = cache.get(solver, geometry, TX, GRID)
    (record,) = cache.entries()
    path = tmp_path / record["file"]
    path.write_bytes(path.read_bytes()[:100])  # truncated
    again = cache.get(solver, geometry, TX, GRID)
    assert cache.recomputed_corrupt == 1 and not again.metadata.get("cached")
    np.testing.assert_allclose(again.path_gain, good.path_gain)
    assert RadioMapCache(tmp_path).get(solver, geometry, TX, GRID).metadata.get("cached")
    (record_path,) = tmp_path.glob("*.json")
    record_path.write_text("{broken")
    fresh = RadioMapCache(tmp_path)
    assert not fresh.get(solver, geometry, TX, GRID).metadata.get("cached")
    assert fresh.recomputed_corrupt == 1


def _write_entries(directory: str, key: str, values: list[float], barrier) -> None:
    """One writer process: the maps of ``values`` under one key each after the other (a
    same-key writer race) and one map under a key of its own."""
    cache = RadioMapCache(directory)
    barrier.wait()
    for value in values:
        cache.put(key, _constant_map(value))
    cache.put(_own_key(values[0]), _constant_map(values[0]))


def _own_key(value: float) -> str:  # a key of its own (entries are named by 32 hex digits)
    from sparsepilot.artifacts import sha256_bytes

    return sha256_bytes(repr(value).encode())


def _constant_map(value: float) -> RadioMap:
    gain = np.full(GRID.shape, value, np.float32)
    return RadioMap(
        GRID,
        TX,
        gain,
        np.zeros(GRID.shape, bool),
        (-140.0, -20.0),
        {"fidelity": "paper", "engine": "test"},
    )


def test_concurrent_writers_never_leave_an_entry_that_reads_wrong(tmp_path):
    """Four processes write different maps under one key (as two Sionna runs of one key
    would: its parallel sums differ in the last bits) and one key each, while this process
    polls: every read is a whole map that some writer wrote, never corrupt."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    key = "k" * 64
    barrier = context.Barrier(5)
    values = [[1e-9 * (w + 1) + 1e-12 * i for i in range(15)] for w in range(4)]
    written = {v for vs in values for v in vs}
    writers = [
        context.Process(target=_write_entries, args=(str(tmp_path), key, vs, barrier))
        for vs in values
    ]
    for w in writers:
        w.start()
    reader = RadioMapCache(tmp_path)
    barrier.wait()
    seen = set()
    while any(w.is_alive() for w in writers):
        found = reader._load(key, "paper", TX, GRID, (-140.0, -20.0))
        if found is not None:
            gain = np.unique(found.path_gain)
            assert len(gain) == 1 and float(gain[0]) in {np.float32(v) for v in written}
            seen.add(float(gain[0]))
    for w in writers:
        w.join()
        assert w.exitcode == 0
    assert reader.recomputed_corrupt == 0 and seen
    final = RadioMapCache(tmp_path)
    assert final._load(key, "paper", TX, GRID, (-140.0, -20.0)) is not None
    for vs in values:
        own = final._load(_own_key(vs[0]), "paper", TX, GRID, (-140.0, -20.0))
        assert np.all(own.path_gain == np.float32(vs[0]))
    assert final.recomputed_corrupt == 0


def test_uav_lattice_snaps_and_memoises(geometry, params):
    solver = EmbreeSolver(params.radio, "converged")
    provider = UAVMapProvider(solver, geometry, GRID, TX, quantum_xy_m=10, quantum_z_m=10)
    assert provider.snap(np.array([12.0, -17.0, 64.0])) == (10.0, -20.0, 60.0)
    assert provider.snap(np.array([15.0, -15.0, 55.0])) == (20.0, -10.0, 60.0)  # halves up
    # Just above a 40 m roof, snapped down into it: moved up out of the building.
    assert provider.snap(np.array([30.0, 30.0, 41.0]))[2] == 50.0
    cells = GRID.flat_index(np.array([[0.0, 0.0], [50.0, -50.0], [-80.0, 70.0]]))
    a = provider.rss(np.array([[12.0, -17.0, 64.0], [-30.0, 70.0, 90.0]]), cells)
    b = provider.rss(np.array([[11.0, -19.0, 61.0]]), cells)
    assert a.shape == (2, 3) and provider.misses == 2 and provider.hits == 1
    np.testing.assert_array_equal(a[0], b[0])


def test_radiomap_commands(tmp_path):
    runner = CliRunner()
    result = runner.invoke(
        app, ["radiomap", "build", "--city", "nowhere", "--artifacts", str(tmp_path)]
    )
    assert result.exit_code == 1 and "scenes build" in " ".join(result.output.split())
    # A bad --fidelity is refused before the scene is looked for (here it exists).
    (tmp_path / "scenes" / "x").mkdir(parents=True)
    result = runner.invoke(
        app,
        ["radiomap", "build", "--city", "x", "--fidelity", "exact", "--artifacts", str(tmp_path)],
    )
    assert result.exit_code == 1 and "--fidelity" in result.output
    assert "exact" in result.output and "scenes build" not in result.output


def test_maps_cached_by_one_process_are_found_by_another(town, small, tmp_path):
    """The key depends only on the inputs: a lattice built once is served afterwards."""
    import subprocess
    import sys

    from sparsepilot.propagation.factory import grid_for, uav_provider
    from sparsepilot.propagation.geometry import geometry_from_scene

    script = f"""
import numpy as np
from sparsepilot.config import load_params
from sparsepilot.scene.export import read_scene
from sparsepilot.propagation.cache import RadioMapCache
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.factory import grid_for, uav_provider
p = load_params().replace("radio", samples_per_tx=20_000)
scene = read_scene({str(town.directory)!r})
provider = uav_provider(geometry_from_scene(scene), grid_for(scene.half_size_m, p.radio),
                        p.radio, "paper", RadioMapCache({str(tmp_path)!r}))
provider.map_at(np.array([120.0, -80.0, 100.0]))
"""
    subprocess.run([sys.executable, "-c", script], check=True)
    provider = uav_provider(
        geometry_from_scene(town),
        grid_for(town.half_size_m, small.radio),
        small.radio,
        "paper",
        RadioMapCache(tmp_path),
    )
    assert provider.map_at(np.array([120.0, -80.0, 100.0])).metadata.get("cached")


@pytest.mark.parametrize("reached", [0.1, 0.9])
def test_entry_formats_round_trip_sparse_dense_and_legacy(reached):
    """Sparse (paper mode, few cells reached), dense (converged) and the earlier compressed
    npz format all read back to the same arrays."""
    import io

    from sparsepilot.propagation.cache import _decode, _decode_legacy_npz, _encode

    rng = np.random.default_rng(3)
    gain = np.where(rng.random(GRID.shape) < reached, rng.random(GRID.shape) * 1e-9, 0.0)
    indoor = rng.random(GRID.shape) < 0.2
    data, layout = _encode(gain, indoor)
    assert layout["gain"] == ("sparse" if reached < 0.5 else "dense")
    back_gain, back_indoor = _decode(data, layout, GRID.shape)
    np.testing.assert_array_equal(back_gain, gain.astype(np.float32))
    np.testing.assert_array_equal(back_indoor, indoor)
    with pytest.raises(ValueError):
        _decode(data[:-1], layout, GRID.shape)
    legacy = io.BytesIO()
    np.savez_compressed(legacy, path_gain=gain.astype(np.float32), indoor=indoor)
    old_gain, old_indoor = _decode_legacy_npz(legacy.getvalue(), GRID.shape)
    np.testing.assert_array_equal(old_gain, back_gain)
    np.testing.assert_array_equal(old_indoor, indoor)
