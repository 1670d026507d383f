"""What a decoded glTF file is made of: the node hierarchy, skins merged into one joint list, meshes, animations.

:func:`ecs_loco.gltf.reader.read_model` fills these; every array is in the
file's own units and axes (glTF: +Y up, +Z the model's front, right-handed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ecs_loco.gltf.nodes import node_depths

__all__ = ["Channel", "GltfModel", "MeshPart"]


@dataclass(slots=True, eq=False)
class MeshPart:
    """One skinned primitive, its joints renumbered into :attr:`GltfModel.joints` order.

    ``positions``, ``normals`` ``(V, 3)`` mesh space; ``uvs`` ``(V, 2)``
    (glTF convention: origin at the image's top-left); ``joints`` ``(V, 4)``
    indices into the model's joint list; ``weights`` ``(V, 4)`` summing to 1;
    ``indices`` ``(I,)`` triangle list; ``image`` ``(H, W, 4)`` uint8 RGBA base
    colour texture (first row = top) or None; ``base_color`` ``(4,)`` factor.
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    indices: np.ndarray
    image: np.ndarray | None
    base_color: np.ndarray


@dataclass(slots=True, eq=False)
class Channel:
    """One animation channel: ``times`` ``(K,)`` and ``values`` ``(K, 3|4)`` for a node's ``path``."""

    node: int
    path: str
    times: np.ndarray
    values: np.ndarray
    interpolation: str


@dataclass(slots=True, eq=False)
class GltfModel:
    """A glTF file decoded: node hierarchy, skins merged into one joint list, meshes, animations.

    ``parent`` ``(N,)`` node parent (-1 for scene roots); ``local`` ``(N, 4, 4)``
    node rest transforms; ``joints`` ``(J,)`` node index of each joint (the union
    of all skins, first appearance first); ``bind`` ``(J, 4, 4)`` each joint's
    bind-pose matrix (the inverse of its inverse bind matrix, model units);
    ``influence`` ``(J,)`` total skin weight each joint carries, plus one for
    every mesh node attached rigidly under it.
    """

    path: str
    names: list[str]
    parent: np.ndarray
    local: np.ndarray
    trs: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]
    joints: np.ndarray
    bind: np.ndarray
    influence: np.ndarray
    meshes: list[MeshPart]
    animations: dict[str, list[Channel]] = field(default_factory=dict)

    def joint_names(self) -> list[str]:
        return [self.names[n] for n in self.joints]

    def joint_parents(self) -> np.ndarray:
        """``(J,)`` index of each joint's nearest ancestor that is also a joint, or -1."""
        joint_of = np.full(len(self.parent), -1, np.int64)
        joint_of[self.joints] = np.arange(len(self.joints))
        # Nearest joint at or above each node, filled roots first so each node looks one step up.
        above = np.full(len(self.parent), -1, np.int64)
        for i in np.argsort(node_depths(self.parent), kind="stable"):
            p = self.parent[i]
            if p >= 0:
                above[i] = joint_of[p] if joint_of[p] >= 0 else above[p]
        return above[self.joints]
