"""Initial guesses for the transcriptions: straight line, steady-state fill, warm starts.

A guess is plain samples (t_s, x (N, nx), u (N, nu)) that a transcription interpolates
onto its own nodes; warm starts from a previous plan use the same path.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from models.base import DynamicsModel
from optimizer.problem import OCP, depth_index


@dataclass(frozen=True)
class Guess:
    """Samples to interpolate; ``duration_s`` is the horizon length the samples span."""

    t_s: np.ndarray
    x: np.ndarray
    u: np.ndarray
    duration_s: float
    phase_durations_s: tuple[float, ...] | None = None

    def at_global(self, gtau: np.ndarray, phase_durations_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and controls at global normalised times (phase p spans [p, p+1] and lasts
        phase_durations_s[p]); the guess's own time axis is stretched to their sum."""
        T = np.asarray(phase_durations_s, float)
        g = np.asarray(gtau, float)
        p = np.minimum(np.floor(g + 1e-12).astype(int), len(T) - 1)
        cum = np.concatenate([[0.0], np.cumsum(T)])
        t_rel = (cum[p] + T[p] * (g - p)) / cum[-1]
        return self.at(t_rel)

    def at(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and controls at normalised times tau in [0, 1] (linear interpolation)."""
        t = self.t_s[0] + np.asarray(tau) * (self.t_s[-1] - self.t_s[0])
        x = np.column_stack([np.interp(t, self.t_s, self.x[:, i]) for i in range(self.x.shape[1])])
        u = np.column_stack([np.interp(t, self.t_s, self.u[:, i]) for i in range(self.u.shape[1])])
        return x, u


def steady_state_fill(model: DynamicsModel, speeds_m_s: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Steady straight-line states and controls at given surge speeds through the water.

    Solves f_i(x, u) = 0 for every non-kinematic state with the surge fixed, minimising
    |u|^2 (one small IPOPT solve per speed, increasing). Speeds beyond what the model can
    hold are dropped, so the last row is close to the top speed reached. Returns None for
    models without a surge state or when not even the first speed can be held.
    """
    if model.surge_index is None:
        return None
    kin = {i for i in (model.position_index or ()) if i is not None}
    if model.heading_index is not None:
        kin.add(model.heading_index)
    dyn = [i for i in range(model.nx) if i not in kin]
    x, u, v = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu), ca.SX.sym("v")
    f = model.dynamics(x, u, ca.DM.zeros(2))
    g = ca.vertcat(f[dyn], x[model.surge_index] - v)
    for i in kin:
        g = ca.vertcat(g, x[i])
    solver = ca.nlpsol("steady", "ipopt", {"x": ca.vertcat(x, u), "p": v, "f": ca.sumsqr(u), "g": g},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    xs, us = np.zeros((len(speeds_m_s), model.nx)), np.zeros((len(speeds_m_s), model.nu))
    lbx = np.concatenate([model.x_lb, model.u_lb])
    ubx = np.concatenate([model.x_ub, model.u_ub])
    z0 = np.zeros(model.nx + model.nu)
    ok = 0
    # Alternative start: every non-kinematic state at a quarter of its bound (a propeller
    # at rest is a degenerate start for models whose thrust vanishes with speed, n >= 0).
    alt = np.zeros_like(z0)
    for i in dyn:
        hi = model.x_ub[i]
        alt[i] = 0.25 * hi if np.isfinite(hi) and hi > 0 else 1.0
    for k, s in enumerate(np.sort(speeds_m_s)):
        success = False
        for start in (z0, alt):
            trial = start.copy()
            trial[model.surge_index] = s
            sol = solver(x0=trial, p=s, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
            if solver.stats()["success"]:
                success = True
                break
        if not success:
            break
        z = np.asarray(sol["x"]).ravel()
        xs[k], us[k], z0 = z[: model.nx], z[model.nx:], z
        ok = k + 1
    if ok < 2:
        return None
    return xs[:ok], us[:ok]


def _smooth_trapezoid(s: np.ndarray, ramp: float) -> tuple[np.ndarray, np.ndarray]:
    """Normalised progress and speed (mean 1) of a cruise with smooth ramps at both ends.

    The speed rises as sin^2 over the first ``ramp`` fraction of the horizon, holds, and
    falls symmetrically; progress runs from 0 to 1.
    """
    shape = np.ones_like(s)
    up, down = s < ramp, s > 1.0 - ramp
    shape[up] = np.sin(0.5 * np.pi * s[up] / ramp) ** 2
    shape[down] = np.sin(0.5 * np.pi * (1.0 - s[down]) / ramp) ** 2
    mean = 1.0 - ramp  # integral of the shape over [0, 1]
    progress = np.concatenate([[0.0], np.cumsum(0.5 * (shape[1:] + shape[:-1]) * np.diff(s))]) / mean
    return progress / progress[-1], shape / mean


def route_guess(ocp: OCP, n_per_phase: int = 41, steady: tuple[np.ndarray, np.ndarray] | None = None) -> Guess:
    """Through the waypoints along straight legs, each at the constant speed its nominal
    phase duration implies, with smooth ramps at the start and the end of the mission;
    heading along each leg, other states from the steady state at the leg's speed."""

    m = ocp.model
    Tp = phase_duration_guesses(ocp)
    x0, xf = ocp.start_vector(), ocp.goal_vector()
    p0 = np.asarray(m.position_of(x0)).ravel()
    pts = [p0] + [np.asarray(wp.position_m, float) for wp in ocp.waypoints]
    pos_names = {m.states[i].name for i in (m.position_index or ()) if i is not None}
    pts.append(np.asarray(m.position_of(xf)).ravel() if pos_names <= set(ocp.final.values) else pts[-1])
    ts, ps, vs, hs = [], [], [], []
    t_off = 0.0
    T = float(Tp.sum())
    ramp = min(0.05 * T, 0.5 * float(Tp[0]), 0.5 * float(Tp[-1]))
    for q in range(len(Tp)):
        a, b = pts[q], pts[q + 1]
        tt = np.linspace(0.0, Tp[q], n_per_phase)[: -1 if q < len(Tp) - 1 else None]
        frac = tt / Tp[q]
        ts.append(t_off + tt)
        ps.append(a[None, :] + (b - a)[None, :] * frac[:, None])
        vs.append(np.full(tt.size, float(np.hypot(*(b - a))) / Tp[q]))
        hs.append(np.full(tt.size, float(np.arctan2(*(b - a)[::-1])) if np.hypot(*(b - a)) > 0 else np.nan))
        t_off += Tp[q]
    t = np.concatenate(ts)
    pos, speed, head = np.vstack(ps), np.concatenate(vs), np.concatenate(hs)
    env = np.clip(np.minimum(t, T - t) / max(ramp, 1e-9), 0.0, 1.0)
    speed = speed * np.sin(0.5 * np.pi * env) ** 2
    xs = np.tile(x0, (t.size, 1))
    ix, iy = m.position_index if m.position_index is not None else (None, None)
    if ix is not None:
        xs[:, ix] = pos[:, 0]
    if iy is not None:
        xs[:, iy] = pos[:, 1]
    us = np.zeros((t.size, m.nu))
    if m.heading_index is not None:
        head = np.where(np.isnan(head), x0[m.heading_index], np.unwrap(np.nan_to_num(head)))
        xs[:, m.heading_index] = head
    if m.surge_index is not None:
        xs[:, m.surge_index] = speed
        fill = steady_state_fill(m, np.linspace(0.0, max(speed.max(), 1e-3), 6))
        if fill is not None:
            fx, fu = fill
            grid = fx[:, m.surge_index]
            skip = {m.surge_index, m.heading_index, ix, iy}
            for i in range(m.nx):
                if i not in skip:
                    xs[:, i] = np.interp(speed, grid, fx[:, i])
            for j in range(m.nu):
                us[:, j] = np.interp(speed, grid, fu[:, j])
    elif (ku := kinematic_controls(m, np.gradient(pos, t, axis=0))) is not None:
        us[:] = ku
    x_lb, x_ub, u_lb, u_ub = ocp.bounds()
    return Guess(t, np.clip(xs, x_lb, x_ub), np.clip(us, u_lb, u_ub), T, tuple(float(v) for v in Tp))


def kinematic_controls(m: DynamicsModel, vel_m_s: np.ndarray) -> np.ndarray | None:
    """Controls of a point vehicle that realise the velocities through the water ``vel_m_s``
    (N, 2; east, north): (v_e, v_n), or (speed, heading) with the heading unwrapped along time
    and held from the nearest moving sample where the speed is zero (there it is free, and a
    zero guess would leave IPOPT a degenerate heading). None for other models."""
    control = m.options.get("control")
    if m.surge_index is not None or m.nu != 2 or control not in ("velocity", "heading"):
        return None
    vel = np.asarray(vel_m_s, float)
    if control == "velocity":
        return vel.copy()
    speed = np.hypot(vel[:, 0], vel[:, 1])
    moving = speed > 1e-9 * max(float(speed.max(initial=0.0)), 1e-12)
    if not moving.any():
        return np.zeros((len(vel), 2))
    idx = np.flatnonzero(moving)
    psi = np.unwrap(np.arctan2(vel[idx, 1], vel[idx, 0]))
    heading = np.interp(np.arange(len(vel)), idx, psi)  # held at the ends, blended in between
    return np.column_stack([speed, heading])


def straight_line(ocp: OCP, n: int = 201, duration_s: float | None = None, ramp: float = 0.05,
                  shaping: tuple[float, float] | None = None,
                  steady: tuple[np.ndarray, np.ndarray] | None = None) -> Guess:
    """Start to goal along a straight line at constant speed with smooth ramps at the ends
    (or, with ``shaping=(a_max_m_s2, j_max_m_s3)``, along a ruckig-shaped speed profile).
    ``steady`` is a precomputed steady_state_fill table (the Planner caches one per model).

    The speed through the water is L/T/(1 - ramp) on the cruise, zero at both ends; the
    heading follows the line except in the ramps, where it blends into the boundary
    headings; other states and controls come from the steady state at that speed where
    the model allows (a cheap, dynamically consistent fill).
    """
    if ocp.waypoints:
        return route_guess(ocp, steady=steady)
    m = ocp.model
    T = duration_s or ocp.timing.guess_s()
    t = np.linspace(0.0, T, n)
    s = t / T
    progress, shape = _smooth_trapezoid(s, ramp)
    if shaping is not None and m.position_index is not None:
        # A ruckig leg with acceleration and jerk limits (a_max, j_max), stretched to T.
        from optimizer.shaping.legs import shape_leg
        p0 = np.asarray(m.position_of(ocp.start_vector())).ravel()
        p1 = np.asarray(m.position_of(ocp.goal_vector())).ravel()
        dist = float(np.hypot(*(p1 - p0)))
        if dist > 0:
            prof = shape_leg(dist, v_max_m_s=2.5 * dist / T, a_max_m_s2=shaping[0], j_max_m_s3=shaping[1],
                             duration_s=T, n=n)
            progress = np.interp(t, prof.t_s, prof.s_m) / dist
            shape = np.interp(t, prof.t_s, prof.v_m_s) / (dist / T)
    x0, xf = ocp.start_vector(), ocp.goal_vector()
    xs = np.tile(x0, (n, 1))
    goal_given = set(ocp.final.values)
    for i in range(m.nx):
        if m.states[i].name in goal_given:
            xs[:, i] = x0[i] + (xf[i] - x0[i]) * progress
    us = np.zeros((n, m.nu))
    pos = m.position_index
    if pos is not None:
        p0 = np.asarray(m.position_of(x0)).ravel()
        p1 = np.asarray(m.position_of(xf)).ravel() if goal_given else p0
        d = p1 - p0
        L = float(np.hypot(*d))
        speed = L / T * shape
        if m.heading_index is not None and L > 0:
            psi = np.arctan2(d[1], d[0])
            th0 = x0[m.heading_index]
            thf = xf[m.heading_index] if m.states[m.heading_index].name in goal_given else psi
            blend = np.clip(np.minimum(s, 1.0 - s) / ramp, 0.0, 1.0) ** 2
            base = np.where(s < 0.5, th0, thf)
            xs[:, m.heading_index] = (1 - blend) * base + blend * psi
        if m.surge_index is not None:
            xs[:, m.surge_index] = speed
            fill = steady if steady is not None else steady_state_fill(m, np.linspace(0.0, max(speed.max(), 1e-3), 6))
            if fill is not None:
                fx, fu = fill
                grid = fx[:, m.surge_index]
                skip = {m.surge_index, m.heading_index, *(i for i in pos if i is not None)}
                zi = depth_index(m)
                if zi is not None:  # depth is not a function of speed: it keeps its start-to-goal line
                    skip.add(zi)
                for i in range(m.nx):
                    if i not in skip:
                        xs[:, i] = np.interp(speed, grid, fx[:, i])
                for j in range(m.nu):
                    us[:, j] = np.interp(speed, grid, fu[:, j])
        elif L > 0 and (ku := kinematic_controls(m, np.outer(speed, d / L))) is not None:
            us[:] = ku
    x_lb, x_ub, u_lb, u_ub = ocp.bounds()
    return Guess(t, np.clip(xs, x_lb, x_ub), np.clip(us, u_lb, u_ub), T)


def phase_duration_guesses(ocp: OCP) -> np.ndarray:
    """Nominal duration of each phase (s): the waypoints' guesses, or the total guess split in
    proportion to the straight-line leg lengths. Used as the scale of the T_p variables."""
    total = ocp.timing.guess_s()
    if not ocp.waypoints:
        return np.array([total])
    m = ocp.model
    pts = [np.asarray(m.position_of(ocp.start_vector())).ravel()]
    pts += [np.asarray(wp.position_m, float) for wp in ocp.waypoints]
    goal_named = {m.states[i].name for i in (m.position_index or ()) if i is not None} <= set(ocp.final.values)
    pts.append(np.asarray(m.position_of(ocp.goal_vector())).ravel() if goal_named else pts[-1])
    lengths = np.maximum([float(np.hypot(*(b - a))) for a, b in zip(pts, pts[1:], strict=False)], 1e-6)
    share = total * lengths / lengths.sum()
    given = [wp.duration_guess_s for wp in ocp.waypoints] + [ocp.final_duration_guess_s]
    out = np.array([g if g is not None else sh for g, sh in zip(given, share, strict=True)], dtype=float)
    if not ocp.timing.free or all(g is None for g in given):
        out *= total / out.sum()
    # Respect the arrival windows: clip the cumulative passage times into them (keeping the
    # phase at least a quarter of its guess), and spread what remains over the later phases.
    cum = np.cumsum(out)
    end = cum[-1]
    for q, wp in enumerate(ocp.waypoints):
        if wp.window_s is None or wp.window_s == (None, None):
            continue
        lo, hi = wp.window_s
        prev = cum[q - 1] if q > 0 else 0.0
        c = cum[q]
        if lo is not None:
            c = max(c, lo - ocp.t0_s)
        if hi is not None:
            c = min(c, hi - ocp.t0_s)
        c = max(c, prev + 0.25 * out[q])  # a window never squeezes a phase below a quarter of its guess
        rest_old, rest_new = end - cum[q], end - c
        if rest_old > 0 and rest_new > 0:
            cum[q + 1:] = c + (cum[q + 1:] - cum[q]) * rest_new / rest_old
        else:
            # the window pushes this passage past the guessed end: the later phases keep their
            # durations after it (scaling them by rest_new <= 0 would make them negative)
            cum[q + 1:] += c - cum[q]
            end = cum[-1]
        cum[q] = c
    durations = np.diff(np.concatenate([[0.0], cum]))
    # every phase's guess is its duration variable's scale: T_p = w_p * guess_p with w_p >= 0.01,
    # so a guess <= 0 would force the phase to run backwards in time
    return np.maximum(durations, 0.25 * out)


def guess_phase_durations(ocp: OCP, guess: Guess) -> np.ndarray:
    """Phase durations of a guess: its own (a previous solution) or the OCP's nominal ones
    scaled to the guess's horizon."""
    n = len(ocp.waypoints) + 1
    if guess.phase_durations_s is not None and len(guess.phase_durations_s) == n:
        return np.asarray(guess.phase_durations_s, float)
    base = phase_duration_guesses(ocp)
    return base * (guess.duration_s / base.sum())
