"""Shared test settings: named tolerances and a few fixtures."""

from __future__ import annotations

import itertools
import pathlib

import esper
import pytest

#: Results that must match bit for bit or to float round-off.
ATOL_EXACT = 1e-12
#: Results of an iterative or trigonometric solve.
ATOL_SOLVER = 1e-6

SHARED = pathlib.Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture
def flat():
    from ecs_loco import Terrain

    return Terrain.flat(60.0)


_esper_worlds = itertools.count()


@pytest.fixture
def ecs():
    """A fresh, uniquely named esper world, current for the test, as a game would switch to its own.

    The previous world is current again after, and the test's world is deleted.
    """
    previous = esper.current_world
    name = f"test_world_{next(_esper_worlds)}"
    esper.switch_world(name)
    try:
        yield name
    finally:
        esper.switch_world(previous)
        esper.delete_world(name)
