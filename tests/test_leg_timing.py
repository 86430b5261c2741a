"""Convex leg timing (missions/leg_timing.py) against closed forms and an independent 1-D minimiser."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from missions.leg_timing import LegTiming
from models.errors import ModelInputError

K = 20.0  # W per (m/s)^3
P_HOTEL = 50.0  # W


def leg_energy_J(t: float, length_m: float, e: np.ndarray, c: np.ndarray, k: float, p: float) -> float:
    """k |L e - c t|^3 / t^2 + P t, written out independently of the module."""
    return k * float(np.linalg.norm(length_m * e - c * t)) ** 3 / t**2 + p * t


def leg_energy_slope_J_per_s(t: np.ndarray, L: np.ndarray, e: np.ndarray, c: np.ndarray, k: float, p: float
                             ) -> np.ndarray:
    """dE/dt of each leg: with q = L e - c t, n = |q|: k (-3 n (q.c) / t^2 - 2 n^3 / t^3) + P."""
    q = L[:, None] * e - c * t[:, None]
    n = np.hypot(q[:, 0], q[:, 1])
    qc = np.einsum("ij,ij->i", q, c)
    return k * (-3 * n * qc / t**2 - 2 * n**3 / t**3) + p


def test_problem_is_dpp():
    assert LegTiming(5).is_dpp()


def test_still_water_with_hotel_cruises_at_the_closed_form_speed():
    # E = k L^3 / t^2 + P t is least at w* = (P / (2 k))^(1/3).
    L = np.array([1000.0, 250.0, 4000.0])
    r = LegTiming(3).solve(L, [0.0, 1.0, -2.0], [0.0, 0.0], K, P_HOTEL)
    w_star = (P_HOTEL / (2 * K)) ** (1 / 3)
    assert r.status == "optimal" and r.success and r.solver == "CLARABEL"
    np.testing.assert_allclose(r.speeds_through_water_m_s, w_star, rtol=1e-4)
    np.testing.assert_allclose(r.ground_speeds_m_s, w_star, rtol=1e-4)
    np.testing.assert_allclose(r.durations_s, L / w_star, rtol=1e-4)
    E_star = K * w_star**2 * L + P_HOTEL * L / w_star
    np.testing.assert_allclose(r.per_leg_energy_J, E_star, rtol=1e-8)
    assert r.energy_J == pytest.approx(E_star.sum(), rel=1e-8)


def test_head_current_without_hotel_gives_one_and_a_half_times_the_current():
    # E(w) = k w^3 L / (w - c) is least at w = 1.5 c.
    c = 0.4
    r = LegTiming(1).solve([1000.0], [0.0], [-c, 0.0], K, 0.0)
    assert r.status == "optimal"
    assert r.speeds_through_water_m_s[0] == pytest.approx(1.5 * c, rel=1e-4)
    assert r.ground_speeds_m_s[0] == pytest.approx(0.5 * c, rel=1e-3)
    assert r.energy_J == pytest.approx(K * 0.6**3 * 1000.0 / 0.2, rel=1e-8)  # 21 600 J


def test_following_current_without_hotel_drifts_for_free():
    # Without a hotel load the cheapest way down-current is to drift: t = L / c, no propulsion.
    r = LegTiming(1).solve([600.0], [math.pi / 2], [0.0, 0.3], K, 0.0)
    assert r.status == "optimal"
    assert r.durations_s[0] == pytest.approx(2000.0, rel=1e-3)
    assert r.energy_J < 1e-6 * K * 0.3**3 * 2000.0


def test_cross_current_crabs_so_the_ground_track_stays_on_the_leg():
    c = np.array([0.0, 0.3])  # north, across an eastward leg
    L = 1500.0
    r = LegTiming(1).solve([L], [[1.0, 0.0]], c, K, P_HOTEL)
    assert r.status == "optimal"
    g, t = r.ground_speeds_m_s[0], r.durations_s[0]
    wv = r.water_velocity_m_s[0]
    np.testing.assert_allclose(wv + c, [g, 0.0], atol=1e-9)  # ground velocity along the leg
    assert wv[1] == pytest.approx(-0.3, abs=1e-9)  # the vehicle heads into the current
    assert g == pytest.approx(L / t, rel=1e-12)
    w = r.speeds_through_water_m_s[0]
    assert w == pytest.approx(math.hypot(g, 0.3), rel=1e-9)  # |L e - c t| / t
    assert math.atan2(wv[1], wv[0]) == pytest.approx(-math.asin(0.3 / w), abs=1e-9)  # crab angle
    # Optimality in g: E(g) = L (k (g^2 + c^2)^(3/2) + P) / g is stationary where
    # 3 k g^2 sqrt(g^2 + c^2) = k (g^2 + c^2)^(3/2) + P.
    lhs, rhs = 3 * K * g**2 * math.hypot(g, 0.3), K * math.hypot(g, 0.3) ** 3 + P_HOTEL
    assert lhs == pytest.approx(rhs, rel=1e-4)


def test_max_speed_binds_when_the_hotel_load_wants_more():
    r = LegTiming(1).solve([1000.0], [0.0], [0.0, 0.0], K, 2000.0, max_speed_m_s=1.5)  # w* = 3.7 m/s
    assert r.status == "optimal"
    assert r.speeds_through_water_m_s[0] == pytest.approx(1.5, rel=1e-6)
    assert r.durations_s[0] == pytest.approx(1000.0 / 1.5, rel=1e-6)


def test_min_speed_binds_against_a_weak_head_current():
    # Unconstrained the vehicle would fly at 1.5 c = 0.15 m/s; at least 0.5 m/s through the water
    # against 0.1 m/s means 0.4 m/s over ground, and slower (loitering) would only cost more.
    r = LegTiming(1).solve([1000.0], [0.0], [-0.1, 0.0], K, 0.0, min_speed_m_s=0.5)
    assert r.status == "optimal"
    assert r.speeds_through_water_m_s[0] == pytest.approx(0.5, rel=1e-5)
    assert r.ground_speeds_m_s[0] == pytest.approx(0.4, rel=1e-5)
    assert r.energy_J == pytest.approx(K * 0.5**3 * 2500.0, rel=1e-5)


def test_total_time_limit_binds_and_every_leg_has_the_same_marginal_cost():
    rng = np.random.default_rng(3)
    n = 8
    L = rng.uniform(200.0, 1500.0, n)
    th = rng.uniform(0, 2 * math.pi, n)
    e = np.column_stack([np.cos(th), np.sin(th)])
    c = rng.normal(0.0, 0.2, (n, 2))
    lt = LegTiming(n)
    free = lt.solve(L, th, c, K, P_HOTEL)
    assert free.status == "optimal" and free.time_price_J_per_s == 0.0
    T = 0.8 * float(free.durations_s.sum())
    r = lt.solve(L, th, c, K, P_HOTEL, max_total_s=T)
    assert r.status == "optimal"
    assert r.durations_s.sum() == pytest.approx(T, rel=1e-7)
    assert r.energy_J > free.energy_J
    slope = leg_energy_slope_J_per_s(r.durations_s, L, e, c, K, P_HOTEL)
    # KKT: dE_i/dt_i + lambda = 0 for every leg, with the same lambda > 0.
    assert r.time_price_J_per_s > 0
    np.testing.assert_allclose(-slope, r.time_price_J_per_s, rtol=1e-4)
    # The unconstrained optimum has zero slope on every leg.
    np.testing.assert_allclose(leg_energy_slope_J_per_s(free.durations_s, L, e, c, K, P_HOTEL), 0.0,
                               atol=1e-4 * P_HOTEL)


def test_unconstrained_durations_match_scipy_per_leg():
    rng = np.random.default_rng(11)
    n = 25
    L = rng.uniform(50.0, 3000.0, n)
    th = rng.uniform(0, 2 * math.pi, n)
    e = np.column_stack([np.cos(th), np.sin(th)])
    c = rng.normal(0.0, 0.25, (n, 2))
    r = LegTiming(n).solve(L, e * 3.0, c, K, P_HOTEL)  # unnormalised directions are normalised
    assert r.status == "optimal"
    for i in range(n):
        ref = minimize_scalar(leg_energy_J, bounds=(L[i] / 5.0, L[i] / 0.05), method="bounded",
                              args=(L[i], e[i], c[i], K, P_HOTEL), options={"xatol": 1e-9 * L[i]})
        assert r.durations_s[i] == pytest.approx(ref.x, rel=1e-4), i
        assert r.per_leg_energy_J[i] == pytest.approx(ref.fun, rel=1e-8), i


def test_two_hundred_legs_solve_and_reuse_the_compiled_problem():
    """A re-solve with new data refills the parameters of the problem compiled once (its
    speed is a benchmark's: benchmarks/bench_surveys.py)."""
    rng = np.random.default_rng(0)
    n = 200
    lt = LegTiming(n)
    programs = {k: id(p.problem) for k, p in lt._programs.items()}

    def data():
        return (rng.uniform(100.0, 1000.0, n), rng.uniform(0, 2 * math.pi, n), rng.normal(0, 0.2, (n, 2)))

    first = lt.solve(*data(), K, P_HOTEL, max_speed_m_s=2.0)
    second = lt.solve(*data(), K, P_HOTEL, max_speed_m_s=2.5)
    assert first.status == second.status == "optimal"
    assert {k: id(p.problem) for k, p in lt._programs.items()} == programs  # the same compiled problems
    assert np.all(np.isfinite(second.durations_s))
    assert np.all(second.speeds_through_water_m_s <= 2.5 * (1 + 1e-6))


def test_head_current_faster_than_max_speed_is_infeasible_and_names_the_leg():
    n = 10
    c = np.zeros((n, 2))
    c[7] = [-1.2, 0.0]  # leg 7 flies east into 1.2 m/s
    r = LegTiming(n).solve(np.full(n, 500.0), np.zeros(n), c, K, P_HOTEL, max_speed_m_s=1.0)
    assert r.status == "infeasible" and not r.success
    assert "leg 7" in r.message and "max_speed_m_s 1" in r.message and "1.2 m/s" in r.message
    assert np.all(np.isnan(r.durations_s))


def test_cross_current_faster_than_max_speed_is_infeasible():
    c = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 1.4]])
    r = LegTiming(3).solve([100.0] * 3, [0.0] * 3, c, K, P_HOTEL, max_speed_m_s=1.0)
    assert r.status == "infeasible"
    assert "leg 2" in r.message and "cross current 1.4 m/s" in r.message


