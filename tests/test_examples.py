"""Every file in examples/ runs as a script (as a newcomer would run it) and does what it says."""

from __future__ import annotations

import ast
import json
import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(p.name for p in EXAMPLES.glob("*.py"))


def run_example(name: str) -> dict:
    env = dict(os.environ)
    # The examples import the installed package; in a source checkout without an install, the checkout.
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(EXAMPLES.parent), env.get("PYTHONPATH")]))
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=300, env=env, cwd=EXAMPLES.parent, check=False
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_there_are_examples_and_each_opens_by_saying_what_it_demonstrates():
    assert {"hand_built_creature.py", "own_clock.py", "footsteps.py", "steering.py"} <= set(SCRIPTS)
    for name in SCRIPTS:
        doc = ast.get_docstring(ast.parse((EXAMPLES / name).read_text()))
        assert doc and "Demonstrates:" in doc and "Run: python examples/" in doc, name


def test_every_example_has_a_test_here():
    assert set(SCRIPTS) <= set(CHECKS), f"examples without a check: {set(SCRIPTS) - set(CHECKS)}"


def check_hand_built_creature(out):
    # 0.8 m/s over body weight 1.5 for 5 s asks for 2.67 m.
    assert out["distance_m"] > 2.2
    assert out["foot_skate_max_m"] == 0.0 and out["neighbour_violations"] == 0
    assert out["penetration_max_m"] < 0.01 and out["float_max_m"] < 0.01
    assert out["finite"]


def check_own_clock(out):
    assert out["ticks"] == out["game_ticks"] > 60  # every esper.process() is one locomotion tick
    # Whole fixed ticks only: exactly as many as the clamped frame time holds, carried over between frames.
    assert abs(out["ticks"] - out["clamped_frame_time_s"] * 60) < 1.0 + 1e-6
    assert out["processors_before"] == out["processors_after"] == ["Steer", "Scoreboard"]
    assert out["processors_installed"] == ["Steer", *out["locomotion_order"], "Scoreboard"]
    assert out["distance_m"] > 0.5


def check_footsteps(out):
    assert out["footsteps"] == out["landings"] > 0
    assert out["limbs_that_stepped"] == out["limbs"]
    assert out["max_height_above_ground_m"] < 1e-9  # a foot lands on the ground, exactly


def check_steering(out):
    for name, result in out.items():
        assert result["miss_m"] < 0.5, (name, result)
        assert result["foot_skate_max_m"] == 0.0, name


CHECKS = {
    "hand_built_creature.py": check_hand_built_creature,
    "own_clock.py": check_own_clock,
    "footsteps.py": check_footsteps,
    "steering.py": check_steering,
}


@pytest.mark.slow
@pytest.mark.parametrize("name", SCRIPTS)
def test_the_example_runs_and_its_result_holds(name):
    CHECKS[name](run_example(name))
