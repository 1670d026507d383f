"""Packed columns: Field descriptors, Table, Packed and pack() (ecs_loco.core.columns)."""

from __future__ import annotations

import copy
import re

import numpy as np
import pytest

from ecs_loco.core.columns import Field, Packed, Table, finite_in_range, pack

#: Values that are stored and read back must match to float round-off.
ATOL_EXACT = 1e-12


class Probe(Packed):
    """A component of the tests' own: one field of each kind the columns support."""

    __slots__ = ("label",)
    speed = Field(default=2.5)
    ratio = Field(default=0.5, check=finite_in_range(0.0, 1.0))
    gap = Field(default=1.0, check=finite_in_range(0.0, 5.0, lo_open=True))
    offset = Field(shape=(3,), default=0.0)
    frame = Field(shape=(2, 2), default=1.0)
    active = Field(dtype=np.bool_, default=True)
    mask = Field(shape=(4,), dtype=np.bool_, default=False)
    count = Field(dtype=np.int64, default=3)

    def __init__(self, label: str = "", **values) -> None:
        super().__init__(**values)
        self.label = label


class ProbeChild(Probe):
    """A subclass adds a field and keeps its parent's."""

    __slots__ = ()
    extra = Field(default=-1.0)


def packed_probes(n: int) -> tuple[list[Probe], Table]:
    probes = [Probe(label=f"p{i}", speed=float(i), offset=(i, 10.0 * i, 100.0 * i)) for i in range(n)]
    return probes, pack(Probe, probes)


# ---------------------------------------------------------------- defaults and reads


def test_a_fresh_component_reads_every_field_default_from_its_own_one_row_table():
    p = Probe()
    assert p._table.n == 1 and p._row == 0
    assert p.speed == pytest.approx(2.5, abs=ATOL_EXACT)
    assert p.ratio == pytest.approx(0.5, abs=ATOL_EXACT)
    assert p.gap == pytest.approx(1.0, abs=ATOL_EXACT)
    np.testing.assert_array_equal(p.offset, np.zeros(3))
    np.testing.assert_array_equal(p.frame, np.ones((2, 2)))
    assert p.active is True
    np.testing.assert_array_equal(p.mask, np.zeros(4, bool))
    assert p.count == 3


def test_two_fresh_components_do_not_share_storage():
    a, b = Probe(), Probe()
    a.speed = 7.0
    a.offset[1] = 4.0
    assert b.speed == pytest.approx(2.5, abs=ATOL_EXACT)
    np.testing.assert_array_equal(b.offset, np.zeros(3))
    assert a._table is not b._table


def test_fields_lists_the_declared_fields_in_order_and_a_subclass_inherits_them():
    assert list(Probe.fields()) == ["speed", "ratio", "gap", "offset", "frame", "active", "mask", "count"]
    assert list(ProbeChild.fields()) == [*Probe.fields(), "extra"]
    child = ProbeChild(extra=2.0, speed=1.0)
    assert child.extra == pytest.approx(2.0, abs=ATOL_EXACT)
    assert child.speed == pytest.approx(1.0, abs=ATOL_EXACT)
    assert set(child._table.columns) == set(ProbeChild.fields())


def test_fields_returns_a_copy_that_callers_cannot_use_to_change_the_class():
    f = Probe.fields()
    f.pop("speed")
    assert "speed" in Probe.fields()


def test_a_field_names_its_owner_and_attribute_and_the_class_attribute_is_the_descriptor():
    f = Probe.__dict__["offset"]
    assert isinstance(Probe.offset, Field)
    assert (f.owner, f.name, f.shape, f.dtype) == ("Probe", "offset", (3,), np.dtype(np.float64))


def test_scalar_fields_read_as_python_floats_bools_and_ints_not_numpy_scalars():
    p = Probe(speed=3, active=np.bool_(False), count=np.int64(9))
    assert type(p.speed) is float
    assert type(p.ratio) is float
    assert type(p.active) is bool
    assert type(p.count) is int
    assert p.speed == 3.0 and p.active is False and p.count == 9


def test_keyword_values_given_to_the_constructor_are_stored():
    p = Probe(speed=-4.0, ratio=1.0, offset=[1.0, 2.0, 3.0], active=False, mask=[True, False, True, False])
    assert p.speed == pytest.approx(-4.0, abs=ATOL_EXACT)
    assert p.ratio == pytest.approx(1.0, abs=ATOL_EXACT)
    np.testing.assert_allclose(p.offset, [1.0, 2.0, 3.0], atol=ATOL_EXACT)
    assert p.active is False
    np.testing.assert_array_equal(p.mask, [True, False, True, False])


