"""Frames and rotations.

Conventions (the whole package follows them): right-handed, +Y up, metres,
radians. Body frame: +Z forward, +Y up, +X the creature's left (so its right
is -X, as in glTF). A heading ``yaw`` faces ``(sin yaw, 0, cos yaw)``; a
positive turn to the creature's right *decreases* yaw. Pitch is nose-up
positive, roll is right-side-down positive. Rotation matrices act on column
vectors (``world = R @ body``) and are stored as ``(..., 3, 3)`` row-major
numpy arrays. Every function broadcasts over leading batch dimensions.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit

if TYPE_CHECKING:
    from collections.abc import Iterable

__all__ = ["body_rotation", "rotation_from_trig", "yaw_rotation", "wrap_angle", "heading_vector", "rotate", "to_body_yaw", "transform_rows", "transform_rows_many"]


def body_rotation(yaw: npt.ArrayLike, pitch: npt.ArrayLike, roll: npt.ArrayLike) -> np.ndarray:
    """Body-to-world rotation ``Ry(yaw) @ Rx(-pitch) @ Rz(roll)``, shape ``(..., 3, 3)``.

    ``yaw``, ``pitch``, ``roll`` broadcast against each other (radians).
    """
    yaw, pitch, roll = (np.asarray(a, np.float64) for a in (yaw, pitch, roll))
    if not (yaw.shape == pitch.shape == roll.shape):
        yaw, pitch, roll = np.broadcast_arrays(yaw, pitch, roll)
    # Rx(-pitch): nose up for positive pitch.
    return rotation_from_trig(np.cos(yaw), np.sin(yaw), np.cos(pitch), -np.sin(pitch), np.cos(roll), np.sin(roll))


@jit.twinned
def rotation_from_trig(cy: np.ndarray, sy: np.ndarray, cp: np.ndarray, sp: np.ndarray, cr: np.ndarray,
                       sr: np.ndarray) -> np.ndarray:
    """:func:`body_rotation` from the cosines and sines of yaw, of minus the pitch and of roll, ``(...)`` each.

    For callers that reuse an angle's sines across several rotations (a tick
    builds a few per body, most sharing pitch and roll).
    """
    out = np.empty(cy.shape + (3, 3))
    # Rx(a) @ Rz(b) = [[cb, -sb, 0], [ca sb, ca cb, -sa], [sa sb, sa cb, ca]]
    m00, m01, m02 = cr, -sr, np.zeros_like(cr)
    m10, m11, m12 = cp * sr, cp * cr, -sp
    m20, m21, m22 = sp * sr, sp * cr, cp
    # Ry(y) = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]
    out[..., 0, 0] = cy * m00 + sy * m20
    out[..., 0, 1] = cy * m01 + sy * m21
    out[..., 0, 2] = cy * m02 + sy * m22
    out[..., 1, 0] = m10
    out[..., 1, 1] = m11
    out[..., 1, 2] = m12
    out[..., 2, 0] = -sy * m00 + cy * m20
    out[..., 2, 1] = -sy * m01 + cy * m21
    out[..., 2, 2] = -sy * m02 + cy * m22
    return out


def yaw_rotation(yaw: npt.ArrayLike) -> np.ndarray:
    """Rotation about +Y by ``yaw``: ``(..., 3, 3)``."""
    return body_rotation(yaw, 0.0, 0.0)


def heading_vector(yaw: npt.ArrayLike) -> np.ndarray:
    """Unit forward vector ``(sin yaw, 0, cos yaw)``: ``(..., 3)``."""
    yaw = np.asarray(yaw, np.float64)
    return np.stack([np.sin(yaw), np.zeros_like(yaw), np.cos(yaw)], axis=-1)


def rotate(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R @ v`` for ``R`` ``(..., 3, 3)`` and ``v`` ``(..., 3)``."""
    return np.einsum("...ij,...j->...i", R, v)


@jit.twinned
def transform_rows(R: np.ndarray, p: np.ndarray, index: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``p[index] + R[index] @ v`` row by row: ``R`` ``(B, 3, 3)``, ``p`` ``(B, 3)``, ``index`` ``(N,)``, ``v`` ``(N, 3)``.

    Carries body-frame points of many limbs into the world with their bodies'
    poses. Written as three column gathers instead of gathering ``(N, 3, 3)``
    matrices for an einsum: 2.5x faster at N = 8,000 (0.2 ms against 0.5 ms).
    """
    out = np.take(p, index, axis=0)
    for j in range(3):
        out += np.take(R[:, :, j], index, axis=0) * v[:, j : j + 1]
    return out


@jit.twinned
def transform_rows_many(R: np.ndarray, p: np.ndarray, index: np.ndarray, vs: Iterable[np.ndarray]) -> list[np.ndarray]:
    """:func:`transform_rows` of several ``(N, 3)`` point sets ``vs`` on the same rows, bit for bit.

    Written for speed: the gathers of the rotations' columns and of the
    positions are done once for all the sets (they are a third of the cost of
    one :func:`transform_rows`).
    """
    cols = [np.take(R[:, :, j], index, axis=0) for j in range(3)]
    pg = np.take(p, index, axis=0)
    outs = []
    for v in vs:
        out = pg.copy()
        for j in range(3):
            out += cols[j] * v[:, j : j + 1]
        outs.append(out)
    return outs


def to_body_yaw(yaw: npt.ArrayLike, v_world: np.ndarray) -> np.ndarray:
    """Express world vectors ``(..., 3)`` in the yaw-only body frame (inverse heading rotation)."""
    yaw = np.asarray(yaw, np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    x, y, z = v_world[..., 0], v_world[..., 1], v_world[..., 2]
    return np.stack([c * x - s * z, y, s * x + c * z], axis=-1)


def wrap_angle(a: npt.ArrayLike) -> np.ndarray:
    """Wrap radians into [-pi, pi)."""
    w = (np.asarray(a, np.float64) + np.pi) % (2.0 * np.pi) - np.pi
    # For a just below -pi, the modulo rounds up to 2·pi and the result to +pi.
    return np.where(w >= np.pi, -np.pi, w)
