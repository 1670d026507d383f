"""The joints of a model in metres, with what set-up asks about them.

:class:`Skeleton` holds every joint of the file's skins in the file's own
axes (glTF: +Y up) scaled to metres, their bind rotations, which joints carry
skin weight, which are control bones, the skinned vertices each joint moves,
and, for rigs whose bones point along their local +Y (Blender's convention),
where each leaf bone's tail lies. :meth:`Skeleton.turned` re-expresses it in
another frame (the body frame once set-up knows where the front is).
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.gltf.reader import GltfModel
from ecs_loco.gltf.tuning import SETUP_TUNING, SetupTuning

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["HELPER_WORDS", "Skeleton", "name_words"]

#: Name words of control bones: IK targets, poles, controllers, Rigify's mechanism and widget bones.
HELPER_WORDS = frozenset({"ik", "ikt", "pole", "target", "tgt", "ctrl", "control", "controller", "mch", "wgt", "org",
                          "handle", "locator", "goal", "hint", "helper", "null", "nub", "end"})
#: Words that name a helper only on a joint that carries no weight (a weighted root is a real bone).
WEIGHTLESS_WORDS = frozenset({"root", "offset", "armature", "origin", "master", "world", "motion", "rig", "scene"})
#: Name words of the weightless nub bones exporters add at the tail of a leaf bone.
NUB_WORDS = frozenset({"end", "nub", "tip", "top", "leaf"})


def name_words(name: str) -> list[str]:
    """Lower-case words of a bone name: split at separators, camel case and digits (``mixamorig:LeftUpLeg``
    gives ``mixamorig, left, up, leg``; ``leg1_coxa.L`` gives ``leg, 1, coxa, l``)."""
    spaced = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    spaced = re.sub(r"([A-Z]+)([A-Z][a-z])", r"\1 \2", spaced)
    return [w.lower() for w in re.findall(r"[A-Za-z]+|\d+", spaced)]


class Skeleton:
    """Joints ``(J,)`` of ``model`` in metres: ``pos`` ``(J, 3)``, ``rot`` ``(J, 3, 3)`` bind rotations.

    ``weighted`` ``(J,)`` carries skin weight; ``helper`` ``(J,)`` a control
    bone left out of every limb (with ``helper_reason``); ``use`` weighted and
    not a helper; ``points`` the skinned vertices each joint moves most
    ``(V_j, 3)``; ``tail`` ``(J, 3)`` where each bone ends (its child, or for a
    leaf of a +Y-bone rig the far end of its vertices along +Y; else the
    joint itself); ``tuning`` the :class:`~ecs_loco.gltf.tuning.SetupTuning` set-up runs with.
    """

    def __init__(self, model: GltfModel, scale: float, tuning: SetupTuning = SETUP_TUNING) -> None:
        self.model = model
        self.tuning = tuning
        self.scale = scale
        self.names = model.joint_names()
        self.parent = model.joint_parents()
        self.pos = model.bind[:, :3, 3] * scale
        rot = model.bind[:, :3, :3]
        self.rot = rot / np.maximum(np.linalg.norm(rot, axis=1, keepdims=True), 1e-12)
        n = len(self.names)
        self.children: list[list[int]] = [[] for _ in range(n)]
        for j, p in enumerate(self.parent):
            if p >= 0:
                self.children[p].append(j)
        w = model.influence
        self.weighted = w > tuning.weight_share * max(float(w.max(initial=0.0)), 1e-12)
        self.helper = np.zeros(n, bool)
        self.helper_reason: dict[int, str] = {}
        for j, name in enumerate(self.names):
            words = set(name_words(name))
            hit = sorted(words & HELPER_WORDS)
            if hit:
                self.helper[j] = True
                self.helper_reason[j] = f"named as a control bone ({hit[0]!r})"
            elif not self.weighted[j]:
                self.helper[j] = True
                loose = sorted(words & WEIGHTLESS_WORDS)
                self.helper_reason[j] = f"no skin weight{f' ({loose[0]!r})' if loose else ''}"
        self.use = self.weighted & ~self.helper
        self.points = [np.zeros((0, 3)) for _ in range(n)]
        for m in model.meshes:
            main = m.joints[np.arange(len(m.joints)), np.argmax(m.weights, axis=1)]
            for j in np.unique(main):
                self.points[j] = np.vstack([self.points[j], m.positions[main == j] * scale])
        self.along_y = self._bones_along_y()
        self._order = self._post_order()
        self.heavy_below = np.zeros(n, bool)
        for j in self._order:
            self.heavy_below[j] = any(self.use[c] or self.heavy_below[c] for c in self.children[j])
        self.tail = self.pos.copy()
        for j in range(n):
            if self.use[j] and not self.heavy_below[j]:
                self.tail[j] = self._leaf_tail(j)

    def _leaf_tail(self, j: int) -> np.ndarray:
        """Where leaf bone ``j`` ends: an end nub under it, or (+Y bones) the far end of its vertices along +Y."""
        y = self.rot[j][:, 1]
        nubs = []
        for c in self.children[j]:
            d = self.pos[c] - self.pos[j]
            length = float(np.linalg.norm(d))
            if self.children[c] or length <= 1e-9:
                continue
            named = bool(set(name_words(self.names[c])) & NUB_WORDS)
            if named or (self.along_y and float(d @ y) / length > self.tuning.along_y_cos):
                nubs.append((length, c))
        if nubs:
            return self.pos[max(nubs)[1]].copy()
        if self.along_y and len(self.points[j]):
            reach = float(((self.points[j] - self.pos[j]) @ y).max())
            if reach > 0:
                return self.pos[j] + y * reach
        return self.pos[j].copy()

    def _bones_along_y(self) -> bool:
        hits = total = 0
        for j, kids in enumerate(self.children):
            if len(kids) != 1:
                continue
            d = self.pos[kids[0]] - self.pos[j]
            length = np.linalg.norm(d)
            if length <= 1e-9:
                continue
            total += 1
            hits += float(d @ self.rot[j][:, 1]) / length > self.tuning.along_y_cos
        return total > 0 and hits >= self.tuning.along_y_share * total

    def _post_order(self) -> list[int]:
        out, stack = [], [(j, False) for j in range(len(self.names)) if self.parent[j] < 0]
        while stack:
            j, seen = stack.pop()
            if seen:
                out.append(j)
            else:
                stack.append((j, True))
                stack.extend((c, False) for c in self.children[j])
        return out

    def turned(self, R: np.ndarray) -> Skeleton:
        """A copy with positions, rotations, vertices and tails turned by ``R`` ``(3, 3)`` (file to body frame)."""
        out = object.__new__(Skeleton)
        out.__dict__.update(self.__dict__)
        out.pos = self.pos @ R.T
        out.tail = self.tail @ R.T
        out.rot = R @ self.rot
        out.points = [p @ R.T for p in self.points]
        return out

    # ------------------------------------------------------------------ relations

    def leaves_under(self, j: int) -> list[int]:
        out, stack = [], [j]
        while stack:
            k = stack.pop()
            if self.use[k] and not self.heavy_below[k]:
                out.append(k)
            stack.extend(self.children[k])
        return out

    def leaves(self) -> list[int]:
        return [j for j in range(len(self.names)) if self.use[j] and not self.heavy_below[j]]

    def branches(self, j: int) -> list[int]:
        """Children of ``j`` that lead to weighted, non-control joints."""
        return [c for c in self.children[j] if self.use[c] or self.heavy_below[c]]

    def ancestors(self, j: int) -> list[int]:
        out, p = [], self.parent[j]
        while p >= 0:
            out.append(int(p))
            p = self.parent[p]
        return out

    def common_ancestor(self, joints: Sequence[int]) -> int:
        """The deepest joint above every one of ``joints``, or -1 if they hang from different roots."""
        paths = [self.ancestors(j)[::-1] for j in joints]
        common = -1
        for level in zip(*paths):
            if len(set(level)) != 1:
                break
            common = level[0]
        return common

    def find(self, name: str, what: str, where: str) -> int:
        """Index of joint ``name``; ValueError naming ``what`` and suggesting near names otherwise."""
        if name in self.names:
            return self.names.index(name)
        near = [n for n in self.names if name.lower() in n.lower()]
        hint = f"; did you mean {', '.join(near[:5])}?" if near else f"; joints: {', '.join(self.names[:40])}"
        raise ValueError(f"{where}: {what} {name!r} is not a joint of the skin{hint}")

    def chain_points(self, chain: Sequence[int]) -> np.ndarray:
        """``(k, 3)`` the joints of ``chain`` and, where its last bone has a tail of its own, that tail."""
        pts = self.pos[list(chain)]
        last = chain[-1]
        if np.linalg.norm(self.tail[last] - self.pos[last]) > 1e-9:
            pts = np.vstack([pts, self.tail[last]])
        return pts

    def lowest(self, mask: np.ndarray | None = None) -> float:
        """Height of the lowest joint, tail or skinned vertex of the joints in ``mask`` (default: all in use)."""
        mask = self.use if mask is None else mask
        ys = [self.pos[mask, 1], self.tail[mask, 1]] + [self.points[j][:, 1] for j in np.flatnonzero(mask)]
        ys = [y for y in ys if len(y)]
        return float(min(y.min() for y in ys)) if ys else 0.0