def test_a_vector_field_reads_as_a_view_of_its_row_so_writing_into_it_changes_the_component():
    p = Probe()
    v = p.offset
    assert np.shares_memory(v, p._table.columns["offset"])
    v[2] = 5.0
    assert p.offset[2] == pytest.approx(5.0, abs=ATOL_EXACT)


def test_setting_a_vector_field_copies_the_value_rather_than_keeping_the_callers_array():
    src = np.array([1.0, 2.0, 3.0])
    p = Probe(offset=src)
    src[:] = 0.0
    np.testing.assert_allclose(p.offset, [1.0, 2.0, 3.0], atol=ATOL_EXACT)


def test_table_exposes_columns_as_attributes_and_raises_attribute_error_for_unknown_names():
    t = Table(Probe.fields(), 4)
    assert t.speed.shape == (4,) and t.offset.shape == (4, 3) and t.frame.shape == (4, 2, 2)
    assert t.mask.dtype == np.bool_ and t.count.dtype == np.int64
    np.testing.assert_array_equal(t.speed, np.full(4, 2.5))
    with pytest.raises(AttributeError):
        t.nonexistent  # noqa: B018


# ---------------------------------------------------------------- pack


def test_pack_moves_fresh_instances_into_one_table_in_the_given_order_with_their_values():
    probes = [Probe(speed=float(i), offset=(i, -i, 2 * i), active=bool(i % 2)) for i in range(5)]
    order = [3, 0, 4, 1, 2]
    table = pack(Probe, [probes[i] for i in order])
    assert table.n == 5
    for row, i in enumerate(order):
        assert probes[i]._table is table and probes[i]._row == row
        assert table.speed[row] == pytest.approx(float(i), abs=ATOL_EXACT)
        np.testing.assert_allclose(table.offset[row], [i, -i, 2 * i], atol=ATOL_EXACT)
        assert bool(table.active[row]) is bool(i % 2)
        assert probes[i].speed == pytest.approx(float(i), abs=ATOL_EXACT)


def test_after_pack_writing_through_a_component_changes_the_shared_column():
    probes, table = packed_probes(3)
    probes[1].speed = 42.0
    probes[2].offset = (7.0, 8.0, 9.0)
    probes[0].offset[0] = -1.0
    np.testing.assert_allclose(table.speed, [0.0, 42.0, 2.0], atol=ATOL_EXACT)
    np.testing.assert_allclose(table.offset[2], [7.0, 8.0, 9.0], atol=ATOL_EXACT)
    assert table.offset[0, 0] == pytest.approx(-1.0, abs=ATOL_EXACT)


def test_after_pack_writing_the_shared_column_is_seen_through_the_components():
    probes, table = packed_probes(3)
    table.speed[:] = [5.0, 6.0, 7.0]
    table.offset[1] += 1.0
    table.active[2] = False
    assert [p.speed for p in probes] == pytest.approx([5.0, 6.0, 7.0], abs=ATOL_EXACT)
    np.testing.assert_allclose(probes[1].offset, [2.0, 11.0, 101.0], atol=ATOL_EXACT)
    assert probes[2].active is False and probes[0].active is True


def test_after_pack_a_vector_view_aliases_the_shared_column_row():
    probes, table = packed_probes(3)
    for i, p in enumerate(probes):
        for j in range(3):
            assert np.shares_memory(p.offset, table.offset[j]) == (i == j)
    probes[1].offset[:] = 3.0
    np.testing.assert_allclose(table.offset[1], [3.0, 3.0, 3.0], atol=ATOL_EXACT)
    np.testing.assert_allclose(table.offset[0], [0.0, 0.0, 0.0], atol=ATOL_EXACT)


def test_repacking_keeps_the_values_of_already_packed_and_new_instances_in_the_new_order():
    old, _ = packed_probes(4)
    old[2].speed = 20.0  # written after the first pack: must survive the second
    new = [Probe(speed=-1.0, offset=(9.0, 9.0, 9.0)), Probe(speed=-2.0, active=False)]
    order = [new[0], old[3], old[0], new[1], old[2], old[1]]
    expected_speed = [-1.0, 3.0, 0.0, -2.0, 20.0, 1.0]
    expected_offset = [p.offset.copy() for p in order]
    expected_active = [p.active for p in order]
    table = pack(Probe, order)
    np.testing.assert_allclose(table.speed, expected_speed, atol=ATOL_EXACT)
    np.testing.assert_allclose(table.offset, expected_offset, atol=ATOL_EXACT)
    assert table.active.tolist() == expected_active
    for row, p in enumerate(order):
        assert p._table is table and p._row == row
        assert p.speed == pytest.approx(expected_speed[row], abs=ATOL_EXACT)


