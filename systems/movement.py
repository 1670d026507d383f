"""Movement: turn input into body motion (pelvis-driven control, thesis §3.4.1).

Intent is body-relative (forward along +Z, strafe to the right along -X) but
only ``turn`` turns the body, so holding strafe or back never spins it (the
original re-read input against the current heading every frame). Speed is
``movement_speed / body weight``, times ``sprint_multiplier`` while
sprinting; velocity and yaw rate ease toward the intent with smoothing time
``body weight / turn_speed``. Motion into a blocked arc is refused: the part
of the velocity pointing into it is removed so the body slides along a wall or
cliff edge instead of stopping dead. Finally the move is shortened so that no
planted leg is stretched past ``stretch_limit`` of its reach: a creature never
outruns its legs, and planted feet never slide.

Following sections (``Follow``) are then pulled after their leader, level by
level, each kept ``spacing`` behind on the line toward its old position.
"""

from __future__ import annotations

import numpy as np

from components import AwarenessCircle, Body, Motion, MovementIntent, TipConstraint, Transform
from ecs_loco.core.arclimit import direction_blocked, nearest_blocked_angle
from ecs_loco.core.frames import body_rotation
from ecs_loco.core.reach import max_fraction_within
from systems.base import LocomotionSystem


class Movement(LocomotionSystem):
    reads = (
        "MovementIntent.*",
        "Body.movement_speed",
        "Body.sprint_multiplier",
        "Body.turn_speed",
        "Body.turn_rate_deg",
        "Body.arc_half_width_deg",
        "Body.stretch_limit",
        "Weight.value (body)",
        "AwarenessCircle.blocked",
        "TipConstraint.position",
        "TipConstraint.planted",
    )
    writes = ("Transform.position (x, z)", "Transform.yaw", "Motion.*")

    def run(self, w) -> None:
        if w.B == 0:
            return
        dt = w.dt
        T, M, I, P = w.body[Transform], w.body[Motion], w.body[MovementIntent], w.body[Body]
        wb = w.body_weight()
        leader = w.leader < 0

        # Desired velocity in the yaw-only body frame: +Z forward, -X right.
        local = np.stack([-I.strafe, np.zeros(w.B), I.forward], axis=-1)
        mag = np.linalg.norm(local, axis=-1)
        local = local / np.maximum(mag, 1.0)[:, None]
        speed = P.movement_speed / wb * np.where(I.sprint, P.sprint_multiplier, 1.0)

        # Refuse motion into blocked arcs: drop the component toward the nearest blocked direction.
        half = np.radians(P.arc_half_width_deg)
        blocked = w.body[AwarenessCircle].blocked
        moving = np.linalg.norm(local, axis=-1) > 1e-9
        angle = np.arctan2(local[:, 0], local[:, 2])
        hit = moving & direction_blocked(blocked, angle, half)
        if np.any(hit):
            wall = nearest_blocked_angle(blocked, angle)
            n = np.stack([np.sin(wall), np.zeros(w.B), np.cos(wall)], axis=-1)
            into = np.maximum((local * n).sum(-1), 0.0)
            slid = local - into[:, None] * n
            slid_angle = np.arctan2(slid[:, 0], slid[:, 2])
            slid_ok = (np.linalg.norm(slid, axis=-1) > 1e-6) & ~direction_blocked(blocked, slid_angle, half)
            local = np.where(hit[:, None], np.where(slid_ok[:, None], slid, 0.0), local)
        M.blocked[:] = hit

        cy, sy = np.cos(T.yaw), np.sin(T.yaw)
        desired = np.stack([cy * local[:, 0] + sy * local[:, 2], np.zeros(w.B), -sy * local[:, 0] + cy * local[:, 2]], -1)
        desired *= speed[:, None]
        alpha = 1.0 - np.exp(-dt * P.turn_speed / wb)
        vel = M.velocity + (desired - M.velocity) * alpha[:, None]
        # Never coast into a blocked arc.
        vel = np.where(hit[:, None], desired, vel)
        yaw_rate = M.yaw_rate + (-I.turn * np.radians(P.turn_rate_deg) - M.yaw_rate) * alpha
        vel[~leader] = 0.0
        yaw_rate[~leader] = 0.0

        d = vel * dt
        dyaw = yaw_rate * dt
        scale = self._reach_scale(w, d, dyaw, P.stretch_limit)
        d *= scale[:, None]
        dyaw *= scale
        # The velocity state keeps the intent: a body held back for a tick by an
        # over-stretched leg resumes at speed once the leg has stepped.
        M.velocity[:] = vel
        M.yaw_rate[:] = yaw_rate
        M.speed_scale[:] = scale
        T.position[:, 0] += d[:, 0]
        T.position[:, 2] += d[:, 2]
        T.yaw[:] += dyaw
        self._follow(w)

    def _reach_scale(self, w, d, dyaw, stretch_limit) -> np.ndarray:
        """Per-body fraction of this tick's move that keeps every planted leg in reach."""
        scale = np.ones(w.B)
        if w.L == 0:
            return scale
        T = w.body[Transform]
        tc = w.limb[TipConstraint]
        root = w.chain_root
        # Followers are dragged by their chain's head: move their hips with the head's translation.
        d_chain = d[root]
        yaw1 = T.yaw + np.where(w.leader < 0, dyaw, 0.0)
        R1 = body_rotation(yaw1, T.pitch, T.roll)
        h0 = w.hips()
        h1 = w.hips(T.position + d_chain, R1)
        lb = w.limb_body
        t = max_fraction_within(h0, h1, tc.position, stretch_limit[lb] * w.reach)
        t = np.where(tc.planted, t, 1.0)
        np.minimum.at(scale, lb, t)
        chain = np.ones(w.B)
        np.minimum.at(chain, root, scale)
        return chain[root]

    def _follow(self, w) -> None:
        T = w.body[Transform]
        pos = T.position
        for rows in w.follow_levels:
            lead = pos[w.leader[rows]]
            back = pos[rows] - lead
            back[:, 1] = 0.0
            n = np.linalg.norm(back, axis=-1)
            fwd_yaw = T.yaw[w.leader[rows]]
            # A section exactly on its leader falls back along the leader's heading.
            fallback = -np.stack([np.sin(fwd_yaw), np.zeros(len(rows)), np.cos(fwd_yaw)], -1)
            u = np.where((n > 1e-9)[:, None], back / np.maximum(n, 1e-9)[:, None], fallback)
            target = lead + u * w.spacing[rows][:, None]
            pos[rows, 0] = target[:, 0]
            pos[rows, 2] = target[:, 2]
            T.yaw[rows] = np.arctan2(-u[:, 0], -u[:, 2])
