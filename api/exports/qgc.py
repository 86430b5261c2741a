"""QGroundControl .plan: the track decimated to simple NAV_WAYPOINT items (ArduSub), with a geofence."""

from __future__ import annotations

import heapq
import math
from typing import Any

import numpy as np

from api.exports.common import (
    mission_geometry,
    path_length_m,
    plan_origin,
    plan_properties,
    plan_track,
    to_lonlat,
    wrap_lon,
)
from api.exports.format import ExportFormat
from models.currents.gridded import local_m_to_lonlat
from models.errors import ModelInputError

# QGroundControl plan file (mavlink/qgroundcontrol docs/en/qgc-dev-guide/file_formats/plan.md,
# https://docs.qgroundcontrol.com/.../file_formats/plan.html): fileType "Plan", version 1;
# mission version 2 with firmwareType (MAV_AUTOPILOT), vehicleType (MAV_TYPE), cruiseSpeed,
# hoverSpeed, plannedHomePosition [lat, lon, alt] and items; a SimpleItem is one MAVLink
# MISSION_ITEM: type, autoContinue, command, doJumpId (numbered from 1), frame, params
# [param1..4, x=lat, y=lon, z=alt]; geoFence version 2 {circles, polygons (clockwise)};
# rallyPoints version 2 {points}.
MAV_CMD_NAV_WAYPOINT = 16  # params: hold s, acceptance radius m, pass radius m, yaw deg, lat, lon, alt
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3  # altitude relative to the home position's altitude
MAV_AUTOPILOT_ARDUPILOTMEGA = 3  # ArduPilot (its ArduSub firmware drives submarines)
MAV_TYPE_SUBMARINE = 12


def _segment_deviation(x: np.ndarray, y: np.ndarray, lo: int, hi: int) -> tuple[float, int]:
    """Largest distance (m) of points lo+1..hi-1 from the segment [lo, hi], and its index."""
    px, py = x[lo + 1:hi], y[lo + 1:hi]
    ax, ay, dx, dy = x[lo], y[lo], x[hi] - x[lo], y[hi] - y[lo]
    len2 = dx * dx + dy * dy
    s = np.clip(((px - ax) * dx + (py - ay) * dy) / len2, 0.0, 1.0) if len2 > 0 else np.zeros_like(px)
    d = np.hypot(px - (ax + s * dx), py - (ay + s * dy))
    k = int(np.argmax(d))
    return float(d[k]), lo + 1 + k


def decimate_path(x_m: Any, y_m: Any, *, max_points: int, tolerance_m: float = 0.0) -> tuple[list[int], float]:
    """Indices of at most ``max_points`` samples of a polyline that keep its shape, and the
    largest distance (m) of any sample from the decimated polyline.

    Ramer-Douglas-Peucker, refined greedily: start from the two end points and, while the
    budget allows, insert the sample farthest from the current polyline (distance to its
    segment, not to the infinite line), stopping once every sample is within
    ``tolerance_m``. That keeps the points where the track turns most (its "corners") and
    searches the tolerance that fits the budget by refinement rather than by bisection over
    tolerances. An insertion can occasionally raise the largest deviation, so the prefix of
    insertions with the smallest deviation is returned: the deviation is then
    non-increasing in ``max_points``, and <= ``tolerance_m`` when the budget did not bind.
    The end points are always kept. Cost: O(n) per insertion (vectorised), fine for 1e4
    samples.
    """
    x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    n = x.size
    if not (isinstance(max_points, int) and max_points >= 2):
        raise ModelInputError("max_waypoints", max_points, "must be an integer >= 2 (the start and the goal)")
    if not (math.isfinite(tolerance_m) and tolerance_m >= 0):
        raise ModelInputError("tolerance_m", tolerance_m, "must be a finite number >= 0 m")
    if n < 2 or y.size != n:
        raise ModelInputError("path", (n, y.size), "must be two equally long series of at least 2 points")
    keep = {0, n - 1}
    heap: list[tuple[float, int, int, int]] = []

    def push(lo: int, hi: int) -> None:
        if hi - lo >= 2:
            d, k = _segment_deviation(x, y, lo, hi)
            heapq.heappush(heap, (-d, lo, hi, k))

    def deviation() -> float:  # every unsplit segment is in the heap: its top is the largest deviation
        return -heap[0][0] if heap else 0.0

    push(0, n - 1)
    inserted: list[int] = []
    deviations = [deviation()]  # deviations[m]: after the first m insertions
    while heap and len(keep) + len(inserted) < max_points and deviations[-1] > tolerance_m:
        _, lo, hi, k = heapq.heappop(heap)
        inserted.append(k)
        push(lo, k)
        push(k, hi)
        deviations.append(deviation())
    # An insertion can raise the largest deviation (a sample nearer the old chord than the
    # two new ones); keep the best prefix, so more budget never follows the path worse.
    m = int(np.argmin(deviations))
    return sorted(keep.union(inserted[:m])), deviations[m]


