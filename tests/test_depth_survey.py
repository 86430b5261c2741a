"""Surveys at constant altitude over terrain (issue 17, docs/depth.md): the lawnmower lines of
abe_3d follow the seabed of a synthetic seamount within the altitude band, each line a
collocation OCP in a corridor about it; the energy is reported per leg with its heave share.

One small survey (two 200 m lines over the seamount's summit, one turn, still water) is planned
once through the CLI; the tests read its plan.json and check it independently: the altitude on
an RK4 re-simulation of the plan's own samples against the seabed spline read from the file, the
energies by the trapezoid rule on the sampled power, the heave energy on the vertical thrusters'
sampled power.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app
from api.service.planning import plan_mission
from missions.build import build_ocp
from missions.errors import MissionValidationError
from missions.loader import parse_mission
from missions.parts import build_vehicle_model
from models.bathymetry import read_bathymetry
from models.seabed import SeabedSurface
from tests.test_depth import LAT0, LON0, _seamount_file

BAND = (18.0, 22.0)
CORRIDOR_M = 1.0  # SurveySettings.line_corridor_m
TOL_M = 0.05  # the verification's position tolerance

SURVEY = f"""
schema_version: "1"
name: abe_3d_seamount_survey
vehicle: {{id: abe_3d}}
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
start: {{x_m: 20.0, y_m: -20.0, heading_deg: 0.0}}
objective: {{kind: energy}}
limits:
  altitude: {{bathymetry: {{path: seamount.nc}}, band_m: [{BAND[0]}, {BAND[1]}]}}
geometry:
  type: survey
  polygon_m: [[50.0, -40.0], [250.0, -40.0], [250.0, 40.0], [50.0, 40.0]]
  line_spacing_m: 40.0
  orientation_deg: 0.0
  turn_radius_m: 20.0
  survey_speed_m_s: 0.5
  altitude_m: 20.0
"""
"""Two lines at y = -20 and +20 m across the seamount (summit at (150, 0) m, 25 m high, sigma 70 m)."""

runner = CliRunner()


@pytest.fixture(scope="module")
def survey(tmp_path_factory: pytest.TempPathFactory) -> SimpleNamespace:
    d = tmp_path_factory.mktemp("seamount_survey")
    _seamount_file(d / "seamount.nc")
    (d / "survey.yaml").write_text(SURVEY, encoding="utf-8")
    r = runner.invoke(app, ["plan", str(d / "survey.yaml"), "--out", str(d / "out")])
    assert r.exit_code == 0, r.output
    doc = json.loads((d / "out" / "plan.json").read_text(encoding="utf-8"))
    seabed = SeabedSurface.from_bathymetry(read_bathymetry(d / "seamount.nc", origin_lat_deg=LAT0,
                                                           origin_lon_deg=LON0))
    model = build_vehicle_model(parse_mission(SURVEY))  # the planner's model (with its smoothing)
    tr = doc["trajectory"]
    x = np.column_stack([tr["states"][s.key] for s in model.states])
    u = np.column_stack([tr["controls"][s.key] for s in model.controls])
    return SimpleNamespace(doc=doc, dir=d, seabed=seabed, model=model, t=np.asarray(tr["t_s"]), x=x, u=u,
                           tr=tr, legs=doc["depth"]["survey_legs"])


def _col(s: SimpleNamespace, name: str) -> np.ndarray:
    return s.x[:, s.model.state_index(name)]


def _span(s: SimpleNamespace, leg: dict) -> slice:
    a = int(np.searchsorted(s.t, leg["t_start_s"] - 1e-9))
    b = int(np.searchsorted(s.t, leg["t_end_s"] + 1e-9))
    return slice(a, b)


def test_the_survey_plans_optimal_with_every_line_and_transition_verified(survey: SimpleNamespace) -> None:
    doc = survey.doc
    assert doc["status"] == "optimal", doc["message"]
    assert "seabed-following collocation legs" in doc["stats"]["method"]
    v = doc["verification"]
    assert v["passed"] and not v["failures"]
    assert [p["line"] for p in v["lines"]] == ["leg0", "leg1"]
    assert [p["transition"] for p in v["transitions"]] == ["approach", "turn0", "recovery stop"]
    for p in [*v["lines"], *v["transitions"]]:
        assert p["status"] == "optimal" and p["passed"]
        assert p["max_bound_violation"]["altitude_m"] <= TOL_M  # the band on the re-simulated samples
    for p in v["lines"]:
        assert p["max_bound_violation"]["operating_area_m"] <= TOL_M  # the corridor likewise
    assert doc["stats"]["iterations"] == sum(doc["stats"]["extra"]["line_iterations"]) + sum(
        a["iterations"] for a in doc["attempts"] if "transition" in a)


def test_altitude_band_holds_on_an_independent_resimulation(survey: SimpleNamespace) -> None:
    """From every sample, the plan's controls (linear between samples) flown to the next sample
    by RK4 (20 substeps, still water); the altitude of every re-simulated point above the seabed
    spline read from the file is in the band to the 5 cm tolerance, and so is the plan's own."""
    m, t, x, u = survey.model, survey.t, survey.x, survey.u
    step = t[1:] - t[:-1]
    keep = step > 1e-9
    x0, h, u0, u1 = x[:-1][keep], step[keep], u[:-1][keep], u[1:][keep]
    n = len(h)
    f = m.dynamics.map(n)
    vc = np.zeros((2, n))
    sub = 20
    z = x0.T.copy()
    for k in range(sub):
        dt = h / sub

        def uu(frac: float, k: int = k) -> np.ndarray:
            s = (k + frac) / sub
            return ((1 - s) * u0 + s * u1).T

        k1 = np.asarray(f(z, uu(0.0), vc))
        k2 = np.asarray(f(z + 0.5 * dt * k1, uu(0.5), vc))
        k3 = np.asarray(f(z + 0.5 * dt * k2, uu(0.5), vc))
        k4 = np.asarray(f(z + dt * k3, uu(1.0), vc))
        z = z + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    sim = z.T
    ix, iy, i_d = m.state_index("x"), m.state_index("y"), m.state_index("depth")
    ref = x[1:][keep]
    defect = np.hypot(np.hypot(sim[:, ix] - ref[:, ix], sim[:, iy] - ref[:, iy]), sim[:, i_d] - ref[:, i_d])
    assert defect.max() < 0.02  # the re-simulation follows the plan between its samples
    alt_sim = survey.seabed.depth_at(sim[:, [ix, iy]]) - sim[:, i_d]
    assert alt_sim.min() >= BAND[0] - TOL_M and alt_sim.max() <= BAND[1] + TOL_M
    alt = survey.seabed.depth_at(x[:, [ix, iy]]) - x[:, i_d]
    assert alt.min() >= BAND[0] - 1e-3 and alt.max() <= BAND[1] + 1e-3
    assert not survey.seabed.outside(x[:, [ix, iy]]).any()
    report = survey.doc["depth"]["altitude"]
    assert report["min_m"] == pytest.approx(alt.min(), abs=1e-9) and report["max_m"] == pytest.approx(alt.max())
    # the pieces join in depth (no jumps): every sample's depth change is its heave speed's, depth' = -w_r
    w = x[:, m.state_index("w_r")]
    assert np.max(np.abs(np.diff(x[:, i_d]) + 0.5 * (w[1:] + w[:-1]) * np.diff(t))) < 0.02


