"""The parts of an OCP that every mission geometry builds the same way.

The vehicle (with the optimizer's smoothing from its catalogue entry), the current field
(gridded files only from the data directory), the start and goal boundary values by state
name, the timing, the objective and the path constraints. "At rest" sets every
velocity-like state the vehicle's catalogue entry lists to 0. For models whose velocity
states are through the water (muv, abe, explorer100) rest means drifting with the current;
abe_surge's speed is over ground, so in a current its propeller speed is left free at rest
(holding station against a current needs thrust). A geometry module
(:mod:`missions.geometries`) calls these and adds what is its own.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from missions.datafiles import display_path, resolve_data_path
from missions.errors import MissionValidationError, format_value
from missions.schema.current import AnalyticCurrentSpec, GriddedCurrentSpec
from missions.schema.endpoints import GoalSpec
from missions.schema.objective import ObjectiveWeights
from missions.schema.timing import TimingSpec
from models.base import DynamicsModel
from models.catalog import build_vehicle, entry
from models.currents import CurrentField, GriddedCurrent, field_from_spec
from models.errors import ModelInputError
from optimizer.problem import (
    Boundary,
    KeepOutCircle,
    KeepOutPolygon,
    Objective,
    OperatingArea,
    PathConstraints,
    Timing,
)

if TYPE_CHECKING:
    from missions.document import Mission

STATION_POLYGON_SIDES = 16


def cruise_power(model: DynamicsModel, vehicle_id: str) -> tuple[float, float]:
    """(k in W s^3/m^3, P_hotel in W) of P(v) = k v^3 + P_hotel for straight legs.

    k comes from the vehicle's catalogue entry and the model's parameters (so overrides
    count); P_hotel is the model's total electrical power at rest with zero commands
    (hotel and quiescent loads).
    """
    k = entry(vehicle_id).cruise_power_coefficient(model.params)
    hotel = float(np.asarray(model.power(np.zeros(model.nx), np.zeros(model.nu), np.zeros(2))).ravel()[0])
    return float(k), hotel


def build_vehicle_model(mission: Mission, *, smoothing: bool = True) -> DynamicsModel:
    """The mission's vehicle, with the optimizer's smoothing unless ``smoothing`` is False."""
    v = mission.vehicle
    eps = entry(v.id).smoothing_eps if smoothing else 0.0
    try:
        return build_vehicle(v.id, v.overrides, thruster=v.thruster, smoothing_eps=eps, **v.options)
    except ModelInputError as exc:
        raise MissionValidationError.single(f"vehicle.{exc.field}" if not exc.field.startswith("vehicle") else
                                            exc.field, exc.value, f"{format_value(exc.value)} {exc.expected}") from exc


def _iso_utc(t: datetime) -> str:
    if t.tzinfo is not None:
        t = t.astimezone(UTC).replace(tzinfo=None)
    return t.isoformat()


REGION_MARGIN_M = 1000.0
"""Least margin around the mission's points inside which a current file's land (NaN) matters."""


def mission_region_m(mission: Mission) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The box (local frame, m) around every position the mission names (start, goal, waypoints,
    polygons, keep-outs), widened by the larger of REGION_MARGIN_M and half its size: a current
    file's land outside it cannot touch the plan (why: land 20 km away must not refuse a file)."""
    xs: list[float] = []
    ys: list[float] = []

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            x, y = node.get("x_m"), node.get("y_m")
            if isinstance(x, int | float) and isinstance(y, int | float) and not isinstance(x, bool):
                xs.append(float(x))
                ys.append(float(y))
            for key, value in node.items():
                if key != "current":
                    walk(value)
        elif isinstance(node, list):
            if len(node) == 2 and all(isinstance(v, int | float) and not isinstance(v, bool) for v in node):
                xs.append(float(node[0]))
                ys.append(float(node[1]))
            else:
                for value in node:
                    walk(value)

    walk(mission.model_dump(mode="json", exclude_none=True))
    if not xs:
        return None
    margin = max(REGION_MARGIN_M, 0.5 * max(max(xs) - min(xs), max(ys) - min(ys)))
    return (min(xs) - margin, max(xs) + margin), (min(ys) - margin, max(ys) + margin)


