"""Compiled per-ray work between the Embree casts (numba, cached on disk).

The paper estimator casts one batch of rays per depth with Embree; everything between
two casts runs here, one ray at a time, with no Python objects: the crossing of the
measurement plane and the deposit into its cell, the surface's TE/TM coefficients
(tabulated slab coefficients, :func:`.interaction.slab_tables`), the field's update on
reflection or refraction, the reflect/refract draw with its reweighting, and the
compaction of the rays that go on into the next generation's arrays (float64, plus the
float32 copies Embree reads).

The arithmetic is numpy's, operation for operation (the numpy estimator kept as the
oracle in ``tests/test_kernels.py``): sums of three terms left to right, complex products
as numpy's SIMD loop forms them (with a fused multiply-add, :func:`_cmul`), complex over
real as a product with the reciprocal. One exception, for speed: the reflect/refract
probabilities take ``|z|^2 = re^2 + im^2`` where numpy goes through ``|z|``
(:func:`_abs2`). The same rays take the same paths and reach the same cells; the maps
agree with the numpy estimator's to float rounding (``tests/test_kernels.py``).

Compiled once per machine: ``cache=True`` keeps the machine code next to this file
(``__pycache__``); the first call after an install or an edit pays the compile.
"""

from __future__ import annotations

import math
from typing import Final, Literal, TypedDict

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic

__all__ = [
    "trace_slice",
    "settle",
    "horizon",
    "passes_over",
    "crosses_plane",
    "straight_step",
    "reflect_fields",
    "footprint_hits",
]


class _Options(TypedDict):
    """The options every kernel is compiled with (keywords of :func:`numba.njit`)."""

    cache: bool
    nogil: bool
    error_model: Literal["python", "numpy"]


#: Machine code cached on disk, the GIL released while a kernel runs, and numpy's error
#: model (a float division by zero gives inf or nan, as in numpy, instead of raising).
_JIT: Final[_Options] = {"cache": True, "nogil": True, "error_model": "numpy"}


@intrinsic
def _fma(typingctx, a, b, c):
    """``a * b + c`` rounded once (LLVM's fma: the instruction where the CPU has it)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


@njit(inline="always", **_JIT)
def _cmul(a, b):
    """``a * b`` as numpy's complex multiply loop forms it."""
    return complex(_fma(a.real, b.real, -(a.imag * b.imag)), _fma(a.real, b.imag, a.imag * b.real))


@njit(inline="always", **_JIT)
def _abs2(z):
    """``|z|^2``. (numpy's ``np.abs(z) ** 2`` goes through ``larger * sqrt(1 + (smaller /
    larger)^2)``, a few ulp away and a third of the kernel's time where copied.)"""
    return z.real * z.real + z.imag * z.imag


@njit(inline="always", **_JIT)
def _lerp(table, i, c, g, f):
    a, b = table[i, c], table[i + 1, c]
    return complex(a.real * g, a.imag * g) + complex(b.real * f, b.imag * f)


@njit(inline="always", **_JIT)
def _coefficients(table, cos_theta):
    """``(r_te, r_tm, t_te, t_tm)`` interpolated in an ``[m, 4]`` table over cos(theta)."""
    x = cos_theta * float(table.shape[0] - 1)
    i = min(int(x), table.shape[0] - 2)
    f = x - i
    g = 1.0 - f
    return (
        _lerp(table, i, 0, g, f),
        _lerp(table, i, 1, g, f),
        _lerp(table, i, 2, g, f),
        _lerp(table, i, 3, g, f),
    )


@njit(inline="always", **_JIT)
def _frame(normal, dx, dy, dz):
    """The normal facing the wave, cos(theta) and the TE unit vector ``s``."""
    nx, ny, nz = normal[0], normal[1], normal[2]
    facing = nx * dx + ny * dy + nz * dz
    if facing > 0.0:  # -sign(facing), a grazing hit (0) keeps the normal
        nx, ny, nz = -nx, -ny, -nz
    cos_theta = -(nx * dx + ny * dy + nz * dz)
    cos_theta = min(max(cos_theta, 0.0), 1.0)
    sx, sy, sz = dy * nz - dz * ny, dz * nx - dx * nz, dx * ny - dy * nx
    norm = math.sqrt(sx * sx + sy * sy + sz * sz)
    if not norm > 1e-9:  # normal incidence: TE is any direction in the surface
        bx, by = (1.0, 0.0) if abs(nx) < 0.9 else (0.0, 1.0)
        sx, sy, sz = ny * 0.0 - nz * by, nz * bx - nx * 0.0, nx * by - ny * bx
        norm = math.sqrt(sx * sx + sy * sy + sz * sz)
    return nx, ny, nz, cos_theta, sx / norm, sy / norm, sz / norm


