"""The finer-mesh rung: when the plan's mesh converges to a plan the re-simulation does not follow
and the refined mesh does not converge, the mission is solved afresh on twice as many intervals.
Campaign c0154: the mUV with the source listing's slipstream yaw drive (fins about 1e4 times the
documented authority) spins at up to 30 rad/s on 6 s intervals; the 60-interval plan converges
but its controls re-simulate 28 m off the path, and the 64-interval refined solve stops at the
iteration limit. Planned through the service, as the CLI and the API do."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from api.service import plan_mission
from optimizer.planner import Planner

C0154 = {
    "schema_version": "1",
    "name": "c0154_muv_transit",
    "vehicle": {"id": "muv", "options": {"yaw_drive": "slipstream"}},
    "current": {"kind": "tidal", "amplitude_m_s": 0.0159, "direction_deg": -83.52, "period_s": 44714.2,
                "phase_rad": -1.011, "minor_amplitude_m_s": -0.001},
    "start": {"x_m": -5.45, "y_m": -5.18, "heading_deg": -176.5},
    "timing": {"mode": "fixed", "duration_s": 357.0},
    "objective": {"kind": "energy"},
    "geometry": {"type": "transit", "goal": {"x_m": -1.39, "y_m": -40.92, "heading_deg": -83.5}},
}


@pytest.fixture(scope="module")
def planned():
    return plan_mission(copy.deepcopy(C0154), planner=Planner())


def test_a_mesh_that_cannot_resolve_the_dynamics_is_doubled(planned):
    doc = planned.document
    direct, finer = doc["attempts"][0], doc["attempts"][1]
    assert direct["status"] == "iteration_limit" and direct["intervals"] > 60  # the refined mesh stalled
    assert finer["strategy"].startswith("a mesh twice as fine") and finer["intervals"] == 120
    assert finer["verified"] is True
    assert doc["status"] == "optimal" and doc["stats"]["extra"]["intervals"] == 120
    ver = doc["verification"]
    assert ver["passed"] and ver["goal_position_error_m"] <= 0.05


def test_the_finer_plan_is_the_direct_solve_on_that_mesh(planned):
    # independent: the same mission asked for 120 intervals converges directly to the same plan
    doc120 = copy.deepcopy(C0154)
    doc120["planner"] = {"intervals": 120}
    direct = plan_mission(doc120, planner=Planner()).document
    assert len(direct["attempts"]) == 1 and direct["status"] == "optimal"
    assert planned.document["energy_J"]["total"] == pytest.approx(direct["energy_J"]["total"], rel=1e-6)


def test_the_finer_plan_conserves_energy_and_reaches_the_goal(planned):
    tr = planned.result.trajectory
    t, i = np.unique(tr.t_s, return_index=True)
    assert np.trapezoid(tr.power_W[i, 0], t) == pytest.approx(tr.total_energy_J, rel=5e-3)
    assert tr.t_s[-1] - tr.t_s[0] == pytest.approx(357.0)
    assert tr.state("x")[-1] == pytest.approx(-1.39, abs=1e-6) and tr.state("y")[-1] == pytest.approx(-40.92, abs=1e-6)


def test_a_direct_solve_that_verifies_never_reaches_the_rung():
    doc = copy.deepcopy(C0154)
    doc["vehicle"] = {"id": "muv"}  # the documented yaw drive: the 60-interval plan verifies
    out = plan_mission(doc, planner=Planner()).document
    assert out["status"] == "optimal" and len(out["attempts"]) == 1
