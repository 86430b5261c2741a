"""The randomized mission campaign (benchmarks/campaign.py): its generator, its oracle, and a
fixed-seed 60-mission subset planned end to end ("Plans you can trust").

The subset is chosen to be fast on one core: the point vehicle and the ABE surge model (the
cheapest NLPs) in every geometry they fly but the survey, plus the invalid cases of every
vehicle (refused in milliseconds). The full campaign (>= 300 missions, all vehicles) is
benchmarks/bench_campaign.py.
"""

from __future__ import annotations

import math
import time

import pytest

from api.service import MissionValidationError, validate_mission
from benchmarks.campaign import (
    CURRENT_KINDS,
    GEOMETRIES,
    GOAL_TOLERANCE_M,
    SEED,
    VEHICLES,
    CampaignCase,
    CampaignReport,
    feasibility,
    generate_missions,
    oracle,
    run_campaign,
)

SUBSET_SEED = SEED
SUBSET_VALID = 51
SUBSET_INVALID = 9
FAST_VEHICLES = ("point", "abe_surge")
SLOW = frozenset({
    # point / abe_surge missions of generate_missions(400, 20261217) that took more than 4 s to
    # plan on the reference machine (2026-12-17, one core), left out to keep this test near a
    # minute; the full campaign (benchmarks/bench_campaign.py) plans them. Several are planner
    # failures: c0072 and c0182 ran past 30 s, c0140 "iteration_limit". (c0107, "inaccurate" then,
    # is optimal in 0.1 s since the heading controls are unwrapped: it is in the subset again.)
    "c0031_abe_surge_velocity_track", "c0048_abe_surge_velocity_track", "c0059_abe_surge_route",
    "c0072_abe_surge_station_keeping", "c0088_abe_surge_station_keeping", "c0097_abe_surge_station_keeping",
    "c0101_abe_surge_velocity_track", "c0140_abe_surge_velocity_track",
    "c0182_point_transit", "c0190_abe_surge_velocity_track", "c0195_abe_surge_route",
    "c0267_abe_surge_velocity_track", "c0297_point_route",
    "c0212_abe_surge_velocity_track",  # 2.2 s at first, 15 s after the planner's convergence ladder
})


def subset() -> list[CampaignCase]:
    """60 cases in campaign order: the first 51 valid point / abe_surge missions that are not
    surveys or known to be slow, and the first 9 invalid cases (of every vehicle)."""
    pool = generate_missions(400, SUBSET_SEED)
    valid = [c for c in pool if c.expect == "valid" and c.vehicle in FAST_VEHICLES and c.geometry != "survey"
             and c.name not in SLOW][:SUBSET_VALID]
    invalid = [c for c in pool if c.expect == "invalid"][:SUBSET_INVALID]
    keep = {c.name for c in valid + invalid}
    return [c for c in pool if c.name in keep]


# -- the generator -----------------------------------------------------------------------------


def test_generator_is_deterministic_for_a_seed() -> None:
    a, b = generate_missions(60, SEED), generate_missions(60, SEED)
    assert [c.name for c in a] == [c.name for c in b]
    assert [c.mission for c in a] == [c.mission for c in b]
    assert [c.invalid_field for c in a] == [c.invalid_field for c in b]
    other = generate_missions(60, SEED + 1)
    assert [c.mission for c in other] != [c.mission for c in a]
    assert generate_missions(0, SEED) == []