@njit(inline="always", **_JIT)
def _project(e0, e1, e2, ax, ay, az):
    """``e . a`` for a complex field and a real vector, summed left to right."""
    return complex(
        e0.real * ax + e1.real * ay + e2.real * az, e0.imag * ax + e1.imag * ay + e2.imag * az
    )


@njit(inline="always", **_JIT)
def _combine(a, b, sx, sy, sz, px, py, pz, scale, out, k):
    """``out[k] = (a s + b p) * scale`` componentwise."""
    out[k, 0] = complex((a.real * sx + b.real * px) * scale, (a.imag * sx + b.imag * px) * scale)
    out[k, 1] = complex((a.real * sy + b.real * py) * scale, (a.imag * sy + b.imag * py) * scale)
    out[k, 2] = complex((a.real * sz + b.real * pz) * scale, (a.imag * sz + b.imag * pz) * scale)


@njit(**_JIT)
def _deposit(o, d, e, tfar, prim, plane_z, half, cell, n_side, weight, acc):
    """Add each ray's crossing of the plane (before its hit) to the cell it crosses."""
    count = 0
    for i in range(o.shape[0]):
        t_hit = np.float64(tfar[i]) if prim[i] >= 0 else np.inf
        dz = d[i, 2]
        t = (plane_z - o[i, 2]) / dz
        if not (t > 0.0 and t < t_hit):
            continue
        x = o[i, 0] + t * d[i, 0]
        y = o[i, 1] + t * d[i, 1]
        # The region is closed: its upper edge belongs to the last cell (as in Sionna).
        fx = n_side - 1.0 if x == half else math.floor((x + half) / cell)
        fy = n_side - 1.0 if y == half else math.floor((y + half) / cell)
        if not (0.0 <= fx < n_side and 0.0 <= fy < n_side):
            continue
        e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
        power = (
            (e0.real * e0.real + e0.imag * e0.imag)
            + (e1.real * e1.real + e1.imag * e1.imag)
            + (e2.real * e2.real + e2.imag * e2.imag)
        )
        acc[int(fy) * n_side + int(fx)] += power / abs(dz) * weight
        count += 1
    return count


@njit(**_JIT)
def fill_rows(a, a32, x, y, z):
    """Every row of ``a`` (float64) and ``a32`` (float32) set to ``(x, y, z)``."""
    x32, y32, z32 = np.float32(x), np.float32(y), np.float32(z)
    for i in range(a.shape[0]):
        a[i, 0], a[i, 1], a[i, 2] = x, y, z
        a32[i, 0], a32[i, 1], a32[i, 2] = x32, y32, z32


@njit(**_JIT)
def take_rows(src, index, out):
    """``out[:len(index)] = src[index]`` for ``[n, 3]`` rows; returns that view."""
    for j in range(index.shape[0]):
        i = index[j]
        out[j, 0], out[j, 1], out[j, 2] = src[i, 0], src[i, 1], src[i, 2]
    return out[: index.shape[0]]


@njit(**_JIT)
def spread_hits(index, tfar, prim, all_tfar, all_prim, start, stop):
    """Rows ``start..stop-1`` of ``all_prim`` set to -1 but for the cast rays
    (``index``, ``tfar``, ``prim``: their answers), whose answers are written."""
    for i in range(start, stop):
        all_prim[i] = -1
    for j in range(index.shape[0]):
        all_tfar[index[j]] = tfar[j]
        all_prim[index[j]] = prim[j]


@njit(**_JIT)
def crosses_plane(o, d, plane_z, half, cell, n_side):
    """Which rays cross the plane inside the region somewhere ahead (whatever they hit):
    at the last depth, the only ones whose hit matters."""
    keep = np.empty(o.shape[0], np.bool_)
    for i in range(o.shape[0]):
        t = (plane_z - o[i, 2]) / d[i, 2]
        keep[i] = False
        if t > 0.0 and t < np.inf:
            x = o[i, 0] + t * d[i, 0]
            y = o[i, 1] + t * d[i, 1]
            fx = n_side - 1.0 if x == half else math.floor((x + half) / cell)
            fy = n_side - 1.0 if y == half else math.floor((y + half) / cell)
            keep[i] = 0.0 <= fx < n_side and 0.0 <= fy < n_side
    return keep


