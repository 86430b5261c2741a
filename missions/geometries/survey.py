"""Survey: a lawnmower over a polygon, its legs timed by a convex program, its turns by collocation.

The build lays the lines (:mod:`missions.patterns`), times the legs with the convex leg
timing (:mod:`missions.leg_timing`) in the current sampled along each leg, and states the
whole survey as a multi-phase OCP through the leg ends (its waypoints). The plan flies the
legs at the timed constant speeds and solves every transition by collocation
(:mod:`missions.survey_planning`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import BeforeValidator, Field, model_validator

from missions import patterns
from missions.errors import MissionValidationError, format_value
from missions.geometries.base import GeometryBuild, GeometrySpec
from missions.leg_timing import LegTiming
from missions.parts import (
    build_constraints,
    build_objective,
    build_timing,
    build_vehicle_model,
    cruise_power,
    goal_values,
    start_values,
)
from missions.schema.base import MAX_TRACK_SPEED_M_S, Polygon, bound_text, raise_problems
from missions.schema.polygons import polygon_problems
from missions.survey_planning import SurveySettings, end_stop_m, plan_survey
from models.errors import ModelInputError
from optimizer.problem import Boundary, Timing, Waypoint

if TYPE_CHECKING:
    from missions.document import Mission
    from missions.schema.base import Problem
    from missions.schema.size import SizeLimits
    from models.base import DynamicsModel
    from models.currents import CurrentField
    from optimizer.planner import Planner, PlanOptions
    from optimizer.result import PlanResult


def _orientation(value: Any) -> Any:
    if isinstance(value, str):
        text = value.strip().lower()
        if text == "auto":
            return "auto"
        try:
            value = float(text)
        except ValueError:
            raise_problems([("", value, f"{value!r} must be a number of degrees or 'auto'")])
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise_problems([("", value, f"{format_value(value)} must be a number of degrees or 'auto'")])
    if not math.isfinite(value):
        raise_problems([("", value, f"{format_value(value)} must be finite")])
    return float(value)


class SurveyGeometry(GeometrySpec):
    """A lawnmower over a polygon: parallel lines ``line_spacing_m`` apart, flown in
    alternating directions and joined by turns of ``turn_radius_m``.

    ``orientation_deg`` is the direction of the lines (from east, counter-clockwise; lines
    are undirected, so 0-180) or ``"auto"``: the orientation minimising the energy of the
    convex leg-timing program in the current. The vehicle flies the lines at about
    ``survey_speed_m_s`` through the water (the leg timing picks each leg's speed within
    +/-25 % of it, or within limits.min/max_speed_m_s when given). ``altitude_m`` above the
    floor or ``depth_m`` (exactly one) is recorded for exports; the plan is planar.
    """

    type: Literal["survey"]
    polygon_m: Polygon
    line_spacing_m: float = Field(gt=0)
    orientation_deg: Annotated[float | Literal["auto"], BeforeValidator(_orientation)] = "auto"
    turn_radius_m: float = Field(gt=0)
    survey_speed_m_s: float = Field(gt=0, le=MAX_TRACK_SPEED_M_S)
    altitude_m: float | None = Field(default=None, gt=0)
    depth_m: float | None = Field(default=None, ge=0)
    return_to_start: bool = False

    @model_validator(mode="after")
    def _check(self) -> SurveyGeometry:
        p = [(f"polygon_m{q}", v, m) for q, v, m in polygon_problems(self.polygon_m, convex=False)]
        if (self.altitude_m is None) == (self.depth_m is None):
            p.append(("altitude_m", self.altitude_m, "give exactly one of altitude_m or depth_m"))
        if not p:
            v = np.asarray(self.polygon_m, dtype=float)
            size = float(np.ptp(v, axis=0).max())
            if self.line_spacing_m > size:
                p.append(("line_spacing_m", self.line_spacing_m,
                          bound_text(self.line_spacing_m, "<=", size, "m") + " (the polygon's extent)"))
        raise_problems(p)
        return self

    @property
    def orientation_rad(self) -> float | None:
        return None if self.orientation_deg == "auto" else math.radians(float(self.orientation_deg))

    @property
    def area_m2(self) -> float:
        v = np.asarray(self.polygon_m, dtype=float)
        return 0.5 * abs(float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])))

    needs_planar: ClassVar[bool] = True
    derives_duration_bound: ClassVar[bool] = True

    def depth_hint_m(self) -> float | None:
        return self.depth_m

    def altitude_hint_m(self) -> float | None:
        return self.altitude_m

    def problems(self, mission: Mission) -> Iterable[Problem]:
        if self.depth_m is not None and mission.depth_m is not None and self.depth_m != mission.depth_m:
            yield ("survey.depth_m", self.depth_m, f"{self.depth_m:g} m differs from depth_m {mission.depth_m:g} m")

    def duration_estimate_s(self) -> float | None:
        return survey_duration_estimate_s(self)

    def size_problems(self, limits: SizeLimits) -> Iterable[tuple[str, float, float | None, str]]:
        yield ("survey.line_spacing_m", survey_leg_estimate(self), limits.max_survey_legs,
               "max_survey_legs (survey lines at this spacing)")

    def build(self, mission: Mission, model: DynamicsModel, current: CurrentField | None,
              notes: list[str]) -> GeometryBuild:
        return _survey(mission, self, model, current, notes)

    def plan(self, built: Any, planner: Planner, options: PlanOptions) -> PlanResult:
        if options.method != "collocation":
            raise ModelInputError("planner.method", options.method, "must be 'collocation' for a survey")
        return plan_survey(built, planner, options)

    def replan(self, built: Any, planner: Planner, options: PlanOptions, time_s: float, x_now: Any,
               current: CurrentField | None) -> tuple[PlanResult, Any] | None:
        return replan_survey(self, built, planner, options, time_s, np.asarray(x_now, float), current)


def survey_leg_estimate(g: SurveyGeometry) -> int:
    """Number of survey lines: ceil(width across the lines / spacing), at least 1.

    For orientation 'auto' the largest over 0, 5, ..., 175 degrees (the planner may choose
    any). An estimate for size limits; missions.patterns computes the real pattern.
    """
    v = np.asarray(g.polygon_m, dtype=float)
    angles = [g.orientation_rad] if g.orientation_rad is not None else [math.radians(a) for a in range(0, 180, 5)]
    best = 1
    for a in angles:
        normal = np.array([-math.sin(a), math.cos(a)])
        width = float(np.ptp(v @ normal))
        best = max(best, math.ceil(width / g.line_spacing_m - 1e-9))
    return best


def survey_duration_estimate_s(g: SurveyGeometry) -> float:
    """Rough survey duration (s): (area / spacing + legs x pi r) / survey speed."""
    legs = survey_leg_estimate(g)
    length = g.area_m2 / g.line_spacing_m + legs * math.pi * g.turn_radius_m
    return length / g.survey_speed_m_s


@dataclass(frozen=True)
class SurveyLegs:
    """The survey's pattern and its convex leg timing (the seed of the collocation solve)."""

    pattern: Any
    """missions.patterns.SurveyPattern (legs in flying order, waypoints, total_length_m)."""
    orientation_rad: float
    lengths_m: np.ndarray
    directions: np.ndarray
    """(n, 2) unit vectors of the legs."""
    currents_m_s: np.ndarray
    """(n, 2) mean current along each leg, sampled at the leg's timed passage."""
    timing: Any
    """missions.leg_timing.LegTimingResult (durations_s, speeds_through_water_m_s, energy_J, ...)."""
    durations_s: np.ndarray
    """Leg durations used (the timing's, or L / survey speed if it did not solve)."""
    turn_durations_s: np.ndarray
    """Guesses of the turns between legs (their Dubins length at the survey speed)."""
    drag_coefficient_W_s3_m3: float
    hotel_power_W: float
    min_speed_m_s: float
    max_speed_m_s: float

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data for plan documents: per-leg geometry, current, timing and speeds."""
        res = self.timing
        ok = res is not None and bool(getattr(res, "success", False))
        return {
            "orientation_deg": math.degrees(self.orientation_rad),
            "legs": [[list(a), list(b)] for a, b in self.pattern.legs],
            "lengths_m": self.lengths_m.tolist(),
            "currents_m_s": self.currents_m_s.tolist(),
            "durations_s": self.durations_s.tolist(),
            "turn_durations_s": self.turn_durations_s.tolist(),
            "speeds_through_water_m_s": np.asarray(res.speeds_through_water_m_s).tolist() if ok else None,
            "energy_J": float(res.energy_J) if ok else None,
            "status": None if res is None else str(res.status),
            "drag_coefficient_W_s3_m3": self.drag_coefficient_W_s3_m3,
            "hotel_power_W": self.hotel_power_W,
            "speed_band_m_s": [self.min_speed_m_s, self.max_speed_m_s],
        }


SURVEY_SPEED_BAND = 0.25
"""Leg speeds through the water may differ from survey_speed_m_s by this fraction (photo
overlap is designed for the survey speed) unless limits.min/max_speed_m_s say otherwise."""
LEG_CURRENT_SAMPLES = 5
"""Points per leg at which the current is sampled (at their timed passage) and averaged."""
SURVEY_TIME_MARGIN = 1.5
TURN_TIME_SLACK = 1.15
"""With ``limits.min_turn_radius_m`` a turn's nominal duration is 1.15 x its Dubins length over
the survey speed (and free up to twice that): the Dubins time alone leaves one feasible path, the
Dubins path itself flown exactly at the survey speed."""
"""Without a bound from the mission, a survey may last 1.5 x the convex optimum."""


class _SurveyTimer:
    """Times the legs of a pattern with the convex program, re-sampling the current once at
    the timed passage of each leg. LegTiming objects are kept per leg count (compiled once)."""

    def __init__(self, mission: Mission, g: SurveyGeometry, model: DynamicsModel,
                 current: CurrentField | None) -> None:
        self.m, self.g, self.current = mission, g, current
        # the unsmoothed model: smoothing of max(P, 0) adds a few W at rest that are not load
        veh = mission.vehicle
        exact = model if veh.entry.smoothing_eps == 0 else build_vehicle_model(mission, smoothing=False)
        self.k, self.hotel = cruise_power(exact, veh.id)
        lim = mission.limits
        v = g.survey_speed_m_s
        self.v_lo = lim.min_speed_m_s if lim.min_speed_m_s is not None else (1.0 - SURVEY_SPEED_BAND) * v
        self.v_hi = lim.max_speed_m_s if lim.max_speed_m_s is not None else (1.0 + SURVEY_SPEED_BAND) * v
        self.start = mission.start.xy_m
        self._timers: dict[int, Any] = {}

    def _timer(self, n: int) -> Any:
        if n not in self._timers:
            self._timers[n] = LegTiming(n)
        return self._timers[n]

    def _currents(self, legs: np.ndarray, t_start: np.ndarray, durations: np.ndarray) -> np.ndarray:
        out = np.zeros((len(legs), 2))
        if self.current is None:
            return out
        s = (np.arange(LEG_CURRENT_SAMPLES) + 0.5) / LEG_CURRENT_SAMPLES
        for i, (a, b) in enumerate(legs):
            pts = a[None, :] + s[:, None] * (b - a)[None, :]
            times = t_start[i] + s * durations[i]
            vel = np.asarray(self.current.velocity(pts.T, times), dtype=float).reshape(2, -1)
            out[i] = vel.mean(axis=1)
        return out

    def time(self, pattern: Any, max_total_s: float | None) -> SurveyLegs:
        g = self.g
        legs = np.asarray(pattern.legs, dtype=float).reshape(-1, 2, 2)
        n = len(legs)
        vec = legs[:, 1] - legs[:, 0]
        lengths = np.linalg.norm(vec, axis=1)
        dirs = vec / np.maximum(lengths, 1e-12)[:, None]
        # turns: the pattern's Dubins lengths at the turn radius, at the survey speed (with slack
        # when the plan must also respect a minimum turn radius: TURN_TIME_SLACK)
        slack = TURN_TIME_SLACK if self.m.limits.min_turn_radius_m is not None else 1.0
        turns = slack * np.asarray(pattern.turn_lengths_m(), dtype=float).reshape(-1) / g.survey_speed_m_s
        t_in = float(np.hypot(*(legs[0, 0] - np.asarray(self.start)))) / g.survey_speed_m_s
        durations = lengths / g.survey_speed_m_s
        result = None
        currents = np.zeros((n, 2))
        for k in range(3):
            # sample at nominal passage times, then at the timed ones; the budget keeps the
            # approach and the end inside the limit (a third pass if the end's share grew)
            budget = self._leg_budget(max_total_s, turns, t_in, lengths, durations, legs)
            t_start = t_in + np.concatenate([[0.0], np.cumsum(durations[:-1] + turns)]) if n > 1 \
                else np.array([t_in])
            currents = self._currents(legs, t_start, durations)
            result = self._timer(n).solve(lengths, dirs, currents, self.k, self.hotel, budget,
                                          self.v_lo, self.v_hi)
            if not str(result.status).startswith("optimal"):
                break
            durations = np.asarray(result.durations_s, dtype=float)
            if k >= 1 and (budget is None or (self._leg_budget(max_total_s, turns, t_in, lengths, durations, legs)
                                              or 0.0) >= budget - 1e-9):
                break
        if result is None or not str(result.status).startswith("optimal"):
            durations = lengths / g.survey_speed_m_s
        return SurveyLegs(pattern=pattern, orientation_rad=float("nan"), lengths_m=lengths, directions=dirs,
                          currents_m_s=currents, timing=result, durations_s=durations, turn_durations_s=turns,
                          drag_coefficient_W_s3_m3=self.k, hotel_power_W=self.hotel,
                          min_speed_m_s=self.v_lo, max_speed_m_s=self.v_hi)

    def _leg_budget(self, max_total_s: float | None, turns: np.ndarray, t_in: float, lengths: np.ndarray,
                    durations: np.ndarray, legs: np.ndarray) -> float | None:
        """Time left for the legs (s) under ``max_total_s``: minus the turns, the approach and the
        end: the return to the start at the survey speed, or the final stop's extra time on the
        last line at its timed ground speed (missions/survey_planning.end_stop_m). At least twice
        the approach is reserved, as before campaign c0231. None: no limit, or none left."""
        if max_total_s is None:
            return None
        v = self.g.survey_speed_m_s
        if self.g.return_to_start:
            end_s = float(np.hypot(*(legs[-1, 1] - np.asarray(self.start)))) / v
        else:
            end_s = end_stop_m(SurveySettings(), float(lengths[-1])) * float(durations[-1]) / max(float(lengths[-1]),
                                                                                                 1e-12)
        budget = max_total_s - float(turns.sum()) - max(2.0 * t_in, t_in + end_s)
        return budget if budget > 0 else None

    def energy_J(self, legs: SurveyLegs) -> float:
        """Leg energy of the convex program plus turns at the survey speed (k v^3 + P_hotel)."""
        res = legs.timing
        if res is None or not str(res.status).startswith("optimal"):
            return math.inf
        p_turn = self.k * self.g.survey_speed_m_s ** 3 + self.hotel
        return float(res.energy_J) + p_turn * float(legs.turn_durations_s.sum())


def _survey(mission: Mission, g: SurveyGeometry, model: DynamicsModel, current: CurrentField | None,
            notes: list[str]) -> GeometryBuild:
    timer = _SurveyTimer(mission, g, model, current)
    bound = mission.timing.upper_s if mission.timing is not None else None
    polygon = [tuple(map(float, p)) for p in g.polygon_m]
    start = mission.start.xy_m
    try:
        if g.orientation_rad is None:
            energy_fn: Callable[[Any], float] = lambda pat: timer.energy_J(timer.time(pat, bound))  # noqa: E731
            orientation, pattern = patterns.choose_orientation(polygon, g.line_spacing_m, g.turn_radius_m, energy_fn,
                                                          start_m=start)
            notes.append(f"survey orientation chosen for least energy in the current: "
                         f"{math.degrees(orientation):.0f} deg from east")
        else:
            orientation = g.orientation_rad
            pattern = patterns.lawnmower(polygon, g.line_spacing_m, orientation, g.turn_radius_m, start_m=start)
    except ModelInputError as exc:
        raise MissionValidationError.single(f"survey.{exc.field.split('.')[-1]}" if "." in exc.field
                                            else "survey.polygon_m", exc.value,
                                            f"{format_value(exc.value)} {exc.expected}") from exc
    legs = timer.time(pattern, bound)
    legs = dataclasses.replace(legs, orientation_rad=float(orientation))
    n = len(legs.lengths_m)
    res = legs.timing
    if res is None or not str(res.status).startswith("optimal"):
        notes.append(f"leg timing did not solve (status {getattr(res, 'status', None)!r}); legs seeded at the "
                     f"survey speed {g.survey_speed_m_s:g} m/s")
    else:
        sp = np.asarray(res.speeds_through_water_m_s, dtype=float)
        notes.append(f"leg timing: {n} legs, {legs.lengths_m.sum():.0f} m of lines, speeds through the water "
                     f"{sp.min():.3f}-{sp.max():.3f} m/s, leg energy {float(res.energy_J) / 3600:.1f} Wh "
                     f"(k = {legs.drag_coefficient_W_s3_m3:.1f} W s^3/m^3, P_hotel = {legs.hotel_power_W:.1f} W)")
    # waypoints: the leg ends in flying order; phases in, leg, turn, leg, ..., out
    pts: list[tuple[float, float]] = []
    guesses: list[float] = []
    lg = np.asarray(pattern.legs, dtype=float).reshape(-1, 2, 2)
    t_in = float(np.hypot(*(lg[0, 0] - np.asarray(start)))) / g.survey_speed_m_s
    for i in range(n):
        a, b = (tuple(map(float, lg[i, 0])), tuple(map(float, lg[i, 1])))
        if i == 0:
            if math.dist(a, start) > 1e-6:
                pts.append(a)
                guesses.append(t_in)
        else:
            pts.append(a)
            guesses.append(float(legs.turn_durations_s[i - 1]))
        pts.append(b)
        guesses.append(float(legs.durations_s[i]))
    if g.return_to_start:
        goal_xy = start
        final_guess = math.dist(pts[-1], start) / g.survey_speed_m_s
    else:
        goal_xy = pts.pop()
        final_guess = guesses.pop()
    total = float(sum(guesses) + final_guess)
    wps = tuple(Waypoint(position_m=p, duration_guess_s=max(d, 1e-3)) for p, d in zip(pts, guesses, strict=True))
    t = mission.timing
    if t is not None and t.mode == "fixed":
        timing = build_timing(t)
    elif t is not None and bound is not None:
        lo = t.min_s if t.min_s is not None else 1.0
        timing = Timing(duration_s=float(np.clip(total, lo, bound)), free=True, min_s=lo, max_s=bound)
    else:
        lo = t.min_s if t is not None and t.min_s is not None else 1.0
        timing = Timing(duration_s=total, free=True, min_s=lo, max_s=SURVEY_TIME_MARGIN * total)
        notes.append(f"survey timing free up to {SURVEY_TIME_MARGIN:g} x the convex optimum: "
                     f"{SURVEY_TIME_MARGIN * total:.0f} s")
    notes.append("the OCP passes every leg end; it does not force straight, constant-speed lines between them "
                 "(the leg timing's speeds seed the phases)")
    parts = {
        "initial": Boundary(start_values(mission, model, current)),
        "final": Boundary(goal_values(mission, model, current, goal_xy, rest=True)),
        "timing": timing,
        "objective": build_objective(mission),
        "constraints": build_constraints(mission),
        "waypoints": wps,
        "final_duration_guess_s": max(final_guess, 1e-3),
    }
    return GeometryBuild(parts, extra=legs)


GEOMETRY = SurveyGeometry


REJOIN_RADII = 2.0
"""A vehicle re-planned mid-leg rejoins its line this many turn radii (at least 20 m) ahead."""


def _leg_starts(ocp: Any, legs: SurveyLegs) -> np.ndarray:
    """Start time (s) of every leg in the plan's nominal timeline."""
    t = ocp.t0_s + float(ocp.waypoints[0].duration_guess_s or 0.0)
    out = []
    for i, d in enumerate(legs.durations_s):
        out.append(t)
        t += float(d) + (float(legs.turn_durations_s[i]) if i < len(legs.turn_durations_s) else 0.0)
    return np.asarray(out)


