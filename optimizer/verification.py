"""Is a plan what it claims? Re-simulate its controls with a tight integrator and check every bound.

A plan is reported ``optimal`` only if this check passes (:class:`VerificationSettings`
states the tolerances). What is checked, on the controls a vehicle would actually fly:

- the controls are the solution's own control polynomials (Lagrange through the
  collocation controls), saturated at their bounds the way an actuator saturates (a
  polynomial can leave its bounds between or before the collocation points; by how much is
  reported as ``control_overshoot``);
- **accuracy**: CVODES (BDF, rtol 1e-8) integrates them, interval by interval, in one mapped
  CasADi call from the start state across the horizon: what the vehicle flying the controls
  open-loop does. Its largest distance from the planned positions at the interval ends (the
  goal included) is the accuracy measure, and its deviation per interval drives mesh
  refinement. A vehicle that is open-loop unstable (its model says so: ABE's planar model)
  diverges from any open-loop plan whatever its accuracy; for it every interval is
  re-simulated from its own collocated start (a second mapped call), and the accuracy measure is
  the largest sum of the intervals' position defects over any 60 s window: the drift a tracking
  controller must absorb within about its horizon. The open-loop miss is reported beside it;
- **bounds** on the re-simulated trajectory, sampled ``samples_per_interval`` times per
  interval: state bounds, the power and speed limits, keep-out circles and polygons, the
  operating area, the land margin, the altitude band above a seabed surface;
- **energy**: the re-simulated electrical energy (quadrature of the power) against the
  plan's, reported.

Everything runs batched: one mapped integrator call for the global run, one for the local
run, one mapped evaluation of power and current over all samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from optimizer.problem import OCP, KeepOutCircle, KeepOutPolygon, depth_index, halfplanes
from optimizer.transcription.collocation import (
    TURN_SPEED_FLOOR_M_S,
    BuiltCollocation,
    CollocationSolution,
    lagrange_basis,
)


@dataclass(frozen=True)
class VerificationSettings:
    """Tolerances of the verification (one docstring per field)."""

    goal_tolerance_m: float = 0.05
    """Largest re-simulated goal position error (m) of an ``optimal`` plan."""
    local_tolerance: float = 5e-3
    """Largest local (per-interval) error in units of the state scales; drives refinement."""
    state_tolerance: float = 1e-3
    """A re-simulated state may cross its bound by this fraction of the state's scale."""
    power_tolerance: float = 0.01
    """Power may exceed ``max_power_W`` by this fraction."""
    speed_tolerance: float = 0.01
    """Speed may exceed ``max_speed_m_s`` (or undercut ``min_speed_m_s``) by this fraction."""
    position_tolerance_m: float = 0.05
    """Keep-out zones and the operating area may be crossed by this much (m)."""
    drift_window_s: float = 60.0
    """Open-loop unstable vehicles: the position defects are summed over any window this long
    (the drift a tracking controller corrects within about its horizon) and judged against the
    goal tolerance."""
    samples_per_interval: int = 4
    """Re-simulated samples per interval at which bounds are checked."""
    rtol: float = 1e-8
    """CVODES relative (and absolute) tolerance; the planner passes RefinementSettings.resim_rtol."""


