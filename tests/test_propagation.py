"""Physics oracles for the Embree engine: Friis, two-ray, image method, slabs, units."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from sparsepilot.errors import RadioMapError
from sparsepilot.propagation.antenna import field_world, rotation_matrix, tr38901_gain_db
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.geometry import SceneGeometry
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.materials import RadioMaterial, fresnel_coefficients, slab_coefficients
from sparsepilot.propagation.paper import fibonacci_directions, paper_path_gain
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.scene.mesh import GROUND, SceneMesh, extrude_parts, ground_plane

F = 3.5e9
LAMBDA = 299_792_458.0 / F
GROUND_MAT = RadioMaterial("itu_medium_dry_ground", 1.0)
CONCRETE = RadioMaterial("itu_concrete", 0.2)


def friis(d):
    return (LAMBDA / (4 * np.pi * d)) ** 2


def _geometry(boxes=(), with_ground=False, half=200.0) -> SceneGeometry:
    meshes = []
    if with_ground:
        meshes.append(ground_plane((-half, -half, half, half)))
    if boxes:
        polys = np.array([shapely.box(*b[:4]) for b in boxes], dtype=object)
        meshes.append(extrude_parts(polys, np.zeros(len(boxes)), np.array([b[4] for b in boxes])))
    if not meshes:  # Embree needs one triangle: a speck far outside the region
        meshes.append(
            SceneMesh(
                np.array([[9e3, 9e3, 0], [9e3 + 1, 9e3, 0], [9e3, 9e3 + 1, 0]]),
                np.array([[0, 1, 2]]),
                np.array([GROUND], np.uint8),
            )
        )
    return SceneGeometry.from_mesh(SceneMesh.concatenate(meshes), GROUND_MAT, CONCRETE, "test")


@pytest.fixture()
def radio(params):
    """Isotropic, and converged receivers as points (no averaging over the cell)."""
    return dataclasses.replace(params.radio, antenna_pattern="iso", converged_subsamples=1)


def _iso(position, kind="uav"):
    return Transmitter("tx", position, kind, 44.0, pattern="iso")


# --- units and building blocks ----------------------------------------------------------


def test_materials_match_closed_forms():
    eta = CONCRETE.permittivity(F)
    # ITU-R P.2040 concrete at 3.5 GHz: eps_r = 5.24, sigma = 0.0462 * 3.5^0.7822 S/m.
    sigma = 0.0462 * 3.5**0.7822
    assert eta.real == pytest.approx(5.24)
    assert -eta.imag == pytest.approx(sigma / (8.8541878128e-12 * 2 * np.pi * F))
    r_te, r_tm = fresnel_coefficients(np.array([1.0]), eta)
    normal = (1 - np.sqrt(eta)) / (1 + np.sqrt(eta))
    assert r_te[0] == pytest.approx(normal) and r_tm[0] == pytest.approx(-normal)
    # A thick lossy slab is a half-space: the far face's echo dies inside it.
    r_te_s, r_tm_s, t_te, _ = slab_coefficients(np.array([0.7]), eta, 5.0, LAMBDA)
    half = fresnel_coefficients(np.array([0.7]), eta)
    assert r_te_s[0] == pytest.approx(half[0][0], abs=1e-6) and abs(t_te[0]) < 1e-6
    # Passive: nothing comes out stronger than it went in, at any angle.
    cos = np.linspace(0.01, 1, 50)
    r_te, r_tm, t_te, t_tm = slab_coefficients(cos, eta, 0.2, LAMBDA)
    assert np.all(np.abs(r_te) ** 2 + np.abs(t_te) ** 2 <= 1 + 1e-9)
    assert np.all(np.abs(r_tm) ** 2 + np.abs(t_tm) ** 2 <= 1 + 1e-9)


def test_tr38901_pattern_in_degrees_and_radians():
    assert tr38901_gain_db(np.array([np.pi / 2]), np.array([0.0]))[0] == pytest.approx(8.0)
    # The 3 dB beamwidth is 65 degrees: half of it off boresight costs 3 dB.
    assert tr38901_gain_db(np.array([np.pi / 2]), np.radians([32.5]))[0] == pytest.approx(5.0)
    assert tr38901_gain_db(np.array([np.pi / 2]), np.array([np.pi]))[0] == pytest.approx(-22.0)
    # A UAV's boresight points down: straight down gets the full 8 dBi; the horizon is
    # 90 degrees off boresight in the element's vertical cut: 8 - 12 (90 / 65)^2 dBi.
    down = field_world(
        np.array([[0.0, 0.0, -1.0], [1.0, 0, 0]]), "tr38901", rotation_matrix(0.0, np.pi / 2, 0.0)
    )
    assert 10 * np.log10(np.sum(np.abs(down) ** 2, axis=1)) == pytest.approx(
        [8.0, 8.0 - 12 * (90 / 65) ** 2]
    )


def test_fibonacci_directions_are_sionnas_lattice():
    d = fibonacci_directions(1000)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert d[0, 2] == pytest.approx(1.0) and d[-1, 2] == pytest.approx(-1.0)
    assert abs(d.mean(axis=0)).max() < 2e-3  # uniform on the sphere


# --- free space ------------------------------------------------------------------------


def test_converged_free_space_is_friis(radio):
    geometry = _geometry()
    grid = RadioGrid(100.0, 5.0, 1.5)
    tx = _iso((3.0, -7.0, 40.0))
    radio_map = EmbreeSolver(radio, "converged")(geometry, tx, grid)
    d = np.linalg.norm(grid.cell_points() - np.array(tx.position), axis=1)
    expected_db = 10 * np.log10(friis(d)).reshape(grid.shape)
    assert np.max(np.abs(radio_map.path_gain_db - expected_db)) <= 0.1
    # dBm is power plus path gain in dB, clipped.
    assert radio_map.rss_dbm[20, 20] == pytest.approx(44.0 + expected_db[20, 20])


def test_converged_cells_average_over_subpoints_at_shadow_edges(radio):
    """A cell a shadow edge crosses holds the mean over its sub-points; others the centre."""
    geometry = _geometry(boxes=[(20.0, -2.5, 40.0, 2.5, 60.0)])
    grid = RadioGrid(100.0, 5.0, 1.5)
    tx = _iso((0.0, 0.0, 30.0))
    r = dataclasses.replace(radio, specular_reflection=False, refraction=False)
    averaged = EmbreeSolver(dataclasses.replace(r, converged_subsamples=2), "converged")(
        geometry, tx, grid
    ).path_gain.reshape(-1)
    point = EmbreeSolver(r, "converged")
    centres = grid.cell_points()
    subs = [
        point.rss_at(geometry, tx, centres + [dx, dy, 0.0], grid)
        for dx in (-1.25, 1.25)
        for dy in (-1.25, 1.25)
    ]
    mean = np.mean([10 ** ((v - 44.0) / 10) * (v > -140) for v in subs], axis=0)
    centre = 10 ** ((point.rss_at(geometry, tx, centres, grid) - 44.0) / 10)
    partly_lit = (np.min(subs, axis=0) == -140.0) & (np.max(subs, axis=0) > -140.0)
    assert partly_lit.sum() > 5  # the box's shadow edges cross some cells
    np.testing.assert_allclose(averaged[partly_lit], mean[partly_lit], rtol=1e-6)
    far = np.linalg.norm(centres[:, :2] - [-60.0, -60.0], axis=1) < 20  # smooth free space
    np.testing.assert_allclose(averaged[far], centre[far], rtol=1e-9)


def test_paper_free_space_is_unbiased(radio):
    """Sionna's estimator converges to the cell average of Friis."""
    geometry = _geometry()
    grid = RadioGrid(100.0, 5.0, 1.5)
    tx = _iso((0.0, 0.0, 30.0))
    gain, _ = paper_path_gain(geometry, tx, grid, radio, seed=0, samples=2_000_000)
    # Cell averages of Friis by 8 x 8 sub-sampling of each cell.
    sub = (np.arange(8) + 0.5) / 8 * 5.0 - 2.5
    points = grid.cell_points()
    ox, oy = np.meshgrid(sub, sub)
    avg = np.mean(
        [
            friis(np.linalg.norm(points + [dx, dy, 0] - np.array(tx.position), axis=1))
            for dx, dy in zip(ox.ravel(), oy.ravel())
        ],
        axis=0,
    ).reshape(grid.shape)
    near = np.hypot(*np.meshgrid(grid.centers, grid.centers)) < 40
    assert gain[near].sum() == pytest.approx(avg[near].sum(), rel=0.01)
    rel = gain[near] / avg[near]
    assert np.median(np.abs(10 * np.log10(rel))) < 0.5


