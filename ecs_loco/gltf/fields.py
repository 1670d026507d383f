"""Typed access to the fields of a glTF document's JSON, each refusal a ValueError naming the file and field path.

The checks of :mod:`ecs_loco.gltf.container`, :mod:`ecs_loco.gltf.validate`
and :mod:`ecs_loco.gltf.values` build their messages here, so every refusal
reads ``file: accessors[3].count: what is wrong``. These helpers are the glTF
package's own; nothing outside it calls them.
"""

from __future__ import annotations

import math

from ecs_loco.gltf.limits import MAX_MAGNITUDE

__all__: list[str] = []


def _fail(where: str, path: str, problem: str) -> ValueError:
    return ValueError(f"{where}: {path}: {problem}" if path else f"{where}: {problem}")


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _int(where: str, obj: dict, key: str, path: str, lo: int = 0, hi: int | None = None, default=None,
         required: bool = False):
    v = obj.get(key)
    if v is None:
        if required:
            raise _fail(where, f"{path}.{key}", "is missing")
        return default
    if not _is_int(v) or v < lo or (hi is not None and v > hi):
        want = f"an integer >= {lo}" if hi is None else f"an integer in {lo}..{hi}"
        raise _fail(where, f"{path}.{key}", f"{v!r} is not {want}")
    return v


def _index(where: str, v, path: str, table: str, n: int) -> int:
    if not _is_int(v) or not 0 <= v < n:
        raise _fail(where, path, f"{v!r} is not an index into {table} ({n} of them)")
    return v


def _ref(where: str, obj: dict, key: str, path: str, table: str, n: int, required: bool = False):
    v = obj.get(key)
    if v is None:
        if required:
            raise _fail(where, f"{path}.{key}", "is missing")
        return None
    return _index(where, v, f"{path}.{key}", table, n)


def _list(where: str, v, path: str, of_dicts: bool = False) -> list:
    if v is None:
        raise _fail(where, path, "is missing")
    if not isinstance(v, list):
        raise _fail(where, path, f"{_short(v)} is not a list")
    if of_dicts:
        for i, item in enumerate(v):
            if not isinstance(item, dict):
                raise _fail(where, f"{path}[{i}]", f"{_short(item)} is not an object")
    return v


def _dict(where: str, v, path: str) -> dict:
    if v is None:
        raise _fail(where, path, "is missing")
    if not isinstance(v, dict):
        raise _fail(where, path, f"{_short(v)} is not an object")
    return v


def _numbers(where: str, obj: dict, key: str, path: str, n: int, limit: float = MAX_MAGNITUDE):
    v = obj.get(key)
    if v is None:
        return None
    ok = isinstance(v, list) and len(v) == n and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and abs(x) <= limit for x in v
    )
    if not ok:
        raise _fail(where, f"{path}.{key}", f"{_short(v)} is not {n} finite numbers of magnitude <= {limit:g}")
    return v


def _short(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."
