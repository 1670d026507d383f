"""The orbit/follow camera (pure maths, no GL).

The camera orbits a *focus* point in its *frame*: three orthonormal columns
(side, up, ahead), the world axes unless it follows a creature on a wall or a
ceiling. ``yaw`` (rad) is the direction from the focus to the camera about
the frame's up, measured like a creature heading (0 = camera on the focus's
-ahead side, looking ahead), ``pitch`` (rad, > 0 above) its elevation over
the frame's ground plane, ``distance`` (m) its range. The focus eases toward
the followed creature with an exponential smoothing of time constant
``follow_time`` (frame-rate independent), like a damped follow rig; while the
creature walks and the player has not orbited for a moment, the yaw eases in
behind it.

A climbing creature's up may point sideways or down. Given the body's up,
the frame's up eases toward it (:meth:`OrbitCamera.follow`; at most
``frame_max_deg_per_s``) once it leans
more than ``lean_from_deg`` from straight up, fully from ``lean_full_deg``
(on ordinary slopes the view stays level); the frame turns by the least
rotation each frame, so yaw and pitch keep their meaning on the surface and
the picture turns smoothly, upside down on a ceiling. Given a ground with
``raycast``, a cast from the focus toward the camera pulls the camera in
front of the first surface it meets (at once), and it eases back out when the
way is clear again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from demo_game.transforms import look_at, perspective

PITCH_MIN, PITCH_MAX = math.radians(5.0), math.radians(85.0)
DIST_MIN, DIST_MAX = 2.0, 80.0
#: Nearest (m) a surface between the focus and the camera lets the camera come to the focus.
NEAREST = 0.6
#: Room (m) the camera keeps in front of a surface it was pulled in by.
SURFACE_GAP = 0.25


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


def rotation_between(a: np.ndarray, b: np.ndarray, fallback_axis: np.ndarray) -> np.ndarray:
    """``(3, 3)`` the least rotation taking unit ``a`` onto unit ``b`` (about ``fallback_axis`` when opposite)."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(np.clip(np.dot(a, b), -1.0, 1.0))
    if s < 1e-9:
        if c > 0:
            return np.eye(3)
        axis = _unit(fallback_axis - np.dot(fallback_axis, a) * a)
        s, c = 0.0, -1.0
    else:
        axis = axis / s
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def turned_toward(a: np.ndarray, b: np.ndarray, fraction: float, fallback_axis: np.ndarray) -> np.ndarray:
    """``(3, 3)``: the rotation taking unit ``a`` the ``fraction`` [0, 1] of the way (by angle) onto unit ``b``."""
    c = float(np.clip(np.dot(a, b), -1.0, 1.0))
    angle = math.acos(c) * float(fraction)
    axis = np.cross(a, b)
    if np.linalg.norm(axis) < 1e-9:
        if c > 0:
            return np.eye(3)
        axis = fallback_axis - np.dot(fallback_axis, a) * a
    axis = _unit(axis)
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


