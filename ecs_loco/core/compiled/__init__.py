"""The compiled twins (numba) of the kernels in :mod:`ecs_loco.core`, and the table that wires them.

Each module here holds the loops of one kernel module's twins; :mod:`ecs_loco.core.compiled.twins`
hands them to the registry in :mod:`ecs_loco.core.jit` (the switch and the dispatch). This package sits
above the kernels it twins (it imports them for their thresholds) and is imported only when numba is
installed, by :mod:`ecs_loco.core`; no kernel module imports it.
"""
