"""A randomized mission campaign with a fixed seed: the acceptance harness of "Plans you can trust".

Three parts, each usable alone:

- :func:`generate_missions` draws ``n`` plain mission documents (schema version 1) from a
  seed: every catalogued vehicle, every geometry each supports, every analytic current
  kind and gridded currents (synthetic files written by :func:`prepare_data_dir`, and the
  shipped ``missions/library/data/abe_survey_current.nc``). Most missions are plausibly
  feasible, some hard (currents up to about the vehicle's top speed, short hops, tight
  windows, station keeping in a current) and some clearly infeasible (a goal too far for
  the time, a current stronger than the vehicle). About 15 % are invalid, each with the
  field path the validation error must name.
- :func:`feasibility` is an oracle that does not trust the planner's default path (60
  intervals, the mission's objective, the planner's own reachability test); see its
  docstring for what it does and why it is independent.
- :func:`run_campaign` plans every case through :func:`api.service.plan_mission`, records
  status, wall time, iterations, the re-simulated goal error, verification, diagnosis and
  crashes, and summarises them in a :class:`CampaignReport`.

Run the campaign with ``.venv/bin/python -m benchmarks.bench_campaign`` (``--quick`` for 40
missions); tests/test_campaign.py runs a fixed 60-mission subset.
"""

from __future__ import annotations

import copy
import math
import os
import shutil
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

SEED = 20261217
"""The campaign's seed (the full run in benchmarks/bench_campaign.py)."""
GOAL_TOLERANCE_M = 0.05
"""An "optimal" plan whose re-simulated goal error exceeds this is a failure (the planner's own
refinement tolerance, optimizer.planner.RefinementSettings.goal_tolerance_m)."""
INVALID_SHARE = 3 / 20
"""Share of invalid cases: cases 3, 9 and 16 of every 20."""
_INVALID_SLOTS = (3, 9, 16)

VEHICLES = ("muv", "point", "abe", "abe_surge", "explorer100")
GEOMETRIES = ("transit", "route", "survey", "station_keeping", "velocity_track")
CURRENT_KINDS = ("none", "uniform", "shear", "vortex", "tidal", "double_gyre", "sum", "gridded")
"""'none' is still water (no current section); 'gridded' a CF-NetCDF file in the data directory."""

SHIPPED_GRID = "abe_survey_current.nc"
"""missions/library/data/abe_survey_current.nc: 29 x 29 points every 50 m (+/-700 m) about
45.95 N 130.0 W, hourly for 12 h from 2024-07-15T00:00Z, 1500 m depth, 1-18 cm/s."""
SHIPPED_ORIGIN = {"lat_deg": 45.95, "lon_deg": -130.0}
SHIPPED_HALF_WIDTH_M = 700.0
GRID_STEADY = "campaign_grid_steady.nc"
"""Synthetic, projected x/y, +/-1600 m every 40 m, no time axis: a 5.8 cm/s mean flow plus a
Lamb-Oseen eddy (peak 10 cm/s) 60 m east and 40 m south of the origin; up to about 16 cm/s."""
GRID_TIDAL = "campaign_grid_tidal.nc"
"""Synthetic, projected x/y, +/-1600 m every 80 m, 0-7200 s every 600 s: a 2-hour tide of
12 cm/s along 30 degrees plus a 4.5 cm/s mean flow; up to about 16 cm/s."""
GRID_HALF_WIDTH_M = 1600.0


# ---------------------------------------------------------------------------------------------
# the cases


@dataclass(frozen=True)
class CampaignCase:
    """One mission of the campaign.

    ``expect`` is "valid" or "invalid"; an invalid case names the field path its validation
    error must list (``invalid_field``). ``tags`` are (vehicle, geometry, current kind,
    intent) with intent one of easy / hard / infeasible / invalid (what the generator aimed
    for; the oracle decides feasibility).
    """

    name: str
    mission: dict
    expect: str
    invalid_field: str | None = None
    tags: tuple[str, ...] = ()

    @property
    def vehicle(self) -> str:
        return self.tags[0] if self.tags else str(self.mission.get("vehicle", {}).get("id"))

    @property
    def geometry(self) -> str:
        return self.tags[1] if len(self.tags) > 1 else str(self.mission.get("geometry", {}).get("type"))

    @property
    def current_kind(self) -> str:
        return self.tags[2] if len(self.tags) > 2 else "?"

    @property
    def intent(self) -> str:
        return self.tags[3] if len(self.tags) > 3 else "?"


@dataclass(frozen=True)
class _Profile:
    """How the generator draws a vehicle's missions (speeds in m/s, times in s)."""

    cruise: float
    """Through-water speed of an easy mission."""
    hard: float
    """The speed the issue calls the vehicle's top speed: hard currents go up to it."""
    top: float
    """The model's top steady speed at full command (the oracle recomputes it by simulation)."""
    transit_s: tuple[float, float]
    geometries: tuple[tuple[str, float], ...]
    weight: float
    scale_m: float
    """Typical size of a station-keeping radius, a survey, an offset (m)."""


PROFILES: dict[str, _Profile] = {
    # mUV: 0.35 m/s at 1.5 A (docs/models.md §1.4); missions of 60-600 s
    "muv": _Profile(0.22, 0.35, 0.35, (60.0, 600.0),
                    (("transit", 0.40), ("route", 0.25), ("survey", 0.15), ("station_keeping", 0.20)), 0.30, 10.0),
    # the point vehicle mimics the mUV (0.35 m/s limit)
    "point": _Profile(0.22, 0.35, 0.35, (60.0, 600.0),
                      (("transit", 0.35), ("route", 0.30), ("survey", 0.15), ("station_keeping", 0.20)), 0.15, 10.0),
    # ABE: about 1 m/s in practice (the issue); the model reaches 2.59 m/s at 10 V
    "abe": _Profile(0.7, 1.0, 2.59, (60.0, 600.0),
                    (("transit", 0.35), ("route", 0.25), ("survey", 0.20), ("station_keeping", 0.20)), 0.22, 40.0),
    "abe_surge": _Profile(0.7, 1.0, 2.59, (40.0, 400.0),
                          (("transit", 0.25), ("route", 0.15), ("station_keeping", 0.15), ("velocity_track", 0.45)),
                          0.15, 20.0),
    # Explorer100: 3 knots design speed, about 2 m/s hard; the model reaches 2.41 m/s at 10 A
    "explorer100": _Profile(1.4, 2.0, 2.41, (100.0, 600.0),
                            (("transit", 0.55), ("route", 0.30), ("survey", 0.05), ("station_keeping", 0.10)),
                            0.17, 60.0),
}

SUPPORTED: dict[str, tuple[str, ...]] = {v: tuple(g for g, _ in p.geometries) for v, p in PROFILES.items()}
"""Geometries each vehicle flies: survey needs a planar vehicle (not abe_surge), velocity_track
is abe_surge only (missions.geometries: needs_planar, vehicle_ids)."""

_HEADING = {"muv", "abe", "explorer100"}
_THRUSTERS = ("M316", "M88", "M86", "P88", "P86")


