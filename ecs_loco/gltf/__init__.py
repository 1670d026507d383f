"""glTF 2.0 in and out: rigged models become creatures, creatures become rigged models.

:func:`load_gltf` reads a skinned model and finds its body and legs
(:mod:`ecs_loco.gltf.autosetup`); :func:`export_gltf` writes any creature as
a rigged .glb with clips baked from the procedural walk
(:mod:`ecs_loco.gltf.export`). :mod:`ecs_loco.gltf.rig` holds what a
renderer needs and poses it from a solved pose or a clip.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ecs_loco.core.clip import Clip
from ecs_loco.creatures import CreatureSpec
from ecs_loco.gltf.autosetup import build_spec
from ecs_loco.gltf.export import export_gltf as _export
from ecs_loco.gltf.facing import parse_axis
from ecs_loco.gltf.reader import read_model

if TYPE_CHECKING:
    import os
    import pathlib
    from collections.abc import Iterable, Sequence

__all__ = ["export_gltf", "load_gltf"]


def load_gltf(path: str | os.PathLike[str], scale: float = 1.0, body: str | None = None,
              limbs: Sequence[str] | None = None, forward: str | Sequence[float] | None = None) -> CreatureSpec:
    """A :class:`~ecs_loco.CreatureSpec` from a rigged glTF 2.0 file (.gltf or .glb).

    ``scale`` converts the file's units to metres (0.01 for a model in
    centimetres). ``body`` names the body bone and ``limbs`` lists the bones
    where legs start, overriding the automatic set-up; ``forward`` the
    rig's front in the file's axes (``"+z"``, ``"-x"``, ... or a level
    3-vector), overriding the facing set-up finds from the skeleton, names
    and clips. ``spec.rig.setup`` records what set-up decided and why. The spec spawns with
    :meth:`Simulation.spawn`; ``spec.clips`` holds the file's animations as
    keyframe clips by name (for :meth:`Simulation.spawn_animated`) and
    ``spec.rig`` the skeleton, skin and mesh for drawing.

    Raises ValueError naming the file and the problem: missing, not glTF,
    no skin, fewer than four legs (listing the chains seen and the ``limbs=``
    and ``body=`` that would decide it), legs that cannot be paired,
    degenerate bones, a bad ``forward``.
    """
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not math.isfinite(scale) or scale <= 0:
        raise ValueError(f"scale must be a finite number > 0, got {scale!r}")
    if body is not None and not isinstance(body, str):
        raise TypeError(f"body must be a bone name (str), got {body!r}")
    if forward is not None:
        parse_axis(forward)  # refuse a bad axis before reading the file
    return build_spec(read_model(path), float(scale), body, limbs, forward)


def export_gltf(creature: str | CreatureSpec, path: str | os.PathLike[str],
                clips: str | Clip | Iterable[str | Clip] = ("walk", "idle")) -> pathlib.Path:
    """Write ``creature`` (a reference creature name or a CreatureSpec) as a rigged .glb at ``path``.

    See :func:`ecs_loco.gltf.export.export_gltf`.
    """
    return _export(creature, path, clips)
