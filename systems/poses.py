"""The world's pose helpers' memory: hips and rotations of the last few body poses.

Several systems need the hips and rotation of the same pose in one tick
(Movement's result is what Anchoring, Stepping and Gait start from, and Gait's
what IK and next tick's Movement start from), so the world's
:class:`Poses` (``LocomotionWorld.poses``: :meth:`Poses.hips`,
:meth:`Poses.rotation`) remember the last few, keyed by the exact bits of
their inputs (a key's arrays are compared as bytes, one ``memcmp`` each, far
cheaper than the transform). Nothing here changes a result, only when it is computed.
"""

from __future__ import annotations

import numpy as np

from typing import TYPE_CHECKING

from ecs_loco.components import Transform
from ecs_loco.core.frames import body_rotation, rotation_from_trig, transform_rows

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["MEMO_POSES", "Memo", "PoseMemo", "Poses", "key_bits"]

F64 = np.dtype(np.float64)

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
        return self.find(generation, _bits(key))

    def find(self, generation: int, bits: tuple) -> np.ndarray | None:
        """The value remembered for a key whose :func:`key_bits` are ``bits``, in ``generation``, or None."""
        for k, (gen, known, value) in enumerate(self.entries):
            if gen == generation and known == bits:
                if k:
                    self.entries.insert(0, self.entries.pop(k))
                return value
        return None

    def put(self, generation: int, key: tuple, value: np.ndarray, fresh: bool = False) -> np.ndarray:
        """Remember ``value`` for ``key``; ``fresh``: the caller made it and keeps no reference (no copy)."""
        return self.store(generation, _bits(key), value, fresh)

    def store(self, generation: int, bits: tuple, value: np.ndarray, fresh: bool = False) -> np.ndarray:
        """:meth:`put` for a key whose :func:`key_bits` are ``bits`` (a lookup that missed has them already)."""
        value = value if fresh and value.dtype == np.float64 else np.array(value, np.float64)
        value.setflags(write=False)  # (assigning flags.writeable leaks a little each time in numpy 2.4)
        self.entries.insert(0, (generation, bits, value))
        del self.entries[self.size:]
        return value


def _bits(key: tuple) -> tuple:
    """A key's arrays as float64 shapes and bytes: equal exactly when every bit is (one ``memcmp`` each).

    Exact bits, not ``==``: ``-0.0`` and ``0.0`` are different keys (their sines differ in sign).
    """
    out = []
    for a in key:
        if type(a) is not np.ndarray or a.dtype != F64:
            a = np.asarray(a, np.float64)
        out.append(a.shape)
        out.append(a.tobytes())
    return tuple(out)


key_bits = _bits


