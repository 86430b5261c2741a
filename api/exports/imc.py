"""LSTS IMC FollowTrajectory as JSON (DUNE, Neptus): timed north/east/down offsets from the start."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from api.exports.common import path_length_m, plan_origin, plan_properties, plan_track, to_lonlat
from api.exports.format import ExportFormat
from models.errors import ModelInputError

# IMC (LSTS IMC.xml, as generated into the LSTS/imcjava, imc_def (pub.dev) and pyimc
# bindings): FollowTrajectory is message 463 (timeout uint16 s, lat/lon fp64 rad "WGS-84
# Latitude/Longitude for start point", z fp32 m with z_units, speed fp32 with speed_units,
# points: message-list of TrajectoryPoint, custom: TupleList) and TrajectoryPoint is 464
# (x "North offset", y "East offset", z "Down offset ... in relation to the trajectory start
# point", m; t "Time offset", s). Enumerations: ZUnits NONE 0, DEPTH 1, ALTITUDE 2, HEIGHT 3;
# SpeedUnits METERS_PS 0, RPM 1, PERCENTAGE 2.
IMC_FOLLOW_TRAJECTORY_ID = 463
IMC_TRAJECTORY_POINT_ID = 464
IMC_UINT16_MAX = 65535


def imc_follow_trajectory(doc: dict[str, Any], *, timeout_factor: float = 1.5) -> dict[str, Any]:
    """An LSTS IMC FollowTrajectory maneuver (JSON, field names of IMC.xml) for the plan.

    Reference point: ``lat``/``lon`` (radians, as IMC wants) of the trajectory's first
    point. Points are TrajectoryPoint messages with offsets from that point in IMC's
    north/east/down frame: ``x`` = north = y_north_m - y0, ``y`` = east = x_east_m - x0
    (the axes swap from tidepath's east/north), ``z`` = down offset = 0 for a planar plan (at
    a constant depth, which is the maneuver's ``z``); for a plan with a depth state (abe_3d)
    the maneuver's ``z`` is the first point's depth and each point's ``z`` its planned depth
    minus that (down positive). The offsets are the plan
    frame's metres; DUNE displaces them from the start lat/lon on WGS-84, which differs
    from the plan frame's projection about its origin by a relative scale ~ tan(lat) dlat,
    about 1e-4 over 1 km at mid latitudes (0.1 m).

    ``z``: the depth (m, positive down) = -z_m with ``z_units`` "DEPTH"; with no depth
    known, 0 and "NONE" (no depth control is implied). ``speed``: the mean speed over
    ground along the track (m/s, "METERS_PS"), which DUNE uses to approach the first
    point. ``timeout``: ``timeout_factor`` times the duration, as a whole number of
    seconds capped at 65535 (uint16).

    ``t``: the time offset of each point from the first, t_s - t_s[0] (s). IMC.xml's text
    says "time offset relative to the previous trajectory point", but DUNE's reference
    follower (src/Maneuver/FollowTrajectory/Task.cpp) requires point 0 at t = 0 and
    computes each leg's speed as distance / (t[i+1] - t[i]) and its delay as
    now - start - t[i], i.e. cumulative offsets from the start: that is what is written.

    Without an ``origin`` the maneuver is still written (its points are local offsets, which
    is what a planner needs to inspect or re-anchor them), but ``lat``/``lon`` are null and
    ``tidepath.note`` says to set them to the start point before sending: IMC has no way to
    say "unknown", and a 0 would send the vehicle to the Gulf of Guinea.
    """
    track = plan_track(doc)
    origin = plan_origin(doc)
    if not (math.isfinite(timeout_factor) and timeout_factor >= 1.0):
        raise ModelInputError("timeout_factor", timeout_factor, "must be >= 1 (a multiple of the plan duration)")
    lat0_rad = lon0_rad = None
    if origin is not None:
        lon, lat = to_lonlat(track, origin)
        lat0_rad, lon0_rad = math.radians(float(lat[0])), math.radians(float(lon[0]))
    north_m = track.y_north_m - track.y_north_m[0]
    east_m = track.x_east_m - track.x_east_m[0]
    t_rel_s = track.t_s - track.t_s[0]
    duration_s = float(t_rel_s[-1])
    depth_m = None if track.z_m is None else -track.z_m
    down_m = np.zeros(track.t_s.size)
    if track.z_points_m is not None:  # a plan with a depth state: the first point's depth, then down offsets
        depth_m = float(-track.z_points_m[0])
        down_m = -(track.z_points_m - track.z_points_m[0])
    points = [{"abbrev": "TrajectoryPoint", "mgid": IMC_TRAJECTORY_POINT_ID,
               "x": float(n), "y": float(e), "z": float(dz), "t": float(t)}
              for n, e, dz, t in zip(north_m, east_m, down_m, t_rel_s, strict=True)]
    return {
        "abbrev": "FollowTrajectory",
        "mgid": IMC_FOLLOW_TRAJECTORY_ID,
        "timeout": int(min(IMC_UINT16_MAX, math.ceil(timeout_factor * duration_s))),
        "lat": lat0_rad,
        "lon": lon0_rad,
        "z": 0.0 if depth_m is None else depth_m,
        "z_units": "NONE" if depth_m is None else "DEPTH",
        "speed": path_length_m(track) / duration_s if duration_s > 0 else 0.0,
        "speed_units": "METERS_PS",
        "points": points,
        "custom": "",
        "tidepath": {
            **plan_properties(doc),
            "frame": "IMC NED: x north, y east, z down (m) from the first point; t s from the first point",
            "t0_s": float(track.t_s[0]),
            **({} if origin is not None else {"note": "no geographic origin: lat and lon are unknown (null); "
                                                      "set them to the start point's before sending"}),
        },
    }


# -- decimation ------------------------------------------------------------------------------------


def _render(doc: dict[str, Any], current_field: Any = None) -> dict[str, Any]:
    return imc_follow_trajectory(doc)


FORMAT = ExportFormat("imc", "imc_follow_trajectory.json", "application/json", _render, order=40)
