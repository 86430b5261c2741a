"""FATROP on the stage-ordered collocation NLP (optimizer/transcription/fatrop_stage.py).

The reordered NLP is the planner's NLP, row for row; FATROP's plan of the source transit is
IPOPT's (objective, states, costates from the multipliers); a stop at the iteration limit is
a status; and the choice works through the mission file, the CLI and the HTTP API.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from typing import Any

import casadi as ca
import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app
from missions.errors import MissionValidationError
from missions.loader import parse_mission
from models.currents.analytic import TidalCurrent
from optimizer.guess import straight_line
from optimizer.planner import Planner, PlanOptions, default_mesh
from optimizer.problem import Waypoint
from optimizer.reference_problems import source_muv_problem
from optimizer.transcription.collocation import BuiltCollocation, CollocationSettings, solve_collocation
from tests.conftest import real_service_ready, source_transit_mission

FATROP = CollocationSettings(solver="fatrop")
runner = CliRunner()


@pytest.fixture(scope="module")
def transit_plans() -> dict[str, Any]:
    ocp = source_muv_problem("hard")
    return {s: Planner().plan(ocp, PlanOptions(collocation=CollocationSettings(solver=s))) for s in ("ipopt", "fatrop")}


def test_the_stage_ordered_nlp_is_the_planners_nlp_row_for_row() -> None:
    """A route with two waypoints (three phases, a free passage time each) in a tidal current, so
    the phase durations, the phases' start times and the time-varying current all enter: at a
    random point the stage-ordered objective equals the planner's, every stage row maps to the
    planner's row (continuity negated back), and the copies of T close their gaps exactly."""
    ocp = replace(source_muv_problem("hard"), waypoints=(Waypoint((20.0, 20.0)), Waypoint((45.0, 10.0))),
                  current=TidalCurrent(amplitude_m_s=0.05, period_s=900.0), name="route").validate()
    mesh = default_mesh(ocp, 24)
    built = BuiltCollocation(ocp, FATROP, mesh)
    st = built.solver
    rng = np.random.default_rng(7)
    w = rng.uniform(0.5, 1.5, built.layout.n_w)
    p = built.parameters(ocp, np.full(ocp.model.nx, 2.0), np.full(ocp.model.nu, 0.5), 3.0)
    ref = ca.Function("ref", [built._nlp["x"], built._nlp["p"]], [built._nlp["f"], built._nlp["g"]])
    f_ref, g_ref = (np.asarray(v).ravel() for v in ref(w, p))
    f_st, g_st = (np.asarray(v).ravel() for v in st.nlp_function(st.to_stage(w), p))
    assert built.n_phases == 3
    assert f_st[0] == pytest.approx(f_ref[0], rel=1e-13)
    assert np.max(np.abs(st.rows_back(g_st) - g_ref)) < 1e-12 * max(1.0, np.max(np.abs(g_ref)))
    gaps = ~st._mapped
    assert gaps.sum() == built.K * built.n_phases  # one T gap per phase duration and interval
    assert np.max(np.abs(g_st[gaps])) == 0.0
    assert g_st.size == built.layout.n_g + gaps.sum()


def test_fatrop_finds_ipopts_optimum_of_the_source_transit(transit_plans: dict[str, Any]) -> None:
    """Two solvers, one NLP: the same optimum to IPOPT's tolerance, and the same costates from the
    multipliers (which checks how the multipliers are mapped back, continuity signs included)."""
    ip, fa = transit_plans["ipopt"], transit_plans["fatrop"]
    assert ip.status == fa.status == "optimal"
    assert fa.stats.extra["solver"] == "fatrop" and "FATROP" in fa.message
    assert fa.objective == pytest.approx(ip.objective, rel=1e-8)
    assert fa.trajectory.total_energy_J == pytest.approx(ip.trajectory.total_energy_J, rel=1e-7)
    scale = np.max(np.abs(ip.trajectory.x), axis=0) + 1e-9
    assert np.max(np.abs(fa.trajectory.x - ip.trajectory.x) / scale) < 1e-4  # 1.2e-5 measured
    lam_scale = np.max(np.abs(ip.costates))
    assert np.max(np.abs(fa.costates - ip.costates)) < 1e-4 * lam_scale
    assert fa.certificate.stationarity_residual < 1e-4
    assert fa.accuracy["resim_goal_position_error_m"] < 0.005
    assert fa.stats.iterations <= 40  # 26 measured (IPOPT: 25)