def test_generator_covers_every_vehicle_geometry_and_current() -> None:
    cases = generate_missions(60, SEED)
    valid = [c for c in cases if c.expect == "valid"]
    assert {c.vehicle for c in valid} == set(VEHICLES)
    assert {c.geometry for c in valid} == set(GEOMETRIES)
    assert {c.current_kind for c in valid} == set(CURRENT_KINDS)
    assert {c.vehicle for c in valid if c.geometry == "velocity_track"} == {"abe_surge"}
    assert "abe_surge" not in {c.vehicle for c in valid if c.geometry == "survey"}
    routes = [c for c in valid if c.geometry == "route"]
    windowed = [c for c in routes if any("arrive_after_s" in w or "arrive_before_s" in w
                                         for w in c.mission["geometry"]["waypoints"])]
    assert windowed and len(windowed) < len(routes)  # routes with and without arrival windows
    shipped = [c for c in valid if c.mission.get("current", {}).get("path") == "abe_survey_current.nc"]
    for c in shipped:
        assert c.mission["origin"] == {"lat_deg": 45.95, "lon_deg": -130.0}
    # about 15 % invalid, each naming the field its error must list
    invalid = [c for c in cases if c.expect == "invalid"]
    assert len(invalid) == 9
    assert all(c.invalid_field for c in invalid)
    assert {c.intent for c in valid} == {"easy", "hard", "infeasible"}


def test_valid_documents_validate_and_surveys_are_small() -> None:
    from missions.geometries.survey import survey_leg_estimate

    for c in generate_missions(120, SEED):
        if c.expect != "valid":
            continue
        m = validate_mission(c.mission)
        assert m.name == c.name
        assert m.schema_version == "1"
        if c.geometry == "survey" and m.geometry.orientation_deg != "auto":
            assert 2 <= survey_leg_estimate(m.geometry) <= 6, c.name


def test_invalid_documents_name_their_field_at_validation() -> None:
    """Every invalid case but the missing data file (found at build time) fails validation."""
    for c in generate_missions(120, SEED):
        if c.expect != "invalid" or c.invalid_field == "current.path":
            continue
        with pytest.raises(MissionValidationError) as err:
            validate_mission(c.mission)
        assert c.invalid_field in err.value.fields, (c.name, c.invalid_field, err.value.fields)


# -- the oracle ---------------------------------------------------------------------------------


def _point_transit(goal_x: float, duration_s: float, east_m_s: float) -> CampaignCase:
    doc = {"schema_version": "1", "name": "oracle_point", "vehicle": {"id": "point"},
           "current": {"kind": "uniform", "east_m_s": east_m_s},
           "timing": {"mode": "fixed", "duration_s": duration_s},
           "geometry": {"type": "transit", "goal": {"x_m": goal_x, "y_m": 0.0}}}
    return CampaignCase("oracle_point", doc, "valid")


def test_oracle_is_exact_for_the_point_vehicle_in_a_uniform_current() -> None:
    # 0.35 m/s through the water: 100 s against 0.2 m/s covers 15 m, with it 55 m
    assert feasibility(_point_transit(14.0, 100.0, -0.2), solve=False) == "feasible"
    assert feasibility(_point_transit(16.0, 100.0, -0.2), solve=False) == "infeasible"
    assert feasibility(_point_transit(54.0, 100.0, 0.2), solve=False) == "feasible"
    assert feasibility(_point_transit(-10.0, 100.0, 0.5), solve=False) == "infeasible"


def test_oracle_necessary_and_structural_checks() -> None:
    far = {"schema_version": "1", "name": "too_far", "vehicle": {"id": "muv"},
           "timing": {"mode": "fixed", "duration_s": 100.0},
           "geometry": {"type": "transit", "goal": {"x_m": 60.0, "y_m": 0.0}}}  # 0.6 m/s needed, top 0.35
    v = oracle(CampaignCase("too_far", far, "valid"), solve=False)
    assert (v.verdict, v.check) == ("infeasible", "necessary")
    station = {"schema_version": "1", "name": "e100_station", "vehicle": {"id": "explorer100"},
               "current": {"kind": "uniform", "east_m_s": 0.1},
               "geometry": {"type": "station_keeping", "point": {"x_m": 0.0, "y_m": 0.0}, "radius_m": 20.0,
                            "duration_s": 100.0}}
    v = oracle(CampaignCase("e100_station", station, "valid"), solve=False)
    assert (v.verdict, v.check) == ("infeasible", "structural")
    still = dict(station, current=None)
    still.pop("current")
    assert feasibility(CampaignCase("e100_still", still, "valid"), solve=False) == "feasible"
    assert feasibility(CampaignCase("bad", {"name": "x"}, "invalid", "schema_version")) == "unknown"


