"""Baseline (a) through a vehicle with dynamics (issue 15): the mUV across a jet. The baseline is
flown by collocation as a speed controller in a corridor around the line and re-simulated by the
planner's verification; the energy optimum must not spend more than it."""

from __future__ import annotations

import numpy as np
import pytest

from missions import parse_mission
from missions.build import build_ocp
from optimizer.baselines.crabbed import corridor_half_width_m, crabbed_baseline, outcome_from_plan
from optimizer.baselines.savings import energy_ocp
from optimizer.planner import Planner, PlanOptions


def test_the_muv_optimum_is_never_worse_than_the_crabbed_constant_speed_baseline(tmp_path) -> None:
    doc = {"schema_version": "1", "name": "muv_jet", "description": "mUV across a jet", "vehicle": {"id": "muv"},
           "current": {"kind": "jet", "peak_m_s": 0.15, "width_m": 12.0, "x_m": 50.0, "direction_deg": 90.0},
           "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
           "timing": {"mode": "deadline", "deadline_s": 800.0, "duration_s": 450.0},
           "objective": {"kind": "energy"},
           "geometry": {"type": "transit", "goal": {"x_m": 100.0, "y_m": 0.0, "rest": True}}}
    ocp = build_ocp(parse_mission(doc), data_dir=tmp_path).ocp
    planner, opts = Planner(), PlanOptions()
    opt = outcome_from_plan("optimum", planner.plan(energy_ocp(ocp), opts), energy_ocp(ocp))
    a = crabbed_baseline(planner, ocp, opts, grid=1, refine=0)  # one candidate: keeps the test short
    assert opt.status in ("optimal", "acceptable") and a.status in ("optimal", "acceptable")
    # the flown speed through the water holds the constant set speed on the cruise ...
    tr = a.result.trajectory
    u = tr.state("u")
    mid = u[len(u) // 4: 3 * len(u) // 4]
    assert np.max(np.abs(mid - a.speed_m_s)) < 0.02 * a.speed_m_s
    # ... on the straight line, crabbing across the jet (the corridor holds it within +-3 m)
    assert np.max(np.abs(tr.state("y"))) <= corridor_half_width_m(100.0) + 0.05
    assert np.max(np.abs(tr.state("theta"))) > 0.1
    # the re-simulated energies: the optimum leaves the line and spends less
    assert opt.energy_J < a.energy_J
    assert opt.energy_J == pytest.approx(opt.result.verification["resim_energy_J"])
    assert np.max(np.abs(opt.path_xy_m[:, 1])) > corridor_half_width_m(100.0)
