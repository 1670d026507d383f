"""Movement's common case (:mod:`ecs_loco.core.full_move`): the same bits as the numpy path, and a screen that is sure.

The compiled pass runs the ticks where single leaders move in full with nothing blocked and no
margin to measure; every other tick falls back to the numpy path. Walks with the pass on and off
must give the same bits over ticks of both kinds, and the margin screen may call a move clear only
where the exact rule (``MarginBound.lower`` and ``schedule.move_screen``) checks nothing.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.bench import crowd
from ecs_loco.components import AwarenessCircle, Body, Motion, MovementIntent, Target
from ecs_loco.core import full_move, jit, schedule
from ecs_loco.systems import movement

pytest.importorskip("numba")

from lockstep import Lockstep  # noqa: E402

PASS = "full_move"
_RUN = movement.Movement._move_in_full


TWINS = ("ecs_loco.core.full_move.full_motion", "ecs_loco.core.full_move.full_reach",
         "ecs_loco.core.full_move.margin_screen_clear")


@pytest.mark.parametrize(("n", "intent", "creature"), [
    (1, None, "spider"), (4, None, "spider"), (1, {"turn": 1.0, "forward": 0.6}, "spider"),
    (1, {"strafe": 1.0, "forward": 0.0}, "spider"),
    # Quadrupeds: the autopilot's walk does not crawl (the pass takes it); a slow walk crawls (it falls back).
    (2, None, "mech_spider"), (1, {"forward": 0.3, "strafe": 0.0}, "mech_spider"),
    # A chain: its sections follow the head, or are carried sideways beside it while it strafes.
    (1, None, "centipede"), (1, {"strafe": 1.0, "forward": 0.0}, "centipede")])
def test_movement_gives_the_same_bits_with_its_compiled_common_case_on_and_off(n, intent, creature, monkeypatch):
    """Two copies of a crowd of ``n`` ``creature`` in lock step, the pass off in the first, compared every tick;
    counts the ticks the pass took (per copy) and its twins' calls."""
    took: dict[bool, list[bool]] = {True: [], False: []}
    calls = dict.fromkeys(TWINS, 0)
    for name in TWINS:
        def twin(*args, _name=name, _compiled=jit.TWINS[name].compiled):
            calls[_name] += 1
            return _compiled(*args)
        monkeypatch.setattr(jit.TWINS[name], "compiled", twin)

    def counted(self, w):
        done = _RUN(self, w)
        took[jit.PASSES[PASS].enabled].append(done)
        return done

    def hold(sim):
        if intent is not None and pair.ticks >= 20:  # the autopilot's walk first, then the intent held
            I = sim.world.body[MovementIntent]
            for k, v in intent.items():
                getattr(I, k)[:] = v

    monkeypatch.setattr(movement.Movement, "_move_in_full", counted)
    # A shortened move's screen (``short_move``) asks the margin screen too: off here, so the calls counted
    # are the pass's.
    with jit.use(True), jit.without("short_move"):
        pair = Lockstep(lambda: crowd(n, seed=0, creature=creature), PASS)
        pair.step(150, before=hold)
        pair.close()
    off, on = took[False], took[True]
    assert not off  # switched off, the pass is never asked
    assert any(on), "the walk should take the compiled pass on some ticks"
    # Movement's columns are what the twins take (their ``applies``): the pass runs compiled, not on references.
    # Every tick the pass took ran all three compiled; a tick it dropped ran at most the first two.
    assert calls[TWINS[0]] == calls[TWINS[1]] and sum(on) <= calls[TWINS[2]] <= calls[TWINS[1]], calls
    if intent is None and creature == "spider":  # the autopilot's walk over the hills shortens some moves
        assert not all(on)
    if creature == "mech_spider" and intent is not None:  # the crawl's ticks fall back
        assert not all(on[20:])