@njit(**_JIT)
def _settle(a, front, back, end):
    """Rows ``back..end-1`` of ``a``, reversed, moved to start at row ``front``."""
    count = end - back
    if back >= front + count:  # apart: one pass
        for r in range(count):
            for c in range(a.shape[1]):
                a[front + r, c] = a[end - 1 - r, c]
        return
    lo, hi = back, end - 1
    while lo < hi:
        for c in range(a.shape[1]):
            a[lo, c], a[hi, c] = a[hi, c], a[lo, c]
        lo += 1
        hi -= 1
    if back != front:
        for r in range(count):
            for c in range(a.shape[1]):
                a[front + r, c] = a[back + r, c]


@njit(**_JIT)
def trace_slice(
    o,
    d,
    e,
    tfar,
    prim,
    deposit,
    plane_z,
    half,
    cell,
    n_side,
    weight,
    acc,
    u,
    normals,
    material,
    tables,
    specular,
    refraction,
    offset,
    o_out,
    d_out,
    e_out,
    front,
    back,
):
    """One depth of the paper estimator for consecutive rays, after their cast.

    A depth's rays may come in several slices, in order (the next slice is traced while
    this one runs); ``front`` and ``back`` carry the next generation's ends over.

    Parameters
    ----------
    o, d, e
        The rays' origins, unit directions ``[m, 3]`` and fields ``[m, 3]`` (complex).
    tfar, prim
        Embree's answer for each ray (float32 distance, int32 triangle, -1 on a miss).
    deposit
        Whether this depth's plane crossings count (line of sight only with ``los``).
    plane_z, half, cell, n_side, weight, acc
        The grid and the weight of a crossing; crossings are added to ``acc`` [n * n].
    u
        One uniform draw per ray that hits the scene, in ray order; empty where this
        depth is the last (no next generation).
    normals, material, tables
        Unit normal and material of each triangle, slab tables ``[materials, m, 4]``
        (:func:`.interaction.slab_tables`).
    specular, refraction, offset
        The mechanisms, and how far off the surface the next rays start [m].
    o_out, d_out, e_out, front, back
        The next generation: reflected rays are written forward from row ``front``,
        refracted ones backward from row ``back - 1`` (:func:`settle` puts them after
        the reflected ones, in ray order).

    Returns
    -------
    (deposits, front, back)
    """
    deposits = 0
    if deposit:
        deposits = _deposit(o, d, e, tfar, prim, plane_z, half, cell, n_side, weight, acc)
    if u.shape[0] == 0:
        return deposits, front, back
    j = 0
    for i in range(o.shape[0]):
        p = prim[i]
        if p < 0:
            continue
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        nx, ny, nz, cos_theta, sx, sy, sz = _frame(normals[p], dx, dy, dz)
        r_te, r_tm, t_te, t_tm = _coefficients(tables[material[p]], cos_theta)
        p_reflect = _abs2(r_te) + _abs2(r_tm) if specular else 0.0
        p_refract = _abs2(t_te) + _abs2(t_tm) if refraction else 0.0
        total = p_reflect + p_refract
        pr = p_reflect / total if total > 0.0 else 0.0
        draw = u[j]
        j += 1
        if not total > 0.0:
            continue
        reflected = draw < pr
        if not reflected and not pr < 1.0:
            continue
        e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
        e_s = _project(e0, e1, e2, sx, sy, sz)
        px, py, pz = sy * dz - sz * dy, sz * dx - sx * dz, sx * dy - sy * dx
        e_p = _project(e0, e1, e2, px, py, pz)
        t = np.float64(tfar[i])
        hx, hy, hz = o[i, 0] + t * dx, o[i, 1] + t * dy, o[i, 2] + t * dz
        if reflected:
            c = 2.0 * cos_theta
            ox, oy, oz = dx + c * nx, dy + c * ny, dz + c * nz
            qx, qy, qz = sy * oz - sz * oy, sz * ox - sx * oz, sx * oy - sy * ox
            _combine(
                _cmul(r_te, e_s),
                _cmul(r_tm, e_p),
                sx,
                sy,
                sz,
                qx,
                qy,
                qz,
                1.0 / math.sqrt(pr),
                e_out,
                front,
            )
            norm = math.sqrt(ox * ox + oy * oy + oz * oz)
            d_out[front, 0], d_out[front, 1], d_out[front, 2] = ox / norm, oy / norm, oz / norm
            o_out[front, 0] = hx + offset * nx
            o_out[front, 1] = hy + offset * ny
            o_out[front, 2] = hz + offset * nz
            front += 1
        else:
            back -= 1
            _combine(
                _cmul(t_te, e_s),
                _cmul(t_tm, e_p),
                sx,
                sy,
                sz,
                px,
                py,
                pz,
                1.0 / math.sqrt(1.0 - pr),
                e_out,
                back,
            )
            d_out[back, 0], d_out[back, 1], d_out[back, 2] = dx, dy, dz
            o_out[back, 0] = hx - offset * nx
            o_out[back, 1] = hy - offset * ny
            o_out[back, 2] = hz - offset * nz
    return deposits, front, back


