"""Currents as HYCOM and Copernicus Marine ship them (issue 13), on small files written in each
product's conventions by tests/ocean_products.py: values read back to the packing step, and a
mission outside a file's time span refused naming both spans."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from missions import parse_mission
from missions.build import build_ocp
from missions.errors import MissionValidationError
from models.currents.gridded import GriddedCurrent, lonlat_to_local_m
from tests.conftest import SOURCE_TRANSIT
from tests.ocean_products import LAT0_DEG, LON0_DEG, velocity, write_cmems, write_hycom

PACKING_STEP_M_S = 0.001
ORIGIN = {"lat_deg": LAT0_DEG, "lon_deg": LON0_DEG - 360.0}


def _at(g: GriddedCurrent, lon: float, lat: float, hour: float) -> np.ndarray:
    x, y = lonlat_to_local_m(np.array([lon - 360.0]), np.array([lat]), origin_lon_deg=ORIGIN["lon_deg"],
                             origin_lat_deg=ORIGIN["lat_deg"])
    return np.asarray(g.velocity([float(x[0]), float(y[0])], hour * 3600.0), dtype=float).ravel()


@pytest.mark.parametrize(("lon", "lat", "hour"), [(LON0_DEG + 0.03, LAT0_DEG + 0.02, 2.0),
                                                  (LON0_DEG + 0.05, LAT0_DEG + 0.04, 1.0)])
def test_hycom_file_reads_back_to_the_packing_step(tmp_path: Path, lon: float, lat: float, hour: float) -> None:
    """HYCOM: 0-360 longitudes, int16 packing, and the non-CF `tau` variable (which used to make
    the whole file unreadable) is left out."""
    path = write_hycom(tmp_path / "hycom.nc")
    g = GriddedCurrent.from_netcdf(path, depth_m=0.0, time_reference="2026-12-17T00:00:00",
                                   origin_lat_deg=ORIGIN["lat_deg"], origin_lon_deg=ORIGIN["lon_deg"])
    assert g.source["east_variable"] == "water_u"
    want = np.array(velocity(np.array(lon), np.array(lat), hour), dtype=float)
    np.testing.assert_allclose(_at(g, lon, lat, hour), want, atol=PACKING_STEP_M_S / 2 + 1e-9)


def test_cmems_file_reads_back_and_land_is_named_unless_filled(tmp_path: Path) -> None:
    path = write_cmems(tmp_path / "cmems.nc")
    with pytest.raises(Exception, match="NaN"):
        GriddedCurrent.from_netcdf(path, time_reference="2026-12-17T00:00:00")
    g = GriddedCurrent.from_netcdf(path, time_reference="2026-12-17T00:00:00", fill_nan="zero",
                                   origin_lat_deg=ORIGIN["lat_deg"], origin_lon_deg=ORIGIN["lon_deg"])
    lon, lat = LON0_DEG + 0.02, LAT0_DEG + 0.03
    want = np.array(velocity(np.array(lon), np.array(lat), 1.5), dtype=float)
    np.testing.assert_allclose(_at(g, lon, lat, 1.5), want, atol=1e-5)  # float32 values and coordinates


def _mission(path: str, *, start: str, **current: Any) -> dict[str, Any]:
    m = copy.deepcopy(SOURCE_TRANSIT)
    m["start"]["time"] = start
    m["origin"] = dict(ORIGIN)
    m["current"] = {"kind": "gridded", "path": path, "depth_m": 0.0, **current}
    return m


def test_a_mission_outside_the_files_time_span_is_refused_naming_both(tmp_path: Path) -> None:
    write_hycom(tmp_path / "hycom.nc", start_hour=24.0)  # a file starting a day after the mission
    m = parse_mission(_mission("hycom.nc", start="2026-12-17T00:00:00Z"))
    with pytest.raises(MissionValidationError) as err:
        build_ocp(m, data_dir=tmp_path)
    e = err.value.errors[0]
    assert e["field"] == "current.time_coverage"
    assert "[86400, 97200] s" in e["message"] and "[0, 300] s" in e["message"] and "2026-12-17T00:00:00" in e["message"]


def test_a_mission_inside_the_span_plans_and_hold_is_explicit(tmp_path: Path) -> None:
    write_hycom(tmp_path / "hycom.nc", start_hour=0.0, hours=2)  # covers [0, 3600] s
    inside = build_ocp(parse_mission(_mission("hycom.nc", start="2026-12-17T00:10:00Z")), data_dir=tmp_path)
    assert inside.ocp.current is not None
    late = _mission("hycom.nc", start="2026-12-17T00:58:00Z")  # ends 300 s after the file's last hour
    with pytest.raises(MissionValidationError, match="time_coverage"):
        build_ocp(parse_mission(late), data_dir=tmp_path)
    late["current"]["time_coverage"] = "hold"
    held = build_ocp(parse_mission(late), data_dir=tmp_path)
    assert any("held" in n for n in held.notes)


def test_roms_c_grid_rotated_and_at_depth_reads_back(tmp_path: Path) -> None:
    """ROMS: u/v on the faces of a grid turned 30 deg, 4 terrain-following levels: at the domain's
    centre the field is the written east/north current at the mission depth (linear in depth, so
    the column interpolation is exact)."""
    from tests.ocean_products import roms_velocity, write_roms

    path = write_roms(tmp_path / "roms.nc")
    with pytest.raises(Exception, match="ROMS"):
        GriddedCurrent.from_netcdf(path, depth_m=12.0)  # land and the rotated domain's outside are NaN
    with pytest.raises(Exception, match="depth_m"):
        GriddedCurrent.from_netcdf(path, fill_nan="zero")
    g = GriddedCurrent.from_netcdf(path, depth_m=12.0, fill_nan="zero", origin_lat_deg=LAT0_DEG,
                                   origin_lon_deg=LON0_DEG - 360.0)
    a = np.radians(30.0)
    cx, cy = 6.5 * 200.0 * np.cos(a) - 5.5 * 200.0 * np.sin(a), 6.5 * 200.0 * np.sin(a) + 5.5 * 200.0 * np.cos(a)
    got = np.asarray(g.velocity([cx, cy], 3600.0), dtype=float).ravel()
    # within the 1 mm/s step: the cubic spline rings slightly from the zero-filled cells outside the
    # rotated domain (0.14 mm/s measured at the centre, five cells in)
    np.testing.assert_allclose(got, roms_velocity(12.0), atol=PACKING_STEP_M_S)
    deep = GriddedCurrent.from_netcdf(path, depth_m=40.0, fill_nan="zero", origin_lat_deg=LAT0_DEG,
                                      origin_lon_deg=LON0_DEG - 360.0)
    np.testing.assert_allclose(np.asarray(deep.velocity([cx, cy], 0.0), dtype=float).ravel(), roms_velocity(40.0),
                               atol=PACKING_STEP_M_S)


def test_land_far_from_the_mission_is_harmless_near_it_refused(tmp_path: Path) -> None:
    """A file with land (NaN) in one corner: a mission 5 km away plans on the file cut to its
    region; a mission whose region reaches the land is refused under fill_nan: error."""
    write_cmems(tmp_path / "cmems.nc")
    far = _mission("cmems.nc", start="2026-12-17T00:10:00Z")
    far["current"].pop("depth_m")
    built = build_ocp(parse_mission(far), data_dir=tmp_path)
    src = built.ocp.current.source
    full = GriddedCurrent.from_netcdf(tmp_path / "cmems.nc", fill_nan="zero", time_reference="2026-12-17T00:00:00",
                                      origin_lat_deg=ORIGIN["lat_deg"], origin_lon_deg=ORIGIN["lon_deg"])
    assert src["region_m"][0][1] < 2000.0  # the mission's box: its points and a 1 km margin
    assert built.ocp.current.x_range_m[1] < full.x_range_m[1]  # the land column cut off
    near = copy.deepcopy(far)
    near["start"].update({"x_m": 5400.0, "y_m": 6200.0})
    near["geometry"]["goal"].update({"x_m": 5460.0, "y_m": 6230.0})
    with pytest.raises(MissionValidationError, match="NaN"):
        build_ocp(parse_mission(near), data_dir=tmp_path)


def test_a_lat_lon_mission_plans_and_every_export_carries_the_same_positions() -> None:
    """Start and goal in lat/lon, no origin: the planner picks the mean as origin (stated in the
    plan), plans in local metres, and GeoJSON, QGC and IMC give back the positions written."""
    from api import exports
    from api.service import plan_mission

    start, goal = (41.5200, -70.6700), (41.5230, -70.6640)  # lat, lon
    m = copy.deepcopy(SOURCE_TRANSIT)
    m["start"] = {"lat_deg": start[0], "lon_deg": start[1], "heading_deg": 0.0}
    m["geometry"]["goal"] = {"lat_deg": goal[0], "lon_deg": goal[1], "heading_deg": 0.0}
    m["timing"]["duration_s"] = 3600.0
    out = plan_mission(m, data_dir=Path.cwd())
    doc = out.document
    assert doc["status"] == "optimal", doc.get("diagnosis")
    origin = doc["mission"]["origin"]
    assert origin == pytest.approx({"lat_deg": 0.5 * (start[0] + goal[0]), "lon_deg": 0.5 * (start[1] + goal[1])})
    gj = exports.track_geojson(doc)
    line = gj["features"][0]["geometry"]["coordinates"]
    np.testing.assert_allclose(line[0][:2], [start[1], start[0]], atol=1e-9)
    np.testing.assert_allclose(line[-1][:2], [goal[1], goal[0]], atol=1e-7)  # the plan's end: within 1 cm
    qgc = exports.qgc_plan(doc)
    home = qgc["mission"]["plannedHomePosition"]
    items = qgc["mission"]["items"]
    np.testing.assert_allclose(home[:2], start, atol=1e-9)
    np.testing.assert_allclose(items[-1]["params"][4:6], goal, atol=1e-7)
    imc = exports.imc_follow_trajectory(doc)
    np.testing.assert_allclose([np.degrees(imc["lat"]), np.degrees(imc["lon"])], start, atol=1e-9)
    with pytest.raises(MissionValidationError, match="not both"):
        bad = copy.deepcopy(m)
        bad["start"]["x_m"] = 1.0
        parse_mission(bad)


def test_the_mission_schema_offers_lat_lon_for_every_point() -> None:
    """The published JSON Schema (and so OpenAPI) accepts a point as x_m/y_m or lat_deg/lon_deg,
    not both, as the converter does (missions/geo_positions.py)."""
    jsonschema_rs = pytest.importorskip("jsonschema_rs")  # installed with schemathesis (dev)

    from api.service import mission_json_schema

    schema = mission_json_schema(ref_template="#/$defs/{model}")
    v = jsonschema_rs.validator_for(schema)
    m = copy.deepcopy(SOURCE_TRANSIT)
    assert v.is_valid(m)
    m["geometry"]["goal"] = {"lat_deg": 41.523, "lon_deg": -70.664, "heading_deg": 0.0}
    assert v.is_valid(m)
    both = copy.deepcopy(m)
    both["geometry"]["goal"]["x_m"] = 1.0
    assert not v.is_valid(both)
    half = copy.deepcopy(m)
    half["geometry"]["goal"].pop("lon_deg")
    assert not v.is_valid(half)
    for name in ("GoalSpec", "WaypointSpec", "StartSpec"):
        assert {"lat_deg", "lon_deg", "x_m", "y_m"} <= set(schema["$defs"][name]["properties"])
