"""LocomotionWorld.sync on real esper worlds: when it repacks, how rows are laid out, assembly errors."""

from __future__ import annotations

import re

import esper
import numpy as np
import pytest

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Follow,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco import Terrain, reference_creature, spawn_creature
from ecs_loco.systems.packing import BODY_COMPONENTS, LIMB_COMPONENTS, AssemblyError
from ecs_loco.systems.resources import LocomotionWorld

#: Values moved by a repack are copied, not recomputed: they match bit for bit.
ATOL_EXACT = 1e-12


LEFT_LEG = [[0.2, 0.0, 0.0], [0.6, 0.3, 0.0], [1.0, -0.5, 0.0]]
RIGHT_LEG = [[-x, y, z] for x, y, z in LEFT_LEG]


class Marker:
    """A component of the tests' own that no locomotion system knows about."""

    def __init__(self, value: float) -> None:
        self.value = value


@pytest.fixture
def terrain():
    return Terrain.flat(40.0)


@pytest.fixture
def world(ecs, terrain):
    return LocomotionWorld(terrain)


def spawn(name: str, terrain, x: float = 0.0, z: float = 0.0):
    return spawn_creature(reference_creature(name), terrain, x, z, 0.0, None)


def make_body(*, skip: type | None = None, position=(0.0, 0.5, 0.0), weight: float = 1.0) -> int:
    comps = [Body(), Transform(position), Motion(), MovementIntent(), Weight(weight), AwarenessCircle()]
    return esper.create_entity(*[c for c in comps if type(c) is not skip])


def make_limb(
    body: int, side: str = "left", *, opposite=None, neighbours=(), weight: float = 1.0, name: str = ""
) -> int:
    joints = LEFT_LEG if side == "left" else RIGHT_LEG
    limb = Limb(body, joints, side, opposite=opposite, neighbours=neighbours, name=name)
    return esper.create_entity(limb, TipConstraint(joints[-1]), Target(), Weight(weight))


def make_pair(body: int, *, weight: float = 1.0) -> tuple[int, int]:
    """A left/right limb pair on ``body``, each the other's opposite."""
    a = make_limb(body, "left", weight=weight)
    b = make_limb(body, "right", opposite=a, weight=weight)
    esper.component_for_entity(a, Limb).opposite = b
    return a, b


def limb_of(e: int) -> Limb:
    return esper.component_for_entity(e, Limb)


def snapshot(world: LocomotionWorld) -> dict:
    """Copies of every packed column, keyed by (table kind, component, field)."""
    out = {}
    for kind, tables in (("body", world.body), ("limb", world.limb)):
        for cls, table in tables.items():
            for name, col in table.columns.items():
                out[(kind, cls.__name__, name)] = col.copy()
    return out