def test_fatrop_at_its_iteration_limit_is_a_status_not_an_exception() -> None:
    ocp = source_muv_problem("hard")
    cs = replace(FATROP, max_iter=5)
    built = BuiltCollocation(ocp, cs, default_mesh(ocp, 30))
    res, _ = solve_collocation(ocp, built, straight_line(ocp))
    assert res.status == "iteration_limit"
    assert "FATROP" in res.message and "Fatrop_Maximum_Iterations_Exceeded" in res.stats.solver_status
    assert 5 <= res.stats.iterations <= 6


def test_planner_solver_is_a_mission_field_and_bad_values_name_it() -> None:
    m = source_transit_mission()
    m["planner"] = {"solver": "fatrop"}
    assert parse_mission(m).planner.solver == "fatrop"
    m["planner"] = {"solver": "fatropp"}
    with pytest.raises(MissionValidationError) as e:
        parse_mission(m)
    assert e.value.errors[0]["field"] == "planner.solver"


def test_cli_solver_option(tmp_path: Any, transit_plans: dict[str, Any]) -> None:
    r = runner.invoke(app, ["plan", "--solver", "fatrop", "--out", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["status"] == "optimal" and doc["mission"]["planner"]["solver"] == "fatrop"
    assert doc["stats"]["extra"]["solver"] == "fatrop"
    assert doc["objective"] == pytest.approx(transit_plans["ipopt"].objective, rel=1e-8)
    bad = runner.invoke(app, ["plan", "--solver", "bogus"])
    assert bad.exit_code == 2 and "solver" in bad.output and "bogus" in bad.output
    shooting = runner.invoke(app, ["plan", "--solver", "fatrop", "--method", "shooting"])
    assert shooting.exit_code == 2 and "planner.solver" in shooting.output


@pytest.mark.skipif(not real_service_ready(), reason="api.service has no plan_mission yet")
def test_http_solver_query(make_client: Any, transit_plans: dict[str, Any]) -> None:
    c = make_client(sync_timeout_s=120.0)
    r = c.post("/v1/plans?solver=fatrop", json=source_transit_mission())
    assert r.status_code == 201, r.text
    body = r.json()
    plan = body.get("plan", body)
    assert body["status"] == "optimal"
    assert plan["mission"]["planner"]["solver"] == "fatrop" and plan["stats"]["extra"]["solver"] == "fatrop"
    assert plan["objective"] == pytest.approx(transit_plans["ipopt"].objective, rel=1e-8)
    bad = c.post("/v1/plans?solver=bogus", json=source_transit_mission())
    assert bad.status_code == 422 and "solver" in bad.text


def test_a_replan_keeps_the_plans_solver() -> None:
    """The override is written into the plan's mission, so a re-plan from the stored document
    (after a restart) is solved by FATROP too, and still lands on the goal."""
    from api.service.planning import plan_mission, replan

    first = plan_mission(source_transit_mission(), solver="fatrop")
    assert first.document["mission"]["planner"]["solver"] == "fatrop"
    again = replan(first.document, state={}, time_s=100.0)
    doc = again.document
    assert doc["status"] == "optimal" and doc["stats"]["extra"]["solver"] == "fatrop"
    x, y = doc["trajectory"]["states"]["x_m"][-1], doc["trajectory"]["states"]["y_m"][-1]
    assert math.hypot(x - 60.0, y - 30.0) < 1e-6


def test_batch_settings_take_a_solver_and_keep_the_old_task_keys() -> None:
    from api.service.batch_spec import PlanSettings, parse_settings
    from models.errors import ModelInputError

    assert parse_settings({"solver": "fatrop"}) == PlanSettings(solver="fatrop")
    # a spec without a solver hashes as before the setting existed (stored results stay found)
    assert parse_settings({"method": "collocation"}).as_dict() == {"method": "collocation", "objective": None}
    with pytest.raises(ModelInputError) as e:
        parse_settings({"solver": "snopt"})
    assert e.value.field == "settings.solver"
