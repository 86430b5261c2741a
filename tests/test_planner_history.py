"""A plan does not depend on what its Planner planned before. A service, a campaign worker or a
Dask worker keeps one Planner for many missions (its caches of built NLPs, verifiers, top
speeds and steady-state tables); each cached item must be a function of its key only.

The steady-state table seeds the straight-line guess. It was cached per model while its top
speed depends on the control bounds too, so a mission planned after one with tighter current
limits started from another guess (measured on the mUV source problem after the same problem
with I_net limited to +-1.2 A: the same 25 iterations, an energy 4e-12 J different; in hard
missions a different guess can change the status)."""

from __future__ import annotations

import copy
from dataclasses import replace

from api.service import new_planner, plan_mission
from optimizer.planner import Planner
from optimizer.reference_problems import source_muv_problem


def test_the_steady_table_is_keyed_by_the_control_bounds():
    base = source_muv_problem("hard")
    tight = replace(base, constraints=replace(base.constraints, control_bounds={"I_net": (-1.2, 1.2)}))
    pl = Planner()
    t_tight, t_base = pl.steady_table(tight), pl.steady_table(base)
    assert t_tight[0][-1, base.model.surge_index] < 0.99 * t_base[0][-1, base.model.surge_index]
    assert pl.top_speed(tight) < pl.top_speed(base)


def test_a_plan_is_bitwise_the_same_after_another_mission():
    base = source_muv_problem("hard")
    tight = replace(base, constraints=replace(base.constraints, control_bounds={"I_net": (-1.2, 1.2)}))
    fresh = Planner().plan(base)
    pl = Planner()
    first = pl.plan(tight)
    after = pl.plan(base)
    assert first.status == "optimal" and fresh.status == "optimal"
    assert after.stats.iterations == fresh.stats.iterations
    assert after.objective == fresh.objective  # bitwise: the same guess, the same iterates
    assert (after.trajectory.x == fresh.trajectory.x).all()


MISSION = {
    "schema_version": "1", "name": "history", "vehicle": {"id": "muv"},
    "current": {"kind": "uniform", "east_m_s": 0.01, "north_m_s": -0.005},
    "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
    "timing": {"mode": "fixed", "duration_s": 200.0},
    "objective": {"kind": "energy"},
    "geometry": {"type": "transit", "goal": {"x_m": 25.0, "y_m": 10.0, "heading_deg": 20.0}},
}


def test_through_the_service_a_shared_planner_gives_the_fresh_planners_plan():
    limited = copy.deepcopy(MISSION)
    limited["limits"] = {"controls": {"I_net": [-1.2, 1.2]}}
    shared = new_planner()
    plan_mission(copy.deepcopy(limited), planner=shared)
    a = plan_mission(copy.deepcopy(MISSION), planner=shared).document
    b = plan_mission(copy.deepcopy(MISSION), planner=new_planner()).document
    assert a["status"] == b["status"] == "optimal"
    assert a["stats"]["iterations"] == b["stats"]["iterations"]
    assert a["energy_J"]["total"] == b["energy_J"]["total"]
