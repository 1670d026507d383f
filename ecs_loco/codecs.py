"""Plain-data forms of what a save holds besides the packed columns, and the checks that read them back.

Each ``*_data`` function turns an object into plain data (dicts, lists, strings,
numbers, numpy arrays; see :mod:`ecs_loco.archive`), each ``*_from_data`` builds
the object again from it, checking every field: a bad value raises
``ValueError`` naming where it is (``snapshot.specs[0].limbs[2].rest_joints``)
and what was found. Objects: :class:`~ecs_loco.CreatureSpec` (with its limbs,
body parts, clips by index, and glTF rig), :class:`~ecs_loco.Clip`,
:class:`~ecs_loco.Terrain`, :class:`~ecs_loco.MeshGround`, :class:`~ecs_loco.components.JointLimits` and
the living body's state of an imported creature (:class:`ecs_loco.rig_pose.LivingState`:
springs, head, layered clip, IK weights).

The work is done by topic: the checked reading of plain data
(:mod:`ecs_loco.codecs_checks`), grounds (:mod:`ecs_loco.codecs_ground`),
creature specs with their clips, limits and rigs (:mod:`ecs_loco.codecs_spec`)
and the living body (:mod:`ecs_loco.codecs_living`); this module gathers their
public names.
"""

from __future__ import annotations

from ecs_loco.codecs_checks import Reader, Shape, array, plain, real, text, whole
from ecs_loco.codecs_ground import (
    ground_data,
    ground_from_data,
    mesh_ground_data,
    mesh_ground_from_data,
    terrain_data,
    terrain_from_data,
)
from ecs_loco.codecs_living import living_data, living_from_data
from ecs_loco.codecs_spec import clip_data, clip_from_data, limits_data, limits_from_data, spec_data, spec_from_data

# Shape and the checks (whole, real, text, array, plain) are importable from here too.
__all__ = [
    "Reader",
    "clip_data",
    "clip_from_data",
    "ground_data",
    "ground_from_data",
    "mesh_ground_data",
    "mesh_ground_from_data",
    "limits_data",
    "limits_from_data",
    "living_data",
    "living_from_data",
    "spec_data",
    "spec_from_data",
    "terrain_data",
    "terrain_from_data",
]
