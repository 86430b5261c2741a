"""Depth: ABE with heave (docs/depth.md §2), the closed form of a depth change, passive descent
and ascent, depth in missions, and an altitude band over a synthetic seamount held on the
re-simulated plan (docs/depth.md §3, §4)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from api.plot import depth_profile
from api.service.planning import plan_mission
from missions.build import build_ocp
from missions.errors import MissionValidationError
from missions.loader import parse_mission
from missions.parts import ASCENT, DESCENT, depth_report, passive_vertical_leg
from models.bathymetry import read_bathymetry, write_gebco_netcdf
from models.catalog import build_vehicle
from models.currents.gridded import lonlat_to_local_m
from models.errors import ModelInputError
from models.seabed import SeabedSurface
from models.simulate import constant, simulate
from optimizer.planner import Planner, PlanOptions
from optimizer.problem import OCP, AltitudeBand, Boundary, Objective, Timing
from optimizer.transcription.collocation import BuiltCollocation, CollocationSettings
from optimizer.verification import Verifier

PLANAR_REST = ("u_r", "v_r", "r", "psi", "x", "y", "Omega_main_port", "Omega_main_centre", "Omega_main_stbd",
               "Omega_athwart_fwd", "Omega_athwart_aft")
HOTEL_W = 7 * 19.2  # seven thruster controllers (docs/models.md §2.2), other_hotel_power_W = 0


def _steady_heave(model, w_m_s: float) -> tuple[float, float, float]:
    """(thrust per vertical thruster N, command V, propeller speed rad/s) holding heave w against
    the drag law and the trim: 2 T = Z_ww w|w| - B_net, through the static map T = (C_T beta / alpha) V."""
    p, s = model.params["abe"], model.params["thruster"]
    thrust = 0.5 * (p.heave_drag_kg_per_m * w_m_s * abs(w_m_s) - p.net_buoyancy_N)
    volts = thrust / s.thrust_per_volt_N_per_V
    omega = np.sign(volts) * np.sqrt(s.beta_rad_per_s2_per_V * abs(volts) / s.alpha_per_rad)
    return thrust, volts, float(omega)


def _closed_form_J(model, w_m_s: float, depth_change_m: float) -> float:
    """E = (2 P(T) + P_hotel) |dz| / |w|: the identified thruster map at the steady thrust (§5)."""
    thrust, _, _ = _steady_heave(model, w_m_s)
    return (2.0 * model.params["thruster"].steady_power_W(thrust) + HOTEL_W) * abs(depth_change_m) / abs(w_m_s)


def test_abe_3d_extends_the_planar_model_unchanged() -> None:
    planar, deep = build_vehicle("abe"), build_vehicle("abe_3d")
    assert [s.name for s in deep.states[:11]] == [s.name for s in planar.states]
    assert [s.name for s in deep.states[11:]] == ["w_r", "depth", "Omega_vert_fwd", "Omega_vert_aft"]
    assert deep.options["depth_state"] == "depth" and deep.x_lb[deep.state_index("depth")] == 0.0
    rng = np.random.default_rng(1)
    for _ in range(5):
        x, u, vc = rng.normal(size=deep.nx), rng.uniform(-3, 3, deep.nu), rng.normal(scale=0.2, size=2)
        x[6:11] *= 20.0
        f_deep = np.asarray(deep.dynamics(x, u, vc)).ravel()
        f_plan = np.asarray(planar.dynamics(x[:11], u[:5], vc)).ravel()
        np.testing.assert_allclose(f_deep[:11], f_plan, rtol=1e-12, atol=1e-12)
        assert f_deep[deep.state_index("depth")] == pytest.approx(-x[deep.state_index("w_r")])  # z up, depth down
    rest_deep = np.asarray(deep.power(np.zeros(deep.nx), np.zeros(deep.nu), np.zeros(2))).ravel()
    rest_plan = np.asarray(planar.power(np.zeros(planar.nx), np.zeros(planar.nu), np.zeros(2))).ravel()
    assert rest_plan[0] == pytest.approx(5 * 19.2) and rest_deep[0] == pytest.approx(HOTEL_W)


@pytest.mark.parametrize(("w_m_s", "trim_N"), [(0.3, 0.0), (-0.3, 0.0), (0.25, 60.0), (-0.2, 40.0)])
def test_depth_change_energy_closed_form_by_simulation(w_m_s: float, trim_N: float) -> None:
    """Constant vertical speed from the steady state: energy = the drag law through the thruster map."""
    m = build_vehicle("abe_3d", {"net_buoyancy_N": trim_N})
    _, volts, omega = _steady_heave(m, w_m_s)
    x0 = np.zeros(m.nx)
    x0[m.state_index("w_r")], x0[m.state_index("depth")] = w_m_s, 60.0
    x0[m.state_index("Omega_vert_fwd")] = x0[m.state_index("Omega_vert_aft")] = omega
    u = np.zeros(m.nu)
    u[-2:] = volts
    tr = simulate(m, x0, constant(u), 100.0, dt_s=1.0, method="rk4")
    dz = tr.state("depth")[-1] - 60.0
    assert dz == pytest.approx(-w_m_s * 100.0, rel=1e-9)  # rising (w > 0) makes depth smaller
    assert tr.energy_J[-1, 0] == pytest.approx(_closed_form_J(m, w_m_s, dz), rel=1e-9)
    assert tr.output("z")[-1] == pytest.approx(-tr.state("depth")[-1])


def test_depth_change_energy_closed_form_by_the_planner() -> None:
    """Planner: a 30 m rise in 100 s between steady vertical motions; with a fixed time and distance
    the energy-optimal plan is the constant speed, whose energy is the closed form (to 1e-3)."""
    m = build_vehicle("abe_3d", smoothing_eps=0.01)  # small smoothing: its 0.5 eps W per idle thruster
    w, dz = 0.3, 30.0
    _, _, omega = _steady_heave(m, w)
    steady = {**dict.fromkeys(PLANAR_REST, 0.0), "w_r": w, "Omega_vert_fwd": omega, "Omega_vert_aft": omega}
    ocp = OCP(model=m, initial=Boundary({**steady, "depth": 80.0}), final=Boundary({**steady, "depth": 80.0 - dz}),
              objective=Objective.energy(), timing=Timing(dz / w), name="rise")
    r = Planner().plan(ocp, PlanOptions(collocation=CollocationSettings(intervals=20)))
    assert r.status == "optimal", r.message
    e = r.energy_breakdown_J()
    exact = _closed_form_J(m, w, dz)
    assert e["total"] == pytest.approx(exact, rel=1e-3)
    assert e["hotel"] == pytest.approx(HOTEL_W * dz / w, rel=1e-9)
    assert r.verification["resim_energy_J"] == pytest.approx(e["total"], rel=1e-4)  # conservation
    assert np.ptp(r.trajectory.state("w_r")) < 1e-3 * w  # constant speed
    heave_J = np.trapezoid(r.trajectory.output("propulsion_heave"), r.trajectory.t_s)
    assert heave_J == pytest.approx(e["propulsion"], rel=1e-3)  # all of it is heave


@pytest.mark.parametrize("kind", [DESCENT, ASCENT])
def test_passive_descent_and_ascent_time_closed_form_against_the_simulator(kind: str) -> None:
    """The tanh law of a weight against the heave drag from rest, against the model flown with the
    thrusters idle and the weight's pull as its trim."""
    m = build_vehicle("abe_3d", {"net_buoyancy_N": 20.0})
    p = m.params["abe"]
    leg = passive_vertical_leg(m, kind, 0.0, 40.0) if kind == DESCENT else passive_vertical_leg(m, kind, 40.0, 0.0)
    pull = -(p.descent_weight_N - 20.0) if kind == DESCENT else p.ascent_weight_N + 20.0  # up positive
    assert leg.terminal_speed_m_s == pytest.approx(np.sqrt(abs(pull) / p.heave_drag_kg_per_m))
    sim = build_vehicle("abe_3d", {"net_buoyancy_N": pull})
    x0 = np.zeros(sim.nx)
    x0[sim.state_index("depth")] = leg.from_depth_m
    tr = simulate(sim, x0, constant(np.zeros(sim.nu)), leg.duration_s * 1.2, dt_s=0.05, method="rk4")
    travelled = np.abs(tr.state("depth") - leg.from_depth_m)
    t_cross = float(np.interp(40.0, travelled, tr.t_s))
    assert t_cross == pytest.approx(leg.duration_s, rel=1e-4)
    assert leg.as_dict()["energy_J"]["propulsion"] == 0.0
    assert leg.hotel_J == pytest.approx(HOTEL_W * leg.duration_s)
    assert 40.0 / leg.terminal_speed_m_s < leg.duration_s < 40.0 / leg.terminal_speed_m_s + 5.0


