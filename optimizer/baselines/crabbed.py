"""Baseline (a): a waypoint behaviour at the best constant speed through the water, crabbed.

What a planner does today (a MOOS-IvP waypoint behaviour at fixed speed): the vehicle holds
one speed through the water and steers so that its velocity over ground points at the goal,
crabbing its heading into the current's cross component. Where the cross component is faster
than the vehicle, it cannot crab: it turns straight into the cross current and is swept (then
re-aims at the goal from wherever it is). "Best" constant speed: among the speeds that reach
the goal in time (by the deadline, or exactly at a fixed duration), the one that spends the
least energy - a 1-D search, every candidate flown through the vehicle model.

How a candidate is flown, by vehicle (frames: x east, y north, m; headings from east, CCW):

- **point vehicle** (``models/vehicles/point.py``, controls = velocity through the water): the
  behaviour *is* a feedback law on the point model's own kinematics, p' = w(p, t) + c(p, t),
  integrated (scipy RK45 with an arrival event, rtol 1e-9) with the electrical energy as a
  quadrature of the model's power function; the chosen speed's controls w(t) are then
  re-simulated open-loop by CVODES (:func:`resimulate_controls`) for the reported energy.
- **vehicles with dynamics** (mUV, ABE, Explorer100): no tuned autopilot exists for them here,
  so the behaviour is flown by the same collocation that plans the optimum, asked to behave
  like a speed controller on a line: energy plus a heavy penalty on the surge speed's departure
  from the constant set speed (``Objective.track_speed``; weight :data:`TRACK_KAPPA` times the
  steady power over v^2, so a 1 % speed error costs as much as 10 % of the power), inside a
  corridor around the straight line (half-width :func:`corridor_half_width_m`). The plan's
  controls are re-simulated by the planner's verification (CVODES) and its re-simulated energy
  is the one reported. When the straight line cannot be held at the candidate speed (the
  point-kinematic flight is swept off it), the candidate is not flown and is reported
  unreachable with the kinematic flight's closest approach.

The flights of the point law (:func:`waypoint_flight`) also serve the other vehicles as the
kinematic reference: the arrival time that brackets the speed search, and the closest approach
of a behaviour that cannot reach the goal.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from models.currents.base import CurrentField
from models.errors import ModelInputError
from optimizer.problem import OCP, Objective, OperatingArea, Timing

if TYPE_CHECKING:
    from optimizer.result import PlanResult

TRACK_KAPPA = 1e3
"""Track weight = TRACK_KAPPA x steady power / v^2: a relative speed error d costs TRACK_KAPPA d^2 of
the power, so the flown speed stays within about 0.1 % of the set speed where the current allows."""

CAPTURE_RADIUS_M = 1e-3
"""The behaviour has arrived when it is this close to the goal (the planner's goal tolerance is 0.05 m)."""


def corridor_half_width_m(length_m: float) -> float:
    """Half-width of the corridor a dynamic vehicle's straight-line baseline must stay in (m):
    2 % of the line's length, at least 3 m (room to turn onto the line and to ramp up from rest)."""
    return max(3.0, 0.02 * float(length_m))


# ---------------------------------------------------------------------------------------
# the behaviour's kinematic flight (the point law)


@dataclass
class Flight:
    """A flight of the waypoint behaviour (or of any prescribed water velocity) in a current.

    ``t_s`` absolute times (s), ``xy_m`` (N, 2) positions east/north, ``water_m_s`` (N, 2) the
    velocity through the water (the point vehicle's controls), ``energy_J`` the point model's
    electrical energy by quadrature (None when no model was given).
    """

    t_s: np.ndarray
    xy_m: np.ndarray
    water_m_s: np.ndarray
    reached: bool
    arrival_s: float | None
    closest_approach_m: float
    energy_J: float | None = None
    note: str = ""

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])


