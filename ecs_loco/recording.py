"""A recording: a start snapshot and the calls made after it, and its archive form.

:meth:`Simulation.record_inputs <ecs_loco.Simulation.record_inputs>` makes a
:class:`Recording`; :func:`ecs_loco.replay.replay` plays one back. :func:`dumps`
writes one as a versioned archive (the start snapshot and the calls, as plain
data; :mod:`ecs_loco.archive`) and :func:`loads` reads it back without running
code, refusing with ``ValueError`` anything that is not such an archive (a
pickle, a damaged file, a newer version, a call that is not recorded, a
creature spec that does not check).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ecs_loco.archive import pack, unpack
from ecs_loco.codecs import (
    Reader,
    array,
    clip_data,
    clip_from_data,
    plain,
    spec_data,
    spec_from_data,
    text,
)
from ecs_loco.core.clip import Clip
from ecs_loco.creatures import CreatureSpec
from ecs_loco.snapshot import read as read_snapshot

__all__ = ["FORMAT", "RECORDED", "VERSION", "Recording", "dumps", "loads"]

#: The Simulation calls a recording logs (every one that changes the world).
RECORDED = ("spawn", "despawn", "drive", "set_params", "set_tuning", "autopilot", "clear_autopilot", "remove_limb",
            "teleport", "push", "spawn_animated", "step", "look_at", "layer_clip", "set_ik_weight")

#: The ``format`` of a recording archive's manifest.
FORMAT = "ecs-loco recording"
#: Bumped when the layout of a recording archive changes; :func:`loads` refuses newer ones.
VERSION = 1

#: Calls whose first argument names a creature to spawn: a reference creature name or a spec.
_SPAWNS = ("spawn", "spawn_animated")


@dataclass(eq=False)
class Recording:
    """A start snapshot and the calls made after it: ``(name, args, kwargs, result)``."""

    start: dict
    events: list[tuple[str, tuple, dict, Any]] = field(default_factory=list)

    @property
    def ticks(self) -> int:
        """Ticks advanced during the recording."""
        return sum(args[0] for name, args, _, _ in self.events if name == "step")


def dumps(recording: Recording) -> bytes:
    """A recording as archive bytes.

    TypeError for something that is not a :class:`Recording`, or one holding
    a value an archive cannot (a ``RigAnimation`` given to ``layer_clip``:
    give the rig's own clips by name to record them).
    """
    if not isinstance(recording, Recording):
        raise TypeError(f"recording must be a Recording from Simulation.record_inputs(), got {type(recording).__name__}")
    specs: list[dict] = []
    index: dict[int, int] = {}
    clips: list[Clip] = []
    clip_index: dict[int, int] = {}

    def clip_ref(c: Clip) -> int:
        if id(c) not in clip_index:
            clip_index[id(c)] = len(clips)
            clips.append(c)
        return clip_index[id(c)]

    def value(v: Any) -> Any:
        if isinstance(v, CreatureSpec):
            if id(v) not in index:
                index[id(v)] = len(specs)
                specs.append(spec_data(v, clip_ref))
            return {"spec": index[id(v)]}
        if isinstance(v, tuple):
            return [value(x) for x in v]
        if isinstance(v, dict):
            return {str(k): value(x) for k, x in v.items()}
        if isinstance(v, np.ndarray):
            return np.array(v)
        return plain(v)

    events = [{"call": name, "args": [value(a) for a in args], "kwargs": value(kwargs), "result": value(result)}
              for name, args, kwargs, result in recording.events]
    tree = {"start": recording.start, "specs": specs, "clips": [clip_data(c) for c in clips], "events": events}
    return pack(tree, FORMAT, VERSION)


def loads(data: bytes) -> Recording:
    """The :class:`Recording` :func:`dumps` wrote, checked through; never runs code.

    Raises TypeError when ``data`` is not bytes, ValueError for anything that
    is not a valid recording archive this version reads.
    """
    tree = unpack(data, FORMAT, VERSION)["data"]
    r = Reader(tree, "recording", ("start", "specs", "clips", "events"))
    start = r.get("start")
    read_snapshot(start)
    clips = [clip_from_data(c, f"recording.clips[{i}]") for i, c in enumerate(r.items("clips"))]
    specs = [spec_from_data(s, f"recording.specs[{i}]", clips) for i, s in enumerate(r.items("specs"))]
    events = []
    for i, ed in enumerate(r.items("events")):
        e = Reader(ed, f"recording.events[{i}]", ("call", "args", "kwargs", "result"))
        name = e.text("call", RECORDED)
        args = [_value(a, f"{e.at('args')}[{k}]", specs) for k, a in enumerate(e.items("args"))]
        if name in _SPAWNS and args and isinstance(args[0], dict):
            args[0] = _spec_ref(args[0], e.at("args"), specs)
        kwargs = _value(e.sub("kwargs").d, e.at("kwargs"), specs)
        events.append((name, tuple(args), kwargs, _value(e.get("result"), e.at("result"), specs)))
    return Recording(start, events)


def _spec_ref(d: dict, where: str, specs: list[CreatureSpec]) -> CreatureSpec:
    r = Reader(d, where, ("spec",))
    return specs[r.integer("spec", 0, len(specs) - 1)]


def _value(v: Any, where: str, specs: list[CreatureSpec]) -> Any:
    if isinstance(v, np.ndarray):
        return array(v, where, "biuf", (None,) * v.ndim, finite=True) if v.dtype.kind == "f" else np.array(v)
    if isinstance(v, list):
        return tuple(_value(x, f"{where}[{i}]", specs) for i, x in enumerate(v))
    if isinstance(v, dict):
        return {k: _value(x, f"{where}.{k}", specs) for k, x in v.items()}
    if v is None or isinstance(v, (bool, int, float)):
        return v
    return text(v, where)
