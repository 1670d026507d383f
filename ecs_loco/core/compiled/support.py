"""Compiled twins of :mod:`ecs_loco.core.support`'s kernels, one creature at a time.

Same operations in the same order as the numpy kernels (read those for the
geometry), so the margins agree bit for bit. ``_max``/``_min`` return their
second argument on ties, as numpy's ``maximum``/``minimum`` do.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core import jit, support
from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled._numba import maximum as _max
from ecs_loco.core.compiled._numba import minimum as _min
from ecs_loco.core.support import _BIG, _FAR, _FLOOR, REL_EPS


def margin(x, z, cx, cz):
    """``support._margin``; the reference measures a batch with a centre of mass very far off.

    The feet's centroids come from numpy's ``mean``: it sums one creature's feet pairwise (an ``(N, 1)``
    array reduces as a contiguous run) but a crowd's row after row, and the margin depends on its last bit.
    """
    out = np.empty(x.shape[1])
    if margin_into(x, z, np.ascontiguousarray(cx), np.ascontiguousarray(cz), x.mean(axis=0), z.mean(axis=0), out):
        return out
    return jit.reference_of(support._margin)(x, z, cx, cz)


def floor(pts, mask, com, out):
    """``support._floor``, with numpy's arctan2 of each foot about the centre of mass."""
    with np.errstate(invalid="ignore"):
        angle = np.arctan2(pts[..., 1] - com[:, 1:], pts[..., 0] - com[:, :1])
    margin_floor_into(pts, mask, com, angle, out)
    return out


@kernel
def margin_into(x, z, cx, cz, mean_x, mean_z, out):
    """``_margin`` of feet ``x, z`` ``(N, B)`` (all slots filled), their centroids ``mean_x, mean_z`` ``(B,)`` and
    COMs ``cx, cz`` ``(B,)`` into ``out`` ``(B,)``.

    Returns False, leaving ``out`` partly written, when some COM is more than
    ``2**60`` feet-spreads away: the caller then runs the numpy kernel, which
    measures those directly.
    """
    feet, batch = x.shape
    xs = np.empty(feet)
    zs = np.empty(feet)
    for b in range(batch):
        ref_x = mean_x[b]
        ref_z = mean_z[b]
        ax = 0.0
        az = 0.0
        for k in range(feet):
            xs[k] = x[k, b] - ref_x
            zs[k] = z[k, b] - ref_z
            ax = _max(ax, abs(xs[k])) if k else abs(xs[k])
            az = _max(az, abs(zs[k])) if k else abs(zs[k])
        px = cx[b] - ref_x
        pz = cz[b] - ref_z
        reach = _max(ax, az)
        com_reach = _max(abs(px), abs(pz))
        if not reach > 0.0:
            reach = com_reach
        power = math.frexp(reach if reach > 0.0 else 1.0)[1]
        power = min(max(power, -1000), 1000)
        shrink = math.ldexp(1.0, -power)
        grow = math.ldexp(1.0, power)
        if com_reach * shrink > _FAR:
            return False
        xmin = xmax = zmin = zmax = 0.0
        for k in range(feet):
            xs[k] = xs[k] * shrink
            zs[k] = zs[k] * shrink
            if k == 0:
                xmin = xmax = xs[0]
                zmin = zmax = zs[0]
            else:
                xmin = _min(xmin, xs[k])
                xmax = _max(xmax, xs[k])
                zmin = _min(zmin, zs[k])
                zmax = _max(zmax, zs[k])
        px = px * shrink
        pz = pz * shrink
        tol = REL_EPS * _max(xmax - xmin, zmax - zmin)

        inner = _BIG
        inner_back = _BIG
        seg2 = _BIG
        all_not_edge = True
        for i in range(feet):
            xi, zi = xs[i], zs[i]
            for j in range(i + 1, feet):
                dx = xs[j] - xi
                dz = zs[j] - zi
                w = dx * zi - dz * xi
                lo = np.inf
                hi = -np.inf
                for k in range(feet):
                    term = dx * zs[k] - dz * xs[k]
                    lo = _min(lo, term)
                    hi = _max(hi, term)
                lo = lo - w
                hi = hi - w
                length = math.sqrt(dx * dx + dz * dz)
                slack = length * tol
                short = length <= tol
                not_forward = lo + slack < 0.0 or short
                not_backward = hi - slack > 0.0 or short
                not_edge = not_forward and not_backward
                all_not_edge = all_not_edge and not_edge
                length = _max(length, _FLOOR)
                ex = px - xi
                ez = pz - zi
                left = (dx * ez - dz * ex) / length
                inner = _min(inner, (_BIG if not_forward else 0.0) + left)
                inner_back = _min(inner_back, (_BIG if not_backward else 0.0) - left)
                t = (dx * ex + dz * ez) / (length * length)
                t = _min(_max(t, 0.0), 1.0)
                rx = ex - t * dx
                rz = ez - t * dz
                seg2 = _min(seg2, (rx * rx + rz * rz) + (_BIG if not_edge else 0.0))
        inner = _min(inner, inner_back)
        inside = inner > 0.0 and not all_not_edge
        near2 = 0.0
        for k in range(feet):
            ex = px - xs[k]
            ez = pz - zs[k]
            d2 = ex * ex + ez * ez
            near2 = _min(near2, d2) if k else d2
        if inside:
            out[b] = inner * grow
        else:
            out[b] = -_min(math.sqrt(seg2), math.sqrt(near2)) * grow
    return True


@kernel
def margin_floor_into(pts, mask, com, angle, out):
    """``margin_floor`` of ``pts`` ``(B, N, 2)``, ``mask`` ``(B, N)``, ``com`` ``(B, 2)`` into ``out`` ``(B,)``.

    ``angle`` ``(B, N)``: numpy's arctan2 of each foot about the COM (libm's
    differs from it in the last bit for some inputs, and the order is sorted on it).
    """
    batch, feet = mask.shape
    xs = np.empty(feet)
    zs = np.empty(feet)
    ang = np.empty(feet)
    for b in range(batch):
        out[b] = -np.inf
        n = 0
        finite = True
        for k in range(feet):
            if mask[b, k]:
                x = pts[b, k, 0] - com[b, 0]
                z = pts[b, k, 1] - com[b, 1]
                if not (math.isfinite(x) and math.isfinite(z)):
                    finite = False
                a = angle[b, k]
                # Stable insertion by angle round the COM (numpy: argsort kind="stable").
                m = n
                while m > 0 and ang[m - 1] > a:
                    ang[m], xs[m], zs[m] = ang[m - 1], xs[m - 1], zs[m - 1]
                    m -= 1
                ang[m], xs[m], zs[m] = a, x, z
                n += 1
        if n < 3 or not finite:
            continue
        best = np.inf
        ok = True
        for k in range(n):
            x, z = xs[k], zs[k]
            xn, zn = xs[(k + 1) % n], zs[(k + 1) % n]
            cross = x * zn - z * xn
            if not cross > 0.0:
                ok = False
                break
            ex, ez = xn - x, zn - z
            best = _min(best, cross / math.sqrt(ex * ex + ez * ez))
        if ok:
            out[b] = best
