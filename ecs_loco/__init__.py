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

from importlib import import_module as _import_module

# The facade is loaded on first use: `components` imports `ecs_loco.core`, and
# the facade imports `components`, so importing it eagerly here would be circular.
_LAZY = {
    "Clip": "ecs_loco.core.clip",
    "Ground": "ecs_loco.core.ground",
    "Terrain": "ecs_loco.core.terrain",
    "REFERENCE_CREATURES": "ecs_loco.creatures",
    "BodyPart": "ecs_loco.creatures",
    "CreatureSpec": "ecs_loco.creatures",
    "LimbSpec": "ecs_loco.creatures",
    "reference_creature": "ecs_loco.creatures",
    "METRIC_KEYS": "ecs_loco.metrics",
    "MetricsRecorder": "ecs_loco.metrics",
    "spawn_creature": "ecs_loco.setup",
    "load_gltf": "ecs_loco.gltf",
    "export_gltf": "ecs_loco.gltf",
    "LimbInfo": "ecs_loco.simulation",
    "Pose": "ecs_loco.simulation",
    "Simulation": "ecs_loco.simulation",
}


def __getattr__(name: str):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'ecs_loco' has no attribute {name!r}") from None
    value = getattr(_import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + list(_LAZY))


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
    "Pose",
    "Simulation",
    "Terrain",
    "export_gltf",
    "load_gltf",
    "reference_creature",
    "spawn_creature",
]
