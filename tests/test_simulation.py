"""The headless facade: its calls, its worlds, its baseline creatures and its refusals."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from ecs_loco import METRIC_KEYS, CreatureSpec, LimbSpec, Simulation, Terrain, reference_creature
from ecs_loco.creatures import REFERENCE_CREATURES

CREATURES = list(REFERENCE_CREATURES)


@pytest.mark.parametrize("creature,limbs,sections", [("spider", 8, 1), ("mech_spider", 4, 1), ("alien_crab", 4, 1), ("centipede", 14, 7)])
def test_each_reference_creature_spawns_standing_on_the_ground(creature, limbs, sections):
    sim = Simulation(Terrain.hills(40.0, amplitude=0.8, wavelength=10.0, seed=1))
    body = sim.spawn(creature, x=1.0, z=-2.0, heading_deg=30.0)
    pose = sim.pose(body)
    assert pose.tips.shape == (limbs, 3)
    assert pose.sections.shape == (sections, 3)
    assert pose.planted.all()
    g = sim.terrain.height_at(pose.tips[:, 0], pose.tips[:, 2])
    assert np.allclose(pose.tips[:, 1], g, atol=1e-12)
    ride = sim.spec(body).ride_height
    ground_under = sim.terrain.height_at(pose.body_position[0], pose.body_position[2])
    assert pose.body_position[1] - ground_under == pytest.approx(ride, abs=0.25 * ride)
    forward = pose.body_rotation[:, 2]
    assert np.degrees(np.arctan2(forward[0], forward[2])) == pytest.approx(30.0, abs=1e-9)


def test_limbs_lists_names_sides_opposites_and_bone_counts():
    sim = Simulation(Terrain.flat(40.0))
    body = sim.spawn("spider")
    info = sim.limbs(body)
    assert [l.name for l in info] == ["L1", "R1", "L2", "R2", "L3", "R3", "L4", "R4"]
    assert [l.side for l in info] == ["left", "right"] * 4
    assert [l.opposite for l in info] == [1, 0, 3, 2, 5, 4, 7, 6]
    assert {l.bone_count for l in info} == {3}


@pytest.mark.slow
def test_the_centipedes_sections_follow_one_another_along_the_path_not_as_a_rigid_block():
    sim = Simulation(Terrain.flat(60.0))
    body = sim.spawn("centipede", x=0.0, z=0.0)
    spacing = sim.spec(body).section_spacing
    sim.drive(body, forward=1.0, turn=0.6)
    sim.run(5.0)
    pose = sim.pose(body)
    gaps = np.linalg.norm(np.diff(pose.sections[:, [0, 2]], axis=0), axis=1)
    assert np.allclose(gaps, spacing, atol=1e-9)
    headings = np.degrees(np.arctan2(pose.section_rotations[:, 0, 2], pose.section_rotations[:, 2, 2]))
    # On a curve each section faces a little differently: a rigid block would not.
    assert np.ptp(np.unwrap(np.radians(headings))) > np.radians(10.0)


def test_metrics_have_every_documented_key_and_count_ticks():
    sim = Simulation(Terrain.flat(40.0))
    body = sim.spawn("alien_crab")
    sim.drive(body, forward=1.0)
    sim.run(1.0)
    m = sim.metrics(body)
    assert set(METRIC_KEYS) <= set(m)
    assert m["ticks"] == 60
    assert m["commanded_m"] == pytest.approx(sim.params(body)["movement_speed"] / 2.0 * 1.0, rel=1e-9)


def test_progress_is_the_ground_the_body_covered_not_the_sway_of_its_steps():
    sim = Simulation(Terrain.flat(60.0))
    body = sim.spawn("alien_crab")
    # Asked for walking speed a quadruped trots with its body on a straight line; only asked for a slow walk
    # does it crawl, swaying over the three feet that stay down.
    sim.drive(body, forward=sim.world.tuning.rhythm.crawl_below)
    start = sim.pose(body).body_position[[0, 2]].copy()
    swayed = 0.0
    last = start
    for _ in range(4 * 60):
        sim.step(1)
        here = sim.pose(body).body_position[[0, 2]].copy()
        swayed += float(np.linalg.norm(here - last))
        last = here
    straight = float(np.linalg.norm(last - start))
    m = sim.metrics(body)
    # The crawl sways its body over the feet that stay down: tick by tick that adds a fifth or more.
    assert swayed > 1.15 * straight
    assert m["progress_m"] == pytest.approx(straight, rel=0.02)


def test_a_teleport_is_not_progress():
    sim = Simulation(Terrain.flat(60.0))
    body = sim.spawn("spider")
    sim.run(0.5)
    sim.teleport(body, x=10.0, z=-10.0)
    sim.run(0.5)
    assert sim.metrics(body)["progress_m"] < 0.01


def test_set_params_changes_step_size_and_weights_and_refuses_bad_values_without_changing_anything():
    sim = Simulation(Terrain.flat(40.0))
    body = sim.spawn("spider")
    base = sim.params(body)["step_size"]
    sim.set_params(body, step_size_scale=1.5, body_weight=3.0, step_height=0.2)
    p = sim.params(body)
    assert p["step_size"] == pytest.approx(1.5 * base)
    assert p["body_weight"] == 3.0
    assert p["step_height"] == 0.2
    for bad in (dict(body_weight=11.0), dict(limb_weight=-1.0), dict(step_size=0.0), dict(step_size=float("nan")),
                dict(step_size_scale=0.0), dict(step_height=2.0, body_weight=12.0)):
        with pytest.raises(ValueError):
            sim.set_params(body, **bad)
        assert sim.params(body) == p
    with pytest.raises(ValueError, match="unknown parameter 'speed'"):
        sim.set_params(body, speed=2.0)


def test_despawn_removes_a_creature_and_leaves_the_others_walking():
    sim = Simulation(Terrain.flat(60.0))
    a = sim.spawn("spider", x=-5.0)
    b = sim.spawn("mech_spider", x=5.0)
    sim.drive(b, forward=1.0)
    sim.run(1.0)
    z = sim.pose(b).body_position[2]
    sim.despawn(a)
    sim.run(1.0)
    assert sim.creatures() == [b]
    assert sim.pose(b).body_position[2] > z + 0.5
    assert sim.world.L == 4
    with pytest.raises(ValueError, match="not a live procedural creature"):
        sim.despawn(a)
    with pytest.raises(ValueError, match="not a live procedural creature"):
        sim.metrics(a)


def test_a_simulation_keeps_its_own_esper_world_and_restores_the_callers():
    esper.switch_world("the-game")
    try:
        game_entity = esper.create_entity()
        one, two = Simulation(Terrain.flat(30.0)), Simulation(Terrain.flat(30.0))
        a = one.spawn("spider")
        two.spawn("alien_crab")
        one.step(2)
        two.step(2)
        assert esper.current_world == "the-game"
        assert esper.entity_exists(game_entity)
        assert one.world.L == 8 and two.world.L == 4
        with pytest.raises(ValueError, match="another Simulation"):
            two.pose(a if a not in two.creatures() else -1)
    finally:
        esper.switch_world("default")
        esper.delete_world("the-game")


@pytest.mark.slow
def test_spawn_accepts_a_spec_object_and_pairs_its_limbs_by_mirror_position():
    def leg(name, side, x, z):
        s = 1.0 if side == "left" else -1.0
        return LimbSpec(name, side, np.array([[0.2 * s, 0, z], [0.6 * s, 0.3, z], [1.0 * s, -0.5, z]]))

    spec = CreatureSpec(
        "box_walker",
        (leg("FR", "right", 1, 0.4), leg("BL", "left", 1, -0.4), leg("FL", "left", 1, 0.4), leg("BR", "right", 1, -0.4)),
        params={"ride_height": 0.5, "step_size": 0.6},
    )
    sim = Simulation(Terrain.flat(30.0))
    body = sim.spawn(spec)
    info = sim.limbs(body)
    assert [l.name for l in info] == ["FL", "FR", "BL", "BR"]
    assert [l.opposite for l in info] == [1, 0, 3, 2]
    sim.drive(body, forward=1.0)
    sim.run(3.0)
    assert sim.metrics(body)["foot_skate_max_m"] == 0.0


@pytest.mark.slow
def test_the_keyframe_baseline_walks_its_baked_clip_but_does_not_adapt_to_hills():
    terrain = Terrain.hills(60.0, amplitude=1.5, wavelength=10.0, seed=2)
    sim = Simulation(terrain)
    proc = sim.spawn("spider", x=-3.0, z=-10.0)
    sim.drive(proc, forward=1.0)
    anim = sim.spawn_animated("spider", clip="walk", x=3.0, z=-10.0)
    clip = sim.clip("spider", "walk")
    assert clip.loop and clip.duration > 0.3
    assert np.array_equal(clip.joints[0], clip.joints[-1])
    start = sim.animated_pose(anim)["position"]
    gaps = []
    for _ in range(10):
        sim.run(0.5)
        p = sim.animated_pose(anim)
        assert np.all(np.isfinite(p["joints"]))
        feet = p["joints"][:, -1]
        gaps.append(np.abs(feet[:, 1] - terrain.height_at(feet[:, 0], feet[:, 2])).max())
    moved = sim.animated_pose(anim)["position"] - start
    # It walks forward at about the speed it was recorded at...
    assert moved[2] == pytest.approx(clip.cycle_motion[2] / clip.duration * 5.0, rel=0.1)
    # ...with feet that float or sink on the hills, where the procedural spider's feet stay planted.
    assert max(gaps) > 0.05
    assert sim.metrics(proc)["float_max_m"] < 1e-9


def test_the_idle_clip_stands_still():
    sim = Simulation(Terrain.flat(30.0))
    e = sim.spawn_animated("alien_crab", clip="idle")
    p0 = sim.animated_pose(e)
    sim.run(1.0)
    p1 = sim.animated_pose(e)
    assert np.allclose(p0["joints"], p1["joints"], atol=1e-9)


# ------------------------------------------------------------------ refusals


def test_bad_construction_arguments_raise_errors_that_name_them():
    with pytest.raises(ValueError, match="dt"):
        Simulation(Terrain.flat(10.0), dt=0.0)
    with pytest.raises(ValueError, match="dt"):
        Simulation(Terrain.flat(10.0), dt=float("inf"))
    with pytest.raises(TypeError, match="terrain"):
        Simulation("flat")
    with pytest.raises(ValueError, match="heights"):
        Terrain.from_heights(np.array([[0.0, np.nan], [0.0, 0.0]]), 1.0)
    with pytest.raises(ValueError, match="heights"):
        Terrain.from_heights(np.zeros((0, 0)), 1.0)
    with pytest.raises(ValueError, match="cell_size"):
        Terrain.from_heights(np.zeros((3, 3)), 0.0)


def test_bad_spawns_raise_errors_that_name_the_problem_and_add_nothing():
    sim = Simulation(Terrain.flat(20.0))
    with pytest.raises(ValueError, match="unknown creature 'dragon'"):
        sim.spawn("dragon")
    with pytest.raises(ValueError, match="outside the terrain"):
        sim.spawn("spider", x=50.0)
    with pytest.raises(ValueError, match="outside the terrain"):
        sim.spawn("centipede", x=0.0, z=-8.0)  # its tail sections would stand off the edge
    with pytest.raises(ValueError, match="x must be finite"):
        sim.spawn("spider", x=float("nan"))
    with pytest.raises(TypeError, match="creature must be"):
        sim.spawn(3)
    assert sim.creatures() == []
    sim.step(1)
    assert sim.world.L == 0


def test_bad_specs_are_refused_with_the_creature_and_limb_named():
    good = reference_creature("alien_crab")
    limb = good.limbs[0]
    zero = LimbSpec("L1", "left", np.array([[0.5, 0, 0], [0.5, 0, 0], [1.0, -0.5, 0]]))
    with pytest.raises(ValueError, match="limb 'L1' bone 0 has zero length"):
        CreatureSpec("bad", (zero,) + good.limbs[1:]).validated()
    with pytest.raises(ValueError, match="cannot be paired left/right"):
        CreatureSpec("lopsided", good.limbs[:3]).validated()
    far = LimbSpec("R9", "right", np.asarray(limb.rest_joints) * [-1, 1, 1] + [0, 0, 3.0])
    with pytest.raises(ValueError, match="cannot be paired left/right"):
        CreatureSpec("skewed", (limb, far)).validated()
    with pytest.raises(ValueError, match="body_weight must be in \\[0, 10\\]"):
        CreatureSpec("heavy", good.limbs, body_weight=11.0).validated()
    with pytest.raises(ValueError, match="unknown parameter 'speed'"):
        CreatureSpec("typo", good.limbs, params={"speed": 1.0}).validated()


def test_bad_drive_values_are_refused_and_the_old_intent_is_kept():
    sim = Simulation(Terrain.flat(30.0))
    body = sim.spawn("spider")
    sim.drive(body, forward=0.5)
    for kwargs, err, name in (
        (dict(forward=float("nan")), ValueError, "forward"),
        (dict(strafe=float("inf")), ValueError, "strafe"),
        (dict(turn=1.5), ValueError, "turn"),
        (dict(forward="fast"), TypeError, "forward"),
        (dict(sprint=1), TypeError, "sprint"),
    ):
        with pytest.raises(err, match=name):
            sim.drive(body, **kwargs)
    sim.run(1.0)
    assert sim.metrics(body)["commanded_m"] > 0
    with pytest.raises(TypeError, match="body must be"):
        sim.drive("spider", forward=1.0)
    with pytest.raises(ValueError, match="n must be"):
        sim.step(-1)
    with pytest.raises(ValueError, match="seconds"):
        sim.run(float("nan"))


def test_an_unknown_clip_is_refused():
    sim = Simulation(Terrain.flat(30.0))
    with pytest.raises(ValueError, match="unknown clip 'dance'"):
        sim.spawn_animated("spider", clip="dance")


def test_on_ground_too_steep_for_a_rest_foot_the_spawn_plants_it_where_the_leg_reaches():
    # Short steep hills (found by the fuzz test): some rest feet land far below their hips.
    sim = Simulation(Terrain.hills(50.0, amplitude=2.0, wavelength=4.0, seed=163), seed=163)
    body = sim.spawn("spider", x=-8.0, z=-12.0)
    sim.step(1)
    w = sim.world
    d = np.linalg.norm(w.poses.hips() - w.anchors(), axis=-1)
    assert np.all(d <= w.reach)
    sim.run(1.5)
    assert sim.metrics(body)["foot_skate_max_m"] == 0.0


def test_a_hip_on_a_ridge_over_a_deep_valley_brings_the_body_down_until_its_feet_reach():
    # Found by the fuzz test: 3 m hills, 1.5 m amplitude; two rest feet lay 1.2 reaches from their hips.
    sim = Simulation(Terrain.hills(50.0, amplitude=1.5, wavelength=3.0, seed=331), seed=331)
    body = sim.spawn("spider", x=-8.0, z=-12.0)
    sim.step(1)
    w = sim.world
    assert np.all(np.linalg.norm(w.poses.hips() - w.anchors(), axis=-1) <= w.reach)
    sim.run(1.0)
    sim.drive(body, turn=1.0)
    sim.run(0.5)
    assert sim.metrics(body)["foot_skate_max_m"] == 0.0


@pytest.mark.slow
def test_renderer_lookups_map_creature_ids_to_packed_rows_and_entities_back_to_ids():
    from ecs_loco.components import Transform

    sim = Simulation(Terrain.flat(40))
    spider = sim.spawn("spider", x=3.0, z=-2.0)
    crab = sim.spawn("alien_crab", x=-4.0, z=5.0)
    twin = sim.spawn_animated("spider", clip="walk", x=8.0, z=1.0)
    sim.sync()
    w = sim.world
    rows = sim.body_rows([spider, crab])
    np.testing.assert_allclose(w.body[Transform].position[rows][:, [0, 2]], [[3.0, -2.0], [-4.0, 5.0]])
    (arow,) = sim.animated_rows([twin])
    np.testing.assert_allclose(w.animated[Transform].position[arow][[0, 2]], [8.0, 1.0])
    parts = sim.entities(crab)
    assert {sim.creature_of(e) for e in (*parts["bodies"], *parts["limbs"])} == {crab}
    assert sim.creature_of(int(w.animated_entities[arow])) == twin
    sim.despawn(crab)
    with pytest.raises(ValueError, match="belongs to no creature"):
        sim.creature_of(parts["limbs"][0])
    with pytest.raises(ValueError, match="despawned"):
        sim.body_rows([crab])
    with pytest.raises(ValueError, match="not a live animated creature"):
        sim.animated_rows([spider])
    with pytest.raises(TypeError):
        sim.creature_of("limb")
    sim.step()  # the world still runs after refused calls


# ---------------------------------------------------------------- the facade's imports

FACADE = ("__init__", "archive", "assembly", "bake", "codecs", "course", "creatures", "metrics", "recording",
          "replay", "scenarios", "setup", "simulation", "snapshot")


def test_every_name_of_the_package_is_a_real_attribute_as_soon_as_it_is_imported():
    import ecs_loco

    assert not hasattr(ecs_loco, "__getattr__")
    missing = [n for n in ecs_loco.__all__ if n not in vars(ecs_loco)]
    assert not missing
    assert isinstance(ecs_loco.Tuning(), ecs_loco.Tuning)


def test_the_facade_imports_ecs_loco_only_at_the_top_of_its_modules():
    import ast
    import pathlib

    import ecs_loco

    root = pathlib.Path(ecs_loco.__file__).parent
    found = []
    for f in [root / f"{name}.py" for name in FACADE] + sorted((root / "gltf").glob("*.py")):
        tree = ast.parse(f.read_text())
        top = set(map(id, tree.body))
        # Imports under a top-level `if TYPE_CHECKING:` name types for annotations only (no run-time edge).
        for node in tree.body:
            if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
                top |= set(map(id, node.body))
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            if id(node) not in top and any(n == "ecs_loco" or n.startswith("ecs_loco.") for n in names):
                found.append(f"{f.name}:{node.lineno}")
    assert not found


@pytest.mark.parametrize("module", ["ecs_loco.core.ik", "ecs_loco.snapshot", "ecs_loco.replay", "ecs_loco.bake"])
def test_a_module_of_the_package_can_be_imported_first_in_a_fresh_interpreter(module):
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
