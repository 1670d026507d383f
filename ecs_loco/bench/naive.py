"""A deliberately naive crowd: every creature and every leg updated one by one.

This is the reference point of ``python -m ecs_loco.bench``, not part of the
library. It is written the way a per-object game script is (the thesis's
Unity components: one ``Update`` per body and per leg): Python loops over
creatures and limbs, small numpy vectors of three numbers, one terrain query
and one two-bone solve per leg per tick. It does *less* than the library's
seven systems (no blocked arcs, no reach guards, no traversability, no tilt,
no centre of mass), so the speed-up measured against it is conservative.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.arc import arc_point
from ecs_loco.core.frames import body_rotation
from ecs_loco.core.ik import solve_two_bone


class _Leg:
    __slots__ = ("dest", "foot", "hint", "lift", "mid", "opposite", "planted", "rest_mid_offset", "root", "s", "tip")

    def __init__(self, rest: np.ndarray, hint: np.ndarray, opposite: int) -> None:
        self.root, self.mid, self.tip = rest[0].copy(), rest[len(rest) // 2].copy(), rest[-1].copy()
        self.hint = hint.copy()
        self.foot = None
        self.lift = None
        self.dest = None
        self.s = 0.0
        self.planted = True
        self.opposite = opposite


class _Creature:
    def __init__(self, spec, terrain, x: float, z: float, yaw: float) -> None:
        p = spec.params
        self.ride = float(p.get("ride_height", 0.5))
        self.step_size = float(p.get("step_size", 1.0))
        self.step_height = float(p.get("step_height", 0.5))
        self.step_time = 1.0 / float(p.get("step_speed", 4.0))
        self.speed = float(p.get("movement_speed", 3.0)) / max(spec.body_weight, 0.1)
        self.turn_rate = math.radians(float(p.get("turn_rate_deg", 90.0)))
        y = float(terrain.ground_at(np.array([x]), np.array([z]))[0][0]) + self.ride
        self.position = np.array([x, y, z])
        self.yaw = yaw
        self.forward = 0.0
        self.turn = 0.0
        self.legs = []
        for i, limb in enumerate(spec.limbs):
            rest = np.asarray(limb.rest_joints, float)
            hint = np.asarray(limb.hint if limb.hint is not None else rest[1] + [0.0, 1.0, 0.0], float)
            self.legs.append(_Leg(rest, hint, spec.opposite_index(i)))
        self.rest = [np.asarray(l.rest_joints, float) for l in spec.limbs]
        self.hints = [self.legs[i].hint.copy() for i in range(len(self.legs))]

    def update(self, terrain, dt: float) -> None:
        # Body: turn, walk forward, ease toward ride height over the ground.
        self.yaw -= self.turn * self.turn_rate * dt
        heading = np.array([math.sin(self.yaw), 0.0, math.cos(self.yaw)])
        self.position = self.position + heading * self.forward * self.speed * dt
        g = float(terrain.ground_at(np.array([self.position[0]]), np.array([self.position[2]]))[0][0])
        self.position[1] += (g + self.ride - self.position[1]) * min(1.0, 10.0 * dt)
        R = body_rotation(self.yaw, 0.0, 0.0)
        for i, leg in enumerate(self.legs):
            rest = self.rest[i]
            hip = self.position + R @ rest[0]
            # Target: the rest foot under the body, cast onto the ground.
            target = self.position + R @ rest[-1]
            target[1] = float(terrain.ground_at(np.array([target[0]]), np.array([target[2]]))[0][0])
            if leg.foot is None:
                leg.foot = target.copy()
            if leg.planted:
                other = self.legs[leg.opposite]
                if other.planted and np.linalg.norm(leg.foot - target) > self.step_size:
                    leg.planted, leg.lift, leg.dest, leg.s = False, leg.foot.copy(), target, 0.0
            if not leg.planted:
                leg.s = min(leg.s + dt / self.step_time, 1.0)
                leg.foot = arc_point(leg.lift, leg.dest, leg.s, self.step_height)
                if leg.s >= 1.0:
                    leg.planted = True
            mid0 = self.position + R @ rest[len(rest) // 2]
            tip0 = self.position + R @ rest[-1]
            hint = self.position + R @ self.hints[i]
            leg.mid, leg.tip = solve_two_bone(hip, mid0, tip0, leg.foot, hint)
            leg.root = hip


class NaiveCrowd:
    """Creatures of ``spec`` at ``placements`` ``[(x, z, heading_deg), ...]`` on ``terrain``, updated one by one."""

    def __init__(self, spec, terrain, placements, dt: float = 1.0 / 60.0) -> None:
        self.terrain = terrain
        self.dt = float(dt)
        self.creatures = [_Creature(spec, terrain, x, z, math.radians(h)) for x, z, h in placements]

    def drive(self, k: int, forward: float = 0.0, turn: float = 0.0) -> None:
        self.creatures[k].forward = float(forward)
        self.creatures[k].turn = float(turn)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            for c in self.creatures:
                c.update(self.terrain, self.dt)

    def feet(self) -> np.ndarray:
        """``(N, L, 3)`` solved foot positions (for a sanity check that it walks)."""
        return np.array([[leg.tip for leg in c.legs] for c in self.creatures])
