"""A cold solve that runs out of iterations cycling near an optimum under the monotone barrier
update is retried once from the same start with the adaptive update; both runs count toward
the iterations. The criterion (``stalled_near_optimum``) and the retry are tested apart: a
stall near an optimum takes hundreds of iterations on a real problem (campaign c0085)."""

from __future__ import annotations

import copy

import pytest
import yaml

from api.service.planning import validate_mission
from missions import LIBRARY_DIR
from missions.build import build_ocp
from optimizer.guess import straight_line
from optimizer.planner import Planner, default_mesh
from optimizer.transcription import collocation
from optimizer.transcription.collocation import (
    BuiltCollocation,
    CollocationSettings,
    solve_collocation,
    stalled_near_optimum,
)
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


@pytest.fixture
def stalled(monkeypatch):
    """Every iteration-limit run counts as stalled near an optimum (the retry's wiring)."""
    monkeypatch.setattr(collocation, "stalled_near_optimum", lambda stats: True)


def _stats(mu, pr, du):
    return {"iterations": {"mu": mu, "inf_pr": pr, "inf_du": du}}


def test_the_stall_criterion():
    n = 20
    # c0085's refinement round: barrier 10^-8.6, primal 1e-11..5e-4, dual 1-2e-5, cycling
    cyc = _stats([10**-8.6] * n, [2e-11, 5e-4] * (n // 2), [2e-5, 1.4e-5] * (n // 2))
    assert stalled_near_optimum(cyc)
    # c0230's direct solve: barrier 10^-5.7, primal 4e-6..0.14, dual 3e-4..3e-3, cycling
    cyc230 = _stats([10**-5.7] * n, [4e-4, 1.5e-2, 3.8e-6, 0.14] * (n // 4),
                    [3.4e-4, 9.9e-4, 1.2e-3, 2.7e-3] * (n // 4))
    assert stalled_near_optimum(cyc230)
    # still at a large barrier, or never near feasible and stationary: not a stall near an optimum
    assert not stalled_near_optimum(_stats([1e-4] * n, [1e-9] * n, [1e-9] * n))
    assert not stalled_near_optimum(_stats([10**-5.7] * n, [1e-2] * n, [1e-3] * n))
    assert not stalled_near_optimum(_stats([1e-9] * n, [1e-2] * n, [1e-9] * n))
    assert not stalled_near_optimum(_stats([1e-9] * 5, [1e-9] * 5, [1e-9] * 5))  # too short to tell
    assert not stalled_near_optimum({})


def test_a_run_far_from_converging_is_not_retried():
    res = _solve(max_iter=4)
    assert "adaptive_retry" not in res.stats.extra
    assert res.stats.iterations == 4 and res.status == "iteration_limit"


@pytest.mark.parametrize("max_iter", [2, 4])
def test_an_iteration_limit_is_retried_with_the_adaptive_update_and_both_counted(max_iter, stalled):
    res = _solve(max_iter=max_iter)
    retry = res.stats.extra["adaptive_retry"]
    assert retry["monotone_iterations"] == max_iter
    assert retry["adaptive_iterations"] == max_iter and retry["adaptive_status"] == "Maximum_Iterations_Exceeded"
    assert res.stats.iterations == 2 * max_iter  # the plan's iteration budget sees both
    assert res.status == "iteration_limit"


def test_the_retry_can_be_switched_off(stalled):
    res = _solve(max_iter=3, retry_adaptive=False)
    assert "adaptive_retry" not in res.stats.extra
    assert res.stats.iterations == 3 and res.status == "iteration_limit"


def test_the_retry_keeps_a_converged_adaptive_solve(stalled):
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
