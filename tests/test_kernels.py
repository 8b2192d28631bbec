"""The compiled per-ray kernels (sparsepilot.propagation.kernels) against numpy.

The oracles: the closed-form slab coefficients (``materials.slab_coefficients``), and
a numpy implementation of the same work (surface coefficients, reflection, transmission
and the whole paper estimator), kept here only as the oracle.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from sparsepilot.propagation import geometry as geometry_module
from sparsepilot.propagation.geometry import SURFACE_OFFSET_M, SceneGeometry
from sparsepilot.propagation.grid import RadioGrid
from sparsepilot.propagation.interaction import _COS_GRID, slab_tables
from sparsepilot.propagation.kernels import (
    footprint_hits,
    reflect_fields,
    settle,
    straight_step,
    trace_slice,
)
from sparsepilot.propagation.materials import RadioMaterial, slab_coefficients
from sparsepilot.propagation.paper import (
    _first_cast,
    _initial_rays,
    fibonacci_directions,
    paper_path_gain,
)
from sparsepilot.propagation.transmitter import Transmitter
from sparsepilot.scene.mesh import SceneMesh, extrude_parts, ground_plane

F = 3.5e9
LAMBDA = 299_792_458.0 / F
GROUND = RadioMaterial("itu_medium_dry_ground", 1.0)
CONCRETE = RadioMaterial("itu_concrete", 0.2)


# --- the numpy oracle (propagation/interaction.py as it was) -----------------------------


@dataclasses.dataclass(frozen=True)
class Coefficients:
    normal: np.ndarray  # [n, 3], facing the incoming wave
    cos_theta: np.ndarray  # [n]
    s: np.ndarray  # [n, 3]
    r_te: np.ndarray  # [n] complex
    r_tm: np.ndarray
    t_te: np.ndarray
    t_tm: np.ndarray

    def take(self, index):
        return Coefficients(
            *(
                getattr(self, f)[index]
                for f in ("normal", "cos_theta", "s", "r_te", "r_tm", "t_te", "t_tm")
            )
        )

    @property
    def reflectance(self):
        return np.abs(self.r_te) ** 2 + np.abs(self.r_tm) ** 2

    @property
    def transmittance(self):
        return np.abs(self.t_te) ** 2 + np.abs(self.t_tm) ** 2


def surface_coefficients(geometry, triangles, directions, frequency_hz):
    normal = geometry.normals[triangles]
    facing = np.sum(normal * directions, axis=1)
    normal = normal * -np.sign(np.where(facing == 0, -1.0, facing))[:, None]
    cos_theta = np.clip(-np.sum(normal * directions, axis=1), 0.0, 1.0)
    s = np.cross(directions, normal)
    norm = np.linalg.norm(s, axis=1)
    fallback = np.cross(normal, np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
    s = np.where(norm[:, None] > 1e-9, s, fallback)
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    coefficients = [np.zeros(len(triangles), complex) for _ in range(4)]
    tables = slab_tables(geometry.materials, frequency_hz)
    kinds = geometry.material_index[triangles]
    for k in range(len(geometry.materials)):
        sel = kinds == k
        if sel.any():
            table = tables[k].T  # [4, m]
            x = cos_theta[sel] * (len(_COS_GRID) - 1)
            i = np.minimum(x.astype(np.int64), len(_COS_GRID) - 2)
            f = x - i
            values = table[:, i] * (1 - f) + table[:, i + 1] * f
            for out, value in zip(coefficients, values):
                out[sel] = value
    return Coefficients(normal, cos_theta, s, *coefficients)


def _components(field, directions, c):
    p_in = np.cross(c.s, directions)
    return (np.einsum("ij,ij->i", field, c.s), np.einsum("ij,ij->i", field, p_in), p_in)


def reflect(field, directions, c):
    e_s, e_p, _ = _components(field, directions, c)
    out = directions + 2.0 * c.cos_theta[:, None] * c.normal
    p_out = np.cross(c.s, out)
    return (c.r_te * e_s)[:, None] * c.s + (c.r_tm * e_p)[:, None] * p_out, out


def transmit(field, directions, c):
    e_s, e_p, p_in = _components(field, directions, c)
    return (c.t_te * e_s)[:, None] * c.s + (c.t_tm * e_p)[:, None] * p_in


# --- the kernels ---------------------------------------------------------------------------


def _town(half=200.0) -> SceneGeometry:
    boxes = [
        (-80, -60, -40, -20, 30.0),
        (30, 20, 70, 90, 45.0),
        (-20, 60, 10, 80, 12.0),
        (50, -90, 90, -50, 60.0),
        (-150, 100, -120, 160, 25.0),
    ]
    polys = np.array([shapely.box(*b[:4]) for b in boxes], dtype=object)
    mesh = SceneMesh.concatenate(
        [
            ground_plane((-half, -half, half, half)),
            extrude_parts(polys, np.zeros(len(boxes)), np.array([b[4] for b in boxes])),
        ]
    )
    return SceneGeometry.from_mesh(mesh, GROUND, CONCRETE, "kernels")


@pytest.fixture(scope="module")
def town():
    return _town()


def _random_hits(geometry, n, seed):
    """Rays from random points above the town towards random points on it: origins,
    unit directions, random complex fields perpendicular to them, and Embree's hits."""
    rng = np.random.default_rng(seed)
    o = np.column_stack([rng.uniform(-190, 190, (n, 2)), rng.uniform(5, 120, n)])
    target = np.column_stack([rng.uniform(-190, 190, (n, 2)), rng.uniform(0, 50, n)])
    d = target - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    e = rng.normal(size=(n, 3)) + 1j * rng.normal(size=(n, 3))
    e -= np.sum(e * d, axis=1, keepdims=True) * d  # transverse
    o32, d32 = np.ascontiguousarray(o, np.float32), np.ascontiguousarray(d, np.float32)
    tfar, prim = geometry.cast(o32, d32)
    hit = prim >= 0
    return o[hit], d[hit], e[hit], tfar[hit], prim[hit]


