"""The sway's compiled lean (:func:`ecs_loco.core.sway.support_goal`) against its numpy reference in whole walks.

Two copies of the demo-like scene (its quadruped sways among creatures of up to
fourteen legs, so the slots are padded well past the quadruped's four) run in
lock step, one with the twin and one without, compared after every tick.
"""

from __future__ import annotations

import pytest

pytest.importorskip("numba")

from ecs_loco.bench.targets import demo_like_scene  # noqa: E402
from ecs_loco.core import jit  # noqa: E402

from lockstep import Lockstep  # noqa: E402

TWIN = "ecs_loco.core.sway.support_goal"


def test_the_scene_sways_to_the_same_bits_with_the_compiled_lean_and_without(monkeypatch):
    twin = jit.TWINS[TWIN]
    taken = []
    applies = twin.applies

    def counting(*args):
        took = applies(*args)
        taken.append((took, args[0].shape[1]))
        return took

    monkeypatch.setattr(twin, "applies", counting)
    with jit.use(True):
        pair = Lockstep(lambda: demo_like_scene(0), TWIN)
        try:
            pair.step(30)
        finally:
            pair.close()
    assert taken and all(took for took, _ in taken)  # the copy with the twin took every sway compiled
    assert max(slots for _, slots in taken) >= 8  # numpy sums that many slots pairwise