def generate_missions(n: int, seed: int) -> list[CampaignCase]:
    """``n`` cases drawn from ``seed`` (deterministic: the same seed gives the same cases).

    The first 20 valid cases are the 20 (vehicle, geometry) pairs the catalogue supports and
    the first 40 cycle through the current kinds, so n >= 60 covers every vehicle, geometry
    and current kind (tests/test_campaign.py checks it); the rest are drawn by the vehicles'
    weights. Cases 3, 9 and 16 of every 20 are invalid (15 %). Valid documents validate.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    rng = np.random.default_rng(seed)
    pairs = [(v, g) for v in VEHICLES for g in SUPPORTED[v]]
    kinds = list(CURRENT_KINDS)
    vids = list(PROFILES)
    weights = np.array([PROFILES[v].weight for v in vids])
    weights = weights / weights.sum()
    out: list[CampaignCase] = []
    valid_index = 0
    for i in range(n):
        invalid = (i % 20) in _INVALID_SLOTS
        if valid_index < len(pairs) and not invalid:
            vid, geo = pairs[valid_index]
        else:
            vid = str(rng.choice(vids, p=weights))
            gs = PROFILES[vid].geometries
            gw = np.array([w for _, w in gs])
            geo = str(gs[int(rng.choice(len(gs), p=gw / gw.sum()))][0])
        kind = kinds[(valid_index * 3 + i) % len(kinds)] if i < 2 * len(pairs) else str(rng.choice(kinds))
        if not invalid:
            valid_index += 1
        intent = str(rng.choice(["easy", "hard", "infeasible"], p=[0.62, 0.25, 0.13]))
        name = f"c{i:04d}_{vid}_{geo}"
        mission, kind_used = _draw_mission(rng, name, vid, geo, kind, intent)
        if invalid:
            mutated, path = _invalidate(rng, mission, vid, geo)
            out.append(CampaignCase(name=name, mission=mutated, expect="invalid", invalid_field=path,
                                    tags=(vid, geo, kind_used, "invalid")))
        else:
            out.append(CampaignCase(name=name, mission=mission, expect="valid", tags=(vid, geo, kind_used, intent)))
    return out


def _r(x: float, nd: int = 3) -> float:
    return float(round(float(x), nd))


def _draw_mission(rng: np.random.Generator, name: str, vid: str, geo: str, kind: str,
                  intent: str) -> tuple[dict, str]:
    prof = PROFILES[vid]
    if geo == "velocity_track":
        return _velocity_track(rng, name, prof, kind, intent)
    if geo == "survey":
        return _survey(rng, name, vid, prof, kind, intent)
    if geo == "station_keeping":
        return _station(rng, name, vid, prof, kind, intent)
    return _transit_or_route(rng, name, vid, prof, geo, kind, intent)


def _base(name: str, vid: str, rng: np.random.Generator) -> dict:
    doc: dict[str, Any] = {"schema_version": "1", "name": name,
                           "description": "tidepath randomized campaign (benchmarks/campaign.py)",
                           "vehicle": {"id": vid}}
    if vid == "abe" and rng.random() < 0.3:
        doc["vehicle"]["thruster"] = str(rng.choice(_THRUSTERS))
    if vid == "muv" and rng.random() < 0.15:
        doc["vehicle"]["options"] = {"yaw_drive": str(rng.choice(["vehicle_speed", "slipstream"]))}
    if vid == "point" and rng.random() < 0.3:
        doc["vehicle"]["options"] = {"control": str(rng.choice(["velocity", "heading"]))}
    if rng.random() < 0.3:
        doc["depth_m"] = _r(rng.uniform(5.0, 2800.0), 1)
    return doc


def _current(rng: np.random.Generator, kind: str, strength: float, direction: float, centre: Sequence[float],
             extent_m: float, vid: str) -> dict | None:
    """An analytic current of about ``strength`` m/s at its strongest near the path."""
    if kind == "none" or strength <= 0.0:
        return None
    one_d = vid == "abe_surge"
    c, s = math.cos(direction), math.sin(direction)
    if one_d:  # abe_surge feels only the east component
        c, s = (1.0 if c >= 0 else -1.0), 0.0
    cx, cy = float(centre[0]), float(centre[1])
    ext = max(float(extent_m), 5.0)
    if kind == "uniform":
        return {"kind": "uniform", "east_m_s": _r(strength * c, 4), "north_m_s": _r(strength * s, 4)}
    if kind == "shear":
        g = strength * rng.uniform(0.2, 0.5) / ext  # the shear adds up to +/-50 % over the path
        out = {"kind": "shear", "east_m_s": _r(strength * c, 4), "north_m_s": _r(strength * s, 4),
               "x_ref_m": _r(cx, 1), "y_ref_m": _r(cy, 1)}
        out["deast_dx_per_s" if one_d else str(rng.choice(["deast_dy_per_s", "dnorth_dx_per_s"]))] = \
            _r(g * rng.choice([-1.0, 1.0]), 6)
        return out
    if kind == "vortex":
        r_c = ext * rng.uniform(0.3, 0.8)
        off = rng.uniform(0.3, 1.2) * r_c
        a = rng.uniform(0, 2 * math.pi)
        yv = cy + off * math.sin(a) if not one_d else cy + off * (1 if rng.random() < 0.5 else -1)
        return {"kind": "vortex", "x_m": _r(cx + off * math.cos(a), 1), "y_m": _r(yv, 1),
                "core_radius_m": _r(r_c, 1), "peak_speed_m_s": _r(strength * rng.choice([-1.0, 1.0]), 4),
                "profile": str(rng.choice(["lamb_oseen", "rankine"], p=[0.8, 0.2]))}
    if kind == "tidal":
        period = float(rng.choice([44714.2, rng.uniform(600.0, 3600.0)]))
        out = {"kind": "tidal", "amplitude_m_s": _r(strength * rng.uniform(0.6, 1.0), 4),
               "direction_deg": _r(math.degrees(math.atan2(s, c)), 2), "period_s": _r(period, 1),
               "phase_rad": _r(rng.uniform(-math.pi, math.pi), 3)}
        if rng.random() < 0.4:
            out["mean_m_s"] = _r(strength * rng.uniform(-0.3, 0.3), 4)
        if not one_d and rng.random() < 0.3:
            out["minor_amplitude_m_s"] = _r(strength * rng.uniform(-0.3, 0.3), 4)
        return out
    if kind == "double_gyre":
        length = ext * rng.uniform(0.8, 1.5)
        out = {"kind": "double_gyre", "amplitude_m_s": _r(strength / math.pi, 5), "length_m": _r(length, 1),
               "x0_m": _r(cx - length * rng.uniform(0.6, 1.4), 1), "y0_m": _r(cy - length * rng.uniform(0.3, 0.7), 1)}
        if rng.random() < 0.5:
            out["epsilon"] = _r(rng.uniform(0.05, 0.3), 3)
            out["omega_rad_s"] = _r(2 * math.pi / rng.uniform(600.0, 3600.0), 6)
        return out
    if kind == "sum":
        mean = _current(rng, "uniform", 0.6 * strength, direction, centre, extent_m, vid)
        other = _current(rng, str(rng.choice(["vortex", "tidal", "shear"])), 0.4 * strength, direction + 1.0,
                         centre, extent_m, vid)
        return {"kind": "sum", "fields": [mean, other]}
    raise ValueError(f"unknown analytic current kind {kind!r}")


def _gridded(rng: np.random.Generator, doc: dict, points: Sequence[Sequence[float]], vid: str) -> str | None:
    """Point ``doc`` at a gridded current if every point lies inside a grid; returns the file used."""
    span = max(max(abs(p[0]), abs(p[1])) for p in points)
    shipped_ok = span < SHIPPED_HALF_WIDTH_M - 100.0 and vid in ("abe", "abe_surge", "explorer100", "point")
    if shipped_ok and rng.random() < 0.5:
        doc["current"] = {"kind": "gridded", "path": SHIPPED_GRID, "depth_m": 1500.0}
        doc["origin"] = dict(SHIPPED_ORIGIN)
        doc["depth_m"] = 1500.0
        doc.setdefault("start", {})["time"] = str(rng.choice(["2024-07-15T00:00:00Z", "2024-07-15T06:30:00Z"]))
        return SHIPPED_GRID
    if span < GRID_HALF_WIDTH_M - 200.0:
        path = str(rng.choice([GRID_STEADY, GRID_TIDAL]))
        doc["current"] = {"kind": "gridded", "path": path}
        return path
    return None


def _set_current(rng: np.random.Generator, doc: dict, kind: str, strength: float, direction: float,
                 points: Sequence[Sequence[float]], vid: str) -> str:
    pts = np.asarray(points, dtype=float)
    centre = pts.mean(axis=0)
    extent = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 10.0
    if kind == "gridded":
        if _gridded(rng, doc, points, vid) is not None:
            return "gridded"
        kind = "uniform"
    cur = _current(rng, kind, strength, direction, centre, max(extent, PROFILES[vid].scale_m), vid)
    if cur is None:
        return "none"
    doc["current"] = cur
    return kind


def _strength(rng: np.random.Generator, prof: _Profile, intent: str, kind: str) -> float:
    if kind == "none":
        return 0.0
    if intent == "easy":
        return float(rng.uniform(0.02, 0.35) * prof.hard)
    if intent == "hard":
        return float(rng.uniform(0.5, 1.0) * prof.hard)
    return float(rng.uniform(0.0, 0.4) * prof.hard)


def _heading(rng: np.random.Generator, toward: float) -> float | None:
    u = rng.random()
    if u < 0.25:
        return None
    if u < 0.65:
        return _r(math.degrees(toward), 1)
    return _r(rng.uniform(-180.0, 180.0), 1)


def _timing(rng: np.random.Generator, T: float, doc: dict, allow_time_objective: bool = True) -> None:
    u = rng.random()
    T = _r(T, 0)
    if u < 0.7:
        doc["timing"] = {"mode": "fixed", "duration_s": T}
        o = rng.random()
        if o < 0.6:
            doc["objective"] = {"kind": "energy"}
        elif o < 0.85:
            doc["objective"] = {"kind": "effort"}
        return
    if u < 0.85:
        doc["timing"] = {"mode": "free", "max_s": T}
        if rng.random() < 0.4:
            doc["timing"]["duration_s"] = _r(0.8 * T, 0)
    else:
        doc["timing"] = {"mode": "deadline", "deadline_s": T}
    o = rng.random()
    if allow_time_objective and o < 0.3:
        doc["objective"] = {"kind": "time"}
    elif allow_time_objective and o < 0.5:
        doc["objective"] = {"kind": "weighted", "weights": {"energy": 1.0, "time": _r(rng.uniform(0.05, 2.0), 3)}}
    else:
        doc["objective"] = {"kind": "energy"}


def _keep_out(rng: np.random.Generator, a: np.ndarray, b: np.ndarray, fixed: Sequence[np.ndarray]) -> dict | None:
    """A circle near the middle of segment ab that leaves every fixed point clear, or None."""
    d = float(np.linalg.norm(b - a))
    if d < 4.0:
        return None
    e = (b - a) / d
    nrm = np.array([-e[1], e[0]])
    radius = d * rng.uniform(0.08, 0.18)
    centre = 0.5 * (a + b) + nrm * radius * rng.uniform(-0.8, 0.8)
    if any(float(np.linalg.norm(p - centre)) < radius + max(1.0, 0.1 * d) for p in fixed):
        return None
    return {"circle": {"center_m": [_r(centre[0], 2), _r(centre[1], 2)], "radius_m": _r(radius, 2)}}


def _transit_or_route(rng: np.random.Generator, name: str, vid: str, prof: _Profile, geo: str, kind: str,
                      intent: str) -> tuple[dict, str]:
    doc = _base(name, vid, rng)
    one_d = vid == "abe_surge"
    T = float(rng.uniform(*prof.transit_s))
    strength = _strength(rng, prof, intent, kind)
    style = "normal"
    if intent == "easy":
        speed = rng.uniform(0.25, 1.0) * prof.cruise
    elif intent == "hard":
        style = str(rng.choice(["fast", "current", "short"], p=[0.4, 0.35, 0.25]))
        speed = rng.uniform(0.8, 0.97) * prof.hard if style == "fast" else rng.uniform(0.3, 0.8) * prof.cruise
        if style == "short":  # e.g. 15 m in 300 s for the mUV
            T = float(rng.uniform(200.0, 400.0)) if vid in ("muv", "point") else float(rng.uniform(60.0, 200.0))
            speed = rng.uniform(3.0, 20.0) * (prof.cruise / 0.22) / T
        if style != "current":
            strength = min(strength, 0.3 * prof.hard)
    else:
        style = str(rng.choice(["far", "current"]))
        speed = rng.uniform(1.3, 2.5) * prof.top if style == "far" else rng.uniform(0.3, 0.8) * prof.cruise
        if style == "current":
            strength = rng.uniform(1.25, 2.0) * prof.top
            if kind in ("none", "gridded", "double_gyre"):
                kind = str(rng.choice(["uniform", "tidal"]))
    length = speed * T
    theta = float(rng.choice([0.0, math.pi])) if one_d else float(rng.uniform(-math.pi, math.pi))
    start = np.zeros(2) if rng.random() < 0.5 else np.array([rng.uniform(-1, 1), 0.0 if one_d else rng.uniform(-1, 1)])
    start = start * prof.scale_m
    pts = [start]
    wps: list[dict] = []
    if geo == "route":
        k = int(rng.integers(1, 4))
        shares = rng.dirichlet(np.full(k + 1, 3.0))
        heading = theta
        for j in range(k + 1):
            if one_d:
                heading = heading if rng.random() < 0.6 else heading + math.pi
            elif j > 0:
                heading = heading + rng.uniform(-1.6, 1.6)
            step = shares[j] * length
            nxt = pts[-1] + step * np.array([math.cos(heading), 0.0 if one_d else math.sin(heading)])
            pts.append(nxt)
        # waypoints must differ from each other and from the goal (they do: steps > 0)
        cum = np.concatenate([[0.0], np.cumsum([np.linalg.norm(b - a) for a, b in zip(pts, pts[1:], strict=False)])])
        windows = rng.random() < 0.5
        for j, p in enumerate(pts[1:-1], start=1):
            w: dict[str, Any] = {"x_m": _r(p[0], 2), "y_m": 0.0 if one_d else _r(p[1], 2)}
            if windows:
                t_nom = T * cum[j] / max(cum[-1], 1e-9)
                slack = T * (rng.uniform(0.04, 0.12) if intent == "hard" else rng.uniform(0.12, 0.3))
                side = rng.random()
                if side < 0.7:
                    w["arrive_after_s"] = _r(max(0.0, t_nom - slack), 1)
                if side > 0.3:
                    w["arrive_before_s"] = _r(t_nom + slack, 1)
            wps.append(w)
    else:
        pts.append(start + length * np.array([math.cos(theta), 0.0 if one_d else math.sin(theta)]))
    goal = pts[-1]
    direction = theta
    if intent == "infeasible" and style == "current":
        direction = theta + math.pi  # against the goal
    elif rng.random() < 0.5:
        direction = float(rng.uniform(-math.pi, math.pi))
    kind_used = _set_current(rng, doc, kind, strength, direction, pts, vid)
    start_d: dict[str, Any] = doc.get("start", {})
    if float(np.linalg.norm(start)) > 0:
        start_d["x_m"] = _r(start[0], 2)
        start_d["y_m"] = 0.0 if one_d else _r(start[1], 2)
    goal_d: dict[str, Any] = {"x_m": _r(goal[0], 2), "y_m": 0.0 if one_d else _r(goal[1], 2)}
    if vid in _HEADING:
        h0 = _heading(rng, theta)
        if h0 is not None:
            start_d["heading_deg"] = h0
        last = math.atan2(*(pts[-1] - pts[-2])[::-1])
        h1 = _heading(rng, last)
        if h1 is not None:
            goal_d["heading_deg"] = h1
    if vid == "explorer100":
        # forward running only (n >= 0, u >= 0): "rest at the goal" has no feasible trajectory
        # (docs: missions/library/explorer100_transit_3kn.yaml); a few keep it on purpose
        goal_d["rest"] = bool(rng.random() < 0.1)
    elif rng.random() < 0.15:
        goal_d["rest"] = False
    if start_d:
        doc["start"] = start_d
    _timing(rng, T, doc)
    limits: dict[str, Any] = {}
    if not one_d and rng.random() < 0.15:
        ko = _keep_out(rng, pts[0], pts[1], pts)
        if ko is not None:
            limits["keep_out"] = [ko]
    if not one_d and rng.random() < 0.1:
        lo = np.min(pts, axis=0) - 0.3 * max(length, 10.0)
        hi = np.max(pts, axis=0) + 0.3 * max(length, 10.0)
        limits["operating_area"] = {"polygon": [[_r(lo[0], 1), _r(lo[1], 1)], [_r(hi[0], 1), _r(lo[1], 1)],
                                                [_r(hi[0], 1), _r(hi[1], 1)], [_r(lo[0], 1), _r(hi[1], 1)]],
                                    "margin_m": _r(0.05 * max(length, 10.0), 1)}
    if vid in ("muv", "point", "explorer100") and rng.random() < 0.1:
        limits["max_speed_m_s"] = _r(prof.top * rng.uniform(0.7, 1.0), 3)
    if vid == "muv" and rng.random() < 0.1:
        limits["controls"] = {"I_net": [-1.2, 1.2]}
    if vid == "explorer100" and rng.random() < 0.1:
        limits["controls"] = {"I_m": [0.0, 8.0]}
    if limits:
        doc["limits"] = limits
    if rng.random() < 0.1:
        doc["planner"] = {"intervals": int(rng.choice([40, 80, 120]))}
    g: dict[str, Any] = {"type": geo, "goal": goal_d}
    if geo == "route":
        g["waypoints"] = wps
    doc["geometry"] = g
    return doc, kind_used


def _station(rng: np.random.Generator, name: str, vid: str, prof: _Profile, kind: str,
             intent: str) -> tuple[dict, str]:
    doc = _base(name, vid, rng)
    one_d = vid == "abe_surge"
    p = np.array([rng.uniform(-1, 1), 0.0 if one_d else rng.uniform(-1, 1)]) * prof.scale_m
    radius = prof.scale_m * rng.uniform(0.1, 1.0)
    D = float(rng.uniform(60.0, 300.0 if vid == "explorer100" else 600.0))
    if intent == "easy":
        strength = rng.uniform(0.0, 0.3) * prof.hard
    elif intent == "hard":
        strength = rng.uniform(0.5, 0.95) * (prof.top if vid in ("muv", "point") else prof.hard)
    else:
        strength = rng.uniform(1.2, 2.0) * prof.top
        if kind in ("none", "gridded", "double_gyre", "vortex"):
            kind = str(rng.choice(["uniform", "tidal"]))
    if vid == "explorer100" and intent == "easy" and rng.random() < 0.6:
        kind = "none"  # drifting at rest in still water is the one thing it can do
    direction = float(rng.uniform(-math.pi, math.pi))
    kind_used = _set_current(rng, doc, kind, strength, direction, [p, p + radius, p - radius], vid)
    doc["geometry"] = {"type": "station_keeping", "point": {"x_m": _r(p[0], 2), "y_m": 0.0 if one_d else _r(p[1], 2)},
                       "radius_m": _r(radius, 2), "duration_s": _r(D, 0)}
    if vid in _HEADING and rng.random() < 0.5:
        doc["start"] = {"heading_deg": _r(rng.uniform(-180, 180), 1)}
    if rng.random() < 0.3:
        doc["objective"] = {"kind": str(rng.choice(["energy", "effort"]))}
    return doc, kind_used


def _survey(rng: np.random.Generator, name: str, vid: str, prof: _Profile, kind: str,
            intent: str) -> tuple[dict, str]:
    doc = _base(name, vid, rng)
    legs = int(rng.integers(2, 7))
    if vid in ("muv", "point"):
        spacing, length, speed = rng.uniform(5, 10), rng.uniform(20, 50), rng.uniform(0.16, 0.24)
    elif vid == "abe":
        spacing, length, speed = rng.uniform(20, 50), rng.uniform(80, 250), rng.uniform(0.4, 0.75)
    else:
        spacing, length, speed = rng.uniform(40, 80), rng.uniform(200, 450), rng.uniform(1.0, 1.5)
    turn = spacing / 2 * rng.uniform(0.8, 1.0)
    width = (legs - 0.5) * spacing
    length = min(length, 5.8 * spacing)  # at most 6 lines in either orientation
    phi = float(rng.choice([0.0, 90.0, rng.uniform(0, 180)]))
    c, s = math.cos(math.radians(phi)), math.sin(math.radians(phi))
    ctr = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1)]) * prof.scale_m
    corners = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2), (-length / 2, width / 2)]
    poly = [ctr + np.array([c * a - s * b, s * a + c * b]) for a, b in corners]
    start = poly[0] - np.array([c, s]) * spacing  # just outside the first corner, along the lines
    strength = _strength(rng, prof, intent, kind)
    if intent == "infeasible":
        strength = rng.uniform(1.2, 1.8) * prof.top
        if kind in ("none", "gridded", "double_gyre"):
            kind = "uniform"
    kind_used = _set_current(rng, doc, kind, strength, float(rng.uniform(-math.pi, math.pi)), [*poly, start], vid)
    doc["start"] = {**doc.get("start", {}), "x_m": _r(start[0], 2), "y_m": _r(start[1], 2)}
    if vid in _HEADING:
        doc["start"]["heading_deg"] = _r(phi, 1)
    est = (legs * length + (legs - 1) * math.pi * turn + 2 * spacing) / speed
    u = rng.random()
    if u < 0.4:
        factor = {"easy": rng.uniform(1.6, 2.5), "hard": rng.uniform(1.05, 1.25)}.get(intent, rng.uniform(1.3, 2.0))
        doc["timing"] = {"mode": "deadline", "deadline_s": _r(est * factor, 0)}
    g: dict[str, Any] = {"type": "survey", "polygon_m": [[_r(q[0], 2), _r(q[1], 2)] for q in poly],
                         "line_spacing_m": _r(spacing, 2), "turn_radius_m": _r(turn, 2),
                         "survey_speed_m_s": _r(speed, 3),
                         "orientation_deg": "auto" if rng.random() < 0.25 else _r(phi, 2),
                         "return_to_start": bool(rng.random() < 0.3)}
    if "depth_m" in doc and rng.random() < 0.5:
        g["depth_m"] = doc["depth_m"]
    else:
        g["altitude_m"] = _r(rng.uniform(3.0, 30.0), 1)
    doc["geometry"] = g
    return doc, kind_used


def _velocity_track(rng: np.random.Generator, name: str, prof: _Profile, kind: str,
                    intent: str) -> tuple[dict, str]:
    doc = _base(name, "abe_surge", rng)
    if rng.random() < 0.3:
        doc["vehicle"]["thruster"] = str(rng.choice(_THRUSTERS))
    if rng.random() < 0.45:
        prof_name = str(rng.choice(["track1", "track2", "track3", "track4", "track5", "hover"]))
        g: dict[str, Any] = {"type": "velocity_track", "profile": prof_name}
        if prof_name in ("track4", "track5") and rng.random() < 0.75:
            doc["planner"] = {"intervals": 120}  # as the library's abe_track_4/5
        T, v = 40.0, 0.5
        if prof_name == "track3" and kind != "none":
            kind = "uniform"
    else:
        T = float(rng.uniform(20.0, 60.0))
        v = rng.uniform(0.15, 1.0) * (1.0 if intent != "hard" else 2.0)
        hold = rng.uniform(1.0, 3.0)
        ramp = rng.uniform(2.0, 0.3 * T)
        v_end = 0.0 if rng.random() < 0.8 else _r(v * rng.uniform(0.2, 1.0), 3)
        pts = [[0.0, 0.0], [hold, 0.0], [hold + ramp, v], [T - hold - ramp, v], [T - hold, v_end], [T, v_end]]
        g = {"type": "velocity_track", "profile": [[_r(t, 2), _r(s, 3)] for t, s in pts]}
        if rng.random() < 0.3:
            g["track_weight"] = _r(10 ** rng.uniform(3, 5), 1)
    strength = _strength(rng, prof, intent, kind)
    if intent == "infeasible":
        strength = rng.uniform(1.2, 1.6) * prof.top
        if kind in ("none", "gridded"):
            kind = "uniform"
    direction = math.pi if (g["profile"] == "track3" or rng.random() < 0.5) else 0.0
    if g["profile"] == "track3" and kind == "uniform" and intent != "infeasible":
        strength = 0.5
    length = max(v * T, 5.0)
    kind_used = _set_current(rng, doc, kind, strength, direction, [[0.0, 0.0], [length, 0.0]], "abe_surge")
    doc["geometry"] = g
    return doc, kind_used


# -- invalid cases: (mutator, applies-to) ------------------------------------------------------


def _invalidate(rng: np.random.Generator, mission: dict, vid: str, geo: str) -> tuple[dict, str]:
    """A copy of ``mission`` with one error, and the field path its validation error must name."""
    options = [m for m in _MUTATORS if m[1](mission, vid, geo)]
    _, _, mutate = options[int(rng.integers(len(options)))]
    doc = copy.deepcopy(mission)
    path = mutate(doc, vid, geo, rng)
    return doc, path


def _mut_negative_duration(d: dict, v: str, g: str, rng: Any) -> str:
    d["timing"] = {"mode": "fixed", "duration_s": -abs(float(d["timing"].get("duration_s")
                                                            or d["timing"].get("max_s")
                                                            or d["timing"].get("deadline_s") or 300.0))}
    d.pop("objective", None)
    return "timing.duration_s"


def _mut_unknown_top_key(d: dict, v: str, g: str, rng: Any) -> str:
    d["speeed"] = 1.0
    return "speeed"


def _mut_unknown_geometry_key(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["goal_tolerance_m"] = 0.1
    return f"{g}.goal_tolerance_m"


def _mut_keep_out_goal(d: dict, v: str, g: str, rng: Any) -> str:
    goal = d["geometry"]["goal"]
    d.setdefault("limits", {}).setdefault("keep_out", []).append(
        {"circle": {"center_m": [goal["x_m"] + 0.5, goal["y_m"]], "radius_m": 2.0}})
    return f"{g}.goal"


def _mut_keep_out_station(d: dict, v: str, g: str, rng: Any) -> str:
    p = d["geometry"]["point"]
    d.setdefault("limits", {})["keep_out"] = [{"circle": {"center_m": [p["x_m"], p["y_m"] + 0.5], "radius_m": 3.0}}]
    return "station_keeping.point"


def _mut_bad_thruster(d: dict, v: str, g: str, rng: Any) -> str:
    d["vehicle"]["thruster"] = "M999"
    return "vehicle.thruster"


def _mut_thruster_not_taken(d: dict, v: str, g: str, rng: Any) -> str:
    d["vehicle"]["thruster"] = "M316"
    return "vehicle.thruster"


def _mut_unknown_vehicle(d: dict, v: str, g: str, rng: Any) -> str:
    d["vehicle"] = {"id": v.replace("_", "") + "x"}
    return "vehicle.id"


def _mut_unknown_override(d: dict, v: str, g: str, rng: Any) -> str:
    d["vehicle"].setdefault("overrides", {})["drag_coefficent"] = 0.3
    return "vehicle.overrides.drag_coefficent"


def _mut_negative_spacing(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["line_spacing_m"] = -abs(d["geometry"]["line_spacing_m"])
    return "survey.line_spacing_m"


def _mut_survey_polygon(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["polygon_m"] = d["geometry"]["polygon_m"][:2]
    return "survey.polygon_m"


def _mut_reversed_window(d: dict, v: str, g: str, rng: Any) -> str:
    w = d["geometry"]["waypoints"][0]
    w["arrive_after_s"], w["arrive_before_s"] = 200.0, 100.0
    return "route.waypoints[0]"


def _mut_window_after_end(d: dict, v: str, g: str, rng: Any) -> str:
    t = d["timing"]
    upper = t.get("duration_s") if t.get("mode", "fixed") == "fixed" else (t.get("max_s") or t.get("deadline_s"))
    w = d["geometry"]["waypoints"][-1]
    w.pop("arrive_before_s", None)
    w["arrive_after_s"] = float(upper) + 10.0
    return f"route.waypoints[{len(d['geometry']['waypoints']) - 1}].arrive_after_s"


def _mut_zero_radius(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["radius_m"] = 0.0
    return "station_keeping.radius_m"


def _mut_station_area(d: dict, v: str, g: str, rng: Any) -> str:
    d.setdefault("limits", {})["operating_area"] = {"polygon": [[-1e4, -1e4], [1e4, -1e4], [1e4, 1e4], [-1e4, 1e4]]}
    return "limits.operating_area"


def _mut_y_on_line(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["goal"]["y_m"] = 5.0
    return f"{g}.goal.y_m"


def _mut_point_heading(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["goal"]["heading_deg"] = 45.0
    return f"{g}.goal.heading_deg"


def _mut_point_speed(d: dict, v: str, g: str, rng: Any) -> str:
    d.setdefault("start", {})["speed_m_s"] = 0.2
    return "start.speed_m_s"


def _mut_control_name(d: dict, v: str, g: str, rng: Any) -> str:
    name = {"muv": "I_nett", "abe": "V_main_prt", "explorer100": "Im", "point": "v_east", "abe_surge": "Vc"}[v]
    d.setdefault("limits", {}).setdefault("controls", {})[name] = [-1.0, 1.0]
    return f"limits.controls.{name}"


def _mut_current_kind(d: dict, v: str, g: str, rng: Any) -> str:
    d["current"] = {"kind": "tidel", "amplitude_m_s": 0.1}
    return "current.kind"


def _mut_current_key(d: dict, v: str, g: str, rng: Any) -> str:
    d["current"] = {"kind": "uniform", "east": 0.1}
    return "current.east"


def _mut_vortex_core(d: dict, v: str, g: str, rng: Any) -> str:
    d["current"] = {"kind": "vortex", "x_m": 0.0, "y_m": 0.0, "core_radius_m": -20.0, "peak_speed_m_s": 0.1}
    return "current.core_radius_m"


def _mut_tidal_amplitude(d: dict, v: str, g: str, rng: Any) -> str:
    d["current"] = {"kind": "tidal", "amplitude_m_s": -0.1}
    return "current.amplitude_m_s"


def _mut_missing_grid(d: dict, v: str, g: str, rng: Any) -> str:
    d["current"] = {"kind": "gridded", "path": "no_such_current.nc"}
    return "current.path"


def _mut_time_fixed(d: dict, v: str, g: str, rng: Any) -> str:
    t = d["timing"]
    upper = t.get("duration_s") if t.get("mode", "fixed") == "fixed" else (t.get("max_s") or t.get("deadline_s"))
    d["timing"] = {"mode": "fixed", "duration_s": float(upper)}
    d["objective"] = {"kind": "time"}
    return "objective.kind"


def _mut_missing_timing(d: dict, v: str, g: str, rng: Any) -> str:
    d.pop("timing", None)
    d.pop("objective", None)
    return "timing"


def _mut_free_no_max(d: dict, v: str, g: str, rng: Any) -> str:
    d["timing"] = {"mode": "free"}
    return "timing.max_s"


def _mut_track_vehicle(d: dict, v: str, g: str, rng: Any) -> str:
    d["vehicle"] = {"id": "muv"}
    return "vehicle.id"


def _mut_track_profile(d: dict, v: str, g: str, rng: Any) -> str:
    d["geometry"]["profile"] = [[0.0, 0.0], [10.0, 0.3], [5.0, 0.0]]
    return "velocity_track.profile[2]"


def _mut_schema_version(d: dict, v: str, g: str, rng: Any) -> str:
    d["schema_version"] = "2"
    return "schema_version"


def _mut_intervals(d: dict, v: str, g: str, rng: Any) -> str:
    d["planner"] = {"intervals": 2}
    return "planner.intervals"


def _mut_bad_name(d: dict, v: str, g: str, rng: Any) -> str:
    d["name"] = "bad/name"
    return "name"


def _mut_depth_and_altitude(d: dict, v: str, g: str, rng: Any) -> str:
    d["depth_m"], d["altitude_m"] = 100.0, 5.0
    return "altitude_m"


def _mut_wrong_option(d: dict, v: str, g: str, rng: Any) -> str:
    d["vehicle"]["options"] = {"yaw_drive": "rudder"}
    return "vehicle.options.yaw_drive"


_MUTATORS: tuple[tuple[str, Callable[[dict, str, str], bool], Callable[..., str]], ...] = (
    ("negative duration", lambda d, v, g: g in ("transit", "route"), _mut_negative_duration),
    ("unknown top-level key", lambda d, v, g: True, _mut_unknown_top_key),
    ("unknown geometry key", lambda d, v, g: g in ("transit", "route"), _mut_unknown_geometry_key),
    ("keep-out contains the goal", lambda d, v, g: g in ("transit", "route") and v != "abe_surge", _mut_keep_out_goal),
    ("keep-out contains the station", lambda d, v, g: g == "station_keeping" and v != "abe_surge",
     _mut_keep_out_station),
    ("bad thruster id", lambda d, v, g: v in ("abe", "abe_surge"), _mut_bad_thruster),
    ("thruster on a vehicle without one", lambda d, v, g: v in ("muv", "point", "explorer100"),
     _mut_thruster_not_taken),
    ("unknown vehicle", lambda d, v, g: True, _mut_unknown_vehicle),
    ("unknown parameter override", lambda d, v, g: True, _mut_unknown_override),
    ("negative line spacing", lambda d, v, g: g == "survey", _mut_negative_spacing),
    ("two-vertex polygon", lambda d, v, g: g == "survey", _mut_survey_polygon),
    ("reversed arrival window", lambda d, v, g: g == "route", _mut_reversed_window),
    ("arrival after the end", lambda d, v, g: g == "route", _mut_window_after_end),
    ("zero station radius", lambda d, v, g: g == "station_keeping", _mut_zero_radius),
    ("operating area on a station", lambda d, v, g: g == "station_keeping", _mut_station_area),
    ("y on a 1-D vehicle", lambda d, v, g: v == "abe_surge" and g in ("transit", "route"), _mut_y_on_line),
    ("heading on the point vehicle", lambda d, v, g: v == "point" and g in ("transit", "route"), _mut_point_heading),
    ("start speed on the point vehicle", lambda d, v, g: v == "point" and g in ("transit", "route"),
     _mut_point_speed),
    ("unknown control name", lambda d, v, g: g != "velocity_track", _mut_control_name),
    ("unknown current kind", lambda d, v, g: True, _mut_current_kind),
    ("unknown current parameter", lambda d, v, g: True, _mut_current_key),
    ("negative vortex core", lambda d, v, g: True, _mut_vortex_core),
    ("negative tidal amplitude", lambda d, v, g: True, _mut_tidal_amplitude),
    ("missing gridded file", lambda d, v, g: True, _mut_missing_grid),
    ("time objective with fixed timing", lambda d, v, g: g in ("transit", "route"), _mut_time_fixed),
    ("missing timing", lambda d, v, g: g in ("transit", "route"), _mut_missing_timing),
    ("free timing without max_s", lambda d, v, g: g in ("transit", "route"), _mut_free_no_max),
    ("velocity track on the mUV", lambda d, v, g: g == "velocity_track", _mut_track_vehicle),
    ("profile times decrease", lambda d, v, g: g == "velocity_track", _mut_track_profile),
    ("schema version 2", lambda d, v, g: True, _mut_schema_version),
    ("two mesh intervals", lambda d, v, g: True, _mut_intervals),
    ("name with a slash", lambda d, v, g: True, _mut_bad_name),
    ("depth and altitude", lambda d, v, g: g != "survey", _mut_depth_and_altitude),
    ("unknown yaw drive", lambda d, v, g: v == "muv", _mut_wrong_option),
)


# ---------------------------------------------------------------------------------------------
# data files


def prepare_data_dir(path: str | os.PathLike[str]) -> Path:
    """Write the campaign's gridded currents into ``path`` (idempotent) and copy the shipped one."""
    from models.currents import SumCurrent, TidalCurrent, UniformCurrent, VortexCurrent, write_netcdf

    root = Path(path)
    root.mkdir(parents=True, exist_ok=True)
    steady = root / GRID_STEADY
    if not steady.exists():
        xy = np.arange(-GRID_HALF_WIDTH_M, GRID_HALF_WIDTH_M + 1.0, 40.0)
        f = SumCurrent((UniformCurrent(east_m_s=0.05, north_m_s=0.03),
                        VortexCurrent.from_peak_speed(x_m=60.0, y_m=-40.0, core_radius_m=80.0, peak_speed_m_s=0.10)))
        _atomic_write(steady, lambda p: write_netcdf(f, p, xy, xy.copy(), dtype="float32"))
    tidal = root / GRID_TIDAL
    if not tidal.exists():
        xy = np.arange(-GRID_HALF_WIDTH_M, GRID_HALF_WIDTH_M + 1.0, 80.0)
        t = np.arange(0.0, 7200.0 + 1.0, 600.0)
        f2 = SumCurrent((UniformCurrent(east_m_s=-0.04, north_m_s=0.02),
                         TidalCurrent(amplitude_m_s=0.12, direction_deg=30.0, period_s=7200.0, phase_rad=0.5)))
        _atomic_write(tidal, lambda p: write_netcdf(f2, p, xy, xy.copy(), t, dtype="float32"))
    shipped = root / SHIPPED_GRID
    if not shipped.exists():
        from api.service import library_dir

        _atomic_write(shipped, lambda p: shutil.copyfile(library_dir() / "data" / SHIPPED_GRID, p))
    return root


