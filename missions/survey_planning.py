"""Survey planning: constant-speed legs from the convex leg timing, joined by turns that
are planned by collocation through the full vehicle dynamics.

A whole lawnmower as one collocation problem spans hours with second-scale thruster
dynamics (tens of thousands of nodes); the issue's structure is used instead: the legs are
flown at the constant speed through the water the convex program chose (crabbing into the
current so the ground track stays on the line), and every transition - start to the first
line, each turn, the last line back to the recovery point - is an energy-optimal
collocation solve from the steady state on one leg to the steady state on the next, in
the gridded current at the right time. All turns share one NLP structure, so the planner
builds it once and reuses it.

A vehicle with a depth state (abe_3d, docs/depth.md) and an altitude band cannot fly its
lines as steady states: the seabed changes under them. Each line is then a collocation OCP
of its own between the steady states at its ends (depth at mid-band above the seabed there,
heave at rest), at the leg timing's duration, with the altitude band and a corridor
``SurveySettings.line_corridor_m`` either side of the line (an operating area: the
re-simulation checks it like the band). The transitions carry the depth of the lines' ends.
Without an altitude band the lines stay steady at the survey's constant depth.
"""

from __future__ import annotations

import math
import os
import pickle
import sys
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from missions.patterns import dubins_samples, dubins_turn_rad
from models.currents.affine import QuadraticCurrent
from models.trajectory import Trajectory
from optimizer.guess import Guess, straight_line
from optimizer.planner import Planner, PlanOptions
from optimizer.problem import OCP, Boundary, Objective, OperatingArea, Timing, depth_index
from optimizer.result import Certificate, PlanResult, SolverStats

STATUS_ORDER = ("optimal", "acceptable", "inaccurate", "bound_violated", "iteration_limit", "time_limit",
                "restoration_failed", "diverged", "invalid_problem", "error", "infeasible")