TRANSIT = """
schema_version: "1"
name: abe_3d_transit
vehicle: {id: abe_3d}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
timing: {mode: fixed, duration_s: 500.0}
objective: {kind: energy}
limits:
  depth: {start_m: 30.0, goal_m: 50.0, band_m: [25.0, 60.0], descent: true, ascent: true}
geometry:
  type: transit
  goal: {x_m: 200.0, y_m: 0.0, rest: true}
"""


def test_mission_depth_becomes_boundary_values_bounds_and_passive_legs(tmp_path: Path) -> None:
    built = build_ocp(parse_mission(TRANSIT), data_dir=tmp_path)
    ocp = built.ocp
    assert ocp.initial.values["depth"] == 30.0 and ocp.final.values["depth"] == 50.0
    assert ocp.constraints.state_bounds["depth"] == (25.0, 60.0)
    x_lb, x_ub, _, _ = ocp.bounds()
    i = ocp.model.state_index("depth")
    assert (x_lb[i], x_ub[i]) == (25.0, 60.0)
    kinds = [leg.kind for leg in built.depth_legs]
    assert kinds == [DESCENT, ASCENT]
    assert built.depth_legs[0].to_depth_m == 30.0 and built.depth_legs[1].from_depth_m == 50.0
    assert any("descent leg" in n for n in built.notes)
    g = built.guess_hint  # the depth of the guess runs from the start to the goal depth
    assert g.x[0, i] == pytest.approx(30.0) and g.x[-1, i] == pytest.approx(50.0)


