"""What a spider costs in memory, and whether a long run keeps allocating.

Bytes a spider: the traced allocations of spawning and packing a crowd, and
the numpy arrays the locomotion world holds. Growth: the resident set size
sampled through a long run, then the Python heap (numpy's array data left out)
over windows of ticks at its end.
"""

from __future__ import annotations

import gc
import os
import tracemalloc
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.bench.placing import placements
from ecs_loco.bench.timing import Progress
from ecs_loco.simulation import Simulation

if TYPE_CHECKING:
    from collections.abc import Callable

__all__ = ["bench_memory"]


def _world_bytes(world) -> int:
    """Bytes of every numpy array the LocomotionWorld holds (columns, index arrays, caches)."""
    seen, total = set(), 0

    def add(a):
        nonlocal total
        if isinstance(a, np.ndarray) and id(a) not in seen:
            seen.add(id(a))
            total += a.nbytes

    for v in vars(world).values():
        add(v)
        if isinstance(v, dict):
            for t in v.values():
                for col in getattr(t, "columns", {}).values():
                    add(col)
    return total


def bench_memory(n: int, ticks: int, seed: int = 0, progress: Callable[[str], None] | None = None) -> dict:
    """Bytes per spider (traced allocations and packed arrays), and allocation growth over ``ticks`` ticks.

    Python-heap growth is measured with tracemalloc between the end of the
    warm-up and the end of the run, and the resident set size (RSS, from
    /proc) is sampled every 500 ticks; a steady run ends where it started.
    """
    progress = progress or Progress(False)
    progress(f"memory: {n} spiders")
    terrain, places = placements(n, seed)
    sim = Simulation(terrain, seed=seed, record_metrics=False)
    sim.step(1)  # the systems' one-off set-up is not the spiders'
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for x, z, heading, turn in places:
        sim.drive(sim.spawn("spider", x=x, z=z, heading_deg=heading), forward=1.0, turn=turn)
    sim.step(1)
    gc.collect()
    spawned = tracemalloc.get_traced_memory()[0] - base
    world = _world_bytes(sim.world)
    warm = 200
    sim.step(warm)
    gc.collect()
    traced0 = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()  # tracing slows every allocation; the long run samples RSS instead
    rss = [(warm, _rss_bytes())]
    done = warm
    while done < ticks:
        k = min(500, ticks - done)
        sim.step(k)
        done += k
        rss.append((done, _rss_bytes()))
        progress(f"memory: {n} spiders, tick {done}/{ticks}")
    # Traced again for the last ticks: blocks freed after tracing restarts were not traced,
    # so the first 100 ticks only settle the books. Then three 400-tick windows of Python
    # objects, numpy's array data left out: numpy keeps freed small buffers for reuse (up to
    # seven of each size) and a crowd's arrays change size every tick, so that cache keeps
    # filling for thousands of ticks. Data kept for good would show in the RSS instead, and
    # an array kept shows here by its object. The last window is the figure.
    tracemalloc.start()
    sim.step(100)
    gc.collect()
    windows = []
    before = _python_heap()
    for _ in range(3):
        sim.step(400)
        gc.collect()
        now = _python_heap()
        windows.append(now - before)
        before = now
    tracemalloc.stop()
    sim.close()
    r0 = rss[0][1]
    mid = rss[len(rss) // 2][1]
    return {
        "spiders": n,
        "ticks": ticks,
        "bytes_per_spider_traced": spawned / n,  # everything a spawned, packed spider allocates
        "bytes_per_spider_arrays": world / n,
        "traced_after_warmup_bytes": traced0 - base,
        "traced_growth_over_400_ticks_bytes": windows[-1],
        "traced_growth_windows_bytes": windows,
        "rss_bytes": rss,
        "rss_growth_second_half_bytes": rss[-1][1] - mid,
        "rss_growth_bytes": rss[-1][1] - r0,
    }


def _python_heap() -> int:
    """Traced bytes outside numpy's array-data domain (tracing must be on)."""
    snap = tracemalloc.take_snapshot().filter_traces([tracemalloc.DomainFilter(False, np.lib.tracemalloc_domain)])
    return sum(t.size for t in snap.traces)


def _rss_bytes() -> int:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:  # not Linux: peak RSS is the best we have
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024
