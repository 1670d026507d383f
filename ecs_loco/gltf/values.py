"""Checks on the arrays decoded from a glTF file: finite numbers, indices inside their arrays, key times going forward.

The reader calls each ``check_*`` on an array as it decodes it (after
:func:`ecs_loco.gltf.validate.check_document` has checked the JSON), so a
refusal names the field path the array came from.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ecs_loco.gltf.fields import _fail
from ecs_loco.gltf.limits import MAX_ANIMATION_SECONDS, MAX_MAGNITUDE, MAX_SAMPLED_MATRICES, RESAMPLE_RATE

__all__ = ["check_finite", "check_indices", "check_resampling", "check_times", "value_or"]


def check_finite(values: np.ndarray, where: str, path: str, limit: float = MAX_MAGNITUDE) -> np.ndarray:
    """``values`` unchanged if every entry is finite and at most ``limit`` in magnitude; else ValueError at ``path``."""
    bad = ~np.isfinite(values) | (np.abs(values) > limit)
    if bad.any():
        k = int(np.flatnonzero(bad.reshape(-1))[0])
        row = k // max(values.size // max(len(values), 1), 1)
        raise _fail(where, path, f"element {row} holds {float(values.reshape(-1)[k])!r}, not a finite number of "
                                 f"magnitude <= {limit:g}")
    return values


def check_indices(values: np.ndarray, size: int, where: str, path: str, what: str) -> np.ndarray:
    """``values`` unchanged if every entry indexes ``size`` ``what`` (say, "vertices"); else ValueError at ``path``."""
    if values.size and (values.min() < 0 or values.max() >= size):
        bad = int(values.max()) if values.max() >= size else int(values.min())
        raise _fail(where, path, f"holds index {bad}, but there are {size} {what}")
    return values


def check_times(times: np.ndarray, where: str, path: str) -> np.ndarray:
    """Key times ``(K,)`` unchanged if finite, in 0..:data:`MAX_ANIMATION_SECONDS` and never going back."""
    check_finite(times, where, path, MAX_ANIMATION_SECONDS)
    if times.min(initial=0.0) < 0:
        raise _fail(where, path, f"key time {times.min():g} s is before 0")
    back = np.flatnonzero(np.diff(times) < 0)
    if len(back):
        k = int(back[0])
        raise _fail(where, path, f"key times go backwards at key {k + 1} ({times[k]:g} s, then {times[k + 1]:g} s)")
    return times


def check_resampling(times: list[np.ndarray], nodes: int, where: str, path: str, rate: float = RESAMPLE_RATE) -> None:
    """ValueError at ``path`` when resampling an animation keyed at ``times`` (one ``(K,)`` array per channel)
    over ``nodes`` nodes at ``rate`` keys per second would make more than :data:`MAX_SAMPLED_MATRICES` matrices."""
    if not times:
        return
    end = max(float(t.max(initial=0.0)) for t in times)
    keys = len(np.unique(np.concatenate(times)))
    samples = max(keys, math.ceil(end * rate) + 1)
    if samples * nodes > MAX_SAMPLED_MATRICES:
        raise _fail(where, path, f"{end:g} s with {keys} distinct key times over {nodes} nodes would resample into "
                                 f"{samples * nodes} matrices (at most {MAX_SAMPLED_MATRICES})")


def value_or(obj: dict, key: str, default: Any = None) -> Any:
    """``obj[key]`` or ``default`` when absent or null (glTF leaves optional fields out)."""
    v = obj.get(key)
    return default if v is None else v
