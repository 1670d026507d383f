"""4x4 matrix helpers (numpy, no GL).

Matrices act on column vectors, ``p' = M @ p``; numpy stores them row-major.
OpenGL wants column-major, so uniforms are uploaded as :func:`gl_mat` (``M.T``
flattened). Batched helpers take ``(..., 3)`` arrays.
"""

from __future__ import annotations

import math

import numpy as np


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL clip-space projection (right-handed view space, camera looks down -Z)."""
    if not (near > 0 and far > near):
        raise ValueError(f"need 0 < near < far, got near={near!r}, far={far!r}")
    if not aspect > 0:
        raise ValueError(f"aspect must be > 0, got {aspect!r}")
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """View matrix: world to camera space, camera at ``eye`` looking at ``target``."""
    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    n = np.linalg.norm(f)
    if n < 1e-12:
        raise ValueError(f"eye and target coincide at {eye.tolist()}")
    f /= n
    s = np.cross(f, np.asarray(up, float))
    if np.linalg.norm(s) < 1e-9:  # looking straight up or down: any side axis will do
        s = np.cross(f, np.array([0.0, 0.0, 1.0]))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def gl_mat(m: np.ndarray) -> tuple[float, ...]:
    """A numpy (4, 4) matrix as the 16 column-major floats a GL ``mat4`` uniform takes."""
    return tuple(float(v) for v in np.asarray(m, float).T.ravel())


def project(view_proj: np.ndarray, points, width: int, height: int) -> np.ndarray:
    """Window pixel coordinates ``(..., 2)`` (origin bottom-left) of world ``points`` ``(..., 3)``.

    Points behind the camera come out as NaN.
    """
    p = np.asarray(points, float)
    h = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1) @ view_proj.T
    w = h[..., 3:4]
    ndc = np.where(w > 1e-9, h[..., :2] / np.where(w > 1e-9, w, 1.0), np.nan)
    return np.stack([(ndc[..., 0] + 1) * 0.5 * width, (ndc[..., 1] + 1) * 0.5 * height], axis=-1)


def orthonormal_frames(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(N, 3)`` perpendicular to each unit ``axis`` ``(N, 3)`` and to each other."""
    helper = np.where(np.abs(axis[:, 1:2]) < 0.9, np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(u, axis)
    return u, v
