"""Which way a rig faces: its forward and left from the skeleton, its names and its animation.

glTF fixes +Y up; it does not fix the front. The body's mirror plane
(:func:`ecs_loco.gltf.legs.mirror_plane`) gives the forward axis up to its
sign: it lies in the plane, level. Each kind of evidence then votes for a
sign, weighted by how much it can be trusted:

- a walk clip: the body moving along the axis, or, for a clip that walks in
  place, planted feet sliding back along it (weights ``SetupTuning.vote_*``);
- bones named as a head (head, jaw, fang, pincer, antenna, ...) lie ahead of
  the body, a tail or abdomen behind;
- legs named by position (front/fore, back/hind/rear; arm and hand for a
  quadruped's fore legs) lie ahead of or behind each other;
- side names (``.L``/``.R``, ``Left``/``Right``, ...): left lies where the
  forward turned toward it says; weakest, since artists name sides as seen
  from either end;
- with no evidence at all, glTF's own +Z front.

The result is a :class:`Facing` with the reasons it was chosen; the caller's
``forward=`` wins over all of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.gltf.legs import Candidate, MirrorPlane
from ecs_loco.gltf.reader import sample_locals, world_matrices
from ecs_loco.gltf.skeleton import Skeleton, name_words

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["AXES", "Facing", "decide_facing", "parse_axis"]

AXES = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}

HEAD_WORDS = frozenset({"head", "skull", "jaw", "mouth", "fang", "fangs", "pincer", "pincers", "chelicera",
                        "chelicerae", "mandible", "neck", "eye", "eyes", "antenna", "antennae", "beak", "snout",
                        "nose", "face", "pedipalp", "palp", "claw", "chin", "ear", "ears"})
TAIL_WORDS = frozenset({"tail", "abdomen", "opisthosoma", "spinneret", "stinger", "sting", "butt", "rump"})
FRONT_WORDS = frozenset({"front", "fore", "anterior", "fwd", "forward", "arm", "forearm", "hand", "shoulder",
                         "wrist", "elbow", "clavicle"})
BACK_WORDS = frozenset({"back", "hind", "rear", "posterior", "thigh", "upleg", "hip", "shin", "calf"})



@dataclass
class Facing:
    """Body frame in file axes: ``forward``, ``left``, ``up`` unit vectors ``(3,)``; ``R`` ``(3, 3)`` rows
    (left, up, forward) turns file vectors into the body frame; ``reasons`` what decided it."""

    forward: np.ndarray
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    reasons: list[str] = field(default_factory=list)

    @property
    def left(self) -> np.ndarray:
        return np.cross(self.up, self.forward)

    @property
    def R(self) -> np.ndarray:
        return np.array([self.left, self.up, self.forward])

    def axis_name(self) -> str:
        return _axis_name(self.forward)


def _axis_name(v: np.ndarray) -> str:
    for name, a in AXES.items():
        if float(np.dot(v, a)) > 0.999:
            return name
    return f"({v[0]:.3f}, {v[1]:.3f}, {v[2]:.3f})"


def parse_axis(forward: str | Sequence[float]) -> np.ndarray:
    """A level unit vector from ``"+x"``, ``"-x"``, ``"+z"``, ``"-z"`` or a 3-sequence; ValueError otherwise."""
    if isinstance(forward, str):
        key = forward.strip().lower()
        key = key if key[:1] in "+-" else "+" + key
        if key not in AXES:
            raise ValueError(f"forward must be one of {', '.join(AXES)} or a level 3-vector, got {forward!r}")
        return np.array(AXES[key])
    try:
        v = np.asarray(forward, np.float64).reshape(3)
    except (TypeError, ValueError):
        raise ValueError(f"forward must be one of {', '.join(AXES)} or a level 3-vector, got {forward!r}") from None
    v = v.copy()
    v[1] = 0.0
    n = float(np.linalg.norm(v))
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"forward must be a finite vector off the vertical, got {forward!r}")
    return v / n


def decide_facing(sk: Skeleton, legs: list[Candidate], plane: MirrorPlane,
                  forward: str | Sequence[float] | None = None) -> Facing:
    """The rig's :class:`Facing` from the evidence in the module docstring (``forward`` overrides it)."""
    up = np.array([0.0, 1.0, 0.0])
    if forward is not None:
        f = parse_axis(forward)
        return Facing(f, up, [f"forward {_axis_name(f)}: given by the caller (forward=)"])
    axis = np.cross(plane.normal, up)
    axis /= max(np.linalg.norm(axis), 1e-12)
    # Prefer the sign that points along a positive file axis, so the reasons read naturally.
    if axis[np.argmax(np.abs(axis))] < 0:
        axis = -axis
    votes: list[tuple[float, str]] = []
    body = sk.pos[sk.use].mean(axis=0)
    size = max(float(np.ptp(sk.pos[sk.use], axis=0).max()), 1e-9)
    votes += _clip_votes(sk, legs, axis, size)
    for kind, words, sign in (("head", HEAD_WORDS, 1.0), ("tail", TAIL_WORDS, -1.0)):
        js = [j for j in np.flatnonzero(sk.use) if set(name_words(sk.names[j])) & words]
        if js:
            lead = float((sk.pos[js].mean(axis=0) - body) @ axis)
            if abs(lead) > 0.05 * size:
                names = ", ".join(sk.names[j] for j in js[:3])
                votes.append((sign * np.sign(lead) * getattr(sk.tuning, f"vote_{kind}"),
                              f"bones named as a {kind} ({names}) lie toward {_axis_name(axis * np.sign(lead))} "
                              f"of the body"))
    front = [c for c in legs if set(name_words(sk.names[c.joints[0]])) & FRONT_WORDS]
    back = [c for c in legs if set(name_words(sk.names[c.joints[0]])) & BACK_WORDS]
    # Arm words name only the fore legs of a quadruped: the other legs are then its hind legs.
    if front and not back:
        back = [c for c in legs if c not in front]
    elif back and not front:
        front = [c for c in legs if c not in back]
    if front and back and len(front) + len(back) <= len(legs):
        d = float(np.mean([c.points[0] @ axis for c in front]) - np.mean([c.points[0] @ axis for c in back]))
        if abs(d) > 0.02 * size:
            votes.append((np.sign(d) * sk.tuning.vote_position,
                          f"legs named front ({front[0].name}) lie along {_axis_name(axis * np.sign(d))} of those "
                          f"named back ({back[0].name})"))
    named = [(c, 1.0 if c.named_side == "left" else -1.0) for c in legs if c.named_side]
    if named:
        # Left = up x forward: a left leg on the +normal side means forward = normal x up = axis.
        score = float(np.mean([s * np.sign(plane.signed(c.points[0])) for c, s in named]))
        lean = score * float(np.dot(np.cross(plane.normal, up), axis))
        if abs(lean) > 0.5:
            votes.append((np.sign(lean) * sk.tuning.vote_sides,
                          f"side names ({named[0][0].name}, ...) put the left legs where forward "
                          f"{_axis_name(axis * np.sign(lean))} has them"))
    if not votes:
        lean = 1.0 if float(axis @ np.array([0.0, 0.0, 1.0])) >= 0 else -1.0
        if abs(axis[2]) < 1e-6:
            lean = 1.0 if axis[0] > 0 else -1.0
        votes.append((lean * sk.tuning.vote_default, "no evidence of a front: glTF's convention (+Z, else +X)"))
    total = sum(v for v, _ in votes)
    sign = 1.0 if total >= 0 else -1.0
    f = axis * sign
    reasons = [f"forward {_axis_name(f)} (level, in the body's mirror plane, fit {plane.error:.2%} of its size)"]
    for v, why in votes:
        reasons.append(f"  {'for' if np.sign(v) == sign else 'against'} ({abs(v):g}): {why}")
    return Facing(f, up, reasons)