class PoseMemo:
    """Hips, rotations and (cos, sin) of angle arrays of the last :data:`MEMO_POSES` poses, per generation."""

    def __init__(self, size: int = MEMO_POSES) -> None:
        self._hips = Memo(size)
        self._rotation = Memo(size)
        self._trig = Memo(2 * size)  # most rotations share pitch and roll

    def hips(self, generation: int, position: np.ndarray, rotation: np.ndarray, limb_body: np.ndarray,
             rest_root: np.ndarray) -> np.ndarray:
        """``(L, 3)`` read-only hips of bodies at ``position`` ``(B, 3)``, ``rotation`` ``(B, 3, 3)``."""
        bits = _bits((position, rotation))
        found = self._hips.find(generation, bits)
        if found is None:
            hips = transform_rows(rotation, position, limb_body, rest_root)
            found = self._hips.store(generation, bits, hips, fresh=True)
        return found

    def remember_hips(self, generation: int, position: np.ndarray, rotation: np.ndarray, hips: np.ndarray,
                      fresh: bool = False) -> np.ndarray:
        """Remember ``hips`` as those of the pose; returns them read-only (``fresh``: kept without a copy)."""
        return self._hips.put(generation, (position, rotation), hips, fresh=fresh)

    def remember_rotation(self, generation: int, yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray,
                          rotation: np.ndarray, pitch_trig: np.ndarray | None, roll_trig: np.ndarray | None,
                          yaw_trig: np.ndarray | None = None) -> np.ndarray:
        """Remember ``rotation`` ``(B, 3, 3)`` as :meth:`rotation` of the ``(B,)`` angles, and ``pitch_trig``,
        ``roll_trig`` (and ``yaw_trig``) ``(2, B)`` as the cosines and sines of ``pitch`` and ``roll`` (and
        ``yaw``); returns the rotation read-only. Each is kept without a copy: the caller made them for this,
        computed bit for bit as :meth:`rotation` computes them, and keeps no writable reference. A trig of
        None is not stored (one :meth:`trig` handed out, already remembered)."""
        bits = _bits((_f64(yaw), _f64(pitch), _f64(roll)))
        for trig, part in ((yaw_trig, bits[0:2]), (pitch_trig, bits[2:4]), (roll_trig, bits[4:6])):
            if trig is not None:
                self._trig.store(generation, part, trig, fresh=True)
        return self._rotation.store(generation, bits, rotation, fresh=True)

    def trig(self, generation: int, angle: np.ndarray) -> np.ndarray:
        """``(2, n)`` read-only cosines (row 0) and sines (row 1) of ``angle`` ``(n,)`` (remembered)."""
        angle = _f64(angle)
        return self._cos_sin(generation, angle, _bits((angle,)))

    def rotation(self, generation: int, yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
        """Read-only :func:`ecs_loco.core.frames.body_rotation` of the angles."""
        key = (_f64(yaw), _f64(pitch), _f64(roll))
        bits = _bits(key)
        found = self._rotation.find(generation, bits)
        if found is None:
            if key[0].ndim == 1 and key[0].shape == key[1].shape == key[2].shape:
                # Each angle's own key is its part of the rotation's (shape, bytes).
                cy, sy = self._cos_sin(generation, key[0], bits[0:2])
                cp, sp = self._cos_sin(generation, key[1], bits[2:4])
                cr, sr = self._cos_sin(generation, key[2], bits[4:6])
                R = rotation_from_trig(cy, sy, cp, -sp, cr, sr)
            else:
                R = body_rotation(*key)
            found = self._rotation.store(generation, bits, R, fresh=True)
        return found

    def _cos_sin(self, generation: int, angle: np.ndarray, bits: tuple) -> np.ndarray:
        """``(2, n)`` cosines and sines of ``angle`` ``(n,)``, whose :func:`key_bits` are ``bits``."""
        found = self._trig.find(generation, bits)
        if found is None:
            # Into one array's rows (``np.stack``'s Python wrapper costs several times the two ufuncs here).
            trig = np.empty((2, *angle.shape))
            np.cos(angle, out=trig[0])
            np.sin(angle, out=trig[1])
            found = self._trig.store(generation, bits, trig, fresh=True)
        return found


def _f64(a) -> np.ndarray:
    """``a`` as a float64 array (itself when it is one)."""
    return a if type(a) is np.ndarray and a.dtype == F64 else np.asarray(a, np.float64)


class Poses:
    """One world's pose memo, the way systems reach it (``LocomotionWorld.poses``): each call is the
    :class:`PoseMemo` call of the world's current generation and layout. Every result is read-only (it may be
    shared)."""

    def __init__(self, world: LocomotionWorld) -> None:
        self._world = world
        self._memo = PoseMemo()

    def hips(self, position: np.ndarray | None = None, rotation: np.ndarray | None = None) -> np.ndarray:
        """``(L, 3)`` world hip positions for body poses ``(B, 3)``, ``(B, 3, 3)`` (default: the current ones)."""
        w = self._world
        T = w.body[Transform]
        position = T.position if position is None else np.asarray(position, np.float64)
        rotation = T.rotation if rotation is None else np.asarray(rotation, np.float64)
        return self._memo.hips(w.generation, position, rotation, w.limb_body, w.rest_root)

    def remember_hips(self, position: np.ndarray, rotation: np.ndarray, hips: np.ndarray,
                      fresh: bool = False) -> np.ndarray:
        """Remember ``hips`` ``(L, 3)`` as :meth:`hips` of the poses ``position``, ``rotation``; returns them.

        For a system that assembled them from hips it already had (Movement transforms only the bodies whose
        move it shortened). They must be what :meth:`hips` would compute, bit for bit. ``fresh``: the caller
        made ``hips`` for this and keeps no writable reference (it is then remembered without a copy).
        """
        return self._memo.remember_hips(self._world.generation, position, rotation, hips, fresh)

    def rotation(self, yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
        """``(B, 3, 3)`` :func:`ecs_loco.core.frames.body_rotation` of ``(B,)`` angles, remembered like
        :meth:`hips` (Movement needs the rotation Gait made last tick, and Gait the one Movement made this tick)."""
        return self._memo.rotation(self._world.generation, yaw, pitch, roll)

    def trig(self, angle: np.ndarray) -> np.ndarray:
        """``(2, n)`` cosines (row 0) and sines (row 1) of ``angle`` ``(n,)``, remembered."""
        return self._memo.trig(self._world.generation, angle)

    def remember_rotation(self, yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray, rotation: np.ndarray,
                          pitch_trig: np.ndarray | None, roll_trig: np.ndarray | None,
                          yaw_trig: np.ndarray | None = None) -> np.ndarray:
        """Remember ``rotation`` ``(B, 3, 3)`` as :meth:`rotation` of the angles, with their ``(2, B)`` trigs
        (:meth:`PoseMemo.remember_rotation`, whose conditions hold); returns it."""
        return self._memo.remember_rotation(self._world.generation, yaw, pitch, roll, rotation, pitch_trig,
                                            roll_trig, yaw_trig)