def _exact_check(args) -> np.ndarray:
    """``move_screen``'s ``check`` ``(G,)`` from :func:`full_move.margin_screen_clear`'s arguments, as Movement asks it."""
    (lg, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity, dt, length, sprint, speed,
     mult, weight, gait, fraction, footprint, stable, static) = args
    G = len(margin)
    gone = was_planted & ~(planted & (tip[:, 0] == was_at[:, 0]) & (tip[:, 2] == was_at[:, 1]))
    intact = np.bincount(lg, weights=gone, minlength=G) == 0
    bound = np.maximum(margin[:, 0] - np.hypot(com[:, 0] - margin_at[:, 0, 0], com[:, 2] - margin_at[:, 0, 1]),
                       margin[:, 1] - np.hypot(com[:, 0] - margin_at[:, 1, 0], com[:, 2] - margin_at[:, 1, 1]))
    m0 = np.where(np.isfinite(margin[:, 0]) & intact, bound, -np.inf)
    strength = schedule.asked_gate_strength(np.arange(G), length, sprint, speed, mult, weight, gait)
    d = velocity * dt
    step = np.hypot(d[:, 0], d[:, 2])
    check, *_ = schedule.move_screen(lg, planted & ~held, held, m0, strength, fraction, footprint, step, stable,
                                     static)
    return check


@pytest.mark.parametrize("seed", range(6))
def test_the_margin_screen_is_clear_only_where_the_exact_screen_checks_nothing(seed):
    rng = np.random.default_rng(seed)
    G, per = 200, 6
    lg = np.repeat(np.arange(G), per)
    L = len(lg)
    tip = rng.normal(size=(L, 3))
    planted = rng.random(L) < 0.85
    held = rng.random(L) < 0.01
    com = rng.normal(size=(G, 3)) * 0.1
    margin_at = com[:, None, [0, 2]] + 0.02 * rng.normal(size=(G, 2, 2))
    velocity = rng.normal(size=(G, 3))
    dt = 1.0 / 60.0
    length, speed, mult, weight = rng.uniform(0, 1.5, G), rng.uniform(0.5, 2, G), rng.uniform(1, 2.5, G), np.ones(G)
    fraction, footprint = rng.uniform(0.05, 0.3, G), rng.uniform(0.3, 1.0, G)
    cols = (length, rng.random(G) < 0.3, speed, mult, weight, rng.random(G) < 0.5, fraction, footprint,
            np.ones(G, bool), np.ones(G, bool))
    # Margins round the threshold: the need less what the bound loses to the distance and the move.
    strength = schedule.asked_gate_strength(np.arange(G), *cols[:6])
    need = 0.5 * schedule.required_margin(strength, fraction, footprint)
    far = np.hypot(com[:, 0] - margin_at[:, 0, 0], com[:, 2] - margin_at[:, 0, 1])
    edge = need + far + np.hypot(velocity[:, 0] * dt, velocity[:, 2] * dt)
    margin = np.stack([edge + rng.choice([-1e-3, -1e-12, 0.0, 1e-15, 1e-9, 1e-3], G), np.full(G, -np.inf)], axis=1)
    args = (lg, planted, held, planted.copy(), tip[:, [0, 2]].copy(), tip, margin, margin_at, com, velocity, dt,
            *cols)
    exact = _exact_check(args)
    for flag in (False, True):
        with jit.use(flag):
            clear = full_move.margin_screen_clear(*args)
        assert not (clear and exact.any())
    # Each group alone: clear wherever its margin is well above the edge and it is not waiting.
    sure = (margin[:, 0] - edge > 1e-6) & (np.bincount(lg, weights=held, minlength=G) == 0)
    for g in np.flatnonzero(exact | sure)[:40]:
        rows = lg == g
        one = (np.zeros(rows.sum(), np.int64), *(a[rows] for a in args[1:6]),
               *(a[g:g + 1] for a in args[6:10]), dt, *(a[g:g + 1] for a in args[11:]))
        for flag in (False, True):
            with jit.use(flag):
                clear = full_move.margin_screen_clear(*one)
            assert clear != bool(_exact_check(one)[0]) or not clear
            if sure[g]:
                assert clear