@njit(**_JIT)
def settle(o_out, d_out, e_out, o32, d32, front, back):
    """The next generation in order (reflected rays, then refracted ones), with the
    float32 copies for Embree; returns its size."""
    end = o_out.shape[0]
    for a in (o_out, d_out):
        _settle(a, front, back, end)
    _settle(e_out, front, back, end)
    m = front + end - back
    for r in range(m):
        for c in range(3):
            o32[r, c] = np.float32(o_out[r, c])
            d32[r, c] = np.float32(d_out[r, c])
    return m


@njit(**_JIT)
def horizon(top, lo, hi, x0, y0, z0, margin, slope):
    """The steepest upward slope (``dz / |d_xy|``) at which a ray from ``(x0, y0, z0)``
    can still meet a triangle, per azimuth sector (``slope`` [sectors], sector ``s``
    spanning azimuths ``-pi + 2 pi [s, s + 1) / sectors``); -1 where none can.

    Conservative, from each triangle's xy box (``lo``, ``hi``) and top, enlarged by
    ``margin`` [m] (and its azimuth span by 1e-5 rad): a ray steeper than its sector's
    slope passes over everything. Triangles whose box holds the origin leave no sector
    free (infinite slope everywhere).
    """
    sectors = slope.shape[0]
    slope[:] = -1.0
    width = 2.0 * math.pi / sectors
    for k in range(top.shape[0]):
        x_lo, y_lo = lo[k, 0] - margin, lo[k, 1] - margin
        x_hi, y_hi = hi[k, 0] + margin, hi[k, 1] + margin
        gx = max(x_lo - x0, 0.0, x0 - x_hi)
        gy = max(y_lo - y0, 0.0, y0 - y_hi)
        r = math.sqrt(gx * gx + gy * gy)
        if r <= 0.0:
            slope[:] = np.inf
            return
        s = (top[k] + margin - z0) / r
        # The azimuths of a box seen from outside it: within (-pi, pi) of a corner's.
        a0 = math.atan2(y_lo - y0, x_lo - x0)
        a_min, a_max = 0.0, 0.0
        for cx, cy in ((x_hi, y_lo), (x_lo, y_hi), (x_hi, y_hi)):
            da = math.atan2(cy - y0, cx - x0) - a0
            if da > math.pi:
                da -= 2.0 * math.pi
            elif da < -math.pi:
                da += 2.0 * math.pi
            a_min, a_max = min(a_min, da), max(a_max, da)
        first = int(math.floor((a0 + a_min - 1e-5 + math.pi) / width))
        last = int(math.floor((a0 + a_max + 1e-5 + math.pi) / width))
        for j in range(first, last + 1):
            i = j % sectors
            if s > slope[i]:
                slope[i] = s


@njit(**_JIT)
def passes_over(sector, ray_slope, slope):
    """Which rays (their sector and slope, :func:`horizon`) need casting: all but the
    upward ones steeper than their sector's horizon."""
    keep = np.empty(sector.shape[0], np.bool_)
    for i in range(sector.shape[0]):
        keep[i] = not ray_slope[i] > slope[sector[i]]
    return keep


# --- converged fidelity ------------------------------------------------------------------


