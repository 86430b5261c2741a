"""The optimum against today's baselines (issue 15), on the point vehicle: closed-form cases
(uniform current: the straight line at the best constant speed is optimal) and strong fields
where the optimum must never spend more than any baseline that reaches the goal."""

from __future__ import annotations

import numpy as np
import pytest

from models.currents import field_from_spec
from models.currents.analytic import UniformCurrent
from models.vehicles.point import PointParams, point_model
from optimizer.baselines.crabbed import crabbed_baseline, waypoint_flight
from optimizer.baselines.savings import compare_plans
from optimizer.planner import Planner, PlanOptions
from optimizer.problem import OCP, Boundary, Objective, Timing

PP = PointParams.load({"max_speed_m_s": 0.6})
GOAL = (300.0, 100.0)


def transit(current, deadline_s: float = 2000.0) -> OCP:
    return OCP(model=point_model(PP), initial=Boundary({"x": 0.0, "y": 0.0}),
               final=Boundary({"x": GOAL[0], "y": GOAL[1]}), objective=Objective.energy(),
               timing=Timing(duration_s=0.5 * deadline_s, free=True, min_s=10.0, max_s=deadline_s), current=current)


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner()


def test_uniform_current_optimum_equals_the_crabbed_constant_speed_baseline(planner: Planner) -> None:
    ocp = transit(UniformCurrent(east_m_s=0.1, north_m_s=-0.15))
    c = compare_plans(planner, ocp, PlanOptions())
    a, b, t = c.baselines
    assert c.optimum.status == "optimal" and a.status == "reached"
    # the straight line at constant speed is optimal for the point vehicle in a uniform current
    assert c.optimum.energy_J == pytest.approx(a.energy_J, rel=1e-3)
    assert c.optimum.duration_s == pytest.approx(a.duration_s, rel=1e-3)
    # and its speed through the water is the constant speed the 1-D search found
    v = c.optimum.result.trajectory.outputs[:, 0]
    assert np.median(v) == pytest.approx(a.speed_m_s, rel=2e-3)
    # closed form: energy-optimal constant speed minimises (k v^3 / eta + P_h) / ground speed
    k, eta, ph = PP.drag_power_coefficient_W_s3_per_m3, PP.propulsive_efficiency, PP.hotel_power_W
    e = np.array(GOAL) / np.hypot(*GOAL)
    cur = np.array([0.1, -0.15])
    c_par, c_perp = cur @ e, np.hypot(*(cur - (cur @ e) * e))
    vs = np.linspace(0.2, 0.6, 40001)
    per_m = (k * vs**3 / eta + ph) / (c_par + np.sqrt(vs**2 - c_perp**2))
    assert a.speed_m_s == pytest.approx(vs[np.argmin(per_m)], rel=2e-3)
    assert a.energy_J == pytest.approx(np.min(per_m) * np.hypot(*GOAL), rel=1e-4)
    # never worse than any baseline (1e-4: the baselines' own re-simulation and capture tolerance)
    for base in (a, b, t):
        assert base.ok
        assert c.optimum.energy_J <= base.energy_J * (1 + 1e-4), base.name
    # the ruckig leg pays for its ramps and the time-optimal plan for its speed
    assert c.savings()["ruckig_legs"] > 1e-3 and c.savings()["time_optimal"] > 0.1


@pytest.mark.parametrize("spec", [
    {"kind": "jet", "peak_m_s": 0.3, "width_m": 40.0, "x_m": 150.0, "y_m": 0.0, "direction_deg": 90.0},
    {"kind": "drifting_vortex", "x_m": 150.0, "y_m": -20.0, "core_radius_m": 50.0, "peak_speed_m_s": 0.3,
     "drift_north_m_s": 0.05},
], ids=["jet", "eddy"])
def test_the_optimum_is_never_worse_than_a_baseline_in_strong_fields(planner: Planner, spec: dict) -> None:
    c = compare_plans(planner, transit(field_from_spec(spec)), PlanOptions())
    assert c.optimum.status == "optimal"
    reached = [b for b in c.baselines if b.ok]
    assert len(reached) == 3
    for b in reached:
        assert c.optimum.energy_J <= b.energy_J * (1 + 1e-4), b.name
    # a field this strong leaves something to save against the straight line
    assert c.savings()["crabbed_constant_speed"] > 0.01