def leg_state(ocp: OCP, planner: Planner, position: np.ndarray, ground_velocity: np.ndarray,
              t_s: float, depth_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Steady state and control flying ``ground_velocity`` at ``position`` in the current:
    heading along the water velocity (crab), surge = its magnitude, thrusters steady; at
    ``depth_m`` for a vehicle with a depth state (heave at rest, the trim held)."""
    m = ocp.model
    c = np.zeros(2)
    if ocp.current is not None:  # a current that varies with depth: at the leg's depth
        pt = np.asarray(position, float)
        c = ocp.current.velocity(pt if ocp.current.point_dims == 2 else np.append(pt, depth_m or 0.0), t_s)
    w = ground_velocity - c
    speed = float(np.hypot(*w))
    x = np.zeros(m.nx)
    u = np.zeros(m.nu)
    table = planner.steady_table(ocp)
    if table is not None:
        fx, fu = table
        grid = fx[:, m.surge_index]
        for i in range(m.nx):
            x[i] = np.interp(speed, grid, fx[:, i])
        for j in range(m.nu):
            u[j] = np.interp(speed, grid, fu[:, j])
    x[m.surge_index] = speed
    if m.heading_index is not None:
        x[m.heading_index] = float(np.arctan2(w[1], w[0]))
    ix, iy = m.position_index
    x[ix], x[iy] = position
    i_d = depth_index(m)
    if depth_m is not None and i_d is not None:
        x[i_d] = float(depth_m)
    return x, u


def line_depth_fn(ocp: OCP, depth_m: float | None = None) -> Any:
    """The depth (m, positive down) of a survey line's steady end states at a point, or None for a
    planar vehicle: mid-band above the seabed with an altitude band (as the mission's start and goal
    depths, missions.parts.apply_depth), else ``depth_m`` (the survey's depth; default the start's)."""
    i_d = depth_index(ocp.model)
    if i_d is None:
        return None
    alt = ocp.constraints.altitude
    if alt is not None:
        mid = 0.5 * (alt.min_m + alt.max_m)
        return lambda p: float(alt.seabed.depth_at([np.asarray(p, float)])[0]) - mid
    d = float(depth_m) if depth_m is not None else float(ocp.initial.values.get(ocp.model.states[i_d].name, 0.0))
    return lambda p: d


def _as_boundary(ocp: OCP, x: np.ndarray) -> Boundary:
    return Boundary({s.name: float(x[i]) for i, s in enumerate(ocp.model.states)})


@dataclass(frozen=True)
class Transition:
    """One collocation transition of a survey: plain data, so it can be solved in a worker."""

    name: str
    x_from: np.ndarray
    final: dict[str, float]
    duration_s: float
    t0_s: float
    shape: tuple[Any, ...]
    """(kind, side of the goal, net turn rad, length m, duration s): similar shapes seed each other
    (``similar_shapes``)."""
    box_m: tuple[tuple[float, float], tuple[float, float]]
    """x and y range of the transition's neighbourhood (for the local current fit)."""
    corridor: OperatingArea | None = None
    """A corridor about a survey line to keep to (the stop at the end of the last line, for a
    vehicle with depth over terrain); None: the mission's own operating area."""


@dataclass(frozen=True)
class SurveySettings:
    """How a survey's transitions are planned (one docstring per field)."""

    turn_intervals: int = 40
    """Collocation intervals of a transition (one NLP structure for all the turns)."""
    seconds_per_interval: float = 15.0
    """Longer transitions (the approach, the recovery) get one interval per this many seconds."""
    split_above_s: float = 600.0
    """A recovery longer than this is flown as a turn onto the straight line, a steady cruise
    and a stop, instead of one long transition."""
    end_length_m: float = 100.0
    """Length of that recovery turn and stop along the line (m)."""
    workers: int | None = None
    """Worker processes for the transitions; None: one per core (at most 2) when there are
    more than ``parallel_from`` transitions, else in this process. Results do not depend on it."""
    parallel_from: int = 8
    """Fewest transitions worth starting worker processes for (each imports tidepath and builds
    its own NLPs, about 2 s; the library survey's 18 transitions cost about 30 s of CPU)."""
    local_current: bool = True
    """Plan each transition in a quadratic fit of the current over its neighbourhood and time
    window (about 40 % cheaper per IPOPT iteration than the gridded B-spline); it is verified in
    the real field either way, and re-solved there, from the fitted plan, if the fit's residual
    makes it miss."""
    line_corridor_m: float = 1.0
    """Vehicles with depth over terrain: the half-width (m) of the corridor about a survey line
    that its seabed-following collocation OCP keeps to (an operating area, checked on the
    re-simulated samples to the 5 cm position tolerance)."""
    line_seconds_per_interval: float = 15.0
    """Vehicles with depth over terrain: one collocation interval of a line per this many seconds."""
    line_min_intervals: int = 20
    """Vehicles with depth over terrain: fewest collocation intervals of a line."""


def plan_survey(built: Any, planner: Planner, options: PlanOptions | None = None,
                settings: SurveySettings | None = None) -> PlanResult:
    """Plan a built survey mission (missions.build.BuiltMission with ``legs``).

    The transitions are independent of each other (each joins two steady leg states). They are
    grouped in chains of one shape (turn direction, heading change, length, duration); a chain's
    first transition starts from a guess along the Dubins path at the turn radius, every later
    one from its predecessor, translated, with its multipliers. Chains run in worker processes
    when there are many transitions and cores; the results do not depend on it. Each
    transition is verified by re-simulation in the real current.

    A vehicle with a depth state over terrain (an altitude band) flies each line as a
    seabed-following collocation OCP in a corridor about it (module docstring), verified alike;
    the per-leg energy with its heave share is in ``stats.extra["survey_leg_energy"]`` and the
    legs' totals in ``objective_terms`` (:func:`leg_energy_report`).
    """
    t_wall = time.perf_counter()
    ss = settings or SurveySettings()
    ocp, legs = built.ocp, built.legs
    m = ocp.model
    pat = legs.pattern
    geo = built.mission.geometry
    radius = float(getattr(geo, "turn_radius_m", 0.0) or 0.0)
    opts = options or PlanOptions()
    # One mesh for every transition (the turns then share one built NLP); refinement splits a
    # transition's own mesh only if its re-simulation asks for it.
    opts = replace(opts, collocation=replace(opts.collocation, intervals=ss.turn_intervals))
    n = pat.n_legs
    depth_of = line_depth_fn(ocp, getattr(getattr(built, "mission", None) and built.mission.geometry, "depth_m", None))
    follow = depth_of is not None and ocp.constraints.altitude is not None

    def state(p: Any, v: np.ndarray, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        return leg_state(ocp, planner, p, v, t_s, depth_of(p) if depth_of is not None else None)

    ends = [(np.asarray(a, float), np.asarray(b, float)) for a, b in pat.legs]
    durs = np.asarray(legs.durations_s, float)
    ground = [(b - a) / d for (a, b), d in zip(ends, durs, strict=True)]
    wps = ocp.waypoints
    first_s = float(wps[0].duration_guess_s or 120.0)
    last_s = float(ocp.final_duration_guess_s or first_s)
    turns_s = np.asarray(legs.turn_durations_s, float)
    # -- the transitions and the legs, in time order (no solve needed to lay them out)
    pieces: list[tuple[str, Any]] = []
    transitions: list[Transition] = []
    t = ocp.t0_s
    x_prev = ocp.start_vector()
    for i in range(n):
        x_leg0, u_leg = state(ends[i][0], ground[i], t + (first_s if i == 0 else 0.0))
        dur = first_s if i == 0 else float(turns_s[i - 1])
        transitions.append(_transition(m, "approach" if i == 0 else f"turn{i - 1}", x_prev,
                                       _as_boundary(ocp, x_leg0).values, dur, t, radius))
        pieces.append(("transition", len(transitions) - 1))
        t += dur
        pieces.append(("leg", (i, t, durs[i], x_leg0, u_leg)))
        t += durs[i]
        x_prev, _ = state(ends[i][1], ground[i], t)
    goal = dict(ocp.final.values)
    ix, iy = m.position_index
    p_from = np.array([x_prev[ix], x_prev[iy]])
    p_goal = np.array([goal.get(m.states[ix].name, p_from[0]), goal.get(m.states[iy].name, p_from[1])])
    gap = p_goal - p_from
    dist = float(np.hypot(*gap))
    speed = dist / last_s if last_s > 0 else 0.0
    if last_s > ss.split_above_s and dist > 4 * ss.end_length_m and speed > 0:
        # a long way back: a turn onto the straight line, a steady cruise along it, a stop at
        # the goal (two short transitions of the turns' size instead of one long one)
        e = gap / dist
        v_g = e * speed
        t_end = ss.end_length_m / speed
        p1, p2 = p_from + e * ss.end_length_m, p_goal - e * ss.end_length_m
        x1, u1 = state(p1, v_g, t + t_end)
        transitions.append(_transition(m, "recovery turn", x_prev, _as_boundary(ocp, x1).values, t_end, t, radius))
        pieces.append(("transition", len(transitions) - 1))
        t += t_end
        cruise_s = last_s - 2 * t_end
        ground.append(v_g)
        pieces.append(("cruise", (len(ground) - 1, t, cruise_s, x1, u1)))
        t += cruise_s
        x2, _ = state(p2, v_g, t)
        transitions.append(_transition(m, "recovery stop", x2, goal, t_end, t, radius))
        pieces.append(("transition", len(transitions) - 1))
        t += t_end
    elif dist < 1.0 and durs[-1] > 0:
        # the survey ends at the last line's end: stop there. The last leg ends a stopping
        # distance early and a stop transition covers the rest (an end at speed cannot be an
        # end at rest on the same point without overshooting and coming back).
        kind, (i, t0_leg, d_leg, x0_leg, u0_leg) = pieces[-1]
        v_leg = ground[i]
        speed_leg = float(np.hypot(*v_leg))
        stop_m = end_stop_m(ss, speed_leg * d_leg)
        stop_s = 2.0 * stop_m / speed_leg  # a gentle, linear slow-down takes twice the cruise time
        short = d_leg - stop_m / speed_leg
        pieces[-1] = (kind, (i, t0_leg, short, x0_leg, u0_leg))
        t = t0_leg + short
        x_stop, _ = state(np.asarray(ends[i][1]) - v_leg / speed_leg * stop_m, v_leg, t)
        transitions.append(_transition(m, "recovery stop", x_stop, goal, stop_s, t, radius))
        if follow:  # the stop flies the rest of the line: in its corridor, like the line
            ix_, iy_ = m.position_index
            transitions[-1] = replace(transitions[-1], corridor=line_corridor(
                np.array([x_stop[ix_], x_stop[iy_]]), np.asarray(ends[i][1], float), ss.line_corridor_m))
        pieces.append(("transition", len(transitions) - 1))
        t += stop_s
    else:
        transitions.append(_transition(m, "recovery", x_prev, goal, last_s, t, radius))
        pieces.append(("transition", len(transitions) - 1))
        t += last_s
    lines: list[Line] = []
    if follow:
        # over terrain the lines are OCPs of their own, between the transitions' steady states
        for k, (kind, item) in enumerate(pieces):
            if kind in ("leg", "cruise"):
                i, t0_line, d_line, x0_line, u0_line = item
                x_end = transitions[pieces[k + 1][1]].x_from  # the next transition starts where it ends
                lines.append(Line(name=f"leg{i}" if kind == "leg" else "recovery cruise", kind=kind, index=i,
                                  x_from=np.asarray(x0_line, float), u_from=np.asarray(u0_line, float),
                                  x_to=np.asarray(x_end, float), duration_s=float(d_line), t0_s=float(t0_line)))
                pieces[k] = ("line", len(lines) - 1)
    # -- solve: one chain per shape, each transition seeded from the previous one of its chain
    context = _Context(model=m, current=ocp.current, constraints=ocp.constraints, radius_m=radius,
                       options=opts, settings=ss)
    order = sorted(seed_chains([tr.shape for tr in transitions]), key=len, reverse=True)
    workers = _worker_count(ss, len(transitions), len(order))
    results: dict[int, PlanResult] = {}
    for ks, rs in zip(order, _solve_chains(context, [[transitions[k] for k in ks] for ks in order], planner, workers),
                      strict=True):
        results.update(zip(ks, rs, strict=True))
    segs = [results[k] for k in range(len(transitions))]
    line_res = [solve_line(context, ln, planner) for ln in lines]
    worst = "optimal"
    notes: list[str] = []
    for tr, r in [*zip(transitions, segs, strict=True), *zip(lines, line_res, strict=True)]:
        if STATUS_ORDER.index(r.status) > STATUS_ORDER.index(worst):
            worst = r.status
        if not r.success:
            notes.append(f"{tr.name} ended {r.status}: {r.message}")
    assembled = [("transition", (segs[item], transitions[item].duration_s)) if kind == "transition" else
                 ("line", (line_res[item], lines[item].duration_s, lines[item].kind == "leg")) if kind == "line"
                 else (kind, item) for kind, item in pieces]
    spans: list[tuple[int, int]] = []
    traj, legs_energy_J = _assemble(ocp, planner, assembled, ground, spans)
    solved = [*segs, *line_res]
    cert = _certificate(solved, planned_lines=bool(lines))
    legs_how = "seabed-following collocation legs" if lines else "constant-speed legs"
    stats = SolverStats(method=f"survey: {n} {legs_how} + {len(segs)} collocation transitions",
                        iterations=sum(s.stats.iterations for s in solved),
                        build_time_s=sum(s.stats.build_time_s for s in solved),
                        solve_time_s=sum(s.stats.solve_time_s for s in solved),
                        reused_problem=any(s.stats.reused_problem for s in solved),
                        extra={"legs": n, "transitions": len(segs), "wall_time_s": time.perf_counter() - t_wall,
                               "transition_statuses": [s.status for s in segs],
                               "transition_iterations": [s.stats.iterations for s in segs], "workers": workers,
                               "transition_names": [tr.name for tr in transitions],
                               "transition_turns_rad": [_net_turn(m, s) for s in segs],
                               "chains": len(order)})
    if lines:
        stats.extra["line_statuses"] = [r.status for r in line_res]
        stats.extra["line_iterations"] = [r.stats.iterations for r in line_res]
    what = f"transitions and lines {worst} ({sum(s.success for s in solved)}/{len(solved)} verified)" if lines \
        else f"transitions {worst} ({sum(s.success for s in segs)}/{len(segs)} verified)"
    res = PlanResult(status=worst, message=f"survey of {n} legs: {what}",
                     objective=traj.total_energy_J if traj is not None else float("nan"), trajectory=traj,
                     stats=stats, certificate=cert, diagnosis=notes,
                     objective_terms={"energy_J": traj.total_energy_J if traj is not None else float("nan"),
                                      "duration_s": float(traj.t_s[-1] - traj.t_s[0]) if traj is not None
                                      else t - ocp.t0_s,
                                      "legs_energy_J": legs_energy_J,
                                      "transitions_energy_J": (traj.total_energy_J - legs_energy_J)
                                      if traj is not None else float("nan")})
    viol = [s.accuracy.get("max_constraint_violation", {}).get("dynamics", 0.0) for s in segs]
    res.accuracy = {"max_transition_dynamics_violation": max(viol) if viol else None}
    res.verification = _survey_verification(transitions, segs)
    res.attempts = [{"transition": tr.name, **a} for tr, s in zip(transitions, segs, strict=True)
                    for a in s.attempts]
    if lines:
        lv = [s.accuracy.get("max_constraint_violation", {}).get("dynamics", 0.0) for s in line_res]
        res.accuracy["max_line_dynamics_violation"] = max(lv) if lv else None
        res.verification = _with_lines_verification(res.verification, lines, line_res)
        res.attempts += [{"line": ln.name, **a} for ln, s in zip(lines, line_res, strict=True) for a in s.attempts]
    if depth_of is not None and traj is not None:
        per_leg, totals = leg_energy_report(ocp, traj, pieces, spans, ends, lines, line_res)
        res.stats.extra["survey_leg_energy"] = per_leg
        res.objective_terms.update(totals)
    flown = sum(float(s.trajectory.t_s[-1] - s.trajectory.t_s[0]) for s in segs if s.trajectory is not None)
    _check_duration(ocp, res, sum(tr.duration_s for tr in transitions), flown)
    return res


def end_stop_m(ss: SurveySettings, leg_length_m: float) -> float:
    """Length (m) of the stop that ends a survey at rest on its last line's end. The stop flies
    it as a linear slow-down, in twice the time cruising it would take, so a survey ending there
    is ``end_stop_m / ground speed`` seconds longer than its leg timing (the timing reserves it)."""
    return min(ss.end_length_m, 0.5 * leg_length_m)


def _check_duration(ocp: OCP, res: PlanResult, planned_turns_s: float, flown_turns_s: float) -> None:
    """A survey that ends after the mission's time limit is not a plan of the mission: its status
    says so, with the numbers (campaign c0231: an ABE survey of 3,117.5 s under a 3,035 s
    deadline had been reported optimal; the leg timing had not reserved the final stop's
    slow-down, 155.2 s, and now does: docs/performance.md §17)."""
    traj = res.trajectory
    limit = ocp.timing.max_s if ocp.timing.free else ocp.timing.duration_s
    if traj is None or limit is None or not res.success:
        return
    dur = float(traj.t_s[-1] - traj.t_s[0])
    if dur <= float(limit) * (1 + 1e-6) + 1e-6:
        return
    over = dur - float(limit)
    why = (f"the survey takes {dur:.1f} s, over the mission's limit of {float(limit):g} s by {over:.1f} s (its "
           f"transitions took {flown_turns_s:.1f} s of it, {planned_turns_s:.1f} s planned)")
    res.status = "bound_violated"
    res.message = f"survey exceeds its time limit: {why}"
    res.diagnosis.append(why)
    if res.verification is not None:
        res.verification["passed"] = False
        res.verification.setdefault("failures", []).append(f"bounds: {why}")


def _transition(m: Any, name: str, x_from: np.ndarray, final: dict[str, float], dur: float, t0: float,
                radius: float) -> Transition:
    ix, iy = m.position_index
    ih = m.heading_index
    p0 = np.array([x_from[ix], x_from[iy]])
    p1 = np.array([final.get(m.states[ix].name, p0[0]), final.get(m.states[iy].name, p0[1])])
    h0 = float(x_from[ih]) if ih is not None else 0.0
    h1 = float(final.get(m.states[ih].name, h0)) if ih is not None else 0.0
    d = p1 - p0
    # The heading state is a number, not an angle: the turn ends at h0 plus the Dubins path's
    # net rotation (the leg's heading as written may be a whole turn off, which would force
    # the turn the other way round, and make one turn's solution a poor seed for the next).
    dh = dubins_turn_rad(p0, h0, p1, h1, radius) if ih is not None else 0.0
    final = dict(final)
    if ih is not None and m.states[ih].name in final:
        final[m.states[ih].name] = h0 + dh
    side = float(np.sign(math.cos(h0) * d[1] - math.sin(h0) * d[0]))
    length = float(np.hypot(*d))
    shape = (name if name.startswith(("approach", "recovery")) else "turn", side, float(dh), length, float(dur))
    reach = max(2.5 * radius, 0.25 * float(np.hypot(*d)), 20.0)
    lo, hi = np.minimum(p0, p1) - reach, np.maximum(p0, p1) + reach
    return Transition(name=name, x_from=np.asarray(x_from, float), final=dict(final), duration_s=float(dur),
                      t0_s=float(t0), shape=shape, box_m=((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))))


@dataclass(frozen=True)
class _Context:
    """What every transition shares: the model, the real current, the limits and the options."""

    model: Any
    current: Any
    constraints: Any
    radius_m: float
    options: PlanOptions
    settings: SurveySettings


# Energy plus a small effort term on the commands (1e-3 per unit^2 s, well under 0.01 % of a
# turn's energy): it regularises the thrusters that the energy alone leaves idle.
TRANSITION_OBJECTIVE = Objective(energy_weight=1.0, effort_weight=1e-3)


def _transition_ocp(ctx: _Context, tr: Transition) -> tuple[OCP, Any]:
    """The transition's OCP (in the local affine current) and the real field to verify it in."""
    m = ctx.model
    cons = ctx.constraints
    if tr.corridor is not None:
        cons = replace(cons, operating_area=tr.corridor)
    timing = Timing(tr.duration_s)
    if cons.min_turn_radius_m is not None:  # a radius to respect: free time up to twice the nominal
        timing = Timing(duration_s=tr.duration_s, free=True, min_s=tr.duration_s / 1.15, max_s=2.0 * tr.duration_s)
    current, verify_in = ctx.current, None
    if ctx.current is not None and ctx.settings.local_current and ctx.current.point_dims == 2:
        current = QuadraticCurrent.fit(ctx.current, tr.box_m[0], tr.box_m[1], (tr.t0_s, tr.t0_s + tr.duration_s))
        verify_in = ctx.current
    seg = OCP(model=m, initial=Boundary({s.name: float(tr.x_from[i]) for i, s in enumerate(m.states)}),
              final=Boundary(tr.final), objective=TRANSITION_OBJECTIVE, timing=timing,
              current=current, constraints=cons, t0_s=tr.t0_s, name=tr.name)
    return seg.validate(), verify_in


def _dubins_guess(ctx: _Context, planner: Planner, seg: OCP, tr: Transition) -> Guess:
    """Along the Dubins path at the turn radius, at constant speed, other states steady."""
    m = seg.model
    if m.heading_index is None or m.position_index is None or ctx.radius_m <= 0:
        return straight_line(seg, steady=planner.steady_table(seg))
    ix, iy = m.position_index
    ih = m.heading_index
    p0 = (tr.x_from[ix], tr.x_from[iy])
    p1 = (tr.final.get(m.states[ix].name, p0[0]), tr.final.get(m.states[iy].name, p0[1]))
    h1 = tr.final.get(m.states[ih].name, tr.x_from[ih])
    n = 121
    s_m, pos, head = dubins_samples(p0, float(tr.x_from[ih]), p1, float(h1), ctx.radius_m, n)
    T = tr.duration_s
    t = np.linspace(0.0, T, n)
    x = np.tile(tr.x_from, (n, 1))
    x[:, ix], x[:, iy] = np.interp(t, t, pos[:, 0]), np.interp(t, t, pos[:, 1])
    x[:, ih] = tr.x_from[ih] + (head - head[0])
    speed = float(s_m[-1]) / T
    u = np.zeros((n, m.nu))
    if m.surge_index is not None:
        x[:, m.surge_index] = speed
        table = planner.steady_table(seg)
        if table is not None:
            fx, fu = table
            grid = fx[:, m.surge_index]
            skip = {m.surge_index, ih, ix, iy}
            for i in range(m.nx):
                if i not in skip:
                    x[:, i] = np.interp(speed, grid, fx[:, i])
            for j in range(m.nu):
                u[:, j] = np.interp(speed, grid, fu[:, j])
    _fill_depth(seg, t, x, tr.x_from, tr.final)
    x_lb, x_ub, u_lb, u_ub = seg.bounds()
    return Guess(t_s=t, x=np.clip(x, x_lb, x_ub), u=np.clip(u, u_lb, u_ub), duration_s=T)


def _fill_depth(seg: OCP, t: np.ndarray, x: np.ndarray, x_from: np.ndarray, final: dict[str, float]) -> None:
    """A guess's depth (in place) for a vehicle with a depth state, from ``x_from``'s depth to
    ``final``'s: following the seabed at mid-band with an altitude band, else
    linear; the heave speed to match. Nothing for a planar vehicle."""
    m = seg.model
    i_d = depth_index(m)
    if i_d is None or len(t) < 2:
        return
    d0 = float(x_from[i_d])
    d1 = float(final.get(m.states[i_d].name, d0))
    sgm = (t - t[0]) / max(float(t[-1] - t[0]), 1e-9)
    depth = d0 + (d1 - d0) * sgm
    alt = seg.constraints.altitude
    if alt is not None:
        ix, iy = m.position_index
        follow = alt.seabed.depth_at(np.column_stack([x[:, ix], x[:, iy]])) - 0.5 * (alt.min_m + alt.max_m)
        depth = follow + (d0 - follow[0]) * (1 - sgm) + (d1 - follow[-1]) * sgm
    x[:, i_d] = depth
    heave = m.options.get("heave_state")
    if isinstance(heave, str):
        x[:, m.state_index(heave)] = -np.gradient(depth, t)


def _seed_arrays(m: Any, rep: PlanResult, tr: Transition) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The representative's trajectory moved to start at ``tr``'s position: (t, x, u)."""
    traj = rep.trajectory
    t_u, keep = np.unique(np.asarray(traj.t_s, float), return_index=True)
    x = np.array(traj.x, float)[keep]
    ix, iy = m.position_index
    x[:, ix] += tr.x_from[ix] - x[0, ix]
    x[:, iy] += tr.x_from[iy] - x[0, iy]
    ih = m.heading_index
    if ih is not None:  # whole turns only: the heading is continuous but its number is not unique
        x[:, ih] += 2 * np.pi * round(float(tr.x_from[ih] - x[0, ih]) / (2 * np.pi))
    return t_u - t_u[0], x, np.asarray(traj.u, float)[keep]


def solve_transition(ctx: _Context, tr: Transition, previous: PlanResult | None, planner: Planner) -> PlanResult:
    """Plan one transition, verified in the real field: from the previous transition of its
    chain, translated (its multipliers too), else along its Dubins path."""
    seg, verify_in = _transition_ocp(ctx, tr)
    ss = ctx.settings
    intervals = max(ss.turn_intervals, min(400, math.ceil(tr.duration_s / ss.seconds_per_interval)))
    opts = replace(ctx.options, verify_in=verify_in,
                   collocation=replace(ctx.options.collocation, intervals=intervals))
    if previous is not None and previous.trajectory is not None:
        t, x, u = _seed_arrays(seg.model, previous, tr)
        _fill_depth(seg, t, x, tr.x_from, tr.final)  # a vehicle with depth: the depth of this place
        r = planner.plan(seg, opts, guess=Guess(t_s=t, x=x, u=u, duration_s=tr.duration_s), warm=previous)
    elif tr.corridor is not None:
        r = planner.plan(seg, opts, guess=_stop_guess(seg, tr))
    else:
        r = planner.plan(seg, opts, guess=_dubins_guess(ctx, planner, seg, tr))
    return _in_real_field(planner, seg, opts, r, verify_in, tr.duration_s)


def _stop_guess(seg: OCP, tr: Transition, n: int = 121) -> Guess:
    """A stop along a line: a linear slow-down from the line's speed to rest at the goal (the
    distance 2 L (t/T) - L (t/T)^2), the other states blended from the start's to the goal's."""
    m = seg.model
    T = tr.duration_s
    t = np.linspace(0.0, T, n)
    tau = t / T
    x1 = np.array([tr.final.get(st.name, tr.x_from[i]) for i, st in enumerate(m.states)])
    x = (1 - tau)[:, None] * tr.x_from[None, :] + tau[:, None] * x1[None, :]
    prog = 2 * tau - tau**2
    ix, iy = m.position_index
    for i in (ix, iy):
        x[:, i] = tr.x_from[i] + (x1[i] - tr.x_from[i]) * prog
    if m.heading_index is not None:
        x[:, m.heading_index] = tr.x_from[m.heading_index]
    _fill_depth(seg, t, x, tr.x_from, tr.final)
    x_lb, x_ub, _, _ = seg.bounds()
    return Guess(t_s=t, x=np.clip(x, x_lb, x_ub), u=np.zeros((n, m.nu)), duration_s=T)


def _in_real_field(planner: Planner, seg: OCP, opts: PlanOptions, r: PlanResult, verify_in: Any,
                   duration_s: float) -> PlanResult:
    """``r`` unless the local fit's residual made it miss: then solved in the real field from it."""
    if verify_in is not None and r.status == "inaccurate" and r.trajectory is not None:
        real = replace(seg, current=verify_in)
        fitted = r
        tr_ = fitted.trajectory
        t_u, keep = np.unique(np.asarray(tr_.t_s, float), return_index=True)
        g = Guess(t_s=t_u - t_u[0], x=np.asarray(tr_.x)[keep], u=np.asarray(tr_.u)[keep], duration_s=duration_s)
        r = planner.plan(real, replace(opts, verify_in=None), guess=g)
        r.attempts = [*fitted.attempts, *[{**a, "strategy": f"in the real current: {a['strategy']}"}
                                          for a in r.attempts]]
        r.stats.iterations += fitted.stats.iterations
    return r