def _behaviour_function(current: CurrentField | None, power: ca.Function | None,
                        control_of_water: Callable[[Any], Any] | None) -> ca.Function:
    """(p, t, goal, v) -> (p', P, w): the waypoint law at speed v and the point model's power."""
    sym = getattr(current, "_symbol_type", ca.SX)  # MX for fields without an SX form (gridded B-splines)
    p, t, goal, v = sym.sym("p", 2), sym.sym("t"), sym.sym("g", 2), sym.sym("v")
    c = current.casadi_function()(p, t, current.parameter_vector()) if current is not None else ca.DM.zeros(2, 1)
    d = goal - p
    dist = ca.sqrt(ca.sumsqr(d) + 1e-18)
    e = d / dist
    c_par = ca.dot(c, e)
    c_perp = c - c_par * e
    n_perp = ca.sqrt(ca.sumsqr(c_perp) + 1e-18)
    can_crab = n_perp <= v
    w_crab = ca.sqrt(ca.fmax(v * v - n_perp * n_perp, 0.0)) * e - c_perp
    w_swept = -v * c_perp / n_perp
    w = ca.if_else(can_crab, w_crab, w_swept)
    pdot = w + c
    pw = power(p, control_of_water(w), c)[0] if power is not None and control_of_water is not None else sym(0.0)
    return ca.Function("behaviour", [p, t, goal, v], [pdot, pw, w, can_crab, ca.vertcat(pdot, pw)])


def point_controls(model: Any, water: Any) -> Any:
    """The point model's controls for a velocity through the water (either control option);
    works on CasADi (2x1) and numpy (N, 2) input."""
    if model.options.get("control") == "heading":
        if isinstance(water, ca.SX | ca.MX):
            return ca.vertcat(ca.sqrt(ca.sumsqr(water)), ca.atan2(water[1], water[0]))
        w = np.asarray(water)
        return np.column_stack([np.hypot(w[:, 0], w[:, 1]), np.unwrap(np.arctan2(w[:, 1], w[:, 0]))])
    return water


def waypoint_flight(current: CurrentField | None, p0: np.ndarray, p1: np.ndarray, speed_m_s: float, t0_s: float,
                    t_max_s: float, *, model: Any = None, samples: int = 801) -> Flight:
    """Fly the waypoint behaviour at ``speed_m_s`` through the water from p0 towards p1, at most
    ``t_max_s`` seconds from ``t0_s``; with a point ``model`` the energy is integrated alongside."""
    if not (np.isfinite(speed_m_s) and speed_m_s > 0):
        raise ModelInputError("baseline.speed_m_s", speed_m_s, "must be > 0 m/s")
    power = model.power if model is not None else None
    fn = _behaviour_function(current, power, (lambda w: point_controls(model, w)) if model is not None else None)
    goal = np.asarray(p1, float)

    one = fn.slice("behaviour_rhs", [0, 1, 2, 3], [4])  # one output: fewer conversions per call

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        return one.call([z[:2], t, goal, speed_m_s])[0].full().ravel()

    def arrive(t: float, z: np.ndarray) -> float:
        return float(np.hypot(*(z[:2] - goal))) - CAPTURE_RADIUS_M

    arrive.terminal, arrive.direction = True, -1  # type: ignore[attr-defined]
    z0 = np.array([p0[0], p0[1], 0.0], float)
    sol = solve_ivp(rhs, (t0_s, t0_s + t_max_s), z0, method="RK45", rtol=1e-9, atol=1e-9, events=arrive,
                    dense_output=samples >= 2)
    reached = bool(sol.status == 1 and len(sol.t_events[0]) > 0)
    t_end = float(sol.t_events[0][0]) if reached else float(sol.t[-1])
    energy = float(sol.y_events[0][0][2]) if reached else float(sol.y[2, -1])
    if samples < 2:  # the search only needs arrival and energy
        closest = 0.0 if reached else float(np.min(np.hypot(sol.y[0] - goal[0], sol.y[1] - goal[1])))
        return Flight(t_s=np.array([t0_s, t_end]), xy_m=np.zeros((0, 2)), water_m_s=np.zeros((0, 2)), reached=reached,
                      arrival_s=t_end if reached else None, closest_approach_m=closest,
                      energy_J=energy if model is not None else None)
    t = np.linspace(t0_s, t_end, samples)
    xy = sol.sol(t).T[:, :2]
    _, _, w_out, crab_out, _ = fn.map(len(t))(xy.T, t.reshape(1, -1), np.tile(goal.reshape(2, 1), (1, len(t))),
                                            np.full((1, len(t)), speed_m_s))
    w = np.asarray(w_out).T
    crab = np.asarray(crab_out).ravel() > 0.5
    dist = np.hypot(xy[:, 0] - goal[0], xy[:, 1] - goal[1])
    note = "" if crab.all() else (f"the cross current exceeds {speed_m_s:.3g} m/s for "
                                  f"{100.0 * (1 - crab.mean()):.0f} % of the flight: the behaviour is swept")
    return Flight(t_s=t, xy_m=xy, water_m_s=w, reached=reached, arrival_s=t_end if reached else None,
                  closest_approach_m=float(np.min(dist)) if not reached else 0.0,
                  energy_J=energy if model is not None else None, note=note)