def _atomic_write(target: Path, write: Callable[[Path], Any]) -> None:
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    write(tmp)
    os.replace(tmp, target)


@lru_cache(maxsize=1)
def _default_data_dir() -> Path:
    return prepare_data_dir(Path(tempfile.mkdtemp(prefix="tidepath-campaign-")))


# ---------------------------------------------------------------------------------------------
# the oracle


@dataclass(frozen=True)
class Verdict:
    """The oracle's answer with its reason and the check that decided it."""

    verdict: str
    """"feasible", "infeasible" or "unknown"."""
    reason: str
    check: str
    """necessary / structural / analytic / fine_solve / route_restatement / min_time / none."""
    wall_s: float = 0.0


ORACLE_INTERVALS = 200
"""Mesh of the oracle's conservative solve (the planner's default is 60)."""
SPEED_MARGIN = 1.05
"""The oracle's top speed is its simulated top speed through the water times this."""
def feasibility(case: CampaignCase, *, data_dir: str | os.PathLike[str] | None = None,
                planner: Any = None, solve: bool = True) -> str:
    """Is the mission feasible? "feasible", "infeasible" or "unknown" (see :func:`oracle`)."""
    return oracle(case, data_dir=data_dir, planner=planner, solve=solve).verdict


def oracle(case: CampaignCase, *, data_dir: str | os.PathLike[str] | None = None,
           planner: Any = None, solve: bool = True, plan: Any = None) -> Verdict:
    """An independent feasibility verdict for a valid case (invalid cases are "unknown").

    What it does, in order; the first check that decides wins:

    1. **Necessary conditions** (milliseconds). The vehicle's top speed through the water is
       found by *simulating* the exact (unsmoothed) model from rest at full forward and full
       reverse command (within the mission's control limits) - not by the planner's
       steady-state NLP; ABE's athwartship thrusters add their sway speed in quadrature (it
       can crab); limits.max_speed_m_s caps the surge. With that speed x 1.05 (v) and the
       current sampled on a grid over the region a path could visit (c): a path through the
       fixed points longer than (v + c) T, waypoints that cannot be met within their
       windows, or - for a current uniform in space, exactly - a water-relative displacement
       |d - int c dt| above v T are infeasible; so is a station whose current everywhere
       near it beats v, and a closed survey in a uniform current faster than v.
    2. **Structural.** Explorer100 runs forward only (u >= 0, n >= 0, no astern thrust) and
       drag never brings u back to exactly 0 in finite time, so a mission that ends at rest
       (goal rest, station keeping, survey) allows no motion through the water at all: it is
       feasible only by drifting, which the oracle integrates (a passive particle).
    3. **Analytic** (exact). The point vehicle (velocity a control, |v| <= v_max) in a
       current uniform in space, without keep-outs, an operating area or control limits: a
       transit is feasible iff |d - int c dt| <= v_max T for an admissible T; a route iff a
       schedule through the windows exists (dynamic programming on a 1 s grid); a station if
       |c| <= v_max throughout (hold the point).
    4. **Witnesses.** A trajectory is a witness of feasibility when the oracle's own checks
       pass (:func:`witness_problems`: boundary values, waypoints and windows, duration,
       control and state bounds, keep-outs, area or radius, speed and power limits, and
       dynamic consistency by RK4 on the unsmoothed model). Candidates, in order: the plan
       the campaign just made (``plan``; its status is not trusted, only its samples), a
       conservative re-plan with the oracle's own Planner (no shared cache or warm start) on
       a 200-interval mesh instead of 60 (a survey is re-stated as a route through the
       oracle's own lawnmower leg ends, so it avoids the survey planner), and for transits and
       routes a minimum-time probe (timing free up to 2 x the bound, objective 'time'): T*
       within the bound is a witness where the vehicle can wait at the goal, and T* > 1.05 x
       the bound is (local) evidence of infeasibility.
    5. Otherwise "unknown". A witness contradicting a necessary or analytic "infeasible" is
       reported as "unknown" with check "conflict" (one of the two is wrong).

    Why it is independent: it never reads the planner's status, reachability test, top
    speed, default mesh or re-simulation; witnesses are re-integrated on the unsmoothed model
    by a different integrator and checked against the mission itself. It shares the physics
    (models and current fields) with the planner, and the conservative re-plan uses the same
    transcription, so a systematic transcription bug could fool both; the necessary,
    structural and analytic checks cannot be fooled that way.
    """
    t0 = time.perf_counter()
    if case.expect != "valid":
        return Verdict("unknown", "invalid mission (not applicable)", "none", 0.0)
    try:
        ctx = _Context.make(case, data_dir)
        decided: tuple[str, str, str] | None = None
        for check in (_necessary, _structural, _analytic):
            v = check(ctx)
            if v is not None:
                decided = (v[0], v[1], check.__name__.strip("_"))
                break
        plan_probs: list[str] | None = None
        if plan is not None and plan.result.trajectory is not None:
            plan_probs = witness_problems(ctx, plan)
        if decided is not None:
            if decided[0] == "infeasible" and plan_probs == []:
                return Verdict("unknown", f"conflict: {decided[2]} says infeasible ({decided[1]}) but the plan passes "
                                          "every witness check", "conflict", time.perf_counter() - t0)
            return Verdict(*decided, time.perf_counter() - t0)
        if plan_probs == []:
            return Verdict("feasible", f"the plan ({plan.document.get('status')}) passes every witness check",
                           "plan_witness", time.perf_counter() - t0)
        first = "" if not plan_probs else f"plan ({plan.document.get('status')}) not a witness: " \
            f"{'; '.join(plan_probs)[:160]}; "
        if not solve:
            return Verdict("unknown", first + "not decided without a solve", "none", time.perf_counter() - t0)
        r = _solve_checks(ctx, planner)
        return Verdict(r[0], first + r[1], r[2], time.perf_counter() - t0)
    except Exception as exc:  # the oracle never decides a verdict by crashing
        return Verdict("unknown", f"oracle error: {type(exc).__name__}: {exc}", "error", time.perf_counter() - t0)