def _one_bounce(geometry, o, d, e, tfar, prim, u, specular=True, refraction=True):
    """The kernel's next generation for hits ``(o, d, e, tfar, prim)`` and draws ``u``."""
    m = len(o)
    out = (
        np.zeros((m, 3)),
        np.zeros((m, 3)),
        np.zeros((m, 3), complex),
        np.zeros((m, 3), np.float32),
        np.zeros((m, 3), np.float32),
    )
    acc = np.zeros(1)
    _, front, back = trace_slice(
        o,
        d,
        e,
        tfar,
        prim,
        False,
        1.5,
        200.0,
        5.0,
        80,
        1.0,
        acc,
        u,
        geometry.normals,
        geometry.triangle_material,
        slab_tables(geometry.materials, F),
        specular,
        refraction,
        SURFACE_OFFSET_M,
        out[0],
        out[1],
        out[2],
        0,
        m,
    )
    size = settle(*out, front, back)
    return front, size, [a[:size] for a in out]


@pytest.mark.parametrize("mode", ["reflect", "refract"])
def test_interaction_matches_the_numpy_reference(town, mode):
    """Forced reflections (u = 0) and refractions (u -> 1) against interaction.py."""
    o, d, e, tfar, prim = _random_hits(town, 4000, seed=1)
    assert len(o) > 2000 and len(np.unique(town.material_index[prim])) == 2
    u = np.zeros(len(o)) if mode == "reflect" else np.full(len(o), np.nextafter(1.0, 0.0))
    front, size, (o2, d2, e2, o32, d32) = _one_bounce(town, o, d, e, tfar, prim, u)
    c = surface_coefficients(town, prim.astype(np.int64), d, F)
    total = c.reflectance + c.transmittance
    pr = c.reflectance / total
    keep = np.flatnonzero(pr > 0) if mode == "reflect" else np.flatnonzero(pr < 1)
    assert size == len(keep) and front == (size if mode == "reflect" else 0)
    hit = o + tfar.astype(np.float64)[:, None] * d
    if mode == "reflect":
        e_ref, d_ref = reflect(e, d, c)
        e_ref = e_ref / np.sqrt(pr)[:, None]
        d_ref = d_ref / np.linalg.norm(d_ref, axis=1, keepdims=True)
        o_ref = hit + SURFACE_OFFSET_M * c.normal
    else:
        e_ref = transmit(e, d, c) / np.sqrt(1.0 - pr)[:, None]
        d_ref, o_ref = d, hit - SURFACE_OFFSET_M * c.normal
    # The same operations in the same order: equal to float rounding (bit for bit
    # where numpy's SIMD loops fuse as the kernel does).
    np.testing.assert_allclose(e2, e_ref[keep], rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(d2, d_ref[keep])
    np.testing.assert_array_equal(o2, o_ref[keep])
    np.testing.assert_array_equal(o32, o2.astype(np.float32))
    np.testing.assert_array_equal(d32, d2.astype(np.float32))


def test_coefficients_match_the_closed_form_slab(town):
    """The field after a bounce, its reweighting undone, is ``a e_s s + b e_p p`` with
    the closed-form ITU slab's ``(a, b) = (r_te, r_tm)`` or ``(t_te, t_tm)`` (the kernel
    interpolates a table of them, within 1e-5)."""
    o, d, e, tfar, prim = _random_hits(town, 3000, seed=2)
    c = surface_coefficients(town, prim.astype(np.int64), d, F)
    pr = c.reflectance / (c.reflectance + c.transmittance)
    p_in = np.cross(c.s, d)
    e_s, e_p = np.sum(e * c.s, axis=1), np.sum(e * p_in, axis=1)
    scale = np.sum(np.abs(e) ** 2, axis=1)
    for mode, u in (("reflect", 0.0), ("refract", np.nextafter(1.0, 0.0))):
        _, size, (_, _, e2, _, _) = _one_bounce(town, o, d, e, tfar, prim, np.full(len(o), u))
        assert size == len(o)
        share = pr if mode == "reflect" else 1.0 - pr
        power = np.sum(np.abs(e2) ** 2, axis=1) * share
        expected = np.zeros(len(o))
        for k, material in enumerate(town.materials):
            sel = town.material_index[prim] == k
            r_te, r_tm, t_te, t_tm = slab_coefficients(
                c.cos_theta[sel], material.permittivity(F), material.thickness_m, LAMBDA
            )
            a, b = (r_te, r_tm) if mode == "reflect" else (t_te, t_tm)
            expected[sel] = np.abs(a * e_s[sel]) ** 2 + np.abs(b * e_p[sel]) ** 2
        top = np.max(expected / scale)
        assert top > 1e-3  # not all vanishingly small
        np.testing.assert_allclose(power / scale, expected / scale, atol=1e-5 * top)


def test_slab_tables_interpolate_the_closed_form_within_1e5():
    cos = np.random.default_rng(6).uniform(0.0, 1.0, 5000)
    tables = slab_tables((GROUND, CONCRETE), F)
    for k, material in enumerate((GROUND, CONCRETE)):
        exact = np.array(
            slab_coefficients(cos, material.permittivity(F), material.thickness_m, LAMBDA)
        )
        interpolated = np.array(
            [
                np.interp(cos, _COS_GRID, tables[k, :, c].real)
                + 1j * np.interp(cos, _COS_GRID, tables[k, :, c].imag)
                for c in range(4)
            ]
        )
        assert np.max(np.abs(interpolated - exact)) < 1e-5


def test_mechanisms_switch_the_draw(town):
    o, d, e, tfar, prim = _random_hits(town, 2000, seed=3)
    u = np.random.default_rng(0).random(len(o))
    front, size, _ = _one_bounce(town, o, d, e, tfar, prim, u, refraction=False)
    assert front == size == len(o)  # every hit reflects
    front, size, (_, d2, _, _, _) = _one_bounce(town, o, d, e, tfar, prim, u, specular=False)
    assert front == 0 and size == len(o)  # every hit goes straight through
    np.testing.assert_array_equal(d2, d)
    assert _one_bounce(town, o, d, e, tfar, prim, u, False, False)[1] == 0


def test_deposits_land_in_their_cells_and_the_closed_upper_edge():
    geometry = _town()
    grid = RadioGrid(200.0, 5.0, 1.5)
    # Straight down through chosen points of the plane, from 10 m up; nothing hit.
    xy = np.array(
        [
            [0.1, 0.1],
            [-199.9, 3.0],
            [200.0, 200.0],
            [200.0, -7.0],
            [-200.0, -200.0],
            [200.1, 0.0],
            [0.0, -200.1],
        ]
    )
    o = np.column_stack([xy, np.full(len(xy), 10.0)])
    d = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
    e = np.tile([1.0 + 0j, 0.0, 0.0], (len(xy), 1))
    tfar, prim = np.zeros(len(xy), np.float32), np.full(len(xy), -1, np.int32)
    acc = np.zeros(grid.n * grid.n)
    count, _, _ = trace_slice(
        o,
        d,
        e,
        tfar,
        prim,
        True,
        grid.height_m,
        grid.half_size_m,
        grid.cell_size_m,
        grid.n,
        2.0,
        acc,
        np.zeros(0),
        geometry.normals,
        geometry.triangle_material,
        slab_tables(geometry.materials, F),
        True,
        True,
        SURFACE_OFFSET_M,
        o,
        d,
        e,
        0,
        0,
    )
    cells = grid.flat_index(xy)
    assert count == 5 and np.all(cells[:5] >= 0) and np.all(cells[5:] == -1)
    expected = np.bincount(cells[:5], weights=np.full(5, 2.0), minlength=acc.size)
    np.testing.assert_array_equal(acc, expected)
    # A hit above the plane stops the ray before it: no deposit.
    prim[:] = 0
    tfar[:] = 5.0
    acc[:] = 0
    assert (
        trace_slice(
            o,
            d,
            e,
            tfar,
            prim,
            True,
            grid.height_m,
            grid.half_size_m,
            grid.cell_size_m,
            grid.n,
            2.0,
            acc,
            np.zeros(0),
            geometry.normals,
            geometry.triangle_material,
            slab_tables(geometry.materials, F),
            True,
            True,
            SURFACE_OFFSET_M,
            o,
            d,
            e,
            0,
            0,
        )[0]
        == 0
    )


# --- the whole estimator against its numpy version --------------------------------------


def _numpy_paper_path_gain(geometry, tx, grid, radio, seed, samples):
    """The paper estimator as it was in numpy (sparsepilot <= embree-3), the oracle."""
    n = samples
    rng = np.random.default_rng(seed)
    weight = 4 * np.pi / n * (LAMBDA / (4 * np.pi)) ** 2 / grid.cell_area_m2
    d0, _, e0 = _initial_rays(
        n,
        tx.pattern,
        tuple(tx.orientation),
        tx.polarization,
        bool(tx.position[2] > max(geometry.top_z, grid.height_m)),
    )
    d, e = d0.copy(), e0.copy()
    o = np.broadcast_to(np.asarray(tx.position, np.float64), d.shape)
    gain = np.zeros(grid.n * grid.n)
    segments = 0
    for depth in range(radio.max_depth + 1):
        t_hit, prim = geometry.intersect(o, d)
        segments += len(o)
        if depth > 0 or radio.los:
            with np.errstate(divide="ignore", invalid="ignore"):
                t_plane = (grid.height_m - o[:, 2]) / d[:, 2]
            crossing = np.flatnonzero((t_plane > 0) & (t_plane < t_hit))
            dc = d[crossing]
            cell = grid.flat_index(o[crossing] + t_plane[crossing, None] * dc)
            inside = cell >= 0
            ec = e[crossing]
            power = (ec.real**2 + ec.imag**2).sum(axis=1) / np.abs(dc[:, 2])
            gain += np.bincount(cell[inside], weights=power[inside] * weight, minlength=gain.size)
        keep = np.flatnonzero(prim >= 0)
        if depth == radio.max_depth or len(keep) == 0:
            break
        o, d, e, t_hit, prim = o[keep], d[keep], e[keep], t_hit[keep], prim[keep]
        c = surface_coefficients(geometry, prim, d, radio.carrier_frequency_hz)
        p_reflect = c.reflectance if radio.specular_reflection else np.zeros(len(d))
        p_refract = c.transmittance if radio.refraction else np.zeros(len(d))
        total = p_reflect + p_refract
        pr = np.divide(p_reflect, total, out=np.zeros_like(total), where=total > 0)
        u = rng.random(len(d))
        reflected = np.flatnonzero((u < pr) & (total > 0))
        refracted = np.flatnonzero((u >= pr) & (total > 0) & (pr < 1))
        hit = o + t_hit[:, None] * d
        c_r, c_t = c.take(reflected), c.take(refracted)
        e_r, d_r = reflect(e[reflected], d[reflected], c_r)
        e_t = transmit(e[refracted], d[refracted], c_t)
        e = np.concatenate(
            [e_r / np.sqrt(pr[reflected])[:, None], e_t / np.sqrt(1.0 - pr[refracted])[:, None]]
        )
        d = np.concatenate([d_r / np.linalg.norm(d_r, axis=1, keepdims=True), d[refracted]])
        o = np.concatenate(
            [
                hit[reflected] + SURFACE_OFFSET_M * c_r.normal,
                hit[refracted] - SURFACE_OFFSET_M * c_t.normal,
            ]
        )
    return gain.reshape(grid.shape), segments


@pytest.mark.parametrize("threads", ["1", "2"])
@pytest.mark.parametrize(
    "z, pattern, mechanisms",
    [
        (60.0, "tr38901", {}),
        (20.0, "iso", {"los": False}),
        (90.0, "iso", {"max_depth": 0}),
        (40.0, "tr38901", {"refraction": False}),
        (70.0, "iso", {"specular_reflection": False, "max_depth": 1}),
    ],
)
def test_paper_map_equals_the_numpy_estimator(
    town, params, monkeypatch, threads, z, pattern, mechanisms
):
    """Same rays, same draws, same cells: the map to float rounding, whether a depth
    is traced in one slice or in many over threads."""
    monkeypatch.setenv("SPARSEPILOT_RAY_THREADS", threads)
    monkeypatch.setattr(geometry_module, "_SLICE_RAYS", 1_000)
    radio = dataclasses.replace(params.radio, **mechanisms)
    grid = RadioGrid(200.0, 5.0, 1.5)
    tx = Transmitter("tx", (13.0, -21.0, z), "uav", 44.0, pattern=pattern)
    gain, stats = paper_path_gain(town, tx, grid, radio, seed=7, samples=30_000)
    expected, segments = _numpy_paper_path_gain(town, tx, grid, radio, 7, 30_000)
    assert stats["segments"] == segments
    np.testing.assert_array_equal(gain > 0, expected > 0)
    np.testing.assert_allclose(gain, expected, rtol=1e-12, atol=0)


def test_maps_do_not_depend_on_the_buffers_left_by_another(town, params):
    """Reused buffers (per thread): a map after a larger and a different one is the same."""
    grid = RadioGrid(200.0, 5.0, 1.5)
    tx = Transmitter("tx", (5.0, 5.0, 50.0), "uav", 44.0)
    first, _ = paper_path_gain(town, tx, grid, params.radio, seed=1, samples=20_000)
    paper_path_gain(
        town,
        Transmitter("b", (-30.0, 40.0, 80.0), "uav", 44.0),
        RadioGrid(100.0, 2.5, 1.5),
        params.radio,
        seed=2,
        samples=50_000,
    )
    again, _ = paper_path_gain(town, tx, grid, params.radio, seed=1, samples=20_000)
    np.testing.assert_array_equal(first, again)


def test_threaded_casts_and_the_indoor_memo(town, monkeypatch):
    rng = np.random.default_rng(4)
    o = np.column_stack([rng.uniform(-190, 190, (50_000, 2)), rng.uniform(1, 80, 50_000)])
    d = rng.normal(size=(50_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    monkeypatch.setenv("SPARSEPILOT_RAY_THREADS", "1")
    t1, p1 = town.intersect(o, d)
    hidden1 = town.occluded(o, o + 30 * d)
    monkeypatch.setenv("SPARSEPILOT_RAY_THREADS", "3")
    t3, p3 = town.intersect(o, d)
    np.testing.assert_array_equal(p1, p3)
    np.testing.assert_array_equal(t1, t3)
    np.testing.assert_array_equal(hidden1, town.occluded(o, o + 30 * d))
    points = RadioGrid(200.0, 5.0, 1.5).cell_points()
    first = town.indoor_mask(points)
    assert first.any() and not first.all()
    first[:] = False  # the caller's copy
    np.testing.assert_array_equal(town.indoor_mask(points), town._indoor(points))


def test_first_rays_culled_above_the_horizon_miss_everything(town):
    """The first generation's upward rays steeper than every triangle around the
    transmitter are not cast: each of them, cast, meets nothing."""
    n = 20_000
    d32 = fibonacci_directions(n).astype(np.float32)
    rng = np.random.default_rng(5)
    culled_any = 0
    for z in (5.0, 13.0, 31.0, 46.0, 59.0, 61.0, 100.0):
        x, y = rng.uniform(-190, 190, 2)
        if town.indoor_mask(np.array([[x, y, z]]))[0]:
            continue
        tx = Transmitter("tx", (float(x), float(y), z), "uav", 44.0)
        index = _first_cast(town, tx, n)
        culled = np.setdiff1d(np.arange(n), np.arange(n) if index is None else index)
        assert np.all(d32[culled, 2] > 0)
        _, prim = town.cast(
            np.tile(np.float32([x, y, z]), (len(culled), 1)), np.ascontiguousarray(d32[culled])
        )
        assert np.all(prim < 0)
        culled_any += len(culled)
    assert culled_any > n  # most upward rays are culled


def test_converged_kernels_match_the_numpy_reference(town):
    """reflect_fields and straight_step (one slab crossing) against interaction.py as
    it was."""
    o, d, e, tfar, prim = _random_hits(town, 3000, seed=8)
    c = surface_coefficients(town, prim.astype(np.int64), d, F)
    tables = slab_tables(town.materials, F)
    e_out, d_out = np.empty_like(e), np.empty_like(d)
    reflect_fields(
        prim.astype(np.int64), d, e, town.normals, town.triangle_material, tables, e_out, d_out
    )
    e_ref, d_ref = reflect(e, d, c)
    np.testing.assert_allclose(e_out, e_ref, rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(d_out, d_ref)
    # Receivers 10 m beyond each hit: the path crosses the slab and goes on.
    m = len(o)
    active, remaining = np.arange(m), tfar.astype(np.float64) + 10.0
    o2, e2 = o.copy(), e.copy()
    gain = np.zeros(m)
    o32, d32 = np.zeros((m, 3), np.float32), np.zeros((m, 3), np.float32)
    k = straight_step(
        active,
        tfar,
        prim,
        True,
        False,
        o2,
        d,
        e2,
        remaining.copy(),
        remaining,
        LAMBDA,
        gain,
        town.normals,
        town.triangle_material,
        tables,
        SURFACE_OFFSET_M,
        active,
        o32,
        d32,
    )
    assert k == m and not gain.any()
    np.testing.assert_allclose(e2, transmit(e, d, c), rtol=1e-13, atol=1e-15)
    step = tfar.astype(np.float64) + SURFACE_OFFSET_M
    np.testing.assert_array_equal(o2, o + step[:, None] * d)
    np.testing.assert_array_equal(o32, o2.astype(np.float32))
    # Arrived (the hit beyond the receiver): the free-space gain of |E|^2.
    gain[:] = 0
    straight_step(
        np.arange(m),
        tfar,
        prim,
        True,
        False,
        o.copy(),
        d,
        e.copy(),
        tfar.astype(np.float64) - 1.0,
        np.full(m, 50.0),
        LAMBDA,
        gain,
        town.normals,
        town.triangle_material,
        tables,
        SURFACE_OFFSET_M,
        np.arange(m),
        o32,
        d32,
    )
    np.testing.assert_allclose(
        gain, np.sum(np.abs(e) ** 2, axis=1) * (LAMBDA / (4 * np.pi * 50.0)) ** 2, rtol=1e-14
    )


def test_footprint_hits_match_the_numpy_reference():
    rng = np.random.default_rng(9)
    w, m, c = 40, 500, 6000
    points = np.column_stack([rng.uniform(-100, 100, (m, 2)), np.full(m, 1.5)])
    footprint = rng.uniform(-100, 100, (w, 3, 2))
    source = np.column_stack([rng.uniform(-100, 100, (w, 2)), rng.uniform(10, 60, w)])
    plane_n = rng.normal(size=(w, 3))
    plane_n /= np.linalg.norm(plane_n, axis=1, keepdims=True)
    plane_v = source + rng.uniform(-30, 30, (w, 3))
    cand_wall, cand_cell = rng.integers(0, w, c), rng.integers(0, m, c)
    keep, s = footprint_hits(points, footprint, source, plane_n, plane_v, cand_wall, cand_cell)
    q, f = points[cand_cell, :2], footprint[cand_wall]
    edge = [
        (f[:, (k + 1) % 3, 0] - f[:, k, 0]) * (q[:, 1] - f[:, k, 1])
        - (f[:, (k + 1) % 3, 1] - f[:, k, 1]) * (q[:, 0] - f[:, k, 0])
        for k in range(3)
    ]
    inside = ((edge[0] >= 0) & (edge[1] >= 0) & (edge[2] >= 0)) | (
        (edge[0] <= 0) & (edge[1] <= 0) & (edge[2] <= 0)
    )
    src, pn = source[cand_wall], plane_n[cand_wall]
    s_ref = np.einsum("ij,ij->i", plane_v[cand_wall] - src, pn) / np.einsum(
        "ij,ij->i", points[cand_cell] - src, pn
    )
    expected = np.flatnonzero(inside & (s_ref > 0) & (s_ref < 1))
    assert 50 < len(expected) < c
    np.testing.assert_array_equal(keep, expected)
    np.testing.assert_allclose(s, s_ref[expected], rtol=1e-14)  # einsum sums its own way
