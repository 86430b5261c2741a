"""Free departure within a window (issue 15): the outer search over the OCP's t0_s, and the
mission option ``timing.departure_window_s``."""

from __future__ import annotations

import math

import pytest

from missions import parse_mission
from missions.errors import MissionValidationError
from models.currents.analytic import TidalCurrent
from models.vehicles.point import PointParams, point_model
from optimizer.departure import plan_departure
from optimizer.planner import Planner
from optimizer.problem import OCP, Boundary, Objective, Timing

PERIOD_S = 2400.0


def tide_transit() -> OCP:
    # a tide along the path that runs against the vehicle at the window's start and turns after
    tide = TidalCurrent(amplitude_m_s=0.25, direction_deg=0.0, period_s=PERIOD_S, phase_rad=math.pi)
    return OCP(model=point_model(PointParams.load({"max_speed_m_s": 0.6})), initial=Boundary({"x": 0.0, "y": 0.0}),
               final=Boundary({"x": 150.0, "y": 0.0}), objective=Objective.energy(),
               timing=Timing(duration_s=500.0, free=True, min_s=10.0, max_s=900.0), current=tide)


def test_free_departure_beats_leaving_at_the_window_start_on_a_reversing_tide() -> None:
    s = plan_departure(Planner(), tide_transit(), (0.0, 0.75 * PERIOD_S), grid=7, refine=6)
    assert s.at_window_start.status == "optimal" and s.result.status == "optimal"
    assert s.best_t0_s is not None and s.best_t0_s > 0.2 * PERIOD_S
    # against an ebb of 0.25 m/s the transit costs far more than riding the flood
    assert s.saving_rel is not None and s.saving_rel > 0.3
    e0, e1 = s.energy_J(s.at_window_start), s.energy_J(s.result)
    assert e1 < e0
    # every departure planned is in the window, and the best is the least of them
    ts = [e["departure_s"] for e in s.evaluations]
    assert min(ts) >= 0.0 and max(ts) <= 0.75 * PERIOD_S
    best = min(e["objective"] for e in s.evaluations if e["objective"] is not None)
    assert s.result.objective == pytest.approx(best)
    # the flood peaks at t = P/2; leaving so the transit straddles it is best
    mid = s.best_t0_s + 0.5 * (s.result.trajectory.t_s[-1] - s.result.trajectory.t_s[0])
    assert abs(mid - 0.5 * PERIOD_S) < 0.15 * PERIOD_S


def test_the_mission_option_is_validated() -> None:
    doc = {"schema_version": "1", "name": "t", "description": "t", "vehicle": {"id": "point"},
           "start": {"x_m": 0.0, "y_m": 0.0},
           "timing": {"mode": "deadline", "deadline_s": 900.0, "departure_window_s": [600.0, 100.0]},
           "geometry": {"type": "transit", "goal": {"x_m": 150.0, "y_m": 0.0}}}
    with pytest.raises(MissionValidationError, match="departure_window_s"):
        parse_mission(doc)
    doc["timing"]["departure_window_s"] = [0.0, 600.0]
    assert parse_mission(doc).timing.departure_window_s == (0.0, 600.0)


def test_a_transit_with_a_departure_window_plans_the_best_departure() -> None:
    from api.service import plan_mission

    doc = {"schema_version": "1", "name": "t", "description": "t", "vehicle": {"id": "point"},
           "current": {"kind": "tidal", "amplitude_m_s": 0.25, "direction_deg": 0.0, "period_s": PERIOD_S,
                       "phase_rad": math.pi},
           "start": {"x_m": 0.0, "y_m": 0.0},
           "timing": {"mode": "deadline", "deadline_s": 900.0, "duration_s": 500.0,
                      "departure_window_s": [0.0, 0.75 * PERIOD_S]},
           "objective": {"kind": "energy"}, "geometry": {"type": "transit", "goal": {"x_m": 150.0, "y_m": 0.0}}}
    out = plan_mission(doc)
    assert out.result.status == "optimal"
    dep = out.document["stats"]["extra"]["departure"]
    assert dep["best_departure_s"] > 0.2 * PERIOD_S and dep["energy_saving_rel"] > 0.3
    assert out.document["trajectory"]["t_s"][0] == pytest.approx(dep["best_departure_s"])