def test_total_time_shorter_than_top_speed_allows_is_infeasible():
    r = LegTiming(2).solve([1000.0, 1000.0], [0.0, math.pi], [0.5, 0.0], K, P_HOTEL, max_total_s=1000.0,
                           max_speed_m_s=1.5)
    # at 1.5 m/s through the water: 1000/2.0 + 1000/1.0 = 1500 s are needed
    assert r.status == "infeasible"
    assert "max_total_s 1000 s" in r.message and "1500 s" in r.message and "max_speed_m_s 1.5" in r.message


def test_feasible_total_time_close_to_the_minimum_solves():
    r = LegTiming(2).solve([1000.0, 1000.0], [0.0, math.pi], [0.5, 0.0], K, P_HOTEL, max_total_s=1501.0,
                           max_speed_m_s=1.5)
    assert r.status == "optimal"
    assert r.durations_s.sum() <= 1501.0 * (1 + 1e-7)
    assert np.all(r.speeds_through_water_m_s <= 1.5 * (1 + 1e-6))


def test_strong_following_current_conflicts_with_a_minimum_duration():
    r = LegTiming(1).solve([1000.0], [0.0], [2.0, 0.0], K, P_HOTEL, max_speed_m_s=1.0, min_duration_s=2000.0)
    assert r.status == "infeasible"
    assert "leg 0" in r.message and "min_duration_s 2000 s" in r.message


