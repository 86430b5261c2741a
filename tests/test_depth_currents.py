"""Currents that vary with depth (docs/depth.md §5): the depth-jet field and 3-D NetCDF files
interpolated in depth, read at the vehicle's depth state; and a transit that chooses its depth
within a band, against a brute-force sweep over constant depths."""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app
from api.service.planning import plan_mission
from missions.build import build_ocp
from missions.errors import MissionValidationError
from missions.loader import parse_mission
from missions.parts import build_vehicle_model
from models.catalog import build_vehicle
from models.currents import GriddedCurrent, field_from_spec, write_netcdf
from models.currents.depth import AtDepth, DepthJetCurrent
from models.errors import ModelInputError
from models.simulate import constant, evaluate_trajectory, simulate

JET = {"kind": "depth_jet", "east_m_s": -0.05, "jet_east_m_s": 0.25, "core_depth_m": 65.0, "width_m": 12.0}
DURATION_S, GOAL_X_M = 800.0, 400.0
BAND_M = (10.0, 90.0)


def _jet() -> DepthJetCurrent:
    return DepthJetCurrent.from_spec(JET)


def _mission(vehicle: str, current: str, depth: str) -> str:
    return f"""
schema_version: "1"
name: depth_choice
vehicle: {{id: {vehicle}}}
start: {{x_m: 0.0, y_m: 0.0, heading_deg: 0.0}}
{depth}
timing: {{mode: fixed, duration_s: {DURATION_S}}}
objective: {{kind: energy}}
current: {current}
planner: {{intervals: 30}}
geometry:
  type: transit
  goal: {{x_m: {GOAL_X_M}, y_m: 0.0, rest: true}}
"""


JET_YAML = json.dumps(JET)
CHOOSE = f"limits:\n  depth: {{band_m: [{BAND_M[0]}, {BAND_M[1]}], choose: true}}"


def _jet_file(path: Path) -> Path:
    """The jet on a 3-D grid: 5 m levels from 0 to 100 m, 100 m cells."""
    return write_netcdf(_jet(), path, np.linspace(-200.0, 600.0, 9), np.linspace(-200.0, 200.0, 5),
                        depths_m=np.arange(0.0, 101.0, 5.0))


# -- the fields --------------------------------------------------------------------------------------
def test_depth_jet_profile_and_its_grid_interpolated_in_depth(tmp_path: Path) -> None:
    jet = _jet()
    assert jet.point_dims == 3
    d = np.linspace(0.0, 100.0, 401)
    pts = np.vstack([np.full_like(d, 150.0), np.zeros_like(d), d])
    v = jet.velocity(pts)
    np.testing.assert_allclose(v[0], -0.05 + 0.25 * np.exp(-(((d - 65.0) / 12.0) ** 2)), atol=1e-15)
    assert np.all(v[1] == 0.0)
    assert jet.speed_bound() == pytest.approx(0.20)
    grid = GriddedCurrent.from_netcdf(_jet_file(tmp_path / "jet3d.nc"), depth_axis=True)
    assert grid.point_dims == 3 and grid.depth_levels_m.tolist() == list(np.arange(0.0, 101.0, 5.0))
    # a cubic spline through 5 m levels of a jet 12 m wide: within 0.5 mm/s of the law at every depth
    assert np.max(np.abs(grid.velocity(pts) - v)) < 5e-4
    np.testing.assert_allclose(grid.velocity(pts[:, ::20]), v[:, ::20], atol=5e-4)
    assert np.abs(grid.velocity(np.array([150.0, 0.0, 65.0])) - [0.20, 0.0]).max() < 1e-12  # on a level
    # clamped to the levels like position and time: below the deepest level the deepest value
    assert grid.velocity(np.array([150.0, 0.0, 300.0]))[0] == pytest.approx(grid.velocity(np.array([150.0, 0.0,
                                                                                                     100.0]))[0])
    again = field_from_spec(grid.spec())  # the file's spec keeps depth_axis
    assert again.point_dims == 3 and np.array_equal(again.velocity(pts), grid.velocity(pts))
    inline = GriddedCurrent(grid.x_m, grid.y_m, grid.east_m_s, grid.north_m_s, depth_levels_m=grid.depth_levels_m)
    assert np.array_equal(field_from_spec(inline.spec()).velocity(pts), grid.velocity(pts))
    # one level of the same file, as a planar vehicle reads it
    one = GriddedCurrent.from_netcdf(tmp_path / "jet3d.nc", depth_m=65.0)
    assert one.point_dims == 2 and one.velocity(np.array([150.0, 0.0]))[0] == pytest.approx(0.20, abs=1e-12)
    at = AtDepth(grid, 65.0)
    assert at.point_dims == 2 and at.velocity(np.array([150.0, 0.0]))[0] == pytest.approx(0.20, abs=1e-12)
    assert field_from_spec(at.spec()).velocity(np.array([150.0, 0.0]))[0] == pytest.approx(0.20, abs=1e-12)


