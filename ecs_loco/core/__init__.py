"""numpy-only kernels: IK, step arc, gait angles, arc limits, frames, terrain, support polygon, clips.

Nothing here imports esper or pyglet. Every kernel broadcasts over leading
batch dimensions (``(..., 3)`` for points) and is tested against a slow
scalar twin. With numba installed, the hottest kernels also have compiled
twins, equal bit for bit (:mod:`ecs_loco.core.jit`).
"""

from ecs_loco.core import jit

if jit.AVAILABLE:
    # The table imports the kernel modules and wires their twins; no kernel module imports it.
    from ecs_loco.core.compiled import twins  # noqa: F401