@dataclass(frozen=True)
class Line:
    """A survey line (or the recovery's cruise) of a vehicle with depth over terrain, planned as a
    collocation OCP of its own between two steady states (plain data)."""

    name: str
    kind: str
    """'leg' (a survey line) or 'cruise' (the recovery's straight run)."""
    index: int
    """The survey leg's number (for a cruise: its ground-velocity slot)."""
    x_from: np.ndarray
    u_from: np.ndarray
    x_to: np.ndarray
    duration_s: float
    t0_s: float


def line_corridor(a: np.ndarray, b: np.ndarray, half_width_m: float) -> OperatingArea:
    """The rectangle ``half_width_m`` either side of the segment a-b (and as far beyond its ends),
    counter-clockwise: the operating area a line's OCP keeps to."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    e = d / max(float(np.hypot(*d)), 1e-9)
    nrm = np.array([-e[1], e[0]])
    w = float(half_width_m)
    p0, p1 = a - w * e, b + w * e
    verts = (p0 - w * nrm, p1 - w * nrm, p1 + w * nrm, p0 + w * nrm)
    return OperatingArea(vertices_m=tuple((float(v[0]), float(v[1])) for v in verts))


def _line_ocp(ctx: _Context, ln: Line) -> tuple[OCP, Any]:
    """The line's OCP (corridor, altitude band, the local current fit) and the field to verify it in."""
    m = ctx.model
    ix, iy = m.position_index
    a, b = np.array([ln.x_from[ix], ln.x_from[iy]]), np.array([ln.x_to[ix], ln.x_to[iy]])
    cons = replace(ctx.constraints, operating_area=line_corridor(a, b, ctx.settings.line_corridor_m))
    current, verify_in = ctx.current, None
    if ctx.current is not None and ctx.settings.local_current and ctx.current.point_dims == 2:
        reach = max(0.25 * float(np.hypot(*(b - a))), 20.0)
        lo, hi = np.minimum(a, b) - reach, np.maximum(a, b) + reach
        current = QuadraticCurrent.fit(ctx.current, (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])),
                                       (ln.t0_s, ln.t0_s + ln.duration_s))
        verify_in = ctx.current
    x_to = np.array(ln.x_to, float)
    ih = m.heading_index
    if ih is not None:  # a line holds its heading: its end heading is its start's plus the crab change
        x_to[ih] = ln.x_from[ih] + _wrap(float(ln.x_to[ih] - ln.x_from[ih]))
    seg = OCP(model=m, initial=_as_boundary_of(m, ln.x_from), final=_as_boundary_of(m, x_to),
              objective=TRANSITION_OBJECTIVE, timing=Timing(ln.duration_s), current=current, constraints=cons,
              t0_s=ln.t0_s, name=ln.name)
    return seg.validate(), verify_in


