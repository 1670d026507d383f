"""ecs-loco: procedural walking for multi-legged creatures in esper games.

Conventions, once for the whole package: right-handed coordinates, +Y up,
metres, seconds; angles in radians inside the code, and in degrees only in
user-facing parameters named ``_deg``. Body frame: +Z forward, +Y up, +X the
creature's left (its right is -X, as in glTF, so imported models need no axis
flip). A heading of θ degrees faces (sin θ, 0, cos θ); a positive ``turn``
turns the creature to its own right. Rotation matrices are numpy ``(3, 3)``
acting on column vectors; quaternions, where used, are (x, y, z, w) like glTF.
Kernels in :mod:`ecs_loco.core` take arrays with a leading batch dimension
(``(..., 3)``) and import neither esper nor pyglet.

The parts: :mod:`ecs_loco.components` (esper data), :mod:`ecs_loco.systems`
(esper processors and their order), this package (terrain, creature specs,
set-up, the headless :class:`Simulation`, its :class:`Tuning`, save games,
metrics, clip baking, benchmarks) and :mod:`demo_game` (the pyglet demo).
"""

# Eager: each import below pulls in only the layers beneath the facade
# (ecs_loco.core, ecs_loco.components, ecs_loco.systems), none of which imports
# this facade, so importing any submodule first (``import ecs_loco.core.ik``)
# runs this file to completion without a cycle.
from ecs_loco.core.clip import Clip
from ecs_loco.core.ground import Ground
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import (
    REFERENCE_CREATURES,
    BodyPart,
    CreatureSpec,
    LimbSpec,
    reference_creature,
)
from ecs_loco.gltf import export_gltf, load_gltf
from ecs_loco.levels import MeshGround
from ecs_loco.metrics import METRIC_KEYS, MetricsRecorder
from ecs_loco.setup import spawn_creature
from ecs_loco.simulation import LimbInfo, Pose, Simulation
from ecs_loco.systems.tuning import Tuning

__version__ = "0.1.0"

__all__ = [
    "METRIC_KEYS",
    "MetricsRecorder",
    "REFERENCE_CREATURES",
    "BodyPart",
    "Clip",
    "CreatureSpec",
    "Ground",
    "LimbInfo",
    "LimbSpec",
    "MeshGround",
    "Pose",
    "Simulation",
    "Terrain",
    "Tuning",
    "export_gltf",
    "load_gltf",
    "reference_creature",
    "spawn_creature",
]
