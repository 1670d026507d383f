"""Which chains of a skeleton are legs, from several kinds of evidence.

Candidates are the chains that end in a leaf: walking up from each leaf, a
chain stops at the first joint where the skeleton branches (the joint it
hangs from); toes under one paw collapse into the paw, and a lone foot bone
parented elsewhere (an IK rig) joins the chain whose knee it lies under.
Control bones (:class:`~ecs_loco.gltf.skeleton.Skeleton` ``helper``) never
count. The body's mirror plane is the vertical plane that maps the skeleton
onto itself best (:func:`mirror_plane`). A leg then is a chain of at least two
bones that starts off that plane, is long (compared with the longest such
chain) and ends among the lowest tips of the rig: tails and necks lie on the
plane, fangs and pincers are short, arms and antennae end high. This works
whatever the bind pose: legs spread flat or raised still end level with
each other. Side names (:func:`side_from_name`) are read for the report and
for the facing, never to pick legs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.gltf.skeleton import Skeleton, name_words

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["Candidate", "MirrorPlane", "candidate_chains", "describe", "manual_chains", "mirror_plane",
           "select_legs", "side_from_name"]


_LEFT = {"l", "left", "lft", "links", "gauche", "izq", "izquierda"}
_RIGHT = {"r", "right", "rgt", "rt", "rechts", "droite", "der", "derecha"}


def side_from_name(name: str) -> str | None:
    """``"left"``, ``"right"`` or None from the side words of a bone name.

    Reads ``.L``/``.R``, ``_l``/``_r``, ``L_``/``R_``, ``Left``/``Right`` in
    any case and position, Mixamo's ``mixamorig:LeftUpLeg``, ``LeftLeg``.
    A lone letter counts only as a word of its own at either end of the name,
    or followed by nothing but numbers (``leg_l_01``, ``leg_r3``), so ``Lower``
    and ``Ring`` say nothing; a name with both sides says nothing either.
    """
    words = name_words(name)
    if not words:
        return None
    found = set()
    for k, w in enumerate(words):
        if w in ("l", "r"):
            # A single letter is a side only as a separate token at an end, or before digits at the end.
            if k in (0, len(words) - 1) or all(x.isdigit() for x in words[k + 1 :]):
                found.add("left" if w == "l" else "right")
        elif w in _LEFT:
            found.add("left")
        elif w in _RIGHT:
            found.add("right")
    return found.pop() if len(found) == 1 else None


@dataclass
class Candidate:
    """A chain seen by set-up: ``joints`` root first, ``points`` ``(k, 3)`` joints and tail (metres).

    ``verdict`` says why it is or is not a leg; ``side`` the side its name says (or None).
    """

    joints: list[int]
    points: np.ndarray
    name: str
    named_side: str | None = None
    offset: float = 0.0
    length: float = 0.0
    on_plane: bool = False
    leg: bool = False
    verdict: str = ""

    @property
    def bones(self) -> int:
        return len(self.points) - 1

    @property
    def tip(self) -> np.ndarray:
        return self.points[-1]


def candidate_chains(sk: Skeleton) -> list[Candidate]:
    """Every chain ending in a leaf (see the module), root first, in joint order of their leaves."""
    ground = sk.lowest()
    height = max(float(sk.pos[sk.use, 1].max(initial=ground)) - ground, 1e-9)
    walked = []
    for leaf in sk.leaves():
        walked.append(_walk_up(sk, leaf, ground, height))
    chains, lone, seen = [], [], set()
    for foot, chain, attached in walked:
        if not attached or not chain or tuple(chain) in seen:
            continue  # toes of one paw walk up to the same chain
        seen.add(tuple(chain))
        if len(chain) < 3 and sk.pos[foot, 1] - ground <= sk.tuning.foot_band * height:
            lone.append((foot, chain))
        else:
            chains.append(chain)
    out = []
    for chain in chains:
        end = sk.pos[chain[-1]]
        below = [(f, c) for f, c in lone if np.hypot(*(sk.pos[f] - end)[[0, 2]]) <= sk.tuning.foot_band * height
                 and sk.pos[f, 1] < end[1] - sk.tuning.foot_band * height and f not in chain]
        if below and end[1] - ground > sk.tuning.foot_band * height:
            f, c = min(below, key=lambda fc: np.hypot(*(sk.pos[fc[0]] - end)[[0, 2]]))
            lone.remove((f, c))
            chain = chain + [f]
        out.append(_candidate(sk, chain))
    out += [_candidate(sk, c) for _, c in lone]
    return out


def _candidate(sk: Skeleton, chain: list[int]) -> Candidate:
    pts = sk.chain_points(chain)
    length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    return Candidate(list(chain), pts, sk.names[chain[0]], side_from_name(sk.names[chain[0]]), length=length)


#: Name words of the leaf bones riggers hang along a limb bone (twist and roll correctives).
STUB_WORDS = frozenset({"twist", "roll", "corrective", "bend", "muscle", "jiggle", "fix"})


def _stub(sk: Skeleton, a: int, c: int, along: int) -> bool:
    """Is child ``c`` of ``a`` a leaf riding along the bone from ``a`` to ``along`` (a twist bone)?"""
    if sk.heavy_below[c] or c == along:
        return False
    if set(name_words(sk.names[c])) & STUB_WORDS:
        return True
    seg = sk.pos[along] - sk.pos[a]
    length = float(np.linalg.norm(seg))
    if length <= 1e-9:
        return False
    t = float((sk.pos[c] - sk.pos[a]) @ seg / length**2)
    # Inside the bone, not at either end (where a tail or a toe would start).
    inside = sk.tuning.stub_offset < t < 1.0 - sk.tuning.stub_offset
    return inside and float(np.linalg.norm(sk.pos[a] + t * seg - sk.pos[c])) < sk.tuning.stub_offset * length


def _walk_up(sk: Skeleton, leaf: int, ground: float, height: float):
    """(foot, usable chain root first, whether it reached a branching joint) walking up from ``leaf``.

    Twist bones hanging along a bone of the chain do not make a branch.
    """
    foot, chain = leaf, [leaf]
    came = leaf
    a = int(sk.parent[leaf])
    while a >= 0:
        if len([c for c in sk.branches(a) if not _stub(sk, a, c, came)]) > 1:
            if _is_paw(sk, a, ground, height):
                foot, chain = a, [a]  # toes: the paw they share is the foot
                came, a = a, int(sk.parent[a])
                continue
            break
        if sk.use[a]:
            chain.append(a)
        came, a = a, int(sk.parent[a])
    return foot, chain[::-1], a >= 0


def _is_paw(sk: Skeleton, j: int, ground: float, height: float) -> bool:
    """Every leaf under ``j`` is near the ground and close to it: ``j`` is a paw and the leaves toes."""
    if not sk.use[j] or sk.pos[j, 1] - ground > 1.5 * sk.tuning.foot_band * height:
        return False
    leaves = sk.leaves_under(j)
    if not leaves:
        return False
    near_ground = np.all(sk.pos[leaves, 1] - ground <= sk.tuning.foot_band * height)
    close = np.all(np.linalg.norm(sk.pos[leaves] - sk.pos[j], axis=1) <= sk.tuning.paw_reach * height)
    return bool(near_ground and close)


def manual_chains(sk: Skeleton, limbs: Sequence[str], where: str) -> list[Candidate]:
    """The chains from the bones ``limbs`` names down (the lowest-reaching branch at each fork)."""
    if isinstance(limbs, str) or not all(isinstance(n, str) for n in limbs):
        raise TypeError(f"limbs must be a list of bone names, got {limbs!r}")
    out = []
    for name in limbs:
        j = sk.find(name, "limb root", where)
        chain = [j]
        while sk.branches(j):
            # Follow the branch that reaches lowest: a foot, not a dew claw.
            j = min(sk.branches(j), key=lambda c: min(sk.pos[k, 1] for k in [c] + sk.leaves_under(c)))
            if sk.use[j]:
                chain.append(j)
        c = _candidate(sk, chain)
        if c.bones < 2:
            raise ValueError(f"{where}: limb {name!r} has {len(chain)} weighted joints; a leg needs at least 3")
        c.leg, c.verdict = True, "named in limbs="
        out.append(c)
    if len(out) < 4 or len(out) % 2:
        raise ValueError(
            f"{where}: limbs= names {len(out)} legs ({', '.join(limbs)}): ecs-loco needs at least two left/right pairs"
        )
    return out


@dataclass
class MirrorPlane:
    """The body's vertical mirror plane ``normal · p = offset`` (``normal`` horizontal, unit), and its fit.

    ``error``: mean distance of a mirrored joint from its nearest joint, over the rig's span.
    """

    normal: np.ndarray
    offset: float
    error: float

    def signed(self, p: np.ndarray) -> np.ndarray:
        return np.asarray(p) @ self.normal - self.offset


def mirror_plane(sk: Skeleton, chains: list[Candidate]) -> MirrorPlane:
    """The vertical plane through which the skeleton (joints in use and tails) mirrors onto itself best.

    Tried: the planes across the file's X and Z axes through the joints'
    centre, and the planes between every two chain roots at one height; one of
    those is taken only if it mirrors the rig within ``SetupTuning.mirror_fit`` (a rig that
    is not symmetric keeps a file axis, and its legs are then refused as not
    mirror images).
    """
    pts = np.vstack([sk.pos[sk.use], sk.tail[sk.use]])
    span = max(float(np.ptp(pts, axis=0).max()), 1e-9)
    centre = pts.mean(axis=0)
    tries = [(np.array([1.0, 0.0, 0.0]), float(centre[0])), (np.array([0.0, 0.0, 1.0]), float(centre[2]))]
    pairs = []
    for i, a in enumerate(chains):
        for b in chains[i + 1 :]:
            d = a.points[0] - b.points[0]
            d[1] = 0.0
            # Mirror twins share a joint count, a length and a height.
            if (a.bones != b.bones or abs(a.points[0, 1] - b.points[0, 1]) > 0.05 * span
                    or abs(a.length - b.length) > 0.1 * max(a.length, b.length) or np.linalg.norm(d) < 1e-3 * span):
                continue
            n = d / np.linalg.norm(d)
            pairs.append((float(np.linalg.norm(d)), n, float(n @ (a.points[0] + b.points[0]) / 2)))
    # The closest twins first (legs of one segment), as many as are worth trying on a large rig.
    tries += [(n, off) for _, n, off in sorted(pairs, key=lambda p: p[0])[: sk.tuning.mirror_tries]]
    best = None
    seen: list[tuple[np.ndarray, float]] = []
    for k, (n, off) in enumerate(tries):
        if n[np.argmax(np.abs(n))] < 0:
            n, off = -n, -off
        if any(abs(n @ m) > 0.9995 and abs(off - o) < 1e-3 * span for m, o in seen):
            continue
        seen.append((n, off))
        mirrored = pts - 2.0 * (pts @ n - off)[:, None] * n
        gap = np.linalg.norm(mirrored[:, None, :] - pts[None, :, :], axis=2).min(axis=1)
        err = float(gap.mean()) / span
        if k >= 2 and err > sk.tuning.mirror_fit:
            continue
        if best is None or err < best.error - 1e-9:
            best = MirrorPlane(n, off, err)
    return best


def select_legs(sk: Skeleton, chains: list[Candidate], plane: MirrorPlane) -> list[Candidate]:
    """Mark and return the legs among ``chains`` (see the module); every candidate gets its verdict."""
    pts = np.vstack([sk.pos[sk.use], sk.tail[sk.use]])
    span = max(float(np.ptp(pts, axis=0).max()), 1e-9)
    height = max(float(np.ptp(pts[:, 1])), 1e-9)
    off_plane = []
    for c in chains:
        c.offset = float(plane.signed(c.points[0]))
        reach = float(np.abs(plane.signed(c.points)).max())
        if c.bones < 2:
            c.verdict = f"{c.bones} bone{'s' if c.bones != 1 else ''}: too short for a leg"
        elif reach < sk.tuning.plane_band * span:
            c.on_plane = True
            c.verdict = "lies on the body's mirror plane (a tail, neck or head)"
        else:
            off_plane.append(c)
    if not off_plane:
        return []
    longest = max(c.length for c in off_plane)
    long = []
    for c in off_plane:
        if c.length < sk.tuning.leg_min_length * longest:
            c.verdict = f"short ({c.length:.3g} m, the longest chain is {longest:.3g} m): a fang, claw or ear"
        else:
            long.append(c)
    lowest = min(float(c.tip[1]) for c in long)
    for c in long:
        above = float(c.tip[1]) - lowest
        if above > sk.tuning.foot_band * height:
            c.verdict = f"ends {above:.3g} m above the lowest foot: an arm, antenna or tail"
        else:
            c.leg = True
            c.verdict = "leg: long, off the mirror plane, ends among the lowest tips"
    return [c for c in chains if c.leg]


def describe(sk: Skeleton, chains: list[Candidate]) -> str:
    """One line per candidate chain: name, bones, tip height, the side its name says, verdict."""
    ground = sk.lowest()
    lines = []
    for c in chains:
        side = f", named {c.named_side}" if c.named_side else ""
        lines.append(f"  {c.name}: {c.bones} bones, {c.length:.3g} m, tip {float(c.tip[1]) - ground:.3g} m up{side}: "
                     f"{c.verdict or 'not considered'}")
    return "\n".join(lines)
