"""Exports of a plan document: GeoJSON, IMC FollowTrajectory, QGroundControl .plan and CSV.

Numbers, not shapes: the GeoJSON converts back to the plan's metres to 1 mm, IMC swaps
east/north into north/east/down, QGC keeps the decimated path within its stated
tolerance, and the CSV matches the planner's own trajectory.csv.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import math
from datetime import UTC, datetime, timedelta
from typing import Any

import numpy as np
import pytest

from api.exports import (
    GEOJSON_WGS84_COORDINATES,
    cumulative_energy_J,
    decimate_path,
    formats,
    imc_follow_trajectory,
    qgc_plan,
    track_geojson,
    trajectory_csv,
)
from api.exports.qgc import MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT
from api.service.documents import plan_document
from models.currents.gridded import local_m_to_lonlat, lonlat_to_local_m
from models.errors import ModelInputError
from optimizer.planner import Planner
from optimizer.reference_problems import source_muv_problem

ORIGIN = {"lat_deg": 41.185, "lon_deg": -8.705}  # off Porto (LSTS's home waters)


@pytest.fixture(scope="module")
def planned() -> tuple[Any, dict[str, Any]]:
    """The source mUV transit, planned once: (result, plan.json as the API stores it)."""
    ocp = source_muv_problem()
    result = Planner().plan(ocp)
    assert result.success
    doc = plan_document(result, ocp, problem="t", method="collocation")
    return result, json.loads(json.dumps(doc, allow_nan=False))  # exactly what a stored plan reads back as


@pytest.fixture()
def doc(planned: tuple[Any, dict[str, Any]]) -> dict[str, Any]:
    """A fresh copy of the planned document with an origin, a depth and an id."""
    d = copy.deepcopy(planned[1])
    d.update(origin=dict(ORIGIN), z_m=-5.0, plan_id="p-1")
    return d


def synthetic(x_m: list[float], y_m: list[float] | None, t_s: list[float], **top: Any) -> dict[str, Any]:
    """A minimal plan document with the given track (states only as given)."""
    states: dict[str, list[float]] = {"x_m": x_m}
    if y_m is not None:
        states["y_m"] = y_m
    n = len(t_s)
    doc: dict[str, Any] = {
        "schema": "tidepath.plan/1", "vehicle": "point", "status": "optimal", "success": True,
        "energy_J": {"total": 10.0},
        "trajectory": {"t_s": t_s, "states": states, "controls": {}, "outputs": {},
                       "power_W": [1.0] * n,
                       "power_breakdown_W": {"total": [1.0] * n, "propulsion": [0.5] * n,
                                             "actuators": [0.0] * n, "hotel": [0.5] * n}},
    }
    doc.update(top)
    return doc


def xy(doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    s = doc["trajectory"]["states"]
    return np.array(s["x_m"]), np.array(s["y_m"])


def bend(doc: dict[str, Any]) -> None:
    """Make the almost straight mUV transit an S (1.5 periods of 12 m), so decimation has work to do."""
    x, y = xy(doc)
    doc["trajectory"]["states"]["y_m"] = (y + 12.0 * np.sin(3 * np.pi * x / 60.0)).tolist()


def polyline_distance_m(px: np.ndarray, py: np.ndarray, vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """Distance of each point (px, py) to the polyline through (vx, vy)."""
    best = np.full(px.shape, np.inf)
    for i in range(len(vx) - 1):
        ax, ay, dx, dy = vx[i], vy[i], vx[i + 1] - vx[i], vy[i + 1] - vy[i]
        len2 = dx * dx + dy * dy
        s = np.clip(((px - ax) * dx + (py - ay) * dy) / len2, 0, 1) if len2 > 0 else 0.0
        best = np.minimum(best, np.hypot(px - ax - s * dx, py - ay - s * dy))
    return best


# -- GeoJSON ---------------------------------------------------------------------------------------
def test_geojson_round_trip_to_the_plan_within_a_millimetre(doc: dict[str, Any]) -> None:
    g = track_geojson(doc)
    assert g["type"] == "FeatureCollection" and len(g["features"]) == 1
    feat = g["features"][0]
    assert feat["geometry"]["type"] == "LineString"
    coords = np.array(feat["geometry"]["coordinates"])
    x, y = xy(doc)
    t = np.array(doc["trajectory"]["t_s"])
    assert coords.shape == (t.size, 3)  # lon, lat, z: as many positions as times
    assert feat["properties"]["times_s"] == doc["trajectory"]["t_s"]
    bx, by = lonlat_to_local_m(coords[:, 0], coords[:, 1],
                               origin_lon_deg=ORIGIN["lon_deg"], origin_lat_deg=ORIGIN["lat_deg"])
    assert np.max(np.hypot(bx - x, by - y)) < 1e-3
    assert np.all(coords[:, 2] == -5.0)
    # the ends are the source problem's start (0, 0) m and goal (60, 30) m
    assert math.hypot(bx[0] - 0.0, by[0] - 0.0) < 1e-3 and math.hypot(bx[-1] - 60.0, by[-1] - 30.0) < 1e-3
    # the origin is where the frame's (0, 0) is; 30 m north is 30 / 111 km of latitude
    assert coords[0, :2] == pytest.approx([ORIGIN["lon_deg"], ORIGIN["lat_deg"]], abs=1e-12)
    assert coords[-1, 1] - ORIGIN["lat_deg"] == pytest.approx(30.0 / 111_000.0, rel=2e-3)
    p = feat["properties"]
    assert p["coordinates_are"] == GEOJSON_WGS84_COORDINATES
    assert p["status"] == "optimal" and p["vehicle"] == "muv" and feat["id"] == "p-1"
    assert p["energy_J"] == doc["energy_J"]["total"] and p["energy_Wh"] == pytest.approx(p["energy_J"] / 3600)
    json.dumps(g, allow_nan=False)  # strict JSON


def test_geojson_start_time_gives_per_point_iso_times(doc: dict[str, Any]) -> None:
    doc["start_time"] = "2025-06-01T12:00:00Z"
    p = track_geojson(doc)["features"][0]["properties"]
    t0 = datetime(2025, 6, 1, 12, tzinfo=UTC)
    assert datetime.fromisoformat(p["start_time"]) == t0
    assert len(p["coordTimes"]) == len(p["times_s"])
    got = [(datetime.fromisoformat(s) - t0).total_seconds() for s in p["coordTimes"]]
    assert got == pytest.approx(p["times_s"], abs=1e-6)
    doc["start_time"] = "noon"
    with pytest.raises(ModelInputError, match="start_time"):
        track_geojson(doc)


def test_geojson_without_origin_is_refused_naming_the_origin(planned: tuple[Any, dict[str, Any]]) -> None:
    """GeoJSON positions are lon/lat: a plan in local metres only is never written as if they were."""
    doc = copy.deepcopy(planned[1])  # no origin, no depth
    with pytest.raises(ModelInputError, match="WGS-84 longitude/latitude") as err:
        track_geojson(doc)
    assert err.value.field == "origin"
    assert not formats()["geojson"].applies(doc) and formats()["csv"].applies(doc)


def test_geojson_of_a_surge_only_track_lies_on_the_x_axis() -> None:
    doc = synthetic([0.0, 5.0, 12.0], None, [0.0, 10.0, 20.0], origin=dict(ORIGIN))
    coords = np.array(track_geojson(doc)["features"][0]["geometry"]["coordinates"])
    bx, by = lonlat_to_local_m(coords[:, 0], coords[:, 1],
                               origin_lon_deg=ORIGIN["lon_deg"], origin_lat_deg=ORIGIN["lat_deg"])
    assert bx == pytest.approx([0.0, 5.0, 12.0], abs=1e-6) and by == pytest.approx([0, 0, 0], abs=1e-9)


# -- IMC --------------------------------------------------------------------------------------------
def test_imc_east_displacement_is_positive_y_and_north_is_positive_x() -> None:
    east = imc_follow_trajectory(synthetic([0.0, 10.0, 25.0], [0.0, 0.0, 0.0], [100.0, 110.0, 130.0],
                                           origin=dict(ORIGIN), z_m=-7.5))
    pts = east["points"]
    assert [p["x"] for p in pts] == [0.0, 0.0, 0.0]
    assert [p["y"] for p in pts] == [0.0, 10.0, 25.0]
    assert [p["t"] for p in pts] == [0.0, 10.0, 30.0]  # offsets from the first point: t_s - t0
    assert east["z"] == 7.5 and east["z_units"] == "DEPTH"  # depth, positive down
    assert all(p["z"] == 0.0 for p in pts)  # down offsets from the maneuver's z: constant depth
    assert east["lat"] == pytest.approx(math.radians(ORIGIN["lat_deg"]), abs=1e-15)  # radians
    assert east["lon"] == pytest.approx(math.radians(ORIGIN["lon_deg"]), abs=1e-15)
    assert east["speed"] == pytest.approx(25.0 / 30.0) and east["speed_units"] == "METERS_PS"
    assert east["timeout"] == 45 and east["abbrev"] == "FollowTrajectory" and east["mgid"] == 463
    north = imc_follow_trajectory(synthetic([3.0, 3.0], [4.0, 9.0], [0.0, 5.0], origin=dict(ORIGIN)))
    assert [(p["x"], p["y"]) for p in north["points"]] == [(0.0, 0.0), (5.0, 0.0)]
    assert north["z_units"] == "NONE" and north["z"] == 0.0
    # the reference point is the first trajectory point, (3, 4) m from the origin
    lon, lat = local_m_to_lonlat(3.0, 4.0, origin_lon_deg=ORIGIN["lon_deg"], origin_lat_deg=ORIGIN["lat_deg"])
    assert (north["lat"], north["lon"]) == pytest.approx((math.radians(lat), math.radians(lon)), abs=1e-15)


def test_imc_of_the_planned_transit(doc: dict[str, Any]) -> None:
    m = imc_follow_trajectory(doc)
    x, y = xy(doc)
    t = np.array(doc["trajectory"]["t_s"])
    pts = m["points"]
    assert len(pts) == t.size
    assert np.array([p["x"] for p in pts]) == pytest.approx(y - y[0], abs=1e-12)  # north
    assert np.array([p["y"] for p in pts]) == pytest.approx(x - x[0], abs=1e-12)  # east
    assert np.array([p["t"] for p in pts]) == pytest.approx(t - t[0], abs=1e-12)
    assert pts[-1]["x"] == pytest.approx(30.0, abs=1e-6) and pts[-1]["y"] == pytest.approx(60.0, abs=1e-6)
    assert m["z"] == 5.0
    json.dumps(m, allow_nan=False)


def test_qgc_needs_an_origin_and_imc_says_its_lat_lon_are_unknown(planned: tuple[Any, dict[str, Any]]) -> None:
    doc = copy.deepcopy(planned[1])
    with pytest.raises(ModelInputError, match="origin") as err:
        qgc_plan(doc)
    assert err.value.field == "origin" and "required" in str(err.value)
    m = imc_follow_trajectory(doc)  # the offsets are still the plan's; only the anchor is unknown
    assert m["lat"] is None and m["lon"] is None and "no geographic origin" in m["tidepath"]["note"]
    x, _ = xy(doc)
    assert [p["y"] for p in m["points"]] == (x - x[0]).tolist()
    json.dumps(m, allow_nan=False)


# -- QGroundControl -----------------------------------------------------------------------------------
def test_qgc_plan_layout_and_end_points(doc: dict[str, Any]) -> None:
    plan = qgc_plan(doc)
    assert (plan["fileType"], plan["version"], plan["groundStation"]) == ("Plan", 1, "QGroundControl")
    mission = plan["mission"]
    items = mission["items"]
    assert 2 <= len(items) <= 100
    x, y = xy(doc)
    lon, lat = local_m_to_lonlat(x, y, origin_lon_deg=ORIGIN["lon_deg"], origin_lat_deg=ORIGIN["lat_deg"])
    for j, it in enumerate(items):
        assert it["type"] == "SimpleItem" and it["command"] == MAV_CMD_NAV_WAYPOINT == 16
        assert it["frame"] == MAV_FRAME_GLOBAL_RELATIVE_ALT == 3 and it["autoContinue"] is True
        assert it["doJumpId"] == j + 1 and len(it["params"]) == 7
        assert it["params"][6] == -5.0  # altitude relative to the surface: the depth as z
    assert items[0]["params"][4:6] == [lat[0], lon[0]]  # lat at index 4, lon at 5: start
    assert items[-1]["params"][4:6] == [lat[-1], lon[-1]]  # goal
    assert mission["plannedHomePosition"] == [lat[0], lon[0], 0.0]
    assert mission["vehicleType"] == 12 and mission["cruiseSpeed"] > 0
    assert plan["geoFence"]["version"] == 2 and plan["rallyPoints"] == {"version": 2, "points": []}
    json.dumps(plan, allow_nan=False)


@pytest.mark.parametrize("max_waypoints", [2, 3, 5, 10, 40])
def test_qgc_decimation_stays_within_its_stated_tolerance(doc: dict[str, Any], max_waypoints: int) -> None:
    bend(doc)
    plan = qgc_plan(doc, max_waypoints=max_waypoints, tolerance_m=0.01)
    dec = plan["tidepath"]["decimation"]
    items = plan["mission"]["items"]
    assert len(items) <= max_waypoints and dec["waypoints"] == len(items)
    wlat = np.array([it["params"][4] for it in items])
    wlon = np.array([it["params"][5] for it in items])
    wx, wy = lonlat_to_local_m(wlon, wlat, origin_lon_deg=ORIGIN["lon_deg"], origin_lat_deg=ORIGIN["lat_deg"])
    px, py = xy(doc)
    dist = polyline_distance_m(px, py, wx, wy)
    assert dist.max() <= dec["deviation_m"] + 1e-6
    assert dist.max() == pytest.approx(dec["deviation_m"], abs=1e-6)  # the stated tolerance is the real one
    assert dec["deviation_m"] < {2: 12.0, 3: 12.0, 5: 4.0, 10: 1.5, 40: 0.1}[max_waypoints]


def test_more_waypoints_never_follow_the_path_worse(doc: dict[str, Any]) -> None:
    bend(doc)
    dev = [qgc_plan(doc, max_waypoints=k, tolerance_m=0.0)["tidepath"]["decimation"]["deviation_m"]
           for k in range(2, 60)]
    assert all(b <= a for a, b in zip(dev, dev[1:], strict=False)) and dev[-1] < 0.05
    # the default 0.5 m tolerance ends the refinement early, well inside the 100-point budget
    dec = qgc_plan(doc)["tidepath"]["decimation"]
    assert dec["deviation_m"] <= 0.5 and dec["waypoints"] < 30


def test_decimation_keeps_the_corner_and_drops_collinear_points() -> None:
    # An L: 0..10 m east, then 0..10 m north, 1 m apart, plus noise well under the tolerance
    x = np.r_[np.arange(0.0, 11.0), np.full(10, 10.0)]
    y = np.r_[np.zeros(11), np.arange(1.0, 11.0)]
    y[3] += 0.01
    idx, dev = decimate_path(x, y, max_points=100, tolerance_m=0.05)
    assert idx == [0, 10, 20] and dev == pytest.approx(0.01)
    idx, dev = decimate_path(x, y, max_points=2)
    assert idx == [0, 20] and dev == pytest.approx(10 / math.sqrt(2))
    with pytest.raises(ModelInputError, match="max_waypoints"):
        decimate_path(x, y, max_points=1)


def test_qgc_geofence_from_mission_keep_outs(doc: dict[str, Any]) -> None:
    # the mission schema's shapes (missions/schema.py LimitsSpec), as model_dump(mode="json") writes them
    doc["mission"] = {"limits": {
        "keep_out": [{"circle": {"center_m": [30.0, 25.0], "radius_m": 5.0}, "polygon": None},
                     {"circle": None, "polygon": [[40.0, 0.0], [50.0, 0.0], [45.0, 8.0]]}],
        "operating_area": {"polygon": [[-10, -10], [80, -10], [80, 50], [-10, 50]], "margin_m": 0.0}}}
    fence = qgc_plan(doc)["geoFence"]
    (circle,) = fence["circles"]
    assert circle["inclusion"] is False and circle["circle"]["radius"] == 5.0
    cx, cy = lonlat_to_local_m(circle["circle"]["center"][1], circle["circle"]["center"][0],
                               origin_lon_deg=ORIGIN["lon_deg"], origin_lat_deg=ORIGIN["lat_deg"])
    assert (float(cx), float(cy)) == pytest.approx((30.0, 25.0), abs=1e-6)
    tri, area = fence["polygons"]
    assert tri["inclusion"] is False and area["inclusion"] is True
    for poly in (tri, area):  # clockwise, as QGC wants: negative shoelace area in (lon, lat)
        p = np.array(poly["polygon"])[:, ::-1]
        assert np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]) < 0
    doc["mission"] = {"limits": {"keep_out": [{"circle": {"radius_m": -1.0, "center_m": [0, 0]}}]}}
    with pytest.raises(ModelInputError, match=r"mission\.limits\.keep_out\[0\]\.circle\.radius_m"):
        qgc_plan(doc)
    # the OCP's own flat shapes (KeepOutCircle / KeepOutPolygon fields) read the same
    doc["mission"] = {"keep_out": [{"center_m": [30.0, 25.0], "radius_m": 5.0},
                                   {"vertices_m": [[40.0, 0.0], [50.0, 0.0], [45.0, 8.0]]}]}
    fence = qgc_plan(doc)["geoFence"]
    assert len(fence["circles"]) == 1 and len(fence["polygons"]) == 1


# -- CSV ---------------------------------------------------------------------------------------------
def test_csv_matches_the_planners_trajectory_csv(planned: tuple[Any, dict[str, Any]], tmp_path: Any) -> None:
    result, doc = planned
    text = trajectory_csv(doc)
    rows = list(csv.reader(io.StringIO(text)))
    names, data = result.trajectory.csv_columns()
    assert rows[0] == names
    got = np.array(rows[1:], dtype=float)
    assert got.shape == data.shape
    e = names.index("energy_J")
    other = [i for i in range(len(names)) if i != e]
    np.testing.assert_allclose(got[:, other], data[:, other], rtol=1e-9, atol=1e-300)
    # character for character what Trajectory.write_csv writes, except the energy column
    result.trajectory.write_csv(tmp_path / "trajectory.csv")
    with open(tmp_path / "trajectory.csv", newline="", encoding="utf-8") as fh:
        ref = list(csv.reader(fh))
    assert [[r[i] for i in other] for r in rows] == [[r[i] for i in other] for r in ref]
    # energy: plan.json carries the planner's cumulative series, so the column is exact
    np.testing.assert_allclose(got[:, e], data[:, e], rtol=1e-9, atol=1e-9)
    t, p = np.array(doc["trajectory"]["t_s"]), np.array(doc["trajectory"]["power_W"])
    trap = np.r_[0.0, np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))]
    assert np.max(np.abs(got[:, e] - trap)) < 1e-3 * doc["energy_J"]["total"]


def test_csv_uses_a_cumulative_energy_series_when_the_document_has_one() -> None:
    doc = synthetic([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], [0.0, 1.0, 2.0])
    doc["trajectory"]["energy_cumulative_J"] = {"total": [0.0, 0.9, 2.1]}
    assert cumulative_energy_J(doc).tolist() == [0.0, 0.9, 2.1]
    rows = list(csv.reader(io.StringIO(trajectory_csv(doc))))
    assert rows[0] == ["t_s", "x_m", "y_m", "power_total_W", "power_propulsion_W", "power_actuators_W",
                       "power_hotel_W", "energy_J"]
    assert [float(r[-1]) for r in rows[1:]] == [0.0, 0.9, 2.1]


# -- documents without a usable trajectory -----------------------------------------------------------
def test_exports_of_an_infeasible_plan_say_there_is_no_trajectory() -> None:
    doc = {"schema": "tidepath.plan/1", "status": "infeasible", "success": False, "origin": dict(ORIGIN)}
    for export in (track_geojson, imc_follow_trajectory, qgc_plan, trajectory_csv):
        with pytest.raises(ModelInputError, match="'infeasible' and it has no trajectory") as err:
            export(doc)
        assert err.value.field == "trajectory"


def test_bad_tracks_are_named() -> None:
    with pytest.raises(ModelInputError, match=r"trajectory\.states\.x_m\[1\]"):
        track_geojson(synthetic([0.0, None, 2.0], [0.0, 0.0, 0.0], [0.0, 1.0, 2.0]))  # type: ignore[list-item]
    with pytest.raises(ModelInputError, match=r"trajectory\.t_s\[2\]"):
        track_geojson(synthetic([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], [0.0, 2.0, 1.0]))
    with pytest.raises(ModelInputError, match="has no position"):
        doc = synthetic([0.0, 1.0], None, [0.0, 1.0])
        doc["trajectory"]["states"] = {"u_m_s": [0.0, 1.0]}
        track_geojson(doc)
    with pytest.raises(ModelInputError, match=r"origin\.lat_deg"):
        track_geojson(synthetic([0.0, 1.0], [0.0, 0.0], [0.0, 1.0], origin={"lat_deg": 95.0, "lon_deg": 0.0}))
    with pytest.raises(ModelInputError, match=r"y_m.*one per time"):
        track_geojson(synthetic([0.0, 1.0], [0.0], [0.0, 1.0]))


def test_start_time_without_zone_is_utc() -> None:
    doc = synthetic([0.0, 1.0], [0.0, 0.0], [0.0, 90.0], mission={"start": {"time": "2025-01-01T00:00:00"}},
                    origin=dict(ORIGIN))
    p = track_geojson(doc)["features"][0]["properties"]
    assert datetime.fromisoformat(p["coordTimes"][1]) == datetime(2025, 1, 1, tzinfo=UTC) + timedelta(seconds=90)


def test_longitudes_are_wrapped_and_ids_are_strings_or_absent() -> None:
    doc = synthetic([0.0, 1000.0], [0.0, 0.0], [0.0, 100.0], origin={"lat_deg": 0.0, "lon_deg": 179.995})
    g = track_geojson(doc)
    lon = [c[0] for c in g["features"][0]["geometry"]["coordinates"]]
    assert lon[0] == pytest.approx(179.995) and -180.0 <= lon[1] < -179.99  # 1 km east crosses 180
    assert "id" not in g["features"][0]
    assert -math.pi <= imc_follow_trajectory(doc)["lon"] <= math.pi