@dataclass
class VerificationReport:
    """What the re-simulation found (plain data; :meth:`as_dict` for documents)."""

    local_error: np.ndarray
    """(K,) per interval, scaled max-norm of the re-simulated state against the collocated one at
    the interval's end: from the start for a stable vehicle (the accumulated drift), from the
    interval's own start for an open-loop unstable one (its defect)."""
    final_state_sim: np.ndarray
    final_state_colloc: np.ndarray
    goal_position_error_m: float | None
    """The accuracy measure judged (m): the largest distance of the open-loop re-simulation
    from the planned path at the interval ends (the goal, for a hard goal, included), or, for
    an open-loop unstable vehicle, the summed local position defects."""
    open_loop_goal_error_m: float | None
    """Largest distance between the open-loop re-simulation from the start and the planned
    positions at the interval ends, the end (the goal) included (m)."""
    summed_local_position_defect_m: float | None
    """Open-loop unstable vehicles: the largest sum of interval position defects over any
    ``drift_window_s`` window (m)."""
    final_state_error: float
    resim_energy_J: float
    plan_energy_J: float
    violations: dict[str, float]
    """Largest violation per group beyond its tolerance's reference (>= 0; 0 is none)."""
    control_overshoot: float
    """Largest excursion of a control polynomial beyond its bounds, as a fraction of the range."""
    open_loop_unstable: bool
    settings: VerificationSettings
    failures: list[str] = field(default_factory=list)
    violating_intervals: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    """Intervals with a sample beyond a bound's tolerance (mesh refinement splits them)."""
    state_excess: dict[str, tuple[float, float]] = field(default_factory=dict)
    """States whose re-simulation crosses a bound beyond the tolerance: name -> (how far below
    the lower bound, how far above the upper bound), in the state's own unit (0 where it holds)."""

    @property
    def accurate(self) -> bool:
        return not any(f.startswith("accuracy") for f in self.failures)

    @property
    def bounds_hold(self) -> bool:
        return not any(f.startswith("bound") for f in self.failures)

    @property
    def passed(self) -> bool:
        return not self.failures

    def as_dict(self) -> dict[str, Any]:
        s = self.settings
        return {
            "passed": self.passed,
            "failures": list(self.failures),
            "goal_position_error_m": self.goal_position_error_m,
            "open_loop_goal_error_m": self.open_loop_goal_error_m,
            "summed_local_position_defect_m": self.summed_local_position_defect_m,
            "accuracy_measure": f"position drift over {s.drift_window_s:g} s, summed interval defects "
                                "(open-loop unstable vehicle)"
            if self.open_loop_unstable else "open-loop re-simulation from the start",
            "max_local_error_scaled": float(np.max(self.local_error)) if self.local_error.size else 0.0,
            "final_state_error_scaled": float(self.final_state_error),
            "resim_energy_J": self.resim_energy_J,
            "plan_energy_J": self.plan_energy_J,
            "max_bound_violation": {k: float(v) for k, v in self.violations.items()},
            "state_excess": {k: list(v) for k, v in self.state_excess.items()},
            "control_overshoot_fraction": float(self.control_overshoot),
            "tolerances": {"goal_position_m": s.goal_tolerance_m, "state_fraction_of_scale": s.state_tolerance,
                           "power_fraction": s.power_tolerance, "speed_fraction": s.speed_tolerance,
                           "position_m": s.position_tolerance_m, "local_error_scaled": s.local_tolerance},
            "integrator": f"cvodes rtol {s.rtol:g}, {s.samples_per_interval} samples per interval",
        }


