"""What a snapshot holds and how it is laid out: the label, the component tables, the ragged arrays.

Shared by :mod:`ecs_loco.snapshot_capture` (which writes this layout),
:mod:`ecs_loco.snapshot_read` (which checks it) and :mod:`ecs_loco.snapshot`
(which archives it); the public names are importable from
:mod:`ecs_loco.snapshot`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.archive import unpack
from ecs_loco.codecs import Reader
from ecs_loco.components import (
    Autopilot,
    AwarenessCircle,
    Body,
    Follow,
    JointLimits,
    KeyframeAnimation,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.systems.chain_path import ChainPaths
from ecs_loco.systems.climb_state import ClimbState

#: The ``format`` of a snapshot dict and of its archive's manifest.
FORMAT = "ecs-loco snapshot"
#: Bumped when the layout of a snapshot changes; :func:`loads` refuses newer ones.
VERSION = 2

#: The component types a snapshot holds, in the order their tables are saved.
KNOWN = (Body, Transform, Motion, MovementIntent, Weight, AwarenessCircle, Limb, TipConstraint, Target, Follow,
         Autopilot, KeyframeAnimation, JointLimits)
_BY_NAME = {c.__name__: c for c in KNOWN}

#: Per-entity attributes of packed components that are not packed columns, saved beside the columns.
EXTRAS = {
    Body: ("starting_pattern",),
    Limb: ("body", "opposite", "neighbours", "name", "side", "solver", "rest_joints", "bone_radii"),
    Autopilot: ("waypoints",),
    KeyframeAnimation: ("clip", "pose"),
}
#: Extras a save may lack (an older save, from before they were saved, gets their defaults).
OPTIONAL_EXTRAS = {Limb: ("bone_radii",)}
#: Attributes of the unpacked components, saved as their table's columns.
UNPACKED = {Follow: ("leader", "spacing"), JointLimits: ("hinge_min_deg", "hinge_max_deg", "cone_deg")}

_TOP = ("format", "version", "dt", "seed", "tick", "rng", "tuning", "terrain", "entities", "components", "com",
        "landed", "lifted", "specs", "clips", "creatures", "animated", "gone", "metrics", "record_metrics",
        "autopilot")
#: Top-level keys a snapshot may lack (one from before they were saved).
_OPTIONAL_TOP = ("living", "riding", "climb", "touch")
_CLIMB = ("bodies", "limbs", *ClimbState.BODY_FIELDS, *ClimbState.LIMB_FIELDS)
_TOUCH = ("limbs", "tick", "since", "seen", "now")
_PATHS = tuple(f"path_{k}" for k in ChainPaths.FIELDS)
_RIDING = ("rows", "mesh", "local", "tips", "air")
_RIDING_AIR = ("rows", "mesh", "local", "destination")


def _ragged(parts: list[np.ndarray], empty: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Arrays of one rank but varying shapes as one flat ``values`` array and each one's ``shapes``."""
    shapes = np.array([p.shape for p in parts], np.int64).reshape(len(parts), len(empty))
    values = np.concatenate([p.reshape(-1) for p in parts]) if parts else np.zeros(0)
    return {"shapes": shapes, "values": np.asarray(values, np.float64)}


def _unragged(r: Reader, key: str, n: int, fixed: tuple[int | None, ...]) -> list[np.ndarray]:
    """The arrays :func:`_ragged` flattened, each checked against ``fixed`` (None: any size) and finite."""
    g = r.sub(key, ("shapes", "values"))
    shapes = g.array("shapes", "iu", (n, len(fixed))).astype(np.int64)
    if np.any(shapes < 0) or any(f is not None and np.any(shapes[:, k] != f) for k, f in enumerate(fixed)):
        raise ValueError(f"{g.at('shapes')} must be non-negative with the fixed sizes {fixed}")
    sizes = np.prod(shapes, axis=1)
    values = g.array("values", "f", (int(sizes.sum()),))
    ends = np.cumsum(sizes)
    return [values[e - k: e].reshape(tuple(sh)) for e, k, sh in zip(ends.tolist(), sizes.tolist(), shapes.tolist())]


def _unpacked(data: Any) -> dict[str, Any]:
    out = unpack(data, FORMAT, VERSION)
    snap = out["data"]
    if snap.get("version") != out["version"] or snap.get("format") != FORMAT:
        raise ValueError("not an ecs-loco snapshot archive: its manifest and its data disagree on format or version")
    return snap


def _check_label(snapshot: Any) -> None:
    if not isinstance(snapshot, dict):
        raise ValueError(f"snapshot must be a dict from Simulation.snapshot() or its bytes, got "
                         f"{type(snapshot).__name__}")
    v = snapshot.get("version")
    if snapshot.get("format") != FORMAT or v != VERSION:
        raise ValueError(f"snapshot must be a dict from Simulation.snapshot() (format {FORMAT!r}, version "
                         f"{VERSION}), got format {snapshot.get('format')!r}, version {v!r}")

