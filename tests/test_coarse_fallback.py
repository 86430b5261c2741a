"""The mesh-sequencing rung's coarse plan as the ladder's last resort: when no rung converges on
the plan's mesh but the coarse solve of the mission itself passed the whole verification, that
plan is returned, saying so (campaign c0155, an mUV route: every solve on 60 intervals stalls at
the iteration limit, the 19-interval solve converges in 24 iterations and verifies). Real
stalls take thousands of iterations, so the failure on the plan's mesh is forced here; the
coarse solve and its verification are real."""

from __future__ import annotations

import numpy as np
import pytest

from optimizer.planner import Planner, PlanOptions, RefinementSettings
from optimizer.reference_problems import source_muv_problem
from optimizer.transcription.collocation import CollocationSettings

K_PLAN = 120


@pytest.fixture
def plan_mesh_fails(monkeypatch):
    """Every solve on more intervals than the coarse mesh reports iteration_limit (a stall on the plan's mesh)."""
    real = Planner._refined

    def refined(self, ocp, opts, g, warm_raw, mesh, ledger, name, **kwargs):
        res = real(self, ocp, opts, g, warm_raw, mesh, ledger, name, **kwargs)
        if len(mesh) - 1 > K_PLAN // 3:
            res.status = "iteration_limit"
            ledger.attempts[-1]["status"] = "iteration_limit"
        return res

    monkeypatch.setattr(Planner, "_refined", refined)


def test_a_verified_coarse_plan_is_kept_when_no_rung_converges(plan_mesh_fails):
    ocp = source_muv_problem("hard")
    res = Planner().plan(ocp, PlanOptions(collocation=CollocationSettings(intervals=K_PLAN)))
    assert res.status == "optimal"
    fb = res.stats.extra["coarse_fallback"]
    assert fb["plan_mesh_intervals"] == K_PLAN and fb["intervals"] == K_PLAN // 3
    assert res.stats.extra["intervals"] == K_PLAN // 3
    ver = res.verification
    assert ver["passed"] and ver["goal_position_error_m"] <= 0.05
    kept = [a for a in res.attempts if a.get("kept")]
    assert len(kept) == 1 and "coarse" in kept[0]["strategy"] and "stage" not in kept[0]
    # every rung after it was still tried on the plan's mesh (the fallback never pre-empts one)
    assert [a["status"] for a in res.attempts if "coarse" not in a["strategy"]].count("iteration_limit") >= 3
    # the coarse plan is a plan of the mission: the goal reached, the duration the mission's,
    # and the reported energy the integral of the reported power
    tr = res.trajectory
    assert tr.t_s[-1] - tr.t_s[0] == pytest.approx(ocp.timing.duration_s)
    for name, value in ocp.final.values.items():
        assert tr.state(name)[-1] == pytest.approx(value, abs=1e-6)
    t, i = np.unique(tr.t_s, return_index=True)
    assert np.trapezoid(tr.power_W[i, 0], t) == pytest.approx(tr.total_energy_J, rel=5e-3)


def test_an_unverified_coarse_plan_is_not_kept(plan_mesh_fails, monkeypatch):
    ladder = Planner._ladder
    monkeypatch.setattr(Planner, "_ladder", lambda self, *a: [s for s in ladder(self, *a) if "coarse" in s[0]])
    strict = RefinementSettings(goal_tolerance_m=1e-9)  # no plan re-simulates this close: none verifies
    res = Planner().plan(source_muv_problem("hard"),
                         PlanOptions(collocation=CollocationSettings(intervals=K_PLAN), refinement=strict))
    assert res.status == "iteration_limit"
    assert "coarse_fallback" not in res.stats.extra
    assert not [a for a in res.attempts if a.get("kept")]
