"""The saved form of an imported creature's living body (:class:`~ecs_loco.rig_pose.LivingState`: springs,
head, layered clip, IK weights), checked against its rig when read back."""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.codecs_checks import Reader
from ecs_loco.gltf.rig import Rig, RigAnimation
from ecs_loco.rig_pose import Layer, LivingState

__all__ = ["living_data", "living_from_data"]


_LIVING = ("look", "bob", "tips", "velocities", "targets", "fresh", "target", "layer", "ik_weight", "ik_goal", "ik_rate")
_LAYER = ("name", "clip", "times", "mats", "bones", "weight", "start_tick")


def living_data(state: LivingState, rig: Rig) -> dict[str, Any]:
    """One creature's :class:`~ecs_loco.rig_pose.LivingState` (its head entity is not saved: restore sets it).

    A layered clip that is one of ``rig``'s own animations is saved by name;
    any other (a :class:`~ecs_loco.gltf.rig.RigAnimation` the game made) by its keys.
    """
    if not isinstance(state, LivingState):
        raise TypeError(f"a save holds living states that are ecs_loco.rig_pose.LivingState, got {type(state).__name__}")
    layer = None
    if state.layer is not None:
        lay = state.layer
        own = rig.animations.get(lay.name) is lay.animation
        layer = {
            "name": str(lay.name),
            "clip": str(lay.name) if own else None,
            "times": None if own else np.array(lay.animation.times, np.float64),
            "mats": None if own else np.array(lay.animation.mats, np.float64),
            "bones": np.array(lay.bones, bool),
            "weight": float(lay.weight),
            "start_tick": int(lay.start_tick),
        }

    def opt(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else np.array(a, np.float64)

    return {
        "look": np.array(state.look, np.float64),
        "bob": float(state.bob),
        "tips": np.array(state.tips, np.float64),
        "velocities": np.array(state.velocities, np.float64),
        "targets": np.array(state.targets, np.float64),
        "fresh": bool(state.fresh),
        "target": opt(state.target),
        "layer": layer,
        "ik_weight": opt(state.ik_weight),
        "ik_goal": opt(state.ik_goal),
        "ik_rate": opt(state.ik_rate),
    }


def living_from_data(d: Any, where: str, rig: Rig, limb_count: int) -> LivingState:
    """The state of :func:`living_data`, checked against the creature's ``rig`` and ``limb_count``.

    Its ``entity`` is 0 until restore sets the creature's head. A layered
    clip saved by name must be one of ``rig.animations`` (the restored state
    plays that very animation); IK weights and their goals lie in [0, 1],
    rates are >= 0. Raises ValueError naming the first thing wrong.
    """
    r = Reader(d, where, _LIVING)
    tips = r.array("tips", "f", (None, 3))
    F = len(tips)
    look = r.array("look", "f", (2,))
    state = LivingState(0, look, r.number("bob"), tips, r.array("velocities", "f", (F, 3)),
                        r.array("targets", "f", (F, 3)), fresh=r.flag("fresh"))
    state.target = r.array("target", "f", (3,)) if r.optional("target") else None
    ik = {}
    for key, hi in (("ik_weight", 1.0), ("ik_goal", 1.0), ("ik_rate", None)):
        if r.optional(key):
            a = r.array(key, "f", (limb_count,))
            if np.any(a < 0.0) or (hi is not None and np.any(a > hi)):
                want = "in [0, 1]" if hi is not None else ">= 0"
                raise ValueError(f"{r.at(key)} must be {want}, got {a}")
            ik[key] = a
        else:
            ik[key] = None
    if (ik["ik_goal"] is None) != (ik["ik_rate"] is None) or (ik["ik_goal"] is not None and ik["ik_weight"] is None):
        raise ValueError(f"{where}: ik_goal and ik_rate are saved together, with ik_weight")
    state.ik_weight, state.ik_goal, state.ik_rate = ik["ik_weight"], ik["ik_goal"], ik["ik_rate"]
    if r.optional("layer"):
        lr = r.sub("layer", _LAYER)
        name = lr.text("name")
        if lr.optional("clip"):
            clip = lr.text("clip", tuple(rig.animations))
            animation = rig.animations[clip]
        else:
            times = lr.array("times", "f", (None,))
            if len(times) < 2 or times[0] != 0.0 or np.any(np.diff(times) <= 0):
                raise ValueError(f"{lr.at('times')} must start at 0 and increase strictly, with at least 2 keys")
            animation = RigAnimation(times, lr.array("mats", "f", (len(times), rig.joint_count, 4, 4)))
        state.layer = Layer(name, animation, lr.array("bones", "b", (rig.joint_count,)),
                            lr.number("weight", 0.0, 1.0), lr.integer("start_tick"))
    return state