def holds_line(flight: Flight, p0: np.ndarray, p1: np.ndarray, tolerance_m: float) -> bool:
    """Did the flight stay within ``tolerance_m`` of the straight line from p0 to p1?"""
    e = (p1 - p0) / max(float(np.hypot(*(p1 - p0))), 1e-12)
    rel = flight.xy_m - p0[None, :]
    cross = rel[:, 0] * e[1] - rel[:, 1] * e[0]
    return bool(np.max(np.abs(cross)) <= tolerance_m)


# ---------------------------------------------------------------------------------------
# re-simulation (the same model and current for every plan)


@dataclass
class Resimulation:
    """Controls re-simulated open-loop by CVODES: energy by term (J), final miss (m), path."""

    energy_J: float
    energy_terms_J: dict[str, float]
    goal_miss_m: float
    t_s: np.ndarray
    xy_m: np.ndarray


def resimulate_controls(ocp: OCP, t_s: np.ndarray, u: np.ndarray, *, outputs: int = 401) -> Resimulation:
    """Re-simulate sampled controls (linear in time between the samples) from the OCP's start
    state through its model and current by CVODES (rtol 1e-9), in one integrator call; the
    electrical energy is the quadrature of the model's power terms. Used for the point vehicle's
    baselines, whose controls are samples, not collocation polynomials."""
    m = ocp.model
    t = np.asarray(t_s, float)
    t0, T = float(t[0]), float(t[-1] - t[0])
    uu = np.asarray(u, float).reshape(len(t), m.nu)
    u_fn = ca.interpolant("u_of_t", "linear", [list(t - t0)], uu.ravel().tolist())
    sym = getattr(ocp.current, "_symbol_type", ca.SX)  # MX for fields without an SX form (gridded B-splines)
    x = sym.sym("x", m.nx)
    tau = sym.sym("tau")
    ut = u_fn(tau)
    fn = ocp.current.casadi_function() if ocp.current is not None else None
    vc = (fn(m.current_point(x, ocp.current), t0 + tau, ocp.current.parameter_vector()) if fn is not None
          else ca.DM.zeros(2, 1))
    pw = m.power(x, ut, vc)
    grid = np.linspace(0.0, T, outputs)
    dae = {"x": x, "t": tau, "ode": m.dynamics(x, ut, vc), "quad": pw}
    integ = ca.integrator("resim", "cvodes", dae, 0.0, list(grid[1:]),
                          {"reltol": 1e-9, "abstol": 1e-9, "max_num_steps": 200000,
                           "disable_internal_warnings": True})
    r = integ(x0=ocp.start_vector())
    X = np.column_stack([ocp.start_vector(), np.asarray(r["xf"])]).T
    Q = np.asarray(r["qf"])[:, -1]
    ix, iy = m.position_index  # type: ignore[misc]
    xy = np.column_stack([X[:, ix], X[:, iy]])
    goal = np.asarray(m.position_of(ocp.goal_vector())).ravel()
    from models.base import POWER_TERMS

    terms = {k: float(v) for k, v in zip(POWER_TERMS, Q, strict=True)}
    return Resimulation(energy_J=terms["total"], energy_terms_J=terms,
                        goal_miss_m=float(np.hypot(*(xy[-1] - goal))), t_s=grid + t0, xy_m=xy)