def replan_survey(g: SurveyGeometry, built: Any, planner: Planner, options: PlanOptions, time_s: float,
                  x_now: np.ndarray, current: CurrentField | None) -> tuple[PlanResult, Any]:
    """The rest of a survey from the vehicle's state: the lines not yet flown (the one it is on
    from a rejoin point ahead of it) re-timed by the convex program in the time left, the next
    turn and every later transition re-solved."""
    ocp, legs = built.ocp, built.legs
    m = ocp.model
    cur = current if current is not None else ocp.current
    pat = legs.pattern
    starts = _leg_starts(ocp, legs)
    durs = np.asarray(legs.durations_s, float)
    ix, iy = m.position_index
    pos = np.array([x_now[ix], x_now[iy]])
    rejoin = max(REJOIN_RADII * g.turn_radius_m, 20.0)
    new_legs: list[tuple[tuple[float, float], tuple[float, float]]] = []
    first = int(np.searchsorted(starts, time_s, side="right"))  # the first leg not started yet
    on = first - 1
    if on >= 0 and time_s < starts[on] + durs[on]:
        a, b = (np.asarray(v, float) for v in pat.legs[on])
        e = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
        s_join = float(np.dot(pos - a, e)) + rejoin
        if s_join < float(np.hypot(*(b - a))) - 1.0:
            new_legs.append((tuple(map(float, a + e * s_join)), tuple(map(float, b))))
    new_legs += [(tuple(map(float, a)), tuple(map(float, b))) for a, b in pat.legs[max(first, 0):]]
    if not new_legs:
        raise ModelInputError("time_s", time_s, "is past the survey's last line; plan the recovery as a transit")
    turns = []
    for k in range(len(new_legs) - 1):
        (a0, b0), (a1, b1) = new_legs[k], new_legs[k + 1]
        h0 = math.atan2(b0[1] - a0[1], b0[0] - a0[0])
        h1 = math.atan2(b1[1] - a1[1], b1[0] - a1[0])
        turns.append((k, k + 1, patterns.dubins_path_length_m(b0, h0, a1, h1, g.turn_radius_m)))
    length = float(sum(math.dist(a, b) for a, b in new_legs) + sum(t[2] for t in turns))
    sub = dataclasses.replace(pat, legs=new_legs, waypoints=[p for leg in new_legs for p in leg], turns=turns,
                              total_length_m=length)
    timer = _SurveyTimer(built.mission, g, m, cur)
    timer.start = (float(pos[0]), float(pos[1]))
    tim = ocp.timing
    end = ocp.t0_s + (tim.max_s if tim.free else tim.duration_s)
    new_timing = timer.time(sub, end - time_s)
    new_timing = dataclasses.replace(new_timing, orientation_rad=legs.orientation_rad)
    a0 = new_legs[0][0]
    h_first = math.atan2(new_legs[0][1][1] - a0[1], new_legs[0][1][0] - a0[0])
    h_now = float(x_now[m.heading_index]) if m.heading_index is not None else h_first
    first_s = max(patterns.dubins_path_length_m(tuple(pos), h_now, a0, h_first, g.turn_radius_m)
                  / g.survey_speed_m_s, 10.0)
    rest_ocp = dataclasses.replace(
        ocp, initial=Boundary({s.name: float(x_now[i]) for i, s in enumerate(m.states)}), t0_s=float(time_s),
        current=cur, waypoints=(Waypoint(position_m=(float(a0[0]), float(a0[1])), duration_guess_s=first_s),),
        timing=Timing(duration_s=max(end - time_s, 1.0), free=True, min_s=1.0, max_s=max(end - time_s, 2.0)))
    how = "rejoining the current line" if len(new_legs) > len(pat.legs) - first else "from the next line"
    note = f"re-planned at t = {time_s:g} s: {len(new_legs)} lines left ({how})"
    rest = dataclasses.replace(built, ocp=rest_ocp, legs=new_timing, notes=[*built.notes, note])
    return plan_survey(rest, planner, options), rest
