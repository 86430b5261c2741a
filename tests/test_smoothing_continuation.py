"""The ladder's smoothing continuation: a plan whose own model (the catalogue's smoothing of |x|
and switches) does not converge is solved on the model smoothed wider, then the plan's model
is started from it; if that still fails, the wider plan is kept only when its controls pass
verification re-simulated with the plan's own model and the two models' energies of it agree
(campaign c0085, an Explorer100 transit, stalled for 500 iterations at every rung at the
catalogue's smoothing 1e-3 and converged at 3e-3). A real stall takes hundreds of iterations,
so the plan's-model failure is forced here; the wider solve, the verification and the
energies are the real ones."""

from __future__ import annotations

import copy

import casadi as ca
import numpy as np
import pytest

from api.service.planning import validate_mission
from missions import LIBRARY_DIR
from missions.build import build_ocp
from models.catalog import build_vehicle
from models.catalog import entry as catalog_entry
from models.vehicles.explorer100 import Explorer100Params
from optimizer import planner as planner_mod
from optimizer.planner import SMOOTHING_ENERGY_TOLERANCE, SMOOTHING_WIDENING, Planner, PlanOptions
from optimizer.result import PlanResult
from optimizer.transcription.collocation import CollocationSettings, model_key

MISSION = {
    "schema_version": "1", "name": "e100_short_turn", "vehicle": {"id": "explorer100"},
    "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
    "timing": {"mode": "fixed", "duration_s": 90.0},
    "objective": {"kind": "energy"},
    "current": {"kind": "uniform", "east_m_s": 0.05, "north_m_s": 0.1},
    "geometry": {"type": "transit", "goal": {"x_m": 80.0, "y_m": 60.0, "heading_deg": 60.0, "rest": False}},
}


def _ocp():
    return build_ocp(validate_mission(copy.deepcopy(MISSION), None), data_dir=LIBRARY_DIR).ocp


def test_resmooth_is_the_same_model_smoothed_wider():
    eps0 = catalog_entry("explorer100").smoothing_eps
    m = build_vehicle("explorer100", smoothing_eps=eps0)
    wide = m.resmooth(3 * eps0)
    assert wide.options["smoothing_eps"] == pytest.approx(3 * eps0)
    assert wide.params == m.params and wide.u_ub == m.u_ub and wide.x_ub == m.x_ub
    assert model_key(wide) != model_key(m)  # a different NLP: never served from the same cache slot
    assert build_vehicle("explorer100").resmooth is None  # exact (simulator) model: nothing to widen
    p = Explorer100Params.default()
    x = ca.DM([1.2, 12.0, 0.0, 0.0, 0.0, 0.0, 0.1])
    vc = ca.DM([0.0, 0.0])
    servo = 2  # power terms: total, propulsion, actuators, hotel
    # with the rudder still, the smoothed max(M_h delta_rate, 0) is (10 W eps) / 2 and the smoothed
    # |delta_rate| is eps: widening eps0 -> 3 eps0 adds exactly (5 W + tau_f) 2 eps0 / eta_servo
    d_eps = (SMOOTHING_WIDENING - 1) * eps0
    at0 = float(wide.power(x, ca.DM([3.0, 0.0]), vc)[servo] - m.power(x, ca.DM([3.0, 0.0]), vc)[servo])
    assert at0 == pytest.approx((5.0 + p.rudder_friction_torque_Nm) * d_eps / p.servo_efficiency, rel=1e-9)
    # anywhere else the difference is within the smoothings' error bounds (eps / 2 and eps)
    for rate in (-0.2, 0.05, 0.2):
        diff = float(wide.power(x, ca.DM([3.0, rate]), vc)[servo] - m.power(x, ca.DM([3.0, rate]), vc)[servo])
        assert 0.0 <= diff <= at0 * (1 + 1e-9)


@pytest.fixture
def plan_model_fails(monkeypatch):
    """Every solve on the plan's own model (the catalogue smoothing) reports iteration_limit."""
    real = Planner._refined
    eps0 = catalog_entry("explorer100").smoothing_eps

    def refined(self, ocp, opts, g, warm_raw, mesh, ledger, name, final=True, **kwargs):
        res = real(self, ocp, opts, g, warm_raw, mesh, ledger, name, final=False, **kwargs)
        if ocp.model.options.get("smoothing_eps") == eps0:
            res.status = "iteration_limit"
            ledger.attempts[-1]["status"] = "iteration_limit"
        if final:
            ledger.attempts[-1].pop("stage", None)
        return res

    monkeypatch.setattr(Planner, "_refined", refined)
    return eps0


def test_a_wider_plan_is_kept_only_verified_on_the_plan_model(plan_model_fails):
    eps0 = plan_model_fails
    ocp = _ocp()
    opts = PlanOptions(collocation=CollocationSettings(intervals=30), iteration_budget=6000)
    res: PlanResult = Planner().plan(ocp, opts)
    assert res.status == "optimal"
    sm = res.stats.extra["smoothing"]
    assert sm["model_eps"] == pytest.approx(eps0)
    assert sm["planned_with_eps"] == pytest.approx(SMOOTHING_WIDENING * eps0)
    # the verification that made it optimal re-simulated the controls with the plan's own model
    ver = res.verification
    assert ver["passed"] and ver["goal_position_error_m"] <= 0.05
    assert ver["resim_energy_J"] == pytest.approx(sm["energy_J_on_model"])
    assert ver["plan_energy_J"] == pytest.approx(sm["energy_J_planned"])
    assert abs(sm["energy_J_on_model"] - sm["energy_J_planned"]) <= SMOOTHING_ENERGY_TOLERANCE * sm["energy_J_on_model"]
    # the reported energy is the wider model's integral of its power (conservation on its grid)
    tr = res.trajectory
    assert tr.total_energy_J == pytest.approx(sm["energy_J_planned"], rel=1e-9)
    t, i = np.unique(tr.t_s, return_index=True)
    assert np.trapezoid(tr.power_W[i, 0], t) == pytest.approx(tr.total_energy_J, rel=5e-3)
    names = [a["strategy"] for a in res.attempts]
    assert any("smoothing continuation" in n and "verified on the plan's model" in n for n in names)


def test_a_wider_plan_whose_energies_disagree_is_not_kept(plan_model_fails, monkeypatch):
    monkeypatch.setattr(planner_mod, "SMOOTHING_ENERGY_TOLERANCE", 0.0)
    ladder = Planner._ladder
    monkeypatch.setattr(Planner, "_ladder", lambda self, *a: [s for s in ladder(self, *a) if "smoothing" in s[0]])
    res = Planner().plan(_ocp(), PlanOptions(collocation=CollocationSettings(intervals=30), iteration_budget=6000))
    assert res.status == "iteration_limit"
    assert "smoothing" not in res.stats.extra
    assert any("was not kept" in d and "differs from its own" in d for d in res.diagnosis)
