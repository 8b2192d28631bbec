"""The one solver interface: both engines implement :class:`RadioSolver` and are found by
name in the registry (Sionna's loaded only when asked for), the cache keys on
``cache_key()`` alone (keys of existing entries unchanged) and the solver contract does
not import the cache, paper-mode ``rss_at`` is served from the cache, and the Sionna
engine's state is one explicit object."""

from __future__ import annotations

import ast
import dataclasses
import graphlib
import pickle
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pytest
import shapely
from required import skip_or_fail

from sparsepilot.config import RadioParams
from sparsepilot.errors import RadioMapError
from sparsepilot.propagation import engines
from sparsepilot.propagation.cache import RadioMapCache, map_key
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.engines import engine_names, register_engine, solver_for
from sparsepilot.propagation.factory import grid_for, uav_transmitter
from sparsepilot.propagation.geometry import SceneGeometry, geometry_from_scene
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.materials import RadioMaterial
from sparsepilot.propagation.radiomap import RadioMap
from sparsepilot.propagation.sionna_engine import SionnaScenes, SionnaSolver, check_sionna
from sparsepilot.propagation.solver import RadioSolver, radio_key
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.scene.mesh import SceneMesh, extrude_parts, ground_plane

# The defaults of params.yaml when the keys below were recorded (written out, so that a
# change to params.yaml does not move them).
RADIO = RadioParams(
    carrier_frequency_hz=3.5e9,
    tx_power_dbm=44.0,
    antenna_pattern="tr38901",
    polarization="V",
    cell_size_m=5.0,
    rx_height_m=1.5,
    rss_clip_dbm=(-140.0, -20.0),
    max_depth=2,
    samples_per_tx=100_000,
    los=True,
    specular_reflection=True,
    refraction=True,
    fidelity="paper",
    converged_subsamples=2,
    uav_lattice_xy_m=50.0,
    uav_lattice_z_m=20.0,
)
GRID = RadioGrid(100.0, 5.0, 1.5)
TX = Transmitter("uav", (0.0, -60.0, 60.0), "uav", 44.0)
MATERIALS = (RadioMaterial("itu_medium_dry_ground", 1.0), RadioMaterial("itu_concrete", 0.2))

# map_key(...) of these solvers as computed before the RadioSolver protocol, when
# cache.py still branched on the engine's name: existing cache entries must still hit.
EMBREE_KEYS = {
    ("paper", 0): "d8f1104c6def2fa659090897c9479de5d90a956f7079cb2868e58916b96029c3",
    ("paper", 3): "09ad571fd6bb723b63a9f721b1a9630e506d4a7ba2f370fe5563c84913fe316a",
    ("converged", 0): "00132f0dad6a7b8fbc9213e001286e5fdd8b513b38aae0c47dbe987f243b21e4",
    ("converged", 3): "00132f0dad6a7b8fbc9213e001286e5fdd8b513b38aae0c47dbe987f243b21e4",
    ("paper-depth-1", 0): "e5f0a24db85435539c3f99541d0ee2a5a870a28730f5ad31312f606e24ce8331",
    ("paper-depth-1", 3): "7b0dbea1739c7ea917b4c8debf3f62a95ccf80dbc57b3cec983d4b7fbdae9223",
}
# The same with sionna-rt 2.2.0 installed (its version is part of the key).
SIONNA_KEYS = {
    ("paper", 0): "6692fe7fb4a4e65d0326e2c5005cde5800a481940023afe7b87222f4ca05ca6c",
    ("paper", 3): "6b6578b2dd6f2227d6cd41e6dd839b20949e3df712c3e04d3467288247c4b095",
    ("converged", 0): "4345d89222baa0ec86f52a9bc760c83f24ccff8cd70e758447e32c7d7f97cd4c",
    ("converged", 3): "5855337cde1c0b07e1c48da55b22fcdda97faa6b8fed5d64a86268c04a16ca6c",
}


def _sionna_rt_version() -> str | None:
    try:
        return version("sionna-rt")
    except PackageNotFoundError:
        return None