# ---------------------------------------------------------------------------------------
# the outcome of a baseline


@dataclass
class BaselineOutcome:
    """One baseline (or the optimum): plain data apart from ``result`` and ``guess``.

    ``status``: ``reached`` (flown, re-simulated, at the goal) or ``optimal``/``acceptable`` for a
    verified collocation plan; ``unreachable`` (the behaviour never gets to the goal in time:
    ``closest_approach_m`` says how close it came); otherwise the planner's status.
    """

    name: str
    status: str
    energy_J: float | None = None
    """Re-simulated electrical energy (J)."""
    plan_energy_J: float | None = None
    duration_s: float | None = None
    departure_s: float | None = None
    closest_approach_m: float | None = None
    speed_m_s: float | None = None
    hotel_J: float | None = None
    note: str = ""
    path_t_s: np.ndarray | None = None
    path_xy_m: np.ndarray | None = None
    evaluations: list[dict[str, Any]] = field(default_factory=list)
    result: PlanResult | None = None
    guess: Any = None
    """An optimizer.guess.Guess of this plan (seeds the optimum)."""

    @property
    def ok(self) -> bool:
        return self.status in ("reached", "optimal", "acceptable") and self.energy_J is not None

    def as_dict(self, *, path_points: int = 200) -> dict[str, Any]:
        """Plain JSON data (the path subsampled to at most ``path_points`` points)."""
        path = None
        if self.path_xy_m is not None and len(self.path_xy_m):
            idx = np.unique(np.linspace(0, len(self.path_xy_m) - 1, min(path_points, len(self.path_xy_m))).astype(int))
            path = {"t_s": [float(v) for v in np.asarray(self.path_t_s)[idx]],
                    "x_m": [float(v) for v in self.path_xy_m[idx, 0]],
                    "y_m": [float(v) for v in self.path_xy_m[idx, 1]]}
        return {"name": self.name, "status": self.status, "energy_J": _f(self.energy_J),
                "plan_energy_J": _f(self.plan_energy_J), "duration_s": _f(self.duration_s),
                "departure_s": _f(self.departure_s), "closest_approach_m": _f(self.closest_approach_m),
                "speed_m_s": _f(self.speed_m_s), "hotel_J": _f(self.hotel_J), "note": self.note,
                "evaluations": [{k: _f(v) if isinstance(v, float) else v for k, v in e.items()}
                                for e in self.evaluations],
                "path": path}


def _f(v: Any) -> Any:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def outcome_from_plan(name: str, res: PlanResult, ocp: OCP, **extra: Any) -> BaselineOutcome:
    """A collocation plan as an outcome: its verification's re-simulated energy is the energy."""
    from optimizer.guess import Guess

    tr = res.trajectory
    ver = res.verification or {}
    ok = res.success and bool(ver.get("passed"))
    status = res.status if (ok or not res.success) else ("inaccurate" if res.status in ("optimal", "acceptable")
                                                        else res.status)
    m = ocp.model
    xy = None
    guess = None
    if tr is not None and m.position_index is not None:
        ix, iy = m.position_index
        xy = np.column_stack([tr.x[:, ix], tr.x[:, iy]])
        t_u, ui = np.unique(tr.t_s, return_index=True)
        guess = Guess(t_u - t_u[0], tr.x[ui], tr.u[ui], float(t_u[-1] - t_u[0]))
    # a plan that is not verified: how far its re-simulated controls end from the plan (the
    # collocated path itself meets the goal by construction, so it says nothing)
    closest = ver.get("open_loop_goal_error_m") if not ok else 0.0
    return BaselineOutcome(
        name=name, status=status, energy_J=ver.get("resim_energy_J") if ok else None,
        plan_energy_J=tr.total_energy_J if tr is not None else None,
        duration_s=float(tr.t_s[-1] - tr.t_s[0]) if tr is not None else None,
        departure_s=float(tr.t_s[0]) if tr is not None else None,
        closest_approach_m=closest,
        hotel_J=tr.energy_breakdown_J().get("hotel") if tr is not None else None,
        note="" if ok else (res.message or ""), path_t_s=None if tr is None else tr.t_s, path_xy_m=xy,
        result=res, guess=guess, **extra)