def build_current(mission: Mission, *, data_dir: str | Path,
                  mission_dir: str | Path | None = None) -> CurrentField | None:
    """The mission's current field (None: still water); gridded files only from data_dir."""
    spec = mission.current
    if spec is None:
        return None
    if isinstance(spec, AnalyticCurrentSpec):
        return field_from_spec(spec.spec())
    path = resolve_data_path(spec.path, mission_dir=mission_dir, data_dir=data_dir)
    kwargs: dict[str, Any] = {"depth_m": spec.depth_m, "depth_axis": spec.depth_axis, "fill_nan": spec.fill_nan,
                              "parametric": spec.parametric,
                              "east_variable": spec.east_variable, "north_variable": spec.north_variable,
                              "region_m": mission_region_m(mission)}
    ref = spec.time_reference
    if ref is None and mission.start.time is not None:
        ref = _iso_utc(mission.start.time)
    elif ref is not None:
        ref = _iso_utc(datetime.fromisoformat(ref.replace("Z", "+00:00")))
    kwargs["time_reference"] = ref
    if mission.origin is not None:
        kwargs["origin_lat_deg"] = mission.origin.lat_deg
        kwargs["origin_lon_deg"] = mission.origin.lon_deg
    try:
        grid = GriddedCurrent.from_netcdf(path, **kwargs)
        if spec.time_coverage == "hold" and grid.source is not None:
            grid.source["time_coverage"] = "hold"
    except ModelInputError as exc:
        name = exc.field.removeprefix("current.gridded.").removeprefix("current.")
        where = f"current.{name}" if name in GriddedCurrentSpec.model_fields or name.startswith("origin") \
            else "current.path"
        if name.startswith("origin"):
            where = "origin"
        value = spec.path if where == "current.path" and exc.value == str(path) else exc.value
        text = display_path(f"{format_value(value)} {exc.expected}", spec.path, path, data_dir)
        raise MissionValidationError.single(where, value, text) from exc
    except (OSError, RuntimeError, ValueError, KeyError, IndexError, MemoryError) as exc:
        reason = display_path(" ".join(str(exc).split()), spec.path, path, data_dir)
        raise MissionValidationError.single("current.path", spec.path,
                                            f"{spec.path!r} could not be read as CF-NetCDF "
                                            f"({type(exc).__name__}: {reason})") from exc
    _check_time_coverage(mission, spec, grid)
    return grid


def planar_current(mission: Mission, model: DynamicsModel, current: CurrentField | None,
                   notes: list[str]) -> CurrentField | None:
    """The current as the vehicle sees it: a field that varies with depth is read at the mission's
    depth by a planar vehicle (whose depth only labels the exports); unchanged otherwise."""
    if current is None or current.point_dims == 2 or depth_state_name(model) is not None:
        return current
    from models.currents.depth import AtDepth

    depth = mission_depth_m(mission)
    if depth is None:
        raise MissionValidationError.single(
            "depth_m", None, f"is required: the current varies with depth and {model.id} is planar (give the depth "
                             "it runs at, or plan with a vehicle with a depth state, abe_3d)")
    try:
        field = AtDepth(current, depth)
    except ModelInputError as exc:
        raise MissionValidationError.single("depth_m", depth, f"{format_value(depth)} {exc.expected}") from exc
    notes.append(f"the current varies with depth; {model.id} is planar, so it is read at the mission depth {depth:g} m")
    return field


def _check_time_coverage(mission: Mission, spec: GriddedCurrentSpec, grid: GriddedCurrent) -> None:
    """Refuse a mission whose time span the file does not cover (unless ``time_coverage: hold``)."""
    span = grid.t_range_s
    if span is None or spec.time_coverage == "hold":
        return
    end = mission.duration_bound_s
    if end is None:
        end = mission.geometry.duration_estimate_s()
    window = getattr(mission.timing, "departure_window_s", None) if mission.timing is not None else None
    if window is not None and end is not None:
        end = float(window[1]) + end  # the latest departure's arrival
    ref = grid.source.get("time_reference") if grid.source else None
    t0, t1 = span
    where = f" (t = 0 is {ref})" if ref else ""
    mission_span = f"[0, {end:g}] s" if end is not None else "from 0 s"
    if t0 > 1e-6 or (end is not None and end > t1 + 1e-6):
        raise MissionValidationError.single(
            "current.time_coverage", spec.time_coverage,
            f"the file {spec.path!r} covers [{t0:g}, {t1:g}] s{where} but the mission spans {mission_span}; "
            "give a file that covers the mission, move start.time / time_reference, or set "
            "time_coverage: hold to hold the first and last fields")


