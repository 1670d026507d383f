"""The orbit/follow camera (pure maths, no GL).

The camera orbits a *focus* point: ``yaw`` (rad) is the compass direction
from the focus to the camera measured like a creature heading (0 = camera on
the focus's -Z side, looking toward +Z), ``pitch`` (rad, > 0 above) its
elevation, ``distance`` (m) its range. The focus eases toward the followed
creature with an exponential smoothing of time constant ``follow_time``
(frame-rate independent), like a damped follow rig; while the creature
walks and the player has not orbited for a moment, the yaw eases in behind it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from demo_game.transforms import look_at, perspective

PITCH_MIN, PITCH_MAX = math.radians(5.0), math.radians(85.0)
DIST_MIN, DIST_MAX = 2.0, 80.0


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

    @property
    def eye(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        back = np.array([-math.sin(self.yaw) * cp, math.sin(self.pitch), -math.cos(self.yaw) * cp])
        return self.focus + self.distance * back

    @property
    def forward(self) -> np.ndarray:
        """Unit view direction projected on the ground plane."""
        return np.array([math.sin(self.yaw), 0.0, math.cos(self.yaw)])

    def orbit(self, dx_px: float, dy_px: float, rad_per_px: float = 0.006) -> None:
        """Mouse drag: right moves the camera to the right around the focus, up raises it."""
        self.yaw = (self.yaw - dx_px * rad_per_px) % (2 * math.pi)
        self.pitch = min(PITCH_MAX, max(PITCH_MIN, self.pitch + dy_px * rad_per_px))
        self.idle_orbit = 0.0

    def zoom(self, clicks: float) -> None:
        """Mouse wheel: each click up brings the camera 12 % closer."""
        self.distance = min(DIST_MAX, max(DIST_MIN, self.distance * 0.88 ** clicks))

    def follow(self, target, dt: float, heading: float | None = None, moving: bool = False) -> None:
        """Ease the focus toward ``target`` (3,) over ``dt`` seconds; optionally swing in behind ``heading``."""
        target = np.asarray(target, float)
        a = 1.0 - math.exp(-max(dt, 0.0) / self.follow_time)
        self.focus = self.focus + a * (target - self.focus)
        self.idle_orbit += dt
        if heading is not None and moving and self.idle_orbit > self.auto_yaw_delay:
            d = (heading - self.yaw + math.pi) % (2 * math.pi) - math.pi
            self.yaw += d * (1.0 - math.exp(-dt / self.auto_yaw_time))

    def snap(self, target) -> None:
        self.focus = np.asarray(target, float).copy()

    def view(self) -> np.ndarray:
        return look_at(self.eye, self.focus)

    def projection(self, aspect: float) -> np.ndarray:
        return perspective(self.fov_deg, aspect, 0.1, 400.0)

    def view_proj(self, aspect: float) -> np.ndarray:
        return self.projection(aspect) @ self.view()
