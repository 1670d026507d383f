"""A small memo of array functions, keyed by the arrays' exact values (for the world's pose helpers)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.vec import equal

__all__ = ["Memo"]


class Memo:
    """The last few results of a function of arrays, keyed by the arrays' exact values.

    Keys and results are copied in, and results handed out read-only, so no
    caller can change what another one will be given.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.entries: list[tuple] = []

    def get(self, generation: int, key: tuple) -> np.ndarray | None:
        """The value remembered for ``key`` (a tuple of arrays) in ``generation``, or None."""
        for k, (gen, arrays, value) in enumerate(self.entries):
            if gen == generation and all(a is b or equal(a, b) for a, b in zip(arrays, key)):
                if k:
                    self.entries.insert(0, self.entries.pop(k))
                return value
        return None

    def put(self, generation: int, key: tuple, value: np.ndarray, fresh: bool = False) -> np.ndarray:
        """Remember ``value`` for ``key``; ``fresh``: the caller made it and keeps no reference (no copy)."""
        value = value if fresh and value.dtype == np.float64 else np.array(value, np.float64)
        value.setflags(write=False)  # (assigning flags.writeable leaks a little each time in numpy 2.4)
        self.entries.insert(0, (generation, tuple(np.array(a, np.float64) for a in key), value))
        del self.entries[self.size:]
        return value