def state_names(model: DynamicsModel) -> tuple[str | None, str | None, str | None]:
    """(x name, y name, heading name) of a model's states, None where it has none."""
    ix, iy = model.position_index if model.position_index is not None else (None, None)
    name = lambda i: model.states[i].name if i is not None else None  # noqa: E731
    return name(ix), name(iy), name(model.heading_index)


def rest_values(vid: str, current: CurrentField | None, thruster: str | None = None) -> dict[str, float]:
    """0 for every velocity-like state at rest (over-ground surge states free in a current).

    ``thruster`` picks the shape of a vehicle whose thruster changes its states (ABE with the CP
    thruster: blade pitches instead of propeller speeds; at rest the blades are feathered).
    """
    e = entry(vid).for_thruster(thruster)
    names = e.rest_states
    if current is not None:
        names = tuple(n for n in names if n not in e.over_ground_surge)
    return dict.fromkeys(names, 0.0)


def start_values(mission: Mission, model: DynamicsModel, current: CurrentField | None,
                 xy_m: tuple[float, float] | None = None) -> dict[str, float]:
    """Boundary values at the start: position, heading (default 0 = east), rest or speed."""
    vid = mission.vehicle.id
    s = mission.start
    nx, ny, nh = state_names(model)
    x, y = xy_m if xy_m is not None else s.xy_m
    vals: dict[str, float] = {}
    thruster = mission.vehicle.thruster
    if s.speed_m_s == 0.0:
        vals.update(rest_values(vid, current, thruster))
    else:
        e = entry(vid).for_thruster(thruster)
        moving = [n for n in e.rest_states if n not in e.propeller_states]
        vals.update(dict.fromkeys(moving, 0.0))
        if model.surge_index is not None:
            vals[model.states[model.surge_index].name] = float(s.speed_m_s)
    for name in entry(vid).centred_at_start:
        vals[name] = 0.0
    if nh is not None:
        vals[nh] = float(s.heading) if s.heading is not None else 0.0
    if nx is not None:
        vals[nx] = float(x)
    if ny is not None:
        vals[ny] = float(y)
    return vals


def goal_values(mission: Mission, model: DynamicsModel, current: CurrentField | None,
                xy_m: tuple[float, float], *, heading_rad: float | None = None, rest: bool = True) -> dict[str, float]:
    """Boundary values at the goal: position, heading if given, rest if asked."""
    nx, ny, nh = state_names(model)
    vals: dict[str, float] = rest_values(mission.vehicle.id, current, mission.vehicle.thruster) if rest else {}
    if nh is not None and heading_rad is not None:
        vals[nh] = float(heading_rad)
    if nx is not None:
        vals[nx] = float(xy_m[0])
    if ny is not None:
        vals[ny] = float(xy_m[1])
    return vals


def build_timing(spec: TimingSpec) -> Timing:
    """fixed -> Timing(duration); free -> Timing(free, min, max); deadline -> free up to it."""
    min_s = spec.min_s if spec.min_s is not None else 1.0
    if spec.mode == "fixed":
        return Timing(duration_s=spec.duration_s)
    max_s = spec.max_s if spec.mode == "free" else spec.deadline_s
    return Timing(duration_s=spec.duration_s, free=True, min_s=min_s, max_s=max_s)


def build_objective(mission: Mission) -> Objective:
    """effort -> r = 1 (the source's); energy; time; weighted (default: energy)."""
    o = mission.objective
    if o is None or o.kind == "energy":
        return Objective.energy()
    if o.kind == "effort":
        return Objective.effort(1.0)
    if o.kind == "time":
        return Objective.time()
    w = o.weights if o.weights is not None else ObjectiveWeights()  # the schema requires them for weighted
    return Objective(effort_weight=w.effort, energy_weight=w.energy, time_weight=w.time)


def ccw(vertices: Sequence[Sequence[float]]) -> tuple[tuple[float, float], ...]:
    """Vertices counter-clockwise (reversed if given clockwise), closing vertex dropped."""
    v = [(float(a), float(b)) for a, b in vertices]
    if len(v) > 1 and v[0] == v[-1]:
        v = v[:-1]
    arr = np.asarray(v)
    area = float(np.sum(arr[:, 0] * np.roll(arr[:, 1], -1) - np.roll(arr[:, 0], -1) * arr[:, 1]))
    return tuple(v if area > 0 else v[::-1])