def _as_boundary_of(m: Any, x: np.ndarray) -> Boundary:
    return Boundary({s.name: float(x[i]) for i, s in enumerate(m.states)})


def _line_guess(seg: OCP, ln: Line, n: int = 121) -> Guess:
    """Along the line at constant ground speed, the steady states blended from one end to the
    other, the depth following the seabed at mid-band."""
    m = seg.model
    t = np.linspace(0.0, ln.duration_s, n)
    sgm = (t / ln.duration_s)[:, None]
    x = (1 - sgm) * ln.x_from[None, :] + sgm * ln.x_to[None, :]
    ih = m.heading_index
    if ih is not None:
        x[:, ih] = ln.x_from[ih] + _wrap(float(ln.x_to[ih] - ln.x_from[ih])) * sgm[:, 0]
    _fill_depth(seg, t, x, ln.x_from, _as_boundary_of(m, ln.x_to).values)
    u = np.tile(ln.u_from, (n, 1))
    x_lb, x_ub, u_lb, u_ub = seg.bounds()
    return Guess(t_s=t, x=np.clip(x, x_lb, x_ub), u=np.clip(u, u_lb, u_ub), duration_s=ln.duration_s)


def solve_line(ctx: _Context, ln: Line, planner: Planner) -> PlanResult:
    """Plan one seabed-following line, verified in the real field (altitude band and corridor
    on the re-simulated samples)."""
    seg, verify_in = _line_ocp(ctx, ln)
    ss = ctx.settings
    intervals = max(ss.line_min_intervals, min(400, math.ceil(ln.duration_s / ss.line_seconds_per_interval)))
    opts = replace(ctx.options, verify_in=verify_in, collocation=replace(ctx.options.collocation, intervals=intervals))
    r = planner.plan(seg, opts, guess=_line_guess(seg, ln))
    r = _in_real_field(planner, seg, opts, r, verify_in, ln.duration_s)
    r.warm = None
    return r


