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

The parts: :mod:`components` (esper data), :mod:`systems` (esper processors
and their order), this package (terrain, creature specs, set-up, the
headless :class:`Simulation`, metrics, clip baking, benchmarks) and
:mod:`demo_game` (the pyglet demo).
"""

from ecs_loco.core.clip import Clip
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import REFERENCE_CREATURES, BodyPart, CreatureSpec, LimbSpec, reference_creature
from ecs_loco.metrics import METRIC_KEYS
from ecs_loco.setup import spawn_creature
from ecs_loco.simulation import LimbInfo, Pose, Simulation

__version__ = "0.1.0"

__all__ = [
    "METRIC_KEYS",
    "REFERENCE_CREATURES",
    "BodyPart",
    "Clip",
    "CreatureSpec",
    "LimbInfo",
    "LimbSpec",
    "Pose",
    "Simulation",
    "Terrain",
    "reference_creature",
    "spawn_creature",
]