def test_repacking_a_subset_leaves_the_dropped_instance_readable_on_its_old_table():
    probes, old_table = packed_probes(3)
    table = pack(Probe, [probes[2], probes[0]])
    np.testing.assert_allclose(table.speed, [2.0, 0.0], atol=ATOL_EXACT)
    assert probes[1]._table is old_table
    assert probes[1].speed == pytest.approx(1.0, abs=ATOL_EXACT)
    probes[0].speed = 99.0
    assert old_table.speed[0] == pytest.approx(0.0, abs=ATOL_EXACT)


def test_a_view_held_across_a_repack_still_points_at_the_old_table():
    probes, _ = packed_probes(2)
    held = probes[0].offset
    pack(Probe, [probes[1], probes[0]])
    probes[0].offset = (5.0, 5.0, 5.0)
    np.testing.assert_allclose(held, [0.0, 0.0, 0.0], atol=ATOL_EXACT)
    np.testing.assert_allclose(probes[0].offset, [5.0, 5.0, 5.0], atol=ATOL_EXACT)


def test_packing_no_instances_gives_an_empty_table_with_correctly_shaped_columns():
    table = pack(Probe, [])
    assert table.n == 0
    assert table.offset.shape == (0, 3) and table.frame.shape == (0, 2, 2) and table.mask.shape == (0, 4)


def test_pack_copies_values_so_the_new_table_does_not_share_memory_with_the_old_one():
    probes, old_table = packed_probes(3)
    table = pack(Probe, probes)
    for name in Probe.fields():
        assert not np.shares_memory(table.columns[name], old_table.columns[name])
    old_table.speed[:] = -5.0
    assert [p.speed for p in probes] == pytest.approx([0.0, 1.0, 2.0], abs=ATOL_EXACT)


# ---------------------------------------------------------------- validation


def _message_names(exc: pytest.ExceptionInfo, label: str, value) -> bool:
    text = str(exc.value)
    return label in text and repr(value) in text


@pytest.mark.parametrize(
    "field, value",
    [
        ("speed", float("nan")),
        ("speed", float("inf")),
        ("speed", -float("inf")),
        ("offset", [0.0, float("nan"), 0.0]),
        ("frame", [[1.0, 0.0], [0.0, float("inf")]]),
    ],
)
def test_a_non_finite_value_is_rejected_with_a_message_naming_the_field_and_the_value(field, value):
    p = Probe()
    with pytest.raises(ValueError) as exc:
        setattr(p, field, value)
    assert _message_names(exc, f"Probe.{field}", value)
    assert "finite" in str(exc.value)


@pytest.mark.parametrize(
    "field, value",
    [
        ("speed", [1.0, 2.0]),
        ("offset", [1.0, 2.0]),
        ("offset", [[1.0, 2.0, 3.0]]),
        ("offset", 1.0),
        ("frame", [1.0, 2.0, 3.0, 4.0]),
    ],
)
def test_a_value_of_the_wrong_shape_is_rejected_with_a_message_naming_the_field_the_value_and_the_shape(field, value):
    p = Probe()
    with pytest.raises(ValueError) as exc:
        setattr(p, field, value)
    assert _message_names(exc, f"Probe.{field}", value)
    assert str(Probe.fields()[field].shape) in str(exc.value)


@pytest.mark.parametrize(
    "field, value",
    [
        ("speed", "fast"),
        ("speed", 1 + 2j),
        ("offset", ["a", "b", "c"]),
        ("active", 0.5),
        ("active", "yes"),
        ("active", None),
        ("ratio", "0.5"),
        ("ratio", True),
        ("gap", None),
    ],
)
def test_a_value_of_the_wrong_type_is_rejected_with_a_type_error_naming_the_field_and_the_value(field, value):
    p = Probe()
    with pytest.raises(TypeError) as exc:
        setattr(p, field, value)
    assert _message_names(exc, f"Probe.{field}", value)


@pytest.mark.parametrize(
    "field, value",
    [("ratio", -0.001), ("ratio", 1.001), ("ratio", 1e300), ("gap", 0.0), ("gap", -1.0), ("gap", 5.5)],
)
def test_a_value_outside_the_checked_range_is_rejected_naming_the_field_the_value_and_the_range(field, value):
    p = Probe()
    with pytest.raises(ValueError) as exc:
        setattr(p, field, value)
    assert _message_names(exc, f"Probe.{field}", value)
    assert re.search(r"[\[(]0\.0, \d\.0\]", str(exc.value))