def test_bad_shapes_and_indices_raise_on_either_kernels():
    B, L = 2, 4
    R = np.broadcast_to(np.eye(3), (B, 3, 3)).copy()
    pos = np.zeros((B, 3))
    rows = np.zeros((L, 3))
    lb = np.array([0, 0, 1, 1])
    trig = np.array([np.ones(B), np.zeros(B)])
    reach_args = [R, pos, trig, trig, trig, pos, lb, rows, np.ones(L, bool), rows, rows, np.ones(B), np.ones(L),
                  np.zeros(L), 0.05, np.arange(B), np.empty((B, 3, 3)), np.empty((L, 3))]
    for flag in (False, True):
        with jit.use(flag):
            bad = list(reach_args)
            bad[6] = np.array([0, 0, 1, 2])
            with pytest.raises(IndexError):
                full_move.full_reach(*bad)
            bad = list(reach_args)
            bad[17] = np.empty((L, 2))
            with pytest.raises(ValueError, match="hips_out"):
                full_move.full_reach(*bad)
            bad = list(reach_args)
            bad[3] = np.ones((2, B + 1))
            with pytest.raises(ValueError, match="pitch_trig"):
                full_move.full_reach(*bad)
            col = np.ones(B)
            motion = [col, col, np.zeros(B, bool), col, col, col, col, col, col, col, np.zeros((B, 3)), col, col,
                      col, col, 1.0 / 60.0, np.zeros((B, 3)), col, np.empty((B, 3)), np.empty(B), np.empty((3, 3)),
                      np.empty(B)]
            with pytest.raises(ValueError, match="pos_out"):
                full_move.full_motion(*motion)


@pytest.mark.parametrize(("n", "intent", "creature"), [
    (3, None, "spider"), (1, {"turn": 1.0, "forward": 0.6}, "spider"),
    (1, {"strafe": 1.0, "forward": 0.0}, "centipede")])