def test_the_legs_follow_the_seabed_on_their_lines(survey: SimpleNamespace) -> None:
    lines = survey.doc["survey_legs"]["legs"]
    assert len(survey.legs) == 2
    for leg in survey.legs:
        sl = _span(survey, leg)
        pos = np.column_stack([_col(survey, "x")[sl], _col(survey, "y")[sl]])
        depth = _col(survey, "depth")[sl]
        under = survey.seabed.depth_at(pos)
        assert np.ptp(under) > 10.0 and np.ptp(depth) > 10.0  # over the flank and the summit, and following it
        assert np.corrcoef(under, depth)[0, 1] > 0.95
        assert leg["depth_m"] == pytest.approx([depth.min(), depth.max()])
        assert BAND[0] - 1e-3 <= leg["altitude_m"][0] <= leg["altitude_m"][1] <= BAND[1] + 1e-3
        a, b = (np.asarray(p, float) for p in lines[leg["leg"]])
        e = (b - a) / np.linalg.norm(b - a)
        cross = np.abs((pos - a) @ np.array([-e[1], e[0]]))
        assert cross.max() <= CORRIDOR_M + TOL_M and leg["max_cross_track_m"] == pytest.approx(cross.max())
        along = (pos - a) @ e
        assert np.all(np.diff(along) > 0)  # forward along the line
        assert leg["status"] == "optimal" and leg["verified"]
    # the survey ends on the last line: its last 100 m are the stop, in the same corridor
    last = survey.legs[-1]
    assert last["length_m"] == pytest.approx(100.0)
    after = survey.t >= last["t_end_s"]
    pos = np.column_stack([_col(survey, "x")[after], _col(survey, "y")[after]])
    a, b = (np.asarray(p, float) for p in lines[-1])
    e = (b - a) / np.linalg.norm(b - a)
    assert np.abs((pos - a) @ np.array([-e[1], e[0]])).max() <= CORRIDOR_M + TOL_M
    assert np.linalg.norm(pos[-1] - b) < TOL_M
    stop = survey.doc["verification"]["transitions"][-1]
    assert stop["max_bound_violation"]["operating_area_m"] <= TOL_M


