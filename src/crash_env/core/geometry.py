"""Convex-polygon kernels for the car-end contact (docs/model.md section 5, paper Eq. 11).

Polygons are float64 arrays ``(capacity, 2)`` of vertices ``(y, z)`` [m] in counter-clockwise
order; only the first ``n`` rows are used, so fixed-size scratch buffers can be reused without
allocation. All kernels are compiled by :func:`crash_env.core._jit.jit` and may be called from another compiled loop.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit

__all__ = [
    "polygon_area",
    "polygon_centroid",
    "shape_coefficient_poly",
    "clip_convex",
    "translate_into",
]


@jit
def polygon_area(v, n):
    """Signed area [m^2] of the polygon ``v[:n]`` (positive when counter-clockwise)."""
    s = 0.0
    for i in range(n):
        j = (i + 1) % n
        s += v[i, 0] * v[j, 1] - v[j, 0] * v[i, 1]
    return 0.5 * s


@jit
def polygon_centroid(v, n):
    """Area [m^2] and centroid (cy, cz) [m] of ``v[:n]``; (0, nan, nan) when the area vanishes."""
    a2 = 0.0
    cy = 0.0
    cz = 0.0
    for i in range(n):
        j = (i + 1) % n
        cr = v[i, 0] * v[j, 1] - v[j, 0] * v[i, 1]
        a2 += cr
        cy += (v[i, 0] + v[j, 0]) * cr
        cz += (v[i, 1] + v[j, 1]) * cr
    if n < 3 or a2 <= 1e-300:
        return 0.0, np.nan, np.nan
    return 0.5 * a2, cy / (3.0 * a2), cz / (3.0 * a2)


@jit
def shape_coefficient_poly(v, n, qy, qz):
    """Shape coefficient tau [m] of the uniformly loaded polygon ``v[:n]`` seen from (qy, qz).

    tau = integral over the polygon of dA / |r - q| (Boussinesq), which the paper's Eq. 11 writes
    as a signed sum over 2n right triangles, tau = sum f_i (h_i / 2) ln((1 + sin phi_i) /
    (1 - sin phi_i)). Per edge a -> b this equals h [asinh(t_b / |h|) - asinh(t_a / |h|)], with h
    the signed distance from q to the edge line (positive on the polygon's side) and t_a, t_b the
    positions of a and b along the edge measured from the foot of the perpendicular; the sign of
    h and of the t-difference carry the f_i = +-1 (docs/references.md 8.3, robust form).
    """
    tau = 0.0
    for i in range(n):
        j = (i + 1) % n
        ex = v[j, 0] - v[i, 0]
        ez = v[j, 1] - v[i, 1]
        le = math.sqrt(ex * ex + ez * ez)
        if le <= 0.0:
            continue
        ux = ex / le
        uz = ez / le
        ay = v[i, 0] - qy
        az = v[i, 1] - qz
        # outward normal of a CCW edge is (uz, -ux); q inside => h > 0
        h = ay * uz - az * ux
        if h == 0.0:
            continue  # q on the edge line: the triangle degenerates, contribution -> 0
        ta = ay * ux + az * uz
        tb = ta + le
        ah = abs(h)
        tau += h * (math.asinh(tb / ah) - math.asinh(ta / ah))  # Eq. 11 (one edge, two triangles)
    return tau


@jit
def translate_into(src, n, dy, dz, out):
    """Copy ``src[:n]`` shifted by (dy, dz) [m] into ``out[:n]``; returns n."""
    for i in range(n):
        out[i, 0] = src[i, 0] + dy
        out[i, 1] = src[i, 1] + dz
    return n


@jit
def clip_convex(subject, ns, clip, nc, out, tmp):
    """Intersection of two convex CCW polygons (Sutherland-Hodgman).

    subject: (>= ns, 2), clip: (>= nc, 2) [m]. ``out`` and ``tmp`` are scratch buffers of at least
    ``ns + nc`` rows; the intersection is written to ``out`` and its vertex count returned
    (0 when the polygons do not overlap). No allocation.
    """
    m = ns
    for i in range(ns):
        out[i, 0] = subject[i, 0]
        out[i, 1] = subject[i, 1]
    for e in range(nc):
        if m == 0:
            break
        f = (e + 1) % nc
        ay = clip[e, 0]
        az = clip[e, 1]
        ey = clip[f, 0] - ay
        ez = clip[f, 1] - az
        for i in range(m):
            tmp[i, 0] = out[i, 0]
            tmp[i, 1] = out[i, 1]
        k = 0
        for i in range(m):
            j = (i + 1) % m
            py = tmp[i, 0]
            pz = tmp[i, 1]
            qy = tmp[j, 0]
            qz = tmp[j, 1]
            sp = ey * (pz - az) - ez * (py - ay)  # >= 0: p on the inner (left) side
            sq = ey * (qz - az) - ez * (qy - ay)
            if sp >= 0.0:
                out[k, 0] = py
                out[k, 1] = pz
                k += 1
            if (sp >= 0.0) != (sq >= 0.0):
                t = sp / (sp - sq)
                out[k, 0] = py + t * (qy - py)
                out[k, 1] = pz + t * (qz - pz)
                k += 1
        m = k
    if m < 3:
        return 0
    return m