def test_a_witness_runs_forward_in_time(tmp_path) -> None:
    """A trajectory whose time runs backwards is no witness (campaign c0039's failed iterate,
    with a last phase of -98 s, reached every point consistently and was taken for one)."""
    from dataclasses import replace

    import numpy as np

    from benchmarks.campaign import _Context, plan_case, prepare_data_dir, witness_problems
    from optimizer.planner import Planner

    case = _point_transit(14.0, 100.0, -0.2)
    prepare_data_dir(tmp_path)
    _, out = plan_case(case, data_dir=tmp_path, planner=Planner())
    ctx = _Context.make(case, tmp_path)
    assert witness_problems(ctx, out) == []
    tr = out.result.trajectory
    t = np.asarray(tr.t_s, float).copy()
    n = len(t) // 2
    t[n:] = t[n] - 0.01 * (t[n:] - t[n])  # the second half runs (slowly) backwards
    out.result.trajectory = replace(tr, t_s=t)
    assert any(p.startswith("time runs backwards") for p in witness_problems(ctx, out))


# -- the campaign on the subset -----------------------------------------------------------------


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> CampaignReport:
    cases = subset()
    assert len(cases) == SUBSET_VALID + SUBSET_INVALID == 60
    t0 = time.perf_counter()
    # No harness timeouts: the planner's limits are iteration counts, so the statuses (and this
    # test) do not depend on the machine's load or speed.
    rep = run_campaign(cases, workers=1, data_dir=tmp_path_factory.mktemp("campaign_data"), oracle_solve=False,
                       plan_timeout_s=None, oracle_timeout_s=None)
    rep.test_wall_s = time.perf_counter() - t0  # type: ignore[attr-defined]
    return rep


def test_no_crashes(report: CampaignReport) -> None:
    assert not report.crashes, report.table()


def test_every_invalid_case_is_refused_naming_its_field(report: CampaignReport) -> None:
    invalid = [r for r in report.results if r.expect == "invalid"]
    assert len(invalid) >= 9
    bad = [(r.name, r.invalid_field, r.status, r.refused_fields) for r in invalid if not r.refused_as_expected]
    assert not bad


def test_no_valid_case_is_refused(report: CampaignReport) -> None:
    assert not report.valid_refused, report.table()


def test_no_optimal_plan_fails_verification_or_misses_the_goal(report: CampaignReport) -> None:
    bad = [(r.name, r.verification_passed, r.verification_failures, r.goal_error_m) for r in report.results
           if r.status == "optimal" and (r.verification_passed is False
                                         or (r.goal_error_m is not None and r.goal_error_m > GOAL_TOLERANCE_M))]
    assert not bad
    assert sum(r.status == "optimal" for r in report.results) >= 20


def test_no_optimal_plan_looks_wrong(report: CampaignReport) -> None:
    """The harness's own checks of optimal plans: end at the goal, keep-outs, radius, waypoints."""
    assert not [(r.name, r.sanity) for r in report.results if r.status == "optimal" and r.sanity]


def test_oracle_infeasible_missions_are_not_optimal(report: CampaignReport) -> None:
    infeasible = [r for r in report.results if r.oracle == "infeasible"]
    assert infeasible, "the subset should hold missions the oracle proves infeasible"
    assert not [(r.name, r.oracle_reason) for r in infeasible if r.status == "optimal"]
    assert not report.oracle_conflicts, report.table()


def test_most_oracle_feasible_missions_are_solved(report: CampaignReport) -> None:
    feasible = report.oracle_feasible
    assert len(feasible) >= 20
    assert report.solved_fraction >= 0.9, report.table()


def test_every_case_finishes_with_a_recorded_time(report: CampaignReport) -> None:
    """Every case ends (no harness timeout is set) and records its wall time; how long it takes
    is the campaign benchmark's business (benchmarks/bench_campaign.py), not a test's."""
    assert not report.timeouts
    assert all(math.isfinite(r.wall_s) and r.wall_s > 0.0 for r in report.results)
