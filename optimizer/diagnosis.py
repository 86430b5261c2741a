"""Why a plan cannot work: fast reachability checks before a solve, and after a failure.

Before the solve (milliseconds): the vehicle's top speed through the water (a steady-state
solve under its control bounds) and the current decide whether the goal can be reached
in the time at all. For a uniform current the test is exact for a vehicle that can hold
top speed: the water-relative displacement (goal - start - c T) must be at most v_max T.
For other fields a necessary condition is used: distance <= (v_max + max |c|) T.
After a failed solve, the returned point tells which constraints bind.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from models.base import DynamicsModel
from optimizer.problem import OCP


@dataclass(frozen=True)
class Reachability:
    feasible: bool
    message: str
    max_speed_m_s: float | None


def max_steady_speed(model: DynamicsModel, u_lb: np.ndarray, u_ub: np.ndarray) -> float | None:
    """Top steady speed through the water under the given control bounds (None if unknown)."""
    if model.surge_index is None:
        lim = model.options.get("speed_limit_m_s")
        return float(min(lim, float(np.max(u_ub)) if model.options.get("control") == "heading" else lim)) \
            if lim is not None else None
    kin = {i for i in (model.position_index or ()) if i is not None}
    if model.heading_index is not None:
        kin.add(model.heading_index)
    dyn = [i for i in range(model.nx) if i not in kin]
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    f = model.dynamics(x, u, ca.DM.zeros(2))
    g = f[dyn]
    for i in kin:
        g = ca.vertcat(g, x[i])
    solver = ca.nlpsol("vmax", "ipopt", {"x": ca.vertcat(x, u), "f": -x[model.surge_index], "g": g},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    z0 = np.zeros(model.nx + model.nu)
    z0[model.surge_index] = 0.1
    lbx = np.concatenate([model.x_lb, u_lb])
    ubx = np.concatenate([model.x_ub, u_ub])
    sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
    if not solver.stats()["success"]:
        return None
    return float(np.asarray(sol["x"]).ravel()[model.surge_index])


def _bound_text(ocp: OCP, u_lb: np.ndarray, u_ub: np.ndarray) -> str:
    parts = []
    for s, lo, hi in zip(ocp.model.controls, u_lb, u_ub, strict=True):
        if np.isfinite(lo) and np.isfinite(hi) and abs(lo + hi) < 1e-12:
            parts.append(f"|{s.name}| <= {hi:g} {s.unit}")
    return " and ".join(parts[:1]) if parts else "its control bounds"


def check_reachability(ocp: OCP, v_max: float | None) -> Reachability:
    """Can the goal position be reached within the (maximum) duration?"""
    m = ocp.model
    if m.position_index is None or v_max is None:
        return Reachability(True, "no position goal to check", v_max)
    ix, iy = m.position_index
    names = set(ocp.final.values)
    if ocp.final.mode != "hard" or not all(m.states[i].name in names for i in (ix, iy) if i is not None):
        return Reachability(True, "goal position not a hard constraint", v_max)
    p0 = np.asarray(m.position_of(ocp.start_vector())).ravel()
    p1 = np.asarray(m.position_of(ocp.goal_vector())).ravel()
    T = float(ocp.timing.max_s if ocp.timing.free else ocp.timing.duration_s)  # type: ignore[arg-type]
    _, _, u_lb, u_ub = ocp.bounds()
    btxt = _bound_text(ocp, u_lb, u_ub)
    vmax = v_max if ocp.constraints.max_speed_m_s is None else min(v_max, ocp.constraints.max_speed_m_s)
    dist = float(np.hypot(*(p1 - p0)))
    if ocp.waypoints:
        pts = [p0] + [np.asarray(w.position_m, float) for w in ocp.waypoints] + [p1]
        dist = float(sum(np.hypot(*(b - a)) for a, b in zip(pts, pts[1:], strict=False)))
        c_max = 0.0
        if ocp.current is not None:
            xs, ys = np.array([q[0] for q in pts]), np.array([q[1] for q in pts])
            box = ((xs.min() - 50, xs.max() + 50), (ys.min() - 50, ys.max() + 50))
            t_rng = (ocp.t0_s, ocp.t0_s + T)
            c_max = float(ocp.current.speed_bound(*box, t_rng)) if hasattr(ocp.current, "speed_bound") else 0.0
        if dist > (vmax + c_max) * T:
            return Reachability(False, f"the route is {dist:.1f} m long but at most ({vmax:.3g} + {c_max:.3g}) m/s "
                                f"x {T:g} s = {(vmax + c_max) * T:.1f} m can be covered", v_max)
        return Reachability(True, "route not excluded by the speed bound", v_max)
    cur = ocp.current
    if cur is None:
        if dist > vmax * T:
            return Reachability(False, f"the goal is {dist:.1f} m away but the vehicle covers at most "
                                f"{vmax:.3g} m/s x {T:g} s = {vmax * T:.1f} m at {btxt}", v_max)
        return Reachability(True, "reachable in still water", v_max)
    ts = ocp.t0_s + np.linspace(0.0, T, 9)
    pts = p0[:, None] + (p1 - p0)[:, None] * np.linspace(0.0, 1.0, 9)[None, :]
    samples = np.concatenate([cur.velocity(q, t) for q in _sample_points(ocp, pts) for t in ts], axis=1)
    uniform = np.allclose(samples, samples[:, :1], atol=1e-9)
    if uniform:
        c = samples[:, 0]
        need = p1 - p0 - c * T
        need_speed = float(np.hypot(*need)) / T
        if need_speed > vmax * (1 + 1e-9):
            e = (p1 - p0) / max(dist, 1e-12)
            against = -float(np.dot(c, e))
            if against > vmax:
                msg = (f"the current of {np.hypot(*c):.3g} m/s ({against:.3g} m/s against the direction to the "
                       f"goal) exceeds the vehicle's maximum speed through the water of {vmax:.3g} m/s at {btxt}")
            else:
                msg = (f"the goal needs {need_speed:.3g} m/s through the water against the current of "
                       f"{np.hypot(*c):.3g} m/s, above the vehicle's maximum {vmax:.3g} m/s at {btxt}")
            return Reachability(False, msg, v_max)
        return Reachability(True, "reachable in the uniform current", v_max)
    c_max = float(np.max(np.hypot(samples[0], samples[1])))
    if dist > (vmax + c_max) * T:
        return Reachability(False, f"the goal is {dist:.1f} m away but at most ({vmax:.3g} + {c_max:.3g}) m/s x "
                            f"{T:g} s = {(vmax + c_max) * T:.1f} m can be covered", v_max)
    return Reachability(True, "not excluded by the speed bound", v_max)


def check_rest_end(ocp: OCP, tolerance_m: float) -> Reachability:
    """Can a plan that ends at rest be flown by a vehicle that cannot stop in finite time?

    Only by never moving through the water (``DynamicsModel.stops_in_finite_time``): the vehicle
    drifts with the current from its start. If the goal is a hard position and that drift ends
    (for a free duration: comes at any allowed time) more than ``tolerance_m`` from it, no plan
    exists. A necessary condition, so a pass proves nothing; a failure is a proof."""
    m = ocp.model
    if m.stops_in_finite_time or m.surge_index is None or ocp.final.mode != "hard":
        return Reachability(True, "the vehicle can stop, or the end is not a hard rest", None)
    surge = m.states[m.surge_index]
    end = ocp.final.values.get(surge.name)
    if end is None or float(end) != 0.0:
        return Reachability(True, "the plan does not end at rest", None)
    why = (f"the mission ends at rest ({surge.name} = 0), but {m.id} cannot stop in finite time: no control "
           f"brakes it faster than in proportion to its speed near rest, so once it moves through the water "
           f"it never comes back to rest; a plan ending at rest may only drift at rest from the start")
    start_u = ocp.initial.values.get(surge.name)
    if ocp.initial.mode == "hard" and start_u is not None and float(start_u) > 0.0:
        return Reachability(False, f"{why}, and it starts at {float(start_u):g} {surge.unit}", None)
    if m.position_index is None or any(i is None for i in m.position_index):
        return Reachability(True, "no planar position goal to check the drift against", None)
    ix, iy = m.position_index
    if not all(m.states[i].name in ocp.final.values for i in (ix, iy)):  # type: ignore[index]
        return Reachability(True, "the goal position is free", None)
    p0 = np.asarray(m.position_of(ocp.start_vector()), float).ravel()
    p1 = np.asarray(m.position_of(ocp.goal_vector()), float).ravel()
    cur = ocp.current
    t0 = float(ocp.t0_s)
    if ocp.timing.free:
        t_lo, t_hi = float(ocp.timing.min_s), ocp.timing.max_s
        if t_hi is None:
            return Reachability(True, "no latest end to check the drift against", None)
    else:
        t_lo = t_hi = float(ocp.timing.duration_s)  # type: ignore[arg-type]
    if cur is None:
        miss = float(np.hypot(*(p1 - p0)))
        where = f"in still water drifting at rest stays at the start, {miss:.3g} m from the goal"
    elif cur.point_dims != 2:
        return Reachability(True, "the drift in a depth-varying field is not checked", None)
    else:
        from scipy.integrate import solve_ivp

        sol = solve_ivp(lambda t, p: np.asarray(cur.velocity(p, t), float).ravel(), (t0, t0 + float(t_hi)), p0,
                        rtol=1e-9, atol=1e-9, dense_output=True)
        if not sol.success:
            return Reachability(True, "the drift could not be integrated", None)
        ts = t0 + np.linspace(t_lo, float(t_hi), 1 if t_lo == t_hi else 2001)
        d = np.hypot(*(sol.sol(ts) - p1[:, None]))
        miss = float(d.min())
        if len(ts) > 1:  # the closest pass between two samples, not only at one
            from scipy.optimize import minimize_scalar

            k = int(np.argmin(d))
            lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, len(ts) - 1)]
            best = minimize_scalar(lambda t: float(np.hypot(*(sol.sol(t) - p1))), bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-6 * max(hi - lo, 1e-9)})
            miss = min(miss, float(best.fun))
        where = (f"drifting at rest from the start ends {miss:.3g} m from the goal" if t_lo == t_hi else
                 f"drifting at rest from the start comes no closer than {miss:.3g} m to the goal between "
                 f"{t_lo:g} and {float(t_hi):g} s")
    if miss > tolerance_m:
        return Reachability(False, f"{why}; {where} (tolerance {tolerance_m:g} m)", None)
    return Reachability(True, f"drifting at rest reaches the goal ({where})", None)


def _sample_points(ocp: OCP, pts: np.ndarray) -> list[np.ndarray]:
    """The points (2, N) to sample the current at; for a field that varies with depth, the same
    points at the start and goal depths and the depth state's finite bounds (rows x, y, depth)."""
    cur, m = ocp.current, ocp.model
    if cur is None or cur.point_dims == 2:
        return [pts]
    name = m.options.get("depth_state")
    i = m.state_index(name) if isinstance(name, str) else None
    if i is None:
        return [np.vstack([pts, np.zeros((1, pts.shape[1]))])]
    x_lb, x_ub, _, _ = ocp.bounds()
    depths = {float(ocp.start_vector()[i]), float(ocp.goal_vector()[i])}
    depths |= {float(b) for b in (x_lb[i], x_ub[i]) if np.isfinite(b)}
    return [np.vstack([pts, np.full((1, pts.shape[1]), d)]) for d in sorted(depths)]