def assert_same_values(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_allclose(a[key], b[key], atol=ATOL_EXACT, err_msg=str(key))


def names_entity(message: str, e: int) -> bool:
    return re.search(rf"(?<!\d){e}(?!\d)", message) is not None


# ---------------------------------------------------------------- when sync repacks


def test_the_first_sync_packs_a_creature_and_a_second_sync_with_no_change_does_nothing(world, terrain):
    spawn("spider", terrain)
    assert world.sync() is True
    gen = world.generation
    tables = {c: world.limb[c] for c in LIMB_COMPONENTS}
    for _ in range(3):
        assert world.sync() is False
    assert world.generation == gen
    assert all(world.limb[c] is tables[c] for c in LIMB_COMPONENTS)
    assert (world.B, world.L) == (1, 8)


def test_adding_a_creature_repacks_once_and_keeps_the_first_creatures_values(world, terrain):
    first = spawn("spider", terrain)
    world.sync()
    limb_weight = esper.component_for_entity(first.limbs[3], Weight)
    limb_weight.value = 4.5  # written between syncs: must survive the repack
    esper.component_for_entity(first.head, Transform).position = (1.0, 2.0, 3.0)
    before = snapshot(world)
    gen = world.generation

    second = spawn("alien_crab", terrain, x=10.0)
    assert world.sync() is True
    assert world.generation == gen + 1
    assert world.sync() is False
    assert world.generation == gen + 1
    assert (world.B, world.L) == (2, 12)

    # the first creature's rows come first (lower entity ids) and hold the same values
    for key, old in before.items():
        kind, _cls, _field = key
        n = len(old)
        cls = next(c for c in (*BODY_COMPONENTS, *LIMB_COMPONENTS) if c.__name__ == key[1])
        new = (world.body if kind == "body" else world.limb)[cls].columns[key[2]][:n]
        np.testing.assert_allclose(new, old, atol=ATOL_EXACT, err_msg=str(key))
    assert world.limb[Weight].value[world.limb_row[first.limbs[3]]] == pytest.approx(4.5, abs=ATOL_EXACT)
    np.testing.assert_allclose(world.body[Transform].position[0], [1.0, 2.0, 3.0], atol=ATOL_EXACT)
    assert world.body_row[second.head] == 1


def test_deleting_a_creature_repacks_once_and_keeps_the_remaining_creatures_values(world, terrain):
    first = spawn("spider", terrain)
    second = spawn("mech_spider", terrain, x=10.0)
    world.sync()
    keep = {e: esper.component_for_entity(e, TipConstraint).position.copy() for e in second.limbs}
    gen = world.generation

    for e in (*first.bodies, *first.limbs):
        esper.delete_entity(e, immediate=True)
    assert world.sync() is True
    assert world.generation == gen + 1
    assert world.sync() is False
    assert (world.B, world.L) == (1, 4)
    assert world.body_entities.tolist() == [second.head]
    assert world.limb_entities.tolist() == sorted(second.limbs)
    for e, pos in keep.items():
        np.testing.assert_allclose(world.limb[TipConstraint].position[world.limb_row[e]], pos, atol=ATOL_EXACT)


def test_unrelated_entities_and_components_neither_repack_nor_change_packed_values(world, terrain):
    c = spawn("spider", terrain)
    world.sync()
    before = snapshot(world)
    gen = world.generation
    tables = dict(world.body)

    esper.create_entity(Marker(1.0))
    assert world.sync() is False
    esper.add_component(c.head, Marker(2.0))
    assert world.sync() is False
    esper.create_entity(Weight(9.0), Transform((5.0, 5.0, 5.0)))  # a partial body is no body
    assert world.sync() is False

    assert world.generation == gen
    assert all(world.body[k] is tables[k] for k in tables)
    assert_same_values(before, snapshot(world))


def test_replacing_a_packed_component_repacks_with_the_new_instance(world, terrain):
    c = spawn("spider", terrain)
    world.sync()
    gen = world.generation
    esper.add_component(c.limbs[2], Weight(7.0))
    assert world.sync() is True
    assert world.generation == gen + 1
    assert world.limb[Weight].value[world.limb_row[c.limbs[2]]] == pytest.approx(7.0, abs=ATOL_EXACT)


# ---------------------------------------------------------------- row layout


def test_rows_are_grouped_by_body_and_ordered_by_entity_id(world):
    b1, b2, b3 = make_body(), make_body(), make_body()
    # limbs created interleaved between bodies, out of body order
    l3 = make_pair(b3)
    l1a = make_pair(b1)
    l2 = make_pair(b2)
    l1b = make_pair(b1)
    world.sync()

    assert world.body_entities.tolist() == [b1, b2, b3]
    assert world.limb_entities.tolist() == [*sorted(l1a + l1b), *sorted(l2), *sorted(l3)]
    assert world.limb_body.tolist() == [0, 0, 0, 0, 1, 1, 2, 2]
    assert world.limb_count.tolist() == [4, 2, 2]
    assert world.body_limb_start.tolist() == [0, 4, 6]
    assert world.body_row == {e: i for i, e in enumerate(world.body_entities.tolist())}
    assert world.limb_row == {e: i for i, e in enumerate(world.limb_entities.tolist())}


def test_after_sync_each_component_reads_and_writes_its_own_row_of_the_shared_columns(world, terrain):
    a = spawn("spider", terrain)
    b = spawn("centipede", terrain, x=10.0)
    world.sync()
    for k, e in enumerate((*a.limbs, *b.limbs)):
        w = esper.component_for_entity(e, Weight)
        w.value = 0.1 * (k % 10)
        row = world.limb_row[e]
        assert world.limb[Weight].value[row] == pytest.approx(0.1 * (k % 10), abs=ATOL_EXACT)
        assert np.shares_memory(esper.component_for_entity(e, Target).position, world.limb[Target].position)
    for e in (*a.bodies, *b.bodies):
        row = world.body_row[e]
        world.body[Body].step_size[row] = 0.25 + row
        assert esper.component_for_entity(e, Body).step_size == pytest.approx(0.25 + row, abs=ATOL_EXACT)


def test_a_limb_is_packed_under_its_body_and_its_rest_chain_is_copied(world, terrain):
    c = spawn("spider", terrain)
    world.sync()
    for e in c.limbs:
        limb = limb_of(e)
        row = world.limb_row[e]
        assert world.limb_body[row] == world.body_row[limb.body]
        j = limb.rest_joints
        np.testing.assert_allclose(world.rest_joints[row, : len(j)], j, atol=ATOL_EXACT)
        assert world.joint_count[row] == len(j)
        assert world.is_left[row] == (limb.side == "left")
        assert world.chain_length[row] == pytest.approx(limb.chain_length, abs=ATOL_EXACT)


# ---------------------------------------------------------------- links


def test_a_spiders_eight_limbs_pair_left_with_right_and_neighbours_map_to_the_same_rows(world, terrain):
    c = spawn("spider", terrain)
    world.sync()
    assert world.L == 8
    names = {}
    for e in c.limbs:
        limb = limb_of(e)
        row = world.limb_row[e]
        names[row] = limb.name
        opp = int(world.opposite[row])
        assert world.limb_entities[opp] == limb.opposite
        assert int(world.opposite[opp]) == row
        assert world.is_left[row] != world.is_left[opp]
        nb = [int(n) for n in world.neighbours[row] if n >= 0]
        assert [int(world.limb_entities[n]) for n in nb] == list(limb.neighbours)
        assert all(world.is_left[n] == world.is_left[row] for n in nb)
    pairs = {(names[r], names[int(world.opposite[r])]) for r in range(8) if world.is_left[r]}
    assert pairs == {("L1", "R1"), ("L2", "R2"), ("L3", "R3"), ("L4", "R4")}
    # front to hind on each side: L1-L2-L3-L4
    side_chains = {frozenset((names[r], names[int(n)])) for r in range(8) for n in world.neighbours[r] if n >= 0}
    assert frozenset(("L1", "L2")) in side_chains and frozenset(("L3", "L4")) in side_chains
    assert frozenset(("L1", "L3")) not in side_chains
    assert len(side_chains) == 6
    assert world.roll_pairs.shape == (4, 3) and world.pitch_pairs.shape == (6, 3)


def test_a_centipedes_seven_sections_follow_in_a_chain_and_neighbours_cross_sections(world, terrain):
    c = spawn("centipede", terrain)
    world.sync()
    assert (world.B, world.L) == (7, 14)
    rows = [world.body_row[e] for e in c.bodies]
    assert world.leader[rows[0]] == -1
    for s in range(1, 7):
        follow = esper.component_for_entity(c.bodies[s], Follow)
        assert follow.leader == c.bodies[s - 1]
        assert world.leader[rows[s]] == rows[s - 1]
        assert world.spacing[rows[s]] == pytest.approx(follow.spacing, abs=ATOL_EXACT)
    assert (world.chain_root == rows[0]).all()
    assert [lvl.tolist() for lvl in world.follow_levels] == [[rows[s]] for s in range(1, 7)]

    crossing = 0
    for e in c.limbs:
        row = world.limb_row[e]
        for n in world.neighbours[row]:
            if n < 0:
                continue
            assert world.is_left[n] == world.is_left[row]
            gap = abs(int(world.limb_body[n]) - int(world.limb_body[row]))
            assert gap == 1  # one pair per section: every neighbour is in the next or previous section
            crossing += 1
    assert crossing == 2 * 2 * 6  # 6 links per side, seen from both ends
    # a front-hind pair spanning two sections tilts both of them
    for a, b, body in world.pitch_pairs:
        assert body in (world.limb_body[a], world.limb_body[b])
    assert len(world.pitch_pairs) == 2 * 12


@pytest.mark.parametrize("creatures", [["spider"], ["centipede"], ["spider", "centipede", "mech_spider"]])
def test_conflicts_are_symmetric_and_contain_each_limbs_opposite_and_neighbours(world, terrain, creatures):
    for k, name in enumerate(creatures):
        spawn(name, terrain, x=12.0 * k - 12.0)
    world.sync()
    sets = [set(int(j) for j in row if j >= 0) for row in world.conflicts]
    for i, s in enumerate(sets):
        assert i not in s
        for j in s:
            assert i in sets[j], (i, j)
        assert int(world.opposite[i]) in s
        assert {int(n) for n in world.neighbours[i] if n >= 0} <= s


# ---------------------------------------------------------------- assembly errors


def _break_incomplete_body(terrain):
    body = make_body(skip=AwarenessCircle)
    a, b = make_pair(body)

    def fix():
        esper.add_component(body, AwarenessCircle())

    return a, fix


def _break_no_opposite(terrain):
    body = make_body()
    a = make_limb(body, "left", name="lonely")

    def fix():
        b = make_limb(body, "right", opposite=a)
        limb_of(a).opposite = b

    return a, fix


def _break_opposite_not_a_limb(terrain):
    body = make_body()
    a, b = make_pair(body)
    limb_of(a).opposite = body

    def fix():
        limb_of(a).opposite = b

    return a, fix


def _break_neighbour_not_a_limb(terrain):
    body = make_body()
    a, b = make_pair(body)
    marker = esper.create_entity(Marker(0.0))
    limb_of(b).neighbours = (marker,)

    def fix():
        limb_of(b).neighbours = ()

    return b, fix


def _break_opposite_on_another_body(terrain):
    body, other = make_body(), make_body()
    a, b = make_pair(body)
    c, d = make_pair(other)
    limb_of(a).opposite, limb_of(c).opposite = c, a

    def fix():
        limb_of(a).opposite, limb_of(c).opposite = b, d

    return a, fix


def _break_opposite_same_side(terrain):
    body = make_body()
    a, b = make_pair(body)
    limb_of(b).side = "left"

    def fix():
        limb_of(b).side = "right"

    return a, fix


def _break_follow_non_body(terrain):
    leader = make_body()
    body = make_body()
    make_pair(body)
    limb, _ = make_pair(leader)  # a well-paired limb: only the Follow is wrong
    esper.add_component(body, Follow(leader=limb, spacing=1.0))

    def fix():
        esper.add_component(body, Follow(leader=leader, spacing=1.0))

    return body, fix


def _break_follow_cycle(terrain):
    a, b = make_body(), make_body()
    esper.add_component(a, Follow(leader=b, spacing=1.0))
    esper.add_component(b, Follow(leader=a, spacing=1.0))

    def fix():
        esper.remove_component(a, Follow)

    return (a, b), fix


BREAKS = {
    "limb whose body lacks a body component": _break_incomplete_body,
    "limb with no opposite": _break_no_opposite,
    "opposite that is not a limb": _break_opposite_not_a_limb,
    "neighbour that is not a limb": _break_neighbour_not_a_limb,
    "opposite on another body": _break_opposite_on_another_body,
    "opposite on the same side": _break_opposite_same_side,
    "follow naming a non-body": _break_follow_non_body,
    "follow cycle": _break_follow_cycle,
}

@pytest.mark.parametrize("case", list(BREAKS))
def test_each_assembly_error_names_the_offending_entity(world, terrain, case):
    spawn("spider", terrain)
    world.sync()
    offender, _fix = BREAKS[case](terrain)
    with pytest.raises(AssemblyError) as exc:
        world.sync()
    assert isinstance(exc.value, ValueError)
    message = str(exc.value)
    if isinstance(offender, tuple):  # a cycle: any member of it
        assert any(names_entity(message, e) for e in offender), message
    else:
        assert names_entity(message, offender), message
    with pytest.raises(AssemblyError):  # still broken: raises again, no silent half-state
        world.sync()


@pytest.mark.parametrize(
    "case",
    list(BREAKS),
)
def test_after_an_assembly_error_the_previous_packed_state_is_intact_and_a_fixed_world_repacks(world, terrain, case):
    c = spawn("spider", terrain)
    world.sync()
    gen, B, L = world.generation, world.B, world.L
    bodies, limbs = world.body_entities.copy(), world.limb_entities.copy()
    tables = {**{("b", k): t for k, t in world.body.items()}, **{("l", k): t for k, t in world.limb.items()}}
    before = snapshot(world)

    _offender, fix = BREAKS[case](terrain)
    with pytest.raises(AssemblyError):
        world.sync()

    assert (world.generation, world.B, world.L) == (gen, B, L)
    np.testing.assert_array_equal(world.body_entities, bodies)
    np.testing.assert_array_equal(world.limb_entities, limbs)
    assert all((world.body if k[0] == "b" else world.limb)[k[1]] is t for k, t in tables.items())
    assert len(world.com) == world.B and len(world.footprint) == world.B and len(world.landed) == world.L
    assert_same_values(before, snapshot(world))
    # the spider's components still write through to the world's columns
    w = esper.component_for_entity(c.limbs[5], Weight)
    w.value = 3.25
    assert world.limb[Weight].value[world.limb_row[c.limbs[5]]] == pytest.approx(3.25, abs=ATOL_EXACT)

    fix()
    assert world.sync() is True
    assert world.generation == gen + 1
    assert world.B > B
    assert world.limb[Weight].value[world.limb_row[c.limbs[5]]] == pytest.approx(3.25, abs=ATOL_EXACT)
    assert len(world.com) == world.B and len(world.footprint) == world.B and len(world.landed) == world.L
    assert world.sync() is False