# -- QGroundControl ----------------------------------------------------------------------------------
def qgc_plan(doc: dict[str, Any], *, max_waypoints: int = 100, tolerance_m: float = 0.5,
             acceptance_radius_m: float = 2.0, firmware_type: int = MAV_AUTOPILOT_ARDUPILOTMEGA,
             vehicle_type: int = MAV_TYPE_SUBMARINE) -> dict[str, Any]:
    """A QGroundControl .plan: the track as at most ``max_waypoints`` NAV_WAYPOINT items.

    Waypoints: the samples :func:`decimate_path` keeps (first = start, last = goal), so the
    waypoint polyline stays within the reported ``tidepath.decimation.deviation_m`` of every
    trajectory sample; that is at most ``tolerance_m`` unless the waypoint budget binds,
    in which case it is the smallest deviation this greedy RDP reaches with
    ``max_waypoints`` points.

    Each item: command 16 (MAV_CMD_NAV_WAYPOINT), frame 3 (MAV_FRAME_GLOBAL_RELATIVE_ALT:
    altitude relative to home, and home is on the surface above the start), params
    [hold 0 s, acceptance radius, pass radius 0 m, yaw null (NaN: the autopilot chooses),
    lat deg, lon deg, alt m], with alt = z_m (negative below the surface, the way ArduSub
    reads depth from relative altitudes) or 0 when the plan states no depth; a plan with a
    depth state (abe_3d) gives each waypoint its planned z = -depth, and its waypoints keep
    the corners of the depth profile as well as those of the horizontal track (the union of
    both decimations, each with half of ``max_waypoints``). ``doJumpId``
    numbers items from 1. ``cruiseSpeed`` and ``hoverSpeed``: the mean speed over ground.

    The plan's time law (when to be where) does not survive: QGC waypoints carry no
    times. Keep-out zones and an operating area in ``doc["mission"]`` become geofence
    exclusion circles/polygons and an inclusion polygon (polygons clockwise, as QGC
    wants). Requires an ``origin``: without one there is no latitude and longitude to
    write, and a ModelInputError says so.
    """
    track = plan_track(doc)
    origin = plan_origin(doc)
    if origin is None:
        raise ModelInputError("origin", None, "is required for a QGroundControl plan: waypoints need latitude and "
                                              "longitude; give the mission an origin (lat_deg, lon_deg)")
    if not (math.isfinite(acceptance_radius_m) and acceptance_radius_m > 0):
        raise ModelInputError("acceptance_radius_m", acceptance_radius_m, "must be > 0 m")
    z_series = track.z_series_m()
    depth_deviation_m = None
    budget = max_waypoints if track.z_points_m is None else max(2, max_waypoints // 2)
    idx, deviation_m = decimate_path(track.x_east_m, track.y_north_m, max_points=budget, tolerance_m=tolerance_m)
    if track.z_points_m is not None:
        # a plan with a depth state: keep the depth profile's corners too (RDP on the profile z
        # against the distance along the track), half the budget each, so the union fits it
        along = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(track.x_east_m), np.diff(track.y_north_m)))])
        idx_z, depth_deviation_m = decimate_path(along, track.z_points_m, max_points=budget, tolerance_m=tolerance_m)
        idx = sorted(set(idx) | set(idx_z))
    lon, lat = to_lonlat(track, origin)
    alt_m = z_series if z_series is not None else np.zeros(track.t_s.size)
    items = [{
        "type": "SimpleItem",
        "autoContinue": True,
        "command": MAV_CMD_NAV_WAYPOINT,
        "doJumpId": j + 1,
        "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "params": [0.0, float(acceptance_radius_m), 0.0, None, float(lat[i]), float(lon[i]), float(alt_m[i])],
    } for j, i in enumerate(idx)]
    duration_s = float(track.t_s[-1] - track.t_s[0])
    speed_m_s = path_length_m(track) / duration_s if duration_s > 0 else 0.0
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "version": 2,
            "firmwareType": int(firmware_type),
            "vehicleType": int(vehicle_type),
            "cruiseSpeed": speed_m_s,
            "hoverSpeed": speed_m_s,
            "plannedHomePosition": [float(lat[0]), float(lon[0]), 0.0],
            "items": items,
        },
        "geoFence": _qgc_geofence(doc, origin),
        "rallyPoints": {"version": 2, "points": []},
        "tidepath": {
            **plan_properties(doc),
            "decimation": {
                "method": "Ramer-Douglas-Peucker, farthest sample first, within a waypoint budget",
                "deviation_m": deviation_m,
                "tolerance_m": float(tolerance_m),
                "max_waypoints": max_waypoints,
                "samples": int(track.t_s.size),
                "waypoints": len(idx),
                "sample_indices": idx,
            },
            "altitude": "frame 3, relative to home on the surface: alt = z_m (negative below the surface)"
            + ("; per waypoint its planned z = -depth" if track.z_points_m is not None else ""),
            **({"depth_profile_deviation_m": depth_deviation_m} if depth_deviation_m is not None else {}),
        },
    }