# --- the ground: two rays --------------------------------------------------------------


def test_ground_plane_is_the_two_ray_model(radio):
    geometry = _geometry(with_ground=True)
    tx = _iso((0.0, 0.0, 30.0))
    solver = EmbreeSolver(dataclasses.replace(radio, refraction=False), "converged")
    x = np.linspace(10.0, 150.0, 15)
    points = np.column_stack([x, np.zeros_like(x), np.full_like(x, 1.5)])
    got = solver.rss_at(geometry, tx, points, RadioGrid(200.0, 5.0, 1.5)) - 44.0
    d1 = np.hypot(x, 28.5)
    d2 = np.hypot(x, 31.5)
    # V-polarised field in the vertical plane of incidence: all of it is TM.
    cos_i = 31.5 / d2
    r_tm = slab_coefficients(cos_i, GROUND_MAT.permittivity(F), 1.0, LAMBDA)[1]
    expected = 10 * np.log10(friis(d1) + np.abs(r_tm) ** 2 * friis(d2))
    np.testing.assert_allclose(got, expected, atol=0.05)


# --- one wall: the image method ---------------------------------------------------------


@pytest.mark.parametrize("polarization, component", [("V", 1), ("H", 0)])
def test_one_wall_is_the_image_method(radio, polarization, component):
    geometry = _geometry(boxes=[(50, -60, 70, 60, 40.0)])
    tx = Transmitter("tx", (0.0, 0.0, 20.0), "uav", 44.0, pattern="iso", polarization=polarization)
    solver = EmbreeSolver(dataclasses.replace(radio, refraction=False), "converged")
    x = np.linspace(5.0, 45.0, 9)
    points = np.column_stack([x, np.zeros_like(x), np.full_like(x, 1.5)])
    got = solver.rss_at(geometry, tx, points, RadioGrid(200.0, 5.0, 1.5)) - 44.0
    image = np.array([100.0, 0.0, 20.0])
    d1 = np.linalg.norm(points - tx.position, axis=1)
    d2 = np.linalg.norm(points - image, axis=1)
    cos_i = (image[0] - points[:, 0]) / d2  # the wall's normal is -x
    # In the vertical plane y = 0, H (phi_hat = y) is TE and V (theta_hat) is TM.
    r = slab_coefficients(cos_i, CONCRETE.permittivity(F), 0.2, LAMBDA)[component]
    expected = 10 * np.log10(friis(d1) + np.abs(r) ** 2 * friis(d2))
    np.testing.assert_allclose(got, expected, atol=0.05)