def regular_polygon(center_m: tuple[float, float], radius_m: float,
                    sides: int = STATION_POLYGON_SIDES) -> tuple[tuple[float, float], ...]:
    """A regular polygon with its vertices on the circle (counter-clockwise from east).

    Its inscribed circle has radius r cos(pi / sides) (0.981 r for 16 sides).
    """
    a = 2.0 * np.pi * np.arange(sides) / sides
    return tuple((float(center_m[0] + radius_m * math.cos(t)), float(center_m[1] + radius_m * math.sin(t)))
                 for t in a)


def build_constraints(mission: Mission, area: OperatingArea | None = None) -> PathConstraints:
    """The limits as PathConstraints; ``area`` replaces the mission's operating area."""
    lim = mission.limits
    keep: list[KeepOutCircle | KeepOutPolygon] = []
    for k in lim.keep_out:
        if k.circle is not None:
            keep.append(KeepOutCircle(center_m=tuple(map(float, k.circle.center_m)), radius_m=k.circle.radius_m))
        else:
            keep.append(KeepOutPolygon(vertices_m=ccw(k.polygon or [])))
    if area is None and lim.operating_area is not None:
        area = OperatingArea(vertices_m=ccw(lim.operating_area.polygon), margin_m=lim.operating_area.margin_m)
    return PathConstraints(
        control_bounds={k: (float(lo), float(hi)) for k, (lo, hi) in lim.controls.items()},
        max_power_W=lim.max_power_W, max_speed_m_s=lim.max_speed_m_s, min_speed_m_s=lim.min_speed_m_s,
        keep_out=tuple(keep), operating_area=area, min_turn_radius_m=lim.min_turn_radius_m)


def plan_options(mission: Mission) -> Any:
    """optimizer.planner.PlanOptions from the mission's planner section (defaults otherwise)."""
    from optimizer.planner import PlanOptions, RefinementSettings
    from optimizer.transcription.collocation import CollocationSettings

    p = mission.planner
    if p is None:
        return PlanOptions()
    kwargs: dict[str, Any] = {"method": p.method}
    if p.intervals is not None or p.solver != "ipopt":
        kwargs["collocation"] = CollocationSettings(intervals=p.intervals or 60, solver=p.solver)
        kwargs["shooting_intervals"] = p.intervals
    if p.tolerance_m is not None:
        kwargs["refinement"] = RefinementSettings(goal_tolerance_m=p.tolerance_m)
    return PlanOptions(**kwargs)


def mission_depth_m(mission: Mission) -> float | None:
    """Depth of the planar plan (m, positive down), from the mission, survey or current."""
    if mission.depth_m is not None:
        return mission.depth_m
    g = mission.geometry
    if g.depth_hint_m() is not None:
        return g.depth_hint_m()
    if isinstance(mission.current, GriddedCurrentSpec) and mission.current.depth_m is not None:
        return mission.current.depth_m
    return None


def goal_boundary(mission: Mission, model: DynamicsModel, current: CurrentField | None, goal: GoalSpec) -> Boundary:
    return Boundary(goal_values(mission, model, current, (goal.x_m, goal.y_m), heading_rad=goal.heading,
                                rest=goal.rest))


def grid_coverage_notes(current: GriddedCurrent, parts: dict[str, Any]) -> list[str]:
    """Warn when fixed points lie outside the grid (the field is clamped there)."""
    (x0, x1), (y0, y1) = current.x_range_m, current.y_range_m
    pts = [("waypoint", wp.position_m) for wp in parts.get("waypoints", ())]
    for label in ("initial", "final"):
        vals = parts[label].values
        if "x" in vals:
            pts.append((label, (vals["x"], vals.get("y", 0.0))))
    out = [f"{label} ({p[0]:.0f}, {p[1]:.0f}) m lies outside the current grid x {x0:.0f}..{x1:.0f}, "
           f"y {y0:.0f}..{y1:.0f} m (the field is clamped there)"
           for label, p in pts if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1)]
    span = current.t_range_s
    if span is not None and (current.source or {}).get("time_coverage") == "hold":
        out.append(f"the current file covers t = {span[0]:g}..{span[1]:g} s; outside it the first and last "
                   "fields are held (time_coverage: hold)")
    return out[:6]


# -- depth (vehicles with a depth state: abe_3d; docs/depth.md §4) ---------------------------------
DESCENT, ASCENT = "descent", "ascent"


def depth_state_name(model: DynamicsModel) -> str | None:
    """The model's depth state (m, positive down), or None for a planar model."""
    name = model.options.get("depth_state")
    return name if isinstance(name, str) else None


