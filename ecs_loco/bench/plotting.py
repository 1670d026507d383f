"""The bench's figure: the cost of a tick against crowd size, beside the thesis's spider and the target."""

from __future__ import annotations

import os

from ecs_loco.extras import require

__all__ = ["TARGET_MS_AT_1000", "THESIS_MS_PER_SPIDER", "plot"]

#: The thesis's one Unity spider: about 0.16 ms of frame time (3-5 % of FPS).
THESIS_MS_PER_SPIDER = 0.16
TARGET_MS_AT_1000 = 8.0


def plot(out: dict, path: str) -> None:
    """Median tick (and per-spider cost) against crowd size, log-log, as a PNG."""
    require("plot", "the benchmark's plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=90)
    kernels = out.get("kernels", "numpy")
    series = [(f"procedural (7 systems, {kernels} kernels)", out["results"], "o-", "tick_ms_median"),
              ("procedural, CPU time", out["results"], ".:", "cpu_ms_median"),
              ("procedural, numpy kernels", out.get("numpy_kernels") or [], "D", "tick_ms_median"),
              ("keyframe baseline", out.get("keyframe") or [], "s--", "tick_ms_median"),
              ("naive per-leg (ecs_loco/bench/naive.py)", out.get("naive") or [], "^-.", "tick_ms_median")]
    for label, rows, style, key in series:
        if rows:
            n = [r["spiders"] for r in rows]
            ax.plot(n, [r[key] for r in rows], style, label=label)
            ax2.plot(n, [r[key] * 1e3 / r["spiders"] for r in rows], style, label=label)
    sizes = [r["spiders"] for r in out["results"]]
    lo, hi = min(sizes + [1]), max(sizes + [1000])
    ax.plot([1000], [TARGET_MS_AT_1000], "r*", markersize=12, label="target: 8 ms at 1,000")
    ax2.axhline(THESIS_MS_PER_SPIDER * 1e3, color="grey", lw=1, ls="--")
    ax2.text(lo, THESIS_MS_PER_SPIDER * 1e3 * 1.1, "thesis: 0.16 ms for one Unity spider", fontsize=8, color="grey")
    for a in (ax, ax2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlim(lo * 0.8, hi * 1.25)
        a.grid(True, which="both", alpha=0.3)
        a.set_xlabel("spiders (8 legs each)")
    ax.set_ylabel("median ms per tick")
    ax2.set_ylabel("µs per spider per tick")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("cost of a tick, spiders walking over hills", fontsize=9)
    ax2.set_title("cost per spider", fontsize=9)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
