"""Land and seabed as obstacles (docs/models.md §6.9): the distance field, plans around land
from a current file's masked cells and around a GEBCO ridge, never within the margin (on the
verification's re-simulation and on the exact distance to the cells), infeasibility and bad
points named, outlines in the plan and plot."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app
from api.plot import plan_figure
from api.service import plan_mission
from missions import build_ocp, parse_mission
from missions.errors import MissionValidationError
from models.obstacles import ObstacleField
from tests.land_products import (
    ORIGIN_LAT_DEG,
    ORIGIN_LON_DEG,
    X_M,
    Y_M,
    land_cells_distance_m,
    peninsula_mask,
    ridge_mask,
    write_cmems_peninsula,
    write_gebco_ridge,
)

MARGIN_M = 10.0
POSITION_TOL_M = 0.05
"""The verification's position tolerance (m)."""
MISSION: dict[str, Any] = {
    "schema_version": "1", "name": "around_the_peninsula", "vehicle": {"id": "muv"},
    "origin": {"lat_deg": ORIGIN_LAT_DEG, "lon_deg": ORIGIN_LON_DEG},
    "current": {"kind": "gridded", "path": "peninsula.nc", "fill_nan": "zero"},
    "start": {"x_m": 20.0, "y_m": 60.0, "heading_deg": 0.0},
    "timing": {"mode": "fixed", "duration_s": 1500.0},
    "limits": {"land": {"margin_m": MARGIN_M}},
    "geometry": {"type": "transit", "goal": {"x_m": 220.0, "y_m": 60.0, "heading_deg": 0.0, "rest": True}},
}


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("land")
    write_cmems_peninsula(d / "peninsula.nc")
    write_gebco_ridge(d / "ridge.nc")
    return d


def ridge_mission(margin_m: float = MARGIN_M) -> dict[str, Any]:
    m = copy.deepcopy(MISSION)
    m["name"] = "over_the_ridge"
    m.pop("current")
    m["depth_m"] = 30.0
    m["limits"]["land"] = {"margin_m": margin_m, "bathymetry": {"path": "ridge.nc", "clearance_m": 5.0}}
    return m


def dense_xy(out: Any, n: int = 6001) -> np.ndarray:
    """The planned path between its collocation points (the control polynomials' states)."""
    r, ocp = out.result, out.ocp
    t = np.linspace(r.trajectory.t_s[0], r.trajectory.t_s[-1], n)
    x = r.warm.state_at(t)
    ix, iy = ocp.model.position_index
    return np.column_stack([x[:, ix], x[:, iy]])


# -- the distance field ----------------------------------------------------------------------------
def test_distance_field_is_a_lower_bound_and_the_spline_stays_within_its_pad() -> None:
    """Against the exact distance to a block of grid cells: the bilinear field never claims
    more room than there is (open water), is within 1.5 pixels of it, and the NLP's spline
    exceeds it by less than the 0.05-pixel pad the constraint adds."""
    mask = peninsula_mask()
    f = ObstacleField.from_cells(X_M, Y_M, mask, "land")
    assert f is not None and f.cells == int(mask.sum())
    rng = np.random.default_rng(7)
    p = rng.uniform([-40.0, -40.0], [340.0, 240.0], (20_000, 2))
    exact = land_cells_distance_m(p, mask)
    got = f.distance_m(p)
    water = exact > 0
    inside = (p[:, 0] > f.x_m[0]) & (p[:, 0] < f.x_m[-1]) & (p[:, 1] > f.y_m[0]) & (p[:, 1] < f.y_m[-1])
    assert np.max(got[water] - exact[water]) <= 1e-9  # everywhere, beyond the raster too
    assert np.max((exact - got)[water & inside]) <= 1.5 * f.pixel_m
    assert np.all(got[~water] <= 0.0)
    near = inside & (got > 0) & (got < 60.0)
    spline = np.asarray(f.casadi_function()(p[near].T)).ravel()
    assert np.max(spline - got[near]) < 0.05 * f.pixel_m


