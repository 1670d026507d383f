"""Tuning records: the numbers that shape behaviour, as typed, validated data.

A tuning record is a frozen dataclass whose fields are declared with
:func:`knob`: a default, a range, and one line saying what the number does.
Records are plain data (no esper, no arrays): a simulation holds one set, the
systems read them, snapshots save them with :meth:`TuningRecord.to_dict` and
load them with :meth:`TuningRecord.from_dict`.

Raises, for every record: ``TypeError`` when a field is given a value of the
wrong kind, ``ValueError`` when a value is out of its range (the message names
``Record.field`` and the value), ``KeyError`` from :meth:`TuningRecord.from_dict`
for a field the record does not have.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar, Self

import numpy as np

__all__ = ["TuningRecord", "knob"]

#: Integer fields stay within this magnitude whatever their range says, so they index and
#: count with numpy's 64-bit integers without overflow.
_INT_LIMIT = 2**31 - 1


def knob(default: Any, lo: float | None = None, hi: float | None = None, *, doc: str, lo_open: bool = False) -> Any:
    """A tuning field: ``default``, its closed range ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``), ``doc``.

    ``default`` fixes the field's kind: a ``bool``, an ``int``, a ``float``, or a
    tuple of floats (each element in range). ``None`` bounds are open-ended.
    """
    if isinstance(default, list):
        default = tuple(default)
    return dataclasses.field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open, "doc": doc})


def _check(label: str, value: Any, default: Any, meta: dict) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{label} must be a bool, got {value!r}")
        return bool(value)
    if isinstance(default, tuple):
        if not isinstance(value, (tuple, list)) or len(value) == 0:
            raise TypeError(f"{label} must be a non-empty tuple of numbers, got {value!r}")
        return tuple(_check(f"{label}[{i}]", v, float(default[0]) if default else 0.0, meta) for i, v in enumerate(value))
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{label} must be a real number, got {value!r}")
    if isinstance(default, int):
        if isinstance(value, (float, np.floating)) and not float(value).is_integer():
            raise TypeError(f"{label} must be an int, got {value!r}")
        v: Any = int(value)
        if not -_INT_LIMIT <= v <= _INT_LIMIT:
            raise ValueError(f"{label} must be an int within ±{_INT_LIMIT}, got {value!r}")
    else:
        v = float(value)
        if not np.isfinite(v):
            raise ValueError(f"{label} must be finite, got {value!r}")
    lo, hi, lo_open = meta["lo"], meta["hi"], meta["lo_open"]
    if (lo is not None and (v <= lo if lo_open else v < lo)) or (hi is not None and v > hi):
        left = "(" if lo_open else "["
        raise ValueError(f"{label} must be in {left}{lo}, {hi}], got {value!r}")
    return v


@dataclasses.dataclass(frozen=True, slots=True)
class TuningRecord:
    """Base of every tuning record: validation on construction, dict round trip, ``replace``."""

    #: The key of this record in :class:`ecs_loco.systems.tuning.Tuning` and in snapshots.
    section: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = _check(f"{type(self).__name__}.{f.name}", getattr(self, f.name), f.default, f.metadata)
            object.__setattr__(self, f.name, value)

    def replace(self, **changes: Any) -> Self:
        """A copy with ``changes`` applied (validated); ``TypeError`` names an unknown field."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"{type(self).__name__} has no field {unknown[0]!r}; fields: {sorted(names)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Field name to value (JSON-ready: tuples become lists)."""
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Self:
        """The record from :meth:`to_dict`'s output; missing fields take their defaults."""
        if not isinstance(data, dict):
            raise TypeError(f"{cls.__name__}.from_dict needs a dict, got {type(data).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise KeyError(f"{cls.__name__} has no field {unknown[0]!r}")
        return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in data.items()})

    @classmethod
    def describe(cls) -> list[tuple[str, Any, str]]:
        """``(field, default, doc)`` for each field, in declaration order (the docs' table)."""
        return [(f.name, f.default, f.metadata["doc"]) for f in dataclasses.fields(cls)]
