"""A plan solved in a local fit of the current and verified in the real field (a survey's
transitions: docs/performance.md §18). When the plan is accurate in the fit, its miss in the
real field is the fit's residual: the mesh is not refined for it and no finer mesh is tried;
the survey then re-solves it in the real field.

The "fit" here is a uniform 2 cm/s east current and the "real field" the same plus 3 mm/s
north. The mUV's dynamics see only the water-relative velocity, so the real-field
re-simulation of the fitted controls drifts north by exactly 0.003 m/s x 300 s = 0.9 m
(plus the plan's own sub-millimetre error in the fit)."""

from __future__ import annotations

import pytest

from missions.survey_planning import _in_real_field
from models.currents.analytic import UniformCurrent
from optimizer.planner import Planner, PlanOptions
from optimizer.reference_problems import source_muv_problem

FIT = UniformCurrent(east_m_s=0.02, north_m_s=0.0)
REAL = UniformCurrent(east_m_s=0.02, north_m_s=0.003)
DRIFT_M = 0.003 * 300.0


@pytest.fixture(scope="module")
def solved():
    pl = Planner()
    ocp = source_muv_problem("hard", current=FIT)
    in_fit = pl.plan(ocp)
    fitted = pl.plan(ocp, PlanOptions(verify_in=REAL))
    real = _in_real_field(pl, ocp, PlanOptions(verify_in=REAL), fitted, REAL, 300.0)
    return in_fit, fitted, real


def test_the_miss_is_the_fits_residual_and_the_mesh_is_left_alone(solved):
    in_fit, fitted, _ = solved
    assert in_fit.status == "optimal" and in_fit.verification["goal_position_error_m"] < 1e-3
    assert fitted.status == "inaccurate"
    # the real-field miss is the analytic drift, to within the plan's own error in the fit
    err = fitted.verification["goal_position_error_m"]
    assert abs(err - DRIFT_M) <= in_fit.verification["goal_position_error_m"] + 1e-6
    # one solve on the plan's 60 intervals: no refinement, no "twice as fine", the same plan
    assert [a["intervals"] for a in fitted.attempts] == [60]
    assert fitted.stats.refinements == 0
    assert fitted.stats.iterations == in_fit.stats.iterations
    assert fitted.objective == pytest.approx(in_fit.objective, rel=1e-12)
    assert any("the fit's residual" in d for d in fitted.diagnosis)


def test_the_real_field_resolve_is_verified_there(solved):
    in_fit, fitted, real = solved
    assert real.status == "optimal" and real.verification["passed"]
    assert real.verification["goal_position_error_m"] < 0.05
    assert real.attempts[-1]["strategy"].startswith("in the real current")
    assert real.stats.iterations == fitted.stats.iterations + real.attempts[-1]["iterations"]
    # another current, another optimum: the re-solve is a plan of its own, not the fitted one
    assert abs(real.objective - in_fit.objective) > 1e-3 * abs(in_fit.objective)
