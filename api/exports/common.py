"""Reading a plan document for the exports: the track, the origin, the mission's shapes, energy.

Frames. The document's positions are in the local plan frame: x east, y north (m), z up
(``z_m`` is a constant depth as z, negative below the surface). A document may carry a
geographic ``origin`` {"lat_deg", "lon_deg"} (WGS-84) of that frame; the local frame is then
the equirectangular projection about it, the same one gridded currents use
(:func:`models.currents.gridded.local_m_to_lonlat`), so a track and the current data it was
planned in line up exactly. Each export converts to its own frame and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from models.currents.gridded import local_m_to_lonlat
from models.errors import ModelInputError


# -- reading the document --------------------------------------------------------------------
@dataclass(frozen=True)
class Track:
    """The positions of a plan: times ``t_s`` (N,), local ``x_east_m`` and ``y_north_m`` (N,).

    ``z_m`` is the plan's constant depth as z (m, up positive, so negative below the
    surface) or None when the document does not say.
    """

    t_s: np.ndarray
    x_east_m: np.ndarray
    y_north_m: np.ndarray
    z_m: float | None
    z_points_m: np.ndarray | None = None
    """z (m, up, negative below the surface) of each point, from the plan's depth state
    (``trajectory.states.depth_m``, positive down: z = -depth) for a vehicle that plans its
    depth (docs/depth.md §1); None for a planar plan (``z_m`` is then its constant z)."""

    def z_series_m(self) -> np.ndarray | None:
        """z (m, up) per point: the planned depth where there is one, else the constant z_m, else None."""
        if self.z_points_m is not None:
            return self.z_points_m
        return None if self.z_m is None else np.full(self.t_s.size, self.z_m)


def trajectory_of(doc: dict[str, Any]) -> dict[str, Any]:
    """The document's trajectory, or a ModelInputError that says why there is none."""
    if not isinstance(doc, dict):
        raise ModelInputError("plan", type(doc).__name__, "must be a plan document (a JSON object)")
    traj = doc.get("trajectory")
    if not isinstance(traj, dict):
        status = doc.get("status", "unknown")
        raise ModelInputError("trajectory", None,
                              f"is missing: the plan's status is {status!r} and it has no trajectory to export")
    return traj


def document_series(values: Any, field: str, n: int | None) -> np.ndarray:
    """A finite-or-NaN float series of length n (None, which strict JSON uses for NaN, becomes NaN)."""
    if not isinstance(values, list | tuple):
        raise ModelInputError(field, type(values).__name__, "must be a list of numbers")
    try:
        arr = np.array([np.nan if v is None else v for v in values], dtype=float)
    except (TypeError, ValueError):
        raise ModelInputError(field, "non-numeric", "must be a list of numbers") from None
    if arr.ndim != 1:
        raise ModelInputError(field, arr.shape, "must be a flat list of numbers")
    if n is not None and arr.size != n:
        raise ModelInputError(field, arr.size, f"samples; must have one per time in trajectory.t_s ({n})")
    return arr


def finite_series(arr: np.ndarray, field: str) -> np.ndarray:
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad))
        raise ModelInputError(f"{field}[{i}]", None, "must be a finite number")
    return arr


def plan_track(doc: dict[str, Any]) -> Track:
    """Times and local positions of a plan document (raises ModelInputError without them).

    Times must be finite and non-decreasing and positions finite: every export needs
    them, and a NaN in a GeoJSON coordinate or a waypoint is worse than a clear error.
    """
    traj = trajectory_of(doc)
    t = finite_series(document_series(traj.get("t_s"), "trajectory.t_s", None), "trajectory.t_s")
    if t.size < 2:
        raise ModelInputError("trajectory.t_s", int(t.size), "samples; a track needs at least 2")
    if np.any(np.diff(t) < 0):
        i = int(np.argmax(np.diff(t) < 0)) + 1
        raise ModelInputError(f"trajectory.t_s[{i}]", float(t[i]), f"goes back from t_s[{i - 1}] = {t[i - 1]}")
    states = traj.get("states") or {}
    if "x_m" not in states:
        raise ModelInputError("trajectory.states", sorted(states),
                              "has no position: exports need x_m (east) and, for planar vehicles, y_m (north)")
    x = finite_series(document_series(states["x_m"], "trajectory.states.x_m", t.size), "trajectory.states.x_m")
    if "y_m" in states:
        y = finite_series(document_series(states["y_m"], "trajectory.states.y_m", t.size), "trajectory.states.y_m")
    else:
        y = np.zeros_like(x)  # a surge-only model: the track lies along the x (east) axis
    z_points = None
    if "depth_m" in states:  # a vehicle with a depth state (abe_3d): z = -depth per point
        z_points = -finite_series(document_series(states["depth_m"], "trajectory.states.depth_m", t.size),
                                  "trajectory.states.depth_m")
    return Track(t_s=t, x_east_m=x, y_north_m=y, z_m=plan_depth_z_m(doc), z_points_m=z_points)


