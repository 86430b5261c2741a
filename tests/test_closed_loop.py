"""Closed loop on a true vehicle: the issue's acceptance, the drift estimate, re-planning,
station keeping, the truth model and the tracking service."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from api.service.tracking import track_plan, truth_from_spec
from models.currents import UniformCurrent, VortexCurrent
from models.errors import ModelInputError
from models.simulate import simulate
from optimizer.control.closed_loop import (
    MeasurementNoise,
    TransformedCurrent,
    TruthModel,
    hindsight_plan,
    perturbed_model,
    run_closed_loop,
)
from optimizer.control.mpc import MPCSettings
from optimizer.control.station_keeping import StationKeeper, StationKeepingSettings, hold_statistics
from optimizer.planner import Planner
from optimizer.reference_problems import source_muv_problem

FORECAST = UniformCurrent(0.05, 0.0)
NOISE = MeasurementNoise(position_sigma_m=0.05, heading_sigma_rad=0.01, speed_sigma_m_s=0.005, seed=3)


@pytest.fixture(scope="module")
def planned() -> tuple:
    planner = Planner()
    ocp = source_muv_problem("hard", current=FORECAST)
    plan = planner.plan(ocp)
    assert plan.success
    return planner, ocp, plan


@pytest.mark.parametrize("truth_kw", [{"current_scale": 1.3}, {"rotation_deg": 30.0}],
                         ids=["scaled_1.3", "rotated_30deg"])
def test_acceptance_30_percent_forecast_error(planned: tuple, truth_kw: dict) -> None:
    """Issue 5: within 0.5 m of the goal, energy within 10 % of the hindsight plan."""
    planner, ocp, plan = planned
    truth = TruthModel.from_forecast(ocp, noise=NOISE, **truth_kw)
    rep = run_closed_loop(plan, ocp, truth, MPCSettings(), hold_s=0.0)
    hs = hindsight_plan(ocp, truth, planner)
    assert hs.success
    assert rep.goal["error_at_plan_end_m"] < 0.5
    ratio = rep.energy["closed_loop_J"]["total"] / hs.trajectory.total_energy_J
    assert abs(ratio - 1.0) < 0.10
    assert rep.constraints["control_bound_exceed_count"] == 0
    assert rep.mpc["osqp_setup_calls"] == 1
    assert rep.mpc["osqp_update_calls"] >= rep.mpc["steps"] == 300
    assert rep.mpc["fallback_steps"] == 0
    assert rep.tracking["rms_error_m"] < 0.3


def test_the_drift_estimate_cuts_the_tracking_error(planned: tuple) -> None:
    """docs/performance.md: an unknown current costs tracking error; estimating it removes most."""
    _, ocp, plan = planned
    truth = TruthModel.from_forecast(ocp, current_scale=1.3)
    with_est = run_closed_loop(plan, ocp, truth, MPCSettings(), hold_s=0.0)
    without = run_closed_loop(plan, ocp, truth, MPCSettings(drift_gain=0.0), hold_s=0.0)
    assert with_est.tracking["rms_error_m"] < 0.5 * without.tracking["rms_error_m"]
    assert with_est.drift["estimate_m_s"][0] == pytest.approx(0.015, abs=2e-3)
    assert with_est.drift["true_minus_forecast_at_goal_m_s"] == pytest.approx([0.015, 0.0])


def test_replanning_triggers_on_an_unmodelled_eddy_and_reaches_the_goal(planned: tuple) -> None:
    planner, ocp, plan = planned
    eddy = VortexCurrent.from_peak_speed(30.0, 15.0, 8.0, 0.12)
    truth = TruthModel.from_forecast(ocp, eddy=eddy, noise=NOISE)
    rep = run_closed_loop(plan, ocp, truth, MPCSettings(), replan_threshold_m=0.5, planner=planner, hold_s=0.0)
    assert rep.replans["count"] >= 1 and rep.replans["failed"] == 0
    assert all(e["reused_problem"] for e in rep.replans["events"])
    assert rep.replans["latency_max_s"] > 0.0  # recorded (its size is a benchmark's, benchmarks/bench_mpc.py)
    assert rep.goal["error_at_plan_end_m"] < 0.5
    assert rep.mpc["osqp_setup_calls"] == 1  # a new plan changes values, not the QP


@pytest.mark.parametrize(("forecast", "truth", "drift", "mode"), [
    (FORECAST, UniformCurrent(0.065, 0.0), (0.01, 0.0), "weathervane"),
    (None, None, None, "loiter"),
], ids=["into_the_current", "still_water"])
def test_station_keeping_holds_within_its_radius_with_bounded_iterations(planned: tuple, forecast, truth, drift,
                                                                         mode: str) -> None:
    _, ocp, _ = planned
    settings = StationKeepingSettings()
    keeper = StationKeeper(ocp.model, settings, current=forecast, bounds=ocp.bounds())
    keeper.start([60.0, 30.0], drift_m_s=drift)
    rng = np.random.default_rng(1)

    def law(t: float, x: np.ndarray) -> np.ndarray:
        xm = x.copy()
        xm[4:6] += rng.normal(0.0, 0.05, 2)
        xm[3] += rng.normal(0.0, 0.01)
        return keeper.step(t, xm)[0]

    x0 = np.array([0.0, 0.0, 0.0, 0.0, 60.0, 30.0])  # at rest at the goal, as a transit ends
    tr = simulate(ocp.model, x0, law, 120.0, current=truth, dt_s=1.0, substeps=8, feedback=True)
    dist = np.hypot(tr.x[:, 4] - 60.0, tr.x[:, 5] - 30.0)
    st = hold_statistics(keeper.history)
    assert dist.max() < settings.radius_m
    assert st["osqp_iterations_max"] < 200
    assert st["fallback_steps"] == 0
    assert st["modes"] == {mode: st["steps"]}
    assert keeper.qp.setup_calls == 1
    speed = np.abs(tr.x[60:, 0])
    assert np.median(speed) > settings.steerage_speed_m_s  # it keeps steerage way


def test_transit_then_hold_in_one_loop(planned: tuple) -> None:
    _, ocp, plan = planned
    truth = TruthModel.from_forecast(ocp, current_scale=1.3, noise=NOISE)
    rep = run_closed_loop(plan, ocp, truth, hold_s=120.0).as_dict()
    json.dumps(rep)
    sk = rep["station_keeping"]
    assert sk["steps"] >= 120 and sk["true_distance_max_m"] < sk["radius_m"]
    assert sk["osqp_iterations_max"] < 200
    assert rep["energy"]["hold_J"]["total"] > 0
    assert rep["goal"]["hold_s"] == pytest.approx(120.0)


def test_truth_model_pieces(planned: tuple) -> None:
    _, ocp, _ = planned
    base = VortexCurrent.from_peak_speed(5.0, 5.0, 3.0, 0.1)
    tc = TransformedCurrent(base, 1.3, 30.0)
    xy = np.array([7.0, 4.0])
    v0, v1 = base.velocity(xy), tc.velocity(xy)
    a = math.radians(30.0)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    np.testing.assert_allclose(v1, 1.3 * rot @ v0, atol=1e-12)
    assert TransformedCurrent.from_spec(tc.spec()).velocity(xy) == pytest.approx(v1)
    truth = TruthModel.from_forecast(ocp, rotation_deg=90.0, eddy=base, factors={"mass_kg": 1.2})
    assert truth.model.params.mass_kg == pytest.approx(1.2 * ocp.model.params.mass_kg)
    assert truth.current.velocity(np.array([1e3, 1e3])) == pytest.approx([0.0, 0.05], abs=1e-3)
    with pytest.raises(ModelInputError, match=r"truth.overrides.nope"):
        perturbed_model(ocp.model, {"nope": 1.0})
    with pytest.raises(ModelInputError, match="mass_kg"):
        perturbed_model(ocp.model, factors={"mass_kg": -1.0})


def test_thruster_set_perturbation_for_abe() -> None:
    from models.catalog import build_vehicle

    abe = build_vehicle("abe", thruster="M316")
    true = perturbed_model(abe, thruster_factors={"alpha_per_rad": 1.2})
    assert true.params["thruster"].alpha_per_rad == pytest.approx(1.2 * abe.params["thruster"].alpha_per_rad)
    assert true.nx == abe.nx and true.id == abe.id


def test_track_plan_service_returns_plain_data(planned: tuple) -> None:
    planner, ocp, plan = planned
    rep = track_plan(plan, ocp, {"current_scale": 1.3, "noise": {"position_sigma_m": 0.02, "seed": 5},
                                 "eddy": {"x_m": 30, "y_m": 15, "core_radius_m": 8, "peak_speed_m_s": 0.02}},
                     {"hold_s": 10, "mpc": {"horizon": 20, "osqp": {"eps_abs": 1e-4}}}, planner=planner)
    text = json.dumps(rep)
    assert "NaN" not in text
    assert rep["goal"]["error_at_plan_end_m"] < 0.5
    assert rep["hindsight"]["success"] and abs(rep["hindsight"]["ratio_total"] - 1.0) < 0.1
    assert rep["mpc"]["horizon"] == 20
    for bad, match in (({"curent_scale": 1.0}, "truth"), ({"eddy": {"x_m": 1}}, "truth.eddy"),
                       ({"noise": {"sigma": 1}}, "truth.noise")):
        with pytest.raises(ModelInputError, match=match):
            truth_from_spec(ocp, bad)
    with pytest.raises(ModelInputError, match=r"settings.mpc"):
        track_plan(plan, ocp, {}, {"mpc": {"horizn": 3}}, planner=planner)
    with pytest.raises(ModelInputError, match="ocp"):
        track_plan(plan, None, {}, {})