def test_depth_axis_refusals_name_the_field(tmp_path: Path) -> None:
    path = _jet_file(tmp_path / "jet3d.nc")
    with pytest.raises(ModelInputError) as info:
        GriddedCurrent.from_netcdf(path, depth_axis=True, depth_m=30.0)
    assert info.value.field == "current.gridded.depth_m"
    flat = write_netcdf(_jet(), tmp_path / "one.nc", np.linspace(0, 300, 4), np.linspace(0, 300, 4), depth_m=30.0)
    with pytest.raises(ModelInputError) as info:
        GriddedCurrent.from_netcdf(flat, depth_axis=True)
    assert info.value.field == "current.gridded.depth_axis"
    with pytest.raises(ModelInputError) as info:
        AtDepth(GriddedCurrent.from_netcdf(path, depth_axis=True), 150.0)
    assert "outside the file's depth levels [0, 100]" in info.value.expected
    with pytest.raises(ModelInputError) as info:
        _jet().velocity(np.array([1.0, 2.0]))  # a depth-varying field needs the depth
    assert info.value.field == "xy"
    # a planar vehicle reads a depth-varying current at the mission's depth, and needs one
    with pytest.raises(MissionValidationError) as mv:
        build_ocp(parse_mission(_mission("abe", JET_YAML, "")), data_dir=tmp_path)
    assert mv.value.fields == ["depth_m"]
    built = build_ocp(parse_mission(_mission("abe", JET_YAML, "depth_m: 65.0")), data_dir=tmp_path)
    assert built.ocp.current.point_dims == 2
    assert built.ocp.current.velocity(np.array([0.0, 0.0]))[0] == pytest.approx(0.20)
    assert any("read at the mission depth 65 m" in n for n in built.notes)
    with pytest.raises(MissionValidationError) as mv:
        parse_mission(_mission("abe_3d", JET_YAML, "limits:\n  depth: {choose: true, start_m: 20.0}"))
    assert set(mv.value.fields) == {"limits.depth.band_m", "limits.depth.start_m"}


def test_the_current_is_read_at_the_depth_state() -> None:
    """Thrusters idle, neutral trim: the vehicle drifts with the current at its depth, x(T) = c(d) T."""
    m = build_vehicle("abe_3d")
    jet = _jet()
    x = ca.SX.sym("x", m.nx)
    pt = m.current_point(x, jet)
    assert pt.shape == (3, 1) and ca.depends_on(pt[2], x[m.state_index("depth")])
    with pytest.raises(ModelInputError):
        build_vehicle("abe").current_point(np.zeros(11), jet)
    for depth in (40.0, 65.0):
        x0 = np.zeros(m.nx)
        x0[m.state_index("depth")] = depth
        tr = simulate(m, x0, constant(np.zeros(m.nu)), duration_s=60.0, current=jet)
        c = float(jet.velocity(np.array([0.0, 0.0, depth]))[0])
        assert tr.state("x")[-1] == pytest.approx(c * 60.0, rel=1e-6)
        assert tr.state("depth")[-1] == pytest.approx(depth, abs=1e-9)


# -- choosing the depth ----------------------------------------------------------------------------
def _constant_depth_energy_J(depth_m: float, data_dir: Path) -> float:
    """abe_3d's energy at a constant depth: the planar ABE plan in the current at that depth,
    lifted to abe_3d (heave 0, vertical thrusters idle: an equilibrium at neutral trim) and
    evaluated on abe_3d's power (its extra hotel and the idle vertical pair included)."""
    out = plan_mission(_mission("abe", JET_YAML, f"depth_m: {depth_m}"), data_dir=data_dir)
    r = out.result
    assert r.status == "optimal", r.message
    tr = r.trajectory
    m3 = build_vehicle_model(parse_mission(_mission("abe_3d", JET_YAML, CHOOSE)))  # the smoothing it plans with
    n = len(tr.t_s)
    x3 = np.zeros((n, m3.nx))
    u3 = np.zeros((n, m3.nu))
    for j, s in enumerate(tr.states):
        x3[:, m3.state_index(s.name)] = tr.x[:, j]
    for j, s in enumerate(tr.controls):
        u3[:, m3.control_index(s.name)] = tr.u[:, j]
    x3[:, m3.state_index("depth")] = depth_m
    lifted = evaluate_trajectory(m3, tr.t_s, x3, u3, current=_jet())
    return float(lifted.energy_J[-1, 0])