def plan_origin(doc: dict[str, Any]) -> tuple[float, float] | None:
    """(lat_deg, lon_deg) of the local frame's origin, or None when the plan has none."""
    origin = doc.get("origin")
    if origin is None:
        return None
    if not isinstance(origin, dict):
        raise ModelInputError("origin", origin, "must be {'lat_deg': ..., 'lon_deg': ...} or null")
    out = []
    for key, lim in (("lat_deg", 89.0), ("lon_deg", 360.0)):
        v = origin.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or abs(v) > lim:
            raise ModelInputError(f"origin.{key}", v, f"must be a finite number within [-{lim:g}, {lim:g}] degrees")
        out.append(float(v))
    return out[0], out[1]


def plan_depth_z_m(doc: dict[str, Any]) -> float | None:
    """The plan's constant depth as z (m, negative below the surface), or None."""
    z = doc.get("z_m")
    if z is None:
        return None
    if isinstance(z, bool) or not isinstance(z, int | float) or not math.isfinite(z):
        raise ModelInputError("z_m", z, "must be a finite number (m, negative below the surface) or null")
    return float(z)


def plan_start_time(doc: dict[str, Any]) -> datetime | None:
    """Wall-clock time of plan time t = 0 s (``start_time``, ISO 8601), or None.

    Looked up at the top of the document, then in the mission (``start.time`` of the mission
    schema, or ``start_time``). A time without a zone is taken as UTC.
    """
    raw = doc.get("start_time")
    if raw is None and isinstance(doc.get("mission"), dict):
        raw = _first(doc["mission"], "start.time", "start_time")[1]
    if raw is None:
        return None
    if not isinstance(raw, str):
        raise ModelInputError("start_time", raw, "must be an ISO 8601 date-time string")
    try:
        ts = datetime.fromisoformat(raw)
    except ValueError:
        raise ModelInputError("start_time", raw, "is not an ISO 8601 date-time (e.g. 2025-06-01T12:00:00Z)") from None
    return ts if ts.tzinfo is not None else ts.replace(tzinfo=UTC)


