"""KeyframePlayback's tick in two compiled passes over every clip group at once.

Not a processor: :class:`ecs_loco.systems.keyframe_playback.KeyframePlayback` calls
:func:`play_groups` first each tick while its pass runs (:data:`PASS`, ``"clip_groups"``
in :func:`ecs_loco.core.jit.passes`). It computes what the system's per-group path
computes (the headings, each group's :func:`ecs_loco.core.clip.play_root`, the ground
under all roots in one query, each group's :func:`~ecs_loco.core.clip.play_joints`) in the
same operations and order (:mod:`ecs_loco.core.compiled.clip_groups`), so the bits are
the same; where its arrays are not the plain float64 ones the passes take it returns
False and the per-group path runs. That path is the reference the pass is tested
against (``tests/test_keyframe_play.py``).

Why: a scene plays a clip per creature kind, and the per-group path is some forty
Python calls a group (the twins' dispatch and their argument checks, the row gathers
and scatters); here a tick is two compiled calls and a few numpy ones (the cosines and
sines of the headings, which compiled code must not compute: numpy's and libm's differ
in the last bit, and the ground query).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import KeyframeAnimation, Transform
from ecs_loco.core import jit

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.packing import ClipGroup
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["PASS", "play_groups"]

#: The switch of the fused passes (they run with the compiled kernels); off, KeyframePlayback plays group by group.
PASS = jit.register_pass("clip_groups", "KeyframePlayback: every clip group's roots and joints in two passes")

_PASSES = None


def _passes():
    """:mod:`ecs_loco.core.compiled.clip_groups`, imported at first use (it imports numba)."""
    global _PASSES
    if _PASSES is None:
        from ecs_loco.core.compiled import clip_groups

        _PASSES = clip_groups
    return _PASSES


def _plain(a: object, ndim: int) -> bool:
    """Whether ``a`` is a C-contiguous float64 array of ``ndim`` dimensions (what the passes' tuples hold)."""
    return type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == ndim and a.flags.c_contiguous


class Packed:
    """The clip groups ``groups`` laid out for the passes (made again when the world repacks its groups).

    ``order`` ``(n,)`` int64 the animated rows group after group, ``starts`` ``(G + 1,)`` int64 where each
    group begins in it, ``loops`` ``(G,)`` bool, ``times``, ``roots``, ``joints``, ``poses`` tuples of the
    groups' clip arrays and pose arrays (the arrays themselves, not copies), ``fits`` whether all of them are
    arrays the passes take; scratch ``R`` ``(n, 3, 3)``, ``index``, ``frac``, ``height`` ``(n,)``, ``pos``
    ``(n, 3)``.
    """

    def __init__(self, groups: list[ClipGroup]) -> None:
        self.groups = groups
        self.count = len(groups)
        self.order = np.concatenate([np.asarray(g.rows, np.int64) for g in groups])
        self.starts = np.cumsum([0] + [len(g.rows) for g in groups]).astype(np.int64)
        self.clips = tuple(g.clip for g in groups)
        self.rows = tuple(g.rows for g in groups)
        self.loops = np.array([bool(g.clip.loop) for g in groups], bool)
        self.times = tuple(g.clip.times for g in groups)
        self.roots = tuple(g.clip.root for g in groups)
        self.joints = tuple(g.clip.joints for g in groups)
        self.poses = tuple(g.pose for g in groups)
        self.fits = (all(_plain(a, 1) for a in self.times) and all(_plain(a, 2) for a in self.roots)
                     and all(_plain(a, 4) for a in self.joints) and all(_plain(a, 4) for a in self.poses)
                     and all(p.shape == (len(g.rows),) + g.clip.joints.shape[1:] for p, g in zip(self.poses, groups))
                     and len(np.unique(self.order)) == len(self.order))
        n = len(self.order)
        self.R, self.pos = np.empty((n, 3, 3)), np.empty((n, 3))
        self.index, self.frac, self.height = np.empty(n, np.int64), np.empty(n), np.empty(n)

    def current(self, groups: list[ClipGroup]) -> bool:
        """Whether this layout is of ``groups`` as they are now (the same list, and in it the same clips, rows
        and poses; a clip is frozen, so the same clip holds the same arrays)."""
        return (groups is self.groups and len(groups) == self.count
                and all(g.clip is c and g.rows is r and g.pose is p
                        for g, c, r, p in zip(groups, self.clips, self.rows, self.poses)))


def play_groups(packed: Packed | None, w: LocomotionWorld) -> tuple[bool, Packed | None]:
    """Play every clip group this tick and return ``(True, layout)``, or ``(False, layout)`` leaving the world
    untouched (the pass is off, or the arrays are not ones the passes take).

    ``packed`` the layout kept from the last tick (None at first); the returned one is to be kept for the next.
    The playback times must already be advanced.
    """
    if not PASS.runs():
        return False, packed
    groups = w.clip_groups
    if packed is None or not packed.current(groups):
        packed = Packed(groups)
    A, T = w.animated[KeyframeAnimation], w.animated[Transform]
    t, origin, position, yaw = A.time, A.origin, T.position, T.yaw
    if not (packed.fits and _plain(t, 1) and _plain(origin, 2) and _plain(position, 2) and _plain(yaw, 1)):
        return False, packed
    passes = _passes()
    yaw = yaw[packed.order]
    passes.roots_pass(packed.times, packed.roots, packed.loops, packed.starts, packed.order, t, origin, np.cos(yaw),
                      np.sin(yaw), packed.R, packed.index, packed.frac, packed.height, packed.pos)
    pos = packed.pos
    ground, _hit = w.terrain.ground_at(pos[:, 0], pos[:, 2])
    passes.joints_pass(packed.joints, packed.poses, packed.starts, packed.order, np.asarray(ground, np.float64),
                       packed.height, pos, packed.R, packed.index, packed.frac, position)
    return True, packed
