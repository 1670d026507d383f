"""Save games: the whole locomotion state of a Simulation, captured and restored bit for bit.

:func:`capture` gathers, as copies, in plain data (dicts, lists, numbers,
strings and numpy arrays; no objects, no module paths): every component
ecs-loco knows on every entity of the simulation's world (one table per
component type: the entity ids, the packed columns, and the per-entity data
that is not packed, such as a limb's rest chain and links), the world's tick,
clock, seed, random generator state and :class:`~ecs_loco.Tuning`, the centre of
mass Traversability reads before Gait refreshes it, the terrain, the metrics
accumulators, the living bodies of imported rigs (springs, head, look target,
layered clip, IK weights: :mod:`ecs_loco.rig_pose`), and the facade's bookkeeping (creature ids, specs as data,
despawned ids). :func:`restore` checks all of it, then rebuilds the world:
entities are created again in their old order (so rows pack in the same order
and every later tick computes exactly what the uninterrupted run computes),
links are renumbered to the new entity ids, and the creature ids stay what
they were.

:func:`dumps` writes a snapshot as a versioned archive (:mod:`ecs_loco.archive`:
an ``.npz`` of the arrays plus a JSON manifest) and :func:`loads` reads one back;
loading never runs code. A pickle, a damaged or truncated file, a newer version,
an archive of another kind, a value of the wrong dtype or shape, or a
non-finite number where none is allowed raises ``ValueError``, and a
simulation being restored into is left exactly as it was.

Components of other types (a game's own) are not part of the snapshot, nor are
processors added with ``Simulation.add_system``: the processors stay installed,
the game's components are gone after a restore. A simulation whose ground is
neither a :class:`~ecs_loco.Terrain` nor a :class:`~ecs_loco.MeshGround` saves no
terrain (``"terrain": None``); restoring keeps the ground the simulation has,
and ``from_snapshot`` needs one. A mesh ground is saved whole (every mesh's
triangles, face rows, flags, material and transform, and the next mesh id),
and so is what each planted foot stood on (``"riding"``, for feet riding a
moving mesh): a restored simulation has a new ground object, equal to the
saved one; move its meshes through ``sim.terrain``. The climb path's state
(``"climb"``: which bodies climb, the faces under their feet and steps, and
the way each climbing chain's head went, its ``path_`` arrays;
:class:`~ecs_loco.systems.climb_state.ClimbState`) is saved by entity, so a
simulation saved mid-climb continues the climb bit for bit. A save without
the ``path_`` arrays loads; its chains start their paths again. The drawn
joints and those the closing-legs trigger saw the tick before (``"touch"``,
:class:`~ecs_loco.systems.stepping.touch.TouchMemory`) are saved by limb
entity, so a creature whose legs FABRIK solves walks on bit for bit; a save
without them restores joints placed from root, mid and tip, and the trigger
waits two ticks.

The work is done by part: the layout (:mod:`ecs_loco.snapshot_format`),
capturing (:mod:`ecs_loco.snapshot_capture`), reading and checking
(:mod:`ecs_loco.snapshot_read`) and restoring (:mod:`ecs_loco.snapshot_restore`);
this module gathers their public names and archives snapshots.
"""

from __future__ import annotations

from typing import Any

from ecs_loco.archive import pack
from ecs_loco.snapshot_capture import capture
from ecs_loco.snapshot_format import EXTRAS, FORMAT, KNOWN, OPTIONAL_EXTRAS, UNPACKED, VERSION, _check_label, _unpacked
from ecs_loco.snapshot_read import Saved, read
from ecs_loco.snapshot_restore import restore

# EXTRAS, OPTIONAL_EXTRAS and UNPACKED (the layout of the component tables) are importable from here too.
__all__ = ["FORMAT", "KNOWN", "VERSION", "Saved", "capture", "dumps", "loads", "read", "restore"]


def dumps(snapshot: dict[str, Any]) -> bytes:
    """A snapshot as archive bytes (see :mod:`ecs_loco.archive`); equal snapshots give equal bytes.

    Raises ValueError for something that is not a snapshot dict of this
    version, TypeError for a value in it that is not plain data.
    """
    _check_label(snapshot)
    return pack(snapshot, FORMAT, VERSION)


def loads(data: bytes) -> dict[str, Any]:
    """The snapshot dict :func:`dumps` wrote, checked through (see :func:`read`); never runs code.

    Raises TypeError when ``data`` is not bytes, ValueError for anything that
    is not a valid snapshot archive this version reads.
    """
    snap = _unpacked(data)
    read(snap)
    return snap