@pytest.fixture(scope="module")
def geometry():
    boxes = np.array([shapely.box(-40, -40, -10, 10), shapely.box(20, 5, 45, 60)], dtype=object)
    mesh = SceneMesh.concatenate(
        [
            ground_plane((-100, -100, 100, 100)),
            extrude_parts(boxes, np.zeros(2), np.array([25.0, 40.0])),
        ]
    )
    return SceneGeometry.from_mesh(mesh, *MATERIALS, "scene-hash-1")


def test_both_engines_are_radio_solvers():
    for solver in (EmbreeSolver(RADIO), SionnaSolver(RADIO)):
        assert isinstance(solver, RadioSolver)
        assert isinstance(solver.with_fidelity("converged"), RadioSolver)
        assert solver.with_fidelity("converged").mode == "converged"


def test_the_registry_lists_the_engines_and_builds_their_solvers():
    assert engine_names() == ("embree", "sionna")
    solver = solver_for("embree", RADIO, "converged")
    assert isinstance(solver, EmbreeSolver) and solver.mode == "converged"
    assert solver_for("embree", RADIO).mode == RADIO.fidelity


def test_an_unknown_engine_is_refused_naming_it_and_the_registered_ones():
    with pytest.raises(RadioMapError, match=r"engine 'mitsuba' is not one of embree, sionna\."):
        solver_for("mitsuba", RADIO, "paper")


def test_a_registered_engine_is_found_by_name(monkeypatch):
    monkeypatch.setattr(engines, "_ENGINES", dict(engines._ENGINES))
    register_engine("constant", lambda radio, fidelity: _ConstantSolver(radio))
    assert engine_names() == ("embree", "sionna", "constant")
    assert isinstance(solver_for("constant", RADIO, "paper"), _ConstantSolver)
    with pytest.raises(RadioMapError, match="engine 'embree' is registered already"):
        register_engine("embree", lambda radio, fidelity: _ConstantSolver(radio))