def test_grid_shortest_path_keeps_its_clearance_and_is_none_when_blocked() -> None:
    f = ObstacleField.from_cells(X_M, Y_M, peninsula_mask(), "land")
    path = f.shortest_path_m((20.0, 60.0), (220.0, 60.0), 12.0)
    assert path is not None and len(path) <= 8  # string pulling leaves a few corners
    seg = np.linspace(0.0, 1.0, 400)[:, None]
    pts = np.vstack([a + seg * (b - a) for a, b in zip(path[:-1], path[1:], strict=True)])
    assert land_cells_distance_m(pts, peninsula_mask()).min() >= 12.0 - 1e-9
    wall = np.zeros((X_M.size, Y_M.size), dtype=bool)
    wall[12, :] = True  # a wall across the whole grid, and a seabed grid is closed at its edge
    closed = ObstacleField.from_cells(X_M, Y_M, wall, "seabed", outside_blocked=True)
    assert closed.shortest_path_m((20.0, 60.0), (220.0, 60.0), 1.0) is None


# -- plans --------------------------------------------------------------------------------------------
def test_a_plan_goes_around_the_current_files_land_never_inside_the_margin(data_dir: Path) -> None:
    out = plan_mission(MISSION, data_dir=data_dir)
    doc = out.document
    assert doc["status"] == "optimal", doc["diagnosis"]
    assert doc["verification"]["passed"] and doc["verification"]["max_bound_violation"]["land_m"] == 0.0
    assert "water path" in doc["attempts"][0]["strategy"]
    # The chain of evidence: verification re-simulated the controls (CVODES) and found every sample
    # at least the margin away by the distance field, which the first test shows is a lower bound
    # of the exact distance; here the planned path itself, between its collocation points, by the
    # exact distance to the land cells.
    assert doc["verification"]["goal_position_error_m"] <= 0.05
    mask = peninsula_mask()
    xy = dense_xy(out)
    d = land_cells_distance_m(xy, mask)
    assert d.min() >= MARGIN_M - POSITION_TOL_M
    assert d.min() <= MARGIN_M + 1.5  # and the margin binds: the straight line crosses the land
    # the plan states its land, with outlines on the obstacle's edge and at the margin
    land = doc["land"]
    assert land["margin_m"] == MARGIN_M and land["cells"] == int(mask.sum())
    edge = np.vstack([np.asarray(ln) for ln in land["edge_m"]])
    assert np.max(land_cells_distance_m(edge, mask)) <= 1.5 * land["raster_m"]
    line = np.vstack([np.asarray(ln) for ln in land["margin_line_m"]])
    inner = line[(line[:, 1] > 0.0)]  # the part over the grid (south of it the grid's edge is open water)
    assert np.max(np.abs(land_cells_distance_m(inner, mask) - MARGIN_M)) <= 1.5 * land["raster_m"]
    # without the land rule the same mission goes straight through the cells, and cheaper
    free = copy.deepcopy(MISSION)
    free["limits"]["land"]["from_current"] = False
    through = plan_mission(free, data_dir=data_dir)
    assert through.document["status"] == "optimal" and "land" not in through.document
    assert any("not kept out" in n for n in through.document["notes"])
    assert land_cells_distance_m(dense_xy(through), mask).min() == 0.0
    assert through.document["energy_J"]["total"] < doc["energy_J"]["total"]
    # the plot draws the outline and the margin
    labels = [ln.get_label() for ln in plan_figure(doc, current_field=out.ocp.current).axes[0].get_lines()]
    assert "land" in labels and f"margin {MARGIN_M:g} m" in labels


def test_a_plan_goes_through_the_gap_in_a_gebco_ridge(data_dir: Path) -> None:
    out = plan_mission(ridge_mission(), data_dir=data_dir)
    doc = out.document
    assert doc["status"] == "optimal", doc["diagnosis"]
    assert "seabed shallower than 35 m" in doc["land"]["label"]
    assert doc["verification"]["passed"] and doc["verification"]["max_bound_violation"]["land_m"] == 0.0
    xy = dense_xy(out)
    assert land_cells_distance_m(xy, ridge_mask(30.0, 5.0)).min() >= MARGIN_M - POSITION_TOL_M
    assert xy[:, 1].max() > 155.0 + MARGIN_M - POSITION_TOL_M  # over the ridge's end, through the gap
    assert xy[:, 1].max() < 205.0 - MARGIN_M + POSITION_TOL_M  # inside the grid (its edge is an obstacle)


def test_a_ridge_the_margin_closes_is_infeasible_naming_the_seabed(data_dir: Path, tmp_path: Path) -> None:
    m = ridge_mission(margin_m=26.0)  # the gap is 50 m wide: 2 x 26 m closes it
    m["start"]["x_m"] = 40.0
    (tmp_path / "m.json").write_text(json.dumps(m))
    r = CliRunner().invoke(app, ["plan", str(tmp_path / "m.json"), "--data-dir", str(data_dir), "--out",
                                 str(tmp_path / "out")])
    assert r.exit_code == 3, r.output
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert doc["status"] == "infeasible"
    assert "no water path from the start to the goal keeps the margin 26 m from seabed" in doc["diagnosis"][0]


