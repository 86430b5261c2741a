"""Bound back-off: a converged plan whose re-simulated state crosses a bound between collocation
points (the state polynomial overshoots where its collocation points sit on the bound; campaign
c0139, Explorer100's rudder angle by 0.0117 rad) is solved again, warm, with that bound pulled
in, and verified against the mission's own bound. Here the mUV's yaw rate is bounded where the
optimal turn wants more, on a mesh too coarse (refinement off) for the polynomial to stay inside."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from optimizer.planner import BACKOFF_FACTOR, Planner, PlanOptions, RefinementSettings
from optimizer.reference_problems import source_muv_problem
from optimizer.transcription.collocation import CollocationSettings

R_MAX_RAD_S = 0.0459  # the unbounded plan turns at up to 0.0656 rad/s
COARSE = PlanOptions(collocation=CollocationSettings(intervals=20), refinement=RefinementSettings(enabled=False))


def _bounded(name: str, hi: float):
    ocp = source_muv_problem("hard")
    return replace(ocp, constraints=replace(ocp.constraints, state_bounds={name: (-10.0, hi)}))


def test_a_state_bound_crossed_between_collocation_points_is_backed_off_and_verified():
    ocp = _bounded("r", R_MAX_RAD_S)
    res = Planner().plan(ocp, COARSE)
    first = res.attempts[0]
    assert first["status"] == "optimal" and first["verified"] is False  # converged, crossed the bound
    assert res.status == "optimal"
    bo = res.stats.extra["bound_backoff"]
    lo, hi = bo["states"]["r"]["bounds"]
    assert bo["states"]["r"]["mission_bounds"] == [-10.0, R_MAX_RAD_S]
    assert lo == -10.0 and R_MAX_RAD_S - 0.01 < hi < R_MAX_RAD_S  # pulled in, a little
    assert res.attempts[-1]["strategy"].startswith("bound back-off") and res.attempts[-1]["verified"]
    # verified against the mission's bound, not the tightened one: the re-simulated yaw rate holds it
    ver = res.verification
    assert ver["passed"] and not ver["state_excess"]
    assert ver["max_bound_violation"]["states_scaled"] <= ver["tolerances"]["state_fraction_of_scale"]
    tr = res.trajectory
    assert np.max(tr.state("r")) <= hi + 1e-9  # the plan itself keeps the tightened bound
    # the mission object is untouched and the goal is reached
    assert dict(ocp.constraints.state_bounds) == {"r": (-10.0, R_MAX_RAD_S)}
    for name, value in ocp.final.values.items():
        assert tr.state(name)[-1] == pytest.approx(value, abs=1e-6)
    # backing off a bound by a fraction of a percent of the turn rate costs about nothing;
    # the reported energy is the integral of the reported power
    assert bo["energy_J"] == pytest.approx(bo["unverified_energy_J"], rel=1e-3)
    assert bo["energy_J"] >= bo["unverified_energy_J"] - 1e-6  # a tighter bound never saves energy
    t, i = np.unique(tr.t_s, return_index=True)
    assert np.trapezoid(tr.power_W[i, 0], t) == pytest.approx(tr.total_energy_J, rel=5e-3)


def test_the_back_off_is_the_excess_times_the_factor():
    ocp = _bounded("r", R_MAX_RAD_S)
    res = Planner().plan(ocp, COARSE)
    # the ladder backed off from its mesh-twice-as-fine attempt (40 intervals, closer to the
    # path than the 20-interval plan); the same solve without the ladder is that plan itself
    assert res.stats.extra["intervals"] == 40
    plain = Planner().plan(ocp, replace(COARSE, ladder=False, collocation=CollocationSettings(intervals=40)))
    assert plain.status == "bound_violated"
    below, above = plain.verification["state_excess"]["r"]
    assert below == 0.0 and above > 1e-4
    hi = res.stats.extra["bound_backoff"]["states"]["r"]["bounds"][1]
    assert R_MAX_RAD_S - hi == pytest.approx(BACKOFF_FACTOR * above, rel=1e-6)


def test_a_plan_that_still_fails_after_the_back_off_keeps_its_honest_status():
    # heading bounded at 0.434 rad on 15 intervals: the back-off removes the crossing but the
    # plan still misses its path by more than 5 cm, so nothing is kept and the status says why
    ocp = _bounded("theta", 0.433854)
    res = Planner().plan(ocp, replace(COARSE, collocation=CollocationSettings(intervals=15)))
    assert res.status in ("bound_violated", "inaccurate")
    assert "bound_backoff" not in res.stats.extra
    assert any(a["strategy"].startswith("bound back-off") for a in res.attempts)
    assert not res.verification["passed"]
