"""The checked reading of plain data: every value of a save read back with its type, range and shape checked.

:class:`Reader` wraps one dict of a save; it and the functions beside it
(:func:`whole`, :func:`real`, :func:`text`, :func:`array`) raise ``ValueError``
naming where the value sits (``snapshot.specs[0].limbs[2].rest_joints``) and
what was found. :func:`plain` turns a numpy scalar into the Python scalar a
save holds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["Reader", "Shape", "array", "plain", "real", "text", "whole"]

#: A shape pattern: a whole number fixes a dimension, None lets it be any size.
Shape = Sequence[int | None]


class Reader:
    """Reads one dict of a save, checking each value; errors name ``where`` and the key.

    Every method raises ``ValueError`` (never anything else) when the value is
    missing or not what is asked for.
    """

    __slots__ = ("d", "where")

    def __init__(self, d: Any, where: str, keys: Sequence[str] | None = None) -> None:
        if not isinstance(d, dict):
            raise ValueError(f"{where} must be a dict, got {type(d).__name__}")
        if keys is not None and set(d) != set(keys):
            extra, missing = sorted(set(d) - set(keys)), sorted(set(keys) - set(d))
            raise ValueError(f"{where} has unexpected keys {extra} or lacks keys {missing}")
        self.d, self.where = d, where

    def at(self, key: str) -> str:
        return f"{self.where}.{key}"

    def get(self, key: str) -> Any:
        if key not in self.d:
            raise ValueError(f"{self.where} lacks {key!r}")
        return self.d[key]

    def sub(self, key: str, keys: Sequence[str] | None = None) -> Reader:
        return Reader(self.get(key), self.at(key), keys)

    def integer(self, key: str, lo: int | None = None, hi: int | None = None) -> int:
        return whole(self.get(key), self.at(key), lo, hi)

    def number(self, key: str, lo: float | None = None, hi: float | None = None, lo_open: bool = False) -> float:
        return real(self.get(key), self.at(key), lo, hi, lo_open)

    def flag(self, key: str) -> bool:
        v = self.get(key)
        if not isinstance(v, bool):
            raise ValueError(f"{self.at(key)} must be a bool, got {v!r}")
        return v

    def text(self, key: str, choices: Sequence[str] | None = None) -> str:
        return text(self.get(key), self.at(key), choices)

    def items(self, key: str, n: int | None = None) -> list:
        v = self.get(key)
        if not isinstance(v, list) or (n is not None and len(v) != n):
            want = "a list" if n is None else f"a list of {n}"
            raise ValueError(f"{self.at(key)} must be {want}, got {_brief(v)}")
        return v

    def array(self, key: str, kinds: str, shape: Shape, finite: bool = True) -> np.ndarray:
        return array(self.get(key), self.at(key), kinds, shape, finite)

    def optional(self, key: str) -> bool:
        """Whether ``key`` holds something (present and not None)."""
        return self.d.get(key) is not None


def whole(v: Any, where: str, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ValueError(f"{where} must be a whole number, got {_brief(v)}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{where} must be in [{lo}, {hi}], got {v!r}")
    return int(v)


def real(v: Any, where: str, lo: float | None = None, hi: float | None = None, lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where} must be a number, got {_brief(v)}")
    f = float(v)
    if not math.isfinite(f):
        raise ValueError(f"{where} must be finite, got {v!r}")
    if (lo is not None and (f <= lo if lo_open else f < lo)) or (hi is not None and f > hi):
        raise ValueError(f"{where} must be in {'(' if lo_open else '['}{lo}, {hi}], got {v!r}")
    return f


def text(v: Any, where: str, choices: Sequence[str] | None = None) -> str:
    if not isinstance(v, str):
        raise ValueError(f"{where} must be a string, got {_brief(v)}")
    if choices is not None and v not in choices:
        raise ValueError(f"{where} must be one of {', '.join(map(repr, choices))}, got {v!r}")
    return v


def array(v: Any, where: str, kinds: str, shape: Shape, finite: bool = True) -> np.ndarray:
    """A copy of ``v`` after checking it is an ndarray of dtype kind in ``kinds`` and ``shape``.

    ``kinds``: numpy kind letters (``"f"`` float, ``"iu"`` ints, ``"b"`` bool);
    ints are accepted where floats are asked for and converted. ``finite``
    refuses NaN and infinities in float arrays.
    """
    if not isinstance(v, np.ndarray):
        raise ValueError(f"{where} must be an array, got {_brief(v)}")
    kind = v.dtype.kind
    if kind not in kinds and not ("f" in kinds and kind in "iu"):
        raise ValueError(f"{where} must be an array of kind {kinds!r}, got dtype {v.dtype}")
    if len(v.shape) != len(shape) or any(s is not None and s != n for s, n in zip(shape, v.shape)):
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{where} must have shape {want}, got {v.shape}")
    out = np.array(v, dtype=np.float64 if "f" in kinds and kind in "iuf" else v.dtype)
    if finite and out.dtype.kind == "f" and not np.all(np.isfinite(out)):
        raise ValueError(f"{where} must be finite")
    return out


def _brief(v: Any) -> str:
    r = repr(v)
    return f"{type(v).__name__} {r[:60]}{'...' if len(r) > 60 else ''}"


def plain(v: Any) -> Any:
    """A numpy scalar as the Python scalar it holds (saves hold plain ints, floats and bools)."""
    return v.item() if isinstance(v, np.generic) else v


def _optional(d: Any, keys: tuple[str, ...], newer: tuple[str, ...]) -> tuple[str, ...]:
    """``keys`` and those of ``newer`` that ``d`` holds: a save from before they were added lacks them."""
    return keys + tuple(k for k in newer if isinstance(d, dict) and k in d)
