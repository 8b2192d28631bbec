"""Converged fidelity: deterministic paths evaluated at every receiver.

The expectation of Sionna's Monte-Carlo estimator is the incoherent sum of the powers
of the ray-optical paths, averaged over a cell; this module evaluates that sum at the
receivers directly, with no sampling holes:

- the straight path, unobstructed (line of sight) or crossing up to ``max_depth`` slabs
  (refraction leaves the direction unchanged, each crossing multiplies the field by the
  slab's transmission coefficients);
- the ground reflection, by the image of the transmitter below the ground plane, both
  legs clear;
- first-order specular reflections off building walls, by the image of the
  transmitter across each wall triangle that rays from the transmitter reach, both legs
  clear.

Not evaluated (residuals against a many-sample Sionna map, quantified by the parity
study): second-order reflections (wall-wall, wall-ground) and reflections combined with
refraction. Receivers are points; a map evaluates them at the cell centres.
"""

from __future__ import annotations

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .antenna import field_world
from .geometry import SURFACE_OFFSET_M, SceneGeometry
from .grid import RadioGrid
from .interaction import reflect, surface_coefficients, transmit
from .paper import fibonacci_directions
from .transmitter import Transmitter

__all__ = ["converged_path_gain", "grid_candidates", "WALL_PROBE_RAYS"]

#: Rays shot to find the wall triangles the transmitter illuminates.
WALL_PROBE_RAYS = 200_000
# Walls reflect towards the ground only below the transmitter; their tops are clipped
# this share of the transmitter's height above the receivers below it, so that a
# wall's reflection footprint on the ground stays bounded (the nearly horizontal
# reflections clipped away land beyond the region or carry little power).
_CLIP_SHARE = 0.1
# A cell whose straight and ground paths differ from a neighbour's by more than this [dB]
# holds a shadow edge and is averaged over sub-points.
_EDGE_DB = 3.0
# Walls whose reflection footprint spans a larger box are skipped [m^2]: walls seen at
# grazing angles whose reflections spread thinly over a kilometre (measured: < 0.1 % of
# the reflected power in Raleigh and Boston).
_MAX_FOOTPRINT_BOX_M2 = 1.0e6


def _free_space(length: np.ndarray, wavelength: float) -> np.ndarray:
    return (wavelength / (4 * np.pi * np.maximum(length, 1e-3))) ** 2


def _straight(geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
              radio: RadioParams, wavelength: float) -> np.ndarray:
    """Line of sight and slab-crossing paths along the straight segment."""
    origin = np.asarray(tx.position, float)
    delta = points - origin
    length = np.linalg.norm(delta, axis=1)
    d = delta / np.maximum(length, 1e-9)[:, None]
    e = field_world(d, tx.pattern, tx.rotation, tx.polarization)
    gain = np.zeros(len(points))
    active = np.arange(len(points))
    o = np.broadcast_to(origin, points.shape).copy()
    remaining = length.copy()
    for crossings in range(radio.max_depth + 1):
        t, prim = geometry.intersect(o[active], d[active])
        clear = t >= remaining[active] - 1e-6
        if crossings > 0 or radio.los:
            done = active[clear]
            gain[done] = np.sum(np.abs(e[done]) ** 2, axis=1) * _free_space(length[done],
                                                                            wavelength)
        blocked = ~clear
        if crossings == radio.max_depth or not radio.refraction or not blocked.any():
            break
        active, t, prim = active[blocked], t[blocked], prim[blocked]
        c = surface_coefficients(geometry, prim, d[active], radio.carrier_frequency_hz)
        e[active] = transmit(e[active], d[active], c)
        step = t + SURFACE_OFFSET_M
        o[active] += step[:, None] * d[active]
        remaining[active] -= step
    return gain


def _ground_reflection(geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
                       radio: RadioParams, wavelength: float) -> np.ndarray:
    origin = np.asarray(tx.position, float)
    image = origin * [1.0, 1.0, -1.0]
    s = origin[2] / (origin[2] + points[:, 2])
    ground = image + s[:, None] * (points - image)
    ground[:, 2] = 0.0
    lifted = ground + [0.0, 0.0, SURFACE_OFFSET_M]
    # The specular point must lie on a ground triangle (not beyond the ground's edge).
    t, prim = geometry.intersect(lifted, np.broadcast_to([0.0, 0.0, -1.0], lifted.shape))
    on_ground = (prim >= 0) & (t < 2 * SURFACE_OFFSET_M)
    on_ground[on_ground] = geometry.material_index[prim[on_ground]] == 0
    ok = on_ground
    ok[ok] = ~geometry.occluded(np.broadcast_to(origin, (int(ok.sum()), 3)), lifted[ok])
    ok[ok] = ~geometry.occluded(lifted[ok], points[ok])
    gain = np.zeros(len(points))
    if not ok.any():
        return gain
    d_in = ground[ok] - origin
    d_in /= np.linalg.norm(d_in, axis=1, keepdims=True)
    e = field_world(d_in, tx.pattern, tx.rotation, tx.polarization)
    ground_triangle = int(np.flatnonzero(geometry.material_index == 0)[0])
    c = surface_coefficients(geometry, np.full(int(ok.sum()), ground_triangle), d_in,
                             radio.carrier_frequency_hz)
    e_r, _ = reflect(e, d_in, c)
    length = np.linalg.norm(points[ok] - image, axis=1)
    gain[ok] = np.sum(np.abs(e_r) ** 2, axis=1) * _free_space(length, wavelength)
    return gain