@pytest.mark.parametrize(
    "field, value",
    [("ratio", 0.0), ("ratio", 1.0), ("ratio", np.float32(0.25)), ("ratio", 1), ("gap", 1e-9), ("gap", 5.0)],
)
def test_values_on_the_closed_ends_of_a_checked_range_are_accepted(field, value):
    p = Probe()
    setattr(p, field, value)
    assert getattr(p, field) == pytest.approx(float(value), abs=ATOL_EXACT)


def test_a_rejected_value_leaves_the_stored_value_unchanged():
    probes, table = packed_probes(2)
    with pytest.raises(ValueError):
        probes[1].offset = (1.0, float("nan"), 1.0)
    with pytest.raises(ValueError):
        probes[1].ratio = 2.0
    with pytest.raises(TypeError):
        probes[1].active = "no"
    np.testing.assert_allclose(table.offset[1], [1.0, 10.0, 100.0], atol=ATOL_EXACT)
    assert probes[1].ratio == pytest.approx(0.5, abs=ATOL_EXACT)
    assert probes[1].active is True


def test_an_unknown_keyword_raises_a_type_error_naming_the_class_and_the_keyword():
    with pytest.raises(TypeError, match=r"Probe has no field 'sped'"):
        Probe(sped=1.0)


def test_an_invalid_keyword_value_at_construction_raises_like_an_assignment():
    with pytest.raises(ValueError, match=r"Probe\.ratio"):
        Probe(ratio=3.0)


def test_finite_in_range_rejects_bools_and_returns_a_python_float():
    check = finite_in_range(-1.0, 1.0)
    with pytest.raises(TypeError, match=r"X\.y must be a real number, got True"):
        check("X.y", True)
    out = check("X.y", np.float32(0.5))
    assert type(out) is float and out == pytest.approx(0.5, abs=ATOL_EXACT)


# ---------------------------------------------------------------- as_dict and repr


def test_as_dict_holds_every_field_with_scalars_as_python_values():
    p = Probe(speed=1.25, offset=(1.0, 2.0, 3.0), active=False)
    d = p.as_dict()
    assert list(d) == list(Probe.fields())
    assert d["speed"] == pytest.approx(1.25, abs=ATOL_EXACT) and type(d["speed"]) is float
    assert d["active"] is False and type(d["count"]) is int
    np.testing.assert_allclose(d["offset"], [1.0, 2.0, 3.0], atol=ATOL_EXACT)


def test_as_dict_copies_so_changing_the_result_or_the_component_does_not_affect_the_other():
    probes, table = packed_probes(2)
    d = probes[1].as_dict()
    assert not np.shares_memory(d["offset"], table.offset)
    d["offset"][:] = -7.0
    d["mask"][:] = True
    np.testing.assert_allclose(probes[1].offset, [1.0, 10.0, 100.0], atol=ATOL_EXACT)
    assert not probes[1].mask.any()
    probes[1].offset = (0.0, 0.0, 0.0)
    np.testing.assert_allclose(d["offset"], [-7.0, -7.0, -7.0], atol=ATOL_EXACT)


def test_repr_names_the_class_and_every_field_with_its_value():
    text = repr(Probe(speed=1.5))
    assert text.startswith("Probe(") and "speed=1.5" in text
    for name in Probe.fields():
        assert f"{name}=" in text


# ---------------------------------------------------------------- known bugs


def test_an_unchecked_float_field_rejects_a_numeric_string_as_the_wrong_type():
    p = Probe()
    with pytest.raises(TypeError, match=r"Probe\.speed"):
        p.speed = "1.5"


def test_a_bool_vector_of_the_wrong_shape_is_rejected_with_a_message_naming_the_value():
    p = Probe()
    value = [True, False]
    with pytest.raises(ValueError) as exc:
        p.mask = value
    assert _message_names(exc, "Probe.mask", value)


def test_an_integer_field_rejects_a_fractional_value_rather_than_truncating_it():
    p = Probe()
    with pytest.raises((TypeError, ValueError), match=r"Probe\.count"):
        p.count = 1.5


def test_a_component_can_be_deep_copied_into_an_independent_one():
    p = Probe(speed=4.0, offset=(1.0, 2.0, 3.0))
    q = copy.deepcopy(p)
    q.offset = (0.0, 0.0, 0.0)
    assert q.speed == pytest.approx(4.0, abs=ATOL_EXACT)
    np.testing.assert_allclose(p.offset, [1.0, 2.0, 3.0], atol=ATOL_EXACT)