@dataclass(frozen=True)
class PassiveVerticalLeg:
    """A descent or ascent on a weight with the thrusters idle (docs/depth.md §2.4).

    From rest, m_h w' = F - Z_ww w|w| with F the weight's net pull (less or plus the trim) gives
    w(t) = v_t tanh(t / tau), v_t = sqrt(F / Z_ww), tau = m_h / (Z_ww v_t), and the distance
    s(t) = v_t tau ln cosh(t / tau): the time to cover D is tau arccosh(exp(D / (v_t tau))).
    Propulsion energy is 0; the hotel energy is the model's power at rest over that time.
    """

    kind: str
    from_depth_m: float
    to_depth_m: float
    weight_N: float
    net_force_N: float
    terminal_speed_m_s: float
    duration_s: float
    hotel_power_W: float

    @property
    def hotel_J(self) -> float:
        return self.hotel_power_W * self.duration_s

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "from_depth_m": self.from_depth_m, "to_depth_m": self.to_depth_m,
                "weight_N": self.weight_N, "net_force_N": self.net_force_N,
                "terminal_speed_m_s": self.terminal_speed_m_s, "duration_s": self.duration_s,
                "energy_J": {"propulsion": 0.0, "hotel": self.hotel_J, "total": self.hotel_J}}


def passive_vertical_leg(model: DynamicsModel, kind: str, from_depth_m: float,
                         to_depth_m: float) -> PassiveVerticalLeg:
    """The passive descent (from the surface on the descent weight) or ascent (on dropping the
    ascent weight) between two depths, by the closed form of :class:`PassiveVerticalLeg`."""
    p = model.params["abe"]
    if kind == DESCENT:
        weight = float(p.descent_weight_N)
        force = weight - float(p.net_buoyancy_N)  # down
    elif kind == ASCENT:
        weight = float(p.ascent_weight_N)
        force = weight + float(p.net_buoyancy_N)  # up
    else:
        raise ModelInputError("kind", kind, f"must be {DESCENT!r} or {ASCENT!r}")
    if force <= 0:
        raise ModelInputError(f"vehicle.overrides.{kind}_weight_N", weight,
                              f"the {kind} weight does not overcome the trim net_buoyancy_N "
                              f"{float(p.net_buoyancy_N):g} N (net pull {force:g} N)")
    z_drag, mass = float(p.heave_drag_kg_per_m), float(p.heave_mass_kg)
    v_t = math.sqrt(force / z_drag)
    tau = mass / (z_drag * v_t)
    a = abs(to_depth_m - from_depth_m) / (v_t * tau)
    # arccosh(exp(a)) = a + ln(1 + sqrt(1 - exp(-2 a))), without overflow for deep water
    duration = tau * (a + math.log1p(math.sqrt(-math.expm1(-2.0 * a)))) if a > 0 else 0.0
    x0 = np.zeros(model.nx)
    x0[model.state_index(depth_state_name(model) or "depth")] = max(from_depth_m, to_depth_m)
    hotel = float(np.asarray(model.power(x0, np.zeros(model.nu), np.zeros(2))).ravel()[0])
    return PassiveVerticalLeg(kind, float(from_depth_m), float(to_depth_m), weight, force, v_t, duration, hotel)


def _seabed_surface(mission: Mission, current: CurrentField | None, *, data_dir: str | Path,
                    mission_dir: str | Path | None) -> Any:
    """The altitude section's bathymetry as a models.seabed.SeabedSurface in the plan frame."""
    from models.bathymetry import read_bathymetry
    from models.seabed import SeabedSurface

    bs = mission.limits.altitude.bathymetry  # type: ignore[union-attr]
    where = "limits.altitude.bathymetry"
    path = resolve_data_path(bs.path, mission_dir=mission_dir, data_dir=data_dir, field=f"{where}.path")
    lat0 = lon0 = None
    if mission.origin is not None:
        lat0, lon0 = mission.origin.lat_deg, mission.origin.lon_deg
    elif isinstance(current, GriddedCurrent) and current.source and "origin_lat_deg" in current.source:
        lat0, lon0 = current.source["origin_lat_deg"], current.source["origin_lon_deg"]
    try:
        bathy = read_bathymetry(path, variable=bs.variable, origin_lat_deg=lat0, origin_lon_deg=lon0)
        if bathy.origin_lat_deg is not None and lat0 is None:
            raise ModelInputError(f"{where}.path", bs.path, "is on lon/lat: give the mission's origin so the seabed "
                                                            "and the mission share one frame")
        return SeabedSurface.from_bathymetry(bathy, label=f"the seabed of {bs.path}")
    except ModelInputError as exc:
        name = exc.field.replace("limits.land.bathymetry", where)
        name = name if name.startswith(where) else f"{where}.path"
        value = bs.path if name == f"{where}.path" else exc.value
        raise MissionValidationError.single(
            name, value, display_path(f"{format_value(value)} {exc.expected}", bs.path, path, data_dir)) from exc
    except (OSError, RuntimeError, ValueError, KeyError, IndexError) as exc:
        reason = display_path(" ".join(str(exc).split()), bs.path, path, data_dir)
        raise MissionValidationError.single(f"{where}.path", bs.path,
                                            f"{bs.path!r} could not be read as NetCDF ({type(exc).__name__}: "
                                            f"{reason})") from exc


