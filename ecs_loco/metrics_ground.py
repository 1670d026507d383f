"""What the metrics measure against the ground: joints' depth, the surface under the feet, its plane.

Helpers of :class:`ecs_loco.metrics.MetricsRecorder`, one per question, each
batched over the limbs or bodies of a :class:`LocomotionWorld`. On a ground of
meshes (one that answers ``raycast``) depths are along the surface's normal and
the plane is fitted in each body's frame; on a heightfield depths are vertical
gaps and the plane is fitted to heights.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components import Transform
from ecs_loco.core.vec import dot, norm
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.walls import casts_rays


def surface_depth(w: LocomotionWorld, points: np.ndarray, limb_rows: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(depth (n,), hit (n,), normal (n, 3), surface (n, 3))`` of world ``points`` ``(n, 3)`` of limbs
    ``limb_rows`` ``(n,)``: how far (m) each lies under the walkable surface of a mesh ground along that
    surface's normal, and the surface point found.

    Each point is cast along its body's down from a leg's reach over the
    body (measured along the body's up); ``depth`` is how far the point
    lies under the surface hit (negative: above it), 0 where nothing is hit.

    Raises:
        TypeError: the world's ground answers no ray casts (a heightfield's depths are vertical gaps).
    """
    if not casts_rays(w.terrain):
        raise TypeError(f"surface_depth needs a ground that answers raycast, got {type(w.terrain).__name__}")
    T = w.body[Transform]
    b = w.limb_body[limb_rows]
    up = T.rotation[b][:, :, 1]
    over = dot(T.position[b] - points, up) + w.reach[limb_rows]
    hits = w.terrain.raycast(points + up * over[:, None], -up, walls=False)
    depth = np.where(hits.hit, dot(hits.point - points, hits.normal), 0.0)
    return depth, hits.hit, hits.normal, hits.point

def joint_depth(w: LocomotionWorld, joints: np.ndarray) -> np.ndarray:
    """``(L,)`` m: how deep each limb's deepest joint of ``joints`` ``(L, J, 3)`` lies inside a mesh ground.

    A joint's depth is its distance to the nearest walkable face when it
    lies behind that face (``MeshGround.nearest_surface``), along that
    face's normal, so a joint by a thin slab's far face reads its depth
    under that face, not the slab's thickness. The search reaches as far
    as the joint's own body: a body outside the surface has the surface
    between it and any joint inside, nearer than that. A ground without
    ``nearest_surface`` is measured along the body's down
    (:func:`surface_depth`).
    """
    L, J = joints.shape[:2]
    flat = joints.reshape(-1, 3)
    limb_rows = np.repeat(np.arange(L), J)
    if not callable(getattr(w.terrain, "nearest_surface", None)):
        return surface_depth(w, flat, limb_rows)[0].reshape(L, J).max(axis=1)
    body = w.body[Transform].position[w.limb_body[limb_rows]]
    near = w.terrain.nearest_surface(flat, norm(flat - body), walls=False)
    depth = np.where(near.behind, near.distance, 0.0)
    return depth.reshape(L, J).max(axis=1)

def surface_normals(w: LocomotionWorld, surface: np.ndarray, normal: np.ndarray, hit: np.ndarray) -> np.ndarray:
    """``(B, 3)`` unit normal of the plane, in each body's frame, through the surface under its tips (a mesh
    ground; ``surface`` ``(L, 3)``, ``normal`` ``(L, 3)``, ``hit`` ``(L,)`` from :func:`surface_depth` of
    the tips).

    The plane is fitted to the surface points as heights along the body's
    up over its right and forward axes (on level ground exactly
    :func:`ground_normals`' fit); bodies whose tips do not span a plane
    use the mean normal of the surface under their tips, and the body's up
    where none is under them.
    """
    T = w.body[Transform]
    R = T.rotation
    lb = w.limb_body
    rel = surface - T.position[lb]
    dx, g, dz = (dot(rel, R[lb][:, :, k]) for k in range(3))
    coef, good = height_fit(lb, w.B, dx, dz, g, hit)
    local = np.stack([-coef[:, 0], np.ones(w.B), -coef[:, 1]], axis=-1)
    fitted = np.einsum("bij,bj->bi", R, local)
    mean = np.zeros((w.B, 3))
    np.add.at(mean, lb[hit], normal[hit])
    none = np.linalg.norm(mean, axis=-1) == 0.0
    mean[none] = R[none][:, :, 1]
    n = np.where(good[:, None], fitted, mean)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)

def ground_normals(w: LocomotionWorld, tip: np.ndarray) -> np.ndarray:
    """``(B, 3)`` unit normal of the plane fitted to the ground under each body's tips.

    Bodies whose tips do not span a plane (a centipede section's two feet)
    use the heightfield's slope across their footprint instead.
    """
    T = w.body[Transform]
    x, z = tip[:, 0], tip[:, 2]
    lb = w.limb_body
    g, hit = w.terrain.ground_at(x, z, below=T.position[lb, 1] + w.reach)
    cx = T.position[lb, 0]
    cz = T.position[lb, 2]
    dx, dz = x - cx, z - cz
    coef, good = height_fit(lb, w.B, dx, dz, g, hit)
    rr = w.footprint
    px, pz = T.position[:, 0], T.position[:, 2]
    py = T.position[:, 1] + rr  # from over a slope of up to 45 degrees across the footprint
    hx = (w.terrain.height_at(px + rr, pz, below=py) - w.terrain.height_at(px - rr, pz, below=py)) / (2 * rr)
    hz = (w.terrain.height_at(px, pz + rr, below=py) - w.terrain.height_at(px, pz - rr, below=py)) / (2 * rr)
    a = np.where(good, coef[:, 0], hx)
    b = np.where(good, coef[:, 1], hz)
    n = np.stack([-a, np.ones_like(a), -b], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def height_fit(group: np.ndarray, n_groups: int, dx: np.ndarray, dz: np.ndarray, y: np.ndarray,
                hit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares ``y = a*dx + b*dz + c`` per group over the points with ``hit``.

    ``group``, ``dx``, ``dz``, ``y``, ``hit``: ``(N,)`` (group index, offsets in metres along two axes, height in
    metres, whether the point counts). Returns ``coef`` ``(n_groups, 3)`` ``(a, b, c)`` and ``good``
    ``(n_groups,)``: the normal equations are well conditioned (``coef`` is 0 where not).
    """
    wt = hit.astype(float)

    def s(v):
        return np.bincount(group, weights=v * wt, minlength=n_groups)

    A = np.empty((n_groups, 3, 3))
    A[:, 0, 0], A[:, 0, 1], A[:, 0, 2] = s(dx * dx), s(dx * dz), s(dx)
    A[:, 1, 1], A[:, 1, 2], A[:, 2, 2] = s(dz * dz), s(dz), s(np.ones_like(dx))
    A[:, 1, 0], A[:, 2, 0], A[:, 2, 1] = A[:, 0, 1], A[:, 0, 2], A[:, 1, 2]
    rhs = np.stack([s(dx * y), s(dz * y), s(y)], axis=-1)
    det = np.linalg.det(A)
    scale = np.maximum(A[:, 0, 0] * A[:, 1, 1], 1e-12)
    good = np.abs(det) > 1e-6 * scale * np.maximum(A[:, 2, 2], 1.0)
    coef = np.zeros((n_groups, 3))
    if np.any(good):
        coef[good] = np.linalg.solve(A[good], rhs[good][..., None])[..., 0]
    return coef, good
