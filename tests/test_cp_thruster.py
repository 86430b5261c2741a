"""The controllable-pitch thruster as ABE's thruster (docs/models.md §3): actuator, planning, tracking, CLI.

Numbers asserted (seen in brackets):
- two-state actuator: +30 -> -30 deg in under 0.1 s at a 1 N m step (0.025 s); at 50 V on the
  servo the full thrust reversal +369 N -> -369 N takes about 0.2 s (0.22 s);
- quasi-static actuator (ABE's models): the same reversal in 0.226 s, the settled rate of the
  two-state model within 0.5 %;
- abe_track_2_cp plans optimal, re-simulates within 5 cm, tracks with the MPC within 2 cm RMS,
  through the CLI and the HTTP API; it needs 2.3-3.5 times the energy of abe_track_2 (M316).
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
import yaml
from fastapi.testclient import TestClient
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from api.cli import app as cli_app
from api.http.app import create_app
from api.http.settings import Settings
from missions import LIBRARY_DIR
from models.thrusters import (
    CPThrusterParams,
    cp_blade_pitch,
    cp_quasi_static_terms,
    cp_static_pitch,
    cp_static_thrust_pitch,
    cp_thrust_N,
    cp_thrust_of_thrust_pitch_N,
    cp_thruster_model,
    max_pitch_rate_rad_s,
    reversal_time_s,
    servo_dead_zone_V,
    servo_rate_gain,
)

runner = CliRunner()
CP = CPThrusterParams.default()
ZERO_VC = np.zeros(2)


def _first_time(model: object, x0: list[float], u: float, target_rad: float, t_end: float = 2.0) -> float:
    """Time at which the two-state actuator's pitch first reaches ``target_rad`` (DOP853, event)."""
    def hit(t: float, x: np.ndarray) -> float:
        return x[0] - target_rad

    hit.terminal = True
    f = model.dynamics  # type: ignore[attr-defined]
    sol = solve_ivp(lambda t, x: np.asarray(f(x, [u], ZERO_VC)).ravel(), (0.0, t_end), x0, method="DOP853",
                    rtol=1e-9, atol=1e-12, events=hit)
    return float(sol.t_events[0][0])


def test_actuator_swings_30_to_minus_30_deg_in_under_a_tenth_at_1_Nm() -> None:
    """Acceptance (§3): "a 1 N m torque step swings the blades from +30 to -30 deg in under 0.1 s"."""
    model = cp_thruster_model(control="torque")
    t = _first_time(model, [math.radians(30.0), 0.0], -1.0, math.radians(-30.0))
    assert t < 0.1
    assert t == pytest.approx(0.025, abs=0.003)


def test_full_thrust_reversal_takes_about_two_tenths() -> None:
    """Acceptance (§3): "full thrust reversal in 0.2 s" within the servo's 50 V (two-state model) and in
    ABE's quasi-static actuator."""
    model = cp_thruster_model(control="servo_voltage")
    t = _first_time(model, [math.radians(30.0), 0.0], -50.0, math.radians(-30.0))
    assert t == pytest.approx(0.2, abs=0.03)
    assert cp_thrust_N(CP, math.radians(30.0)) == pytest.approx(-cp_thrust_N(CP, math.radians(-30.0)))
    assert cp_thrust_N(CP, math.radians(30.0)) == pytest.approx(369.2, abs=0.1)
    assert reversal_time_s(CP) == pytest.approx(t, rel=0.05)
    assert reversal_time_s(CP) == pytest.approx(0.2, abs=0.03)


@pytest.mark.parametrize(("pitch_deg", "volts"), [(10.0, 30.0), (-20.0, -45.0), (25.0, 10.0)])
def test_quasi_static_rate_is_the_settled_two_state_rate(pitch_deg: float, volts: float) -> None:
    """a' = G (V - d(a) sign V): the two-state model's rate 2 ms after a voltage step (73 us settling)."""
    model = cp_thruster_model(control="servo_voltage")
    a0 = math.radians(pitch_deg)
    f = model.dynamics
    sol = solve_ivp(lambda t, x: np.asarray(f(x, [volts], ZERO_VC)).ravel(), (0.0, 0.002), [a0, 0.0],
                    method="Radau", rtol=1e-10, atol=1e-12)
    a, rate = sol.y[0, -1], sol.y[1, -1]
    settled = servo_rate_gain(CP) * (volts - math.copysign(float(servo_dead_zone_V(CP, a)), volts))
    assert rate == pytest.approx(settled, rel=0.005)
    # the quasi-static terms need exactly that voltage for that rate
    b = a - math.copysign(CP.thrust_deadband_rad, a)
    terms = cp_quasi_static_terms(CP, b, settled)
    assert float(terms.servo_voltage_V) == pytest.approx(volts, rel=1e-9)
    assert float(terms.thrust_N) == pytest.approx(float(cp_thrust_N(CP, a)), rel=1e-9)
    assert max_pitch_rate_rad_s(CP) < servo_rate_gain(CP) * CP.servo_voltage_V