def explain_failure(ocp: OCP, x: np.ndarray, u: np.ndarray, t: np.ndarray, v_max: float | None) -> list[str]:
    """What binds at the point a failed solve returned."""
    m = ocp.model
    out = []
    goal = ocp.goal_vector()
    if ocp.final.mode == "hard":
        miss = []
        for name in ocp.final.values:
            i = m.state_index(name)
            err = float(x[-1, i] - goal[i])
            if abs(err) > 1e-4 * max(1.0, abs(goal[i])):
                miss.append(f"{name} misses its goal {goal[i]:g} by {err:+.3g} {m.states[i].unit}")
        if miss:
            out.append("at the returned point " + "; ".join(miss))
    _, _, u_lb, u_ub = ocp.bounds()
    for j, s in enumerate(m.controls):
        span = u_ub[j] - u_lb[j]
        if not np.isfinite(span):
            continue
        at = np.mean((u[:, j] >= u_ub[j] - 1e-3 * span) | (u[:, j] <= u_lb[j] + 1e-3 * span))
        if at > 0.5:
            out.append(f"{s.name} is at its bound [{u_lb[j]:g}, {u_ub[j]:g}] {s.unit} for {100 * at:.0f} % "
                       "of the horizon")
    if v_max is not None and ocp.model.position_index is not None and t.size > 1:
        # name speed only when the mission asks for most of it (not for a reachable, slow goal)
        p0 = np.asarray(m.position_of(ocp.start_vector())).ravel()
        pts = [p0] + [np.asarray(w.position_m, float) for w in ocp.waypoints]
        pts.append(np.asarray(m.position_of(goal)).ravel())
        dist = float(sum(np.hypot(*(b - a)) for a, b in zip(pts, pts[1:], strict=False)))
        # the time the mission allows, not the failed iterate's (a free duration can collapse there)
        tm = ocp.timing
        T = float(tm.max_s if tm.free else tm.duration_s) if (tm.max_s if tm.free else tm.duration_s) else 0.0
        need = dist / T if T > 0 else 0.0
        if need > 0.8 * v_max:
            out.append(f"the mission needs {need:.3g} m/s over ground on average ({dist:.1f} m in {T:g} s), "
                       f"{100 * need / v_max:.0f} % of the vehicle's top steady speed through the water "
                       f"{v_max:.3g} m/s")
    return out
