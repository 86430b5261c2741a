"""A mission that ends at rest, for a vehicle that cannot stop in finite time (Explorer100).

Explorer100's propeller runs forward only, so near rest nothing brakes the surge faster than in
proportion to the speed and a vehicle moving through the water never returns to rest
(docs/performance.md §22). A plan ending at rest may then only drift at rest from its start; the
planner checks that drift before it solves (optimizer/diagnosis.py, check_rest_end) and says so,
instead of spending its iteration budget and reporting a speed argument (campaign c0272: "the
fastest plan takes 1211 s").
"""

from __future__ import annotations

import copy
import json
import re

import casadi as ca
import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app
from api.service import plan_mission, validate_mission
from missions.build import build_ocp
from models.catalog import build_vehicle
from optimizer.diagnosis import check_rest_end
from optimizer.planner import Planner

TOL_M = 0.05
MISSION = {
    "schema_version": "1", "name": "e100_rest", "vehicle": {"id": "explorer100"},
    "timing": {"mode": "fixed", "duration_s": 200.0}, "objective": {"kind": "energy"},
    "geometry": {"type": "transit", "goal": {"x_m": 100.0, "y_m": 0.0, "rest": True}},
}


def mission(**changes: object) -> dict:
    d = copy.deepcopy(MISSION)
    for k, v in changes.items():
        d[k] = v
    return d


def ocp_of(data: dict):
    return build_ocp(validate_mission(data), data_dir=".").ocp


def miss_in(message: str) -> float:
    """The drift's miss distance (m) quoted in a diagnosis."""
    m = re.search(r"(?:ends|no closer than) ([0-9.e+-]+) m", message) or re.search(r"start, ([0-9.e+-]+) m", message)
    assert m is not None, message
    return float(m.group(1))


def test_the_premise_no_control_brakes_faster_than_in_proportion_to_the_speed() -> None:
    """u' / u stays bounded below as u -> 0 over every propeller speed and current the model allows,
    so u(t) >= u(0) exp(-L t) > 0 (Gronwall); a coasting run from 1 m/s is still moving after 1000 s."""
    m = build_vehicle("explorer100")
    assert m.stops_in_finite_time is False and build_vehicle("muv").stops_in_finite_time is True
    x, u = ca.SX.sym("x", m.nx), ca.SX.sym("u", m.nu)
    f = ca.Function("f", [x, u], [m.dynamics(x, u, ca.DM.zeros(2))[0]])
    n_max, i_lo, i_hi = m.x_ub[1], m.u_lb[0], m.u_ub[0]
    worst = {}
    for speed in (1e-2, 1e-3, 1e-4):
        rates = [float(f([speed, n, 0, 0, 0, 0, 0], [i, 0])) / speed
                 for n in np.linspace(0.0, n_max, 26) for i in np.linspace(i_lo, i_hi, 5)]
        worst[speed] = min(rates)
    # measured: -9.4e-4, -9.4e-5, -9.4e-6 per s (quadratic drag); a braking law that stops in finite
    # time (u' ~ -sqrt(u), say) would make u'/u grow without bound as u -> 0 instead
    assert all(np.isfinite(v) for v in worst.values())
    assert worst[1e-2] < 0.0 and worst[1e-4] >= worst[1e-3] >= worst[1e-2], worst
    sim = ca.integrator("sim", "cvodes", {"x": x, "p": u, "ode": m.dynamics(x, u, ca.DM.zeros(2))},
                        0.0, 1000.0, {"abstol": 1e-12, "reltol": 1e-10})
    end = np.asarray(sim(x0=[1.0, 0, 0, 0, 0, 0, 0], p=[i_lo, 0])["xf"]).ravel()
    assert 0.0 < end[0] < 0.05


def test_still_water_rest_end_is_refused_before_any_solve_with_the_real_reason() -> None:
    r = Planner().plan(ocp_of(mission()))
    assert r.status == "infeasible" and r.trajectory is None and r.stats.iterations == 0
    assert "cannot stop in finite time" in r.message and "still water" in r.message
    assert miss_in(r.message) == pytest.approx(100.0, abs=1e-3)


def test_a_drift_that_reaches_the_goal_passes_and_one_that_misses_is_measured() -> None:
    """Uniform current (0.1, 0.05) m/s for 200 s drifts (20, 10) m: a goal there passes the check; a goal
    1 m further north misses by 1 m (analytic)."""
    cur = {"kind": "uniform", "east_m_s": 0.1, "north_m_s": 0.05}
    hit = ocp_of(mission(current=cur, geometry={"type": "transit", "goal": {"x_m": 20.0, "y_m": 10.0, "rest": True}}))
    ok = check_rest_end(hit, TOL_M)
    assert ok.feasible, ok.message
    assert miss_in(ok.message) < 1e-6
    off = ocp_of(mission(current=cur, geometry={"type": "transit", "goal": {"x_m": 20.0, "y_m": 11.0, "rest": True}}))
    bad = check_rest_end(off, TOL_M)
    assert not bad.feasible
    assert miss_in(bad.message) == pytest.approx(1.0, abs=1e-6)


def test_free_duration_uses_the_closest_pass_in_the_allowed_window() -> None:
    """Drifting east at 0.1 m/s the vehicle passes (20, 0) at 200 s: inside [100, 300] s it passes the
    check; a goal 5 m north of that line comes no closer than 5 m."""
    cur = {"kind": "uniform", "east_m_s": 0.1, "north_m_s": 0.0}
    timing = {"mode": "free", "min_s": 100.0, "max_s": 300.0}
    on_line = mission(current=cur, timing=timing, objective={"kind": "time"},
                      geometry={"type": "transit", "goal": {"x_m": 20.0, "y_m": 0.0, "rest": True}})
    assert check_rest_end(ocp_of(on_line), TOL_M).feasible
    north = mission(current=cur, timing=timing, objective={"kind": "time"},
                    geometry={"type": "transit", "goal": {"x_m": 20.0, "y_m": 5.0, "rest": True}})
    c = check_rest_end(ocp_of(north), TOL_M)
    assert not c.feasible and "no closer than" in c.message
    assert miss_in(c.message) == pytest.approx(5.0, abs=1e-3)


def test_a_goal_passed_at_speed_and_a_vehicle_that_can_stop_are_not_touched() -> None:
    at_speed = ocp_of(mission(geometry={"type": "transit", "goal": {"x_m": 100.0, "y_m": 0.0, "rest": False}}))
    assert check_rest_end(at_speed, TOL_M).feasible
    muv = ocp_of(mission(vehicle={"id": "muv"}, geometry={"type": "transit", "goal": {"x_m": 40.0, "y_m": 0.0,
                                                                                      "rest": True}}))
    assert check_rest_end(muv, TOL_M).feasible


def test_service_cli_and_http_report_it_as_an_infeasible_plan(make_client, tmp_path) -> None:
    doc = plan_mission(mission()).document
    assert doc["status"] == "infeasible" and any("cannot stop in finite time" in d for d in doc["diagnosis"])
    path = tmp_path / "rest.json"
    path.write_text(json.dumps(mission()))
    r = CliRunner().invoke(app, ["plan", str(path), "--out", str(tmp_path / "out")])
    assert r.exit_code == 3, r.output
    assert "cannot stop in finite time" in r.output
    c = make_client(sync_timeout_s=120.0)
    h = c.post("/v1/plans", json=mission())
    assert h.status_code == 201, h.text
    assert h.json()["status"] == "infeasible"
    assert "cannot stop in finite time" in h.json()["plan"]["message"]