def test_the_sionna_engine_is_loaded_only_when_asked_for():
    """Nothing of Sionna is imported by the factories, the stages or the environment:
    only a Sionna solver asked for by name needs the extra."""
    code = (
        "import sys\n"
        "import sparsepilot.env.sparsepilot_env, sparsepilot.propagation.lattice\n"
        "import sparsepilot.propagation.lookup, sparsepilot.propagation.stage\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('sionna', 'drjit', 'mitsuba') or m.endswith('sionna_engine')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    try:
        check_sionna()
    except RadioMapError:
        with pytest.raises(RadioMapError, match="sionna"):
            solver_for("sionna", RADIO, "paper")
    else:
        assert isinstance(solver_for("sionna", RADIO, "paper"), SionnaSolver)


PROPAGATION = Path(__file__).resolve().parents[1] / "sparsepilot" / "propagation"


def _propagation_imports(path: Path) -> set[str]:
    """The modules of ``sparsepilot.propagation`` that ``path`` imports, anywhere in it
    (inside functions and under ``TYPE_CHECKING`` included)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            out |= {node.module.split(".")[0]} if node.module else {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[:2] == ["sparsepilot", "propagation"]:
                out |= {parts[2]} if len(parts) > 2 else {a.name for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {
                a.name.split(".")[2]
                for a in node.names
                if a.name.startswith("sparsepilot.propagation.")
            }
    return out


def test_the_propagation_modules_import_one_another_without_a_cycle():
    graph = {p.stem: _propagation_imports(p) for p in PROPAGATION.glob("*.py")}
    try:
        tuple(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as exc:
        pytest.fail(f"an import cycle: {' -> '.join(exc.args[1])}")
    assert "cache" not in graph["solver"] and "solver" in graph["cache"]


@pytest.mark.parametrize("module", ["cache", "solver"])
def test_the_cache_and_the_solver_contract_each_import_alone(module):
    code = (
        f"import sys, sparsepilot.propagation.{module}\n"
        f"print('sparsepilot.propagation.cache' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(module == "cache")


def test_embree_keys_of_existing_entries_are_unchanged():
    solvers = {
        "paper": EmbreeSolver(RADIO, "paper"),
        "converged": EmbreeSolver(RADIO, "converged"),
        "paper-depth-1": EmbreeSolver(
            dataclasses.replace(RADIO, max_depth=1, samples_per_tx=20_000), "paper"
        ),
    }
    for (name, seed), key in EMBREE_KEYS.items():
        assert map_key("scene-hash-1", solvers[name], TX, GRID, seed, MATERIALS) == key


def test_sionna_keys_of_existing_entries_are_unchanged():
    if _sionna_rt_version() != "2.2.0":  # the version pyproject.toml's sionna extra pins
        skip_or_fail(
            f"the recorded Sionna keys are sionna-rt 2.2.0's, not {_sionna_rt_version()}'s"
        )
    solvers = {
        "paper": SionnaSolver(RADIO, "paper"),
        "converged": SionnaSolver(
            RADIO, "converged", reference_samples=4_000_000, reference_seeds=3
        ),
    }
    for (name, seed), key in SIONNA_KEYS.items():
        assert map_key("scene-hash-1", solvers[name], TX, GRID, seed, MATERIALS) == key


@dataclasses.dataclass(frozen=True)
class _ConstantSolver:
    """A third engine, unknown to the cache: a constant path gain."""

    radio: RadioParams
    gain: float = 1e-9
    calls: list = dataclasses.field(default_factory=list, compare=False)

    mode = "paper"
    seeded = False

    def __call__(self, geometry, tx, grid, seed=0):
        self.calls.append(seed)
        return RadioMap(
            grid,
            tx,
            np.full(grid.shape, self.gain),
            np.zeros(grid.shape, bool),
            self.radio.rss_clip_dbm,
            {"engine": "constant", "fidelity": "paper"},
        )

    def rss_at(self, geometry, tx, points, grid, seed=0, cache=None):
        raise NotImplementedError

    def cache_key(self):
        return {"engine": "constant", "gain": self.gain}

    def with_fidelity(self, fidelity):
        return self


def test_the_cache_serves_any_radio_solver_by_its_cache_key(tmp_path, geometry):
    solver = _ConstantSolver(RADIO)
    assert isinstance(solver, RadioSolver)
    cache = RadioMapCache(tmp_path)
    first = cache.get(solver, geometry, TX, GRID, seed=1)
    again = cache.get(solver, geometry, TX, GRID, seed=2)  # not seeded: the same entry
    assert solver.calls == [1] and again.metadata.get("cached")
    np.testing.assert_allclose(again.path_gain, first.path_gain)
    other = _ConstantSolver(RADIO, gain=2e-9)
    assert map_key("h", other, TX, GRID, 0) != map_key("h", solver, TX, GRID, 0)
    assert cache.find(other, geometry, TX, GRID) is None


def test_radio_key_leaves_out_what_does_not_change_the_path_gain():
    louder = dataclasses.replace(
        RADIO,
        tx_power_dbm=20.0,
        rss_clip_dbm=(-150.0, 0.0),
        uav_lattice_xy_m=10.0,
        fidelity="converged",
    )
    assert radio_key(louder, "paper") == radio_key(RADIO, "paper")
    assert "samples_per_tx" not in radio_key(RADIO, "converged")
    assert "converged_subsamples" not in radio_key(RADIO, "paper")


def _planted(cache: RadioMapCache, solver, geometry, value: float) -> RadioMap:
    """A map stored under ``solver``'s key that no engine would compute: whatever reads
    it back was served from the cache."""
    planted = RadioMap(
        GRID,
        TX,
        np.full(GRID.shape, value),
        np.zeros(GRID.shape, bool),
        RADIO.rss_clip_dbm,
        {"fidelity": solver.mode, "engine": "planted"},
    )
    cache.put(map_key(geometry.content_hash, solver, TX, GRID, 0, geometry.materials), planted)
    return planted


POINTS = np.array([[0.0, -50.0, 1.5], [70.0, 70.0, 1.5], [-90.0, 30.0, 1.5]])


def test_paper_rss_at_is_served_from_the_cache(tmp_path, geometry):
    solver = EmbreeSolver(dataclasses.replace(RADIO, samples_per_tx=20_000), "paper")
    cache = RadioMapCache(tmp_path)
    planted = _planted(cache, solver, geometry, 1e-10)
    np.testing.assert_allclose(
        solver.rss_at(geometry, TX, POINTS, GRID, cache=cache), planted.rss_at(POINTS), rtol=1e-6
    )
    # Absent from the cache: computed once, stored, then read.
    elsewhere = RadioMapCache(tmp_path / "other")
    first = solver.rss_at(geometry, TX, POINTS, GRID, seed=4, cache=elsewhere)
    assert len(elsewhere.entries()) == 1
    np.testing.assert_allclose(first, elsewhere.get(solver, geometry, TX, GRID, 4).rss_at(POINTS))
    assert elsewhere.get(solver, geometry, TX, GRID, 4).metadata.get("cached")
    # Without a cache, the map is computed (the same estimator, the same seed).
    np.testing.assert_allclose(solver.rss_at(geometry, TX, POINTS, GRID, seed=4), first, atol=1e-4)


def test_converged_rss_at_is_evaluated_at_the_points_not_cached(tmp_path, geometry):
    solver = EmbreeSolver(RADIO, "converged")
    cache = RadioMapCache(tmp_path)
    _planted(cache, solver, geometry, 1e-10)
    got = solver.rss_at(geometry, TX, POINTS, GRID, cache=cache)
    np.testing.assert_allclose(got, solver.rss_at(geometry, TX, POINTS, GRID))
    assert len(cache.entries()) == 1


@pytest.mark.parametrize("fidelity", ["paper", "converged"])
def test_sionna_rss_at_is_served_from_the_cache(tmp_path, geometry, fidelity):
    if _sionna_rt_version() is None:
        skip_or_fail("sionna-rt is not installed")
    # The planted map is read: Sionna never runs (the geometry has no scene XML at all).
    solver = SionnaSolver(RADIO, fidelity)
    cache = RadioMapCache(tmp_path)
    planted = _planted(cache, solver, geometry, 3e-11)
    np.testing.assert_allclose(
        solver.rss_at(geometry, TX, POINTS, GRID, cache=cache), planted.rss_at(POINTS), rtol=1e-6
    )


def test_sionna_scenes_are_explicit_shared_and_pickle_empty():
    solver = SionnaSolver(RADIO, "paper")
    assert isinstance(solver.scenes, SionnaScenes) and len(solver.scenes) == 0
    assert solver.with_fidelity("converged").scenes is solver.scenes
    assert dataclasses.replace(solver, radio=RADIO).scenes is solver.scenes
    assert SionnaSolver(RADIO, "paper") == solver  # the scenes take no part in equality
    assert SionnaSolver(RADIO).scenes is not solver.scenes  # one per solver built apart
    solver.scenes._loaded[("h", "x.xml")] = ("scene", "solver")  # as if one were loaded
    copy = pickle.loads(pickle.dumps(solver))
    assert copy == solver and len(copy.scenes) == 0 and len(solver.scenes) == 1
    solver.scenes.clear()
    assert len(solver.scenes) == 0


def test_sionna_needs_the_scene_xml(geometry):
    with pytest.raises(RadioMapError, match="scene XML"):
        SionnaSolver(RADIO).scenes.path_gain(geometry, TX, GRID, RADIO, 1000, 0)


def test_sionna_maps_do_not_depend_on_an_earlier_call(town, small):
    """Two solvers of different carriers and antennas sharing one SionnaScenes: each map
    is the one a solver of its own gets (Sionna keeps carrier, arrays and transmitters on
    the scene; every call sets them all)."""
    try:
        check_sionna()
    except RadioMapError as exc:
        skip_or_fail(str(exc))
    geometry = geometry_from_scene(town)
    grid = grid_for(town.half_size_m, small.radio)
    tx = uav_transmitter((20.0, -30.0, 120.0), small.radio)
    shared = SionnaScenes()
    a = SionnaSolver(small.radio, "paper", scenes=shared)
    b = SionnaSolver(
        dataclasses.replace(small.radio, carrier_frequency_hz=5.8e9), "paper", scenes=shared
    )
    b(geometry, dataclasses.replace(tx, pattern="iso", name="other"), grid)
    after = a(geometry, tx, grid).path_gain
    alone = SionnaSolver(small.radio, "paper")(geometry, tx, grid).path_gain
    assert len(shared) == 1
    # Dr.Jit's parallel atomic adds sum in varying order: equal to float precision.
    np.testing.assert_allclose(after, alone, rtol=1e-4, atol=1e-30)