@njit(**_JIT)
def straight_step(
    active,
    tfar,
    prim,
    deposit,
    last,
    o,
    d,
    e,
    remaining,
    length,
    wavelength,
    gain,
    normals,
    material,
    tables,
    offset,
    next_active,
    o32,
    d32,
):
    """One crossing of the straight paths (converged fidelity), after its cast.

    ``active`` indexes the paths still travelling (``tfar``, ``prim``: Embree's answer
    for each). A path whose hit lies beyond its receiver (``remaining`` [m], 1 um of
    slack) arrives: with ``deposit`` its gain is ``|E|^2 (lambda / 4 pi L)^2``. Unless
    ``last``, a blocked path crosses the slab it hit: its field is multiplied by the
    slab's transmission coefficients and it goes on ``offset`` past the hit. Returns how
    many go on, written to ``next_active`` with their float32 origins and directions.
    """
    k = 0
    for j in range(active.shape[0]):
        i = active[j]
        t = np.float64(tfar[j]) if prim[j] >= 0 else np.inf
        if t >= remaining[i] - 1e-6:
            if deposit:
                e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
                f = wavelength / (4.0 * math.pi * max(length[i], 1e-3))
                gain[i] = (_abs2(e0) + _abs2(e1) + _abs2(e2)) * (f * f)
            continue
        if last:
            continue
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        p = prim[j]
        _, _, _, cos_theta, sx, sy, sz = _frame(normals[p], dx, dy, dz)
        _, _, t_te, t_tm = _coefficients(tables[material[p]], cos_theta)
        e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
        px, py, pz = sy * dz - sz * dy, sz * dx - sx * dz, sx * dy - sy * dx
        _combine(
            _cmul(t_te, _project(e0, e1, e2, sx, sy, sz)),
            _cmul(t_tm, _project(e0, e1, e2, px, py, pz)),
            sx,
            sy,
            sz,
            px,
            py,
            pz,
            1.0,
            e,
            i,
        )
        step = t + offset
        o[i, 0] += step * dx
        o[i, 1] += step * dy
        o[i, 2] += step * dz
        remaining[i] -= step
        next_active[k] = i
        for c in range(3):
            o32[k, c] = np.float32(o[i, c])
            d32[k, c] = np.float32(d[i, c])
        k += 1
    return k


@njit(**_JIT)
def reflect_fields(prim, d, e, normals, material, tables, e_out, d_out):
    """Specular reflection of fields ``e`` travelling along unit ``d`` off triangles
    ``prim``: ``e_out = r_te e_s s + r_tm e_p (s x k_r)`` and ``d_out = k_r = d + 2
    cos(theta) n`` (unit where ``d`` is)."""
    for i in range(d.shape[0]):
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        p = prim[i]
        nx, ny, nz, cos_theta, sx, sy, sz = _frame(normals[p], dx, dy, dz)
        r_te, r_tm, _, _ = _coefficients(tables[material[p]], cos_theta)
        e0, e1, e2 = e[i, 0], e[i, 1], e[i, 2]
        px, py, pz = sy * dz - sz * dy, sz * dx - sx * dz, sx * dy - sy * dx
        c = 2.0 * cos_theta
        ox, oy, oz = dx + c * nx, dy + c * ny, dz + c * nz
        qx, qy, qz = sy * oz - sz * oy, sz * ox - sx * oz, sx * oy - sy * ox
        _combine(
            _cmul(r_te, _project(e0, e1, e2, sx, sy, sz)),
            _cmul(r_tm, _project(e0, e1, e2, px, py, pz)),
            sx,
            sy,
            sz,
            qx,
            qy,
            qz,
            1.0,
            e_out,
            i,
        )
        d_out[i, 0], d_out[i, 1], d_out[i, 2] = ox, oy, oz


@njit(**_JIT)
def footprint_hits(points, footprint, source, plane_n, plane_v, cand_wall, cand_cell):
    """Candidates ``(cand_wall[j], cand_cell[j])`` whose receiver lies in the wall's
    footprint triangle (``footprint`` [w, 3, 2], either orientation) and whose segment
    from the image ``source`` crosses the wall's plane (``plane_n``, ``plane_v``) between
    them: their indices ``j``, in order, and where along the segment (``s`` in (0, 1))."""
    keep = np.empty(cand_cell.shape[0], np.int64)
    where = np.empty(cand_cell.shape[0])
    k = 0
    for j in range(cand_cell.shape[0]):
        w, c = cand_wall[j], cand_cell[j]
        qx, qy = points[c, 0], points[c, 1]
        pos, neg = True, True
        for v in range(3):
            u = (v + 1) % 3
            edge = (footprint[w, u, 0] - footprint[w, v, 0]) * (qy - footprint[w, v, 1]) - (
                footprint[w, u, 1] - footprint[w, v, 1]
            ) * (qx - footprint[w, v, 0])
            pos = pos and edge >= 0
            neg = neg and edge <= 0
        if not (pos or neg):
            continue
        num = (
            (plane_v[w, 0] - source[w, 0]) * plane_n[w, 0]
            + (plane_v[w, 1] - source[w, 1]) * plane_n[w, 1]
            + (plane_v[w, 2] - source[w, 2]) * plane_n[w, 2]
        )
        den = (
            (points[c, 0] - source[w, 0]) * plane_n[w, 0]
            + (points[c, 1] - source[w, 1]) * plane_n[w, 1]
            + (points[c, 2] - source[w, 2]) * plane_n[w, 2]
        )
        s = num / den
        if s > 0 and s < 1:
            keep[k], where[k] = j, s
            k += 1
    return keep[:k], where[:k]
