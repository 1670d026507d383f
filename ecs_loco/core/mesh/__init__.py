"""Triangle meshes as ground: checked meshes and their trees, compiled batched casts, and the mesh ground.

Needs numba (the ``fast`` extra: ``pip install 'ecs-loco[fast]'``); the
casts have one compiled implementation and no numpy twin.
"""
