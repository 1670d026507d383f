"""Colliders follow the drawn pose: a box on the body, a capsule on every limb segment, none at all."""

from __future__ import annotations

import numpy as np
import pytest

import ecs_loco
from ecs_loco.components import Colliders
from ecs_loco import Simulation, Terrain
from ecs_loco.systems.colliders import COLLIDER_PRIORITY, ColliderUpdate
from tests import rigs


def _sim():
    sim = Simulation(Terrain.flat(40.0))
    sim.add_system(ColliderUpdate(sim.world), COLLIDER_PRIORITY)
    return sim


def test_capsules_sit_on_every_limb_segment_of_a_walking_creature():
    sim = _sim()
    spider = sim.spawn("spider")
    crab = sim.spawn("alien_crab", x=6.0)
    caps = Colliders.for_spec(sim.spec(spider), "capsules")
    box = Colliders.for_spec(sim.spec(crab), "box")
    sim.add_component(spider, caps)
    sim.add_component(crab, box)
    sim.drive(spider, forward=1.0)
    for _ in range(3):
        sim.run(0.5)
        pose = sim.pose(spider)
        a = np.concatenate([j[:-1] for j in pose.joints])
        b = np.concatenate([j[1:] for j in pose.joints])
        np.testing.assert_allclose(caps.capsule_a, a, atol=1e-12)
        np.testing.assert_allclose(caps.capsule_b, b, atol=1e-12)
    lengths = np.concatenate([l.bone_lengths for l in sim.spec(spider).limbs])
    np.testing.assert_allclose(caps.capsule_radius, lengths / 8.0)
    assert len(caps.capsule_a) == 8 * 3
    # The box rides on the crab's body: centre in body frame moved by the body transform.
    p = sim.pose(crab)
    np.testing.assert_allclose(box.box_position, p.body_position + p.body_rotation @ box.box_center, atol=1e-12)
    np.testing.assert_allclose(box.box_rotation, p.body_rotation, atol=1e-12)
    assert len(box.capsule_a) == 0


@pytest.mark.slow
def test_colliders_follow_a_keyframe_creature_and_a_loaded_model(tmp_path):
    sim = _sim()
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "quad.glb", rigs.quadruped(bones=4)))
    walker = sim.spawn(spec)
    baseline = sim.spawn_animated("mech_spider", "walk", x=8.0)
    c_walker = Colliders.for_spec(spec, "capsules")
    c_base = Colliders.for_spec(sim.spec(baseline), "capsules")
    sim.add_component(walker, c_walker)
    sim.add_component(baseline, c_base)
    sim.run(1.0)
    joints = sim.animated_pose(baseline)["joints"]
    np.testing.assert_allclose(c_base.capsule_a, joints[:, :-1].reshape(-1, 3), atol=1e-12)
    np.testing.assert_allclose(c_base.capsule_b, joints[:, 1:].reshape(-1, 3), atol=1e-12)
    assert len(c_walker.capsule_a) == 4 * 4
    pose = sim.pose(walker)
    np.testing.assert_allclose(c_walker.capsule_b[-1], pose.joints[-1][-1], atol=1e-12)
    # Switching mode is picked up on the next tick.
    c_base.mode = "none"
    sim.step(1)
    assert len(c_base.capsule_a) == 0


def test_a_bad_collider_mode_or_box_is_refused():
    with pytest.raises(ValueError, match="Colliders.mode must be one of none, box, capsules"):
        Colliders("spheres")
    with pytest.raises(ValueError, match="box_half must be > 0"):
        Colliders("box", box_half=(1.0, 0.0, 1.0))