def _with_value(b: Boundary, name: str, value: float) -> Boundary:
    weights = dict(b.weights)
    if b.mode == "penalty":
        weights[name] = max(weights.values(), default=1.0)
    return Boundary({**b.values, name: float(value)}, b.mode, weights)


def apply_depth(mission: Mission, model: DynamicsModel, current: CurrentField | None, parts: dict[str, Any], *,
                data_dir: str | Path,
                mission_dir: str | Path | None = None) -> tuple[list[str], list[PassiveVerticalLeg]]:
    """Depth into the OCP parts (in place) for a vehicle with a depth state: start and goal depth,
    the depth band as state bounds, the altitude band above a seabed surface; and the passive
    descent and ascent legs. Returns (notes, legs). A planar vehicle with a depth or altitude
    section is refused naming it."""
    lim = mission.limits
    name = depth_state_name(model)
    if name is None:
        for sec in ("depth", "altitude"):
            if getattr(lim, sec) is not None:
                raise MissionValidationError.single(
                    f"limits.{sec}", sec, f"needs a vehicle with a depth state (abe_3d); {mission.vehicle.id} is "
                                          "planar (its depth only labels the exports)")
        return [], []
    if getattr(mission.geometry, "type", None) == "survey":
        # over terrain the lines follow the seabed, else they keep the survey's depth (survey_planning.py)
        check_survey_depth(mission)
    spec = lim.depth
    notes: list[str] = []
    seabed = None
    start_xy = tuple(parts["initial"].values.get(k, 0.0) for k in ("x", "y"))
    goal_xy = tuple(parts["final"].values.get(k, 0.0) for k in ("x", "y"))
    if lim.altitude is not None:
        from optimizer.problem import AltitudeBand

        seabed = _seabed_surface(mission, current, data_dir=data_dir, mission_dir=mission_dir)
        lo, hi = lim.altitude.band_m
        parts["constraints"] = dataclasses.replace(parts["constraints"], altitude=AltitudeBand(seabed, lo, hi))
        notes.append(f"altitude held in [{lo:g}, {hi:g}] m above {seabed.label} (a cubic B-spline of the "
                     f"{len(seabed.x_m)} x {len(seabed.y_m)} grid)")
    if spec is not None and spec.choose:
        # free start and goal depths within the band (the state bounds below); the guess picks the
        # band's cheapest constant depth (depth_guess)
        lo, hi = spec.band_m  # type: ignore[misc]
        c = parts["constraints"]
        parts["constraints"] = dataclasses.replace(c, state_bounds={**c.state_bounds, name: (float(lo), float(hi))})
        notes.append(f"depth chosen by the planner within [{lo:g}, {hi:g}] m (start and goal depths free)")
        return notes, []
    start = spec.start_m if spec is not None and spec.start_m is not None else mission_depth_m(mission)
    goal = spec.goal_m if spec is not None and spec.goal_m is not None else None
    if seabed is not None:
        mid = 0.5 * sum(lim.altitude.band_m)  # type: ignore[union-attr]
        if start is None:
            start = float(seabed.depth_at([start_xy])[0]) - mid
            notes.append(f"start depth {start:.2f} m: the middle of the altitude band above the seabed")
        if goal is None:
            goal = float(seabed.depth_at([goal_xy])[0]) - mid
            notes.append(f"goal depth {goal:.2f} m: the middle of the altitude band above the seabed")
    if start is None:
        raise MissionValidationError.single("limits.depth.start_m", None,
                                            f"{mission.vehicle.id} plans its depth: give depth_m, limits.depth.start_m "
                                            "or limits.altitude")
    goal = start if goal is None else goal
    if seabed is not None:
        lo, hi = lim.altitude.band_m  # type: ignore[union-attr]
        for label, xy, d in (("start_m", start_xy, start), ("goal_m", goal_xy, goal)):
            alt = float(seabed.depth_at([xy])[0]) - d
            if not lo - 1e-9 <= alt <= hi + 1e-9:
                raise MissionValidationError.single(
                    f"limits.depth.{label}", d, f"{d:g} m is {alt:.2f} m above the seabed at ({xy[0]:g}, {xy[1]:g}) m, "
                                                f"outside the altitude band [{lo:g}, {hi:g}] m")
    parts["initial"] = _with_value(parts["initial"], name, start)
    parts["final"] = _with_value(parts["final"], name, goal)
    if spec is not None and spec.band_m is not None:
        lo, hi = spec.band_m
        c = parts["constraints"]
        parts["constraints"] = dataclasses.replace(c, state_bounds={**c.state_bounds, name: (float(lo), float(hi))})
    legs: list[PassiveVerticalLeg] = []
    try:
        if spec is not None and spec.descent:
            legs.append(passive_vertical_leg(model, DESCENT, 0.0, start))
        if spec is not None and spec.ascent:
            legs.append(passive_vertical_leg(model, ASCENT, goal, 0.0))
    except ModelInputError as exc:
        raise MissionValidationError.single(exc.field, exc.value, f"{format_value(exc.value)} {exc.expected}") from exc
    for leg in legs:
        notes.append(f"{leg.kind} leg (passive, thrusters idle): {leg.from_depth_m:g} m to {leg.to_depth_m:g} m "
                     f"on a {leg.weight_N:g} N weight at up to {leg.terminal_speed_m_s:.3f} m/s, "
                     f"{leg.duration_s:.1f} s, propulsion 0 J, hotel {leg.hotel_J:.0f} J (outside the planned horizon)")
    return notes, legs


