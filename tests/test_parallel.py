"""The parallel builds of the batched kernels: the same bits as numpy and as one thread, chosen by batch size.

Each batched kernel (``ecs_loco.core.compiled._numba.Batched``) is one ``prange`` body compiled serial and
parallel; ``jit.PARALLEL_ROWS`` picks the build. Here the threshold is set to one row so every call of a
small input takes the parallel build: each twin that runs one is checked against its numpy reference on
``tests/test_jit.py``'s inputs, and a crowd walked in fresh processes with ``NUMBA_NUM_THREADS`` 1 and 2 (and
all serial) must give the same hash of every tick's pose.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("numba")

import ecs_loco.core.compiled as compiled_pkg  # noqa: E402
from ecs_loco.core import jit  # noqa: E402
from ecs_loco.core.compiled._numba import Batched, batched  # noqa: E402

from test_jit import INPUTS, _both, _copy, _same  # noqa: E402  (tests/ is on the path under pytest)

#: The twins whose compiled path runs a batched kernel.
BATCHED_TWINS = (
    "ecs_loco.core.frames.transform_rows",
    "ecs_loco.core.frames.transform_rows_many",
    "ecs_loco.core.ik_solve.solve_rows",
    "ecs_loco.core.chain.place_joints",
    "ecs_loco.core.chain.place_joints_uniform",
    "ecs_loco.core.ik_pass.two_bone_pass",
    "ecs_loco.core.reach.max_fraction_in_annulus",
    "ecs_loco.core.clearance.chain_depth",
    "ecs_loco.core.clearance.excess_overlap",
    "ecs_loco.core.footing.rest_targets",
    "ecs_loco.core.footing.led_targets",
    "ecs_loco.core.footing.walk_leads",
    "ecs_loco.core.footing.fade_stagger",
    "ecs_loco.core.turning.turn_lead",
    "ecs_loco.core.heightfield._height",
    "ecs_loco.core.heightfield._height_normal",
)


def _batched_kernels() -> dict[str, Batched]:
    found = {}
    for info in pkgutil.iter_modules(compiled_pkg.__path__):
        module = importlib.import_module(f"{compiled_pkg.__name__}.{info.name}")
        for name, value in vars(module).items():
            if isinstance(value, Batched) and value.__module__ == module.__name__:
                found[f"{module.__name__}.{name}"] = value
    return found


@pytest.fixture
def every_call_parallel():
    previous = jit.set_parallel_rows(1)
    try:
        yield
    finally:
        jit.set_parallel_rows(previous)


@pytest.mark.slow
def test_every_batched_kernel_s_parallel_build_equals_the_numpy_reference_bit_for_bit(every_call_parallel):
    differ = []
    for name in BATCHED_TWINS:
        twin = jit.TWINS[name]
        for case, (args, kwargs) in INPUTS[name](np.random.default_rng(1)).items():
            want, got = _both(twin.kernel, *args, **kwargs)
            if not _same(want, got):
                differ.append(f"{name}[{case}]")
            if twin.applies is None or twin.applies(*args, **kwargs):
                with jit.use(True):
                    if not _same(want, twin.compiled(*_copy(args), **_copy(kwargs))):
                        differ.append(f"{name}[{case}] (twin called directly)")
    assert not differ, differ
    idle = [name for name, k in _batched_kernels().items() if not k.parallel.signatures]
    assert not idle, f"batched kernels whose parallel build no input above ran: {idle}"


def test_the_batch_size_picks_the_build(monkeypatch):
    @batched(rows=1)
    def body(scale, x):  # never compiled: both builds are replaced by recorders below
        return x

    calls = []
    monkeypatch.setattr(body, "serial", lambda *a: calls.append("serial"))
    monkeypatch.setattr(body, "parallel", lambda *a: calls.append("parallel"))
    monkeypatch.setattr(jit, "PARALLEL_ROWS", 100)
    body(2.0, np.empty(99))
    body(2.0, np.empty((100, 3)))
    jit.set_parallel_rows(5)
    body(2.0, np.empty(4))
    body(2.0, np.empty(5))
    monkeypatch.setattr(body, "weight", 10)
    body(2.0, np.empty(1))
    jit.set_parallel_rows(11)
    body(2.0, np.empty(1))
    assert calls == ["serial", "parallel", "serial", "parallel", "parallel", "serial"]


def test_the_threshold_takes_a_positive_int_only():
    before = jit.PARALLEL_ROWS
    for bad in (0, -3, True, 2.5, "100", None):
        with pytest.raises(ValueError, match=r"rows must be a positive int, got"):
            jit.set_parallel_rows(bad)
    assert jit.PARALLEL_ROWS == before
    assert jit.set_parallel_rows(before) == before
    with pytest.raises(ValueError, match=r"rows must be a non-negative int \(an argument's position\), got -1"):
        batched(-1)
    with pytest.raises(ValueError, match=r"weight must be a positive int, got 0"):
        batched(0, weight=0)


def test_every_batched_kernel_is_one_body_compiled_twice_under_two_names():
    kernels = _batched_kernels()
    assert len(kernels) >= 15, sorted(kernels)
    for name, k in kernels.items():
        assert k.serial.py_func is k.__wrapped__, name
        assert k.parallel.py_func.__code__ is k.__wrapped__.__code__, name
        # Two cache files: numba keys its cache on the name, not on the parallel option.
        assert k.parallel.py_func.__qualname__ == k.serial.py_func.__qualname__ + "__parallel", name
        assert k.parallel.targetoptions.get("parallel") and not k.serial.targetoptions.get("parallel"), name


_CHILD = r"""
import hashlib, sys
import numpy as np
from ecs_loco.bench import crowd
from ecs_loco.components import Transform, TipConstraint
sim, _ = crowd(int(sys.argv[1]), seed=3)
h = hashlib.sha256()
for _ in range(int(sys.argv[2])):
    sim.step()
    w = sim.world
    for a in (w.joints, w.body[Transform].position, w.body[Transform].rotation,
              w.limb[TipConstraint].position, w.limb[TipConstraint].planted):
        h.update(np.ascontiguousarray(a).tobytes())
from ecs_loco.core.compiled import ik
print(h.hexdigest(), bool(ik.solve_two_bone_into.parallel.signatures))
"""


def _walk(threads: str, rows: str) -> tuple[str, str]:
    env = {**os.environ, "NUMBA_NUM_THREADS": threads, "ECS_LOCO_PARALLEL_ROWS": rows}
    env.pop("ECS_LOCO_JIT", None)
    out = subprocess.run([sys.executable, "-c", _CHILD, "4", "60"], env=env, capture_output=True, text=True,
                         timeout=600, check=True).stdout.split()
    return out[0], out[1]


@pytest.mark.slow
def test_a_crowd_walks_the_same_bits_on_one_thread_two_threads_and_the_serial_builds():
    one, ran1 = _walk("1", "1")
    two, ran2 = _walk("2", "1")
    serial, ran_serial = _walk("2", str(10**9))
    assert (ran1, ran2, ran_serial) == ("True", "True", "False")
    assert one == two == serial
