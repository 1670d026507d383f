"""The world's pose helpers' memory: hips and rotations of the last few body poses.

Several systems need the hips and rotation of the same pose in one tick
(Movement's result is what Anchoring, Stepping and Gait start from, and Gait's
what IK and next tick's Movement start from), so
:meth:`ecs_loco.systems.resources.LocomotionWorld.hips` and
:meth:`~ecs_loco.systems.resources.LocomotionWorld.body_rotation` remember the
last few, keyed by the exact bits of their inputs (a key's arrays are compared as bytes,
one ``memcmp`` each, far cheaper than the transform). Nothing here changes a result, only when it is computed.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.frames import body_rotation, rotation_from_trig, transform_rows

__all__ = ["MEMO_POSES", "Memo", "PoseMemo"]

#: How many body poses are remembered (Movement's and Gait's of one tick and the last one).
MEMO_POSES = 3


class Memo:
    """The last few results of a function of arrays, keyed by the exact bits of the arrays.

    Keys and results are copied in, and results handed out read-only, so no
    caller can change what another one will be given.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.entries: list[tuple] = []

    def get(self, generation: int, key: tuple) -> np.ndarray | None:
        """The value remembered for ``key`` (a tuple of arrays) in ``generation``, or None."""
        wanted = _bits(key)
        for k, (gen, bits, value) in enumerate(self.entries):
            if gen == generation and bits == wanted:
                if k:
                    self.entries.insert(0, self.entries.pop(k))
                return value
        return None

    def put(self, generation: int, key: tuple, value: np.ndarray, fresh: bool = False) -> np.ndarray:
        """Remember ``value`` for ``key``; ``fresh``: the caller made it and keeps no reference (no copy)."""
        value = value if fresh and value.dtype == np.float64 else np.array(value, np.float64)
        value.setflags(write=False)  # (assigning flags.writeable leaks a little each time in numpy 2.4)
        self.entries.insert(0, (generation, _bits(key), value))
        del self.entries[self.size:]
        return value


def _bits(key: tuple) -> tuple:
    """A key's arrays as float64 shapes and bytes: equal exactly when every bit is (one ``memcmp`` each).

    Exact bits, not ``==``: ``-0.0`` and ``0.0`` are different keys (their sines differ in sign).
    """
    out = []
    for a in key:
        a = np.asarray(a, np.float64)
        out.append(a.shape)
        out.append(a.tobytes())
    return tuple(out)


class PoseMemo:
    """Hips, rotations and (cos, sin) of angle arrays of the last :data:`MEMO_POSES` poses, per generation."""

    def __init__(self, size: int = MEMO_POSES) -> None:
        self._hips = Memo(size)
        self._rotation = Memo(size)
        self._trig = Memo(2 * size)  # most rotations share pitch and roll

    def hips(self, generation: int, position: np.ndarray, rotation: np.ndarray, limb_body: np.ndarray,
             rest_root: np.ndarray) -> np.ndarray:
        """``(L, 3)`` read-only hips of bodies at ``position`` ``(B, 3)``, ``rotation`` ``(B, 3, 3)``."""
        key = (position, rotation)
        found = self._hips.get(generation, key)
        if found is None:
            hips = transform_rows(rotation, position, limb_body, rest_root)
            found = self._hips.put(generation, key, hips, fresh=True)
        return found

    def remember_hips(self, generation: int, position: np.ndarray, rotation: np.ndarray, hips: np.ndarray,
                      fresh: bool = False) -> np.ndarray:
        """Remember ``hips`` as those of the pose; returns them read-only (``fresh``: kept without a copy)."""
        return self._hips.put(generation, (np.asarray(position, np.float64), np.asarray(rotation, np.float64)), hips,
                              fresh=fresh)

    def rotation(self, generation: int, yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
        """Read-only :func:`ecs_loco.core.frames.body_rotation` of the angles."""
        key = tuple(np.asarray(a, np.float64) for a in (yaw, pitch, roll))
        found = self._rotation.get(generation, key)
        if found is None:
            if key[0].ndim == 1 and key[0].shape == key[1].shape == key[2].shape:
                (cy, sy), (cp, sp), (cr, sr) = (self._cos_sin(generation, a) for a in key)
                R = rotation_from_trig(cy, sy, cp, -sp, cr, sr)
            else:
                R = body_rotation(*key)
            found = self._rotation.put(generation, key, R, fresh=True)
        return found

    def _cos_sin(self, generation: int, angle: np.ndarray) -> np.ndarray:
        """``(2, n)`` cosines and sines of ``angle`` ``(n,)``."""
        found = self._trig.get(generation, (angle,))
        if found is None:
            # Into one array's rows (``np.stack``'s Python wrapper costs several times the two ufuncs here).
            trig = np.empty((2, *angle.shape))
            np.cos(angle, out=trig[0])
            np.sin(angle, out=trig[1])
            found = self._trig.put(generation, (angle,), trig, fresh=True)
        return found