def test_a_transit_with_a_depth_band_chooses_the_depth_a_brute_force_sweep_finds_best(tmp_path: Path) -> None:
    out = plan_mission(_mission("abe_3d", JET_YAML, CHOOSE), data_dir=tmp_path)
    r = out.result
    assert r.status == "optimal", r.message
    assert r.verification["passed"]
    tr = r.trajectory
    depth = tr.state("depth")
    assert BAND_M[0] - 0.05 <= depth.min() and depth.max() <= BAND_M[1] + 0.05
    e = r.energy_breakdown_J()
    assert np.trapezoid(tr.power_W[:, 0], tr.t_s) == pytest.approx(e["total"], rel=2e-3)
    assert r.verification["resim_energy_J"] == pytest.approx(e["total"], rel=1e-3)
    sweep = {d: _constant_depth_energy_J(d, tmp_path) for d in (10.0, 20.0, 30.0, 40.0, 50.0, 55.0, 60.0, 65.0,
                                                               70.0, 75.0, 80.0, 90.0)}
    best = min(sweep, key=sweep.get)
    assert best == 65.0  # the jet's core: the sweep is not decided by the band's edge or middle
    assert e["total"] <= sweep[best] * (1 + 1e-4)  # as good as the best constant depth, or better
    assert sweep[50.0] > 1.05 * e["total"]  # the band's middle costs over 5 % more
    assert abs(float(np.mean(depth)) - best) < 2.0
    assert np.ptp(depth) < 3.0  # it stays in the jet


def test_a_3d_current_file_gives_the_same_choice_through_the_cli(tmp_path: Path) -> None:
    _jet_file(tmp_path / "jet3d.nc")
    text = _mission("abe_3d", "{kind: gridded, path: jet3d.nc, depth_axis: true}", CHOOSE)
    (tmp_path / "m.yaml").write_text(text)
    res = CliRunner().invoke(app, ["plan", str(tmp_path / "m.yaml"), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert doc["status"] == "optimal"
    analytic = plan_mission(_mission("abe_3d", JET_YAML, CHOOSE), data_dir=tmp_path).result
    assert doc["energy_J"]["total"] == pytest.approx(analytic.energy_breakdown_J()["total"], rel=2e-3)
    z = np.asarray(doc["trajectory"]["states"]["depth_m"])
    assert abs(float(np.mean(z)) - float(np.mean(analytic.trajectory.state("depth")))) < 1.0
    assert (tmp_path / "out" / "plan.png").stat().st_size > 10_000


def test_the_depth_choice_through_the_http_api(tmp_path: Path) -> None:
    """The real service: the 3-D file's mission plans optimal in the jet with a PNG export; choose
    with a start depth is a 422 naming it."""
    from fastapi.testclient import TestClient

    from api.http import Settings, create_app
    from missions.loader import safe_yaml_load

    _jet_file(tmp_path / "jet3d.nc")
    mission = safe_yaml_load(_mission("abe_3d", "{kind: gridded, path: jet3d.nc, depth_axis: true}", CHOOSE))
    settings = Settings(database_url=f"sqlite:///{tmp_path / 't.db'}", state_dir=tmp_path, data_dir=tmp_path,
                        sync_timeout_s=120.0)
    with TestClient(create_app(settings)) as c:
        bad = json.loads(json.dumps(mission))
        bad["limits"]["depth"]["start_m"] = 30.0
        r = c.post("/v1/plans", json=bad)
        assert r.status_code == 422, r.text
        assert "limits.depth.start_m" in r.text
        r = c.post("/v1/plans", json=mission)
        assert r.status_code == 201, r.text
        plan = r.json()["plan"]
        assert plan["status"] == "optimal"
        depth = np.asarray(plan["trajectory"]["states"]["depth_m"])
        assert abs(float(np.mean(depth)) - 65.0) < 2.0
        png = c.get(f"/v1/plans/{r.json()['plan_id']}/export", params={"format": "png"})
        assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