@dataclass
class _Context:
    case: CampaignCase
    mission: Any
    data_dir: Path
    current: Any
    vmax: float
    start: np.ndarray
    points: list[np.ndarray]
    """Fixed points in order: start, waypoints, goal (station: the point twice)."""
    t_lo: float
    t_hi: float
    """Admissible durations [t_lo, t_hi] (s)."""

    @classmethod
    def make(cls, case: CampaignCase, data_dir: Any) -> _Context:
        from api.service import validate_mission
        from missions.parts import build_current

        ddir = Path(data_dir) if data_dir is not None else _default_data_dir()
        m = validate_mission(case.mission)
        cur = build_current(m, data_dir=ddir, mission_dir=ddir)
        g = m.geometry
        start = np.array(m.start.xy_m, dtype=float)
        if g.type == "station_keeping":
            p = np.array([g.point.x_m, g.point.y_m], dtype=float)
            pts = [p, p]
            start = p
        elif g.type in ("transit", "route"):
            pts = [start] + [np.array([w.x_m, w.y_m], float) for w in getattr(g, "waypoints", [])] + \
                  [np.array([g.goal.x_m, g.goal.y_m], float)]
        elif g.type == "survey":
            pts = [start, *(np.asarray(q, float) for q in g.polygon_m)]
        else:
            x0 = g.start_offset_m
            pts = [np.array([x0, 0.0]), np.array([x0, 0.0])]
            start = pts[0]
        own = g.own_duration_s
        t = m.timing
        if own is not None:
            lo = hi = float(own)
        elif t is None:
            lo, hi = 1.0, math.inf
        elif t.mode == "fixed":
            lo = hi = float(t.duration_s)
        else:
            lo = float(t.min_s) if t.min_s is not None else 1.0
            hi = float(t.upper_s) if t.upper_s is not None else math.inf
        return cls(case, m, ddir, cur, _top_speed(m), start, pts, lo, hi)

    @property
    def geometry(self) -> str:
        return self.mission.geometry.type

    def path_length(self) -> float:
        return float(sum(np.linalg.norm(b - a) for a, b in zip(self.points, self.points[1:], strict=False)))

    def spatially_uniform(self) -> bool:
        cur = self.current
        if cur is None:
            return True
        box = self._box(10.0)
        T = self.t_hi if math.isfinite(self.t_hi) else 3600.0
        xs = np.linspace(box[0][0], box[0][1], 5)
        ys = np.linspace(box[1][0], box[1][1], 5)
        X, Y = np.meshgrid(xs, ys)
        pts = np.vstack([X.ravel(), Y.ravel()])
        for t in np.linspace(0.0, T, 4):
            v = np.asarray(cur.velocity(pts, float(t)), dtype=float).reshape(2, -1)
            if np.ptp(v, axis=1).max() > 1e-9:
                return False
        return True

    def _box(self, margin: float) -> tuple[tuple[float, float], tuple[float, float]]:
        p = np.asarray(self.points)
        lo, hi = p.min(axis=0) - margin, p.max(axis=0) + margin
        return ((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])))

    def speed_over(self, margin: float, T: float, *, reduce: str = "max") -> float:
        """Largest (or smallest) current speed over the fixed points' box + margin and [0, T]."""
        if self.current is None:
            return 0.0
        (x0, x1), (y0, y1) = self._box(margin)
        n = 25
        X, Y = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))
        pts = np.vstack([X.ravel(), Y.ravel()])
        vals = []
        for t in np.linspace(0.0, T, 13 if not self.current.steady else 1):
            v = np.asarray(self.current.velocity(pts, float(t)), dtype=float).reshape(2, -1)
            vals.append(np.hypot(v[0], v[1]))
        arr = np.concatenate(vals)
        return float(arr.max() if reduce == "max" else arr.min())

    def reach_current_bound(self, T: float) -> float | None:
        """An upper bound on |c| over every point a path of length <= (v + c) T between the
        fixed points can visit (an ellipse inside the box + (L_max - d) / 2), or None."""
        d = self.path_length()
        margin = 0.5 * self.vmax * T + 10.0
        for _ in range(6):
            c = 1.05 * self.speed_over(margin, T)
            need = 0.5 * max((self.vmax + c) * T - d, 0.0) + 10.0
            if need <= margin:
                return c
            margin = need
        return None

    def displacement_of_current(self, t0: float, t1: float) -> np.ndarray:
        """int_t0^t1 c dt for a current uniform in space (at the start point)."""
        if self.current is None or t1 <= t0:
            return np.zeros(2)
        n = max(9, int(math.ceil((t1 - t0) / 2.0)) | 1)
        ts = np.linspace(t0, t1, n)
        p = np.repeat(self.start[:, None], n, axis=1)
        v = np.column_stack([np.asarray(self.current.velocity(p[:, k:k + 1], float(t)), float).ravel()
                             for k, t in enumerate(ts)])
        return np.trapezoid(v, ts, axis=1) if hasattr(np, "trapezoid") else np.trapz(v, ts, axis=1)