# --- a receiver behind a tall box -------------------------------------------------------


def test_behind_a_box_gets_only_what_the_mechanisms_allow(radio):
    geometry = _geometry(boxes=[(20, -30, 40, 30, 100.0)])
    tx = _iso((0.0, 0.0, 10.0))
    grid = RadioGrid(200.0, 5.0, 1.5)
    behind = np.array([[70.0, 0.0, 1.5], [90.0, 5.0, 1.5]])
    floor = radio.rss_clip_dbm[0]

    def rss(**mechanisms):
        r = dataclasses.replace(radio, **mechanisms)
        return EmbreeSolver(r, "converged").rss_at(geometry, tx, behind, grid)

    assert np.all(rss(refraction=False, specular_reflection=False) == floor)
    assert np.all(rss(refraction=False) == floor)  # no wall faces both
    through = rss(specular_reflection=False)
    free = 44 + 10 * np.log10(friis(np.linalg.norm(behind - tx.position, axis=1)))
    assert np.all(through > floor) and np.all(through < free - 10)  # two slabs cost > 10 dB
    # One slab crossing fewer than needed: nothing gets through.
    assert np.all(rss(specular_reflection=False, max_depth=1) == floor)
    # The paper estimator agrees on what is possible: no ray reaches with LoS only.
    paper = EmbreeSolver(
        dataclasses.replace(radio, refraction=False, specular_reflection=False), "paper"
    )(geometry, tx, grid)
    assert not paper.reached[
        grid.flat_index(behind)[0] // grid.n, grid.flat_index(behind)[0] % grid.n
    ]


# --- bounds, agreement and determinism on a real scene ---------------------------------


@pytest.fixture(scope="module")
def town():
    boxes = [
        (-80, -60, -40, -20, 30.0),
        (30, 20, 70, 90, 45.0),
        (-20, 60, 10, 80, 12.0),
        (50, -90, 90, -50, 60.0),
    ]
    return _geometry(boxes=boxes, with_ground=True, half=200.0)


