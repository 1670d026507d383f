"""``python -m ecs_loco.bench``: the benchmark suite (see :mod:`ecs_loco.bench`)."""

import sys

from ecs_loco.bench import main

if __name__ == "__main__":  # importing the module (as a docs generator does) must not run the bench
    sys.exit(main())