def solve_chain(ctx: _Context, chain: list[Transition], planner: Planner) -> list[PlanResult]:
    """The transitions of one shape in order, each seeded from the one before."""
    out: list[PlanResult] = []
    prev: PlanResult | None = None
    for tr in chain:
        r = solve_transition(ctx, tr, prev, planner)
        prev = r if r.success else prev
        out.append(r)
    for r in out:
        r.warm = None  # not needed by the survey; keeps results small across processes
    return out


def _worker_count(ss: SurveySettings, n: int, n_chains: int) -> int:
    """Worker processes for ``n`` transitions in ``n_chains`` chains: 1 (this process) where
    none can be started - a program read from stdin (spawned workers re-import the main module)
    or a daemonic process (the HTTP server's worker lanes, Dask's workers)."""
    import multiprocessing as mp

    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    if not main_file or not os.path.exists(main_file) or mp.current_process().daemon:
        return 1
    if ss.workers is not None:
        return max(1, min(int(ss.workers), n_chains))
    if n < ss.parallel_from:
        return 1
    return max(1, min(2, os.cpu_count() or 1, n_chains))


_WORKER: dict[str, Any] = {}


def _init_worker(ctx_path: str) -> None:
    with open(ctx_path, "rb") as fh:
        ctx = pickle.load(fh)  # written by this survey's own process just before
    _WORKER["ctx"], _WORKER["planner"] = ctx, Planner()