def test_a_behaviour_that_cannot_crab_across_a_jet_as_fast_as_itself_is_unreachable(planner: Planner) -> None:
    jet = field_from_spec({"kind": "jet", "peak_m_s": 0.9, "width_m": 40.0, "x_m": 150.0, "direction_deg": 90.0})
    ocp = transit(jet)
    a = crabbed_baseline(planner, ocp, PlanOptions())
    assert a.status == "unreachable" and not a.ok
    assert a.closest_approach_m is not None and a.closest_approach_m > 10.0
    f = waypoint_flight(jet, np.zeros(2), np.array(GOAL), 0.5, 0.0, 2000.0)
    assert not f.reached and "swept" in f.note


def test_strong_field_kinds_are_registered_and_exact() -> None:
    jet = field_from_spec({"kind": "jet", "peak_m_s": 0.4, "width_m": 10.0, "x_m": 5.0, "y_m": 0.0,
                           "direction_deg": 90.0})
    assert jet.velocity(np.array([5.0, 7.0])) == pytest.approx([0.0, 0.4], abs=1e-12)
    assert jet.velocity(np.array([15.0, 0.0]))[1] == pytest.approx(0.4 * np.exp(-1.0), rel=1e-12)
    eddy = field_from_spec({"kind": "drifting_vortex", "x_m": 0.0, "y_m": 0.0, "core_radius_m": 10.0,
                            "peak_speed_m_s": 0.3, "drift_north_m_s": 0.1})
    r_peak = 1.1209106
    assert np.hypot(*eddy.velocity(np.array([10 * r_peak, 0.0]), 0.0)) == pytest.approx(0.3, rel=1e-6)
    # the centre has moved 10 m north after 100 s: the peak ring moves with it
    assert np.hypot(*eddy.velocity(np.array([10 * r_peak, 10.0]), 100.0)) == pytest.approx(0.3, rel=1e-6)
    assert field_from_spec(eddy.spec()).spec() == eddy.spec()


def test_the_strong_current_library_is_what_its_script_writes_and_builds(tmp_path) -> None:
    import importlib.util

    import yaml

    from missions import LIBRARY_DIR, build_ocp, load_mission

    folder = LIBRARY_DIR / "strong_currents"
    spec = importlib.util.spec_from_file_location("make_strong", folder / "make_strong_missions.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    files = sorted(folder.glob("strong_*.yaml"))
    assert len(files) == 24  # 4 fields x 2 strengths x 3 vehicles
    for path in files:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
        _, vid, kind, pct = doc["name"].split("_", 3) if doc["vehicle"]["id"] != "explorer100" else \
            ("strong", "explorer100", *doc["name"].split("_")[2:])
        assert doc == mod.mission(vid, kind, pct)
        load_mission(path)
        if pct == "50" and kind == "jet":  # one build per vehicle
            assert build_ocp(load_mission(path), data_dir=folder).ocp.model.position_index is not None
        field = field_from_spec(doc["current"])
        # the field's peak on the box of the transit is the stated fraction of the top speed (the
        # double gyre's nominal peak pi A: its time-varying part, epsilon 0.1, adds up to 20 %)
        D, v_top, _ = mod.VEHICLES[vid]
        peak = field.speed_bound((-0.2 * D, 1.2 * D), (-0.6 * D, 0.6 * D), (0.0, 14400.0), n_xy=61, n_t=9)
        if kind == "gyre":
            assert np.pi * doc["current"]["amplitude_m_s"] == pytest.approx(mod.FRACTIONS[pct] * v_top, rel=1e-6)
            assert mod.FRACTIONS[pct] * v_top <= peak <= 1.25 * mod.FRACTIONS[pct] * v_top
        else:
            assert peak == pytest.approx(mod.FRACTIONS[pct] * v_top, rel=0.02), path.name