def _qgc_geofence(doc: dict[str, Any], origin: tuple[float, float]) -> dict[str, Any]:
    geo = mission_geometry(doc)
    lat0, lon0 = origin

    def latlon(points: list[tuple[float, float]]) -> list[list[float]]:
        xs, ys = np.array([p[0] for p in points]), np.array([p[1] for p in points])
        lon, lat = local_m_to_lonlat(xs, ys, origin_lon_deg=lon0, origin_lat_deg=lat0)
        lon = wrap_lon(lon)
        return [[float(a), float(b)] for a, b in zip(np.atleast_1d(lat), np.atleast_1d(lon), strict=True)]

    circles = [{"version": 1, "inclusion": False,
                "circle": {"center": latlon([c])[0], "radius": r}} for c, r in geo.keep_out_circles]
    polygons = [{"version": 1, "inclusion": False, "polygon": latlon(_clockwise(p))}
                for p in geo.keep_out_polygons]
    if geo.operating_area is not None:
        polygons.append({"version": 1, "inclusion": True, "polygon": latlon(_clockwise(geo.operating_area))})
    return {"version": 2, "circles": circles, "polygons": polygons}


def _clockwise(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The polygon's vertices in clockwise order (east/north; QGC wants a clockwise winding)."""
    p = np.asarray(points, dtype=float)
    area2 = float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
    return list(reversed(points)) if area2 > 0 else list(points)


# -- mission geometry (shared with the plot) -------------------------------------------------------


def _render(doc: dict[str, Any], current_field: Any = None) -> dict[str, Any]:
    return qgc_plan(doc)


FORMAT = ExportFormat("qgc", "mission.plan", "application/json", _render, needs_origin=True, order=50)
