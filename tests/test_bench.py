"""The benchmark suite: what it writes, and that its reference implementations walk."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from ecs_loco.bench.naive import NaiveCrowd
from ecs_loco.bench import bench_memory, bench_mesh, ground_casts, missing_sizes, placements, targets
from ecs_loco.core import jit
from ecs_loco.creatures import reference_creature

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _bench(*args, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "ecs_loco.bench", *args], check=False, cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_the_suite_writes_procedural_keyframe_naive_and_memory_results_and_a_png_plot(tmp_path):
    out = tmp_path / "b.json"
    r = _bench("--sizes", "1", "2", "--ticks", "8", "--repeats", "2", "--warmup", "1", "--naive-sizes", "1",
               "--naive-ticks", "2", "--memory-spiders", "2", "--memory-ticks", "700", "--metrics-spiders", "0",
               "--startup", "off", "--out", str(out), cwd=tmp_path)  # four fresh launches take minutes
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert [row["spiders"] for row in data["results"]] == [1, 2]
    for row in data["results"]:
        assert len(row["tick_ms"]) == len(row["cpu_ms"]) == 8  # two blocks of four
        assert len(row["block_medians_ms"]) == 2
        assert row["limbs"] == 8 * row["spiders"]
        assert row["cpu_ms_median"] > 0
    assert [row["spiders"] for row in data["keyframe"]] == [1, 2]
    assert data["keyframe"][0]["systems_ms_median"]["KeyframePlayback"] > 0
    assert [row["spiders"] for row in data["naive"]] == [1]
    assert {"procedural/keyframe at 1", "naive/procedural at 1"} <= set(data["ratios"])
    assert data["memory"]["bytes_per_spider_arrays"] > 0
    png = out.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "timing block" in r.stderr  # the progress display


@pytest.mark.slow
def test_the_suite_refuses_zero_repeats(tmp_path):
    r = _bench("--sizes", "1", "--repeats", "0", cwd=tmp_path)
    assert r.returncode != 0
    assert "--repeats must be >= 1" in r.stderr


@pytest.fixture(scope="module")
def long_run():
    return bench_memory(3, 1500)


@pytest.mark.slow
def test_a_long_run_does_not_grow_its_resident_size(long_run):
    assert long_run["rss_growth_second_half_bytes"] < 1 << 20


@pytest.mark.slow
def test_a_long_run_keeps_no_python_objects_per_tick(long_run):
    # The last of three 400-tick windows leaves the traced Python heap where it was (a few stray
    # small objects at most; numpy's reusable data buffers are left out).
    assert long_run["traced_growth_over_400_ticks_bytes"] == long_run["traced_growth_windows_bytes"][-1] < 4096


@pytest.mark.slow
def test_a_long_run_on_the_numpy_kernels_keeps_no_python_objects_per_tick_either():
    # (The stability gate's np.cumsum kept a small object for good every few calls: 3.5 kB per 400 ticks.)
    with jit.use(False):
        run = bench_memory(3, 1500)
    assert run["traced_growth_windows_bytes"][-1] < 4096


def test_the_naive_reference_crowd_walks_forward_and_moves_its_feet():
    spec = reference_creature("spider").validated()
    terrain, places = placements(2)
    crowd = NaiveCrowd(spec, terrain, [(x, z, h) for x, z, h, _ in places])
    for k in range(2):
        crowd.drive(k, forward=1.0)
    start = np.array([c.position for c in crowd.creatures])
    feet0 = crowd.feet()
    crowd.step(60)
    moved = np.linalg.norm((np.array([c.position for c in crowd.creatures]) - start)[:, [0, 2]], axis=1)
    assert np.all(moved > 1.0)
    assert np.all(np.isfinite(crowd.feet()))
    assert np.all(np.linalg.norm(crowd.feet() - feet0, axis=-1).max(axis=1) > 0.5)


@pytest.mark.slow
def test_the_smoke_run_times_every_stage_at_small_sizes_and_says_which_stage_it_is_at(tmp_path):
    out = tmp_path / "smoke.json"
    r = _bench("--smoke", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert [row["spiders"] for row in data["results"]] == [1, 10]
    assert [row["spiders"] for row in data["keyframe"]] == [1, 10]
    assert [row["spiders"] for row in data["naive"]] == [1]
    assert all(len(row["tick_ms"]) == 6 for row in data["results"])
    assert data["memory"] is None and data["metrics"] is None
    assert "stage 1/" in r.stderr and "timing block" in r.stderr
    assert missing_sizes(data, {"results": [1, 10], "keyframe": [1, 10], "naive": [1]}) == []
    assert data["scene"]["tick_ms_median"] > 0 and data["startup"] is None
    assert [t["target"] for t in data["targets"]] == list(targets.TARGET_NAMES)
    assert "target one spider: at most 0.2 ms a tick, " in r.stdout


def test_every_target_is_judged_from_the_figures_it_needs_and_left_open_without_them():
    out = {"results": [{"spiders": 1, "tick_ms_median": 0.15}, {"spiders": 1000, "tick_ms_median": 3.0}],
           "keyframe": [{"spiders": 5, "tick_ms_median": 0.2}, {"spiders": 1000, "tick_ms_median": 1.0}],
           "scene": {"tick_ms_median": 1.2},
           "startup": {"numpy": {"first_tick_s": 2.0}, "cold": {"first_tick_s": 25.0}, "warm": {"first_tick_s": 2.5}}}
    got = {t["target"]: (t["measured"], t["met"]) for t in targets.evaluate(out)}
    assert got == {"one spider": (0.15, True), "demo-like scene": (1.2, True), "five keyframe creatures": (0.2, False),
                   "1,000 spiders over keyframe": (3.0, False), "keyframe at 1,000": (1.0, True),
                   "10,000 spiders": (None, None), "cold start": (25.0, False), "warm start over numpy": (0.5, True)}
    assert all(t["met"] is None for t in targets.evaluate({}))


def test_a_size_missing_from_the_output_is_named_by_its_section():
    out = {"results": [{"spiders": 1}, {"spiders": 10}], "keyframe": [{"spiders": 1}], "naive": []}
    wanted = {"results": [1, 10, 100], "keyframe": [1, 10], "naive": [1], "numpy_kernels": []}
    assert missing_sizes(out, wanted) == ["results 100", "keyframe 10", "naive 1"]
    assert missing_sizes(out, {"results": [1, 10]}) == []


def test_the_mesh_option_times_a_crowd_on_the_triangle_copy_beside_the_heightfield():
    r = bench_mesh(1, ticks=2, warmup=1)
    assert r["triangles"] > 100_000 and r["ratio"] > 0.0
    assert {"tick_ms_median", "cpu_ms_median"} <= set(r["mesh"]) and {"tick_ms_median"} <= set(r["heightfield"])
    casts = ground_casts(n=400, repeats=2)
    assert casts["casts"] == 400 and casts["mesh_ms"] > 0.0 and casts["heightfield_ms"] > 0.0


def test_the_profiler_s_without_takes_pass_and_twin_names_every_pass_by_default_and_refuses_others(capsys):
    from ecs_loco.bench import crowd, profile

    with pytest.raises(SystemExit):
        profile.main(["--cpu-table", "--without", "nothing"])
    assert "no pass or twin named nothing" in capsys.readouterr().err
    sim = crowd(1, seed=0)[0]
    sim.step(2)
    # The default of a bare --without: every registered pass, switched off in alternate blocks.
    off, on = profile.alternating_cpu_ms(sim, 2, [*jit.passes(), "ecs_loco.core.vec.distance"], blocks=1)
    assert set(off) == set(on) and {"Movement", "Gait", "IK"} <= set(on)
    assert all(p.enabled for p in jit.passes().values())
    twin = crowd(1, seed=0)[0]
    twin.step(2)
    off, on = profile.paired_cpu_ms(sim, twin, 2, list(jit.passes()))
    assert set(off) == set(on) and {"Movement", "Gait", "IK"} <= set(on)
    assert all(p.enabled for p in jit.passes().values())
    twin.close()
    sim.close()
