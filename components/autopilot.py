"""Autopilot: a body that follows a path of waypoints by itself."""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.core.columns import Field, Packed, finite_in_range


class Autopilot(Packed):
    """Drive this body along ``waypoints`` through its MovementIntent (the player's input).

    Put it on a creature's head body; the optional :class:`ecs_loco.systems.autopilot.AutopilotSystem`
    writes the intent every tick, so the creature walks with the same rules
    as under a player's hand (blocked arcs, reach limits, weights).

    Parameters
    ----------
    waypoints:
        ``(N, 2)`` world ``(x, z)`` points, or ``(N, 3)`` world points (``y`` ignored), N >= 1.
    radius:
        A waypoint is reached when the body origin is within this ground distance of it (m, > 0).
    speed:
        Intent magnitude in (0, 1] while on the way.
    sprint:
        Hold sprint while on the way.
    give_up_seconds:
        When > 0, a waypoint the body has come no closer to (by 1 cm) for this
        long is skipped (``skipped`` counts them): a point beyond a cliff edge
        or a wall is given up after the creature stopped at it. 0: never.
    loop:
        Start again at the first waypoint after the last.

    Packed state written by the system: ``index`` (the waypoint being walked
    to), ``done`` (every waypoint reached or skipped; the intent is then zero),
    ``skipped``, ``best`` (closest distance to the current waypoint so far)
    and ``stalled`` (seconds without coming closer).
    """

    __slots__ = ("_waypoints",)

    #: Bumped whenever any Autopilot's waypoints change, so the system knows to re-gather them.
    revision = 0

    index = Field(dtype=np.int64, default=0)
    radius = Field(default=0.5, check=finite_in_range(0.0, 1e6, lo_open=True))
    speed = Field(default=1.0, check=finite_in_range(0.0, 1.0, lo_open=True))
    sprint = Field(dtype=np.bool_, default=False)
    loop = Field(dtype=np.bool_, default=False)
    give_up_seconds = Field(default=0.0, check=finite_in_range(0.0, 1e6))
    done = Field(dtype=np.bool_, default=False)
    skipped = Field(dtype=np.int64, default=0)
    best = Field(default=np.inf)
    stalled = Field(default=0.0)

    def __init__(
        self,
        waypoints: Any,
        radius: float = 0.5,
        speed: float = 1.0,
        sprint: bool = False,
        give_up_seconds: float = 0.0,
        loop: bool = False,
    ) -> None:
        super().__init__(radius=radius, speed=speed, sprint=sprint, give_up_seconds=give_up_seconds, loop=loop)
        self.waypoints = waypoints

    @property
    def waypoints(self) -> np.ndarray:
        """``(N, 2)`` world ``(x, z)`` (read-only copy semantics: assign a new path to change it)."""
        return self._waypoints

    @waypoints.setter
    def waypoints(self, value: Any) -> None:
        self._waypoints = waypoint_array(value)
        self.index = 0
        self.done = False
        # Not finite, so not through the field's check: nothing measured yet.
        self._table.columns["best"][self._row] = np.inf
        self.stalled = 0.0
        Autopilot.revision += 1


def waypoint_array(value: Any, name: str = "waypoints") -> np.ndarray:
    """Validate waypoints into a read-only ``(N, 2)`` float array of world (x, z)."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an (N, 2) or (N, 3) array of numbers, got {value!r}")
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an (N, 2) or (N, 3) array of numbers, got {value!r}") from exc
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] not in (2, 3):
        raise ValueError(f"{name} must have shape (N, 2) or (N, 3) with N >= 1, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    out = a[:, [0, 2]] if a.shape[1] == 3 else a
    out = np.ascontiguousarray(out)
    out.setflags(write=False)
    return out