def test_depth_sections_are_refused_for_a_planar_vehicle_and_outside_the_band(tmp_path: Path) -> None:
    with pytest.raises(MissionValidationError) as info:
        build_ocp(parse_mission(TRANSIT.replace("id: abe_3d", "id: abe")), data_dir=tmp_path)
    assert info.value.fields == ["limits.depth"]
    with pytest.raises(MissionValidationError) as info:
        parse_mission(TRANSIT.replace("goal_m: 50.0", "goal_m: 70.0"))
    assert any("goal_m" in f for f in info.value.fields)


LAT0, LON0 = 40.0, -70.0


def _seamount_file(path: Path) -> Path:
    """A GEBCO-style grid: a flat seabed at 100 m with a 25 m Gaussian seamount at (150, 0) m."""
    lon = LON0 + np.linspace(-0.004, 0.008, 49)
    lat = LAT0 + np.linspace(-0.003, 0.003, 25)
    xs, _ = lonlat_to_local_m(lon, np.full_like(lon, LAT0), origin_lon_deg=LON0, origin_lat_deg=LAT0)
    _, ys = lonlat_to_local_m(np.full_like(lat, LON0), lat, origin_lon_deg=LON0, origin_lat_deg=LAT0)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    elevation = -100.0 + 25.0 * np.exp(-((gx - 150.0) ** 2 + gy**2) / (2 * 70.0**2))
    return write_gebco_netcdf(path, lon, lat, elevation)