def _mission_key(m: Any) -> tuple:
    v = m.vehicle
    ctrl = tuple(sorted((k, tuple(b)) for k, b in m.limits.controls.items()))
    return (v.id, tuple(sorted(v.overrides.items())), v.thruster, tuple(sorted(v.options.items())), ctrl,
            m.limits.max_speed_m_s)


def _top_speed(m: Any) -> float:
    return _simulated_top_speed(_mission_key(m)) * SPEED_MARGIN


@lru_cache(maxsize=64)
def _simulated_top_speed(key: tuple) -> float:
    """Top speed through the water of the exact model at full command, by forward simulation."""
    from models.catalog import build_vehicle
    from models.simulate import constant, simulate

    vid, overrides, thruster, options, ctrl, max_speed = key
    model = build_vehicle(vid, dict(overrides), thruster=thruster, smoothing_eps=0.0, **dict(options))
    lb, ub = np.array(model.u_lb, float), np.array(model.u_ub, float)
    for name, (lo, hi) in ctrl:
        j = model.control_index(name)
        lb[j], ub[j] = max(lb[j], lo), min(ub[j], hi)
    names = [s.name for s in model.controls]
    if vid == "point":
        vmax = float(model.options["speed_limit_m_s"])
        if names == ["v", "psi"]:
            vmax = min(vmax, max(abs(lb[0]), abs(ub[0])))
        else:
            vmax = min(vmax, math.hypot(max(abs(lb[0]), abs(ub[0])), max(abs(lb[1]), abs(ub[1]))))
        return min(vmax, max_speed) if max_speed is not None else vmax
    surge = {"muv": ["I_net"], "abe": ["V_main_port", "V_main_centre", "V_main_stbd"], "abe_surge": ["V_c"],
             "explorer100": ["I_m"]}[vid]
    idx = [names.index(n) for n in surge]

    def run(u: np.ndarray, state: int) -> float:
        tr = simulate(model, np.zeros(model.nx), constant(u.tolist()), 200.0, dt_s=0.1, substeps=4)
        return float(np.max(np.abs(tr.x[:, state])))

    best = 0.0
    for bound in (ub, lb):
        u = np.zeros(model.nu)
        u[idx] = bound[idx]
        if np.any(u != 0):
            best = max(best, run(u, model.surge_index))
    if max_speed is not None:
        best = min(best, max_speed)
    if vid == "abe":  # crabbing: both athwartship thrusters full, sway speed adds in quadrature
        sway = [names.index("V_athwart_fwd"), names.index("V_athwart_aft")]
        u = np.zeros(model.nu)
        u[sway] = ub[sway]
        best = math.hypot(best, run(u, model.state_index("v_r")))
    return best


def _necessary(ctx: _Context) -> tuple[str, str] | None:
    g = ctx.geometry
    v = ctx.vmax
    if g in ("transit", "route"):
        Ts = _durations(ctx)
        if ctx.spatially_uniform():
            ok = False
            for T in Ts:
                need = float(np.linalg.norm(ctx.points[-1] - ctx.points[0] - ctx.displacement_of_current(0.0, T)))
                if g == "transit" and need <= v * T * 1.02 + 1e-6:
                    ok = True
                    break
                if g == "route":
                    ok = True
                    break
            if not ok:
                T = Ts[-1]
                need = float(np.linalg.norm(ctx.points[-1] - ctx.points[0] - ctx.displacement_of_current(0.0, T)))
                return "infeasible", (f"water-relative displacement {need:.1f} m exceeds {v:.3g} m/s x {T:g} s "
                                      f"= {v * T:.1f} m (current uniform in space, integrated exactly)")
        T = Ts[-1]
        c = ctx.reach_current_bound(T)
        if c is not None:
            d = ctx.path_length()
            if d > (v + c) * T * 1.02:
                return "infeasible", (f"path through the fixed points is {d:.1f} m; at most ({v:.3g} + {c:.3g}) m/s x "
                                      f"{T:g} s = {(v + c) * T:.1f} m can be covered")
            windows = _window_bound_violation(ctx, v + c)
            if windows is not None:
                return "infeasible", windows
        return None
    if g == "station_keeping":
        D = ctx.t_hi
        cmin = ctx.speed_over(ctx.mission.geometry.radius_m, D, reduce="min")
        if cmin > v * 1.02:
            return "infeasible", (f"the current near the station is at least {cmin:.3g} m/s, above the top speed "
                                  f"through the water {v:.3g} m/s: the vehicle cannot hold the point")
        if ctx.spatially_uniform():
            drift = float(np.linalg.norm(ctx.displacement_of_current(0.0, D)))
            if drift > v * D * 1.02:
                return "infeasible", (f"returning to the point needs {drift / D:.3g} m/s through the water on "
                                      f"average, above {v:.3g} m/s")
        return None
    if g == "survey":
        sv = ctx.mission.geometry
        if sv.return_to_start and ctx.spatially_uniform() and ctx.current is not None:
            T = min(ctx.t_hi, 86400.0) if math.isfinite(ctx.t_hi) else 3600.0
            cmin = ctx.speed_over(0.0, T, reduce="min")
            if cmin > v * 1.02:
                return "infeasible", f"a closed survey in a uniform current of {cmin:.3g} m/s > top speed {v:.3g} m/s"
        cmin = ctx.speed_over(0.0, 1.0, reduce="min")
        if cmin > v * 1.02 and ctx.spatially_uniform():
            return "infeasible", (f"the current ({cmin:.3g} m/s) beats the top speed {v:.3g} m/s: the legs against it "
                                  "cannot be flown")
        return None
    if g == "velocity_track":
        # the end position is free, so only a current uniform in space decides
        if ctx.current is not None and ctx.spatially_uniform():
            T = ctx.t_hi
            prof = ctx.mission.geometry.reference()
            if prof[-1][1] == 0.0:
                # v = 0 over ground at T is impossible if |c_east| > v on a stretch before T: thrust
                # against the current cannot stop the drift (v' > 0 for 0 <= v < |c| - v_max)
                c_end = float(np.min(np.abs([np.asarray(ctx.current.velocity(ctx.start, float(t)), float).ravel()[0]
                                             for t in np.linspace(T - 5.0, T, 11)])))
                if c_end > v * 1.02:
                    return "infeasible", (f"ending at rest over ground against {c_end:.3g} m/s of current needs more "
                                          f"than the top speed {v:.3g} m/s through the water")
        return None
    return None


def _durations(ctx: _Context) -> list[float]:
    lo, hi = ctx.t_lo, ctx.t_hi
    if lo == hi:
        return [hi]
    return [float(t) for t in np.linspace(lo, hi, 60)]


def _window_bound_violation(ctx: _Context, speed: float) -> str | None:
    g = ctx.mission.geometry
    if g.type != "route":
        return None
    cum = np.concatenate([[0.0], np.cumsum([np.linalg.norm(b - a) for a, b in zip(ctx.points, ctx.points[1:],
                                                                                  strict=False)])])
    T = ctx.t_hi
    for i, w in enumerate(g.waypoints, start=1):
        if w.arrive_before_s is not None and cum[i] > speed * w.arrive_before_s * 1.02:
            return (f"waypoints[{i - 1}] is {cum[i]:.1f} m along the route, more than {speed:.3g} m/s x "
                    f"arrive_before_s {w.arrive_before_s:g} s")
        if w.arrive_after_s is not None and cum[-1] - cum[i] > speed * (T - w.arrive_after_s) * 1.02:
            return (f"after waypoints[{i - 1}] (not before {w.arrive_after_s:g} s) {cum[-1] - cum[i]:.1f} m remain, "
                    f"more than {speed:.3g} m/s x {T - w.arrive_after_s:g} s")
    return None


def _structural(ctx: _Context) -> tuple[str, str] | None:
    if ctx.mission.vehicle.id != "explorer100":
        return None
    g = ctx.mission.geometry
    ends_at_rest = g.type in ("station_keeping", "survey") or (g.type in ("transit", "route") and g.goal.rest)
    if not ends_at_rest:
        return None
    why = ("Explorer100 runs forward only (u >= 0, n >= 0) and drag alone never brings u back to 0 in finite "
           "time, so ending at rest allows no motion through the water at all")
    if g.type != "station_keeping":
        return "infeasible", why + f"; the {g.type} must move"
    # drift at rest: a passive particle from the point
    p = ctx.start.copy()
    D = ctx.t_hi
    n = int(max(50, D / 1.0))
    dt = D / n
    far = 0.0
    for k in range(n):
        if ctx.current is None:
            break
        t = k * dt
        k1 = np.asarray(ctx.current.velocity(p[:, None], t), float).ravel()
        k2 = np.asarray(ctx.current.velocity((p + 0.5 * dt * k1)[:, None], t + 0.5 * dt), float).ravel()
        k3 = np.asarray(ctx.current.velocity((p + 0.5 * dt * k2)[:, None], t + 0.5 * dt), float).ravel()
        k4 = np.asarray(ctx.current.velocity((p + dt * k3)[:, None], t + dt), float).ravel()
        p = p + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        far = max(far, float(np.linalg.norm(p - ctx.start)))
    end = float(np.linalg.norm(p - ctx.start))
    if end <= 1e-3 and far <= g.radius_m:
        return "feasible", why + f"; drifting at rest ends {end:.2g} m from the point, within the radius"
    return "infeasible", why + f"; drifting at rest ends {end:.3g} m from the point"


def _analytic(ctx: _Context) -> tuple[str, str] | None:
    m = ctx.mission
    if m.vehicle.id != "point" or m.limits.keep_out or m.limits.operating_area is not None or m.limits.controls:
        return None
    if not ctx.spatially_uniform():
        return None
    v = _simulated_top_speed(_mission_key(m))  # exact for the kinematic vehicle (no margin)
    g = m.geometry
    if g.type == "transit":
        for T in _durations(ctx):
            need = float(np.linalg.norm(ctx.points[-1] - ctx.points[0] - ctx.displacement_of_current(0.0, T)))
            if need <= v * T * (1 - 1e-3):
                return "feasible", f"Zermelo: |d - int c dt| = {need:.2f} m <= {v:g} m/s x {T:g} s"
        return "infeasible", "Zermelo: no admissible T with |d - int c dt| <= v_max T"
    if g.type == "station_keeping":
        cmax = ctx.speed_over(0.0, ctx.t_hi)
        if cmax <= v * (1 - 1e-3):
            return "feasible", f"the current ({cmax:.3g} m/s at most) is below {v:g} m/s: hold the point"
        return None
    if g.type == "route":
        return _route_schedule(ctx, v)
    return None


def _route_schedule(ctx: _Context, v: float) -> tuple[str, str]:
    """Exact for a kinematic vehicle in a current uniform in space: is there a schedule
    t_1 < ... < t_n < T through the windows with |d_i - int c| <= v (t_i - t_(i-1))?"""
    g = ctx.mission.geometry
    T_hi = ctx.t_hi
    dt = 1.0
    grid = np.arange(0.0, T_hi + 0.5 * dt, dt)
    n = grid.size
    # cumulative current displacement at the grid times
    if ctx.current is None:
        C = np.zeros((n, 2))
    else:
        p = np.repeat(ctx.start[:, None], n, axis=1)
        vel = np.column_stack([np.asarray(ctx.current.velocity(p[:, k:k + 1], float(t)), float).ravel()
                               for k, t in enumerate(grid)]).T
        C = np.vstack([np.zeros(2), np.cumsum(0.5 * (vel[1:] + vel[:-1]) * dt, axis=0)])
    reach = np.zeros(n, dtype=bool)
    reach[0] = True
    pts = ctx.points
    windows = [(w.arrive_after_s, w.arrive_before_s) for w in g.waypoints] + [(None, None)]
    for i in range(1, len(pts)):
        d = pts[i] - pts[i - 1]
        nxt = np.zeros(n, dtype=bool)
        src = np.flatnonzero(reach)
        if src.size == 0:
            break
        for a in src:
            tau = grid[a + 1:] - grid[a]
            need = np.linalg.norm(d[None, :] - (C[a + 1:] - C[a]), axis=1)
            ok = need <= v * tau * (1 - 1e-3) + 1e-9
            nxt[a + 1:] |= ok
        lo, hi = windows[i - 1]
        if lo is not None:
            nxt &= grid >= lo
        if hi is not None:
            nxt &= grid <= hi
        reach = nxt
    admissible = (grid >= ctx.t_lo - 1e-9) & (grid <= T_hi + 1e-9)
    if ctx.t_lo == ctx.t_hi:
        admissible = np.isclose(grid, T_hi)
        # a fixed end: arriving earlier and holding position works when the current is weaker than v
        cmax = ctx.speed_over(0.0, T_hi)
        if cmax < v * (1 - 1e-3) and np.any(reach):
            return "feasible", f"schedule through the windows exists; hold at the goal in {cmax:.3g} m/s < {v:g} m/s"
    if np.any(reach & admissible):
        return "feasible", "a schedule through every window exists (kinematic vehicle, uniform current)"
    return "infeasible", "no schedule meets every arrival window and the end time (exact on a 1 s grid)"