def test_blocked_arcs_and_foothold_slow_downs_take_the_compiled_pass_with_the_same_bits(n, intent, creature,
                                                                                       monkeypatch):
    """Ticks with blocked arcs (a sweep of blocked samples set before Movement reads them) move by the
    numpy path's slide and move, then the compiled reach and screen; ticks with a foothold slow-down
    (poor scores set on some targets) pass the eased scale to the compiled motion: bit for bit the numpy path's."""
    run, move_in_full = movement.Movement.run, movement.Movement._move_in_full
    ticks: dict[int, int] = {}
    taken: list[tuple[bool, bool]] = []  # (a body hit a blocked arc, a body slowed) on ticks the pass took

    def blocking(self, w):
        t = ticks[id(w)] = ticks.get(id(w), -1) + 1
        blocked = w.body[AwarenessCircle].blocked
        K = blocked.shape[1]
        if t % 5:  # every fifth tick as the ground leaves it
            k = (t // 7 + np.arange(w.B) * 3) % K
            blocked[:] = False
            blocked[np.arange(w.B), k] = True
            blocked[np.arange(w.B), (k + 1) % K] = True
        if t % 11 in (3, 4, 5):  # a poor foothold for a few ticks: the bodies slow, then ease back
            w.body[Body].adaptive_steps[:] = True
            w.limb[Target].score[::3] = 0.0
        run(self, w)

    def counted(self, w):
        done = move_in_full(self, w)
        if done:
            M = w.body[Motion]
            taken.append((bool(M.blocked.any()), bool((M.foothold_scale < 1.0).any())))
        return done

    def hold(sim):
        if intent is not None and pair.ticks >= 20:
            I = sim.world.body[MovementIntent]
            for k, v in intent.items():
                getattr(I, k)[:] = v

    monkeypatch.setattr(movement.Movement, "run", blocking)
    monkeypatch.setattr(movement.Movement, "_move_in_full", counted)
    with jit.use(True):
        pair = Lockstep(lambda: crowd(n, seed=0, creature=creature), PASS)
        pair.step(120, before=hold)
        pair.close()
    # Some tick the pass took had a body hit a blocked arc (its motion slid or stopped), and one a slow-down.
    assert any(hit for hit, _ in taken), "the pass should take a blocked tick"
    assert any(slow for _, slow in taken), "and a foothold slow-down's"


def test_the_slide_off_blocked_arcs_is_the_composition_of_the_arc_tests_bit_for_bit():
    """``arclimit.slide_off_blocked`` takes the samples' offsets once; the same bits as its two arc tests."""
    from ecs_loco.core.arclimit import direction_blocked, nearest_blocked_angle, slide_off_blocked
    from ecs_loco.core.vec import dot, norm
    rng = np.random.default_rng(0)
    for t in range(400):
        B, K = int(rng.integers(1, 12)), int(rng.choice([8, 16, 32]))
        blocked = rng.random((B, K)) < rng.choice([0.0, 0.05, 0.3, 1.0])
        local = rng.normal(size=(B, 3)) * rng.choice([1e-9, 1.0, 3.0])
        local[:, 1] = 0.0
        if t % 7 == 0:
            local[0] = 0.0
        moving, hw = rng.random(B) < 0.9, rng.uniform(0.0, 40.0, B)
        want, hit = local, np.zeros(B, bool)
        if blocked.any():
            half, angle = np.radians(hw), np.arctan2(local[:, 0], local[:, 2])
            hit = moving & direction_blocked(blocked, angle, half)
            if hit.any():
                wall = nearest_blocked_angle(blocked, angle)
                n = np.stack([np.sin(wall), np.zeros(B), np.cos(wall)], axis=-1)
                slid = local - np.maximum(dot(local, n), 0.0)[:, None] * n
                ok = (norm(slid) > 1e-6) & ~direction_blocked(blocked, np.arctan2(slid[:, 0], slid[:, 2]), half)
                want = np.where(hit[:, None], np.where(ok[:, None], slid, 0.0), local)
        got, got_hit = slide_off_blocked(blocked, local, moving, hw)
        assert got.tobytes() == want.tobytes() and got_hit.tobytes() == hit.tobytes(), t



@pytest.mark.parametrize(("n", "intent", "creature"), [
    (3, None, "spider"), (3, {"turn": 1.0, "forward": 1.0}, "spider"),
    (1, {"forward": 0.3, "strafe": 0.0}, "mech_spider"), (1, {"strafe": 1.0, "forward": 0.0}, "centipede")])
def test_a_shortened_moves_margin_screen_gives_the_same_bits_on_and_off(n, intent, creature, monkeypatch):
    """Two copies in lock step, the shortened move's compiled screen (``short_move``) off in the first: the
    moves it calls clear, and those it leaves to the exact rule, give the numpy path's bits."""
    from ecs_loco.systems import short_move
    clear, exact = short_move.margin_clear, short_move.exact_stability_scale
    seen = {"cleared": 0, "unsure": 0, "exact with the screen off": 0}

    def screened(*args):
        done = clear(*args)
        seen["cleared" if done else "unsure"] += 1
        return done

    def counted(w, d):
        if not jit.PASSES["short_move"].enabled:
            seen["exact with the screen off"] += 1
        return exact(w, d)

    def hold(sim):
        if intent is not None and pair.ticks >= 20:  # the autopilot's walk first, then the intent held
            I = sim.world.body[MovementIntent]
            for k, v in intent.items():
                getattr(I, k)[:] = v

    monkeypatch.setattr(short_move, "margin_clear", screened)
    monkeypatch.setattr(short_move, "exact_stability_scale", counted)
    with jit.use(True):
        pair = Lockstep(lambda: crowd(n, seed=0, creature=creature), "short_move")
        pair.step(150, before=hold)
        pair.close()
    assert seen["cleared"] > 0, seen  # some shortened move's screen was clear (the exact rule skipped)
    assert seen["exact with the screen off"] >= seen["cleared"] + seen["unsure"], seen