def _lit_walls(geometry: SceneGeometry, tx: Transmitter) -> np.ndarray:
    """Wall triangles that rays from the transmitter reach first."""
    d = fibonacci_directions(WALL_PROBE_RAYS)
    _, prim = geometry.intersect(np.broadcast_to(np.asarray(tx.position, float), d.shape), d)
    prim = np.unique(prim[prim >= 0])
    walls = prim[(geometry.material_index[prim] != 0) &
                 (np.abs(geometry.normals[prim, 2]) < 0.1)]
    return walls


def _wall_reflections(geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
                      grid_lookup, radio: RadioParams, wavelength: float) -> np.ndarray:
    origin = np.asarray(tx.position, float)
    gain = np.zeros(len(points))
    walls = _lit_walls(geometry, tx)
    if len(walls) == 0:
        return gain
    tri = geometry.vertices[geometry.faces[walls]]  # [w, 3, 3]
    normal = geometry.normals[walls]
    offset = np.einsum("ij,ij->i", origin - tri[:, 0], normal)
    front = offset > 1e-6
    tri, normal, walls, offset = tri[front], normal[front], walls[front], offset[front]
    image = origin - 2 * offset[:, None] * normal  # [w, 3]
    h = points[0, 2]
    top = origin[2] - max(0.05, _CLIP_SHARE * (origin[2] - h))
    clipped = tri.copy()
    clipped[:, :, 2] = np.minimum(clipped[:, :, 2], top)
    # Wall points below the receiver plane reflect nothing down to it.
    clipped[:, :, 2] = np.maximum(clipped[:, :, 2], h + 1e-3)
    scale = (image[:, None, 2] - h) / (image[:, None, 2] - clipped[:, :, 2])
    footprint = image[:, None, :2] + scale[:, :, None] * (clipped[:, :, :2] -
                                                         image[:, None, :2])
    box = np.prod(footprint.max(axis=1) - footprint.min(axis=1), axis=1)
    small = box <= _MAX_FOOTPRINT_BOX_M2
    tri, normal, walls, image, footprint = (a[small] for a in
                                            (tri, normal, walls, image, footprint))
    cand_wall, cand_cell = grid_lookup(footprint)
    if len(cand_cell) == 0:
        return gain
    # A receiver sees the wall's reflection when it lies in the wall's footprint, the
    # central projection of the (clipped) wall triangle from the image onto the plane.
    q = points[cand_cell, :2]
    f = footprint[cand_wall]  # [c, 3, 2]
    edge = [(f[:, (k + 1) % 3, 0] - f[:, k, 0]) * (q[:, 1] - f[:, k, 1]) -
            (f[:, (k + 1) % 3, 1] - f[:, k, 1]) * (q[:, 0] - f[:, k, 0]) for k in range(3)]
    inside = ((edge[0] >= 0) & (edge[1] >= 0) & (edge[2] >= 0)) | \
        ((edge[0] <= 0) & (edge[1] <= 0) & (edge[2] <= 0))
    cand_wall, cand_cell = cand_wall[inside], cand_cell[inside]
    p = points[cand_cell]
    im = image[cand_wall]
    n = normal[cand_wall]
    seg = p - im
    s = np.einsum("ij,ij->i", tri[cand_wall, 0] - im, n) / np.einsum("ij,ij->i", seg, n)
    hit = im + s[:, None] * seg
    ok = (s > 0) & (s < 1)
    if not ok.any():
        return gain
    p, hit, n, im, cells = p[ok], hit[ok], n[ok], im[ok], cand_cell[ok]
    lifted = hit + SURFACE_OFFSET_M * n
    clear = ~geometry.occluded(np.broadcast_to(origin, lifted.shape), lifted)
    clear[clear] = ~geometry.occluded(lifted[clear], p[clear])
    if not clear.any():
        return gain
    hit, n, im, cells, p = hit[clear], n[clear], im[clear], cells[clear], p[clear]
    walls_hit = walls[cand_wall[ok][clear]]
    d_in = hit - origin
    d_in /= np.linalg.norm(d_in, axis=1, keepdims=True)
    e = field_world(d_in, tx.pattern, tx.rotation, tx.polarization)
    c = surface_coefficients(geometry, walls_hit, d_in, radio.carrier_frequency_hz)
    e_r, _ = reflect(e, d_in, c)
    power = np.sum(np.abs(e_r) ** 2, axis=1) * _free_space(np.linalg.norm(p - im, axis=1),
                                                            wavelength)
    np.add.at(gain, cells, power)
    return gain