SURVEY_LINE = f"""
schema_version: "1"
name: abe_3d_seamount
vehicle: {{id: abe_3d}}
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
start: {{x_m: 0.0, y_m: 0.0, heading_deg: 0.0}}
timing: {{mode: fixed, duration_s: 600.0}}
objective: {{kind: energy}}
planner: {{intervals: 30}}
limits:
  altitude: {{bathymetry: {{path: seamount.nc}}, band_m: [18.0, 22.0]}}
geometry:
  type: transit
  goal: {{x_m: 300.0, y_m: 0.0, rest: true}}
"""


def test_altitude_band_over_a_seamount_holds_on_the_resimulated_plan(tmp_path: Path) -> None:
    _seamount_file(tmp_path / "seamount.nc")
    out = plan_mission(SURVEY_LINE, data_dir=tmp_path, mission_dir=tmp_path)
    r, doc = out.result, out.document
    assert r.status == "optimal", r.message
    v = r.verification
    assert v["passed"] and v["max_bound_violation"]["altitude_m"] <= 0.05  # re-simulated samples in the band
    seabed = SeabedSurface.from_bathymetry(read_bathymetry(tmp_path / "seamount.nc", origin_lat_deg=LAT0,
                                                           origin_lon_deg=LON0))
    tr = r.trajectory
    alt = seabed.depth_at(np.column_stack([tr.state("x"), tr.state("y")])) - tr.state("depth")
    assert alt.min() >= 18.0 - 1e-3 and alt.max() <= 22.0 + 1e-3
    under = seabed.depth_at(np.column_stack([tr.state("x"), tr.state("y")]))
    assert np.ptp(under) > 10.0 and np.ptp(tr.state("depth")) > 10.0  # over the seamount's flank, following it
    # energy: conservation, and the heave share of the propulsion
    e = r.energy_breakdown_J()
    assert np.trapezoid(tr.power_W[:, 0], tr.t_s) == pytest.approx(e["total"], rel=2e-3)
    heave_J = float(np.trapezoid(tr.output("propulsion_heave"), tr.t_s))
    share = heave_J / e["propulsion"]
    assert 0.02 < share < 0.9
    assert v["resim_energy_J"] == pytest.approx(e["total"], rel=1e-3)
    assert any("altitude held" in n for n in doc["notes"])
    report = depth_report(out.ocp, tr, out.built.depth_legs)  # what the plan document should carry
    assert report["heave_energy_J"] == pytest.approx(heave_J) and report["heave_share_of_propulsion"] == share
    assert report["altitude"]["band_m"] == [18.0, 22.0]
    assert 18.0 - 1e-3 <= report["altitude"]["min_m"] <= report["altitude"]["max_m"] <= 22.0 + 1e-3
    np.testing.assert_allclose(report["altitude"]["seabed_depth_m"], under)
    prof = depth_profile({**doc, "altitude": report["altitude"]})  # the plot's profile over the seabed
    np.testing.assert_allclose(prof["altitude_m"], alt, atol=1e-9)
    # the same controls checked against a narrower band: the re-simulation finds them outside it
    narrow = replace(out.ocp, constraints=replace(out.ocp.constraints,
                                                  altitude=AltitudeBand(seabed, 19.0, 21.0)))
    raw = r.warm
    check = Verifier(narrow, BuiltCollocation(narrow, CollocationSettings(), tuple(raw.mesh))).check(narrow, raw)
    assert check.violations["altitude_m"] == pytest.approx(1.0, abs=0.01)  # the plan flies at 18.0 m
    assert any("altitude" in f for f in check.failures) and not check.bounds_hold


