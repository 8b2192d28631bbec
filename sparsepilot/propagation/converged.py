"""Converged fidelity: deterministic paths evaluated at every receiver.

The expectation of Sionna's Monte-Carlo estimator is the incoherent sum of the powers
of the ray-optical paths, averaged over a cell; this module evaluates that sum at the
receivers directly, with no sampling holes:

- the straight path, unobstructed (line of sight) or crossing up to ``max_depth`` slabs
  (refraction leaves the direction unchanged, each crossing multiplies the field by the
  slab's transmission coefficients);
- the ground reflection, by the image of the transmitter below the ground plane;
- first-order specular reflections off building walls, by the image of the
  transmitter across each wall triangle that rays from the transmitter reach;
- at depth 2, those wall reflections followed by a ground bounce (the image mirrored
  once more below the ground);

every leg of a reflected path clear. The straight and ground paths are averaged over
sub-points in cells a shadow edge crosses (Sionna's map holds cell means).

Not evaluated (residuals against a many-sample Sionna map, quantified by
``benchmarks/bench_engines.py``): wall-wall and ground-wall reflections, and reflections
combined with refraction.
"""

from __future__ import annotations

import numpy as np

from ..config import RadioParams
from ..errors import RadioMapError
from .antenna import field_world
from .geometry import SURFACE_OFFSET_M, SceneGeometry
from .grid import RadioGrid
from .interaction import slab_tables
from .kernels import footprint_hits, reflect_fields, straight_step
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
# grazing angles, whose reflections spread thinly over a kilometre and carry little power.
_MAX_FOOTPRINT_BOX_M2 = 1.0e6


def _free_space(length: np.ndarray, wavelength: float) -> np.ndarray:
    return (wavelength / (4 * np.pi * np.maximum(length, 1e-3))) ** 2


def _straight(
    geometry: SceneGeometry,
    tx: Transmitter,
    points: np.ndarray,
    radio: RadioParams,
    wavelength: float,
) -> np.ndarray:
    """Line of sight and slab-crossing paths along the straight segment."""
    origin = np.asarray(tx.position, float)
    delta = points - origin
    length = np.linalg.norm(delta, axis=1)
    d = np.ascontiguousarray(delta / np.maximum(length, 1e-9)[:, None])
    e = np.ascontiguousarray(field_world(d, tx.pattern, tx.rotation, tx.polarization))
    n = len(points)
    gain = np.zeros(n)
    active = np.arange(n)
    o = np.array(np.broadcast_to(origin, points.shape))
    remaining = length.copy()
    o32, d32 = np.ascontiguousarray(o, np.float32), np.ascontiguousarray(d, np.float32)
    tables = slab_tables(geometry.materials, radio.carrier_frequency_hz)
    for crossings in range(radio.max_depth + 1):
        tfar, prim = geometry.cast(o32[: len(active)], d32[: len(active)])
        last = crossings == radio.max_depth or not radio.refraction
        # The paths that go on are compacted in place (into active, o32, d32).
        k = straight_step(
            active,
            tfar,
            prim,
            crossings > 0 or radio.los,
            last,
            o,
            d,
            e,
            remaining,
            length,
            wavelength,
            gain,
            geometry.normals,
            geometry.triangle_material,
            tables,
            SURFACE_OFFSET_M,
            active,
            o32,
            d32,
        )
        if k == 0:
            break
        active = active[:k]
    return gain


