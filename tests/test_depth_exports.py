"""Exports and the plot of a plan with a depth state (docs/depth.md §1): the real depth per point
as IMC z offsets, QGC altitudes and GeoJSON z, and the depth profile panel."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from api.exports import imc_follow_trajectory, qgc_plan, track_geojson
from api.exports.common import plan_track
from api.plot import depth_profile, plan_figure
from models.currents.gridded import lonlat_to_local_m

ORIGIN = {"lat_deg": 41.185, "lon_deg": -8.705}


def _doc(**top: Any) -> dict[str, Any]:
    """A plan document of a vehicle with a depth state: 300 m east while climbing a 20 m ramp."""
    t = np.linspace(0.0, 600.0, 121)
    x = 0.5 * t
    depth = 80.0 - 20.0 * np.clip((x - 100.0) / 100.0, 0.0, 1.0)  # flat, a ramp up, flat
    n = t.size
    doc: dict[str, Any] = {
        "schema": "tidepath.plan/1", "vehicle": "abe_3d_M316", "status": "optimal", "success": True,
        "energy_J": {"total": 10.0}, "origin": dict(ORIGIN), "z_m": -80.0,
        "trajectory": {"t_s": t.tolist(), "states": {"x_m": x.tolist(), "y_m": [0.0] * n, "depth_m": depth.tolist()},
                       "controls": {"V_vert_fwd_V": [0.1] * n}, "outputs": {}, "power_W": [140.0] * n,
                       "power_breakdown_W": {"total": [140.0] * n, "propulsion": [5.6] * n,
                                             "actuators": [0.0] * n, "hotel": [134.4] * n}},
        "mission": {"limits": {"depth": {"band_m": [50.0, 90.0]}}},
    }
    doc.update(top)
    return doc


def test_track_reads_the_depth_per_point_as_z_up() -> None:
    doc = _doc()
    track = plan_track(doc)
    np.testing.assert_allclose(track.z_points_m, -np.asarray(doc["trajectory"]["states"]["depth_m"]))
    assert track.z_series_m()[0] == -80.0 and track.z_series_m()[-1] == -60.0


def test_geojson_z_is_minus_the_planned_depth_per_position() -> None:
    doc = _doc()
    g = track_geojson(doc)
    coords = np.asarray(g["features"][0]["geometry"]["coordinates"])
    assert coords.shape[1] == 3
    np.testing.assert_allclose(coords[:, 2], -np.asarray(doc["trajectory"]["states"]["depth_m"]))
    x, _ = lonlat_to_local_m(coords[:, 0], coords[:, 1], origin_lon_deg=ORIGIN["lon_deg"],
                             origin_lat_deg=ORIGIN["lat_deg"])
    np.testing.assert_allclose(x, doc["trajectory"]["states"]["x_m"], atol=1e-3)


def test_imc_z_is_the_start_depth_and_each_point_its_down_offset() -> None:
    doc = _doc()
    m = imc_follow_trajectory(doc)
    depth = np.asarray(doc["trajectory"]["states"]["depth_m"])
    assert m["z"] == pytest.approx(80.0) and m["z_units"] == "DEPTH"
    down = np.array([p["z"] for p in m["points"]])
    np.testing.assert_allclose(m["z"] + down, depth)  # NED: down positive, from the first point
    assert down[-1] == pytest.approx(-20.0)  # 20 m shallower at the end


def test_qgc_altitude_per_waypoint_keeps_the_depth_profile() -> None:
    doc = _doc()
    plan = qgc_plan(doc, max_waypoints=10, tolerance_m=0.05)
    items = plan["mission"]["items"]
    idx = plan["tidepath"]["decimation"]["sample_indices"]
    assert len(items) <= 10
    depth = np.asarray(doc["trajectory"]["states"]["depth_m"])
    alt = np.array([it["params"][6] for it in items])
    np.testing.assert_allclose(alt, -depth[idx])  # relative altitude = z = -depth (ArduSub convention)
    # the ramp's two corners are waypoints, so the waypoints' depth profile follows the plan's
    x = np.asarray(doc["trajectory"]["states"]["x_m"])
    between = np.interp(x, x[idx], depth[idx])
    assert np.max(np.abs(between - depth)) <= plan["tidepath"]["depth_profile_deviation_m"] + 1e-9 <= 0.05 + 1e-9


def test_planar_plans_keep_their_constant_z() -> None:
    doc = _doc()
    del doc["trajectory"]["states"]["depth_m"]
    assert plan_track(doc).z_points_m is None
    g = track_geojson(doc)
    assert {c[2] for c in g["features"][0]["geometry"]["coordinates"]} == {-80.0}
    assert all(p["z"] == 0.0 for p in imc_follow_trajectory(doc)["points"])


def test_plot_has_a_depth_profile_panel_with_the_seabed_when_given() -> None:
    doc = _doc()
    fig = plan_figure(doc)
    titles = [a.get_title() for a in fig.axes]
    assert "depth profile" in titles
    ax = fig.axes[titles.index("depth profile")]
    y = ax.lines[0].get_ydata()
    np.testing.assert_allclose(y, doc["trajectory"]["states"]["depth_m"])
    assert ax.yaxis_inverted()  # depth drawn downwards
    n = len(doc["trajectory"]["t_s"])
    seabed = (np.asarray(doc["trajectory"]["states"]["depth_m"]) + 20.0).tolist()
    doc["altitude"] = {"band_m": [18.0, 22.0], "seabed_depth_m": seabed}
    prof = depth_profile(doc)
    np.testing.assert_allclose(prof["altitude_m"], np.full(n, 20.0))
    titles = [a.get_title() for a in plan_figure(doc).axes]
    assert "depth profile over the seabed" in titles
