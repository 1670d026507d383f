"""numpy-only kernels: IK, step arc, gait angles, arc limits, frames, terrain, support polygon, clips.

Nothing here imports esper or pyglet. Every kernel broadcasts over leading
batch dimensions (``(..., 3)`` for points) and is tested against a slow
scalar twin.
"""

from ecs_loco.core import jit

if jit.AVAILABLE:
    # After every kernel module has its dispatching kernels: the table wires their compiled twins.
    from ecs_loco.core.jit import twins  # noqa: F401