def _reflect(
    geometry: SceneGeometry,
    triangles: np.ndarray,
    d: np.ndarray,
    e: np.ndarray,
    frequency_hz: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Fields ``e`` along unit ``d`` specularly reflected off ``triangles``: the
    reflected ``(field, direction)`` (:func:`.kernels.reflect_fields`)."""
    e_out, d_out = np.empty((len(d), 3), complex), np.empty((len(d), 3))
    reflect_fields(
        np.ascontiguousarray(triangles, np.int64),
        np.ascontiguousarray(d),
        np.ascontiguousarray(e, complex),
        geometry.normals,
        geometry.triangle_material,
        slab_tables(geometry.materials, frequency_hz),
        e_out,
        d_out,
    )
    return e_out, d_out


def _ground_reflection(
    geometry: SceneGeometry,
    tx: Transmitter,
    points: np.ndarray,
    radio: RadioParams,
    wavelength: float,
) -> np.ndarray:
    origin = np.asarray(tx.position, float)
    image = origin * [1.0, 1.0, -1.0]
    s = origin[2] / (origin[2] + points[:, 2])
    ground = image + s[:, None] * (points - image)
    ground[:, 2] = 0.0
    lifted = ground + [0.0, 0.0, SURFACE_OFFSET_M]
    # The specular point must lie on a ground triangle (not beyond the ground's edge).
    ok = _on_ground(geometry, lifted)
    ok[ok] = ~geometry.occluded(np.broadcast_to(origin, (int(ok.sum()), 3)), lifted[ok])
    ok[ok] = ~geometry.occluded(lifted[ok], points[ok])
    gain = np.zeros(len(points))
    if not ok.any():
        return gain
    d_in = ground[ok] - origin
    d_in /= np.linalg.norm(d_in, axis=1, keepdims=True)
    e = field_world(d_in, tx.pattern, tx.rotation, tx.polarization)
    ground_triangle = int(np.flatnonzero(geometry.material_index == 0)[0])
    e_r, _ = _reflect(
        geometry, np.full(int(ok.sum()), ground_triangle), d_in, e, radio.carrier_frequency_hz
    )
    length = np.linalg.norm(points[ok] - image, axis=1)
    gain[ok] = np.sum(np.abs(e_r) ** 2, axis=1) * _free_space(length, wavelength)
    return gain


def _lit_walls(geometry: SceneGeometry, tx: Transmitter) -> np.ndarray:
    """Wall triangles that rays from the transmitter reach first."""
    d = fibonacci_directions(WALL_PROBE_RAYS)
    _, prim = geometry.intersect(np.broadcast_to(np.asarray(tx.position, float), d.shape), d)
    prim = np.unique(prim[prim >= 0])
    walls = prim[(geometry.material_index[prim] != 0) & (np.abs(geometry.normals[prim, 2]) < 0.1)]
    return walls


def _on_ground(geometry: SceneGeometry, lifted: np.ndarray) -> np.ndarray:  # [n] bool
    """Whether points just above z = 0 lie over a ground triangle (not past its edge)."""
    t, prim = geometry.intersect(lifted, np.broadcast_to([0.0, 0.0, -1.0], lifted.shape))
    on = (prim >= 0) & (t < 2 * SURFACE_OFFSET_M)
    on[on] = geometry.material_index[prim[on]] == 0
    return on


def _wall_reflections(
    geometry: SceneGeometry,
    tx: Transmitter,
    points: np.ndarray,
    grid_lookup,
    radio: RadioParams,
    wavelength: float,
    walls: np.ndarray,
    via_ground: bool = False,
) -> np.ndarray:
    """Paths tx -> wall -> receiver, or with ``via_ground`` tx -> wall -> ground -> receiver.

    The image of the transmitter in the wall's plane sees the receiver straight; for the
    ground bounce the image and the wall are mirrored below the ground as well, so that
    the unfolded path is again one straight segment.
    """
    origin = np.asarray(tx.position, float)
    gain = np.zeros(len(points))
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
    flip = np.array([1.0, 1.0, -1.0])
    if via_ground:
        source, clipped, plane_n = image * flip, clipped * flip, normal * flip
        plane_v = tri[:, 0] * flip
    else:
        # Wall points below the receiver plane reflect nothing down to it.
        clipped[:, :, 2] = np.maximum(clipped[:, :, 2], h + 1e-3)
        source, plane_n, plane_v = image, normal, tri[:, 0]
    scale = (h - source[:, None, 2]) / (clipped[:, :, 2] - source[:, None, 2])
    footprint = source[:, None, :2] + scale[:, :, None] * (clipped[:, :, :2] - source[:, None, :2])
    box = np.prod(footprint.max(axis=1) - footprint.min(axis=1), axis=1)
    small = box <= _MAX_FOOTPRINT_BOX_M2
    normal, walls, source, footprint, plane_n, plane_v = (
        a[small] for a in (normal, walls, source, footprint, plane_n, plane_v)
    )
    cand_wall, cand_cell = grid_lookup(footprint)
    if len(cand_cell) == 0:
        return gain
    # A receiver sees the wall's reflection when it lies in the wall's footprint, the
    # central projection of the (clipped) wall triangle from the image onto the plane,
    # and the segment from the image to it crosses the wall's plane.
    ok, s = footprint_hits(
        points, np.ascontiguousarray(footprint), source, plane_n, plane_v, cand_wall, cand_cell
    )
    if not len(ok):
        return gain
    cand_wall, cells = cand_wall[ok], cand_cell[ok]
    p, src = points[cells], source[cand_wall]
    n, wall_ids = normal[cand_wall], walls[cand_wall]
    hit = src + s[:, None] * (p - src)  # on the (unfolded) wall
    wall_point = hit * flip if via_ground else hit
    lifted = wall_point + SURFACE_OFFSET_M * n
    legs = [np.broadcast_to(origin, lifted.shape), lifted]
    if via_ground:
        t0 = -src[:, 2] / (p[:, 2] - src[:, 2])
        ground_point = src + t0[:, None] * (p - src)
        ground_point[:, 2] = 0.0
        ground_lifted = ground_point + [0.0, 0.0, SURFACE_OFFSET_M]
        legs.append(ground_lifted)
    legs.append(p)
    clear = _on_ground(geometry, ground_lifted) if via_ground else np.ones(len(p), bool)
    for a, b in zip(legs[:-1], legs[1:]):
        clear[clear] = ~geometry.occluded(a[clear], b[clear])
    if not clear.any():
        return gain
    d_in = wall_point[clear] - origin
    d_in /= np.linalg.norm(d_in, axis=1, keepdims=True)
    e = field_world(d_in, tx.pattern, tx.rotation, tx.polarization)
    e, d_out = _reflect(geometry, wall_ids[clear], d_in, e, radio.carrier_frequency_hz)
    if via_ground:
        d_out /= np.linalg.norm(d_out, axis=1, keepdims=True)
        ground_triangle = np.full(
            int(clear.sum()), int(np.flatnonzero(geometry.material_index == 0)[0])
        )
        e, _ = _reflect(geometry, ground_triangle, d_out, e, radio.carrier_frequency_hz)
    length = np.linalg.norm(p[clear] - src[clear], axis=1)
    return np.bincount(
        cells[clear],
        np.sum(np.abs(e) ** 2, axis=1) * _free_space(length, wavelength),
        minlength=len(points),
    )


def _near(
    geometry: SceneGeometry,
    tx: Transmitter,
    points: np.ndarray,
    radio: RadioParams,
    wavelength: float,
    ground: bool,
) -> np.ndarray:
    gain = _straight(geometry, tx, points, radio, wavelength)
    if ground:
        gain += _ground_reflection(geometry, tx, points, radio, wavelength)
    return gain


def _db(gain: np.ndarray) -> np.ndarray:
    return 10 * np.log10(np.maximum(gain, 1e-30))


def converged_path_gain(
    geometry: SceneGeometry,
    tx: Transmitter,
    points: np.ndarray,
    radio: RadioParams,
    grid: RadioGrid | None = None,
) -> np.ndarray:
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
        raise RadioMapError(
            "converged receivers must share one height (the wall-reflection "
            "footprints are computed on that plane)."
        )
    wavelength = 299_792_458.0 / radio.carrier_frequency_hz
    ground = (
        radio.specular_reflection
        and radio.max_depth >= 1
        and bool(np.any(geometry.material_index == 0))
    )
    gain = _near(geometry, tx, points, radio, wavelength, ground)
    k, c = radio.converged_subsamples, radio.cell_size_m
    if k > 1 and len(points):
        level = _db(gain)
        if grid is not None:
            padded = np.pad(level.reshape(grid.shape), 1, mode="edge")
            n = grid.n
            steps = [
                padded[1 + dy : 1 + dy + n, 1 + dx : 1 + dx + n].reshape(-1)
                for dy in (-1, 0, 1)
                for dx in (-1, 0, 1)
            ]
        else:
            steps = [
                _db(_near(geometry, tx, points + [dx * c, dy * c, 0.0], radio, wavelength, ground))
                for dy in (-1, 0, 1)
                for dx in (-1, 0, 1)
            ]
        edge = np.flatnonzero(np.max(np.abs(np.stack(steps) - level), axis=0) > _EDGE_DB)
        offsets = ((np.arange(k) + 0.5) / k - 0.5) * c
        total = np.zeros(len(edge))
        for dx in offsets:
            for dy in offsets:
                total += _near(
                    geometry, tx, points[edge] + [dx, dy, 0.0], radio, wavelength, ground
                )
        gain[edge] = total / (k * k)
    if radio.specular_reflection and radio.max_depth >= 1:
        lookup = grid_candidates(grid) if grid is not None else _points_lookup(points)
        walls = _lit_walls(geometry, tx)  # one probe serves both kinds of wall path
        gain += _wall_reflections(geometry, tx, points, lookup, radio, wavelength, walls)
        if ground and radio.max_depth >= 2:
            gain += _wall_reflections(
                geometry, tx, points, lookup, radio, wavelength, walls, via_ground=True
            )
    return gain


def grid_candidates(grid):
    """A ``grid_lookup`` for the cell centres of ``grid``: the centres inside each
    footprint triangle, found row by row (scanline), not by its bounding box."""

    def lookup(footprints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h, c, n = grid.half_size_m, grid.cell_size_m, grid.n
        y_lo = np.ceil((footprints[:, :, 1].min(axis=1) + h) / c - 0.5)
        y_hi = np.floor((footprints[:, :, 1].max(axis=1) + h) / c - 0.5)
        y_lo, y_hi = (
            np.clip(y_lo, 0, n - 1).astype(np.int64),
            np.clip(y_hi, -1, n - 1).astype(np.int64),
        )
        rows = np.maximum(y_hi - y_lo + 1, 0)
        wall = np.repeat(np.arange(len(footprints)), rows)
        iy = y_lo[wall] + np.arange(int(rows.sum())) - np.repeat(np.cumsum(rows) - rows, rows)
        y = grid.centers[iy] if len(iy) else np.zeros(0)
        f = footprints[wall]  # [r, 3, 2]
        x_min, x_max = np.full(len(y), np.inf), np.full(len(y), -np.inf)
        for k in range(3):
            a, b = f[:, k], f[:, (k + 1) % 3]
            crosses = (a[:, 1] - y) * (b[:, 1] - y) <= 0
            dy = b[:, 1] - a[:, 1]
            flat = np.abs(dy) < 1e-12
            t = np.where(flat, 0.0, (y - a[:, 1]) / np.where(flat, 1.0, dy))
            x = a[:, 0] + t * (b[:, 0] - a[:, 0])
            x_min = np.where(
                crosses, np.minimum(x_min, np.where(flat, np.minimum(a[:, 0], b[:, 0]), x)), x_min
            )
            x_max = np.where(
                crosses, np.maximum(x_max, np.where(flat, np.maximum(a[:, 0], b[:, 0]), x)), x_max
            )
        ix_lo = np.clip(np.ceil((x_min + h) / c - 0.5), 0, n).astype(np.int64)
        ix_hi = np.clip(np.floor((x_max + h) / c - 0.5), -1, n - 1).astype(np.int64)
        count = np.maximum(ix_hi - ix_lo + 1, 0)
        row = np.repeat(np.arange(len(y)), count)
        ix = ix_lo[row] + np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        return wall[row], iy[row] * n + ix

    return lookup


def _points_lookup(points: np.ndarray):
    """A ``grid_lookup`` for arbitrary points: those in each footprint's box."""

    def lookup(footprints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = footprints.min(axis=1), footprints.max(axis=1)  # [w, 2]
        inside = np.all(
            (points[None, :, :2] >= lo[:, None]) & (points[None, :, :2] <= hi[:, None]), axis=2
        )  # [w, m]
        walls, cells = np.nonzero(inside)
        return walls, cells

    return lookup