class Verifier:
    """The batched re-simulation of one built problem's solutions (built once, reused)."""

    def __init__(self, ocp: OCP, built: BuiltCollocation, settings: VerificationSettings | None = None) -> None:
        s = settings or VerificationSettings()
        m = ocp.model
        self.settings, self.model, self.built = s, m, built
        self.rtol = s.rtol
        d = built.d
        nodes = built.tau_root[1:]
        n_field = ocp.current.n_parameters if ocp.current is not None else 0
        fn = ocp.current.casadi_function() if ocp.current is not None else None
        x, tau = ca.SX.sym("x", m.nx), ca.SX.sym("tau")
        U = ca.SX.sym("U", m.nu * d)
        lo, hi = ca.SX.sym("u_lb", m.nu), ca.SX.sym("u_ub", m.nu)
        t0, dur, fp = ca.SX.sym("t0"), ca.SX.sym("dur"), ca.SX.sym("fp", n_field)
        basis = []
        for j in range(d):
            lj = 1
            for r in range(d):
                if r != j:
                    lj = lj * (tau - nodes[r]) / (nodes[j] - nodes[r])
            basis.append(lj)
        u = ca.fmin(ca.fmax(ca.mtimes(ca.reshape(U, m.nu, d), ca.vertcat(*basis)), lo), hi)
        t = t0 + dur * tau
        vc = fn(m.current_point(x, ocp.current), t, fp) if fn is not None else ca.DM.zeros(2, 1)
        p = ca.vertcat(U, t0, dur, fp, lo, hi)
        dae = {"x": x, "p": p, "t": tau, "ode": dur * m.dynamics(x, u, vc), "quad": dur * m.power(x, u, vc)[0]}
        n_s = int(s.samples_per_interval)
        self.sample_taus = np.linspace(0.0, 1.0, n_s + 1)[1:]
        integ = ca.integrator("verify", "cvodes", dae, 0.0, list(self.sample_taus),
                              {"reltol": s.rtol, "abstol": s.rtol, "max_num_steps": 200000,
                               "disable_internal_warnings": True})
        x0, pp = ca.MX.sym("x0", m.nx), ca.MX.sym("p", p.numel())
        r = integ(x0=x0, p=pp)
        X, Q = r["xf"], r["qf"]
        step = ca.Function("step", [x0, pp], [X[:, -1], X, Q[:, -1]])
        K = built.K
        self._global = step.mapaccum("verify_global", K)
        self._local = step.map(K, "serial")
        xs, us_, ts_, fps_ = ca.SX.sym("x", m.nx), ca.SX.sym("u", m.nu), ca.SX.sym("t"), ca.SX.sym("fp", n_field)
        vcs = fn(m.current_point(xs, ocp.current), ts_, fps_) if fn is not None else ca.DM.zeros(2, 1)
        pw = m.power(xs, us_, vcs)
        rate = m.dynamics(xs, us_, vcs)[m.heading_index] if m.heading_index is not None else ca.DM(0.0)
        self._power = ca.Function("power", [xs, us_, ts_, fps_], [pw[0], rate]).map(K * n_s)
        self.unstable = bool(m.open_loop_unstable)

    def _params(self, ocp: OCP, raw: CollocationSolution) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-interval parameter columns, the interval start times and durations."""
        mesh = np.asarray(raw.mesh)
        durs = raw.interval_durations()
        t_starts = raw.time_of(mesh[:-1])
        fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
        _, _, u_lb, u_ub = ocp.bounds()
        K = self.built.K
        U = raw.uc.reshape(K, -1)  # per interval: the controls at node 0, node 1, ... (ca.reshape's order)
        P = np.column_stack([U, t_starts, durs, np.tile(fp, (K, 1)), np.tile(u_lb, (K, 1)), np.tile(u_ub, (K, 1))])
        return P.T, t_starts, durs

    def local_errors(self, ocp: OCP, raw: CollocationSolution) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each interval re-simulated from its collocated start: (scaled error per interval,
        end states (K, nx), samples (K n_s, nx)). One mapped call."""
        P, _, _ = self._params(ocp, raw)
        l_end, l_X, _ = self._local(raw.xs[:-1].T, P)
        l_end = np.asarray(l_end).T
        return np.max(np.abs(l_end - raw.xs[1:]) / raw.x_scale, axis=1), l_end, np.asarray(l_X).T

    def check(self, ocp: OCP, raw: CollocationSolution, plan_energy_J: float = float("nan")) -> VerificationReport:
        """Re-simulate and check; an integrator that cannot follow the controls (a stiff blow-up,
        CVODES' step limit) is itself a failed verification, reported, never an exception."""
        try:
            return self._check(ocp, raw, plan_energy_J)
        except RuntimeError as exc:
            msg = str(exc).strip().splitlines()
            why = next((line for line in msg if "CV_" in line or "mxstep" in line or "step" in line), msg[0] if msg
                       else "unknown")
            K = self.built.K
            return VerificationReport(
                local_error=np.full(K, np.inf), final_state_sim=np.full(self.model.nx, np.nan),
                final_state_colloc=raw.xs[-1], goal_position_error_m=float("inf"), open_loop_goal_error_m=None,
                summed_local_position_defect_m=None, final_state_error=float("inf"), resim_energy_J=float("nan"),
                plan_energy_J=float(plan_energy_J), violations={}, control_overshoot=0.0,
                open_loop_unstable=self.unstable, settings=self.settings,
                failures=[f"accuracy: the re-simulation of the controls failed ({why[:200]})"],
                violating_intervals=np.arange(K))

    def _check(self, ocp: OCP, raw: CollocationSolution, plan_energy_J: float) -> VerificationReport:
        s, m, built = self.settings, self.model, self.built
        K, n_s = built.K, len(self.sample_taus)
        P, t_starts, durs = self._params(ocp, raw)
        g_end, g_X, g_Q = self._global(raw.xs[0], P)
        g_end, g_X, g_Q = np.asarray(g_end), np.asarray(g_X), np.asarray(g_Q)
        x_end = g_end[:, -1]
        resim_E = float(np.sum(g_Q))
        # the global run against the plan at every interval end, in units of the state scales
        drift = np.max(np.abs(g_end.T - raw.xs[1:]) / raw.x_scale, axis=1)
        # -- accuracy: where the controls take the vehicle against where the plan says it is
        # (at the end: the goal itself when the goal is a hard constraint). An open-loop
        # unstable vehicle is judged by its intervals' own defects (the local run).
        goal_err = ol_err = summed = None
        idx = [i for i in (m.position_index or ()) if i is not None]
        if idx:
            ol_err = float(np.max(np.linalg.norm(g_end.T[:, idx] - raw.xs[1:, idx], axis=1)))
        if self.unstable:
            local, l_end, X = self.local_errors(ocp, raw)
            if idx:
                defect = np.linalg.norm(l_end[:, idx] - raw.xs[1:, idx], axis=1)
                summed = _windowed_sum(t_starts + durs, defect, s.drift_window_s)
            goal_err = summed
        else:
            local, X = drift, g_X.T
            goal_err = ol_err
        fse = float(np.max(np.abs(x_end - raw.xs[-1]) / raw.x_scale))
        # -- samples (K n_s, nx): the global run where the vehicle is stable, the local runs otherwise
        tt = (t_starts[:, None] + durs[:, None] * self.sample_taus[None, :]).ravel()
        B = lagrange_basis(built.tau_root[1:], self.sample_taus)  # (n_s, d)
        U_raw = np.einsum("sd,kdu->ksu", B, raw.uc).reshape(K * n_s, m.nu)
        x_lb, x_ub, u_lb, u_ub = ocp.bounds()
        U = np.clip(U_raw, u_lb, u_ub)
        span = np.where(np.isfinite(u_ub - u_lb) & (u_ub > u_lb), u_ub - u_lb, 1.0)
        over = np.maximum(np.maximum(U_raw - u_ub, u_lb - U_raw), 0.0) / span
        overshoot = float(np.max(over)) if over.size else 0.0
        fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
        viol: dict[str, float] = {}
        failures: list[str] = []
        bad = np.zeros(K * n_s, dtype=bool)  # samples beyond a tolerance
        # states, in units of their scales
        sc = raw.x_scale
        below = np.where(np.isfinite(x_lb), (x_lb - X) / sc, 0.0)
        above = np.where(np.isfinite(x_ub), (X - x_ub) / sc, 0.0)
        worst_state = np.max(np.maximum(below, above), axis=0)
        bad |= np.max(np.maximum(below, above), axis=1) > s.state_tolerance
        viol["states_scaled"] = float(max(np.max(worst_state), 0.0))
        state_excess = {m.states[i].name: (float(max(np.max(below[:, i]), 0.0) * sc[i]),
                                     float(max(np.max(above[:, i]), 0.0) * sc[i]))
                  for i in np.flatnonzero(worst_state > s.state_tolerance)}
        if viol["states_scaled"] > s.state_tolerance:
            i = int(np.argmax(worst_state))
            failures.append(f"bounds: the re-simulated {m.states[i].name} leaves its bounds [{x_lb[i]:g}, "
                            f"{x_ub[i]:g}] {m.states[i].unit} by {worst_state[i] * sc[i]:.3g} "
                            f"(tolerance {s.state_tolerance:g} x scale {sc[i]:.3g})")
        c = ocp.constraints
        if c.max_power_W is not None or c.min_turn_radius_m is not None:
            pw_out, rate_out = self._power(X.T, U.T, tt.reshape(1, -1), np.tile(fp.reshape(-1, 1), (1, K * n_s)))
            pw, rate = np.asarray(pw_out).ravel(), np.asarray(rate_out).ravel()
        if c.min_turn_radius_m is not None and m.surge_index is not None:
            allowed = np.sqrt(X[:, m.surge_index] ** 2 + TURN_SPEED_FLOOR_M_S**2)
            excess = np.abs(rate) * c.min_turn_radius_m - allowed
            v = float(max(np.max(excess), 0.0))
            viol["turn_rate_times_radius_m_s"] = v
            bad |= excess > s.speed_tolerance * allowed
            if np.any(excess > s.speed_tolerance * allowed):
                i = int(np.argmax(excess / allowed))
                failures.append(f"bounds: the re-simulated turn reaches a radius of "
                                f"{allowed[i] / max(abs(rate[i]), 1e-12):.3g} m, tighter than min_turn_radius_m "
                                f"{c.min_turn_radius_m:g} m")
        if c.max_power_W is not None:
            v = float(max(np.max(pw) - c.max_power_W, 0.0))
            bad |= pw > c.max_power_W * (1 + s.power_tolerance)
            viol["power_W"] = v
            if v > s.power_tolerance * c.max_power_W:
                failures.append(f"bounds: re-simulated power reaches {np.max(pw):.4g} W above max_power_W "
                                f"{c.max_power_W:g} W")
        if m.surge_index is not None and (c.max_speed_m_s is not None or c.min_speed_m_s is not None):
            v_s = X[:, m.surge_index]
            v = 0.0
            if c.max_speed_m_s is not None:
                v = max(v, float(np.max(v_s)) - c.max_speed_m_s)
                bad |= v_s > c.max_speed_m_s * (1 + s.speed_tolerance)
                if float(np.max(v_s)) > c.max_speed_m_s * (1 + s.speed_tolerance):
                    failures.append(f"bounds: re-simulated speed reaches {np.max(v_s):.4g} m/s above max_speed_m_s "
                                    f"{c.max_speed_m_s:g}")
            if c.min_speed_m_s is not None and c.min_speed_m_s > 0:
                v = max(v, c.min_speed_m_s - float(np.min(v_s)))
                bad |= v_s < c.min_speed_m_s * (1 - s.speed_tolerance)
                if float(np.min(v_s)) < c.min_speed_m_s * (1 - s.speed_tolerance):
                    failures.append(f"bounds: re-simulated speed drops to {np.min(v_s):.4g} m/s below min_speed_m_s "
                                    f"{c.min_speed_m_s:g}")
            viol["speed_m_s"] = max(v, 0.0)
        if m.position_index is not None and (c.keep_out or c.operating_area is not None):
            ix, iy = m.position_index
            pos = np.column_stack([X[:, ix] if ix is not None else np.zeros(len(X)),
                                   X[:, iy] if iy is not None else np.zeros(len(X))])
            v_k = 0.0
            for n_z, zone in enumerate(c.keep_out):
                if isinstance(zone, KeepOutCircle):
                    depth = zone.radius_m - np.hypot(pos[:, 0] - zone.center_m[0], pos[:, 1] - zone.center_m[1])
                elif isinstance(zone, KeepOutPolygon):
                    nrm, b = halfplanes(zone.vertices_m)
                    depth = -np.max(pos @ nrm.T - b[None, :], axis=1)  # > 0 inside
                else:
                    continue
                d = float(np.max(depth))
                v_k = max(v_k, d)
                bad |= depth > s.position_tolerance_m
                if d > s.position_tolerance_m:
                    failures.append(f"bounds: the re-simulated path enters keep-out zone {n_z} by {d:.3g} m")
            viol["keep_out_m"] = max(v_k, 0.0)
            area = c.operating_area
            if area is not None:
                nrm, b = halfplanes(area.vertices_m)
                out_s = np.max(pos @ nrm.T - b[None, :] + area.margin_m, axis=1)
                out = float(np.max(out_s))
                bad |= out_s > s.position_tolerance_m
                viol["operating_area_m"] = max(out, 0.0)
                if out > s.position_tolerance_m:
                    failures.append(f"bounds: the re-simulated path leaves the operating area (with its margin) by "
                                    f"{out:.3g} m")
        if m.position_index is not None and c.land is not None:
            ix, iy = m.position_index
            pos = np.column_stack([X[:, ix] if ix is not None else np.zeros(len(X)),
                                   X[:, iy] if iy is not None else np.zeros(len(X))])
            dist = c.land.obstacle.distance_m(pos)
            short = c.land.margin_m - dist  # > 0: closer to land than the margin
            worst = float(np.max(short))
            bad |= short > s.position_tolerance_m
            viol["land_m"] = max(worst, 0.0)
            if worst > s.position_tolerance_m:
                failures.append(f"bounds: the re-simulated path comes within {float(np.min(dist)):.3g} m of "
                                f"{c.land.obstacle.label}, inside the margin {c.land.margin_m:g} m")
        if m.position_index is not None and c.altitude is not None and depth_index(m) is not None:
            # altitude above the seabed spline on the re-simulated samples (docs/depth.md §3)
            ix, iy = m.position_index
            pos = np.column_stack([X[:, ix], X[:, iy]])
            alt_m = c.altitude.seabed.depth_at(pos) - X[:, depth_index(m)]
            excess = np.maximum(c.altitude.min_m - alt_m, alt_m - c.altitude.max_m)  # > 0: outside the band
            worst = float(np.max(excess))
            bad |= excess > s.position_tolerance_m
            viol["altitude_m"] = max(worst, 0.0)
            off_grid = int(np.sum(c.altitude.seabed.outside(pos)))
            if worst > s.position_tolerance_m:
                i = int(np.argmax(excess))
                failures.append(f"bounds: the re-simulated altitude reaches {alt_m[i]:.3g} m above "
                                f"{c.altitude.seabed.label} at t = {tt[i]:.4g} s, outside the band "
                                f"[{c.altitude.min_m:g}, {c.altitude.max_m:g}] m")
            if off_grid:
                failures.append(f"bounds: {off_grid} re-simulated samples lie outside the seabed grid, where the "
                                "altitude is unknown")
        if goal_err is not None and goal_err > s.goal_tolerance_m:
            what = (f"position drift over {s.drift_window_s:g} s (summed interval defects)" if self.unstable
                    else "open-loop re-simulated distance from the planned path")
            failures.append(f"accuracy: the {what} is {goal_err:.3g} m, above the tolerance {s.goal_tolerance_m:g} m")
        return VerificationReport(
            local_error=local, final_state_sim=x_end, final_state_colloc=raw.xs[-1], goal_position_error_m=goal_err,
            open_loop_goal_error_m=ol_err, summed_local_position_defect_m=summed, final_state_error=fse,
            resim_energy_J=resim_E, plan_energy_J=float(plan_energy_J), violations=viol, control_overshoot=overshoot,
            open_loop_unstable=self.unstable, settings=s, failures=failures,
            violating_intervals=np.unique(np.flatnonzero(bad) // n_s), state_excess=state_excess)


def _windowed_sum(t_end_s: np.ndarray, values: np.ndarray, window_s: float) -> float:
    """Largest sum of ``values`` (one per interval, ending at ``t_end_s``) over any window of
    ``window_s`` seconds (the whole horizon when it is shorter)."""
    c = np.concatenate([[0.0], np.cumsum(values)])
    t = np.concatenate([[t_end_s[0] - (t_end_s[1] - t_end_s[0]) if len(t_end_s) > 1 else 0.0], t_end_s])
    j = np.searchsorted(t, t - window_s, side="left")
    return float(np.max(c - c[np.clip(j, 0, len(c) - 1)]))
