"""Brute-force references for the mesh casts: every ray against every triangle, in plain numpy.

Independent of the compiled casts: rays by the plane-and-barycentric test
(not Möller-Trumbore), spheres by the first time the centre's distance to a
triangle (Ericson's closest-point regions) drops to the radius, found on a
dense grid of times and refined by bisection.
"""

from __future__ import annotations

import numpy as np


def ray_hits(tri: np.ndarray, o: np.ndarray, d: np.ndarray, reach: np.ndarray, cull: bool) -> tuple[np.ndarray, np.ndarray]:
    """Nearest ``(t (n,), triangle (n,))`` of rays ``o``, ``d`` (unit) ``(n, 3)`` over world triangles ``(M, 3, 3)``."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    dn = d @ n.T  # (rays, tris)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("mk,mk->m", a, n)[None, :] - o @ n.T
        t = t / dn
        p = o[:, None, :] + t[..., None] * d[:, None, :]
        inside = np.ones(t.shape, bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("rmk,mk->rm", np.cross(v - u, p - u[None]), n) >= -1e-12
    ok = inside & (t >= 0.0) & (t <= reach[:, None]) & (dn != 0.0)
    if cull:
        ok &= dn < 0.0
    t = np.where(ok, t, np.inf)
    k = np.argmin(t, axis=1)
    return t[np.arange(len(o)), k], np.where(np.isfinite(t.min(axis=1)), k, -1)


def point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance of points ``(n, 3)`` to triangles ``(M, 3, 3)``: ``(n, M)`` (Ericson's regions)."""
    a, b, c = (tri[None, :, k] for k in range(3))
    p = p[:, None, :]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    bp = p - b
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    cp = p - c
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
    with np.errstate(divide="ignore", invalid="ignore"):
        den = 1.0 / (va + vb + vc)
        u, w = vb * den, vc * den
        q = a + u[..., None] * ab + w[..., None] * ac
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    regions = [
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + t_bc[..., None] * (c - b)),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + t_ac[..., None] * ac),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + t_ab[..., None] * ab),
        ((d6 >= 0) & (d5 <= d6), np.broadcast_to(c, q.shape)),
        ((d3 >= 0) & (d4 <= d3), np.broadcast_to(b, q.shape)),
        ((d1 <= 0) & (d2 <= 0), np.broadcast_to(a, q.shape)),
    ]
    for mask, value in regions:  # the later (vertex) regions take precedence, as in Ericson's order
        q = np.where(mask[..., None], value, q)
    return np.linalg.norm(p - q, axis=-1)


def sphere_hits(tri: np.ndarray, o: np.ndarray, d: np.ndarray, reach: float, radius: float,
                steps: int = 400) -> np.ndarray:
    """First distance ``(n,)`` (inf for none within ``reach``) at which a sphere moving from ``o``
    along unit ``d`` comes within ``radius`` of any triangle (both sides count)."""
    ts = np.linspace(0.0, reach, steps + 1)
    out = np.full(len(o), np.inf)
    for i in range(len(o)):
        dist = point_triangle_distance(o[i] + ts[:, None] * d[i], tri).min(axis=1)
        touch = np.flatnonzero(dist <= radius)
        if not touch.size:
            continue
        j = touch[0]
        if j == 0:
            out[i] = 0.0
            continue
        lo, hi = ts[j - 1], ts[j]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if point_triangle_distance((o[i] + mid * d[i])[None], tri).min() <= radius:
                hi = mid
            else:
                lo = mid
        out[i] = hi
    return out
