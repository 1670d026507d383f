"""``python -m ecs_loco.bench``: the benchmark suite (see :mod:`ecs_loco.bench`)."""

import sys

from ecs_loco.bench import main

sys.exit(main())
