"""Analytic two-bone IK for whole batches of limbs, after Unity's SolveTwoBoneIK.

Conventions: right-handed world space, +Y up, metres, float64. A limb is a
chain root A -> mid B -> tip C; T is the target the tip should reach and H an
optional hint (pole) point the knee should turn towards. Every point argument
has shape ``(..., 3)`` and weights have shape ``(...)``; all of them broadcast
against each other and results take the broadcast shape. The kernel is fully
vectorised (no Python loop over limbs) and uses only arithmetic and square
roots.

What is solved is Animation Rigging 1.3.1's sequence (REFERENCE.md section 2):

1. effective target ``T = C + position_weight * (T_in - C)``;
2. bone lengths ``l1 = |AB|`` and ``l2 = |BC|`` are taken from the inputs;
3. the interior angle at B is solved by the law of cosines for ``|AT|``,
   clamped: beyond reach the leg goes straight at T, closer than
   ``|l1 - l2|`` it folds as far as it can;
4. the bend axis is ``AB x BC``; for a collinear chain ``(H - A) x BC`` when a
   hint is active, then ``AT x BC``, then the world up axis made normal to
   BC (world X instead when BC is vertical);
5. the mid bone turns by ``old - new`` about that axis, then the whole chain
   turns about A (minimal rotation) so that AC points along AT;
6. with a hint, the chain swings about AC by the angle θ from the knee's
   projection to the hint's projection (both in the plane normal to AC),
   reduced to ``θ' = 2 atan(hint_weight tan(θ/2))``; the tip stays put. As in
   Unity the swing is skipped when the knee's projection is no longer than
   ``sqrt(0.001) * (l1 + l2)``, and a hint weight of 0 disables the hint.

The steps are evaluated in closed form rather than one rotation after the
other: after step 5 the knee lies at angle α from AT (law of cosines in the
triangle l1, l2, |AC|) on the side given by the bend axis carried along by the
aim rotation, so only that axis is rotated. ``tests/scalar_ik.py`` runs the
literal step sequence and the tests check that both agree.

Deliberate differences from Unity, all in degenerate corners: the last bend
fallback is made normal to BC (Unity's raw +Y can be parallel to the bone and
then bends nothing); when AC points almost exactly away from AT the chain
first turns half a turn about its bend axis, so the knee stays in its plane;
the hint swing always turns about AC (Unity's half-turn case may use another
axis and move the tip); a zero-length bone leaves the interior angle alone
instead of dividing by zero.

This module checks the arguments; the kernel itself is
:func:`ecs_loco.core.ik_solve.solve_rows`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

# _SIN2_PARALLEL is imported for the tests that compare with the solver's parallel threshold.
from ecs_loco.core.ik_solve import _SIN2_PARALLEL, solve_rows  # noqa: F401

__all__ = ["solve_two_bone", "chain_reach"]


# ---------------------------------------------------------------------------
# Input handling
# ---------------------------------------------------------------------------

def _points(name, value):
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got shape {arr.shape}")
    return arr


def _batch_shape(named):
    """Broadcast the batch shapes of ``(name, batch_shape, full_shape)`` triples.

    Raises ValueError naming the first argument that does not fit.
    """
    shape = ()
    for name, batch, full in named:
        try:
            shape = np.broadcast_shapes(shape, batch)
        except ValueError:
            raise ValueError(
                f"{name} with shape {full} does not broadcast against the batch shape "
                f"{shape} of the preceding arguments"
            ) from None
    return shape


def _check_weight(name, w):
    ok = (w >= 0.0) & (w <= 1.0)  # False for NaN too
    if not np.all(ok):
        bad = w if w.ndim == 0 else w[~ok].flat[0]
        raise ValueError(f"{name} must lie in [0, 1], got {float(bad)!r}")


def _check_finite(name, arr):
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains non-finite values")


# ---------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------

def solve_two_bone(
    root: npt.ArrayLike,
    mid: npt.ArrayLike,
    tip: npt.ArrayLike,
    target: npt.ArrayLike,
    hint: npt.ArrayLike | None = None,
    hint_weight: npt.ArrayLike = 1.0,
    position_weight: npt.ArrayLike = 1.0,
    *,
    check: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Solve a batch of two-bone chains so each tip reaches its target.

    Args:
        root, mid, tip: world positions A, B, C of the chains, ``(..., 3)``.
            The root never moves; bone lengths are measured from these.
        target: world position the tip should reach, ``(..., 3)``.
        hint: ``None`` or world position the knee should turn towards,
            ``(..., 3)``.
        hint_weight: in [0, 1], scalar or ``(...)``; 0 switches the hint off.
        position_weight: in [0, 1], scalar or ``(...)``; the tip aims at
            ``tip + position_weight * (target - tip)``.
        check: validate weight ranges and finiteness (one pass over each
            input). Shapes are always checked. Hot loops pass ``False``.

    Returns:
        ``(new_mid, new_tip)``: world positions, each float64 of the broadcast
        shape ``(..., 3)`` and freshly allocated. ``|new_mid - root|`` and
        ``|new_tip - new_mid|`` equal the input bone lengths, and a reachable
        target is hit. Never NaN or inf for finite inputs (coordinates well
        below 1e75 m, so that fourth powers of lengths stay finite).

    Raises:
        ValueError: a point argument whose last dimension is not 3, or
            arguments whose shapes do not broadcast (naming the argument and
            its shape); with ``check``, a weight outside [0, 1] (naming the
            argument and the value) or a non-finite input (naming it).
    """
    root = _points("root", root)
    mid = _points("mid", mid)
    tip = _points("tip", tip)
    target = _points("target", target)
    named = [("root", root), ("mid", mid), ("tip", tip), ("target", target)]
    if hint is not None:
        hint = _points("hint", hint)
        named.append(("hint", hint))
    hw = np.asarray(hint_weight, dtype=np.float64)
    pw = np.asarray(position_weight, dtype=np.float64)
    batch = _batch_shape(
        [(name, a.shape[:-1], a.shape) for name, a in named]
        + [("hint_weight", hw.shape, hw.shape), ("position_weight", pw.shape, pw.shape)]
    )
    if check:
        _check_weight("hint_weight", hw)
        _check_weight("position_weight", pw)
        for name, a in named:
            _check_finite(name, a)

    return solve_rows(batch, root, mid, tip, target, hint, hw, pw)


def chain_reach(root: npt.ArrayLike, mid: npt.ArrayLike, tip: npt.ArrayLike) -> np.ndarray:
    """Full reach ``|AB| + |BC|`` of each chain.

    Args:
        root, mid, tip: world positions, ``(..., 3)``, broadcasting.

    Returns:
        float64 array of the broadcast batch shape ``(...)``.

    Raises:
        ValueError: a last dimension other than 3, or shapes that do not
            broadcast (naming the argument and its shape).
    """
    a = _points("root", root)
    b = _points("mid", mid)
    c = _points("tip", tip)
    _batch_shape([(name, x.shape[:-1], x.shape) for name, x in zip(("root", "mid", "tip"), (a, b, c))])
    ab = b - a
    bc = c - b
    return np.sqrt((ab * ab).sum(-1)) + np.sqrt((bc * bc).sum(-1))