def depth_guess(ocp: Any) -> Any:
    """A straight-line guess whose depth follows the seabed at mid-band (with an altitude band) or
    runs linearly from the start to the goal depth, with the matching heave speed. Why: the
    straight line's steady-state fill has no opinion on depth (docs/depth.md §4)."""
    from optimizer.guess import Guess, straight_line

    m = ocp.model
    name = depth_state_name(m)
    g = straight_line(ocp)
    if name is None:
        return g
    i = m.state_index(name)
    s = (g.t_s - g.t_s[0]) / max(g.t_s[-1] - g.t_s[0], 1e-9)
    free = name not in ocp.initial.values and name not in ocp.final.values
    d0, d1 = ocp.initial.values.get(name, 0.0), ocp.final.values.get(name, ocp.initial.values.get(name, 0.0))
    if free:  # limits.depth.choose: start from the band's cheapest constant depth
        d0 = d1 = cheapest_constant_depth_m(ocp, g)
    depth = d0 + (d1 - d0) * s
    alt = ocp.constraints.altitude
    if alt is not None and m.position_index is not None and not free:
        ix, iy = m.position_index
        follow = alt.seabed.depth_at(np.column_stack([g.x[:, ix], g.x[:, iy]])) - 0.5 * (alt.min_m + alt.max_m)
        depth = follow + (d0 - follow[0]) * (1 - s) + (d1 - follow[-1]) * s
    x = g.x.copy()
    x[:, i] = depth
    heave = m.options.get("heave_state")
    if isinstance(heave, str):
        x[:, m.state_index(heave)] = -np.gradient(depth, g.t_s)
    x_lb, x_ub, _, _ = ocp.bounds()
    return Guess(g.t_s, np.clip(x, x_lb, x_ub), g.u, g.duration_s, g.phase_durations_s)


CANDIDATE_DEPTHS = 41
"""Constant depths of the band compared by :func:`cheapest_constant_depth_m`."""


