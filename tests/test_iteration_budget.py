"""The plan's IPOPT iteration budget also bounds its mesh-refinement rounds (a refinement round
is one more solve; before this, only the ladder's strategies checked the budget)."""

from __future__ import annotations

from dataclasses import replace

from benchmarks.bench_build import default_mission_ocp
from optimizer.planner import Planner, PlanOptions


def _plan(budget: int):
    o = PlanOptions()
    opts = replace(o, collocation=replace(o.collocation, intervals=8), iteration_budget=budget, ladder=False)
    return Planner().plan(default_mission_ocp(), opts)


def test_refinement_stops_when_the_budget_is_spent_and_says_so():
    free = _plan(3000)
    assert free.status == "optimal"
    assert free.stats.refinements >= 1  # 8 intervals are too coarse: the mesh was refined
    tight = _plan(1)
    assert tight.stats.refinements == 0
    assert tight.stats.iterations < free.stats.iterations
    assert tight.status == "inaccurate"
    assert any("mesh refinement stopped after round 0" in d for d in tight.diagnosis), tight.diagnosis
