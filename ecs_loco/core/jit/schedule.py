"""Compiled twins of :mod:`ecs_loco.core.schedule`'s gate bookkeeping (same answers, integer logic)."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.jit._numba import kernel


@kernel
def stays_after_claims(slots, rows, group, lifting):
    n, N = slots.shape
    stays = np.empty((n, N), dtype=np.bool_)
    start = np.empty(n, dtype=np.int64)
    count = np.zeros(N, dtype=np.int64)
    first = 0
    for i in range(n):
        if i == 0 or group[i] != group[i - 1]:
            first = i
            count[:] = 0
        start[i] = first
        for k in range(N):
            s = slots[i, k] if slots[i, k] > 0 else 0
            mine = s == rows[i]
            stays[i, k] = slots[i, k] >= 0 and not lifting[s] and not mine and count[k] == 0
            if mine:
                count[k] += 1
    return stays, start


@kernel
def queue_fronts(refused, start):
    n = refused.shape[0]
    front = np.empty(n, dtype=np.bool_)
    through = np.empty(n, dtype=np.bool_)
    before = 0  # refusals earlier in this row's group
    for i in range(n):
        if start[i] == i:
            before = 0
        front[i] = refused[i] and before == 0
        through[i] = (not refused[i]) and before == 0
        if refused[i]:
            before += 1
    return front, through
