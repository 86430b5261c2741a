"""Direct collocation on the source's mUV problem: accuracy, energy, certificate, reuse."""


import numpy as np
import pytest

from models.currents.analytic import UniformCurrent
from optimizer.planner import Planner, PlanOptions, RefinementSettings
from optimizer.problem import Objective
from optimizer.reference_problems import SOURCE_GOAL, source_muv_problem
from optimizer.transcription.collocation import CollocationSettings


@pytest.fixture(scope="module")
def planner():
    return Planner()


@pytest.fixture(scope="module")
def default_plan(planner):
    return planner.plan(source_muv_problem("hard"))


def test_default_plan_is_optimal_and_lands_on_goal(default_plan):
    r = default_plan
    assert r.status == "optimal"
    # Re-simulating the optimal controls with CVODES (rtol 1e-10) lands within 5 cm.
    assert r.accuracy["resim_goal_position_error_m"] < 0.05
    assert r.accuracy["tolerance_met"]
    x_end = r.trajectory.x[-1]
    assert x_end[4] == pytest.approx(SOURCE_GOAL["x"], abs=1e-6)
    assert x_end[5] == pytest.approx(SOURCE_GOAL["y"], abs=1e-6)
    assert np.all(np.abs(r.trajectory.u[:, 0]) <= 1.5 + 1e-7)


def test_default_plan_matches_fine_mesh(planner, default_plan):
    fine = planner.plan(source_muv_problem("hard"), PlanOptions(
        collocation=CollocationSettings(intervals=240), refinement=RefinementSettings(enabled=False)))
    assert fine.status == "optimal"
    assert default_plan.objective == pytest.approx(fine.objective, rel=1e-4)


def test_energy_is_the_integral_of_power(default_plan):
    tr = default_plan.trajectory
    # Cumulative energy from the collocation quadrature ends at the reported energy ...
    assert tr.energy_J[-1, 0] == pytest.approx(default_plan.objective_terms["energy_J"], rel=1e-12)
    # ... and agrees with an independent trapezoid of the sampled power.
    trap = np.trapezoid(tr.power_W[:, 0], tr.t_s)
    assert trap == pytest.approx(tr.total_energy_J, rel=2e-3)
    parts = tr.energy_breakdown_J()
    assert parts["hotel"] == pytest.approx(2.0 * 300.0, rel=1e-9)
    assert parts["total"] == pytest.approx(parts["propulsion"] + parts["actuators"] + parts["hotel"], rel=1e-12)


def test_effort_objective_is_the_quadrature_of_u_squared(default_plan):
    terms = default_plan.objective_terms
    assert default_plan.objective == pytest.approx(terms["effort_A2s"], rel=1e-9)
    tr = default_plan.trajectory
    trap = np.trapezoid(np.sum(tr.u**2, axis=1), tr.t_s)
    assert trap == pytest.approx(terms["effort_A2s"], rel=5e-3)


def test_pontryagin_certificate(default_plan):
    c = default_plan.certificate
    assert c is not None
    assert c.stationarity_residual < 1e-3
    assert c.hamiltonian_expected_constant
    assert c.hamiltonian_variation < 2e-3
    assert c.costate_residual < 1e-6
    assert c.hamiltonian_variation_all < 0.5



def test_costates_satisfy_stationarity_in_closed_form(default_plan):
    # 2 r u1 + b21 lambda2 = 0 (docs/models.md §1.4) wherever I is inside its bounds.
    from models.vehicles.muv import MuvParams
    b21 = MuvParams.default().coefficients()["b21"]
    tr, lam = default_plan.trajectory, default_plan.costates
    # t0 is not a collocation point (its control is extrapolated): skip it.
    inside = (np.abs(tr.u[:, 0]) < 1.49) & (tr.t_s > 0)
    resid = 2.0 * tr.u[inside, 0] + b21 * lam[inside, 1]
    assert np.max(np.abs(resid)) < 1e-3 * np.max(np.abs(tr.u[:, 0]))


def test_smoothing_does_not_move_the_optimum(planner):
    opts = PlanOptions(refinement=RefinementSettings(enabled=False))
    a = planner.plan(source_muv_problem("hard", smoothing_eps=1e-4), opts)
    b = planner.plan(source_muv_problem("hard", smoothing_eps=1e-6), opts)
    assert a.status == b.status == "optimal"
    assert a.objective == pytest.approx(b.objective, rel=1e-5)


def test_penalty_form_approaches_hard_form(planner, default_plan):
    prev = -np.inf
    for weight in (1e1, 1e2, 1e3):
        r = planner.plan(source_muv_problem("penalty", penalty_weight=weight),
                         PlanOptions(refinement=RefinementSettings(enabled=False)))
        assert r.success
        # A penalty problem relaxes the hard one: its optimum is lower, and rises with F.
        assert r.objective <= default_plan.objective * (1 + 1e-6)
        assert r.objective >= prev - 1e-9
        prev = r.objective
    assert prev == pytest.approx(default_plan.objective, rel=0.02)


def test_replan_reuses_built_problem(planner, default_plan):
    ocp = source_muv_problem("hard", goal={"x": 58.0, "y": 32.0})
    r = planner.plan(ocp, warm=default_plan)
    assert r.status == "optimal"
    assert r.stats.reused_problem
    assert r.stats.build_time_s == 0.0
    assert r.trajectory.x[-1, 4] == pytest.approx(58.0, abs=1e-6)
    assert r.stats.iterations < default_plan.stats.iterations


def test_new_current_forecast_is_a_parameter(planner):
    opts = PlanOptions(refinement=RefinementSettings(enabled=False))
    a = planner.plan(source_muv_problem("hard", current=UniformCurrent(east_m_s=0.03, north_m_s=0.0)), opts)
    b = planner.plan(source_muv_problem("hard", current=UniformCurrent(east_m_s=-0.03, north_m_s=0.01)), opts)
    assert a.success and b.success
    assert b.stats.reused_problem and b.stats.build_time_s == 0.0
    # A following current makes the transit cheaper than an opposing one.
    assert a.objective < b.objective


def test_energy_objective_costs_less_energy_than_effort(planner, default_plan):
    r = planner.plan(source_muv_problem("hard", objective=Objective.energy()))
    assert r.status == "optimal"
    assert r.trajectory.total_energy_J < default_plan.trajectory.total_energy_J
    assert r.objective == pytest.approx(r.trajectory.total_energy_J, rel=1e-9)


def test_legendre_scheme_agrees_with_radau(planner, default_plan):
    r = planner.plan(source_muv_problem("hard"), PlanOptions(
        collocation=CollocationSettings(scheme="legendre", intervals=80)))
    assert r.status == "optimal"
    assert r.objective == pytest.approx(default_plan.objective, rel=1e-4)