def _work(chain: list[Transition]) -> list[PlanResult]:
    return solve_chain(_WORKER["ctx"], chain, _WORKER["planner"])


def _solve_chains(ctx: _Context, chains: list[list[Transition]], planner: Planner,
                  workers: int) -> list[list[PlanResult]]:
    """Solve the chains here, or in ``workers`` processes (spawned: safe beside threads); the
    results do not depend on which."""
    if workers <= 1 or len(chains) <= 1:
        return [solve_chain(ctx, c, planner) for c in chains]
    import multiprocessing as mp
    import tempfile
    from concurrent.futures import ProcessPoolExecutor

    # The context (with a gridded current, megabytes) goes through a file, not the workers'
    # start-up arguments: a spawned worker reads those only after importing tidepath, and the
    # pool starts its workers one after the other, each start blocked until then
    # (docs/performance.md §21).
    with tempfile.TemporaryDirectory(prefix="tidepath-survey-") as tmp:
        ctx_path = os.path.join(tmp, "context.pickle")
        with open(ctx_path, "wb") as fh:
            pickle.dump(for_workers(ctx), fh, protocol=pickle.HIGHEST_PROTOCOL)
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_init_worker,
                                 initargs=(ctx_path,)) as pool:
            return list(pool.map(_work, chains))


