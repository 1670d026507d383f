"""Record a run's inputs and replay them to the same result.

``rec = sim.record_inputs()`` snapshots the simulation and from then on logs
every call that changes it (spawn, despawn, drive, set_params, set_tuning,
autopilot, clear_autopilot, remove_limb, teleport, push, spawn_animated, step),
in order. :func:`replay` restores the snapshot into a fresh Simulation and
makes the same calls again; since time only advances in fixed ticks and the
only randomness is the world's seeded generator (part of the snapshot), the
replayed world ends bit for bit where the recorded one did. Creatures spawned
during the recording get new ids in the replay; :attr:`Replayed.ids` maps the
recorded ids to them. :func:`dumps` and :func:`loads` turn a recording into
archive bytes and back (:mod:`ecs_loco.recording`); loading never runs code.

What is not recorded: writes a game makes directly to components, and
processors added with ``add_system`` (add the same ones to the replay).
"""

from __future__ import annotations

from dataclasses import dataclass

from ecs_loco.core.terrain import Terrain
from ecs_loco.recording import RECORDED, Recording, dumps, loads
from ecs_loco.simulation import Simulation

__all__ = ["RECORDED", "Recording", "Replayed", "dumps", "loads", "replay"]


@dataclass(eq=False)
class Replayed:
    """The replayed Simulation and the map from recorded creature ids to its ids."""

    sim: Simulation
    ids: dict[int, int]


def replay(recording: Recording | bytes, terrain: Terrain | None = None) -> Replayed:
    """A new Simulation: ``recording.start`` restored and every recorded call made again.

    ``recording`` is a :class:`Recording` or its :func:`dumps` bytes;
    ``terrain`` is needed only when the start snapshot saved none (see
    :meth:`Simulation.from_snapshot`). TypeError for anything else, ValueError
    for bytes that are not a recording.
    """
    if isinstance(recording, (bytes, bytearray, memoryview)):
        recording = loads(recording)
    if not isinstance(recording, Recording):
        raise TypeError(f"recording must be a Recording from Simulation.record_inputs() or its bytes, got {recording!r}")
    sim = Simulation.from_snapshot(recording.start, terrain=terrain)
    ids = {cid: cid for cid in list(sim._creatures) + list(sim._animated)}

    def mapped(v):
        return ids.get(v, v) if isinstance(v, int) and not isinstance(v, bool) else v

    for name, args, kwargs, result in recording.events:
        if name not in RECORDED:
            raise ValueError(f"recording holds an unknown call {name!r}")
        if name not in ("spawn", "spawn_animated", "step", "set_tuning"):
            args = (mapped(args[0]),) + tuple(args[1:])
        out = getattr(sim, name)(*args, **kwargs)
        if name in ("spawn", "spawn_animated"):
            ids[result] = out
    return Replayed(sim, ids)