def test_static_inverse_and_the_dead_band() -> None:
    thrust = np.array([-300.0, -40.0, -1.0, 0.0, 1.0, 40.0, 300.0])
    b = cp_static_thrust_pitch(CP, thrust)
    np.testing.assert_allclose(cp_thrust_of_thrust_pitch_N(CP, b), thrust, rtol=1e-12)
    a = cp_static_pitch(CP, thrust)
    np.testing.assert_allclose(cp_thrust_N(CP, a), thrust, rtol=1e-12, atol=1e-9)
    assert a[3] == 0.0 and abs(a[4]) > CP.thrust_deadband_rad  # feathered at zero, beyond the band otherwise
    np.testing.assert_allclose(cp_blade_pitch(CP, b), a, atol=1e-15)


# -- a CP mission, planned and tracked --------------------------------------------------------------
def test_cp_mission_plans_and_tracks_through_the_cli(tmp_path: object) -> None:
    plan_dir = tmp_path / "plan"  # type: ignore[operator]
    r = runner.invoke(cli_app, ["plan", str(LIBRARY_DIR / "abe_track_2_cp.yaml"), "--out", str(plan_dir)])
    assert r.exit_code == 0, r.output
    doc = json.loads((plan_dir / "plan.json").read_text())
    assert doc["status"] == "optimal" and doc["vehicle"] == "abe_surge_CP"
    assert doc["accuracy"]["resim_goal_position_error_m"] < 0.05
    e = doc["energy_J"]
    assert e["actuators"] > 0.0 and e["hotel"] == pytest.approx(19.2 * 40.0)
    fixed = runner.invoke(cli_app, ["plan", str(LIBRARY_DIR / "abe_track_2.yaml"), "--json"])
    assert fixed.exit_code == 0, fixed.output
    e_fixed = json.loads(fixed.output)["energy_J"]["total"]
    assert 2.3 < e["total"] / e_fixed < 3.5  # the efficiency cost at ABE's thrusts
    v = np.asarray(doc["trajectory"]["states"]["v_m_s"])
    assert v.max() == pytest.approx(0.5, abs=0.03)
    r = runner.invoke(cli_app, ["track", str(plan_dir / "plan.json"), "--settings", '{"hold_s": 5}',
                                "--out", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    rep = json.loads((tmp_path / "track.json").read_text())  # type: ignore[operator]
    assert rep["tracking"]["rms_error_m"] < 0.02
    assert rep["goal"]["error_at_plan_end_m"] < 0.05
    assert rep["constraints"]["control_bound_exceed_count"] == 0
    assert rep["station_keeping"]["mode"].startswith("MPC")


def test_cp_mission_plans_and_tracks_through_the_http_api(tmp_path: object) -> None:
    settings = Settings(database_url=f"sqlite:///{tmp_path / 't.db'}", state_dir=tmp_path,  # type: ignore[operator]
                        data_dir=LIBRARY_DIR, sync_timeout_s=120.0)
    mission = yaml.safe_load((LIBRARY_DIR / "abe_track_2_cp.yaml").read_text())
    with TestClient(create_app(settings)) as c:
        r = c.post("/v1/plans", json=mission)
        assert r.status_code == 201, r.text
        pid = r.json()["plan_id"]
        for _ in range(600):  # 202 while the plan's job runs
            g = c.get(f"/v1/plans/{pid}")
            if g.status_code != 202:
                break
            time.sleep(0.1)
        assert g.status_code == 200, g.text
        assert g.json()["status"] == "optimal" and g.json()["vehicle"] == "abe_surge_CP"
        t = c.post(f"/v1/plans/{pid}/track", json={"settings": {"hold_s": 0}})
        assert t.status_code == 200, t.text
        rep = t.json()["report"]
        assert rep["tracking"]["rms_error_m"] < 0.02
        assert rep["goal"]["error_at_plan_end_m"] < 0.05


def test_thrusters_compare_covers_the_five_sets_and_cp_under_pd_and_mpc(tmp_path: object) -> None:
    from optimizer.studies.thruster_study import run_track

    r = runner.invoke(cli_app, ["thrusters", "compare", "--out", str(tmp_path)])  # its time is a benchmark's
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "thrusters.json").read_text())  # type: ignore[operator]
    for name in ("pd", "mpc"):
        table = doc["controllers"][name]
        assert table["thrusters"] == ["M316", "M88", "M86", "P88", "P86", "CP"]
        assert set(table["mean_power_W"]["CP"]) == {"hover", "track1", "track2", "track3", "track4", "track5"}
    assert "| CP |" in (tmp_path / "thrusters.md").read_text()  # type: ignore[operator]
    # the numbers are the simulation's: one cell re-run on its own gives the same
    again = run_track("CP", "track4", "pd")
    assert doc["controllers"]["pd"]["mean_power_W"]["CP"]["track4"] == pytest.approx(again.mean_power_W, rel=1e-12)
    assert any(line.startswith("CP") for line in doc["conclusions"]["pd"]["text"])