def _solve_checks(ctx: _Context, planner: Any) -> tuple[str, str, str]:
    """Conservative solves: a fine mesh (or a survey's route restatement), then a min-time probe."""
    from api.service import new_planner

    pl = planner or new_planner()
    g = ctx.geometry
    if g == "survey":
        doc = _route_restatement(ctx)
        check = "route_restatement"
    else:
        doc = copy.deepcopy(ctx.case.mission)
        doc["planner"] = {**doc.get("planner", {}), "intervals": ORACLE_INTERVALS}
        check = "fine_solve"
    ok, why = _solve_witness(ctx, doc, pl)
    if ok:
        return "feasible", f"{check}: {why}", check
    if g not in ("transit", "route"):
        return "unknown", f"{check}: {why}", check
    bound = ctx.t_hi
    probe = copy.deepcopy(ctx.case.mission)
    probe["timing"] = {"mode": "free", "max_s": _r(2.0 * bound, 1)}
    if ctx.t_lo > 1.0:
        probe["timing"]["min_s"] = ctx.t_lo
    probe["objective"] = {"kind": "time"}
    probe["planner"] = {"intervals": ORACLE_INTERVALS}
    ok2, why2, T_star = _min_time(ctx, probe, pl)
    if ok2 and T_star is not None:
        if T_star > 1.05 * bound:
            return "infeasible", (f"{check}: {why}; min_time: the least duration found is {T_star:.1f} s "
                                  f"> 1.05 x {bound:g} s (evidence, not proof)"), "min_time"
        fixed = ctx.t_lo == ctx.t_hi
        can_wait = ctx.current is None or ctx.speed_over(0.0, bound) < 0.8 * ctx.vmax / SPEED_MARGIN
        explorer = ctx.mission.vehicle.id == "explorer100"
        if T_star <= bound * (1 + 1e-3) and (not fixed or (can_wait and not explorer)):
            return "feasible", f"min_time: reaches the goal in {T_star:.1f} s <= {bound:g} s ({why2})", "min_time"
        return "unknown", (f"{check}: {why}; min_time: {T_star:.1f} s <= {bound:g} s, but the fixed end needs "
                           "waiting the oracle cannot vouch for"), "min_time"
    return "unknown", f"{check}: {why}; min_time: {why2}", "min_time"


def _route_restatement(ctx: _Context) -> dict:
    """The survey as a route through its lawnmower's leg ends (the oracle's own pattern)."""
    m = ctx.mission
    sv = m.geometry
    poly = np.asarray(sv.polygon_m, float)
    phi = math.radians(float(sv.orientation_deg)) if sv.orientation_deg != "auto" else _long_side_angle(poly)
    e = np.array([math.cos(phi), math.sin(phi)])
    nrm = np.array([-e[1], e[0]])
    a_min, a_max = float((poly @ e).min()), float((poly @ e).max())
    b_min, b_max = float((poly @ nrm).min()), float((poly @ nrm).max())
    k = max(1, math.ceil((b_max - b_min) / sv.line_spacing_m - 1e-9))
    offs = [b_min + (j + 0.5) * (b_max - b_min) / k for j in range(k)]
    ends: list[np.ndarray] = []
    for j, b in enumerate(offs):
        p0, p1 = a_min * e + b * nrm, a_max * e + b * nrm
        ends.extend([p0, p1] if j % 2 == 0 else [p1, p0])
    start = np.array(m.start.xy_m)
    if float(np.linalg.norm(ends[-1] - start)) < float(np.linalg.norm(ends[0] - start)):
        ends = ends[::-1]
    goal = start if sv.return_to_start else ends.pop()
    legs = sum(float(np.linalg.norm(b - a)) for a, b in zip([start, *ends], [*ends, goal], strict=False))
    bound = ctx.t_hi if math.isfinite(ctx.t_hi) else 2.0 * legs / sv.survey_speed_m_s
    doc = copy.deepcopy(ctx.case.mission)
    doc["name"] = (doc["name"] + "_route")[:100]
    doc["timing"] = {"mode": "deadline", "deadline_s": _r(bound, 0)}
    doc["objective"] = {"kind": "energy"}
    doc["planner"] = {"intervals": ORACLE_INTERVALS}
    geo = doc.pop("geometry")
    if "altitude_m" in geo and "depth_m" not in doc:
        doc["altitude_m"] = geo["altitude_m"]
    doc["geometry"] = {"type": "route", "waypoints": [{"x_m": _r(p[0], 3), "y_m": _r(p[1], 3)} for p in ends],
                       "goal": {"x_m": _r(goal[0], 3), "y_m": _r(goal[1], 3), "rest": True}}
    return doc


def _long_side_angle(poly: np.ndarray) -> float:
    edges = np.roll(poly, -1, axis=0) - poly
    k = int(np.argmax(np.linalg.norm(edges, axis=1)))
    return math.atan2(edges[k, 1], edges[k, 0])


def _solve_witness(ctx: _Context, doc: dict, planner: Any) -> tuple[bool, str]:
    from api.service import plan_mission

    out = plan_mission(doc, planner=planner, data_dir=ctx.data_dir, mission_dir=ctx.data_dir)
    d = out.document
    if out.result.trajectory is None:
        return False, f"status {d.get('status')}, no trajectory ({'; '.join(d.get('diagnosis') or [])[:160]})"
    probs = witness_problems(ctx, out)
    if probs:
        return False, f"status {d.get('status')}; not a witness: {'; '.join(probs)[:240]}"
    return True, f"status {d.get('status')}, the oracle's checks pass"


def _min_time(ctx: _Context, doc: dict, planner: Any) -> tuple[bool, str, float | None]:
    from api.service import plan_mission

    out = plan_mission(doc, planner=planner, data_dir=ctx.data_dir, mission_dir=ctx.data_dir)
    d = out.document
    if out.result.trajectory is None:
        return False, f"status {d.get('status')}, no trajectory", None
    # the probe's own timing (free up to 2x) is checked by the probe's mission; the rest as a witness
    probs = witness_problems(ctx, out, check_duration=False)
    if probs:
        return False, f"status {d.get('status')}; not a witness: {'; '.join(probs)[:200]}", None
    return True, f"status {d.get('status')}, checks pass", float(out.result.trajectory.t_s[-1] - out.ocp.t0_s)


WITNESS_POSITION_M = 0.05
"""A witness reaches every fixed point (start, waypoints, goal) within this distance."""


