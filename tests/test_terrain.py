"""Tests of the terrain module (ecs_loco.core.terrain).

Batched queries are checked against a scalar twin written in this file: plain
Python loops over obstacles using ``math``, one query point at a time.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecs_loco.core.terrain import SURFACE_TOLERANCE, Terrain

ATOL_EXACT = 1e-12  # metres: results that are exact up to rounding
ATOL_TWIN = 1e-9  # metres: batched kernel vs scalar twin (different operation order)
ATOL_UNIT = 1e-12  # dimensionless: unit-length and direction checks
ATOL_ANGLE_DEG = 1e-9  # degrees: slope angle recovered from a normal
ATOL_FD = 1e-6  # gradient from central differences of height_at (step FD_STEP)
FD_STEP = 1e-6  # metres
TINY = 1e-9  # metres: "just beside / just short of" a face, well above rounding

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


# --------------------------------------------------------------------------
# Scalar twin
# --------------------------------------------------------------------------


def _twin_cell(t: Terrain, x: float, z: float):
    """Corner samples and fractions of the (clamped) cell holding (x, z)."""
    H = t.heights
    nz, nx = H.shape
    x0, z0 = t.origin
    c = t.cell_size
    xc = min(max(x, x0), x0 + (nx - 1) * c)
    zc = min(max(z, z0), z0 + (nz - 1) * c)
    u = (xc - x0) / c
    v = (zc - z0) / c
    j = min(int(math.floor(u)), nx - 2)
    i = min(int(math.floor(v)), nz - 2)
    return (H[i, j], H[i, j + 1], H[i + 1, j], H[i + 1, j + 1]), u - j, v - i, xc != x, zc != z


def twin_height(t: Terrain, x: float, z: float) -> float:
    (h00, h01, h10, h11), tx, tz, _, _ = _twin_cell(t, x, z)
    return (1 - tz) * ((1 - tx) * h00 + tx * h01) + tz * ((1 - tx) * h10 + tx * h11)


def twin_normal(t: Terrain, x: float, z: float) -> tuple[float, float, float]:
    (h00, h01, h10, h11), tx, tz, clamped_x, clamped_z = _twin_cell(t, x, z)
    gx = 0.0 if clamped_x else ((1 - tz) * (h01 - h00) + tz * (h11 - h10)) / t.cell_size
    gz = 0.0 if clamped_z else ((1 - tx) * (h10 - h00) + tx * (h11 - h01)) / t.cell_size
    n = math.sqrt(gx * gx + 1.0 + gz * gz)
    return (-gx / n, 1.0 / n, -gz / n)


def twin_inside(t: Terrain, x: float, z: float) -> bool:
    xmin, xmax, zmin, zmax = t.footprint()
    return xmin <= x <= xmax and zmin <= z <= zmax


def _to_box(rec, p):
    """World point -> box-local coordinates (undo the yaw about +Y)."""
    yaw = math.radians(float(rec["yaw_deg"]))
    dx = p[0] - rec["center"][0]
    dy = p[1] - rec["center"][1]
    dz = p[2] - rec["center"][2]
    # local +Z is world (sin yaw, 0, cos yaw); local +X is world (cos yaw, 0, -sin yaw)
    return (
        dx * math.cos(yaw) - dz * math.sin(yaw),
        dy,
        dx * math.sin(yaw) + dz * math.cos(yaw),
    )


def _walkable_surfaces(t: Terrain, x: float, z: float):
    """(height, kind, record) of every walkable obstacle surface above (x, z)."""
    out = []
    for rec in t.obstacles:
        if rec["untraversable"]:
            continue
        if rec["kind"] == "box":
            lx, _, lz = _to_box(rec, (x, 0.0, z))
            if abs(lx) <= rec["size"][0] / 2 and abs(lz) <= rec["size"][2] / 2:
                out.append((rec["center"][1] + rec["size"][1] / 2, "box", rec))
        else:
            d2 = (x - rec["center"][0]) ** 2 + (z - rec["center"][2]) ** 2
            if d2 <= rec["radius"] ** 2:
                out.append((rec["center"][1] + math.sqrt(rec["radius"] ** 2 - d2), "sphere", rec))
    return out


def twin_ground(t: Terrain, x: float, z: float) -> tuple[float, bool]:
    h = twin_height(t, x, z)
    for top, _, _ in _walkable_surfaces(t, x, z):
        h = max(h, top)
    return h, twin_inside(t, x, z)


def twin_raycast(t: Terrain, p, max_distance=math.inf):
    x, y, z = p
    best = twin_height(t, x, z)
    normal = twin_normal(t, x, z)
    for top, kind, rec in _walkable_surfaces(t, x, z):
        if top <= y + SURFACE_TOLERANCE and top > best:
            best = top
            if kind == "box":
                normal = (0.0, 1.0, 0.0)
            else:
                r = rec["radius"]
                c = rec["center"]
                normal = ((x - c[0]) / r, (top - c[1]) / r, (z - c[2]) / r)
    hit = twin_inside(t, x, z) and (y - best) <= max_distance
    if not hit:
        return False, (x, y, z), (0.0, 1.0, 0.0)
    return True, (x, best, z), normal


def _twin_segment_box(rec, a, b) -> bool:
    la, lb = _to_box(rec, a), _to_box(rec, b)
    t0, t1 = 0.0, 1.0
    for axis in range(3):
        h = rec["size"][axis] / 2
        d = lb[axis] - la[axis]
        if d == 0.0:
            if abs(la[axis]) > h:
                return False
            continue
        ta, tb = (-h - la[axis]) / d, (h - la[axis]) / d
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 > t1:
            return False
    return True


def _twin_segment_sphere(rec, a, b) -> bool:
    c = rec["center"]
    d = [b[k] - a[k] for k in range(3)]
    dd = sum(v * v for v in d)
    t = 0.0 if dd == 0.0 else sum((c[k] - a[k]) * d[k] for k in range(3)) / dd
    t = min(max(t, 0.0), 1.0)
    q = [a[k] + t * d[k] - c[k] for k in range(3)]
    return sum(v * v for v in q) <= rec["radius"] ** 2


def twin_segment_blocked(t: Terrain, a, b) -> bool:
    for rec in t.obstacles:
        if not rec["untraversable"]:
            continue
        hit = _twin_segment_box(rec, a, b) if rec["kind"] == "box" else _twin_segment_sphere(rec, a, b)
        if hit:
            return True
    return False


# --------------------------------------------------------------------------
# Fixtures
# --------------------------------------------------------------------------


def cluttered_terrain(seed: int = 7) -> Terrain:
    """Rolling hills with a mix of walkable/untraversable boxes and spheres."""
    rng = np.random.default_rng(seed)
    t = Terrain.hills(20.0, 0.8, 5.0, seed=seed)
    for k in range(12):
        t.add_box(
            center=rng.uniform([-8, -0.5, -8], [8, 1.5, 8]),
            size=rng.uniform([0.3, 0.2, 0.3], [4.0, 2.5, 4.0]),
            yaw_deg=rng.uniform(-180, 180),
            untraversable=bool(k % 3 == 0),
        )
    for k in range(8):
        t.add_sphere(rng.uniform([-8, -0.5, -8], [8, 1.0, 8]), rng.uniform(0.2, 1.5), untraversable=bool(k % 4 == 0))
    return t


# --------------------------------------------------------------------------
# Heightfield
# --------------------------------------------------------------------------


def test_from_heights_puts_sample_i_j_at_x_from_j_and_z_from_i():
    rng = np.random.default_rng(0)
    heights = rng.normal(size=(4, 6))
    cell, origin = 0.5, (1.25, -2.0)
    t = Terrain.from_heights(heights, cell, origin)
    for i in range(4):
        for j in range(6):
            x, z = origin[0] + j * cell, origin[1] + i * cell
            assert t.height_at(x, z) == pytest.approx(heights[i, j], abs=ATOL_EXACT)
    assert t.footprint() == (1.25, 1.25 + 5 * cell, -2.0, -2.0 + 3 * cell)
    assert (t.size_x, t.size_z) == (5 * cell, 3 * cell)
    assert t.origin == origin and t.cell_size == cell
    np.testing.assert_array_equal(t.heights, heights)


def test_from_heights_copies_the_input_and_exposes_a_read_only_view():
    heights = np.zeros((3, 3))
    t = Terrain.from_heights(heights, 1.0)
    heights[1, 1] = 5.0
    assert t.height_at(1.0, 1.0) == 0.0
    view = t.heights
    with pytest.raises(ValueError):
        view[0, 0] = 1.0
    with pytest.raises(ValueError):
        view.flags.writeable = True


def test_bilinear_interpolation_is_exact_on_a_plane():
    cell, origin = 0.37, (-3.0, 2.0)
    zs, xs = np.mgrid[0:9, 0:11] * cell
    plane = lambda x, z: 0.3 + 0.25 * x - 0.6 * z  # noqa: E731
    t = Terrain.from_heights(plane(xs + origin[0], zs + origin[1]), cell, origin)
    rng = np.random.default_rng(1)
    x = rng.uniform(t.footprint()[0], t.footprint()[1], 500)
    z = rng.uniform(t.footprint()[2], t.footprint()[3], 500)
    np.testing.assert_allclose(t.height_at(x, z), plane(x, z), rtol=0, atol=ATOL_EXACT)
    expected_normal = np.array([-0.25, 1.0, 0.6]) / math.sqrt(0.25**2 + 1 + 0.6**2)
    np.testing.assert_allclose(t.normal_at(x, z), np.broadcast_to(expected_normal, (500, 3)), atol=ATOL_UNIT)


def test_a_cell_is_interpolated_bilinearly_not_as_two_triangles():
    t = Terrain.from_heights([[0.0, 1.0], [2.0, 7.0]], 2.0)
    assert t.height_at(1.0, 1.0) == pytest.approx((0 + 1 + 2 + 7) / 4, abs=ATOL_EXACT)
    assert t.height_at(0.5, 1.5) == pytest.approx(
        0.75 * 0.25 * 0 + 0.25 * 0.25 * 1 + 0.75 * 0.75 * 2 + 0.25 * 0.75 * 7, abs=ATOL_EXACT
    )


def test_height_outside_the_footprint_clamps_to_the_nearest_edge_value():
    t = Terrain.from_heights([[0.0, 1.0, 3.0], [2.0, 4.0, 8.0]], 1.0)
    # bounds x in [0, 2], z in [0, 1]
    assert t.height_at(-5.0, 0.0) == pytest.approx(0.0, abs=ATOL_EXACT)
    assert t.height_at(9.0, 1.0) == pytest.approx(8.0, abs=ATOL_EXACT)
    assert t.height_at(1.5, -3.0) == pytest.approx(t.height_at(1.5, 0.0), abs=ATOL_EXACT)
    assert t.height_at(-1e300, 1e300) == pytest.approx(2.0, abs=ATOL_EXACT)
    assert not t.contains(9.0, 1.0) and t.contains(2.0, 1.0) and t.contains(0.0, 0.0)


def test_normal_is_unit_and_matches_finite_differences_of_height_at():
    t = Terrain.hills(30.0, 1.5, 6.0, seed=3)
    rng = np.random.default_rng(2)
    x = rng.uniform(-14, 14, 300)
    z = rng.uniform(-14, 14, 300)
    n = t.normal_at(x, z)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=ATOL_UNIT)
    assert np.all(n[:, 1] > 0)
    # Slopes from central differences (random points are inside a cell almost surely).
    gx = (t.height_at(x + FD_STEP, z) - t.height_at(x - FD_STEP, z)) / (2 * FD_STEP)
    gz = (t.height_at(x, z + FD_STEP) - t.height_at(x, z - FD_STEP)) / (2 * FD_STEP)
    np.testing.assert_allclose(-n[:, 0] / n[:, 1], gx, atol=ATOL_FD)
    np.testing.assert_allclose(-n[:, 2] / n[:, 1], gz, atol=ATOL_FD)


def test_normal_is_level_across_a_clamped_edge():
    t = Terrain.slope(10.0, 30.0, axis="x")
    np.testing.assert_allclose(t.normal_at(7.0, 0.0), [0.0, 1.0, 0.0], atol=ATOL_UNIT)
    s = math.sin(math.radians(30.0))
    np.testing.assert_allclose(t.normal_at(0.0, 9.0), [-s, math.cos(math.radians(30.0)), 0.0], atol=ATOL_UNIT)


def test_smooth_normals_are_exact_on_planes_and_continuous_across_cell_edges():
    t = Terrain.slope(8.0, 20.0, axis="z", cell_size=0.5)
    rng = np.random.default_rng(3)
    x, z = rng.uniform(-4, 4, 200), rng.uniform(-4, 4, 200)
    np.testing.assert_allclose(t.normal_at(x, z, smooth=True), t.normal_at(x, z), atol=ATOL_UNIT)

    h = Terrain.hills(10.0, 1.0, 3.0, seed=4, cell_size=0.25)
    edge_x = 0.25 * np.arange(-15, 16)  # cell boundaries along x
    z = rng.uniform(-4, 4, edge_x.size)
    left = h.normal_at(edge_x - 1e-9, z, smooth=True)
    right = h.normal_at(edge_x + 1e-9, z, smooth=True)
    np.testing.assert_allclose(left, right, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(h.normal_at(z, edge_x, smooth=True), axis=-1), 1.0, atol=ATOL_UNIT)


def test_flat_is_level_centred_and_defaults_to_256_cells_per_side():
    t = Terrain.flat(12.0, height=1.5)
    assert t.footprint() == (-6.0, 6.0, -6.0, 6.0)
    assert t.heights.shape == (257, 257)
    assert t.cell_size == pytest.approx(12.0 / 256, abs=ATOL_EXACT)
    assert np.all(t.height_at([-6, 0, 3.3, 6], [6, 0, -2.2, -6]) == 1.5)
    np.testing.assert_allclose(t.normal_at(1.0, 2.0), [0, 1, 0], atol=ATOL_UNIT)


def test_explicit_cell_size_is_rounded_down_to_fit_the_size_exactly():
    t = Terrain.flat(10.0, cell_size=3.0)  # 4 cells of 2.5
    assert t.heights.shape == (5, 5) and t.cell_size == pytest.approx(2.5, abs=ATOL_EXACT)
    t = Terrain.flat(10.0, cell_size=0.1)  # 100 cells despite 10 / 0.1 rounding
    assert t.heights.shape == (101, 101)
    assert t.footprint() == (-5.0, 5.0, -5.0, 5.0)


@pytest.mark.parametrize("angle", [-40.0, -5.0, 0.0, 12.5, 30.0, 60.0])
@pytest.mark.parametrize("axis", ["x", "z"])
def test_slope_angle_measured_from_normal_at_matches_angle_deg(angle, axis):
    t = Terrain.slope(10.0, angle, axis=axis)
    rng = np.random.default_rng(5)
    x, z = rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50)
    n = t.normal_at(x, z)
    measured = np.degrees(np.arccos(n[:, 1]))
    np.testing.assert_allclose(measured, abs(angle), atol=ATOL_ANGLE_DEG)
    k = 0 if axis == "x" else 2
    other = 2 - k
    # rising along +axis: the normal leans towards -axis
    np.testing.assert_allclose(n[:, k], -math.sin(math.radians(angle)), atol=ATOL_UNIT)
    np.testing.assert_allclose(n[:, other], 0.0, atol=ATOL_UNIT)
    coord = x if axis == "x" else z
    np.testing.assert_allclose(t.height_at(x, z), coord * math.tan(math.radians(angle)), atol=ATOL_EXACT * 10)


def test_hills_are_deterministic_per_seed_and_differ_across_seeds():
    a = Terrain.hills(40.0, 2.0, 8.0, seed=11)
    b = Terrain.hills(40.0, 2.0, 8.0, seed=11)
    c = Terrain.hills(40.0, 2.0, 8.0, seed=12)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert np.max(np.abs(a.heights - c.heights)) > 0.1
    np.testing.assert_array_equal(Terrain.hills(40.0, 2.0, 8.0).heights, Terrain.hills(40.0, 2.0, 8.0, seed=0).heights)


@pytest.mark.parametrize("amplitude", [0.0, 0.3, 2.0, 25.0])
def test_hills_peak_height_equals_amplitude(amplitude):
    t = Terrain.hills(50.0, amplitude, 7.0, seed=2)
    assert np.max(np.abs(t.heights)) == pytest.approx(amplitude, rel=1e-12, abs=ATOL_EXACT)
    rng = np.random.default_rng(6)
    h = t.height_at(rng.uniform(-30, 30, 2000), rng.uniform(-30, 30, 2000))
    assert np.all(np.abs(h) <= amplitude + ATOL_EXACT)


def test_hills_vary_on_the_wavelength_scale_and_default_grid_resolves_it():
    t = Terrain.hills(64.0, 1.0, 8.0, seed=5)
    assert t.cell_size <= 8.0 / 8 + ATOL_EXACT and t.heights.shape == (257, 257)
    fine = Terrain.hills(64.0, 1.0, 1.0, seed=5)
    assert fine.cell_size == pytest.approx(0.125, abs=ATOL_EXACT)  # wavelength / 8 < size / 256
    assert fine.heights.shape == (513, 513)
    capped = Terrain.hills(4000.0, 1.0, 1.0, seed=5)
    assert capped.heights.shape == (1025, 1025)
    # The surface is smooth on the cell scale but not flat over a wavelength.
    rng = np.random.default_rng(7)
    x, z = rng.uniform(-28, 28, 400), rng.uniform(-28, 28, 400)
    step = t.height_at(x + t.cell_size, z) - t.height_at(x, z)
    assert np.max(np.abs(step)) < 0.5
    spread = t.height_at(x + 4.0, z) - t.height_at(x, z)
    assert np.std(spread) > 0.2


def test_repr_is_concise():
    t = Terrain.flat(4.0)
    t.add_box((0, 0, 0), (1, 1, 1))
    r = repr(t)
    assert r.startswith("Terrain(") and "boxes=1" in r and len(r) < 200


# --------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------

_NAN = float("nan")
_INF = float("inf")


def _bad_inputs():
    flat = Terrain.flat(4.0)
    yield "size-zero", lambda: Terrain.flat(0.0), ["size", "0.0"]
    yield "size-negative", lambda: Terrain.flat(-2), ["size", "-2"]
    yield "size-nan", lambda: Terrain.hills(_NAN, 1, 1), ["size", "nan"]
    yield "size-inf", lambda: Terrain.slope(_INF, 10), ["size", "inf"]
    yield "size-string", lambda: Terrain.flat("10"), ["size", "'10'"]
    yield "size-bool", lambda: Terrain.flat(True), ["size", "True"]
    yield "height-nan", lambda: Terrain.flat(4.0, height=_NAN), ["height", "nan"]
    yield "cell-zero", lambda: Terrain.flat(4.0, cell_size=0), ["cell_size", "0"]
    yield "cell-negative", lambda: Terrain.hills(4.0, 1, 1, cell_size=-0.5), ["cell_size", "-0.5"]
    yield "cell-too-fine", lambda: Terrain.flat(100.0, cell_size=0.001), ["cell_size", "0.001"]
    yield "amplitude-negative", lambda: Terrain.hills(4.0, -1.0, 1.0), ["amplitude", "-1.0"]
    yield "wavelength-zero", lambda: Terrain.hills(4.0, 1.0, 0.0), ["wavelength", "0.0"]
    yield "seed-negative", lambda: Terrain.hills(4.0, 1.0, 1.0, seed=-3), ["seed", "-3"]
    yield "seed-float", lambda: Terrain.hills(4.0, 1.0, 1.0, seed=1.5), ["seed", "1.5"]
    yield "angle-90", lambda: Terrain.slope(4.0, 90.0), ["angle_deg", "90.0"]
    yield "angle-nan", lambda: Terrain.slope(4.0, _NAN), ["angle_deg", "nan"]
    yield "axis-y", lambda: Terrain.slope(4.0, 10.0, axis="y"), ["axis", "'y'"]
    yield "heights-nan", lambda: Terrain.from_heights([[0, 1], [_NAN, 2]], 1.0), ["heights", "nan", "[1, 0]"]
    yield "heights-inf", lambda: Terrain.from_heights([[0, _INF], [1, 2]], 1.0), ["heights", "inf"]
    yield "heights-empty", lambda: Terrain.from_heights(np.zeros((0, 0)), 1.0), ["heights", "(0, 0)"]
    yield "heights-1x5", lambda: Terrain.from_heights(np.zeros((1, 5)), 1.0), ["heights", "(1, 5)"]
    yield "heights-1d", lambda: Terrain.from_heights(np.zeros(4), 1.0), ["heights", "(4,)"]
    yield "heights-3d", lambda: Terrain.from_heights(np.zeros((2, 2, 2)), 1.0), ["heights", "(2, 2, 2)"]
    yield "heights-text", lambda: Terrain.from_heights([["a", "b"], ["c", "d"]], 1.0), ["heights", "'a'"]
    yield "fh-cell-zero", lambda: Terrain.from_heights(np.zeros((2, 2)), 0.0), ["cell_size", "0.0"]
    yield "fh-cell-inf", lambda: Terrain.from_heights(np.zeros((2, 2)), _INF), ["cell_size", "inf"]
    yield "fh-cell-nan", lambda: Terrain.from_heights(np.zeros((2, 2)), _NAN), ["cell_size", "nan"]
    yield "origin-short", lambda: Terrain.from_heights(np.zeros((2, 2)), 1.0, (0.0,)), ["origin", "(0.0,)"]
    yield "origin-nan", lambda: Terrain.from_heights(np.zeros((2, 2)), 1.0, (0.0, _NAN)), ["origin", "nan"]
    yield "origin-text", lambda: Terrain.from_heights(np.zeros((2, 2)), 1.0, "ab"), ["origin", "'ab'"]
    yield "box-center-2", lambda: flat.add_box((0, 0), (1, 1, 1)), ["center", "(0, 0)"]
    yield "box-center-nan", lambda: flat.add_box((0, _NAN, 0), (1, 1, 1)), ["center", "nan"]
    yield "box-size-zero", lambda: flat.add_box((0, 0, 0), (1, 0, 1)), ["size", "(1, 0, 1)"]
    yield "box-size-negative", lambda: flat.add_box((0, 0, 0), (1, 1, -2)), ["size", "-2"]
    yield "box-yaw-inf", lambda: flat.add_box((0, 0, 0), (1, 1, 1), yaw_deg=_INF), ["yaw_deg", "inf"]
    yield "box-flag", lambda: flat.add_box((0, 0, 0), (1, 1, 1), untraversable="yes"), ["untraversable", "'yes'"]
    yield "sphere-radius", lambda: flat.add_sphere((0, 0, 0), 0.0), ["radius", "0.0"]
    yield "sphere-center", lambda: flat.add_sphere((0, 0, _INF), 1.0), ["center", "inf"]
    yield "raycast-shape", lambda: flat.raycast_down(np.zeros((5, 2))), ["points", "(5, 2)"]
    yield "raycast-reach", lambda: flat.raycast_down(np.zeros(3), max_distance=-1.0), ["max_distance", "-1.0"]
    yield "raycast-reach-nan", lambda: flat.raycast_down(np.zeros(3), max_distance=_NAN), ["max_distance", "nan"]
    yield "segment-shape", lambda: flat.segment_blocked(np.zeros(2), np.zeros(3)), ["a", "(2,)"]
    yield "segment-broadcast", lambda: flat.segment_blocked(np.zeros((4, 3)), np.zeros((5, 3))), [
        "a and b",
        "(4, 3)",
        "(5, 3)",
    ]
    yield "xz-broadcast", lambda: flat.height_at(np.zeros(3), np.zeros(4)), ["x and z", "(3,)", "(4,)"]
    yield "x-text", lambda: flat.ground_at("left", 0.0), ["x", "'left'"]


_BAD = list(_bad_inputs())


@pytest.mark.parametrize("call,needles", [(c, n) for _, c, n in _BAD], ids=[i for i, _, _ in _BAD])
def test_every_bad_input_raises_value_error_naming_argument_and_value(call, needles):
    with pytest.raises(ValueError) as info:
        call()
    message = str(info.value)
    for needle in needles:
        assert needle in message, f"{needle!r} missing from {message!r}"


def test_rejected_obstacles_leave_the_terrain_unchanged():
    t = Terrain.flat(4.0)
    with pytest.raises(ValueError):
        t.add_box((0, 0, 0), (1, 1, 0))
    assert len(t.obstacles) == 0


# --------------------------------------------------------------------------
# Obstacles
# --------------------------------------------------------------------------


def test_box_yaw_turns_its_local_z_axis_towards_world_x():
    t = Terrain.flat(20.0)
    yaw = 30.0
    t.add_box((1.0, 1.0, 2.0), (0.2, 2.0, 4.0), yaw_deg=yaw)  # long along local +Z
    c = np.array([1.0, 1.0, 2.0])
    fwd = np.array([math.sin(math.radians(yaw)), 0.0, math.cos(math.radians(yaw))])
    side = np.array([math.cos(math.radians(yaw)), 0.0, -math.sin(math.radians(yaw))])
    points = np.array([c + 1.9 * fwd, c - 1.9 * fwd, c + 0.09 * side, c + 0.11 * side, c + 1.9 * side])
    np.testing.assert_array_equal(t.segment_blocked(points, points), [True, True, True, False, False])
    # yaw 90: local +Z lies along world +X
    u = Terrain.flat(20.0)
    u.add_box((0, 1, 0), (0.2, 2.0, 4.0), yaw_deg=90.0)
    p = np.array([[1.9, 1.0, 0.0], [0.0, 1.0, 1.9]])
    np.testing.assert_array_equal(u.segment_blocked(p, p), [True, False])


def test_segment_through_a_wall_is_blocked_and_beside_it_is_not():
    t = Terrain.flat(20.0)
    t.add_box((0.0, 1.0, 0.0), (4.0, 2.0, 0.2))  # wall across x, thin in z
    a = np.array(
        [
            [0.0, 0.5, -1.0],  # straight through
            [2.0 + TINY * 10, 0.5, -1.0],  # just beside the end of the wall
            [0.0, 2.0 + TINY * 10, -1.0],  # just over the top
            [0.0, 0.5, -1.0],  # stops short
            [0.0, 0.5, -1.0],  # ends exactly on the face
            [-3.0, 1.0, -1.0],  # diagonal through
            [0.5, 0.5, -0.05],  # fully inside
        ]
    )
    b = np.array(
        [
            [0.0, 0.5, 1.0],
            [2.0 + TINY * 10, 0.5, 1.0],
            [0.0, 2.0 + TINY * 10, 1.0],
            [0.0, 0.5, -0.1 - TINY * 10],
            [0.0, 0.5, -0.1],
            [3.0, 1.0, 1.0],
            [0.6, 0.6, 0.05],
        ]
    )
    expected = [True, False, False, False, True, True, True]
    np.testing.assert_array_equal(t.segment_blocked(a, b), expected)
    np.testing.assert_array_equal(t.segment_blocked(b, a), expected)


def test_zero_length_segments_are_point_inside_tests():
    t = Terrain.flat(20.0)
    t.add_box((0, 1, 0), (2, 2, 2), yaw_deg=45.0)
    t.add_sphere((5, 1, 5), 1.0, untraversable=True)
    # the yawed cube reaches sqrt(2) along world x; the sphere point is 0.95 from its centre
    p = np.array(
        [[0, 1, 0], [1.4, 1, 0.0], [1.5, 1, 0], [0, 2.0, 0], [0, 2.0 + TINY * 10, 0], [5, 1.3, 5.9], [5, 1, 6.1]]
    )
    np.testing.assert_array_equal(t.segment_blocked(p, p), [True, True, False, True, False, True, False])


def test_untraversable_sphere_blocks_segments_that_pass_within_its_radius():
    t = Terrain.flat(20.0)
    t.add_sphere((0, 1, 0), 1.0, untraversable=True)
    a = np.array([[-3, 1, 0.99], [-3, 1, 1.01], [-3, 1, 0], [-3, 1, 0], [-0.5, 1.2, 0]])
    b = np.array([[3, 1, 0.99], [3, 1, 1.01], [-1.01, 1, 0], [-1.0, 1, 0], [0.5, 0.8, 0.2]])
    np.testing.assert_array_equal(t.segment_blocked(a, b), [True, False, False, True, True])


def test_walkable_obstacles_never_block_and_no_obstacles_block_nothing():
    t = Terrain.flat(20.0)
    a, b = np.array([[-3, 1, 0]]), np.array([[3, 1, 0]])
    assert not t.segment_blocked(a, b).any()
    t.add_box((0, 1, 0), (1, 2, 1), untraversable=False)
    t.add_sphere((0, 1, 0), 1.0)
    assert not t.segment_blocked(a, b).any()


def test_walkable_box_top_is_ground_for_ground_at_and_raycast_down():
    t = Terrain.flat(20.0, height=0.5)
    t.add_box((2.0, 0.5, 0.0), (2.0, 1.0, 2.0), yaw_deg=45.0, untraversable=False)  # top at y = 1.0
    # the yawed top reaches sqrt(2) from the centre along world x
    h, hit = t.ground_at([2.0, 2.0 + 1.5, 2.0 + 0.6, -5.0], [0.0, 0.0, 0.6, 0.0])
    np.testing.assert_allclose(h, [1.0, 0.5, 1.0, 0.5], atol=ATOL_EXACT)
    assert hit.all()
    points = np.array(
        [
            [2.0, 5.0, 0.0],  # from above: the top
            [2.0, 1.0, 0.0],  # exactly on the top
            [2.0, 1.0 - SURFACE_TOLERANCE / 2, 0.0],  # rounding below it still counts
            [2.0, 0.8, 0.0],  # inside the box: the ground under it
            [2.0, -3.0, 0.0],  # below the ground: the ground
            [5.0, 5.0, 0.0],  # beside the box
        ]
    )
    hit, pos, normal = t.raycast_down(points)
    assert hit.all()
    np.testing.assert_allclose(pos[:, 1], [1.0, 1.0, 1.0, 0.5, 0.5, 0.5], atol=ATOL_EXACT)
    np.testing.assert_allclose(pos[:, [0, 2]], points[:, [0, 2]], atol=0)
    np.testing.assert_allclose(normal, np.tile([0.0, 1.0, 0.0], (6, 1)), atol=ATOL_UNIT)


def test_walkable_box_top_on_a_slope_gets_the_box_normal_and_ground_beside_gets_the_slope_normal():
    t = Terrain.slope(20.0, 20.0, axis="x")
    t.add_box((0.0, 1.0, 0.0), (1.0, 1.0, 1.0), untraversable=False)
    hit, pos, normal = t.raycast_down([[0.0, 3.0, 0.0], [3.0, 3.0, 0.0]])
    assert hit.all()
    np.testing.assert_allclose(pos[0], [0.0, 1.5, 0.0], atol=ATOL_EXACT)
    np.testing.assert_allclose(normal[0], [0.0, 1.0, 0.0], atol=ATOL_UNIT)
    np.testing.assert_allclose(normal[1], t.normal_at(3.0, 0.0), atol=ATOL_UNIT)


def test_buried_walkable_box_does_not_lower_the_ground():
    t = Terrain.flat(10.0, height=2.0)
    t.add_box((0, 0, 0), (1, 1, 1), untraversable=False)
    assert t.ground_at(0.0, 0.0)[0] == pytest.approx(2.0, abs=ATOL_EXACT)
    assert t.raycast_down([0.0, 5.0, 0.0])[1][1] == pytest.approx(2.0, abs=ATOL_EXACT)


def test_untraversable_boxes_are_not_ground():
    t = Terrain.flat(20.0)
    t.add_box((0, 1, 0), (2, 2, 2))  # a wall, untraversable by default
    h, hit = t.ground_at(0.0, 0.0)
    assert h == pytest.approx(0.0, abs=ATOL_EXACT) and hit
    hit, pos, _ = t.raycast_down([0.0, 5.0, 0.0])
    assert hit and pos[1] == pytest.approx(0.0, abs=ATOL_EXACT)


def test_walkable_sphere_cap_is_ground_with_radial_normal():
    t = Terrain.flat(20.0)
    t.add_sphere((1.0, 0.2, -1.0), 1.0)
    d = 0.6
    h, _ = t.ground_at([1.0, 1.0 + d, 1.0 + 1.5], [-1.0, -1.0, -1.0])
    np.testing.assert_allclose(h, [1.2, 0.2 + math.sqrt(1 - d * d), 0.0], atol=ATOL_EXACT)
    hit, pos, normal = t.raycast_down([[1.0 + d, 4.0, -1.0], [1.0, 1.0, -1.0]])
    assert hit.all()
    top = 0.2 + math.sqrt(1 - d * d)
    np.testing.assert_allclose(pos[0], [1.0 + d, top, -1.0], atol=ATOL_EXACT)
    np.testing.assert_allclose(normal[0], [d, top - 0.2, 0.0], atol=ATOL_UNIT)
    # A point inside the sphere, under its cap, falls through to the ground.
    np.testing.assert_allclose(pos[1], [1.0, 0.0, -1.0], atol=ATOL_EXACT)


def test_obstacles_are_packed_structured_records_with_sequential_ids():
    t = Terrain.flat(20.0)
    assert t.add_box((0, 1, 0), (1, 2, 3), yaw_deg=10.0) == 0
    assert t.add_sphere((4, 0, 4), 0.5) == 1
    assert t.add_box((-4, 0, 0), (1, 1, 1), untraversable=False) == 2
    obs = t.obstacles
    assert list(obs["kind"]) == ["box", "sphere", "box"]
    np.testing.assert_array_equal(obs["center"][1], [4, 0, 4])
    np.testing.assert_array_equal(obs["size"][0], [1, 2, 3])
    assert obs["yaw_deg"][0] == 10.0 and obs["radius"][1] == 0.5
    assert list(obs["untraversable"]) == [True, False, False]
    with pytest.raises(ValueError):
        obs["radius"][1] = 3.0


# --------------------------------------------------------------------------
# Raycast details
# --------------------------------------------------------------------------


def test_raycast_misses_outside_the_footprint_and_beyond_max_distance():
    t = Terrain.flat(10.0, height=1.0)
    # drops: 2, (outside), 1 on the edge of the footprint, 0.5
    points = np.array([[0.0, 3.0, 0.0], [6.0, 3.0, 0.0], [0.0, 2.0, -5.0], [0.0, 1.5, 0.0]])
    hit, pos, normal = t.raycast_down(points, max_distance=1.0)
    np.testing.assert_array_equal(hit, [False, False, True, True])
    np.testing.assert_array_equal(pos[~hit], points[~hit])  # misses echo the point
    np.testing.assert_array_equal(normal[~hit], [[0, 1, 0], [0, 1, 0]])
    hit, _, _ = t.raycast_down(points)
    np.testing.assert_array_equal(hit, [True, False, True, True])
    hit, _, _ = t.raycast_down(points, max_distance=np.array([2.0, 2.0, 1.0, 0.0]))
    np.testing.assert_array_equal(hit, [True, False, True, False])


def test_raycast_from_below_the_ground_hits_the_ground_even_with_zero_reach():
    t = Terrain.hills(10.0, 1.0, 3.0, seed=9)
    hit, pos, _ = t.raycast_down([[1.0, -50.0, 2.0]], max_distance=0.0)
    assert hit[0] and pos[0, 1] == pytest.approx(float(t.height_at(1.0, 2.0)), abs=ATOL_EXACT)


def test_per_point_max_distance_broadcasts_to_a_larger_batch():
    t = Terrain.flat(10.0)
    hit, pos, normal = t.raycast_down([0.0, 1.0, 0.0], max_distance=np.array([[0.5], [2.0]]))
    assert hit.shape == (2, 1) and pos.shape == (2, 1, 3) and normal.shape == (2, 1, 3)
    np.testing.assert_array_equal(hit[:, 0], [False, True])
    np.testing.assert_allclose(pos[:, 0, 1], [1.0, 0.0], atol=ATOL_EXACT)


# --------------------------------------------------------------------------
# Batched vs scalar twin; shapes
# --------------------------------------------------------------------------


def test_batched_heightfield_queries_equal_the_scalar_twin():
    t = Terrain.from_heights(np.random.default_rng(10).normal(size=(7, 9)), 0.8, (-2.0, 1.0))
    rng = np.random.default_rng(11)
    x, z = rng.uniform(-5, 10, 400), rng.uniform(-2, 9, 400)
    np.testing.assert_allclose(t.height_at(x, z), [twin_height(t, a, b) for a, b in zip(x, z)], atol=ATOL_TWIN)
    np.testing.assert_allclose(t.normal_at(x, z), [twin_normal(t, a, b) for a, b in zip(x, z)], atol=ATOL_TWIN)
    np.testing.assert_array_equal(t.contains(x, z), [twin_inside(t, a, b) for a, b in zip(x, z)])


@pytest.mark.slow
def test_batched_ground_and_raycast_equal_the_scalar_twin():
    t = cluttered_terrain()
    rng = np.random.default_rng(12)
    n = 1500
    points = np.stack([rng.uniform(-11, 11, n), rng.uniform(-2, 4, n), rng.uniform(-11, 11, n)], axis=-1)
    h, hit = t.ground_at(points[:, 0], points[:, 2])
    twin = [twin_ground(t, p[0], p[2]) for p in points]
    np.testing.assert_allclose(h, [g for g, _ in twin], atol=ATOL_TWIN)
    np.testing.assert_array_equal(hit, [k for _, k in twin])
    assert (h > t.height_at(points[:, 0], points[:, 2]) + 0.05).sum() > 50  # obstacles matter here

    for reach in (np.inf, 1.0):
        hit, pos, normal = t.raycast_down(points, max_distance=reach)
        twin = [twin_raycast(t, p, reach) for p in points]
        np.testing.assert_array_equal(hit, [k for k, _, _ in twin])
        np.testing.assert_allclose(pos, [q for _, q, _ in twin], atol=ATOL_TWIN)
        np.testing.assert_allclose(normal, [m for _, _, m in twin], atol=ATOL_TWIN)
    kinds = {twin_raycast(t, p)[2] == (0.0, 1.0, 0.0) for p in points}
    assert kinds == {True, False}


def test_batched_segment_blocked_equals_the_scalar_twin():
    t = cluttered_terrain()
    rng = np.random.default_rng(13)
    n = 1500
    a = rng.uniform([-11, -1, -11], [11, 3, 11], (n, 3))
    b = a + rng.normal(scale=2.5, size=(n, 3))
    b[:100] = a[:100]  # zero-length segments
    blocked = t.segment_blocked(a, b)
    np.testing.assert_array_equal(blocked, [twin_segment_blocked(t, p, q) for p, q in zip(a, b)])
    assert 20 < blocked.sum() < n - 20


def test_blocked_agrees_with_dense_sampling_along_the_segment():
    t = cluttered_terrain()
    rng = np.random.default_rng(14)
    a = rng.uniform([-9, -1, -9], [9, 3, 9], (300, 3))
    b = a + rng.normal(scale=2.0, size=(300, 3))
    s = np.linspace(0.0, 1.0, 400)[:, None, None]
    samples = a + s * (b - a)  # (400, 300, 3): zero-length pieces are point tests
    inside_somewhere = t.segment_blocked(samples, samples).any(axis=0)
    blocked = t.segment_blocked(a, b)
    assert np.all(blocked[inside_somewhere])  # a sample inside => blocked
    assert np.mean(blocked == inside_somewhere) > 0.97  # misses only for slivers between samples


def test_queries_broadcast_over_arbitrary_batch_shapes():
    t = cluttered_terrain()
    x = np.linspace(-9, 9, 3)[:, None]
    z = np.linspace(-9, 9, 4)
    assert t.height_at(x, z).shape == (3, 4)
    assert t.normal_at(x, z).shape == (3, 4, 3)
    assert t.contains(x, z).shape == (3, 4)
    h, hit = t.ground_at(x, z)
    assert h.shape == hit.shape == (3, 4)
    np.testing.assert_allclose(h, [[twin_ground(t, float(a), float(b))[0] for b in z] for a in x[:, 0]], atol=ATOL_TWIN)
    assert t.height_at(1.0, 2.0).shape == () and t.normal_at(1.0, 2.0).shape == (3,)

    rng = np.random.default_rng(15)
    pts = rng.uniform(-9, 9, (2, 3, 4, 3))
    hit, pos, normal = t.raycast_down(pts)
    assert hit.shape == (2, 3, 4) and pos.shape == normal.shape == (2, 3, 4, 3)
    flat_hit, flat_pos, _ = t.raycast_down(pts.reshape(-1, 3))
    np.testing.assert_array_equal(hit.reshape(-1), flat_hit)
    np.testing.assert_array_equal(pos.reshape(-1, 3), flat_pos)
    single = t.raycast_down([0.0, 5.0, 0.0])
    assert single[0].shape == () and single[1].shape == (3,)

    a = rng.uniform(-9, 9, (5, 1, 3))
    b = rng.uniform(-9, 9, (1, 6, 3))
    blocked = t.segment_blocked(a, b)
    assert blocked.shape == (5, 6)
    np.testing.assert_array_equal(
        blocked, [[twin_segment_blocked(t, a[i, 0], b[0, j]) for j in range(6)] for i in range(5)]
    )
    assert t.segment_blocked(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0,)
    assert t.height_at(np.zeros((0, 2)), 0.0).shape == (0, 2)


def test_large_batches_are_chunked_without_changing_results():
    t = cluttered_terrain()
    rng = np.random.default_rng(16)
    n = 40000  # several PAIR_CHUNK blocks
    pts = np.stack([rng.uniform(-10, 10, n), rng.uniform(-1, 3, n), rng.uniform(-10, 10, n)], axis=-1)
    hit, pos, _ = t.raycast_down(pts)
    sub = slice(n - 700, n)
    hit_s, pos_s, _ = t.raycast_down(pts[sub])
    np.testing.assert_array_equal(hit[sub], hit_s)
    np.testing.assert_array_equal(pos[sub], pos_s)
    b = pts + rng.normal(size=pts.shape)
    np.testing.assert_array_equal(t.segment_blocked(pts, b)[sub], t.segment_blocked(pts[sub], b[sub]))
    np.testing.assert_array_equal(t.ground_at(pts[:, 0], pts[:, 2])[0][sub], t.ground_at(pts[sub, 0], pts[sub, 2])[0])


# --------------------------------------------------------------------------
# Robustness
# --------------------------------------------------------------------------

_ANY_FINITE = st.floats(allow_nan=False, allow_infinity=False)
_HYPO_TERRAIN = cluttered_terrain(21)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_ANY_FINITE, _ANY_FINITE, _ANY_FINITE), min_size=1, max_size=8))
def test_no_nan_for_any_finite_input_even_far_outside(raw):
    t = _HYPO_TERRAIN
    p = np.array(raw, dtype=np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        h = t.height_at(p[:, 0], p[:, 2])
        n = t.normal_at(p[:, 0], p[:, 2])
        ns = t.normal_at(p[:, 0], p[:, 2], smooth=True)
        g, _ = t.ground_at(p[:, 0], p[:, 2])
        hit, pos, rn = t.raycast_down(p)
        t.segment_blocked(p, p[::-1])
        t.segment_blocked(p, p)
    for arr in (h, n, ns, g, pos, rn):
        assert np.all(np.isfinite(arr))
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=ATOL_UNIT)
    np.testing.assert_allclose(np.linalg.norm(rn, axis=-1), 1.0, atol=ATOL_UNIT)
    xmin, xmax, zmin, zmax = t.footprint()
    assert np.all((h >= t.heights.min()) & (h <= t.heights.max()))
    far = (p[:, 0] < xmin) | (p[:, 0] > xmax) | (p[:, 2] < zmin) | (p[:, 2] > zmax)
    assert not hit[far].any()


@settings(max_examples=200, deadline=None)
@given(
    st.tuples(*[st.floats(-12, 12)] * 3),
    st.tuples(*[st.floats(-12, 12)] * 3),
)
def test_segment_blocked_matches_the_twin_for_arbitrary_segments(a, b):
    t = _HYPO_TERRAIN
    assert bool(t.segment_blocked(np.array(a), np.array(b))) == twin_segment_blocked(t, a, b)
    assert bool(t.segment_blocked(np.array(a), np.array(a))) == twin_segment_blocked(t, a, a)


@settings(max_examples=200, deadline=None)
@given(st.tuples(st.floats(-12, 12), st.floats(-3, 5), st.floats(-12, 12)))
def test_raycast_matches_the_twin_for_arbitrary_points(p):
    t = _HYPO_TERRAIN
    hit, pos, normal = t.raycast_down(np.array(p))
    twin_hit, twin_pos, twin_n = twin_raycast(t, p)
    assert bool(hit) == twin_hit
    np.testing.assert_allclose(pos, twin_pos, atol=ATOL_TWIN)
    np.testing.assert_allclose(normal, twin_n, atol=ATOL_TWIN)
