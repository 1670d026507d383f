"""Shared test settings: named tolerances and a few fixtures."""

from __future__ import annotations

import pathlib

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