def witness_problems(ctx: _Context, out: Any, *, check_duration: bool = True) -> list[str]:
    """Why a plan's trajectory is not a witness of feasibility ([] if it is one).

    The oracle's own checks, on the plan's samples: every boundary value and waypoint, the
    duration bound, control and state bounds, keep-outs, the operating area or station
    radius, speed and power limits, and dynamic consistency - each sample interval
    integrated with RK4 on the *unsmoothed* model from the sampled state under linearly
    interpolated controls; the position defects summed over the horizon must stay within
    max(0.5 m, 0.5 % of the path). Local (not open-loop) integration, because the planar ABE
    is open-loop unstable: summed local defects bound how far a vehicle that corrects at
    every sample ends from the plan.
    """
    from missions.parts import build_vehicle_model

    tr = out.result.trajectory
    ocp = out.ocp
    if tr is None:
        return ["no trajectory"]
    m = ctx.mission
    model = build_vehicle_model(out.mission, smoothing=False)
    t = np.asarray(tr.t_s, float)
    x = np.asarray(tr.x, float)
    u = np.asarray(tr.u, float)
    probs: list[str] = []
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        return ["non-finite states or controls"]
    dur = float(t[-1] - t[0])
    if np.any(np.diff(t) < -1e-9):  # a phase of negative duration: the path is flown backwards in time
        probs.append(f"time runs backwards (a step of {float(np.min(np.diff(t))):.3g} s)")
    if check_duration and (dur > ctx.t_hi * (1 + 1e-6) + 1e-6 or dur < ctx.t_lo * (1 - 1e-6) - 1e-6):
        probs.append(f"duration {dur:.2f} s outside [{ctx.t_lo:g}, {ctx.t_hi:g}] s")
    names = [s.name for s in model.states]
    units = [s.unit for s in model.states]

    def tol(i: int) -> float:
        return WITNESS_POSITION_M if units[i] == "m" else 0.01 * max(1.0, abs(float(np.ptp(x[:, i]))))

    for where, row, bvals in (("start", x[0], ocp.initial.values), ("end", x[-1], ocp.final.values)):
        for name, val in bvals.items():
            i = names.index(name)
            if abs(row[i] - float(val)) > tol(i):
                probs.append(f"{where} {name} = {row[i]:.4g}, not {float(val):.4g}")
    x_lb, x_ub, u_lb, u_ub = ocp.bounds()
    for j, s in enumerate(model.controls):
        span = (u_ub[j] - u_lb[j]) if np.isfinite(u_ub[j] - u_lb[j]) else 1.0
        if np.any(u[:, j] < u_lb[j] - 1e-4 * span) or np.any(u[:, j] > u_ub[j] + 1e-4 * span):
            probs.append(f"control {s.name} outside [{u_lb[j]:g}, {u_ub[j]:g}]")
    for i, s in enumerate(model.states):
        lo, hi = x_lb[i], x_ub[i]
        span = (hi - lo) if np.isfinite(hi - lo) else max(1.0, abs(lo) if np.isfinite(lo) else abs(hi))
        below = np.isfinite(lo) and x[:, i].min() < lo - 0.01 * span
        if below or (np.isfinite(hi) and x[:, i].max() > hi + 0.01 * span):
            probs.append(f"state {s.name} outside [{lo:g}, {hi:g}]")
    if model.position_index is not None:
        ix, iy = model.position_index
        px = x[:, ix]
        py = x[:, iy] if iy is not None else np.zeros_like(px)
        last = 0
        for k, w in enumerate(ocp.waypoints):
            dist = np.hypot(px[last:] - w.position_m[0], py[last:] - w.position_m[1])
            j = int(np.argmin(dist))
            if dist[j] > WITNESS_POSITION_M:
                probs.append(f"misses waypoint {k} by {dist[j]:.3g} m")
                continue
            last += j
            if w.window_s is not None:
                tk = float(t[last] - t[0])
                lo_w, hi_w = w.window_s
                if (lo_w is not None and tk < lo_w - 1.0) or (hi_w is not None and tk > hi_w + 1.0):
                    probs.append(f"passes waypoint {k} at {tk:.1f} s, outside its window {w.window_s}")
        lim = m.limits
        if m.geometry.takes_path_limits:
            for k, zone in enumerate(lim.keep_out):
                if zone.circle is not None:
                    c = zone.circle
                    worst = float(c.radius_m - np.min(np.hypot(px - c.center_m[0], py - c.center_m[1])))
                    if worst > WITNESS_POSITION_M:
                        probs.append(f"enters keep_out[{k}] by {worst:.3g} m")
            area = lim.operating_area
            if area is not None:
                from missions.schema.polygons import distance_to_polygon_edge_m, point_in_polygon

                bad = [k for k in range(0, len(px), max(1, len(px) // 200))
                       if not point_in_polygon((px[k], py[k]), area.polygon)
                       or distance_to_polygon_edge_m((px[k], py[k]), area.polygon) < area.margin_m - WITNESS_POSITION_M]
                if bad:
                    probs.append(f"leaves the operating area (first at t = {t[bad[0]] - t[0]:.1f} s)")
        if m.geometry.type == "station_keeping":
            g = m.geometry
            r = float(np.max(np.hypot(px - g.point.x_m, py - g.point.y_m)))
            if r > g.radius_m + WITNESS_POSITION_M:
                probs.append(f"leaves the station radius {g.radius_m:g} m (to {r:.3g} m)")
    if m.limits.max_power_W is not None and float(np.max(tr.power_W[:, 0])) > 1.01 * m.limits.max_power_W:
        probs.append(f"power {float(np.max(tr.power_W[:, 0])):.3g} W above max_power_W")
    speed_cap = m.limits.max_speed_m_s
    if model.surge_index is not None and speed_cap is not None and \
            float(np.max(x[:, model.surge_index])) > 1.01 * speed_cap:
        probs.append(f"surge {float(np.max(x[:, model.surge_index])):.3g} m/s above max_speed_m_s")
    if model.id == "point":
        sp = np.hypot(u[:, 0], u[:, 1]) if [s.name for s in model.controls] == ["v_e", "v_n"] else np.abs(u[:, 0])
        if float(sp.max()) > 1.01 * float(model.options["speed_limit_m_s"]):
            probs.append(f"speed through the water {float(sp.max()):.3g} m/s above the limit")
    defect = _summed_position_defect(model, ocp.current, t, x, u)
    budget = max(0.5, 0.005 * ctx.path_length())
    if defect is None or not math.isfinite(defect):
        probs.append("dynamics re-integration failed")
    elif defect > budget:
        probs.append(f"summed local position defect {defect:.3g} m > {budget:.3g} m (exact model, RK4)")
    return probs


DEFECT_STEP_S = {"explorer100": 0.025}
"""Largest RK4 step of the witness re-integration (s), by vehicle (default 0.1 s). Explicit
RK4 is stable for steps up to 2.8 / |lambda_max|: about 0.09 s for Explorer100 at speed
(|lambda| 32 1/s) and 0.4 s for the mUV and ABE (7 1/s), so these leave a margin of 3-4 (plan
samples can be seconds apart)."""
DEFECT_STEP_DEFAULT_S = 0.1


def _summed_position_defect(model: Any, current: Any, t: np.ndarray, x: np.ndarray, u: np.ndarray,
                            substeps: int | None = None) -> float | None:
    """Sum over sample intervals of |position(RK4 from x_k) - position x_(k+1)| (m).

    The controls between two samples are reconstructed three ways - linear between them, held
    at the left sample, held at the right one (a collocation interval's controls belong to its
    right end, and a survey's legs start with a jump to the leg's steady command) - and each
    interval keeps the smallest defect: any of them is an admissible control (within bounds
    when the samples are), so the piecewise choice is a control a vehicle could fly.
    """
    h = np.diff(t)
    keep = h > 1e-9
    if not np.any(keep):
        return None
    pos = model.position_index
    if pos is None:
        return 0.0
    X0_all = x[:-1][keep].T.copy()
    X1_all = x[1:][keep].T
    Ua_all, Ub_all = u[:-1][keep].T, u[1:][keep].T
    T0_all, H_all = t[:-1][keep], h[keep]
    f = model.dynamics
    ix, iy = pos
    step = DEFECT_STEP_S.get(model.id, DEFECT_STEP_DEFAULT_S)

    def integrate(idx: np.ndarray, U0: np.ndarray, U1: np.ndarray) -> np.ndarray:
        X, X1, T0, H = X0_all[:, idx].copy(), X1_all[:, idx], T0_all[idx], H_all[idx]
        n = idx.size
        steps = substeps or max(2, math.ceil(float(np.max(H)) / step))
        ds = 1.0 / steps

        def rhs(Xs: np.ndarray, tau: float) -> np.ndarray:
            Us = U0 + (U1 - U0) * tau
            if current is None:
                vc = np.zeros((2, n))
            else:
                p = np.vstack([Xs[ix], Xs[iy] if iy is not None else np.zeros(n)])
                vc = np.asarray(current.velocity(p, T0 + tau * H), float).reshape(2, n)
            return np.asarray(f(Xs, Us, vc), float).reshape(model.nx, n)

        with np.errstate(all="ignore"):
            for k in range(steps):
                a = k * ds
                k1 = rhs(X, a)
                k2 = rhs(X + 0.5 * ds * H * k1, a + 0.5 * ds)
                k3 = rhs(X + 0.5 * ds * H * k2, a + 0.5 * ds)
                k4 = rhs(X + ds * H * k3, a + ds)
                X = X + ds * H / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        dx = X[ix] - X1[ix]
        dy = (X[iy] - X1[iy]) if iy is not None else np.zeros(n)
        d = np.hypot(dx, dy)
        return np.where(np.isfinite(d), d, np.inf)

    idx = np.arange(X0_all.shape[1])
    best = integrate(idx, Ua_all, Ub_all)
    worse = idx[best > 1e-3]  # only there try the held controls
    if worse.size:
        ua, ub = Ua_all[:, worse], Ub_all[:, worse]
        best[worse] = np.minimum(best[worse], np.minimum(integrate(worse, ua, ua), integrate(worse, ub, ub)))
    return float(np.sum(best))


# ---------------------------------------------------------------------------------------------
# the harness


@dataclass
class CaseResult:
    """What one case gave (plain data)."""

    name: str
    expect: str
    tags: tuple[str, ...]
    status: str
    """The plan's status; "refused" when validation refused the mission; "crash" on an
    exception; "timeout" when the plan took longer than the harness's plan_timeout_s."""
    success: bool = False
    wall_s: float = 0.0
    iterations: int | None = None
    goal_error_m: float | None = None
    verification_passed: bool | None = None
    verification_source: str | None = None
    """"verification" (the document's section), "accuracy" (tolerance_met) or None."""
    verification_failures: list[str] = field(default_factory=list)
    diagnosis: list[str] = field(default_factory=list)
    message: str = ""
    refused_fields: list[str] = field(default_factory=list)
    refused_lines: list[str] = field(default_factory=list)
    invalid_field: str | None = None
    error: str | None = None
    """Exception type and message of a crash (with the last traceback lines)."""
    sanity: list[str] = field(default_factory=list)
    """Problems the harness found in the plan itself (goal, keep-outs, station radius, timing)."""
    oracle: str = "unknown"
    oracle_reason: str = ""
    oracle_check: str = ""
    oracle_wall_s: float = 0.0

    @property
    def crashed(self) -> bool:
        return self.error is not None

    @property
    def refused_as_expected(self) -> bool | None:
        if self.expect != "invalid":
            return None
        return self.status == "refused" and self.invalid_field in self.refused_fields

    @property
    def untrustworthy(self) -> bool:
        """An "optimal" plan that fails its verification, misses the goal by > 5 cm, or looks wrong."""
        if self.status != "optimal":
            return False
        return self.verification_passed is False or \
            (self.goal_error_m is not None and self.goal_error_m > GOAL_TOLERANCE_M) or bool(self.sanity)


@dataclass
class CampaignReport:
    """Every case's result and the summary the issue asks for."""

    results: list[CaseResult]
    wall_s: float
    workers: int
    plan_timeout_s: float | None = None

    def by_status(self) -> dict[str, int]:
        return dict(sorted(Counter(r.status for r in self.results).items()))

    @property
    def crashes(self) -> list[CaseResult]:
        return [r for r in self.results if r.crashed]

    @property
    def timeouts(self) -> list[CaseResult]:
        return [r for r in self.results if r.status == "timeout"]

    @property
    def untrustworthy(self) -> list[CaseResult]:
        return [r for r in self.results if r.untrustworthy]

    @property
    def invalid_mismatches(self) -> list[CaseResult]:
        """Invalid cases not refused, or refused without naming the expected field."""
        return [r for r in self.results if r.expect == "invalid" and not r.crashed and not r.refused_as_expected]

    @property
    def valid_refused(self) -> list[CaseResult]:
        return [r for r in self.results if r.expect == "valid" and r.status == "refused"]

    @property
    def oracle_feasible(self) -> list[CaseResult]:
        return [r for r in self.results if r.expect == "valid" and r.oracle == "feasible"]

    @property
    def feasible_failed(self) -> list[CaseResult]:
        return [r for r in self.oracle_feasible if r.status != "optimal"]

    @property
    def infeasible_but_optimal(self) -> list[CaseResult]:
        return [r for r in self.results if r.oracle == "infeasible" and r.status == "optimal"]

    @property
    def oracle_conflicts(self) -> list[CaseResult]:
        return [r for r in self.results if r.oracle_check == "conflict"]

    @property
    def solved_fraction(self) -> float | None:
        """Share of the oracle-feasible missions planned with status "optimal"."""
        f = self.oracle_feasible
        return None if not f else sum(r.status == "optimal" for r in f) / len(f)

    def summary(self) -> dict[str, Any]:
        valid = [r for r in self.results if r.expect == "valid"]
        planned = [r for r in valid if r.status not in ("refused", "crash")]
        return {
            "cases": len(self.results),
            "valid": len(valid),
            "invalid": len(self.results) - len(valid),
            "by_status": self.by_status(),
            "crashes": len(self.crashes),
            "timeouts": len(self.timeouts),
            "invalid_refused_with_field": sum(bool(r.refused_as_expected) for r in self.results),
            "invalid_mismatches": len(self.invalid_mismatches),
            "valid_refused": len(self.valid_refused),
            "optimal": sum(r.status == "optimal" for r in self.results),
            "optimal_untrustworthy": len(self.untrustworthy),
            "optimal_verification_failed": sum(r.status == "optimal" and r.verification_passed is False
                                               for r in self.results),
            "optimal_goal_error_over_5cm": sum(r.status == "optimal" and r.goal_error_m is not None
                                               and r.goal_error_m > GOAL_TOLERANCE_M for r in self.results),
            "optimal_sanity_problems": sum(r.status == "optimal" and bool(r.sanity) for r in self.results),
            "oracle": dict(sorted(Counter(r.oracle for r in valid).items())),
            "oracle_checks": dict(sorted(Counter(f"{r.oracle}/{r.oracle_check}" for r in valid).items())),
            "oracle_feasible_solved_fraction": self.solved_fraction,
            "oracle_feasible_failed": len(self.feasible_failed),
            "oracle_infeasible_but_optimal": len(self.infeasible_but_optimal),
            "oracle_conflicts": len(self.oracle_conflicts),
            "wall_s": self.wall_s,
            "plan_wall_s": sum(r.wall_s for r in self.results),
            "oracle_wall_s": sum(r.oracle_wall_s for r in self.results),
            "median_plan_s": float(np.median([r.wall_s for r in planned])) if planned else None,
            "p90_plan_s": float(np.percentile([r.wall_s for r in planned], 90)) if planned else None,
            "max_plan_s": max((r.wall_s for r in planned), default=None),
            "workers": self.workers,
            "plan_timeout_s": self.plan_timeout_s,
        }

    def failures(self) -> list[tuple[str, CaseResult, str]]:
        """(kind, result, text) of every failure the issue lists."""
        out: list[tuple[str, CaseResult, str]] = []
        for r in self.crashes:
            out.append(("crash", r, r.error or ""))
        for r in self.untrustworthy:
            bits = []
            if r.verification_passed is False:
                bits.append(f"verification ({r.verification_source}) failed: " + "; ".join(r.verification_failures))
            if r.goal_error_m is not None and r.goal_error_m > GOAL_TOLERANCE_M:
                bits.append(f"re-simulated goal error {r.goal_error_m:.3g} m")
            bits.extend(r.sanity)
            out.append(("optimal but untrustworthy", r, "; ".join(bits)))
        for r in self.invalid_mismatches:
            got = ", ".join(r.refused_fields) if r.status == "refused" else f"planned ({r.status})"
            out.append(("invalid not refused as expected", r, f"expected {r.invalid_field}; got {got}"))
        for r in self.valid_refused:
            out.append(("valid mission refused", r, "; ".join(r.refused_lines)))
        for r in self.infeasible_but_optimal:
            out.append(("oracle-infeasible but optimal", r, r.oracle_reason))
        for r in self.oracle_conflicts:
            out.append(("oracle conflict", r, r.oracle_reason))
        for r in self.feasible_failed:
            out.append(("oracle-feasible not solved", r, f"{r.status}: " + " | ".join(r.diagnosis or [r.message])))
        return out

    def table(self, width: int = 180) -> str:
        """A readable table of the failures."""
        rows = self.failures()
        lines = [f"{'kind':31} {'mission':30} {'status':16} {'wall s':>7}  details", "-" * width]
        for kind, r, text in rows:
            detail = text.replace("\n", " ")
            room = width - 90
            lines.append(f"{kind:31} {r.name:30} {r.status:16} {r.wall_s:7.1f}  "
                         f"{detail[:room]}{'...' if len(detail) > room else ''}")
        if not rows:
            lines.append("(no failures)")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"summary": self.summary(), "results": [asdict(r) for r in self.results]}


PLAN_TIMEOUT_S = 60.0
"""Default wall-time cap of one plan in run_campaign; a plan still running is killed and
recorded with status "timeout" (the issue asks for plans in seconds)."""
ORACLE_TIMEOUT_S = 60.0
"""Default wall-time cap of one oracle verdict; past it the verdict is "unknown"."""


def run_campaign(cases: Sequence[CampaignCase], *, workers: int = 1, data_dir: str | os.PathLike[str] | None = None,
                 oracle_checks: bool = True, oracle_solve: bool = True, plan_timeout_s: float | None = PLAN_TIMEOUT_S,
                 oracle_timeout_s: float | None = ORACLE_TIMEOUT_S,
                 progress: Callable[[int, int, CaseResult], None] | None = None) -> CampaignReport:
    """Plan every case through api.service.plan_mission and judge the result.

    ``data_dir`` holds the gridded currents (written there by :func:`prepare_data_dir`;
    default a temporary directory); missions are planned with ``data_dir`` and
    ``mission_dir`` both set to it. With ``oracle_checks`` each valid case also gets an
    :func:`oracle` verdict, with the plan just made offered as a candidate witness;
    ``oracle_solve=False`` keeps the oracle to its checks without solves (fast, more "unknown").

    Cases run in ``workers`` worker processes (spawned; each makes its own Planner with
    ``api.service.new_planner()`` and a second one for the oracle), so that a plan running
    past ``plan_timeout_s`` (or a verdict past ``oracle_timeout_s``) can be stopped: the
    harness kills that worker - a process it started, by its own handle - records the case as
    "timeout" and starts a fresh worker. With one worker and no timeouts the cases run in
    this process.
    """
    t0 = time.perf_counter()
    ddir = prepare_data_dir(data_dir) if data_dir is not None else _default_data_dir()
    if workers <= 1 and plan_timeout_s is None and oracle_timeout_s is None:
        _init_worker(str(ddir), oracle_checks, oracle_solve)
        results = []
        for i, case in enumerate(cases):
            res, out = plan_case(case, data_dir=ddir, planner=_WORKER["planner"])
            if oracle_checks and res.expect == "valid":
                _attach(res, oracle(case, data_dir=ddir, planner=_WORKER["oracle_planner"], plan=out,
                                    solve=oracle_solve))
            results.append(res)
            if progress is not None:
                progress(i, len(cases), res)
        return CampaignReport(results, time.perf_counter() - t0, 1, plan_timeout_s)
    pool = _Pool(max(1, workers), str(ddir), oracle_checks, oracle_solve, plan_timeout_s, oracle_timeout_s)
    try:
        done = pool.run(list(cases), progress)
    finally:
        pool.close()
    return CampaignReport(done, time.perf_counter() - t0, max(1, workers), plan_timeout_s)


def _attach(res: CaseResult, v: Verdict) -> None:
    res.oracle, res.oracle_reason, res.oracle_check, res.oracle_wall_s = v.verdict, v.reason, v.check, v.wall_s


_WORKER: dict[str, Any] = {}


def _init_worker(data_dir: str, oracle_checks: bool, oracle_solve: bool = True) -> None:
    from api.service import new_planner

    _WORKER.clear()
    _WORKER.update(data_dir=Path(data_dir), oracle=oracle_checks, solve=oracle_solve, planner=new_planner(),
                   oracle_planner=new_planner())


def _worker_main(conn: Any, data_dir: str, oracle_checks: bool, oracle_solve: bool) -> None:
    """A worker process: plan cases sent over ``conn``; answer ("plan", i, result) and then
    ("oracle", i, verdict or None); a task ("oracle_only", i, case) answers the verdict only."""
    _die_with_parent()
    _init_worker(data_dir, oracle_checks, oracle_solve)
    ddir = _WORKER["data_dir"]
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        kind, i, case = msg
        out = None
        if kind == "case":
            res, out = plan_case(case, data_dir=ddir, planner=_WORKER["planner"])
            conn.send(("plan", i, res))
            if not (oracle_checks and case.expect == "valid"):
                conn.send(("oracle", i, None))
                continue
        try:
            v = oracle(case, data_dir=ddir, planner=_WORKER["oracle_planner"], plan=out, solve=oracle_solve)
        except Exception as exc:
            v = Verdict("unknown", f"oracle error: {type(exc).__name__}: {exc}", "error")
        conn.send(("oracle", i, v))


def _die_with_parent() -> None:
    """Linux: have the kernel stop this worker when the harness process dies (best effort)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


@dataclass
class _Slot:
    proc: Any
    conn: Any
    task: tuple[str, int] | None = None
    phase: str = ""
    deadline: float = math.inf
    started: float = 0.0


class _Pool:
    """Worker processes with per-task deadlines (ProcessPoolExecutor cannot stop one task)."""

    def __init__(self, n: int, data_dir: str, oracle_checks: bool, oracle_solve: bool, plan_timeout_s: float | None,
                 oracle_timeout_s: float | None) -> None:
        import multiprocessing as mp

        self.mp = mp.get_context("spawn")
        self.args = (data_dir, oracle_checks, oracle_solve)
        self.oracle_checks = oracle_checks
        self.plan_timeout = plan_timeout_s if plan_timeout_s is not None else math.inf
        self.oracle_timeout = oracle_timeout_s if oracle_timeout_s is not None else math.inf
        self.slots = [self._spawn() for _ in range(n)]

    def _spawn(self) -> _Slot:
        parent, child = self.mp.Pipe()
        proc = self.mp.Process(target=_worker_main, args=(child, *self.args), daemon=True)
        proc.start()
        child.close()
        return _Slot(proc, parent)

    def _replace(self, k: int) -> None:
        s = self.slots[k]
        if s.proc.is_alive():
            s.proc.kill()  # our own worker, by its handle
        s.proc.join(10)
        s.conn.close()
        self.slots[k] = self._spawn()

    def run(self, cases: list[CampaignCase], progress: Callable[[int, int, CaseResult], None] | None,
            ) -> list[CaseResult]:
        from multiprocessing.connection import wait

        todo: list[tuple[str, int]] = [("case", i) for i in range(len(cases))]
        todo.reverse()
        results: dict[int, CaseResult] = {}
        finished = 0
        while todo or any(s.task is not None for s in self.slots):
            for s in self.slots:
                if s.task is None and todo:
                    kind, i = todo.pop()
                    s.conn.send((kind, i, cases[i]))
                    s.task, s.started = (kind, i), time.perf_counter()
                    s.phase = "plan" if kind == "case" else "oracle"
                    s.deadline = s.started + (self.plan_timeout if kind == "case" else self.oracle_timeout)
            busy = [s for s in self.slots if s.task is not None]
            now = time.perf_counter()
            wait_s = max(0.05, min(s.deadline for s in busy) - now) if busy else 0.05
            ready = wait([s.conn for s in busy], timeout=min(wait_s, 5.0))
            for k, s in enumerate(list(self.slots)):
                if s.task is None:
                    continue
                kind, i = s.task
                case = cases[i]
                if s.conn in ready:
                    try:
                        tag, _, payload = s.conn.recv()
                    except (EOFError, OSError) as exc:
                        self._fail(results, case, i, s, f"worker died: {type(exc).__name__}")
                        self._replace(k)
                        finished += self._finish(results, i, cases, progress, finished)
                        continue
                    if tag == "plan":
                        results[i] = payload
                        s.phase = "oracle"
                        s.deadline = time.perf_counter() + self.oracle_timeout
                        continue
                    if i in results and payload is not None:
                        _attach(results[i], payload)
                    s.task, s.deadline = None, math.inf
                    finished += self._finish(results, i, cases, progress, finished)
                    continue
                if not s.proc.is_alive():
                    self._fail(results, case, i, s, f"worker died (exit code {s.proc.exitcode})")
                    self._replace(k)
                    finished += self._finish(results, i, cases, progress, finished)
                    continue
                if time.perf_counter() > s.deadline:
                    if s.phase == "plan":
                        results[i] = CaseResult(name=case.name, expect=case.expect, tags=case.tags, status="timeout",
                                                invalid_field=case.invalid_field,
                                                wall_s=time.perf_counter() - s.started,
                                                message=f"still planning after {self.plan_timeout:g} s: stopped")
                        self._replace(k)
                        if self.oracle_checks and case.expect == "valid":
                            todo.append(("oracle_only", i))
                        else:
                            finished += self._finish(results, i, cases, progress, finished)
                    else:
                        if i in results:
                            _attach(results[i], Verdict("unknown", f"oracle stopped after {self.oracle_timeout:g} s",
                                                        "timeout", self.oracle_timeout))
                        self._replace(k)
                        finished += self._finish(results, i, cases, progress, finished)
        return [results[i] for i in range(len(cases))]

    def _fail(self, results: dict[int, CaseResult], case: CampaignCase, i: int, s: _Slot, why: str) -> None:
        if s.phase == "plan" or i not in results:
            results[i] = CaseResult(name=case.name, expect=case.expect, tags=case.tags, status="crash",
                                    invalid_field=case.invalid_field, error=why,
                                    wall_s=time.perf_counter() - s.started)
        else:
            _attach(results[i], Verdict("unknown", f"oracle {why}", "error"))
        s.task = None

    @staticmethod
    def _finish(results: dict[int, CaseResult], i: int, cases: list[CampaignCase],
                progress: Callable[[int, int, CaseResult], None] | None, finished: int) -> int:
        if progress is not None and i in results:
            progress(finished, len(cases), results[i])
        return 1

    def close(self) -> None:
        for s in self.slots:
            try:
                if s.proc.is_alive():
                    s.conn.send(None)
                s.proc.join(5)
            except (OSError, BrokenPipeError):
                pass
            if s.proc.is_alive():
                s.proc.kill()
                s.proc.join(5)
            s.conn.close()


def plan_case(case: CampaignCase, *, data_dir: Path, planner: Any) -> tuple[CaseResult, Any]:
    """Plan one case and record what the issue asks for; returns (result, PlanOutcome or None). Never raises."""
    from api.service import MissionValidationError, plan_mission

    res = CaseResult(name=case.name, expect=case.expect, tags=case.tags, status="?", invalid_field=case.invalid_field)
    t0 = time.perf_counter()
    try:
        out = plan_mission(copy.deepcopy(case.mission), planner=planner, data_dir=data_dir, mission_dir=data_dir)
    except MissionValidationError as exc:
        res.wall_s = time.perf_counter() - t0
        res.status = "refused"
        res.refused_fields = list(exc.fields)
        res.refused_lines = exc.lines()
        return res, None
    except Exception as exc:
        res.wall_s = time.perf_counter() - t0
        res.status = "crash"
        res.error = crash_text(exc)
        return res, None
    res.wall_s = time.perf_counter() - t0
    try:
        _record(res, out, case)
    except Exception as exc:  # the document lacks what we read: a crash of the harness's reading
        res.error = f"reading the plan document: {type(exc).__name__}: {exc}"
    return res, out


def crash_text(exc: BaseException) -> str:
    """Exception type, its message (first 600 characters) and the innermost project frames."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if "site-packages" not in f.filename]
    root = str(Path(__file__).resolve().parents[1]) + os.sep
    where = " <- ".join(f"{f.filename.replace(root, '')}:{f.lineno} {f.name}" for f in reversed(frames[-3:]))
    msg = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {msg[:600]}{'...' if len(msg) > 600 else ''} (at {where})"


def _record(res: CaseResult, out: Any, case: CampaignCase) -> None:
    doc = out.document
    res.status = str(doc["status"])
    res.success = bool(doc.get("success"))
    res.message = str(doc.get("message", ""))
    res.iterations = (doc.get("stats") or {}).get("iterations")
    acc = doc.get("accuracy") or {}
    res.goal_error_m = acc.get("resim_goal_position_error_m")
    ver = doc.get("verification")
    if isinstance(ver, dict) and "passed" in ver:
        res.verification_passed = bool(ver["passed"])
        res.verification_source = "verification"
        res.verification_failures = [str(f) for f in ver.get("failures") or []]
        if res.goal_error_m is None and ver.get("goal_position_error_m") is not None:
            res.goal_error_m = float(ver["goal_position_error_m"])
    elif "tolerance_met" in acc:
        res.verification_passed = bool(acc["tolerance_met"])
        res.verification_source = "accuracy"
        if not res.verification_passed:
            res.verification_failures = ["accuracy.tolerance_met is false (goal or local re-simulation error "
                                         "above the refinement tolerance)"]
    res.diagnosis = [str(d) for d in doc.get("diagnosis") or []]
    if res.success:
        res.sanity = sanity_problems(case, out)


def sanity_problems(case: CampaignCase, out: Any) -> list[str]:
    """Cheap checks of a successful plan against its mission, independent of the planner's own:
    finite numbers, the duration bound, the plan's own end at the goal, keep-out circles, the
    station radius, every route waypoint passed."""
    m = out.mission
    tr = out.result.trajectory
    if tr is None:
        return ["success without a trajectory"]
    model = out.ocp.model
    probs: list[str] = []
    t = np.asarray(tr.t_s, float)
    x = np.asarray(tr.x, float)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(np.asarray(tr.u, float)))):
        return ["non-finite states or controls"]
    dur = float(t[-1] - t[0])
    bound = m.duration_bound_s
    if bound is not None and dur > bound * (1 + 1e-6) + 1e-6:
        probs.append(f"duration {dur:.2f} s exceeds the bound {bound:g} s")
    t_lo = m.timing.min_s if m.timing is not None and m.timing.min_s is not None else None
    if t_lo is not None and dur < t_lo * (1 - 1e-6) - 1e-6:
        probs.append(f"duration {dur:.2f} s is below min_s {t_lo:g} s")
    e = tr.total_energy_J
    if not np.isfinite(e) or e < -1e-6:
        probs.append(f"energy {e!r} J")
    if model.position_index is None:
        return probs
    ix, iy = model.position_index
    px = x[:, ix]
    py = x[:, iy] if iy is not None else np.zeros_like(px)
    g = m.geometry
    goal = out.ocp.goal_vector()
    if g.type in ("transit", "route", "station_keeping", "survey"):
        gx, gy = goal[ix], (goal[iy] if iy is not None else 0.0)
        if np.isfinite(gx) and np.isfinite(gy):
            err = math.hypot(px[-1] - gx, py[-1] - gy)
            if err > 0.01:
                probs.append(f"the plan's own end is {err:.3g} m from the goal")
    for k, zone in enumerate(m.limits.keep_out if g.takes_path_limits else []):
        if zone.circle is not None:
            c = zone.circle
            worst = float(c.radius_m - np.min(np.hypot(px - c.center_m[0], py - c.center_m[1])))
            if worst > max(0.02, 0.01 * c.radius_m):
                probs.append(f"enters limits.keep_out[{k}] by {worst:.3g} m")
    if g.type == "station_keeping":
        r = float(np.max(np.hypot(px - g.point.x_m, py - g.point.y_m)))
        if r > g.radius_m * 1.01 + 0.01:
            probs.append(f"leaves the station radius {g.radius_m:g} m (up to {r:.3g} m)")
    if g.type == "route":
        for i, w in enumerate(g.waypoints):
            dmin = float(np.min(np.hypot(px - w.x_m, py - w.y_m)))
            if dmin > 0.05:
                probs.append(f"passes route.waypoints[{i}] at {dmin:.3g} m at best")
    return probs


def cases_by_name(cases: Iterable[CampaignCase]) -> dict[str, CampaignCase]:
    return {c.name: c for c in cases}
