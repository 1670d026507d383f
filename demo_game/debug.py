"""Debug views as line and sphere batches (numpy, no GL).

Each builder reads the locomotion world's packed columns for *every*
procedural creature at once and returns ``(points (2K, 3), colours (2K, 4))``
line pairs, or sphere instance rows. :data:`VIEWS` lists the views with their
keys; :func:`build` assembles the enabled ones.

Two views show feature data when the world has it, and fall back otherwise:
the support view colours each polygon by the creature's stability margin
(``LocomotionWorld.support_margin`` ``(B,)``, else computed here with
:func:`ecs_loco.core.support.support_margin`), and the targets view colours
each target by its foothold score (``Target.score`` ``(L,)`` in [0, 1]) when
that field exists. The support view also marks, with a short amber tick, the
feet whose step is held back by the stability gate (``TipConstraint.waiting``
``(L,)`` seconds > 0) when that field exists.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.components import AwarenessCircle, Body, Target, TipConstraint, Transform, Weight
from ecs_loco.components.weight import ARC_SAMPLES
from demo_game.instances import segment_rows, sphere_rows
from ecs_loco.core.clearance import bone_pairs, touching_bones
from ecs_loco.core.support import support_margin

BLUE = (0.2, 0.45, 1.0, 1.0)
RED = (1.0, 0.15, 0.1, 1.0)
GREEN = (0.2, 1.0, 0.35, 1.0)
YELLOW = (1.0, 0.9, 0.1, 1.0)
CYAN = (0.3, 0.95, 1.0, 1.0)
WHITE = (1.0, 1.0, 1.0, 1.0)
AMBER = (1.0, 0.65, 0.1, 1.0)
#: A support polygon whose centre of mass is inside by less than this (m) is drawn amber, not green.
THIN_MARGIN = 0.03

#: (name, key label, description) in the order of the keys 5, 6, 7, 8, 9, 0.
VIEWS = (
    ("targets", "5", "limb targets (blue, or red to green by foothold score)"),
    ("rays", "6", "downward target rays"),
    ("awareness", "7", "awareness circle, blocked arcs red"),
    ("com", "8", "centre of mass"),
    ("support", "9", "support polygon of planted feet (green: COM inside, red: outside)"),
    ("traversability", "0", "traversability segments (red = blocked)"),
)

#: Views drawn by the app itself rather than :func:`build`: (name, key label, description).
APP_VIEWS = (
    ("capsules", "O", "bone capsules of every procedural leg (red where two legs' bones touch)"),
    ("footfall", "F", "footfall diagram of the player's feet, last seconds (bars: planted)"),
)

#: Capsules apart and touching, and how much of their colour is unlit (emissive).
CAPSULE = (0.62, 0.80, 0.95, 1.0)
CAPSULE_EMISSIVE = 0.45
CONTACT_EMISSIVE = 1.0
#: The footfall diagram's planted bar, swing gap and the line at each step's start (RGBA 0-255).
STANCE_RGBA = (240, 235, 220, 235)
SWING_RGBA = (20, 24, 34, 150)

#: Line segments per awareness circle.
CIRCLE_SEGMENTS = 64


def _pairs(a: np.ndarray, b: np.ndarray, colour) -> tuple[np.ndarray, np.ndarray]:
    pts = np.empty((2 * len(a), 3))
    pts[0::2], pts[1::2] = a, b
    c = np.asarray(colour, float)
    col = np.repeat(np.broadcast_to(c, (len(a), 4)), 2, axis=0) if c.ndim == 1 else np.repeat(c, 2, axis=0)
    return pts, col


def column(tables, component, name: str):
    """The packed column ``name`` of ``component`` in ``tables`` (``w.body`` / ``w.limb``), or None
    when the component has no such field (a feature that has not landed in this build)."""
    return getattr(tables[component], name) if name in component._fields else None


def score_colours(score: np.ndarray) -> np.ndarray:
    """``(n, 4)`` RGBA from foothold scores ``(n,)`` in [0, 1]: red (0) through yellow to green (1)."""
    s = np.clip(np.nan_to_num(np.asarray(score, float), nan=0.0), 0.0, 1.0)[:, None]
    red, yellow, green = np.array(RED), np.array(YELLOW), np.array(GREEN)
    return np.where(s < 0.5, red + (yellow - red) * (2 * s), yellow + (green - yellow) * (2 * s - 1))


def target_spheres(w) -> np.ndarray:
    """A sphere on each limb target: blue, or by ``Target.score`` when the world scores footholds."""
    score = column(w.limb, Target, "score")
    colour = BLUE if score is None else score_colours(score)
    return sphere_rows(w.limb[Target].position, 0.07, colour, emissive=0.6)


def rays(w):
    """From above each target (the body's height plus a margin) straight down to it; red if no ground."""
    tg = w.limb[Target]
    top = tg.position.copy()
    top[:, 1] = w.body[Transform].position[w.limb_body, 1] + 0.6
    colour = np.where(tg.grounded[:, None], np.array(CYAN), np.array(RED))
    return _pairs(top, tg.position, colour)


def awareness(w):
    """The awareness circle on the ground plane under each body; arcs within the half-width of a blocked
    probe direction are red."""
    B = w.B
    T = w.body[Transform]
    circle = w.body[AwarenessCircle]
    k = np.arange(CIRCLE_SEGMENTS + 1)
    rel = 2 * np.pi * k / CIRCLE_SEGMENTS  # body-relative, from +Z toward +X like the probes
    ang = T.yaw[:, None] + rel[None, :]
    r = circle.radius[:, None]
    ground, _ = w.terrain.ground_at(T.position[:, 0], T.position[:, 2])
    y = np.broadcast_to((ground + 0.05)[:, None], ang.shape)
    p = np.stack([T.position[:, 0:1] + r * np.sin(ang), y, T.position[:, 2:3] + r * np.cos(ang)], axis=-1)
    mid = 2 * np.pi * (k[:-1] + 0.5) / CIRCLE_SEGMENTS
    probe = 2 * np.pi * np.arange(ARC_SAMPLES) / ARC_SAMPLES
    d = np.abs((mid[:, None] - probe[None, :] + np.pi) % (2 * np.pi) - np.pi)  # (S, K)
    hw = np.radians(w.body[Body].arc_half_width_deg)[:, None, None]
    red = np.any((d[None] <= hw) & circle.blocked[:, None, :], axis=2)  # (B, S)
    colour = np.where(red.reshape(-1, 1), np.array(RED), np.array(WHITE))
    a = p[:, :-1].reshape(-1, 3)
    b = p[:, 1:].reshape(-1, 3)
    del B
    return _pairs(a, b, colour)


def com_spheres(w) -> np.ndarray:
    return sphere_rows(w.com, 0.1, YELLOW, emissive=0.7)


def com_lines(w):
    """A plumb line through each centre of mass (from 0.8 m above it to the ground) and a cross
    where it meets the ground: lines draw over the body, so it shows even inside it."""
    ground, _ = w.terrain.ground_at(w.com[:, 0], w.com[:, 2])
    g = w.com.copy()
    g[:, 1] = ground + 0.03
    top = w.com + (0.0, 0.8, 0.0)
    a = [top, g - (0.3, 0, 0), g - (0, 0, 0.3)]
    b = [g, g + (0.3, 0, 0), g + (0, 0, 0.3)]
    return _pairs(np.concatenate(a), np.concatenate(b), YELLOW)


def hull_edges(feet: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Which directed pairs ``(i, j)`` of each creature's feet are convex-hull edges.

    ``feet`` ``(C, N, 2)`` ground-plane points, ``valid`` ``(C, N)``. Returns
    ``(C, N, N)`` bool: ``i -> j`` with every other valid foot on its left (or on
    the line, within a small tolerance); collinear feet give both directions.
    """
    a = feet[:, :, None, :]
    b = feet[:, None, :, :]
    e = b - a  # (C, N, N, 2)
    rel = feet[:, None, None, :, :] - a[:, :, :, None, :]  # (C, N, N, K, 2)
    cross = e[..., None, 0] * rel[..., 1] - e[..., None, 1] * rel[..., 0]
    scale = np.maximum(np.linalg.norm(e, axis=-1), 1e-9)[..., None]
    right = (cross / scale < -1e-6) & valid[:, None, None, :]
    n = feet.shape[1]
    pair = valid[:, :, None] & valid[:, None, :] & ~np.eye(n, dtype=bool)[None]
    return pair & ~np.any(right, axis=-1)


def creature_com(w, plan) -> np.ndarray:
    """``(C, 3)`` centre of mass of each creature of ``plan`` (its sections' COMs weighted by their
    body plus limb weights), world frame."""
    C = len(plan.creature_head)
    wl = w.limb[Weight].value
    total = w.body[Weight].value + np.bincount(w.limb_body, weights=wl, minlength=w.B)
    c, ok = plan.body_creature, plan.body_creature >= 0
    num = np.zeros((C, 3))
    den = np.zeros(C)
    np.add.at(num, c[ok], w.com[ok] * total[ok, None])
    np.add.at(den, c[ok], total[ok])
    head = w.com[plan.creature_head]
    return np.where((den > 0)[:, None], num / np.maximum(den, 1e-12)[:, None], head)


def support_margins(w, plan, feet: np.ndarray, valid: np.ndarray, com: np.ndarray) -> np.ndarray:
    """``(C,)`` signed stability margin (m) of each creature: the world's own ``support_margin``
    of its head body when the world computes one, else the margin of ``com`` ``(C, 3)`` in the
    hull of ``feet`` ``(C, N, 3)`` where ``valid`` ``(C, N)``."""
    m = getattr(w, "support_margin", None)
    if m is not None and len(m) == w.B and w.B:
        return np.asarray(m, float)[plan.creature_head]
    return support_margin(feet[..., [0, 2]], valid, com[:, [0, 2]])


def margin_colours(margin: np.ndarray) -> np.ndarray:
    """``(C, 4)``: red outside (margin < 0), amber inside by less than :data:`THIN_MARGIN`, else green."""
    m = np.asarray(margin, float)[:, None]
    return np.where(m < 0, np.array(RED), np.where(m < THIN_MARGIN, np.array(AMBER), np.array(GREEN)))


def waiting_marks(tips: np.ndarray, waiting: np.ndarray, height: float = 0.3):
    """Amber ticks straight up from the tips ``(L, 3)`` whose ``waiting`` ``(L,)`` seconds are > 0:
    the feet that want to step but are held until lifting them is safe."""
    held = np.asarray(waiting, float) > 0
    return _pairs(tips[held], tips[held] + (0.0, height, 0.0), AMBER)


def support(w, plan):
    """Edges of the support polygon (convex hull of planted tips, ground plane) of each creature,
    coloured by its stability margin, and a cross on the ground under its centre of mass."""
    slots = plan.foot_slots
    if slots.size == 0:
        return np.zeros((0, 3)), np.zeros((0, 4))
    tips = w.joints[np.arange(w.L), plan.tip_index]
    planted = w.limb[TipConstraint].planted
    valid = (slots >= 0) & planted[np.maximum(slots, 0)]
    pts = tips[np.maximum(slots, 0)]  # (C, N, 3)
    com = creature_com(w, plan)
    colour = margin_colours(support_margins(w, plan, pts, valid, com))
    edges = hull_edges(pts[..., [0, 2]], valid)
    c, i, j = np.nonzero(edges)
    lift = np.array([0.0, 0.04, 0.0])
    hull = _pairs(pts[c, i] + lift, pts[c, j] + lift, colour[c])
    ground, _ = w.terrain.ground_at(com[:, 0], com[:, 2])
    g = com.copy()
    g[:, 1] = ground + 0.04
    dx, dz = np.array([0.15, 0.0, 0.0]), np.array([0.0, 0.0, 0.15])
    cross = _pairs(np.concatenate([g - dx, g - dz]), np.concatenate([g + dx, g + dz]), np.concatenate([colour, colour]))
    parts = [hull, cross]
    waiting = column(w.limb, TipConstraint, "waiting")
    if waiting is not None:
        parts.append(waiting_marks(tips, waiting))
    return np.concatenate([p for p, _ in parts]), np.concatenate([c for _, c in parts])


def traversability(w):
    """Centre of mass to each target; red where Traversability marked the target blocked."""
    tg = w.limb[Target]
    colour = np.where(tg.traversable[:, None], np.array(GREEN), np.array(RED))
    return _pairs(w.com[w.limb_body], tg.position, colour)


def bone_contacts(w, pairs=None) -> np.ndarray:
    """``(L, J-1)`` bool: procedural bones within the sum of their radii of a bone of another leg of the
    same creature (:func:`ecs_loco.core.clearance.touching_bones`, on the world's joints and bone radii).

    ``pairs``: the creature's bone pairs (:func:`bone_pairs`), computed when not given.
    """
    if pairs is None:
        pairs = bone_pairs(w.chain_root[w.limb_body], w.joint_count - 1)
    return touching_bones(w.joints, w.bone_radii, pairs)


def capsule_rows(w, pairs=None) -> tuple[np.ndarray, np.ndarray]:
    """``(cylinder rows, sphere rows)``: each procedural bone as a capsule of its radius (a cylinder and a
    sphere at each end), pale blue, or red where it touches another leg's bone (:func:`bone_contacts`)."""
    J = w.joints.shape[1]
    bone = np.arange(J - 1)[None, :] < (w.joint_count[:, None] - 1)  # (L, J-1) real bones
    touch = bone_contacts(w, pairs) & bone
    limb, k = np.nonzero(bone)
    a, b = w.joints[limb, k], w.joints[limb, k + 1]
    r = w.bone_radii[limb, k]
    red = touch[limb, k]
    colour = np.where(red[:, None], np.array(RED), np.array(CAPSULE))
    cyl = segment_rows(a, b, r, r, colour)
    cyl[:, 22] = np.where(red, CONTACT_EMISSIVE, CAPSULE_EMISSIVE)
    caps = sphere_rows(np.concatenate([a, b]), np.concatenate([r, r]), np.concatenate([colour, colour]))
    caps[:, 22] = np.where(np.concatenate([red, red]), CONTACT_EMISSIVE, CAPSULE_EMISSIVE)
    return cyl, caps


def footfall_image(history: np.ndarray, row_px: int = 10, gap_px: int = 3) -> np.ndarray:
    """The footfall (Hildebrand) diagram as an RGBA image ``(H, T, 4)`` uint8, top row first.

    ``history`` ``(T, F)`` bool: whether each of ``F`` feet was planted at
    each of ``T`` ticks, oldest first. Each foot is a band ``row_px`` high
    (first foot on top, ``gap_px`` between bands), light where planted (a
    stance bar) and dark where it swings; time runs left to right.
    """
    h = np.asarray(history, bool)
    if h.ndim != 2:
        raise ValueError(f"history must be (ticks, feet) bool, got shape {h.shape}")
    T, F = h.shape
    band = row_px + gap_px
    img = np.zeros((max(F * band - gap_px, 0), T, 4), np.uint8)
    for f in range(F):
        img[f * band: f * band + row_px] = np.where(h[:, f, None], np.array(STANCE_RGBA, np.uint8),
                                                    np.array(SWING_RGBA, np.uint8))[None]
    return img


def build(w, plan, enabled: set[str]):
    """``(line points, line colours, sphere rows)`` for the enabled views (all procedural creatures)."""
    lines, spheres = [], []
    if w.L == 0 or not enabled:
        return np.zeros((0, 3)), np.zeros((0, 4)), np.zeros((0, 24), np.float32)
    if "targets" in enabled:
        spheres.append(target_spheres(w))
    if "rays" in enabled:
        lines.append(rays(w))
    if "awareness" in enabled:
        lines.append(awareness(w))
    if "com" in enabled:
        spheres.append(com_spheres(w))
        lines.append(com_lines(w))
    if "support" in enabled:
        lines.append(support(w, plan))
    if "traversability" in enabled:
        lines.append(traversability(w))
    pts = np.concatenate([p for p, _ in lines]) if lines else np.zeros((0, 3))
    col = np.concatenate([c for _, c in lines]) if lines else np.zeros((0, 4))
    sph = np.concatenate(spheres) if spheres else np.zeros((0, 24), np.float32)
    return pts, col, sph