def for_workers(ctx: _Context) -> _Context:
    """``ctx`` as it goes to worker processes: without the progress callback (a display of
    this process, often a closure, which neither pickles nor could reach this display)."""
    col = ctx.options.collocation
    if col.iteration_callback is None:
        return ctx
    return replace(ctx, options=replace(ctx.options, collocation=replace(col, iteration_callback=None)))


def _piece_checks(kind: str, pieces: list[Any], results: list[PlanResult]) -> tuple[list[dict], list[str]]:
    """Each piece's verification summary (``kind``: 'transition' or 'line') and the failures, named."""
    per, failures = [], []
    for piece, r in zip(pieces, results, strict=True):
        v = r.verification or {}
        per.append({kind: piece.name, "status": r.status, "passed": bool(v.get("passed", False)),
                    "goal_position_error_m": v.get("goal_position_error_m"),
                    "max_bound_violation": v.get("max_bound_violation")})
        failures += [f"{piece.name}: {f}" for f in v.get("failures", [])]
        if not v:
            failures.append(f"{piece.name}: not verified ({r.status})")
    return per, failures


def _survey_verification(transitions: list[Transition], segs: list[PlanResult]) -> dict[str, Any]:
    """The survey's verification: every transition's, in the real field."""
    per, failures = _piece_checks("transition", transitions, segs)
    errs = [p["goal_position_error_m"] for p in per if p["goal_position_error_m"] is not None]
    return {"passed": not failures, "failures": failures, "transitions": per,
            "goal_position_error_m": max(errs) if errs else None,
            "accuracy_measure": "every transition verified in the real current; the legs are steady states"}


def _net_turn(m: Any, r: PlanResult) -> float | None:
    """A transition's net heading change (rad, counter-clockwise positive), None without a heading."""
    if m.heading_index is None or r.trajectory is None:
        return None
    psi = np.asarray(r.trajectory.x, float)[:, m.heading_index]
    return float(psi[-1] - psi[0])