# ---------------------------------------------------------------------------------------
# the 1-D search


def search_1d(evaluate: Callable[[float], float], lo: float, hi: float, *, grid: int, refine: int,
              xatol: float) -> tuple[float | None, dict[float, float]]:
    """Minimise ``evaluate`` on [lo, hi]: a coarse grid, then bounded Brent (scipy) on the bracket
    around the best grid point, at most ``refine`` more evaluations. ``evaluate`` returns inf for a
    candidate that does not count (does not reach, not verified). Returns (best x, every evaluation)."""
    seen: dict[float, float] = {}

    def f(x: float) -> float:
        x = float(x)
        if x not in seen:
            seen[x] = float(evaluate(x))
        return seen[x]

    xs = np.linspace(lo, hi, grid) if grid > 1 and hi > lo else np.array([lo])
    vals = [f(x) for x in xs]
    finite = [v for v in vals if np.isfinite(v)]
    if not finite:
        return None, seen
    i = int(np.nanargmin(np.where(np.isfinite(vals), vals, np.inf)))
    if refine > 0 and len(xs) > 1:
        a, b = xs[max(i - 1, 0)], xs[min(i + 1, len(xs) - 1)]
        big = 10.0 * max(abs(v) for v in finite) + 1.0
        minimize_scalar(lambda x: f(x) if np.isfinite(f(x)) else big, bounds=(a, b), method="bounded",
                        options={"maxiter": refine, "xatol": xatol})
    best = min((v, x) for x, v in seen.items() if np.isfinite(v))
    return best[1], seen


# ---------------------------------------------------------------------------------------
# flying a reference by collocation (vehicles with dynamics)


def corridor(p0: np.ndarray, p1: np.ndarray, half_width_m: float) -> OperatingArea:
    """A rectangle around the straight line p0 -> p1 (extended by the half-width at both ends),
    counter-clockwise."""
    L = float(np.hypot(*(p1 - p0)))
    e = (p1 - p0) / max(L, 1e-12)
    n = np.array([-e[1], e[0]])
    a, b = p0 - half_width_m * e, p1 + half_width_m * e
    pts = [a - half_width_m * n, b - half_width_m * n, b + half_width_m * n, a + half_width_m * n]
    return OperatingArea(vertices_m=tuple((float(q[0]), float(q[1])) for q in pts), margin_m=0.0)


def steady_power_W(planner: Any, ocp: OCP, speed_m_s: float) -> float:
    """Electrical power of the model at a steady straight run at ``speed_m_s`` through still water
    (interpolated in the planner's steady-state table)."""
    table = planner.steady_table(ocp)
    if table is None:
        return 1.0
    xs, us = table
    m = ocp.model
    speeds = xs[:, m.surge_index]
    k = int(np.clip(np.searchsorted(speeds, speed_m_s), 1, len(speeds) - 1))
    a = float(np.clip((speed_m_s - speeds[k - 1]) / max(speeds[k] - speeds[k - 1], 1e-12), 0.0, 1.0))
    x = (1 - a) * xs[k - 1] + a * xs[k]
    u = (1 - a) * us[k - 1] + a * us[k]
    return float(np.asarray(m.power(x, u, np.zeros(2)))[0, 0])


def fly_reference(planner: Any, ocp: OCP, options: Any, speed_ref: tuple[tuple[float, float], ...],
                  timing: Timing, half_width_m: float) -> PlanResult:
    """Plan the vehicle flying a surge-speed reference ((t_s from departure, m/s), ...) inside a
    corridor around the straight line (energy + the track penalty), verified by re-simulation."""
    m = ocp.model
    p0 = np.asarray(m.position_of(ocp.start_vector())).ravel()
    p1 = np.asarray(m.position_of(ocp.goal_vector())).ravel()
    v_mean = max(float(np.mean([v for _, v in speed_ref])), 1e-3)
    weight = TRACK_KAPPA * steady_power_W(planner, ocp, v_mean) / v_mean**2
    flown = replace(ocp, objective=Objective(energy_weight=1.0, track_speed=speed_ref, track_weight=weight),
                    constraints=replace(ocp.constraints, operating_area=corridor(p0, p1, half_width_m)),
                    timing=timing).validate()
    return planner.plan(flown, options)


