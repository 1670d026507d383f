"""Packed columns: component fields that live in one numpy array per field.

A component class declares its hot numeric fields as :class:`Field` descriptors.
Each instance owns a row of a :class:`Table`: a freshly made component has a
private one-row table; when the systems pack a group of entities, every
instance is moved into a shared table (one row per entity) and its attributes
become reads and writes of that row. Users keep writing ``target.position =
(1, 0, 2)`` or ``weight.value = 3``; systems run on the whole column at once.

Vector fields return a *view* of the row, valid until the next repack (after
entities are added or removed); read them again each tick rather than holding
them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Callable

import numpy as np

__all__ = ["Field", "Table", "Packed", "pack", "finite_in_range"]


class Field:
    """A packed numeric attribute of a component.

    Parameters
    ----------
    shape:
        Shape of one row's value: ``()`` for a scalar, ``(3,)`` for a vector.
    dtype:
        ``np.float64`` (default), ``np.bool_`` or ``np.int64``.
    default:
        Value of a fresh row.
    check:
        Optional callable ``(name, value) -> value`` that validates and
        normalises a value before it is stored; it raises ``ValueError`` or
        ``TypeError`` naming the field.
    """

    __slots__ = ("name", "shape", "dtype", "default", "check", "owner")

    def __init__(
        self,
        shape: tuple[int, ...] = (),
        dtype: Any = np.float64,
        default: Any = 0.0,
        check: Callable[[str, Any], Any] | None = None,
    ) -> None:
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.default = default
        self.check = check
        self.name = ""
        self.owner = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.owner = owner.__name__

    def __get__(self, obj: Any, cls: type | None = None) -> Any:
        if obj is None:
            return self
        value = obj._table.columns[self.name][obj._row]
        if self.shape:
            return value
        return value.item()

    def __set__(self, obj: Any, value: Any) -> None:
        value = self.coerce(value)
        obj._table.columns[self.name][obj._row] = value

    def coerce(self, value: Any) -> Any:
        """Validate ``value`` for this field; raise naming ``Owner.field`` and the value."""
        label = f"{self.owner}.{self.name}"
        if self.check is not None:
            value = self.check(label, value)
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"{label} must be {self._kind()}, got {value!r}") from exc
        if arr.shape != self.shape:
            raise ValueError(f"{label} must have shape {self.shape}, got {arr.shape} ({value!r})")
        kind = arr.dtype.kind
        if self.dtype == np.bool_:
            if kind != "b":
                raise TypeError(f"{label} must be {self._kind()}, got {value!r}")
            return arr.astype(bool)
        # Strings, bytes, bools and objects are not numbers, even when numpy could convert them.
        # A whole-number field takes floats only when they are whole.
        numeric = kind in "iu" or (kind == "f" and (self.dtype.kind == "f" or bool(np.all(np.mod(arr, 1) == 0))))
        if not numeric:
            raise TypeError(f"{label} must be {self._kind()}, got {value!r}")
        if self.dtype.kind == "f" and not np.all(np.isfinite(arr)):
            raise ValueError(f"{label} must be finite, got {value!r}")
        return arr.astype(self.dtype)

    def _kind(self) -> str:
        what = {"b": "bool", "i": "whole number", "f": "real number"}[self.dtype.kind]
        return f"a {what}" if not self.shape else f"an array of {what}s of shape {self.shape}"


class Table:
    """Columns of one component type: ``columns[name]`` is ``(n, *shape)``, also ``table.name``.

    The column arrays are made once and only written into, so each is also
    an instance attribute: systems read dozens of columns a tick, and a plain
    attribute costs a fraction of a ``__getattr__`` call.
    """

    _OWN = ("columns", "n", "fields")

    def __init__(self, fields: dict[str, Field], n: int) -> None:
        self.fields = fields
        self.n = n
        self.columns = {
            name: np.full((n, *f.shape), f.default, dtype=f.dtype) for name, f in fields.items()
        }
        self._expose()

    def _expose(self) -> None:
        self.__dict__.update({k: v for k, v in self.columns.items() if k not in Table._OWN})

    def __getattr__(self, name: str) -> np.ndarray:
        # Only column names resolve here; anything else (dunders that copy and
        # introspection probe for, before ``columns`` exists) is a plain missing attribute.
        if name.startswith("__") or name in Table._OWN:
            raise AttributeError(name)
        try:
            return self.columns[name]
        except KeyError:
            raise AttributeError(name) from None


class Packed:
    """Base of components whose numeric fields are packed :class:`Field` s.

    Subclasses declare ``Field`` class attributes and list any other
    attributes in ``__slots__``. ``fields()`` gives the packed ones.
    """

    __slots__ = ("_table", "_row")
    _fields: dict[str, Field] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        fields: dict[str, Field] = {}
        for klass in reversed(cls.__mro__):
            for name, value in vars(klass).items():
                if isinstance(value, Field):
                    fields[name] = value
        cls._fields = fields

    def __init__(self, **values: Any) -> None:
        self._table = Table(type(self)._fields, 1)
        self._row = 0
        for name, value in values.items():
            if name not in type(self)._fields:
                raise TypeError(f"{type(self).__name__} has no field {name!r}")
            setattr(self, name, value)

    @classmethod
    def fields(cls) -> dict[str, Field]:
        return dict(cls._fields)

    def as_dict(self) -> dict[str, Any]:
        """A copy of every packed field, for inspection and snapshots."""
        out = {}
        for name, f in self._fields.items():
            v = getattr(self, name)
            out[name] = np.array(v) if f.shape else v
        return out

    def __repr__(self) -> str:
        parts = []
        for name, f in self._fields.items():
            v = getattr(self, name)
            parts.append(f"{name}={np.array2string(v, precision=3) if f.shape else v!r}")
        return f"{type(self).__name__}({', '.join(parts)})"


def pack(cls: type[Packed], instances: Sequence[Packed]) -> Table:
    """Move ``instances`` into one new table, in the given order, and rebind them.

    Rows already packed together in a shared table are gathered with one fancy
    index per column; fresh components (each in its private one-row table) are
    stacked with one ``np.array`` per column. Cost is O(n) with a small
    constant; call it only when membership changes.
    """
    n = len(instances)
    table = Table(cls._fields, n)
    if n == 0:
        return table
    shared: dict[int, tuple[Table, list[int], list[int]]] = {}
    fresh_dst: list[int] = []
    fresh_src: list[Table] = []
    for i, inst in enumerate(instances):
        src = inst._table
        if src.n == 1:
            fresh_dst.append(i)
            fresh_src.append(src)
            continue
        entry = shared.get(id(src))
        if entry is None:
            entry = shared[id(src)] = (src, [], [])
        entry[1].append(i)
        entry[2].append(inst._row)
    for src, dst_rows, src_rows in shared.values():
        dst = np.asarray(dst_rows, dtype=np.intp)
        srcr = np.asarray(src_rows, dtype=np.intp)
        for name in cls._fields:
            table.columns[name][dst] = src.columns[name][srcr]
    if fresh_dst:
        dst = np.asarray(fresh_dst, dtype=np.intp)
        for name in cls._fields:
            table.columns[name][dst] = np.array([t.columns[name][0] for t in fresh_src])
    for i, inst in enumerate(instances):
        inst._table = table
        inst._row = i
    return table


class finite_in_range:
    """A ``Field.check`` accepting a finite real number in [lo, hi] (or (lo, hi])."""

    __slots__ = ("lo", "hi", "lo_open")

    def __init__(self, lo: float, hi: float, *, lo_open: bool = False) -> None:
        self.lo, self.hi, self.lo_open = float(lo), float(hi), bool(lo_open)

    def __call__(self, label: str, value: Any) -> float:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TypeError(f"{label} must be a real number, got {value!r}")
        v = float(value)
        bad = not np.isfinite(v) or v > self.hi or (v <= self.lo if self.lo_open else v < self.lo)
        if bad:
            left = "(" if self.lo_open else "["
            raise ValueError(f"{label} must be finite and in {left}{self.lo}, {self.hi}], got {value!r}")
        return v