def _clip_votes(sk: Skeleton, legs: list[Candidate], axis: np.ndarray, size: float) -> list[tuple[float, str]]:
    """Votes from the file's animations: root motion along ``axis``, or planted feet sliding back along it."""
    model = sk.model
    out = []
    scale = sk.scale
    ends = [c.joints[-1] for c in legs]
    tops = [j for j in range(len(sk.names)) if sk.parent[j] < 0]
    for name, channels in model.animations.items():
        end = max((float(ch.times.max()) for ch in channels if len(ch.times)), default=0.0)
        if not end > 0 or not np.isfinite(end):
            continue
        times = np.linspace(0.0, end, max(3, int(end * sk.tuning.facing_clip_rate) + 1))
        W = world_matrices(model, sample_locals(model, channels, times))[:, model.joints]
        if not np.all(np.isfinite(W)):
            continue
        P = W[..., :3, 3] * scale
        moved = float((P[-1, tops] - P[0, tops]).mean(axis=0) @ axis)
        if abs(moved) > sk.tuning.clip_motion * size:
            out.append((np.sign(moved) * sk.tuning.vote_clip,
                        f"clip {name!r} moves the body along {_axis_name(axis * np.sign(moved))}"))
            continue
        if not ends:
            continue
        feet = P[:, ends]
        y = feet[..., 1]
        low = y <= y.min(axis=0, keepdims=True) + 0.2 * np.maximum(np.ptp(y, axis=0, keepdims=True), 1e-9)
        v = np.gradient(feet @ axis, times, axis=0)
        if low.sum() < 3 or np.ptp(y) < 1e-6:
            continue
        slide = float(np.mean(v[low]))
        if abs(slide) * end > sk.tuning.clip_motion * size:
            out.append((-np.sign(slide) * sk.tuning.vote_clip,
                        f"clip {name!r} walks in place, its planted feet sliding along "
                        f"{_axis_name(axis * np.sign(slide))}"))
    return out
