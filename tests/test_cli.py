"""The command line: outputs, exit codes, one-line errors (typer's CliRunner)."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, list(args))


def test_simulate_muv_json_has_named_series_and_energy():
    r = run("simulate", "--vehicle", "muv", "--control", "I_net=1.0", "--control", "delta=0",
            "--duration", "300", "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert set(doc["states"]) == {"u_m_s", "w_rad_s", "r_rad_s", "theta_rad", "x_m", "y_m"}
    assert doc["controls"]["I_net_A"][0] == 1.0
    assert doc["states"]["u_m_s"][-1] == pytest.approx(0.277, abs=0.002)
    t, p = np.array(doc["t_s"]), np.array(doc["power_W"])
    assert np.trapezoid(p, t) == pytest.approx(doc["energy_J"], rel=1e-3)


def test_simulate_thruster_json_has_thrust():
    r = run("simulate", "--thruster", "M316", "--control", "V_c=5", "--duration", "5", "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    # Omega_ss = sqrt(beta V / alpha), thrust = C_T Omega^2 (docs/models.md §2.2, M316)
    omega_ss = np.sqrt(23.0 * 5.0 / 0.10)
    assert doc["thrust_N"][-1] == pytest.approx(0.066 * omega_ss**2 * np.tanh(0.10 * omega_ss * 5.0) ** 2, rel=1e-3)


def test_simulate_writes_files(tmp_path):
    r = run("simulate", "--vehicle", "muv", "--control", "I_net=0:1.2,100:0.5", "--duration", "150",
            "--current", "uniform:east_m_s=0.05", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "simulation.json").read_text())
    assert doc["controls"]["I_net_A"][-1] == 0.5
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t_s", "u_m_s", "w_rad_s"]


def test_vehicles_json_lists_provenance():
    r = run("vehicles", "--json")
    assert r.exit_code == 0
    cat = {v["id"]: v for v in json.loads(r.stdout)}
    assert set(cat) == {"muv", "abe", "abe_surge", "abe_3d", "explorer100", "point"}
    kt = next(p for p in cat["muv"]["parameters"] if p["name"] == "torque_constant_Nm_per_A")
    assert kt["value"] == 0.014 and kt["unit"] == "N m/A" and "§1.2" in kt["source"]
    mass = next(p for p in cat["muv"]["parameters"] if p["name"] == "mass_kg")
    assert mass["estimate"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("simulate", "--vehicle", "submarine"), "vehicle: 'submarine' is not in the catalogue"),
        (("simulate", "--vehicle", "muv", "--duration", "-5"), "duration_s: -5.0 must be > 0 s"),
        (("simulate", "--vehicle", "muv", "--control", "I_net=9"), "control.I_net: 9.0 must be within"),
        (("simulate", "--vehicle", "muv", "--control", "thrust=1"), "control: 'thrust' is not a control"),
        (("simulate", "--vehicle", "muv", "--param", "mass_kg=-1"), "mass_kg: -1 must be > 0 kg"),
        (("simulate", "--vehicle", "muv", "--current", "whirlpool:x=1"), "current.kind: 'whirlpool'"),
        (("simulate", "--vehicle", "muv", "--current", "/nonexistent/c.nc"), "does not exist"),
        (("plan", "--problem", "source-muv", "--method", "magic"), "method: 'magic' must be one of"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, needle):
    r = run(*args)
    assert r.exit_code == 2
    assert needle in r.output
    assert "Traceback" not in r.output


def test_bad_netcdf_files_are_named(tmp_path):
    import xarray as xr
    xr.Dataset({"temp": (("y", "x"), np.zeros((4, 4)))}, coords={"x": [0, 1, 2, 3.0], "y": [0, 1, 2, 3.0]}
               ).to_netcdf(tmp_path / "novel.nc")
    xr.Dataset({"uo": (("y", "x"), np.zeros((4, 4))), "vo": (("y", "x"), np.zeros((4, 4)))},
               coords={"x": [0, 1, 3, 2.0], "y": [0, 1, 2, 3.0]}).to_netcdf(tmp_path / "nonmono.nc")
    bad = np.zeros((4, 4))
    bad[1, 2] = np.nan
    xr.Dataset({"uo": (("y", "x"), bad), "vo": (("y", "x"), np.zeros((4, 4)))},
               coords={"x": [0, 1, 2, 3.0], "y": [0, 1, 2, 3.0]}).to_netcdf(tmp_path / "nan.nc")
    for name, needle in (("novel", "no velocity variables"), ("nonmono", "strictly increasing"), ("nan", "NaN")):
        r = run("simulate", "--vehicle", "muv", "--control", "I_net=1", "--duration", "2",
                "--current", str(tmp_path / f"{name}.nc"))
        assert r.exit_code == 2, r.output
        assert needle in r.output


def test_plan_reference_problem_and_exit_codes(tmp_path):
    r = run("plan", "--problem", "source-muv", "--out", str(tmp_path), "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["schema"] == "tidepath.plan/1" and doc["status"] == "optimal"
    assert doc["certificate"]["stationarity_residual"] < 1e-3
    r = run("plan", "--problem", "source-muv", "--current", "uniform:east_m_s=-0.45")
    assert r.exit_code == 3
    assert "exceeds the vehicle's maximum speed through the water" in r.output