def to_lonlat(track: Track, origin: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    lat0, lon0 = origin
    lon, lat = local_m_to_lonlat(track.x_east_m, track.y_north_m, origin_lon_deg=lon0, origin_lat_deg=lat0)
    return wrap_lon(lon), np.asarray(lat, dtype=float)


def wrap_lon(lon_deg: Any) -> np.ndarray:
    """Longitudes in [-180, 180), as GeoJSON, IMC and QGC want; wrapped only outside it
    (the wrap itself adds round-off)."""
    lon = np.asarray(lon_deg, dtype=float)
    return np.where((lon >= -180.0) & (lon < 180.0), lon, (lon + 180.0) % 360.0 - 180.0)


def _total_energy(doc: dict[str, Any]) -> tuple[float | None, float | None]:
    e = doc.get("energy_J")
    total = e.get("total") if isinstance(e, dict) else e
    if total is None and isinstance(doc.get("trajectory"), dict):
        total = doc["trajectory"].get("energy_J")
    if not isinstance(total, int | float) or isinstance(total, bool):
        return None, None
    return float(total), float(total) / 3600.0


def path_length_m(track: Track) -> float:
    return float(np.sum(np.hypot(np.diff(track.x_east_m), np.diff(track.y_north_m))))


def plan_properties(doc: dict[str, Any]) -> dict[str, Any]:
    """What identifies a plan in an export: id, vehicle, status and energy."""
    energy_J, energy_Wh = _total_energy(doc)
    return {
        "plan_id": doc.get("plan_id"),
        "schema": doc.get("schema"),
        "vehicle": doc.get("vehicle"),
        "status": doc.get("status"),
        "success": doc.get("success"),
        "energy_J": energy_J,
        "energy_Wh": energy_Wh,
    }


# -- GeoJSON ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MissionGeometry:
    """Geometry from ``doc["mission"]`` in the local frame (east, north m)."""

    keep_out_circles: list[tuple[tuple[float, float], float]]
    keep_out_polygons: list[list[tuple[float, float]]]
    operating_area: list[tuple[float, float]] | None
    waypoints: list[tuple[float, float]]
    goal: tuple[float, float] | None
    survey_area: list[tuple[float, float]] | None = None


def _point(v: Any, field: str) -> tuple[float, float]:
    """(east, north) m from [x, y], {"x_m", "y_m"}, {"position_m": [x, y]} or {"center_m": [x, y]}."""
    if isinstance(v, dict):
        if "x_m" in v:
            v = (v["x_m"], v.get("y_m", 0.0))
        elif "position_m" in v:
            v = v["position_m"]
        elif "center_m" in v:
            v = v["center_m"]
    try:
        x, y = (float(c) for c in v)
    except (TypeError, ValueError):
        raise ModelInputError(field, v, "must be a position [x_east_m, y_north_m]") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ModelInputError(field, v, "must be finite")
    return x, y


def _first(mapping: dict[str, Any], *paths: str) -> tuple[str, Any]:
    """The first present value among dotted paths ("limits.keep_out"), with its path."""
    for path in paths:
        node: Any = mapping
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if node is not None:
            return path, node
    return "", None


def _circle(k: dict[str, Any], field: str) -> tuple[tuple[float, float], float]:
    r = k.get("radius_m")
    if isinstance(r, bool) or not isinstance(r, int | float) or not (math.isfinite(r) and r > 0):
        raise ModelInputError(f"{field}.radius_m", r, "must be > 0 m")
    return _point(k.get("center_m"), f"{field}.center_m"), float(r)


def mission_geometry(doc: dict[str, Any]) -> MissionGeometry:
    """Keep-out zones, operating area, waypoints, goal and survey area of the plan's mission.

    Read from ``doc["mission"]`` (absent or null: nothing), in the shapes of the mission
    schema (missions/schema.py, schema_version 1) and, for documents built from an OCP
    directly, of optimizer.problem's constraint classes:

    - keep-out zones, ``limits.keep_out`` (or ``keep_out``): {"circle": {"center_m": [x, y],
      "radius_m": r}}, {"polygon": [[x, y], ...]}, {"center_m", "radius_m"} or
      {"vertices_m": [[x, y], ...]};
    - operating area, ``limits.operating_area`` (or ``operating_area``): {"polygon": ...}
      or {"vertices_m": ...};
    - waypoints, ``geometry.waypoints`` (or ``route.waypoints``, ``waypoints``): items
      {"x_m", "y_m"}, {"position_m": [x, y]} or [x, y];
    - goal, ``geometry.goal`` (or ``goal``); survey area, ``geometry.polygon_m``.

    A malformed entry raises ModelInputError naming it.
    """
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        return MissionGeometry([], [], None, [], None)
    circles: list[tuple[tuple[float, float], float]] = []
    polygons: list[list[tuple[float, float]]] = []
    where, keep_out = _first(mission, "limits.keep_out", "keep_out")
    for i, k in enumerate(keep_out or []):
        f = f"mission.{where}[{i}]"
        if isinstance(k, dict) and isinstance(k.get("circle"), dict):
            circles.append(_circle(k["circle"], f"{f}.circle"))
        elif isinstance(k, dict) and k.get("polygon") is not None:
            polygons.append(_vertices(k["polygon"], f"{f}.polygon"))
        elif isinstance(k, dict) and "radius_m" in k:
            circles.append(_circle(k, f))
        elif isinstance(k, dict) and "vertices_m" in k:
            polygons.append(_vertices(k["vertices_m"], f"{f}.vertices_m"))
        else:
            raise ModelInputError(f, k, "must be a circle {circle: {center_m, radius_m}} or a polygon {polygon: [...]}")
    where, area = _first(mission, "limits.operating_area", "operating_area")
    area_vertices = None
    if area is not None:
        key = "polygon" if isinstance(area, dict) and "polygon" in area else "vertices_m"
        if not isinstance(area, dict) or key not in area:
            raise ModelInputError(f"mission.{where}", area, "must be {polygon: [[x, y], ...]}")
        area_vertices = _vertices(area[key], f"mission.{where}.{key}")
    where, wps = _first(mission, "geometry.waypoints", "route.waypoints", "waypoints")
    waypoints = [_point(w, f"mission.{where}[{i}]") for i, w in enumerate(wps or [])]
    where, goal = _first(mission, "geometry.goal", "goal")
    survey = _first(mission, "geometry.polygon_m")[1]
    return MissionGeometry(
        circles, polygons, area_vertices, waypoints,
        _point(goal, f"mission.{where}") if goal is not None else None,
        _vertices(survey, "mission.geometry.polygon_m") if survey is not None else None,
    )


def _vertices(v: Any, field: str) -> list[tuple[float, float]]:
    if not isinstance(v, list | tuple) or len(v) < 3:
        raise ModelInputError(field, v, "must be at least 3 vertices [x_east_m, y_north_m]")
    return [_point(p, f"{field}[{i}]") for i, p in enumerate(v)]


# -- CSV ------------------------------------------------------------------------------------------------


def cumulative_energy_J(doc: dict[str, Any]) -> np.ndarray:
    """Cumulative electrical energy (J) at each trajectory time.

    plan.json carries the total, not the document_series, so unless the trajectory has
    ``energy_cumulative_J`` (a list, or a dict with a "total" list) this integrates
    ``power_W`` by the trapezoidal rule from 0 J at the first time. The planner's own series
    (the collocation quadrature) differs from that by the quadrature error: 3e-5 relative
    on the source mUV transit (60 intervals).
    """
    traj = trajectory_of(doc)
    t = document_series(traj.get("t_s"), "trajectory.t_s", None)
    given = traj.get("energy_cumulative_J")
    if isinstance(given, dict):
        given = given.get("total")
    if given is not None:
        return document_series(given, "trajectory.energy_cumulative_J", t.size)
    p = document_series(traj.get("power_W"), "trajectory.power_W", t.size)
    out = np.zeros_like(t)
    out[1:] = np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))
    return out