def test_energy_per_leg_with_its_heave_share(survey: SimpleNamespace) -> None:
    doc, t, tr = survey.doc, survey.t, survey.tr
    power = np.asarray(tr["power_W"])
    prop = np.asarray(tr["power_breakdown_W"]["propulsion"])
    heave = np.asarray(tr["outputs"]["propulsion_heave_W"])
    total = doc["energy_J"]["total"]
    assert np.trapezoid(power, t) == pytest.approx(total, rel=2e-3)
    terms = doc["objective_terms"]
    assert terms["legs_energy_J"] + terms["transitions_energy_J"] == pytest.approx(total, rel=1e-9)
    assert sum(leg["energy_J"] for leg in survey.legs) == pytest.approx(terms["legs_energy_J"], rel=1e-9)
    assert sum(leg["heave_energy_J"] for leg in survey.legs) == pytest.approx(terms["legs_heave_energy_J"], rel=1e-9)
    for leg in survey.legs:
        sl = _span(survey, leg)
        assert np.trapezoid(power[sl], t[sl]) == pytest.approx(leg["energy_J"], rel=2e-3)
        # (the plan's energies are its collocation quadrature; the propulsion, a small and less smooth
        # part, differs from the samples' trapezoid by 0.3 %)
        assert np.trapezoid(prop[sl], t[sl]) == pytest.approx(leg["propulsion_J"], rel=5e-3)
        h = float(np.trapezoid(heave[sl], t[sl]))
        assert h == pytest.approx(leg["heave_energy_J"], rel=1e-6)
        assert leg["heave_share_of_propulsion"] == pytest.approx(h / leg["propulsion_J"], rel=1e-9)
        assert leg["heave_share_of_total"] == pytest.approx(h / leg["energy_J"], rel=1e-9)
        assert 0.05 < leg["heave_share_of_propulsion"] < 0.8  # climbing 15 m over the summit costs
        assert leg["hotel_J"] == pytest.approx(134.4 * (leg["t_end_s"] - leg["t_start_s"]), rel=1e-6)
    tot = doc["depth"]["survey_legs_total"]
    assert tot["legs_heave_share_of_propulsion"] == pytest.approx(
        tot["legs_heave_energy_J"] / tot["legs_propulsion_J"], rel=1e-9)
    # the whole plan's heave (the depth report) is the legs' and the transitions' heave
    assert doc["depth"]["heave_energy_J"] == pytest.approx(
        tot["legs_heave_energy_J"] + tot["transitions_heave_energy_J"], rel=1e-9)


def test_the_cli_writes_its_outputs(survey: SimpleNamespace) -> None:
    out = survey.dir / "out"
    for f in ("trajectory.csv", "plan.png", "track.geojson"):
        assert (out / f).stat().st_size > 0
    assert not any("z unknown" in n for n in survey.doc["notes"])  # the depth is a state: z is known


def test_a_planar_survey_keeps_its_steady_legs(tmp_path: Path) -> None:
    """abe (planar) flies the same lines as steady states: no per-leg depth report, constant
    speed exactly on the line."""
    planar = SURVEY.replace("id: abe_3d", "id: abe").replace(
        f"limits:\n  altitude: {{bathymetry: {{path: seamount.nc}}, band_m: [{BAND[0]}, {BAND[1]}]}}\n", "")
    out = plan_mission(planar, data_dir=tmp_path, mission_dir=tmp_path)
    r = out.result
    assert r.status == "optimal", r.message
    assert r.stats.method == "survey: 2 constant-speed legs + 3 collocation transitions"
    assert "survey_leg_energy" not in r.stats.extra and "legs_heave_energy_J" not in r.objective_terms
    assert "lines" not in r.verification and "depth" not in out.document
    tr = r.trajectory
    y = tr.state("y")
    on_line = np.isclose(np.abs(y), 20.0, atol=1e-9)
    assert on_line.sum() > 30  # the legs' samples lie exactly on the lines


@pytest.mark.parametrize(("change", "field"), [
    (("altitude_m: 20.0", "altitude_m: 25.0"), "survey.altitude_m"),
    (("altitude_m: 20.0", "depth_m: 60.0"), "survey.depth_m"),
])
def test_a_survey_over_terrain_refuses_an_altitude_or_depth_it_cannot_hold(tmp_path: Path, change: tuple,
                                                                             field: str) -> None:
    _seamount_file(tmp_path / "seamount.nc")
    with pytest.raises(MissionValidationError) as info:
        build_ocp(parse_mission(SURVEY.replace(*change)), data_dir=tmp_path, mission_dir=tmp_path)
    assert info.value.fields == [field]