def test_a_survey_with_depth_and_no_seabed_flies_its_lines_at_the_survey_depth(tmp_path: Path) -> None:
    """abe_3d without limits.altitude: the lines are steady at the survey's depth_m (the approach
    and the recovery change depth from the start's and to the goal's); an altitude_m alone, with no
    seabed to hold it over, is refused naming limits.altitude. Over terrain: tests/test_depth_survey.py."""
    survey = TRANSIT.replace("""geometry:
  type: transit
  goal: {x_m: 200.0, y_m: 0.0, rest: true}""", """geometry:
  type: survey
  polygon_m: [[-100.0, -100.0], [100.0, -100.0], [100.0, 100.0], [-100.0, 100.0]]
  line_spacing_m: 100.0
  orientation_deg: 0.0
  turn_radius_m: 25.0
  survey_speed_m_s: 0.5
  depth_m: 40.0""").replace("timing: {mode: fixed, duration_s: 500.0}\n", "")
    out = plan_mission(survey, data_dir=tmp_path)
    r = out.result
    assert r.status == "optimal", r.message
    tr = r.trajectory
    assert tr.state("depth")[0] == pytest.approx(30.0) and tr.state("depth")[-1] == pytest.approx(50.0)
    legs = out.document["depth"]["survey_legs"]
    assert [leg["method"] for leg in legs] == ["steady state at constant depth"] * 2
    m = out.ocp.model
    idle = np.asarray(m.outputs(np.zeros(m.nx), np.zeros(m.nu), np.zeros(2))).ravel()[
        [s.name for s in m.output_names].index("propulsion_heave")]  # the smoothing's floor, about 1 W
    assert 0.0 <= idle < 2.0
    for leg in legs:
        on = (tr.t_s >= leg["t_start_s"]) & (tr.t_s <= leg["t_end_s"])
        np.testing.assert_allclose(tr.state("depth")[on], 40.0, atol=1e-12)
        # neutral trim: the vertical pair idles along the lines
        assert leg["heave_energy_J"] == pytest.approx(idle * (leg["t_end_s"] - leg["t_start_s"]), rel=1e-6)
    tot = out.document["depth"]["survey_legs_total"]  # the 20 m of depth change is the transitions' heave
    assert tot["legs_heave_energy_J"] == pytest.approx(sum(leg["heave_energy_J"] for leg in legs), rel=1e-9)
    assert tot["legs_heave_energy_J"] + tot["transitions_heave_energy_J"] == pytest.approx(
        out.document["depth"]["heave_energy_J"], rel=1e-9)
    assert tot["transitions_heave_energy_J"] > 2 * tot["legs_heave_energy_J"]
    assert np.ptp(tr.state("depth")) == pytest.approx(20.0, abs=1e-4)
    assert tr.state("depth").min() >= 25.0 - 1e-6 and tr.state("depth").max() <= 60.0 + 1e-6  # limits.depth.band_m
    with pytest.raises(MissionValidationError) as info:
        build_ocp(parse_mission(survey.replace("depth_m: 40.0", "altitude_m: 20.0")), data_dir=tmp_path)
    assert info.value.fields == ["limits.altitude"]


def test_seabed_spline_through_the_grid_and_its_reading_of_gebco(tmp_path: Path) -> None:
    """The seabed surface reads GEBCO elevation (up) as depth (down), passes through the node
    values, is clamped beyond the grid, and refuses a grid with cells without a seabed."""
    b = read_bathymetry(_seamount_file(tmp_path / "s.nc"), origin_lat_deg=LAT0, origin_lon_deg=LON0)
    sb = SeabedSurface.from_bathymetry(b)
    gx, gy = np.meshgrid(sb.x_m[3:-3:5], sb.y_m[3:-3:5], indexing="ij")
    nodes = np.column_stack([gx.ravel(), gy.ravel()])
    np.testing.assert_allclose(sb.depth_at(nodes), -b.elevation_m[3:-3:5, 3:-3:5].ravel(), atol=1e-9)
    assert sb.depth_at([[150.0, 0.0]])[0] == pytest.approx(75.0, abs=0.5)  # the 25 m seamount over 100 m
    edge = sb.depth_at([[sb.x_m[-1], 0.0]])[0]
    assert sb.depth_at([[sb.x_m[-1] + 500.0, 0.0]])[0] == pytest.approx(edge)  # clamped
    assert list(sb.outside([[0.0, 0.0], [sb.x_m[-1] + 1.0, 0.0]])) == [False, True]
    holed = b.elevation_m.copy()
    holed[5, 5] = np.nan
    with pytest.raises(ModelInputError, match="without a seabed"):
        SeabedSurface(b.x_m, b.y_m, -holed)