def line_geometry(ocp: OCP) -> tuple[np.ndarray, np.ndarray, float]:
    """(start, goal, distance m) of the OCP's straight line."""
    m = ocp.model
    if m.position_index is None or None in m.position_index:
        raise ModelInputError("vehicle", m.id, "the baselines need a vehicle that moves in x and y")
    p0 = np.asarray(m.position_of(ocp.start_vector())).ravel()
    p1 = np.asarray(m.position_of(ocp.goal_vector())).ravel()
    return p0, p1, float(np.hypot(*(p1 - p0)))


def time_window(ocp: OCP) -> tuple[float, bool]:
    """(the longest the mission may last s, whether its duration is fixed)."""
    tm = ocp.timing
    if tm.free:
        return float(tm.max_s), False  # type: ignore[arg-type]
    return float(tm.duration_s), True  # type: ignore[arg-type]


def top_speed_m_s(planner: Any, ocp: OCP) -> float:
    """The fastest steady speed through the water (the point model's speed limit)."""
    m = ocp.model
    if m.surge_index is None:
        return float(m.options.get("speed_limit_m_s", 1.0))
    v = planner.top_speed(ocp)
    if v is None:
        raise ModelInputError("vehicle", m.id, "has no steady top speed to bound the baselines' search")
    lim = ocp.constraints.max_speed_m_s
    return float(min(v, lim) if lim is not None else v)


# ---------------------------------------------------------------------------------------
# baseline (a)


