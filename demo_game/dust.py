"""Footstep dust: a short-lived puff where each foot lands (numpy, no GL).

:class:`FootstepDust` keeps a fixed-size ring of puffs (position, age).
:meth:`FootstepDust.capture` takes the landings of the tick just run from the
locomotion world (``LocomotionWorld.landed`` ``(L,)`` bool, written by
Stepping, and the limbs' tip joints, final after IK); :meth:`add` takes any
``(n, 3)`` world positions, so a game listening to the library's ``footstep``
event can feed the same puffs. :meth:`rows` gives one instanced sphere row per
live puff: a flattened ellipsoid that widens and fades over
:data:`LIFETIME` seconds.
"""

from __future__ import annotations

import numpy as np

from demo_game.instances import ROW, rows

#: Seconds a puff lives.
LIFETIME = 0.8
#: Puffs kept at most (the oldest are overwritten first): a crowd of 100 spiders lands about 600 feet a
#: second (measured), so this holds some 3 s of landings, well over a lifetime.
CAPACITY = 2048
#: Dusty, light brown (linear RGB) and the starting opacity.
COLOUR = (0.92, 0.86, 0.72)
ALPHA = 0.8
#: Radius (m) at landing and at the end of its life; height over radius.
R0, R1, FLAT = 0.08, 0.45, 0.45


class FootstepDust:
    """A ring buffer of dust puffs in the world frame.

    ``position`` ``(CAPACITY, 3)`` world metres, ``age`` ``(CAPACITY,)`` seconds
    (``inf`` for an empty slot).
    """

    def __init__(self, capacity: int = CAPACITY) -> None:
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 1:
            raise ValueError(f"capacity must be a whole number >= 1, got {capacity!r}")
        self.position = np.zeros((capacity, 3))
        self.age = np.full(capacity, np.inf)
        self._next = 0
        #: Puffs started so far (landings seen), including any overwritten at once.
        self.total = 0

    @property
    def live(self) -> np.ndarray:
        """``(n,)`` slot indices of the puffs still alive."""
        return np.flatnonzero(self.age < LIFETIME)

    def add(self, positions: np.ndarray) -> None:
        """Start a puff at each of ``positions`` ``(n, 3)`` world metres."""
        p = np.asarray(positions, float).reshape(-1, 3)
        n = len(p)
        if n == 0:
            return
        self.total += n
        cap = len(self.age)
        if n > cap:
            p, n = p[-cap:], cap
        slots = (self._next + np.arange(n)) % cap
        self.position[slots] = p
        self.age[slots] = 0.0
        self._next = int((self._next + n) % cap)

    def capture(self, w) -> int:
        """Puffs for the limbs that landed in the tick just run; returns how many."""
        if w.L == 0 or len(w.landed) != w.L:
            return 0
        idx = np.flatnonzero(w.landed)
        if len(idx):
            self.add(w.joints[idx, np.maximum(w.joint_count[idx] - 1, 0)])
        return len(idx)

    def advance(self, dt: float) -> None:
        """Age every puff by ``dt`` seconds of game time."""
        self.age += float(dt)

    def clear(self) -> None:
        self.age[:] = np.inf

    def rows(self, eye: np.ndarray | None = None, max_distance: float = 40.0) -> np.ndarray:
        """Instance rows ``(n, 24)`` of the live puffs (within ``max_distance`` m of ``eye`` if given).

        Colour alpha fades with age; params.z (emissive) 0.6 so the dust reads
        as bright even in the bodies' shade.
        """
        i = self.live
        if eye is not None and len(i):
            d = self.position[i] - np.asarray(eye, float)
            i = i[np.einsum("ij,ij->i", d, d) < max_distance ** 2]
        n = len(i)
        if n == 0:
            return np.zeros((0, ROW), np.float32)
        t = self.age[i] / LIFETIME
        grow = 1.0 - (1.0 - t) ** 2  # fast at first, then settling
        r = R0 + (R1 - R0) * grow
        basis = np.zeros((n, 3, 3))
        basis[:, 0, 0] = basis[:, 2, 2] = r
        basis[:, 1, 1] = FLAT * r
        centre = self.position[i] + np.stack([np.zeros(n), 0.5 * FLAT * r + 0.12 * t, np.zeros(n)], axis=1)  # it rises a little
        colour = np.empty((n, 4), np.float32)
        colour[:, :3] = COLOUR
        colour[:, 3] = ALPHA * (1.0 - t) ** 1.5
        params = np.zeros((n, 4), np.float32)
        params[:, 0] = 1.0
        params[:, 2] = 0.6
        return rows(centre, basis, colour, params)