@dataclass
class OrbitCamera:
    focus: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = math.radians(-35.0)
    pitch: float = math.radians(24.0)
    distance: float = 9.0
    fov_deg: float = 55.0
    follow_time: float = 0.25
    #: Seconds after the last mouse orbit before the yaw starts easing behind the creature.
    auto_yaw_delay: float = 2.0
    auto_yaw_time: float = 1.2
    idle_orbit: float = 1e9
    #: ``(3, 3)`` columns side, up, ahead: the frame yaw and pitch are measured in (see the module docstring).
    frame: np.ndarray = field(default_factory=lambda: np.eye(3))
    #: The body's lean from straight up (deg) where the frame starts to follow it, and where it follows fully.
    lean_from_deg: float = 30.0
    lean_full_deg: float = 60.0
    #: Time constant (s) of the frame turning toward the body's up, and the fastest it turns (deg/s).
    frame_time: float = 0.4
    frame_max_deg_per_s: float = 120.0
    #: While a surface pulled the camera in: the range (m) it is at, easing back out to ``distance``.
    pulled_to: float | None = None

    @property
    def shown_distance(self) -> float:
        """The range (m) the camera is at: ``distance``, or less while a surface is (or was just) in the way."""
        return self.distance if self.pulled_to is None else min(self.pulled_to, self.distance)

    @property
    def up(self) -> np.ndarray:
        """The frame's up ``(3,)`` (the picture's up)."""
        return self.frame[:, 1].copy()

    def offset(self, distance: float | None = None) -> np.ndarray:
        """``(3,)`` from the focus to the camera at ``distance`` (default: the shown distance)."""
        cp = math.cos(self.pitch)
        back = np.array([-math.sin(self.yaw) * cp, math.sin(self.pitch), -math.cos(self.yaw) * cp])
        return (self.shown_distance if distance is None else distance) * (self.frame @ back)

    @property
    def eye(self) -> np.ndarray:
        return self.focus + self.offset()

    @property
    def forward(self) -> np.ndarray:
        """Unit view direction projected on the frame's ground plane."""
        return self.frame @ np.array([math.sin(self.yaw), 0.0, math.cos(self.yaw)])

    def orbit(self, dx_px: float, dy_px: float, rad_per_px: float = 0.006) -> None:
        """Mouse drag: right moves the camera to the right around the focus, up raises it."""
        self.yaw = (self.yaw - dx_px * rad_per_px) % (2 * math.pi)
        self.pitch = min(PITCH_MAX, max(PITCH_MIN, self.pitch + dy_px * rad_per_px))
        self.idle_orbit = 0.0

    def zoom(self, clicks: float) -> None:
        """Mouse wheel: each click up brings the camera 12 % closer."""
        self.distance = min(DIST_MAX, max(DIST_MIN, self.distance * 0.88 ** clicks))

    def target_up(self, body_up: Any) -> np.ndarray:
        """``(3,)`` the up the frame eases toward for a body whose up is ``body_up`` ``(3,)``: straight up
        while it leans less than ``lean_from_deg``, the body's up from ``lean_full_deg``, turned between."""
        u = _unit(np.asarray(body_up, float).reshape(3))
        lean = math.degrees(math.acos(float(np.clip(u[1], -1.0, 1.0))))
        t = min(max((lean - self.lean_from_deg) / max(self.lean_full_deg - self.lean_from_deg, 1e-9), 0.0), 1.0)
        t = t * t * (3.0 - 2.0 * t)
        world = np.array([0.0, 1.0, 0.0])
        return turned_toward(world, u, t, self.frame[:, 0]) @ world

    def follow(self, target: Any, dt: float, heading: float | None = None, moving: bool = False,
               body_up: Any = None, body_forward: Any = None, ground: Any = None) -> None:
        """Ease the focus toward ``target`` (3,) over ``dt`` seconds; optionally swing in behind the creature.

        ``heading`` (rad) is the creature's compass heading (in the world
        frame); with ``body_up`` and ``body_forward`` ``(3,)`` (its body's up
        and forward axes, world) the frame eases toward the body's up and the
        yaw swings in behind ``body_forward`` as seen in the frame instead.
        With ``ground`` (anything with ``raycast(origins, directions,
        max_distance)`` returning hits with ``hit`` and ``distance``) the
        camera is kept in front of the surfaces between it and the focus.
        """
        target = np.asarray(target, float)
        dt = max(float(dt), 0.0)
        a = 1.0 - math.exp(-dt / self.follow_time)
        self.focus = self.focus + a * (target - self.focus)
        self.idle_orbit += dt
        if body_up is not None:
            up = self.frame[:, 1]
            want = self.target_up(body_up)
            gap = math.degrees(math.acos(float(np.clip(np.dot(up, want), -1.0, 1.0))))
            share = 1.0 - math.exp(-dt / self.frame_time)
            if gap * share > self.frame_max_deg_per_s * dt:
                share = self.frame_max_deg_per_s * dt / gap
            R = turned_toward(up, want, share, self.frame[:, 0])
            f = R @ self.frame
            # Re-orthonormalise (rounding creeps in over many frames).
            y = _unit(f[:, 1])
            z = _unit(f[:, 2] - np.dot(f[:, 2], y) * y)
            self.frame = np.column_stack([np.cross(y, z), y, z])
            if body_forward is not None:
                local = self.frame.T @ np.asarray(body_forward, float).reshape(3)
                if math.hypot(local[0], local[2]) > 1e-6:
                    heading = math.atan2(local[0], local[2])
        if heading is not None and moving and self.idle_orbit > self.auto_yaw_delay:
            d = (heading - self.yaw + math.pi) % (2 * math.pi) - math.pi
            self.yaw += d * (1.0 - math.exp(-dt / self.auto_yaw_time))
        self._keep_clear(ground, a)

    def _keep_clear(self, ground: Any, a: float) -> None:
        clear = self.distance
        if ground is not None and hasattr(ground, "raycast"):
            direction = _unit(self.offset(self.distance))
            hits = ground.raycast(self.focus[None], direction[None], self.distance + SURFACE_GAP)
            if bool(np.asarray(hits.hit)[0]):
                clear = min(self.distance, max(NEAREST, float(np.asarray(hits.distance)[0]) - SURFACE_GAP))
        shown = self.shown_distance
        if clear < shown:
            self.pulled_to = clear  # in front of the surface at once
        elif self.pulled_to is not None:
            self.pulled_to = shown + a * (clear - shown)
            if clear - self.pulled_to < 1e-3:
                self.pulled_to = None

    def snap(self, target) -> None:
        self.focus = np.asarray(target, float).copy()
        self.pulled_to = None

    def view(self) -> np.ndarray:
        return look_at(self.eye, self.focus, up=self.frame[:, 1])

    def projection(self, aspect: float) -> np.ndarray:
        return perspective(self.fov_deg, aspect, 0.1, 400.0)

    def view_proj(self, aspect: float) -> np.ndarray:
        return self.projection(aspect) @ self.view()