def crabbed_baseline(planner: Any, ocp: OCP, options: Any, *, grid: int = 5, refine: int = 4,
                     point_grid: int = 8, point_refine: int = 10) -> BaselineOutcome:
    """Baseline (a): the waypoint behaviour at the best constant speed through the water.

    Fixed duration: the speed that arrives exactly at the duration (the mission allows no other).
    Free or deadline: the least-energy speed among those arriving by the longest duration.
    """
    p0, p1, L = line_geometry(ocp)
    T_max, fixed = time_window(ocp)
    v_top = top_speed_m_s(planner, ocp)
    point = ocp.model.surge_index is None
    t0 = float(ocp.t0_s)
    margin = 0.995 if point else 0.95
    v_hi = margin * v_top

    def kin(v: float, samples: int = 0) -> Flight:
        return waypoint_flight(ocp.current, p0, p1, v, t0, T_max, model=ocp.model if point else None,
                               samples=samples)

    top = kin(v_hi, 801)
    if not top.reached:
        return BaselineOutcome("crabbed_constant_speed", "unreachable", closest_approach_m=top.closest_approach_m,
                               speed_m_s=v_hi, path_t_s=top.t_s, path_xy_m=top.xy_m, departure_s=t0,
                               note=f"at {v_hi:.3g} m/s (the top speed) the waypoint behaviour does not reach the "
                                    f"goal within {T_max:g} s; {top.note}".rstrip("; "))

    def late(v: float) -> float:  # > 0 when the flight at v does not arrive within T_max
        f = kin(v)
        return (f.arrival_s - t0 - T_max) if f.reached else T_max

    lo_try = 0.05 * v_hi
    if fixed:  # the speed that arrives exactly at the duration
        v_lo = lo_try if late(lo_try) <= 0 else float(brentq(late, lo_try, v_hi, xtol=1e-7 * v_hi))
    else:  # the grid brackets the slowest speed that arrives in time (slower candidates are inf)
        v_lo = lo_try if point else float(brentq(late, lo_try, v_hi, xtol=1e-3 * v_hi))
    evaluations: list[dict[str, Any]] = []

    if point:
        def energy(v: float) -> float:
            f = kin(v)
            ok = f.reached and (f.arrival_s - t0) <= T_max * (1 + 1e-9)
            evaluations.append({"speed_m_s": v, "reached": ok, "energy_J": f.energy_J if ok else None})
            return float(f.energy_J) if ok else math.inf

        if fixed:
            best_v = v_lo
        else:
            best_v, _ = search_1d(energy, v_lo, v_hi, grid=point_grid, refine=point_refine, xatol=1e-5 * v_hi)
            if best_v is None:
                return BaselineOutcome("crabbed_constant_speed", "unreachable", evaluations=evaluations,
                                       closest_approach_m=top.closest_approach_m, departure_s=t0)
        f = kin(best_v, 2001)
        u = point_controls(ocp.model, f.water_m_s)
        rs = resimulate_controls(ocp, f.t_s, u)
        from optimizer.guess import Guess
        x = f.xy_m
        g = Guess(f.t_s - t0, x, np.asarray(u), f.duration_s)
        return BaselineOutcome(
            "crabbed_constant_speed", "reached" if rs.goal_miss_m <= 0.05 else "inaccurate", energy_J=rs.energy_J,
            plan_energy_J=f.energy_J, duration_s=f.duration_s, departure_s=t0, closest_approach_m=rs.goal_miss_m,
            speed_m_s=best_v, hotel_J=rs.energy_terms_J.get("hotel"), path_t_s=rs.t_s, path_xy_m=rs.xy_m,
            evaluations=evaluations, guess=g,
            note=f"re-simulated goal miss {rs.goal_miss_m:.3g} m; " + f.note if f.note else
            f"re-simulated goal miss {rs.goal_miss_m:.3g} m")

    # vehicles with dynamics: each candidate flown by collocation in the corridor, verified
    hw = corridor_half_width_m(L)
    plans: dict[float, PlanResult] = {}

    def flown_energy(v: float) -> float:
        f = kin(v, 801)
        if not (f.reached and holds_line(f, p0, p1, 0.5 * hw)):
            evaluations.append({"speed_m_s": v, "status": "unreachable", "energy_J": None,
                                "closest_approach_m": f.closest_approach_m, "note": f.note or "leaves the line"})
            return math.inf
        t_arr = float(f.arrival_s - t0)  # type: ignore[operator]
        if fixed:
            tm = Timing(duration_s=T_max)
        else:
            tm = Timing(duration_s=min(1.05 * t_arr, T_max), free=True, min_s=max(0.5 * t_arr, 1.0), max_s=T_max)
        res = fly_reference(planner, ocp, options, ((0.0, v), (T_max, v)), tm, hw)
        plans[v] = res
        ver = res.verification or {}
        ok = res.success and bool(ver.get("passed"))
        e = float(ver["resim_energy_J"]) if ok else math.inf
        evaluations.append({"speed_m_s": v, "status": res.status if ok or not res.success else "inaccurate",
                            "energy_J": e if ok else None})
        return e

    if fixed:
        best_v: float | None = v_lo
        if not np.isfinite(flown_energy(v_lo)):
            best_v = None
    else:
        best_v, _ = search_1d(flown_energy, v_lo, v_hi, grid=grid, refine=refine, xatol=1e-3 * v_hi)
    if best_v is None:
        last = next((plans[v] for v in reversed(list(plans))), None)
        tried = ", ".join(f"{e['speed_m_s']:.3g} m/s: {e['status']}" for e in evaluations)
        return BaselineOutcome("crabbed_constant_speed", "unreachable" if last is None else last.status,
                               closest_approach_m=top.closest_approach_m, path_t_s=top.t_s, path_xy_m=top.xy_m,
                               evaluations=evaluations, departure_s=t0,
                               note=f"no candidate speed was flown to the goal and verified ({tried}); closest "
                                    "approach of the point-kinematic behaviour at the top speed"
                                    + (f"; {top.note}" if top.note else ""))
    out = outcome_from_plan("crabbed_constant_speed", plans[best_v], ocp, speed_m_s=best_v, evaluations=evaluations)
    out.note = (f"flown by collocation as a speed controller (track weight {TRACK_KAPPA:g} x steady power / v^2) "
                f"in a corridor of +-{hw:.3g} m around the line")
    return out