def _near(geometry: SceneGeometry, tx: Transmitter, points: np.ndarray, radio: RadioParams,
          wavelength: float, ground: bool) -> np.ndarray:
    gain = _straight(geometry, tx, points, radio, wavelength)
    if ground:
        gain += _ground_reflection(geometry, tx, points, radio, wavelength)
    return gain


def _db(gain: np.ndarray) -> np.ndarray:
    return 10 * np.log10(np.maximum(gain, 1e-30))


def converged_path_gain(geometry: SceneGeometry, tx: Transmitter, points: np.ndarray,
                        radio: RadioParams, grid: RadioGrid | None = None) -> np.ndarray:
    """Path gain (linear) of receivers at ``points`` [m, 3], local ENU [m].

    Each receiver stands for the cell around it (``radio.cell_size_m``), as a user is read
    from its cell, and Sionna's map holds cell means: where the straight and ground paths
    change by more than ``_EDGE_DB`` towards a neighbouring cell (a shadow edge crossing
    the cell), they are averaged over ``radio.converged_subsamples``^2 points spread over
    the cell; elsewhere the centre stands for the cell. Wall reflections are evaluated at
    the centre. With ``grid``, ``points`` are its cell centres (a map) and neighbours are
    read off the map; without, each point's neighbours are evaluated, so that a point
    query at a cell centre equals the map there.
    """
    if len(points) and np.ptp(points[:, 2]) > 1e-6:
        raise RadioMapError("converged receivers must share one height (the wall-reflection "
                            "footprints are computed on that plane).")
    wavelength = 299_792_458.0 / radio.carrier_frequency_hz
    ground = radio.specular_reflection and radio.max_depth >= 1 and \
        bool(np.any(geometry.material_index == 0))
    gain = _near(geometry, tx, points, radio, wavelength, ground)
    k, c = radio.converged_subsamples, radio.cell_size_m
    if k > 1 and len(points):
        level = _db(gain)
        if grid is not None:
            padded = np.pad(level.reshape(grid.shape), 1, mode="edge")
            n = grid.n
            steps = [padded[1 + dy:1 + dy + n, 1 + dx:1 + dx + n].reshape(-1)
                     for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
        else:
            steps = [_db(_near(geometry, tx, points + [dx * c, dy * c, 0.0], radio,
                               wavelength, ground))
                     for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
        edge = np.flatnonzero(np.max(np.abs(np.stack(steps) - level), axis=0) > _EDGE_DB)
        offsets = ((np.arange(k) + 0.5) / k - 0.5) * c
        total = np.zeros(len(edge))
        for dx in offsets:
            for dy in offsets:
                total += _near(geometry, tx, points[edge] + [dx, dy, 0.0], radio, wavelength,
                               ground)
        gain[edge] = total / (k * k)
    if radio.specular_reflection and radio.max_depth >= 1:
        lookup = grid_candidates(grid) if grid is not None else _points_lookup(points)
        gain += _wall_reflections(geometry, tx, points, lookup, radio, wavelength)
    return gain


def grid_candidates(grid):
    """A ``grid_lookup`` for the cell centres of ``grid``: cells in each footprint's box."""
    def lookup(footprints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo = np.floor((footprints.min(axis=1) + grid.half_size_m) / grid.cell_size_m)
        hi = np.floor((footprints.max(axis=1) + grid.half_size_m) / grid.cell_size_m)
        lo = np.clip(lo, 0, grid.n - 1).astype(np.int64)
        hi = np.clip(hi, 0, grid.n - 1).astype(np.int64)
        nx, ny = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
        count = nx * ny
        wall = np.repeat(np.arange(len(footprints)), count)
        start = np.repeat(np.cumsum(count) - count, count)
        local = np.arange(int(count.sum())) - start
        ix = lo[wall, 0] + local % nx[wall]
        iy = lo[wall, 1] + local // nx[wall]
        return wall, iy * grid.n + ix
    return lookup


def _points_lookup(points: np.ndarray):
    """A ``grid_lookup`` for arbitrary points: those in each footprint's box."""
    def lookup(footprints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = footprints.min(axis=1), footprints.max(axis=1)  # [w, 2]
        inside = np.all((points[None, :, :2] >= lo[:, None]) &
                        (points[None, :, :2] <= hi[:, None]), axis=2)  # [w, m]
        return np.nonzero(inside)
    return lookup