def test_points_on_land_or_inside_the_margin_are_refused_naming_them(data_dir: Path, tmp_path: Path) -> None:
    m = copy.deepcopy(MISSION)
    m["start"].update({"x_m": 115.0, "y_m": 50.0})  # on the peninsula
    m["geometry"]["goal"].update({"x_m": 140.0, "y_m": 60.0})  # 5 m from it: inside the 10 m margin
    with pytest.raises(MissionValidationError) as err:
        build_ocp(parse_mission(m), data_dir=data_dir)
    assert err.value.fields == ["start", "transit.goal"]
    assert "lies on land" in err.value.errors[0]["message"]
    # 5 m from the cells; the message gives the keep-out field's distance, a lower bound (3.6 m)
    assert re.search(r"is [345]\.\d m from land .*inside the margin 10 m", err.value.errors[1]["message"])
    (tmp_path / "m.json").write_text(json.dumps(m))
    r = CliRunner().invoke(app, ["plan", str(tmp_path / "m.json"), "--data-dir", str(data_dir)])
    assert r.exit_code == 2 and "lies on land" in r.output and "Traceback" not in r.output


def test_bathymetry_needs_a_depth_and_its_variable_is_named(data_dir: Path) -> None:
    m = ridge_mission()
    m.pop("depth_m")
    with pytest.raises(MissionValidationError, match="needs the mission's depth") as err:
        build_ocp(parse_mission(m), data_dir=data_dir)
    assert err.value.field == "limits.land.bathymetry.path"
    m = ridge_mission()
    m["limits"]["land"]["bathymetry"]["variable"] = "topography"
    with pytest.raises(MissionValidationError, match=r"'topography' is not a variable of ridge\.nc") as err:
        build_ocp(parse_mission(m), data_dir=data_dir)
    assert err.value.field == "limits.land.bathymetry.variable"


def test_a_survey_whose_legs_cross_land_is_refused_naming_its_area(data_dir: Path) -> None:
    """A survey's legs are fixed by its pattern: over the peninsula they cannot keep clear."""
    m = copy.deepcopy(MISSION)
    m.update(vehicle={"id": "abe", "thruster": "M316"}, timing={"mode": "deadline", "deadline_s": 40000.0},
             objective={"kind": "energy"})
    m["start"] = {"x_m": 20.0, "y_m": 180.0, "heading_deg": 0.0}
    m["geometry"] = {"type": "survey", "polygon_m": [[40.0, 20.0], [280.0, 20.0], [280.0, 160.0], [40.0, 160.0]],
                     "line_spacing_m": 40.0, "orientation_deg": 0.0, "turn_radius_m": 10.0, "survey_speed_m_s": 0.5,
                     "return_to_start": False, "depth_m": 20.0}
    with pytest.raises(MissionValidationError, match="legs come closer than the margin 10 m to land") as err:
        build_ocp(parse_mission(m), data_dir=data_dir)
    assert err.value.field == "survey.polygon_m"


def test_land_through_the_http_api_plan_export_and_refusal(data_dir: Path, tmp_path: Path) -> None:
    """The real service: the peninsula mission plans optimal with its land in the plan and a PNG
    export; a start on land is a 422 naming the start."""
    from fastapi.testclient import TestClient

    from api.http import Settings, create_app

    settings = Settings(database_url=f"sqlite:///{tmp_path / 't.db'}", state_dir=tmp_path, data_dir=data_dir,
                        sync_timeout_s=120.0)
    with TestClient(create_app(settings)) as c:
        bad = copy.deepcopy(MISSION)
        bad["start"].update({"x_m": 115.0, "y_m": 50.0})
        r = c.post("/v1/plans", json=bad)
        assert r.status_code == 422, r.text
        assert "start" in r.text and "lies on land" in r.text
        r = c.post("/v1/plans", json=MISSION)
        assert r.status_code == 201, r.text
        plan = r.json()["plan"]
        assert plan["status"] == "optimal" and plan["land"]["margin_m"] == MARGIN_M
        png = c.get(f"/v1/plans/{r.json()['plan_id']}/export", params={"format": "png"})
        assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
