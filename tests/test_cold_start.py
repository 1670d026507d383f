"""A start with no numba cache: the kernels compiled in a background process while the ticks run on numpy.

The background process here is a stand-in (a Python that exits at once, or sleeps), so these tests
compile nothing; what they check is the hold and the switch back, and that a walk switched from the
numpy kernels to the compiled ones between two ticks is the walk either path gives alone.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco.bench import crowd, targets  # noqa: E402
from ecs_loco.bench.compile_cost import fill_cache  # noqa: E402
from ecs_loco.bench.compile_cost import main as compile_cost_main  # noqa: E402
from ecs_loco.components import TipConstraint, Transform  # noqa: E402
from ecs_loco.core import jit  # noqa: E402
from ecs_loco.core.compiled.vec import frozen, frozen_c  # noqa: E402


@pytest.fixture
def empty_cache(tmp_path, monkeypatch):
    """An empty numba cache directory for this process (nothing compiled before), the kernels switched on."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    previous = jit.set_enabled(True)
    yield tmp_path
    while jit.background_done() is False:
        time.sleep(0.01)
    jit.set_enabled(previous)


def _wait() -> bool | None:
    deadline = time.monotonic() + 30.0
    while (done := jit.background_done()) is False and time.monotonic() < deadline:
        time.sleep(0.01)
    return done


def test_the_ticks_run_on_numpy_while_the_background_compile_runs_then_on_the_compiled_kernels(empty_cache):
    assert jit.background_done() is None
    assert jit.compile_in_background([sys.executable, "-c", "import time; time.sleep(0.3)"]) is True
    assert jit.ENABLED is False and jit.backend() == "numpy"
    with pytest.raises(RuntimeError, match="already running"):
        jit.compile_in_background([sys.executable, "-c", "pass"])
    assert _wait() is True
    assert jit.ENABLED is True
    assert jit.background_done() is None


def test_a_failed_background_compile_still_switches_the_compiled_kernels_back_on(empty_cache):
    assert jit.compile_in_background([sys.executable, "-c", "raise SystemExit(3)"]) is True
    assert _wait() is True
    assert jit.ENABLED is True


def test_nothing_compiles_in_the_background_once_the_cache_holds_kernels(empty_cache):
    jit.mark_filled()
    assert (empty_cache / jit.FILLED_MARKER).read_text() == jit.cache_stamp()
    assert jit.compile_in_background([sys.executable, "-c", "pass"]) is False
    assert jit.ENABLED is True and jit.background_done() is None


def test_a_cache_left_half_filled_by_an_early_exit_still_compiles_in_the_background(empty_cache):
    (empty_cache / "kernel-1.py311.nbi").write_bytes(b"")
    assert jit.compiled_before() is False
    assert jit.compile_in_background([sys.executable, "-c", "pass"]) is True
    assert _wait() is True


def test_a_fill_of_other_kernel_sources_does_not_count_as_compiled(empty_cache):
    (empty_cache / jit.FILLED_MARKER).write_text("0" * 64)
    assert jit.compiled_before() is False
    jit.mark_filled()
    assert jit.compiled_before() is True


def test_nothing_compiles_in_the_background_on_the_numpy_kernels(empty_cache):
    with jit.use(False):
        assert jit.compile_in_background([sys.executable, "-c", "pass"]) is False
        assert jit.background_done() is None


@pytest.mark.parametrize("command", ["python -c pass", [], [sys.executable, 3]])
def test_the_background_command_must_be_a_list_of_strings(command):
    with pytest.raises(TypeError, match="command must be a non-empty sequence of strings"):
        jit.compile_in_background(command)


def test_filling_the_cache_takes_a_whole_number_of_ticks():
    with pytest.raises(ValueError, match="ticks must be an int of at least 1, got 0"):
        fill_cache(0)


def test_frozen_inputs_are_read_only_views_with_the_same_values():
    a = np.arange(12.0).reshape(4, 3)
    f = frozen(a)
    assert not f.flags.writeable and a.flags.writeable and np.shares_memory(a, f)
    assert frozen(f) is f
    column = frozen_c(a[:, 1])
    assert column.flags.c_contiguous and not column.flags.writeable
    assert np.array_equal(column, a[:, 1])


def _state(sim):
    w = sim.world
    return [np.array(x).tobytes() for x in (w.joints, w.body[Transform].position, w.body[Transform].rotation,
                                             w.limb[TipConstraint].position, w.limb[TipConstraint].planted)]


def test_a_walk_switched_to_the_compiled_kernels_between_ticks_is_the_walk_of_either_path():
    def walk(compiled_from: int) -> list[bytes]:
        sim, _ = crowd(3, 0, creature="spider")
        for t in range(60):
            with jit.use(t >= compiled_from):
                sim.step(1)
        state = _state(sim)
        sim.close()
        return state

    numpy_only, compiled_only, switched = walk(60), walk(0), walk(25)
    assert switched == numpy_only == compiled_only


def test_the_cold_start_target_reads_the_launch_that_compiles_in_the_background_when_the_run_has_one():
    boot = {"numpy": {"first_tick_s": 9.0}, "cold": {"first_tick_s": 27.0}, "warm": {"first_tick_s": 8.5},
            "background": {"first_tick_s": 11.0, "compiled_s": 31.0}}
    got = {t["target"]: (t["measured"], t["met"]) for t in targets.evaluate({"startup": boot})}
    assert got["cold start"] == (11.0, True) and got["warm start over numpy"] == (-0.5, True)
    del boot["background"]
    assert {t["target"]: t["measured"] for t in targets.evaluate({"startup": boot})}["cold start"] == 27.0


def test_the_fill_process_may_only_lower_its_priority(capsys):
    with pytest.raises(SystemExit):
        compile_cost_main(["--fill", "--nice", "-1"])
    assert "--nice must be at least 0, got -1" in capsys.readouterr().err
