"""A cold solve that runs out of iterations under the monotone barrier update is retried once
from the same start with the adaptive update; both runs count toward the iterations."""

from __future__ import annotations

import copy

import pytest
import yaml

from api.service.planning import validate_mission
from missions import LIBRARY_DIR
from missions.build import build_ocp
from optimizer.guess import straight_line
from optimizer.planner import Planner, default_mesh
from optimizer.transcription.collocation import BuiltCollocation, CollocationSettings, solve_collocation
from tests.test_angle_controls import MISSION


def _solve(mission: dict | None = None, **settings):
    ocp = build_ocp(validate_mission(copy.deepcopy(mission or MISSION), None), data_dir=LIBRARY_DIR).ocp
    built = BuiltCollocation(ocp, CollocationSettings(intervals=20, **settings), default_mesh(ocp, 20))
    guess = straight_line(ocp, steady=Planner().steady_table(ocp))
    return solve_collocation(ocp, built, guess)[0]


def test_a_converging_solve_is_not_retried():
    res = _solve()
    assert res.status == "optimal"
    assert "adaptive_retry" not in res.stats.extra


@pytest.mark.parametrize("max_iter", [2, 4])
def test_an_iteration_limit_is_retried_with_the_adaptive_update_and_both_counted(max_iter):
    res = _solve(max_iter=max_iter)
    retry = res.stats.extra["adaptive_retry"]
    assert retry["monotone_iterations"] == max_iter
    assert retry["adaptive_iterations"] == max_iter and retry["adaptive_status"] == "Maximum_Iterations_Exceeded"
    assert res.stats.iterations == 2 * max_iter  # the plan's iteration budget sees both
    assert res.status == "iteration_limit"


def test_the_retry_can_be_switched_off():
    res = _solve(max_iter=3, retry_adaptive=False)
    assert "adaptive_retry" not in res.stats.extra
    assert res.stats.iterations == 3 and res.status == "iteration_limit"


def test_the_retry_keeps_a_converged_adaptive_solve():
    # the default mUV transit on 20 intervals: the monotone update needs 36 iterations, the
    # adaptive 31 (measured); stopped one short, the monotone solve is retried and converges
    src = yaml.safe_load((LIBRARY_DIR / "muv_source_transit.yaml").read_text())
    mono = _solve(src, retry_adaptive=False)
    adaptive = _solve(src, mu_strategy="adaptive")
    assert mono.status == adaptive.status == "optimal"
    assert adaptive.stats.iterations < mono.stats.iterations
    limit = mono.stats.iterations - 1
    res = _solve(src, max_iter=limit)
    assert res.stats.extra["adaptive_retry"]["adaptive_status"] == "Solve_Succeeded"
    assert res.status == "optimal"
    # the adaptive run's own optimum (same start, same algorithm); the two updates end within
    # 0.03 % of each other on this mesh (162.332 J adaptive, 162.376 J monotone)
    assert res.objective == pytest.approx(adaptive.objective, rel=1e-9)
    assert res.objective == pytest.approx(mono.objective, rel=1e-3)
    assert res.stats.iterations == limit + adaptive.stats.iterations
