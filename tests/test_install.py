"""What the install puts on a game's import path: ``ecs_loco`` and ``demo_game``, and nothing a game would shadow.

A game folder with its own ``components.py`` and ``systems.py`` (common in
ECS games) imports them and ecs-loco side by side. The subprocesses run with
the game folder as the working directory and no ``PYTHONPATH``, so they import
ecs-loco from the install, as a game would.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import textwrap
import tomllib
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
TOP_LEVEL = {"ecs_loco", "demo_game"}

GAME_COMPONENTS = '''
"""The game's own components: a keyframe animation that is not ecs-loco's."""
from dataclasses import dataclass


@dataclass
class KeyframeAnimation:
    sprite_sheet: str
    frame: int = 0


@dataclass
class Score:
    ticks: int = 0
'''

GAME_SYSTEMS = '''
"""The game's own systems, one of them counting the locomotion ticks."""
import esper

from components import Score


class Scoreboard(esper.Processor):
    def __init__(self, entity):
        self.entity = entity

    def process(self, *args):
        esper.component_for_entity(self.entity, Score).ticks += 1
'''

GAME_MAIN = '''
import json
import sys

import esper

import components
import systems
import ecs_loco
import ecs_loco.components
from ecs_loco import Simulation, Terrain

sim = Simulation(Terrain.flat(40.0))
body = sim.spawn("spider")
score = components.Score()
sim.add_component(body, score)
sim.add_system(systems.Scoreboard(body), priority=-100)
sim.add_component(body, components.KeyframeAnimation("spider.png"))
sim.drive(body, forward=1.0)
sim.run(2.0)
m = sim.metrics(body)
print(json.dumps({
    "game_components": components.__file__,
    "game_systems": systems.__file__,
    "ecs_loco": ecs_loco.__file__,
    "ours_is_not_theirs": ecs_loco.components.KeyframeAnimation is not components.KeyframeAnimation,
    "score_ticks": score.ticks,
    "tick": sim.tick,
    "progress_m": m["progress_m"],
    "foot_skate_max_m": m["foot_skate_max_m"],
}))
'''


def _run_in(folder: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, *args], cwd=folder, env=env, capture_output=True, text=True,
                          timeout=300, check=False)


def test_a_game_folder_with_its_own_components_and_systems_walks_a_creature(tmp_path):
    game = tmp_path / "game"
    game.mkdir()
    (game / "components.py").write_text(textwrap.dedent(GAME_COMPONENTS))
    (game / "systems.py").write_text(textwrap.dedent(GAME_SYSTEMS))
    (game / "main.py").write_text(textwrap.dedent(GAME_MAIN))
    r = _run_in(game, "main.py")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert Path(out["game_components"]).resolve() == (game / "components.py").resolve()
    assert Path(out["game_systems"]).resolve() == (game / "systems.py").resolve()
    assert game.resolve() not in Path(out["ecs_loco"]).resolve().parents
    assert out["ours_is_not_theirs"]
    assert out["score_ticks"] == out["tick"] == 120  # the game's system ran in every locomotion tick
    assert out["progress_m"] > 1.0 and out["foot_skate_max_m"] == 0.0


def test_the_installed_distribution_provides_only_ecs_loco_and_demo_game(tmp_path):
    dist = importlib.metadata.distribution("ecs-loco")
    top = dist.read_text("top_level.txt")
    assert top is not None, "the installed ecs-loco has no top_level.txt"
    assert set(top.split()) == TOP_LEVEL
    # Outside the checkout, the names a game uses for its own modules are free.
    probe = "import importlib.util, json; print(json.dumps({n: importlib.util.find_spec(n) is not None for n in " \
            "('components', 'systems', 'benchmarks', 'ecs_loco', 'ecs_loco.components', 'ecs_loco.systems', " \
            "'ecs_loco.bench.naive', 'demo_game')}))"
    r = _run_in(tmp_path, "-c", probe)
    assert r.returncode == 0, r.stderr
    found = json.loads(r.stdout)
    assert found == {"components": False, "systems": False, "benchmarks": False, "ecs_loco": True,
                     "ecs_loco.components": True, "ecs_loco.systems": True, "ecs_loco.bench.naive": True,
                     "demo_game": True}


def _source_copy(dest: Path) -> Path:
    """The project's sources without build leftovers (a stale build/ folder would leak into the wheel)."""
    skip = shutil.ignore_patterns(".git", ".ci-venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache",
                                  ".hypothesis", "bench_results", "*.png")
    shutil.copytree(ROOT, dest, ignore=skip)
    return dest


def test_the_built_wheel_holds_only_ecs_loco_and_demo_game(tmp_path):
    src = _source_copy(tmp_path / "src")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist"), str(src)],
                       capture_output=True, text=True, timeout=600, check=False)
    assert r.returncode == 0, r.stderr
    (wheel,) = (tmp_path / "dist").glob("ecs_loco-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top == TOP_LEVEL
    for required in ("ecs_loco/components/__init__.py", "ecs_loco/systems/__init__.py", "ecs_loco/bench/naive.py",
                     "ecs_loco/py.typed", "demo_game/__main__.py"):
        assert required in names, required


def test_every_module_of_the_package_sits_in_a_layer_of_the_import_contract():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c for c in config["contracts"] if c["type"] == "layers")["layers"]
    named = {name.strip() for layer in layers for name in layer.replace("|", ":").split(":")}
    modules = {f"ecs_loco.{p.stem}" for p in (ROOT / "ecs_loco").glob("*.py") if p.stem != "__init__"}
    modules |= {f"ecs_loco.{p.parent.name}" for p in (ROOT / "ecs_loco").glob("*/__init__.py")}
    modules |= {"ecs_loco.components", "ecs_loco.systems"}
    assert sorted(modules - named) == []
