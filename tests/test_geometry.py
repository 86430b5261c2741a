"""Lawnmower survey geometry (missions/patterns.py): line counts, order, turns, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missions.leg_timing import LegTiming
from missions.patterns import (
    choose_orientation,
    dubins_path,
    dubins_path_length_m,
    dubins_turn_rad,
    interlaced_order,
    lawnmower,
)
from models.errors import ModelInputError

RECT = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 500.0), (0.0, 500.0)]
L_SHAPE = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 500.0), (500.0, 500.0), (500.0, 1000.0), (0.0, 1000.0)]
U_SHAPE = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0), (600.0, 1000.0), (600.0, 500.0), (400.0, 500.0),
           (400.0, 1000.0), (0.0, 1000.0)]


def rotate(points, angle_rad):
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return [(x * c - y * s, x * s + y * c) for x, y in points]


def u_turn_m(separation_m: float, radius_m: float) -> float:
    """Dubins U-turn between antiparallel lines at least 2 r apart: two quarter circles and the straight between."""
    return math.pi * radius_m + separation_m - 2 * radius_m


def crosses(p1, p2, q1, q2) -> bool:
    """Proper crossing of segments p1-p2 and q1-q2 (shared end points do not count)."""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    return d1 * d2 < -1e-9 and d3 * d4 < -1e-9


# ---------------------------------------------------------------- rectangles


def test_rectangle_along_east_gives_ten_alternating_lines():
    # Width 500 m at spacing 50 m: ceil(500 / 50) = 10 lines, the outer ones half a spacing inside.
    r = 20.0
    p = lawnmower(RECT, 50.0, 0.0, r)
    assert p.n_legs == 10 and p.n_cells == 1 and p.interlace_gap_lines == 1
    np.testing.assert_allclose(p.leg_lengths_m(), 1000.0)
    np.testing.assert_allclose([leg[0][1] for leg in p.legs], 25.0 + 50.0 * np.arange(10))
    d = p.leg_directions()
    np.testing.assert_allclose(d[:, 0], [1, -1] * 5)  # alternating east, west
    assert p.legs[0][0] == (0.0, 25.0)
    assert p.waypoints == [pt for leg in p.legs for pt in leg]
    assert p.coverage_area_m2 == pytest.approx(500_000.0)  # the polygon's area
    assert [t[:2] for t in p.turns] == [(i, i + 1) for i in range(9)]
    np.testing.assert_allclose(p.turn_lengths_m(), u_turn_m(50.0, r))
    assert p.total_length_m == pytest.approx(10 * 1000.0 + 9 * u_turn_m(50.0, r))
    assert p.orientation_rad == 0.0 and p.spacing_m == 50.0


def test_orientation_ninety_degrees_is_the_same_pattern_rotated():
    tall = [(0.0, 0.0), (500.0, 0.0), (500.0, 1000.0), (0.0, 1000.0)]
    p = lawnmower(tall, 50.0, math.pi / 2, 20.0)
    assert p.n_legs == 10
    np.testing.assert_allclose(p.leg_lengths_m(), 1000.0)
    np.testing.assert_allclose(sorted(leg[0][0] for leg in p.legs), 25.0 + 50.0 * np.arange(10))
    np.testing.assert_allclose(np.abs(p.leg_directions()[:, 1]), 1.0)
    assert np.all(p.leg_directions()[:-1, 1] * p.leg_directions()[1:, 1] < 0)
    assert p.coverage_area_m2 == pytest.approx(500_000.0)
    # the wide rectangle at 90 degrees: 1000 m across, 20 lines of 500 m
    q = lawnmower(RECT, 50.0, math.pi / 2, 20.0)
    assert q.n_legs == 20
    np.testing.assert_allclose(q.leg_lengths_m(), 500.0)


def test_rotated_rectangle_at_its_own_orientation():
    a = math.radians(30)
    p = lawnmower(rotate(RECT, a), 50.0, a, 20.0)
    assert p.n_legs == 10
    np.testing.assert_allclose(p.leg_lengths_m(), 1000.0, rtol=1e-9)
    np.testing.assert_allclose(np.abs(p.leg_directions() @ [math.cos(a), math.sin(a)]), 1.0, rtol=1e-12)
    assert p.coverage_area_m2 == pytest.approx(500_000.0)
    assert p.orientation_rad == pytest.approx(a)
    assert lawnmower(RECT, 50.0, math.pi, 20.0).orientation_rad == 0.0  # same lines as 0


def test_width_not_a_multiple_of_the_spacing_centres_the_lines():
    # 520 m across at 50 m: 11 lines, centred, so the first is at 10 m and the last at 510 m.
    poly = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 520.0), (0.0, 520.0)]
    p = lawnmower(poly, 50.0, 0.0, 0.0)
    assert p.n_legs == 11
    np.testing.assert_allclose(sorted(leg[0][1] for leg in p.legs), 10.0 + 50.0 * np.arange(11))
    assert p.coverage_area_m2 == pytest.approx(11 * 1000.0 * 50.0)  # >= the 520 000 m^2 area
    np.testing.assert_allclose(p.turn_lengths_m(), 50.0)  # radius 0: straight connections


def test_spacing_wider_than_the_polygon_gives_one_line_through_the_middle():
    p = lawnmower(RECT, 800.0, 0.0, 50.0)
    assert p.n_legs == 1 and p.turns == []
    assert p.legs[0] == ((0.0, 250.0), (1000.0, 250.0))
    assert p.total_length_m == pytest.approx(1000.0)


def test_start_point_selects_the_nearest_corner():
    p = lawnmower(RECT, 50.0, 0.0, 20.0, start_m=(1100.0, 520.0))
    assert p.legs[0][0] == pytest.approx((1000.0, 475.0))
    assert p.legs[0][1] == pytest.approx((0.0, 475.0))
    q = lawnmower(RECT, 50.0, 0.0, 20.0, start_m=(-30.0, 510.0))
    assert q.legs[0][0] == pytest.approx((0.0, 475.0))
    assert q.total_length_m == pytest.approx(p.total_length_m)


# ---------------------------------------------------------------- concave polygons


def test_l_shape_gives_full_and_half_lines():
    p = lawnmower(L_SHAPE, 50.0, 0.0, 20.0)
    assert p.n_legs == 20 and p.n_cells == 1
    lengths = np.sort(p.leg_lengths_m())
    np.testing.assert_allclose(lengths, [500.0] * 10 + [1000.0] * 10)
    assert p.coverage_area_m2 == pytest.approx(750_000.0)  # the L's area
    q = lawnmower(L_SHAPE, 50.0, math.pi / 2, 20.0)
    np.testing.assert_allclose(np.sort(q.leg_lengths_m()), [500.0] * 10 + [1000.0] * 10)


def test_u_shape_splits_lines_into_cells_flown_one_after_the_other():
    # Lines above y = 500 cross the notch: two segments each. 10 full + 2 x 10 arm segments = 30.
    p = lawnmower(U_SHAPE, 50.0, 0.0, 20.0)
    assert p.n_legs == 30 and p.n_cells == 3
    y = np.array([leg[0][1] for leg in p.legs])
    x_mid = p.leg_midpoints_m()[:, 0]
    cell = np.where(y < 500, 0, np.where(x_mid < 500, 1, 2))
    np.testing.assert_allclose(np.sort(p.leg_lengths_m()), [400.0] * 20 + [1000.0] * 10)
    # each cell is flown in one go: the cell label changes only twice along the flight
    assert int(np.sum(cell[1:] != cell[:-1])) == 2
    assert sorted(np.bincount(cell).tolist()) == [10, 10, 10]
    # the path (legs and straight connections) never crosses itself
    path = [tuple(w) for w in p.waypoints]
    segs = list(zip(path[:-1], path[1:], strict=True))
    for i in range(len(segs)):
        for j in range(i + 2, len(segs)):
            assert not crosses(*segs[i], *segs[j]), (i, j)


# ---------------------------------------------------------------- interlaced order


def test_turn_radius_above_half_spacing_interlaces_with_no_tight_u_turn():
    r, s = 60.0, 50.0  # 2 r = 120 m > 50 m: q = ceil(120 / 50) = 3
    poly = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 600.0), (0.0, 600.0)]  # 12 lines
    p = lawnmower(poly, s, 0.0, r)
    assert p.interlace_gap_lines == 3 and p.notes == ()
    y = np.array([leg[0][1] for leg in p.legs])
    assert sorted(y.tolist()) == (25.0 + 50.0 * np.arange(12)).tolist()  # each line flown once
    sep = np.abs(np.diff(y))
    assert np.all(sep >= 2 * r)
    assert np.all(p.leg_directions()[:-1, 0] * p.leg_directions()[1:, 0] < 0)  # plain U-turns
    np.testing.assert_allclose(p.turn_lengths_m(), [u_turn_m(d, r) for d in sep])
    # shorter than flying adjacent lines with keyhole turns
    keyhole = dubins_path_length_m((1000.0, 0.0), 0.0, (1000.0, s), math.pi, r)
    assert keyhole > math.pi * r
    assert p.total_length_m < 12 * 1000.0 + 11 * keyhole


def test_cell_too_small_to_interlace_falls_back_to_keyhole_turns():
    poly = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 150.0), (0.0, 150.0)]  # 3 lines, q = 2 needs 4
    p = lawnmower(poly, 50.0, 0.0, 40.0)
    assert p.n_legs == 3 and p.interlace_gap_lines == 2
    assert p.notes and "too few to interlace" in p.notes[0]
    np.testing.assert_allclose([leg[0][1] for leg in p.legs], [25.0, 75.0, 125.0])
    assert np.all(p.turn_lengths_m() > math.pi * 40.0)


@pytest.mark.parametrize("gap", [1, 2, 3, 4, 5])
def test_interlaced_order_is_a_permutation_with_large_steps(gap):
    for m in range(1, 40):
        order = interlaced_order(m, gap)
        if order is None:
            assert 1 < m < 2 * gap
            continue
        assert sorted(order) == list(range(m))
        assert all(abs(b - a) >= gap for a, b in zip(order[:-1], order[1:], strict=True))


# ---------------------------------------------------------------- Dubins turns


def _follow(p, heading, word, lengths, r):
    x, y, h = float(p[0]), float(p[1]), heading
    for kind, seg in zip(word, lengths, strict=True):
        if kind == "S":
            x, y = x + seg * math.cos(h), y + seg * math.sin(h)
        else:
            sgn = 1.0 if kind == "L" else -1.0
            cx, cy = x - sgn * r * math.sin(h), y + sgn * r * math.cos(h)
            h += sgn * seg / r
            x, y = cx + sgn * r * math.sin(h), cy - sgn * r * math.cos(h)
    return x, y, h


def test_dubins_paths_reach_the_goal_pose():
    rng = np.random.default_rng(2)
    words = set()
    for _ in range(400):
        p0, p1 = rng.uniform(-60, 60, 2), rng.uniform(-60, 60, 2)
        h0, h1 = rng.uniform(-math.pi, math.pi, 2)
        r = float(rng.uniform(2.0, 30.0))
        word, lengths = dubins_path(p0, h0, p1, h1, r)
        words.add(word)
        x, y, h = _follow(p0, h0, word, lengths, r)
        assert (x, y) == pytest.approx(tuple(p1), abs=1e-8)
        assert math.remainder(h - h1, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        assert sum(lengths) >= math.dist(p0, p1) - 1e-9
    assert words == {"LSL", "RSR", "LSR", "RSL", "RLR", "LRL"}


def test_dubins_turn_is_the_paths_own_rotation():
    # the net heading change along the path, exactly end - start modulo whole turns
    rng = np.random.default_rng(3)
    for _ in range(200):
        p0, p1 = rng.uniform(-60, 60, 2), rng.uniform(-60, 60, 2)
        h0, h1 = rng.uniform(-math.pi, math.pi, 2)
        r = float(rng.uniform(2.0, 30.0))
        word, lengths = dubins_path(p0, h0, p1, h1, r)
        _, _, h_end = _follow(p0, h0, word, lengths, r)
        turn = dubins_turn_rad(p0, h0, p1, h1, r)
        assert turn == pytest.approx(h_end - h0, abs=1e-9)
        assert math.remainder(turn - (h1 - h0), 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    # a U-turn onto the line to the left turns left, to the right turns right, whichever way
    # the end heading is written (3.13 or -3.15 are the same heading)
    for h1 in (3.13, 3.13 - 2 * math.pi):
        assert dubins_turn_rad((0, 0), 0.0, (0, 80), h1, 30.0) == pytest.approx(3.13)
        assert dubins_turn_rad((0, 0), 0.0, (0, -80), h1, 30.0) == pytest.approx(3.13 - 2 * math.pi)
    # no turn limit: toward the goal, then onto the end heading
    assert dubins_turn_rad((0, 0), 0.0, (0, 80), -3.0, 0.0) == pytest.approx(2 * math.pi - 3.0)


def test_dubins_closed_forms():
    assert dubins_path_length_m((0, 0), 0.0, (100, 0), 0.0, 10.0) == pytest.approx(100.0)
    assert dubins_path_length_m((0, 0), 0.0, (0, 50), math.pi, 20.0) == pytest.approx(math.pi * 20 + 10)
    assert dubins_path_length_m((0, 0), 0.0, (0, 40), math.pi, 20.0) == pytest.approx(math.pi * 20)
    assert dubins_path_length_m((0, 0), 0.0, (3, 4), 1.0, 0.0) == pytest.approx(5.0)


# ---------------------------------------------------------------- validation


def test_negative_spacing_message_names_the_field():
    with pytest.raises(ModelInputError) as err:
        lawnmower(RECT, -5, 0.0, 10.0)
    assert str(err.value) == "survey.line_spacing_m: -5 must be > 0"


def test_self_intersecting_polygon_names_the_vertex():
    bow_tie = [(0.0, 0.0), (100.0, 100.0), (100.0, 0.0), (0.0, 100.0)]
    with pytest.raises(ModelInputError) as err:
        lawnmower(bow_tie, 10.0, 0.0, 5.0)
    assert err.value.field == "survey.polygon_m[2]"
    assert "self-intersecting at vertex 2" in str(err.value)


@pytest.mark.parametrize(
    ("polygon", "spacing", "radius", "start", "field", "text"),
    [
        ([(0, 0), (1, 1)], 10.0, 1.0, None, "survey.polygon_m", "at least 3 vertices"),
        ([(0, 0), (50, 0), (100, 0)], 10.0, 1.0, None, "survey.polygon_m", "area"),
        ([(0, 0), (100, 0), (100, 0), (0, 100)], 10.0, 1.0, None, "survey.polygon_m[2]", "repeats vertex 1"),
        ([(0, 0), (100, math.nan), (0, 100)], 10.0, 1.0, None, "survey.polygon_m[1]", "finite"),
        ([(0, 0), (100, 0), (100, 100), (50, -10), (0, 100)], 10.0, 1.0, None, "survey.polygon_m[2]",
         "self-intersecting"),
        (RECT, 0.0, 1.0, None, "survey.line_spacing_m", "must be > 0"),
        (RECT, math.inf, 1.0, None, "survey.line_spacing_m", "must be > 0"),
        (RECT, 50.0, -1.0, None, "survey.turn_radius_m", ">= 0"),
        (RECT, 50.0, 1.0, (0.0, math.nan), "survey.start_m", "finite"),
    ],
)
def test_invalid_survey_input_raises_model_input_error(polygon, spacing, radius, start, field, text):
    with pytest.raises(ModelInputError) as err:
        lawnmower(polygon, spacing, 0.0, radius, start_m=start)
    assert err.value.field == field
    assert text in str(err.value)


def test_closed_ring_and_clockwise_polygons_are_accepted():
    ring = [*RECT, RECT[0]]
    a = lawnmower(ring, 50.0, 0.0, 20.0)
    b = lawnmower(RECT[::-1], 50.0, 0.0, 20.0)
    assert a.n_legs == b.n_legs == 10
    assert a.total_length_m == pytest.approx(b.total_length_m)


# ---------------------------------------------------------------- orientation choice


def test_choose_orientation_follows_an_energy_that_favours_lines_along_the_current():
    current_deg = 30.0
    square = [(0.0, 0.0), (800.0, 0.0), (800.0, 800.0), (0.0, 800.0)]

    def energy(pattern):
        d = pattern.leg_directions()
        across = np.abs(d[:, 0] * math.sin(math.radians(current_deg)) - d[:, 1] * math.cos(math.radians(current_deg)))
        return float(np.sum(pattern.leg_lengths_m() * (1.0 + 2.0 * across)) + pattern.turn_lengths_m().sum())

    theta, p = choose_orientation(square, 50.0, 10.0, energy)
    assert math.degrees(theta) == pytest.approx(30.0)
    assert p.orientation_rad == theta
    theta2, _ = choose_orientation(square, 50.0, 10.0, energy, candidates_deg=[0, 45, 90, 135])
    assert math.degrees(theta2) == pytest.approx(45.0)


def test_choose_orientation_with_leg_timing_prefers_lines_across_the_current():
    # A round trip across a current (crabbing both ways) costs less than along it (one leg
    # into it): the leg-timing energy in a 0.5 m/s eastward current picks north-south lines.
    square = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0), (0.0, 1000.0)]
    timings: dict[int, LegTiming] = {}
    energies = {}

    def energy(pattern):
        lt = timings.setdefault(pattern.n_legs, LegTiming(pattern.n_legs))
        r = lt.solve(pattern.leg_lengths_m(), pattern.leg_directions(), (0.5, 0.0), 20.0, 50.0, max_speed_m_s=2.0)
        energies[round(math.degrees(pattern.orientation_rad))] = r.energy_J
        return r.energy_J if r.success else math.inf

    theta, p = choose_orientation(square, 100.0, 20.0, energy, candidates_deg=[0, 90])
    assert math.degrees(theta) == pytest.approx(90.0)
    assert energies[90] < 0.97 * energies[0]
    assert p.n_legs == 10


def test_choose_orientation_returns_the_first_candidate_when_none_is_feasible():
    theta, p = choose_orientation(RECT, 50.0, 10.0, lambda _: math.inf, candidates_deg=[20, 40])
    assert math.degrees(theta) == pytest.approx(20.0) and p.n_legs > 0
    with pytest.raises(ModelInputError, match=r"survey\.orientation_candidates_deg"):
        choose_orientation(RECT, 50.0, 10.0, lambda _: 0.0, candidates_deg=[])


# ---------------------------------------------------------------- properties


def inside(pt, poly) -> bool:
    """Ray casting point-in-polygon (independent of the module)."""
    x, y = pt
    hit = False
    for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            hit = not hit
    return hit


def test_line_through_vertices_is_clipped_once():
    diamond = [(0.0, -100.0), (100.0, 0.0), (0.0, 100.0), (-100.0, 0.0)]
    p = lawnmower(diamond, 40.0, 0.0, 0.0)  # 5 lines, the middle one through two vertices
    assert p.n_legs == 5
    np.testing.assert_allclose(sorted(p.leg_lengths_m()), [40.0, 40.0, 120.0, 120.0, 200.0])


def test_random_star_polygons_give_legs_inside_that_cover_the_area():
    rng = np.random.default_rng(4)
    for _ in range(15):
        k = int(rng.integers(5, 14))
        ang = np.sort(rng.uniform(0, 2 * math.pi, k))
        rad = rng.uniform(300.0, 1000.0, k)
        poly = [(float(r * math.cos(a)), float(r * math.sin(a))) for r, a in zip(rad, ang, strict=True)]
        s = float(rng.uniform(10.0, 40.0))
        p = lawnmower(poly, s, float(rng.uniform(0, math.pi)), float(rng.uniform(0.0, 40.0)))
        assert p.n_legs >= 1
        assert all(inside(tuple(m), poly) for m in p.leg_midpoints_m())
        area = abs(0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True)))
        assert p.coverage_area_m2 == pytest.approx(area, rel=0.05)
        assert p.total_length_m >= p.leg_lengths_m().sum()
        assert np.all(np.isfinite(p.turn_lengths_m())) and len(p.turns) == p.n_legs - 1
        assert p.waypoints == [pt for leg in p.legs for pt in leg]
