"""Helpers for creatures built by hand from the components, in a game's own esper world.

A hand-built creature is one body entity (``Body``, ``Transform``, ``Motion``,
``MovementIntent``, ``Weight``, ``AwarenessCircle``) and one entity per leg
(``Limb``, ``TipConstraint``, ``Target``, ``Weight``). These three helpers do
the tedious parts, and each can be skipped by setting the same fields
yourself:

- :func:`rest_chain`: a leg's rest joints ``(J, 3)`` in body frame from its hip
  and bone lengths;
- :func:`link_limbs`: ``Limb.opposite`` and ``Limb.neighbours`` from the legs'
  sides and hip positions;
- :func:`plant_feet`: feet, targets and rest offsets on the ground under the
  rest pose, and the body at its ride height.

All three work in the *current* esper world and only once, at set-up; the
systems check the finished assembly when they first see it and raise
:class:`systems.AssemblyError` naming the entity if it is inconsistent.
Frames as everywhere: body frame +Z forward, +Y up, +X the creature's left.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import esper
import numpy as np

from ecs_loco.components import Body, Limb, Target, TipConstraint, Transform
from ecs_loco.core.ground import Ground


def _vector3(name: str, value: Any) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be 3 numbers, got {value!r}") from None
    if v.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {v.shape} from {value!r}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def rest_chain(
    hip: Sequence[float],
    lengths: Sequence[float],
    *,
    rise_deg: float = 30.0,
    splay_deg: float = 20.0,
) -> np.ndarray:
    """Rest joints ``(len(lengths) + 1, 3)`` in body frame for a leg from ``hip``.

    The first bone leaves the hip outward (away from the body's centre line,
    along +X for a hip at x > 0 and −X for x < 0) rising ``rise_deg`` above
    horizontal: the knee. The remaining bones share one direction, down and
    outward at ``splay_deg`` from vertical, so the foot ends below and outside
    the knee: the sprawled stance of a spider or a crab. A hip on the centre
    line (x = 0) points its leg forward (+Z) for z >= 0, back otherwise.

    Raises ValueError for a hip that is not 3 finite numbers, fewer than two
    bone lengths, a length <= 1 mm, or angles outside (-90, 90) degrees.
    """
    h = _vector3("hip", hip)
    try:
        bones = np.asarray(lengths, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"lengths must be numbers, got {lengths!r}") from None
    if bones.ndim != 1 or bones.size < 2:
        raise ValueError(f"lengths must be two or more bone lengths, got {lengths!r}")
    if not np.all(np.isfinite(bones)) or np.any(bones <= 1e-3):
        raise ValueError(f"lengths must be finite and > 1 mm each, got {lengths!r}")
    for name, angle in (("rise_deg", rise_deg), ("splay_deg", splay_deg)):
        if not (isinstance(angle, (int, float)) and math.isfinite(angle) and -90.0 < angle < 90.0):
            raise ValueError(f"{name} must be in (-90, 90) degrees, got {angle!r}")
    if abs(h[0]) > 1e-9:
        out = np.array([math.copysign(1.0, h[0]), 0.0, 0.0])
    else:
        out = np.array([0.0, 0.0, 1.0 if h[2] >= 0 else -1.0])
    up = np.array([0.0, 1.0, 0.0])
    a, b = math.radians(rise_deg), math.radians(splay_deg)
    thigh = math.cos(a) * out + math.sin(a) * up
    shin = math.sin(b) * out - math.cos(b) * up
    joints = [h, h + bones[0] * thigh]
    for length in bones[1:]:
        joints.append(joints[-1] + length * shin)
    return np.array(joints)


def _limb(entity: Any) -> Limb:
    if isinstance(entity, bool) or not isinstance(entity, (int, np.integer)):
        raise TypeError(f"limbs must hold entity ids (int), got {entity!r}")
    if not esper.entity_exists(int(entity)) or not esper.has_component(int(entity), Limb):
        raise ValueError(f"entity {entity} is not a limb entity (it has no Limb component) in this esper world")
    return esper.component_for_entity(int(entity), Limb)


def link_limbs(limbs: Iterable[int]) -> None:
    """Set ``Limb.opposite`` and ``Limb.neighbours`` for the given limb entities.

    Limbs are grouped by ``Limb.body``. On each body, left and right limbs are
    ordered front to hind by their hip's z in body frame, and the k-th left
    limb is paired with the k-th right one (its mirror image on a symmetric
    creature); each limb's neighbours are the limbs just in front of and just
    behind it on its own side. Existing links of these limbs are overwritten.

    Raises TypeError for an id that is not an int, ValueError for an id that is
    not a limb entity of the current world, or a body whose left and right
    limbs differ in number (naming the body and the limbs); nothing is changed
    then.
    """
    ids = [int(e) if not isinstance(e, bool) and isinstance(e, (int, np.integer)) else e for e in limbs]
    comps = {e: _limb(e) for e in ids}
    if not comps:
        raise ValueError("limbs must name at least one limb entity, got none")
    by_body: dict[int, list[int]] = {}
    for e, limb in comps.items():
        by_body.setdefault(limb.body, []).append(e)
    links: dict[int, tuple[int, tuple[int, ...]]] = {}
    for body, members in sorted(by_body.items()):
        sides = {
            side: sorted((e for e in members if comps[e].side == side), key=lambda e: (-comps[e].rest_joints[0][2], e))
            for side in ("left", "right")
        }
        left, right = sides["left"], sides["right"]
        if len(left) != len(right):
            raise ValueError(
                f"body entity {body} has {len(left)} left limbs {left} and {len(right)} right limbs {right}: "
                "every limb needs an opposite on the other side"
            )
        for row in (left, right):
            for k, e in enumerate(row):
                other = right[k] if row is left else left[k]
                near = tuple(row[j] for j in (k - 1, k + 1) if 0 <= j < len(row))
                links[e] = (other, near)
    for e, (other, near) in links.items():
        comps[e].opposite = other
        comps[e].neighbours = near


def plant_feet(body: int, terrain: Ground, *, settle: bool = True) -> None:
    """Put the feet of ``body``'s limbs on the ground under their rest pose.

    For every limb entity whose ``Limb.body`` is ``body``: the rest tip
    (``Limb.rest_joints[-1]``) is carried to the world by the body's
    ``Transform`` and dropped onto ``terrain``; that point becomes the planted
    ``TipConstraint`` (position, lift-off and destination) and the
    ``Target.position``, and the tip's body-frame x and z become
    ``Target.rest_offset``. With ``settle`` (default) the body is first set
    at ``Body.ride_height`` above the ground under its origin, level.

    Raises TypeError for an id that is not an int; ValueError when ``body`` is
    not a body entity (with Body and Transform), it has no limbs, a foot would
    stand outside the terrain, or a hip cannot reach the ground under its
    foot (the message names the limb entity and suggests a lower ride
    height). Nothing is changed when it raises.
    """
    if isinstance(body, bool) or not isinstance(body, (int, np.integer)):
        raise TypeError(f"body must be an entity id (int), got {body!r}")
    body = int(body)
    if not esper.entity_exists(body) or not (esper.has_component(body, Body) and esper.has_component(body, Transform)):
        raise ValueError(f"entity {body} is not a body entity (it needs Body and Transform) in this esper world")
    params = esper.component_for_entity(body, Body)
    tf = esper.component_for_entity(body, Transform)
    members = sorted(
        (e, limb) for e, limb in esper.get_component(Limb) if limb.body == body
    )
    if not members:
        raise ValueError(f"body entity {body} has no limbs: create limb entities with Limb({body}, ...) first")
    for e, _ in members:
        for comp in (TipConstraint, Target):
            if not esper.has_component(e, comp):
                raise ValueError(f"limb entity {e} has no {comp.__name__} component")

    position = np.array(tf.position, dtype=np.float64)
    yaw, pitch, roll = float(tf.yaw), float(tf.pitch), float(tf.roll)
    if settle:
        ground, inside = terrain.ground_at(position[0:1], position[2:3])
        if not inside[0]:
            raise ValueError(f"body entity {body} at {position.tolist()} stands outside the terrain")
        position[1] = float(ground[0]) + float(params.ride_height)
        pitch = roll = 0.0
    rotation = Transform(position, yaw=yaw, pitch=pitch, roll=roll).rotation.copy()

    rest = [np.asarray(limb.rest_joints) for _, limb in members]
    tips = np.array([r[-1] for r in rest])
    hips = np.array([r[0] for r in rest])
    feet = position + tips @ rotation.T
    hips_w = position + hips @ rotation.T
    ground, inside = terrain.ground_at(feet[:, 0], feet[:, 2])
    for (e, _), ok in zip(members, inside):
        if not ok:
            raise ValueError(f"limb entity {e}: its foot at {feet[_index(members, e)].tolist()} is outside the terrain")
    feet[:, 1] = ground
    reach = np.array([np.linalg.norm(np.diff(r, axis=0), axis=1).sum() for r in rest])
    too_far = np.linalg.norm(feet - hips_w, axis=1) > reach
    if np.any(too_far):
        k = int(np.flatnonzero(too_far)[0])
        raise ValueError(
            f"limb entity {members[k][0]} cannot reach the ground: its hip is "
            f"{np.linalg.norm(feet[k] - hips_w[k]):.3f} m from the ground under its foot and the leg reaches "
            f"{reach[k]:.3f} m; lower Body.ride_height (now {float(params.ride_height)}) or lengthen the leg"
        )

    if settle:
        tf.position = position
        tf.pitch = 0.0
        tf.roll = 0.0
        tf.rotation = rotation
    for (e, limb), foot, tip in zip(members, feet, tips):
        tc = esper.component_for_entity(e, TipConstraint)
        tc.position = foot
        tc.lift_off = foot
        tc.destination = foot
        tc.planted = True
        tc.progress = 0.0
        target = esper.component_for_entity(e, Target)
        target.rest_offset = (tip[0], 0.0, tip[2])
        target.position = foot
        limb.root = position + rotation @ np.asarray(limb.rest_joints[0])
        limb.tip = foot


def _index(members: list, entity: int) -> int:
    return next(i for i, (e, _) in enumerate(members) if e == entity)