def cheapest_constant_depth_m(ocp: Any, guess: Any) -> float:
    """The depth of the band (the depth state's bounds) where the guess's path costs least to fly,
    by a cheap estimate: the mean cube of the water speed needed to follow the guess's ground
    track in the current at that depth (drag power grows with the cube of the speed through the
    water; the hotel is the same at every depth). Why: the NLP is not convex in depth, and a
    subsurface jet several widths from the band's middle gives IPOPT no gradient to find it."""
    m = ocp.model
    name = depth_state_name(m)
    i = m.state_index(name or "depth")
    x_lb, x_ub, _, _ = ocp.bounds()
    lo, hi = float(x_lb[i]), float(x_ub[i])
    hi = hi if np.isfinite(hi) else lo + 100.0
    cur = ocp.current
    if cur is None or cur.point_dims == 2 or m.position_index is None or hi <= lo:
        return 0.5 * (lo + hi)
    ix, iy = m.position_index
    t = np.asarray(guess.t_s, float)
    xy = np.vstack([guess.x[:, ix], guess.x[:, iy]])
    ground = np.vstack([np.gradient(xy[0], t), np.gradient(xy[1], t)]) if len(t) > 1 else np.zeros_like(xy)
    best, best_cost = lo, np.inf
    for d in np.linspace(lo, hi, CANDIDATE_DEPTHS):
        c = cur.velocity(np.vstack([xy, np.full((1, xy.shape[1]), d)]), t)
        cost = float(np.mean(np.hypot(*(ground - c)) ** 3))
        if cost < best_cost - 1e-15:
            best, best_cost = float(d), cost
    return best


def depth_report(ocp: Any, trajectory: Any, legs: Sequence[PassiveVerticalLeg] = ()) -> dict[str, Any] | None:
    """What a plan document should carry for a vehicle with depth (docs/depth.md §3, §4), as plain
    data: the heave energy (the vertical pair's propulsion, J) and its share of the propulsion and
    of the total; with an altitude band, the seabed depth under each trajectory point (for the
    plot's profile) and the altitude range flown; the passive descent and ascent legs. None for a
    planar vehicle. Energies by the trapezoid rule on the trajectory's samples."""
    m = ocp.model
    name = depth_state_name(m)
    if name is None or trajectory is None:
        return None
    t = np.asarray(trajectory.t_s, float)
    out: dict[str, Any] = {"depth_state": name, "frame": "depth m positive down; plan z = -depth"}
    heave_name = m.options.get("heave_power_output")
    if isinstance(heave_name, str):
        heave_J = float(np.trapezoid(trajectory.output(heave_name), t))
        e = trajectory.energy_breakdown_J()
        out["heave_energy_J"] = heave_J
        out["heave_share_of_propulsion"] = heave_J / e["propulsion"] if e.get("propulsion", 0.0) > 0 else None
        out["heave_share_of_total"] = heave_J / e["total"] if e.get("total", 0.0) > 0 else None
    alt = ocp.constraints.altitude
    if alt is not None and m.position_index is not None:
        ix, iy = m.position_index
        seabed = alt.seabed.depth_at(np.column_stack([trajectory.x[:, ix], trajectory.x[:, iy]]))
        altitude = seabed - trajectory.x[:, m.state_index(name)]
        out["altitude"] = {"label": alt.seabed.label, "band_m": [float(alt.min_m), float(alt.max_m)],
                           "seabed_depth_m": seabed.tolist(), "min_m": float(np.min(altitude)),
                           "max_m": float(np.max(altitude))}
    if legs:
        out["depth_legs"] = [leg.as_dict() for leg in legs]
    return out



def check_survey_depth(mission: Mission) -> None:
    """A survey with a vehicle with depth (docs/depth.md §4): with ``limits.altitude`` its lines
    follow the seabed within the band, so the survey gives ``altitude_m`` inside the band (not a
    ``depth_m``); without it the lines keep the survey's ``depth_m`` (an ``altitude_m`` alone
    cannot be held: there is no seabed to hold it over). Raises naming the field."""
    g, lim = mission.geometry, mission.limits
    vid = mission.vehicle.id
    if lim.altitude is None:
        if getattr(g, "depth_m", None) is None:
            raise MissionValidationError.single(
                "limits.altitude", None,
                f"a survey with {vid} at altitude_m {getattr(g, 'altitude_m', None)!r} m follows the seabed: give "
                "limits.altitude (a bathymetry grid and a band), or survey.depth_m for lines at a constant depth")
        return
    lo, hi = lim.altitude.band_m
    if getattr(g, "depth_m", None) is not None:
        raise MissionValidationError.single(
            "survey.depth_m", g.depth_m,
            f"a survey with {vid} over limits.altitude follows the seabed in the band [{lo:g}, {hi:g}] m: give "
            "survey.altitude_m inside the band instead of a constant depth")
    a = getattr(g, "altitude_m", None)
    if a is not None and not lo - 1e-9 <= a <= hi + 1e-9:
        raise MissionValidationError.single(
            "survey.altitude_m", a, f"{a:g} m is outside limits.altitude.band_m [{lo:g}, {hi:g}] m")