def test_no_cell_above_power_plus_antenna_gain(town, params):
    grid = RadioGrid(200.0, 5.0, 1.5)
    tx = Transmitter("tx", (0.0, 0.0, 80.0), "uav", 44.0)
    for fidelity in ("paper", "converged"):
        radio_map = EmbreeSolver(params.radio, fidelity)(town, tx, grid, seed=1)
        points = grid.cell_points()
        nearest = np.linalg.norm(points - tx.position, axis=1) - grid.cell_size_m / np.sqrt(2)
        bound = 4 * 10**0.8 * friis(np.maximum(nearest, 1.0))  # 8 dBi, <= 4 paths
        assert np.all(radio_map.path_gain.reshape(-1) <= bound)
        assert radio_map.rss_dbm.max() <= 44.0 + 8.0


def test_paper_averaged_over_seeds_agrees_with_converged(town, radio):
    # Mechanisms that both modes evaluate completely: depth-1 reflections and two slabs.
    r = dataclasses.replace(radio, max_depth=1)
    grid = RadioGrid(200.0, 5.0, 1.5)
    tx = _iso((10.0, -5.0, 50.0))
    mean = np.mean(
        [paper_path_gain(town, tx, grid, r, seed=s, samples=1_000_000)[0] for s in range(3)], axis=0
    )
    converged = EmbreeSolver(r, "converged")(town, tx, grid).path_gain
    near = np.hypot(*np.meshgrid(grid.centers - 10, grid.centers + 5)) < 150
    assert mean[near].sum() == pytest.approx(converged[near].sum(), rel=0.03)


def test_paper_mode_is_deterministic_per_seed(town, params):
    grid = RadioGrid(200.0, 5.0, 1.5)
    tx = Transmitter("tx", (0.0, 0.0, 60.0), "uav", 44.0)
    solver = EmbreeSolver(params.radio, "paper")
    a, b, c = (solver(town, tx, grid, seed=s).path_gain for s in (3, 3, 4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)  # the draw between reflection and refraction differs


def test_converged_points_agree_with_the_map(town, params):
    grid = RadioGrid(200.0, 5.0, 1.5)
    tx = Transmitter("tx", (-5.0, 15.0, 70.0), "uav", 44.0)
    solver = EmbreeSolver(params.radio, "converged")
    radio_map = solver(town, tx, grid)
    idx = np.random.default_rng(0).choice(grid.n**2, 200, replace=False)
    np.testing.assert_allclose(
        solver.rss_at(town, tx, grid.cell_points()[idx], grid),
        radio_map.rss_dbm.reshape(-1)[idx],
        atol=1e-9,
    )


# --- bad input --------------------------------------------------------------------------


def test_bad_transmitters_and_grids(town, params):
    grid = RadioGrid(200.0, 5.0, 1.5)
    solver = EmbreeSolver(params.radio)
    with pytest.raises(RadioMapError, match="outside the region"):
        solver(town, Transmitter("t", (500.0, 0.0, 50.0), "uav", 44.0), grid)
    with pytest.raises(RadioMapError, match="inside a building"):
        solver(town, Transmitter("t", (-60.0, -40.0, 10.0), "uav", 44.0), grid)
    with pytest.raises(RadioMapError, match="does not divide"):
        RadioGrid(1000.0, 3.0, 1.5)


def test_wall_and_ground_are_four_image_paths(radio):
    """One wall over a ground plane: direct, ground, wall, and wall-then-ground images."""
    geometry = _geometry(boxes=[(50, -60, 70, 60, 40.0)], with_ground=True)
    tx = _iso((0.0, 0.0, 20.0))
    solver = EmbreeSolver(dataclasses.replace(radio, refraction=False), "converged")
    x = np.linspace(5.0, 45.0, 9)
    points = np.column_stack([x, np.zeros_like(x), np.full_like(x, 1.5)])
    got = solver.rss_at(geometry, tx, points, RadioGrid(200.0, 5.0, 1.5)) - 44.0
    eta_g, eta_w = GROUND_MAT.permittivity(F), CONCRETE.permittivity(F)

    def r_tm(cos, eta, thickness):
        return np.abs(slab_coefficients(cos, eta, thickness, LAMBDA)[1]) ** 2

    terms = []
    # V polarisation in the vertical plane y = 0 stays TM at the wall and at the ground.
    for sx, sz in ((0.0, 20.0), (0.0, -20.0), (100.0, 20.0), (100.0, -20.0)):
        dx, dz = points[:, 0] - sx, 1.5 - sz
        length = np.hypot(dx, dz)
        power = friis(length)
        if sz < 0:
            power = power * r_tm(np.abs(dz) / length, eta_g, 1.0)
        if sx > 0:
            power = power * r_tm(np.abs(dx) / length, eta_w, 0.2)
        terms.append(power)
    np.testing.assert_allclose(got, 10 * np.log10(np.sum(terms, axis=0)), atol=0.05)
