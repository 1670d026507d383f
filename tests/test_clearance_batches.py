"""The leg clearance measures a stage's entries in turn for the rows still open, with the answers of one batch."""

from __future__ import annotations

import pytest

import ecs_loco.systems.stepping.clearance as clearance_module
from ecs_loco.bench import crowd
from ecs_loco.systems.stepping.clearance import _doubling
from tests.test_limb_contact import answers_without_and_with_shortcuts


@pytest.mark.parametrize("count", [0, 1, 2, 3, 7, 8, 29, 30])
def test_entry_batches_cover_every_entry_once_in_order_doubling_in_size(count):
    bounds = _doubling(count)
    assert bounds[0] == 0 and bounds[-1] == count
    sizes = [hi - lo for lo, hi in zip(bounds[:-1], bounds[1:])]
    assert all(s > 0 for s in sizes)
    assert sizes[:-1] == [2 ** k for k in range(len(sizes) - 1)]
    assert not sizes or sizes[-1] <= 2 ** (len(sizes) - 1)


def test_measuring_entries_in_turn_for_open_rows_gives_the_answers_of_measuring_every_entry(monkeypatch):
    sim = crowd(16, seed=4)[0]
    batched = []
    real_doubling = clearance_module._doubling

    def counted(count: int) -> list[int]:
        batched.append(count)
        return real_doubling(count)

    monkeypatch.setattr(clearance_module, "_doubling", counted)
    answers = answers_without_and_with_shortcuts(monkeypatch)
    sim.run(2.0)
    # Stages with several entries and enough open rows were measured in turn.
    assert sum(1 for c in batched if c > 1) >= 3
    assert sum(int(got[1].sum()) for _, got in answers) > 10
    for want, got in answers:
        for a, b in zip(want, got):
            assert a.tobytes() == b.tobytes()
