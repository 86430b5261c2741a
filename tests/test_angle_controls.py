"""Angle controls (the point vehicle's heading): a plan with (speed, heading) controls is the same
plan as with (v_e, v_n) controls, and the heading samples IPOPT returns are unwrapped.

The mission is campaign case c0107 (benchmarks/campaign.py, seed 20261217): before the fix its
straight-line guess had zero speed and heading, IPOPT spun the free heading through whole turns
between collocation points (up to 20 turns inside one interval) and the re-simulated controls
missed the planned path by 45 m (status inaccurate after 905 iterations on 1,405 intervals).
"""

from __future__ import annotations

import copy

import casadi as ca
import numpy as np
import pytest

from api.service import plan_mission
from api.service.planning import validate_mission
from missions.build import build_ocp
from optimizer.guess import straight_line
from optimizer.planner import Planner, default_mesh
from optimizer.transcription.collocation import (
    BuiltCollocation,
    CollocationSettings,
    scales_from,
    solve_collocation,
    unwrap_angle_controls,
)

MISSION = {
    "schema_version": "1", "name": "c0107_point_transit",
    "vehicle": {"id": "point", "options": {"control": "heading"}},
    "current": {"kind": "tidal", "amplitude_m_s": 0.0627, "direction_deg": 107.91, "period_s": 1594.1,
                "phase_rad": 2.149, "minor_amplitude_m_s": 0.0126},
    "timing": {"mode": "fixed", "duration_s": 261.0},
    "objective": {"kind": "energy"},
    "geometry": {"type": "transit", "goal": {"x_m": -30.59, "y_m": 23.52}},
}


def _with_control(control: str) -> dict:
    doc = copy.deepcopy(MISSION)
    doc["vehicle"]["options"]["control"] = control
    return doc


@pytest.fixture(scope="module")
def plans():
    planner = Planner()
    return {c: plan_mission(_with_control(c), planner=planner).document for c in ("heading", "velocity")}


def test_heading_and_velocity_controls_give_one_plan(plans):
    h, v = plans["heading"], plans["velocity"]
    assert h["status"] == "optimal", h.get("diagnosis")
    assert v["status"] == "optimal", v.get("diagnosis")
    # the same optimum through two parametrisations of the same velocity through the water
    assert h["energy_J"]["total"] == pytest.approx(v["energy_J"]["total"], rel=1e-6)
    assert h["verification"]["goal_position_error_m"] < 0.05


def test_heading_samples_are_unwrapped(plans):
    psi = np.asarray(plans["heading"]["trajectory"]["controls"]["psi_rad"])
    assert np.max(np.abs(np.diff(psi))) <= np.pi


def test_unwrapping_is_a_symmetry_of_the_nlp():
    """Shifting heading samples by whole turns changes neither the objective nor any bounded
    constraint row, and unwrapping brings every pair of consecutive samples within pi."""
    ocp = build_ocp(validate_mission(copy.deepcopy(MISSION), None), data_dir=".").ocp
    built = BuiltCollocation(ocp, CollocationSettings(intervals=20), default_mesh(ocp, 20))
    guess = straight_line(ocp, steady=Planner().steady_table(ocp))
    res, raw = solve_collocation(ocp, built, guess)
    assert res.status == "optimal"
    _, u_scale = scales_from(ocp, guess)
    idx = np.array([o + 1 for row in built.layout.uc for o in row])
    rng = np.random.default_rng(7)
    spun = raw.w.copy()
    spun[idx] += 2 * np.pi * rng.integers(-5, 6, idx.size) / u_scale[1]
    nlp = built._nlp
    fg = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    p = built.parameters(ocp, raw.x_scale, raw.u_scale, 1.0)
    f0, g0 = (np.asarray(v).ravel() for v in fg(raw.w, p))
    f1, g1 = (np.asarray(v).ravel() for v in fg(spun, p))
    assert f1 == pytest.approx(f0, rel=1e-12, abs=1e-12)
    lbg, ubg = built.g_bounds(ocp)
    bounded = np.isfinite(lbg) | np.isfinite(ubg)  # the heading's polynomial samples are free rows
    assert bounded.sum() >= 200  # the defects, continuity and speed rows
    assert np.max(np.abs(g1 - g0)[bounded]) < 1e-9
    back = unwrap_angle_controls(ocp.model, built.layout, spun, u_scale)
    assert np.max(np.abs(np.diff(back[idx] * u_scale[1]))) <= np.pi
    assert np.max(np.abs(np.diff(spun[idx] * u_scale[1]))) > np.pi  # the spun point was not