def test_no_hotel_no_current_no_limit_is_reported_unbounded():
    r = LegTiming(2).solve([100.0, 100.0], [0.0, 0.0], [[0.1, 0.0], [0.0, 0.0]], K, 0.0)
    assert r.status == "unbounded" and "leg 1" in r.message


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"lengths_m": [100.0, 100.0, 100.0, -1.0]}, "leg_timing.lengths_m[3]"),
        ({"lengths_m": [100.0, 100.0, 100.0]}, "leg_timing.lengths_m"),
        ({"lengths_m": [100.0, math.nan, 100.0, 100.0]}, "leg_timing.lengths_m[1]"),
        ({"directions": [[1, 0], [0, 1], [0, 0], [1, 1]]}, "leg_timing.directions[2]"),
        ({"directions": [0.0, 1.0]}, "leg_timing.directions"),
        ({"currents_m_s": [[0, 0], [math.inf, 0], [0, 0], [0, 0]]}, "leg_timing.currents_m_s[1]"),
        ({"currents_m_s": [[0, 0, 0]] * 4}, "leg_timing.currents_m_s"),
        ({"drag_coefficient_W_s3_m3": 0.0}, "leg_timing.drag_coefficient_W_s3_m3"),
        ({"hotel_power_W": -1.0}, "leg_timing.hotel_power_W"),
        ({"max_total_s": -10.0}, "leg_timing.max_total_s"),
        ({"min_speed_m_s": 2.0, "max_speed_m_s": 1.0}, "leg_timing.min_speed_m_s"),
        ({"max_speed_m_s": 0.0}, "leg_timing.max_speed_m_s"),
        ({"min_speed_m_s": math.nan}, "leg_timing.min_speed_m_s"),
    ],
)
def test_bad_input_raises_model_input_error_naming_the_field(kwargs, field):
    args = {"lengths_m": [100.0] * 4, "directions": [0.0] * 4, "currents_m_s": [0.0, 0.0],
            "drag_coefficient_W_s3_m3": K, "hotel_power_W": P_HOTEL}
    args.update(kwargs)
    with pytest.raises(ModelInputError) as err:
        LegTiming(4).solve(**args)
    assert err.value.field == field
    assert str(err.value).startswith(field + ":")


