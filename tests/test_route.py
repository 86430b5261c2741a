"""Multi-phase collocation through waypoints with arrival windows."""

from dataclasses import replace

import numpy as np
import pytest

from optimizer.planner import Planner
from optimizer.problem import Waypoint
from optimizer.reference_problems import source_muv_problem


@pytest.fixture(scope="module")
def planner():
    return Planner()


def _route(*waypoints):
    return replace(source_muv_problem("hard"), waypoints=tuple(waypoints), name="route").validate()


def test_route_passes_every_waypoint_within_its_window(planner):
    ocp = _route(Waypoint((20.0, 20.0)), Waypoint((45.0, 10.0), window_s=(170.0, 180.0)))
    r = planner.plan(ocp)
    assert r.status == "optimal"
    passage = np.cumsum(r.objective_terms["phase_durations_s"])
    assert passage[-1] == pytest.approx(300.0, abs=1e-6)
    # IPOPT relaxes inequality bounds by 1e-8 relative (bound_relax_factor): 1e-5 s here
    assert 170.0 - 1e-5 <= passage[1] <= 180.0 + 1e-5
    tr = r.trajectory
    for (wx, wy), t_pass in zip(((20.0, 20.0), (45.0, 10.0)), passage[:2], strict=True):
        i = int(np.argmin(np.abs(tr.t_s - t_pass)))
        assert tr.t_s[i] == pytest.approx(t_pass, abs=1e-9)
        assert np.hypot(tr.state("x")[i] - wx, tr.state("y")[i] - wy) < 1e-6
    assert r.accuracy["resim_goal_position_error_m"] < 0.05
    # The costate equations hold between waypoints; the costate jumps at them.
    assert r.certificate.costate_residual < 1e-6
    assert r.certificate.stationarity_residual < 1e-3


def test_a_waypoint_costs_effort_and_a_tight_window_costs_more(planner):
    direct = planner.plan(source_muv_problem("hard"))
    free = planner.plan(_route(Waypoint((30.0, 25.0))))
    tight = planner.plan(_route(Waypoint((30.0, 25.0), window_s=(125.0, 135.0))))
    assert free.success and tight.success
    assert direct.objective < free.objective < tight.objective
    assert np.cumsum(tight.objective_terms["phase_durations_s"])[0] <= 135.0 + 1e-5


def test_replan_of_a_route_reuses_the_problem(planner):
    a = planner.plan(_route(Waypoint((20.0, 20.0)), Waypoint((45.0, 10.0))))
    b = planner.plan(_route(Waypoint((22.0, 18.0)), Waypoint((44.0, 12.0))), warm=a)
    assert b.status == "optimal" and b.stats.reused_problem
    assert b.stats.iterations < a.stats.iterations


def test_window_that_ends_before_it_starts_is_refused():
    from models.errors import ModelInputError
    with pytest.raises(ModelInputError, match=r"route\.waypoints\[0\]\.window_s"):
        _route(Waypoint((20.0, 20.0), window_s=(100.0, 50.0)))


def test_many_legs_without_windows_keep_positive_phase_guesses(planner):
    """A 64-leg lawnmower: the window logic must not squeeze short legs (it once did, and
    the guess then had negative phase durations and IPOPT diverged)."""
    from benchmarks.bench_scaling import _route_ocp
    from optimizer.guess import phase_duration_guesses
    from optimizer.planner import PlanOptions, RefinementSettings
    from optimizer.transcription.collocation import CollocationSettings

    ocp = _route_ocp(64)
    guesses = phase_duration_guesses(ocp)
    assert guesses.min() > 0 and guesses.sum() == pytest.approx(110.0 * 64)
    r = Planner().plan(ocp, PlanOptions(collocation=CollocationSettings(intervals=4 * 64),
                                        refinement=RefinementSettings(enabled=False)))
    assert r.status == "optimal"


def test_a_window_past_the_guessed_end_keeps_every_phase_positive(planner):
    """A free-time route whose last window opens after the guessed end. The window logic once
    moved that passage past the end and left the last phase a guess of -129.5 s; a phase's guess
    scales its duration variable (T_p = w_p guess_p, w_p >= 0.01), so the NLP could only fly
    it backwards in time and ended at the iteration limit with phases of +-156,000 s (campaign
    c0039, an Explorer100 route, failed so at every rung). Measured after the fix: optimal in
    157 iterations."""
    from optimizer.guess import phase_duration_guesses
    from optimizer.problem import Timing

    ocp = replace(_route(Waypoint((20.0, 20.0)), Waypoint((45.0, 10.0), window_s=(None, 200.0)),
                         Waypoint((48.0, 12.0), window_s=(330.0, None))),
                  timing=Timing(free=True, min_s=1.0, max_s=400.0)).validate()
    assert ocp.timing.guess_s() < 330.0  # the last window opens after the guessed end
    guesses = phase_duration_guesses(ocp)
    assert guesses.min() > 0
    passage = np.cumsum(guesses)
    assert passage[1] <= 200.0 and passage[2] >= 330.0  # the guess respects both windows
    r = planner.plan(ocp)
    assert r.status == "optimal"
    phases = np.asarray(r.objective_terms["phase_durations_s"])
    assert phases.min() > 0
    done = np.cumsum(phases)
    assert done[1] <= 200.0 + 1e-5 and done[2] >= 330.0 - 1e-5 and done[-1] <= 400.0 + 1e-5
    assert np.all(np.diff(r.trajectory.t_s) >= 0)
