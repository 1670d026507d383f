"""The command-line entry points run and write what they promise."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(*args, cwd):
    # The checkout first on the path, so the commands test this tree whether or not it is installed.
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_the_headless_walk_prints_a_row_per_run_and_writes_json(tmp_path):
    out = tmp_path / "walk.json"
    r = run("-m", "ecs_loco", "--creature", "alien_crab", "--scenario", "flat", "--scenario", "wall",
            "--json", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if l.startswith("alien_crab")]
    assert len(lines) == 2
    data = json.loads(out.read_text())
    assert [row["scenario"] for row in data["results"]] == ["flat", "wall"]
    assert all(row["foot_skate_max_m"] == 0.0 for row in data["results"])


def test_the_benchmark_writes_timings_per_size_and_system(tmp_path):
    out = tmp_path / "bench.json"
    r = run("-m", "ecs_loco.bench", "--sizes", "1", "3", "--ticks", "5", "--warmup", "1",
            "--metrics-spiders", "2", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert [row["spiders"] for row in data["results"]] == [1, 3]
    for row in data["results"]:
        assert len(row["tick_ms"]) == 5
        assert set(row["systems_ms_median"]) >= {"ArcLimit", "Movement", "Anchoring", "Traversability", "Stepping", "Gait", "IK"}
        assert row["tick_ms_median"] > 0
    assert data["metrics"]["worst"]["foot_skate_max_m"] == 0.0


def test_the_benchmark_refuses_a_crowd_of_zero(tmp_path):
    r = run("-m", "ecs_loco.bench", "--sizes", "0", cwd=tmp_path)
    assert r.returncode != 0
    assert "--sizes must be >= 1" in r.stderr