def test_bad_leg_count_raises():
    with pytest.raises(ModelInputError, match=r"leg_timing\.n_legs"):
        LegTiming(0)


def test_random_problems_respect_bounds_and_report_consistent_energy():
    rng = np.random.default_rng(7)
    solvers: dict[int, LegTiming] = {}
    for _ in range(20):
        n = int(rng.integers(1, 30))
        lt = solvers.setdefault(n, LegTiming(n))
        L = rng.uniform(10.0, 2000.0, n)
        th = rng.uniform(0, 2 * math.pi, n)
        c = rng.normal(0.0, 0.3, (n, 2))
        vmin, vmax = float(rng.uniform(0.0, 0.5)), float(rng.uniform(1.2, 3.0))
        r = lt.solve(L, th, c, float(rng.uniform(5, 80)), float(rng.uniform(0, 200)), None, vmin, vmax)
        if r.status == "infeasible":
            assert r.message.startswith("leg ")
            continue
        assert r.status == "optimal"
        assert np.all(np.isfinite(r.durations_s)) and np.all(r.durations_s > 0)
        assert np.all(r.speeds_through_water_m_s <= vmax * (1 + 1e-6))
        assert np.all(r.speeds_through_water_m_s >= vmin * (1 - 1e-6))
        np.testing.assert_allclose(r.ground_speeds_m_s * r.durations_s, L, rtol=1e-12)
        assert r.energy_J == pytest.approx(float(np.sum(r.per_leg_energy_J)), rel=1e-12)