def similar_shapes(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    """Whether one transition's solution, translated, is a good seed for the other: the same
    kind and side, the net turn within 0.5 rad, the length and the duration within 10 %."""
    return (a[0] == b[0] and a[1] == b[1] and abs(a[2] - b[2]) <= 0.5
            and abs(math.log(max(a[3], 1.0) / max(b[3], 1.0))) <= math.log(1.1)
            and abs(math.log(max(a[4], 1e-3) / max(b[4], 1e-3))) <= math.log(1.1))


def seed_chains(shapes: list[tuple[Any, ...]]) -> list[list[int]]:
    """Transitions (by index, in time order) grouped into chains, each seeded from the one before:
    a transition joins the first chain whose last member is similar to it, else starts one.
    Similarity is to the neighbour, not to a bin, so turns that drift slowly along a survey
    (crab angles change with the current) stay in one chain instead of splitting at a bin edge."""
    chains: list[list[int]] = []
    for k, sh in enumerate(shapes):
        for ch in chains:
            if similar_shapes(shapes[ch[-1]], sh):
                ch.append(k)
                break
        else:
            chains.append([k])
    return chains


def _wrap(angle_rad: float) -> float:
    return float((angle_rad + np.pi) % (2 * np.pi) - np.pi)


def _leg_samples(ocp: OCP, leg: tuple, ground: list[np.ndarray], n: int = 21):
    i, t0, dur, x0, u0 = leg
    ts = t0 + np.linspace(0.0, dur, n)
    xs = np.tile(x0, (n, 1))
    ix, iy = ocp.model.position_index
    xs[:, ix] = x0[ix] + ground[i][0] * (ts - t0)
    xs[:, iy] = x0[iy] + ground[i][1] * (ts - t0)
    us = np.tile(u0, (n, 1))
    return ts, xs, us


def _assemble(ocp: OCP, planner: Planner, pieces: list, ground: list[np.ndarray],
              spans: list[tuple[int, int]] | None = None) -> tuple[Trajectory | None, float]:
    """The whole trajectory in time order, and the electrical energy of the legs alone (J).
    ``spans`` (if given) receives each piece's first and last sample index in the trajectory.

    A transition whose duration was free (a turn radius to respect) may end later than its
    nominal duration; everything after it is shifted by the difference (the legs' steady states
    were laid out at the nominal times: a shift of seconds against currents that change over
    hours)."""
    m = ocp.model
    T, X, U, P, O, E = [], [], [], [], [], []
    acc = np.zeros(4)
    legs_J = 0.0
    shift = 0.0
    count = 0
    for kind, item in pieces:
        first = max(count - 1, 0)
        if kind in ("transition", "line"):
            r, nominal_s = item[0], item[1]
            tr = r.trajectory
            if tr is None:
                return None, float("nan")
            sl = slice(1, None) if T else slice(None)
            T.append(tr.t_s[sl] + shift); X.append(tr.x[sl]); U.append(tr.u[sl])  # noqa: E702
            shift += float(tr.t_s[-1] - tr.t_s[0]) - nominal_s
            P.append(tr.power_W[sl]); O.append(tr.outputs[sl])  # noqa: E702
            E.append(tr.energy_J[sl] + acc)
            acc = acc + tr.energy_J[-1]
            if kind == "line" and item[2]:  # a survey line planned over terrain
                legs_J += float(tr.energy_J[-1][0])
        else:
            ts, xs, us = _leg_samples(ocp, item, ground)
            ts = ts + shift
            pos = m.current_point(xs.T, ocp.current)
            vc = ocp.current.velocity(pos, ts) if ocp.current is not None else np.zeros((2, len(ts)))
            pw = np.asarray(m.power.map(len(ts))(xs.T, us.T, vc)).T
            out = np.asarray(m.outputs.map(len(ts))(xs.T, us.T, vc)).T.reshape(len(ts), -1)
            cum = np.concatenate([[np.zeros(4)], np.cumsum(0.5 * (pw[1:] + pw[:-1]) * np.diff(ts)[:, None], axis=0)])
            T.append(ts[1:]); X.append(xs[1:]); U.append(us[1:])  # noqa: E702
            P.append(pw[1:]); O.append(out[1:]); E.append(cum[1:] + acc)  # noqa: E702
            acc = acc + cum[-1]
            if kind == "leg":  # a survey line (the recovery's cruise is part of the transitions)
                legs_J += float(cum[-1][0])
        count += len(T[-1])
        if spans is not None:
            spans.append((first, count - 1))
    ih = m.heading_index
    if ih is not None:
        # a transition ends at its start heading plus its turn, a leg flies its heading as
        # written: whole turns apart; shifted by whole turns so the heading is continuous
        for k in range(1, len(X)):
            if len(X[k]) and len(X[k - 1]):
                X[k] = X[k].copy()
                X[k][:, ih] -= 2 * np.pi * round(float(X[k][0, ih] - X[k - 1][-1, ih]) / (2 * np.pi))
    return Trajectory(model_id=m.id, t_s=np.concatenate(T), x=np.vstack(X), u=np.vstack(U),
                      power_W=np.vstack(P), energy_J=np.vstack(E), outputs=np.vstack(O), states=m.states,
                      controls=m.controls, output_names=m.output_names,
                      meta={"method": "survey legs + collocation transitions",
                            "current": ocp.current.spec() if ocp.current else None}), legs_J


def _certificate(segs: list[PlanResult], planned_lines: bool = False) -> Certificate | None:
    certs = [s.certificate for s in segs if s.certificate is not None]
    if not certs:
        return None
    if planned_lines:
        note = (f"worst case over the {len(certs)} collocation transitions and seabed-following lines")
        return Certificate(
            hamiltonian_mean=float("nan"),
            hamiltonian_variation=max(c.hamiltonian_variation for c in certs),
            hamiltonian_variation_all=max(c.hamiltonian_variation_all for c in certs),
            hamiltonian_expected_constant=False,
            stationarity_residual=max(c.stationarity_residual for c in certs),
            costate_residual=max(c.costate_residual for c in certs), notes=[note])
    return Certificate(
        hamiltonian_mean=float("nan"),
        hamiltonian_variation=max(c.hamiltonian_variation for c in certs),
        hamiltonian_variation_all=max(c.hamiltonian_variation_all for c in certs),
        hamiltonian_expected_constant=False,
        stationarity_residual=max(c.stationarity_residual for c in certs),
        costate_residual=max(c.costate_residual for c in certs),
        notes=[f"worst case over the {len(certs)} collocation transitions; the legs are steady states "
               "(constant speed and heading, optimal in duration by the convex program)"],
    )


def _with_lines_verification(v: dict[str, Any], lines: list[Line], results: list[PlanResult]) -> dict[str, Any]:
    """The survey's verification with the seabed-following lines' (each re-simulated in the real
    field: the altitude band and the corridor on its samples)."""
    per, line_failures = _piece_checks("line", lines, results)
    failures = [*v.get("failures", []), *line_failures]
    errs = [e for e in [v.get("goal_position_error_m"), *[p["goal_position_error_m"] for p in per]] if e is not None]
    return {**v, "passed": not failures, "failures": failures, "lines": per,
            "goal_position_error_m": max(errs) if errs else None,
            "accuracy_measure": "every transition and every seabed-following line verified in the real current"}


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if len(t) > 1 else 0.0


def leg_energy_report(ocp: OCP, traj: Trajectory, pieces: list, spans: list[tuple[int, int]],
                      ends: list[tuple[np.ndarray, np.ndarray]], lines: list[Line],
                      line_res: list[PlanResult]) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Per survey line, for a vehicle with depth (plain data): its time span, electrical energy
    (total, propulsion, hotel: differences of the trajectory's cumulative energy, so the legs sum
    to the legs' total), the vertical thrusters' propulsion (the model's
    ``options["heave_power_output"]``, trapezoid over the line's samples) and its share of the
    propulsion and of the total, the depth range flown, the seabed and altitude ranges under an
    altitude band, and the largest distance from the line. Also the totals over the legs and over
    the transitions (for ``objective_terms``)."""
    m = ocp.model
    t = np.asarray(traj.t_s, float)
    E = np.asarray(traj.energy_J, float)
    heave_name = m.options.get("heave_power_output")
    heave = traj.output(heave_name) if isinstance(heave_name, str) else np.zeros(len(t))
    i_d = depth_index(m)
    ix, iy = m.position_index
    alt = ocp.constraints.altitude
    by_line = {ln.name: (ln, r) for ln, r in zip(lines, line_res, strict=True)}
    legs: list[dict[str, Any]] = []
    tot = {"E": 0.0, "P": 0.0, "H": 0.0}
    trn = {"E": 0.0, "P": 0.0, "H": 0.0}
    for (kind, item), (a, b) in zip(pieces, spans, strict=True):
        sl = slice(a, b + 1)
        e = E[b] - E[a]
        h = _trapezoid(heave[sl], t[sl])
        if kind == "leg" or (kind == "line" and lines[item].kind == "leg"):
            i = item[0] if kind == "leg" else lines[item].index
            p0, p1 = (np.asarray(v, float) for v in ends[i])
            d = p1 - p0
            e_dir = d / max(float(np.hypot(*d)), 1e-9)
            pos = np.column_stack([traj.x[sl, ix], traj.x[sl, iy]])
            cross = np.abs((pos - p0) @ np.array([-e_dir[1], e_dir[0]]))
            depth = traj.x[sl, i_d]
            row: dict[str, Any] = {
                "leg": int(i), "method": "collocation, seabed-following" if kind == "line" else
                "steady state at constant depth", "t_start_s": float(t[a]), "t_end_s": float(t[b]),
                "length_m": float(np.hypot(*(pos[-1] - pos[0]))), "energy_J": float(e[0]), "propulsion_J": float(e[1]),
                "hotel_J": float(e[3]), "heave_energy_J": h,
                "heave_share_of_propulsion": h / float(e[1]) if e[1] > 0 else None,
                "heave_share_of_total": h / float(e[0]) if e[0] > 0 else None,
                "depth_m": [float(depth.min()), float(depth.max())],
                "max_cross_track_m": float(cross.max())}
            if alt is not None:
                under = alt.seabed.depth_at(pos)
                row["seabed_depth_m"] = [float(under.min()), float(under.max())]
                row["altitude_m"] = [float((under - depth).min()), float((under - depth).max())]
            if kind == "line":
                _, r = by_line[lines[item].name]
                row.update(status=r.status, iterations=int(r.stats.iterations),
                           verified=bool((r.verification or {}).get("passed", False)))
            legs.append(row)
            acc = tot
        else:
            acc = trn
        acc["E"] += float(e[0])
        acc["P"] += float(e[1])
        acc["H"] += h
    totals = {"legs_propulsion_J": tot["P"], "legs_heave_energy_J": tot["H"],
              "legs_heave_share_of_propulsion": tot["H"] / tot["P"] if tot["P"] > 0 else float("nan"),
              "transitions_heave_energy_J": trn["H"]}
    return legs, totals
