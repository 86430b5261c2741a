"""Multiple shooting: the second transcription, to check collocation against.

States at the mesh nodes, controls at the nodes and linear in between; each interval is
integrated by ``substeps`` classical RK4 steps (inside the NLP, so IPOPT differentiates
through the integrator), together with the running cost and the four power terms as
quadrature states. Continuity joins the intervals. It shares the parameter layout, the
path constraints and the bounds logic of the collocation transcription, so both solve the
same NLP-parameterised problem. Costates are read from the continuity multipliers.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from models.base import POWER_TERMS
from models.errors import ModelInputError
from models.trajectory import Trajectory
from optimizer import mesh as meshes
from optimizer.guess import Guess, straight_line
from optimizer.problem import OCP, KeepOutCircle, KeepOutPolygon, halfplanes
from optimizer.result import IPOPT_STATUS, STATUS_MESSAGES, PlanResult, SolverStats
from optimizer.transcription.collocation import (
    BuiltCollocation,
    Layout,
    field_key,
    model_key,
    param_slices,
    scales_from,
)


class BuiltShooting(BuiltCollocation):
    """A multiple-shooting NLP for one structure (reuses the collocation helpers)."""

    def __init__(self, ocp: OCP, mesh: tuple[float, ...], substeps: int, settings: Any,
                 max_step_s: float = 0.1, expand: bool = False, hessian: str = "exact") -> None:
        t_build = time.perf_counter()
        m = ocp.model
        self.model, self.mesh, self.settings = m, mesh, settings
        self.K, self.d = len(mesh) - 1, 1
        self.h = np.diff(np.asarray(mesh))
        self.n_phases, self.phase, self._vref_fn = 1, np.zeros(self.K, int), None
        if ocp.objective.track_speed is not None:
            raise ModelInputError("objective.track_speed", "given", "is not supported by multiple shooting; "
                                  "use collocation")
        # Explicit RK4 must resolve the fastest mode (the mUV propeller: ~0.1 s): at least
        # ``substeps`` per interval and no step longer than ``max_step_s`` on the guess's horizon.
        self.substeps = substeps
        n_field = ocp.current.n_parameters if ocp.current is not None else 0
        circles = [k for k in ocp.constraints.keep_out if isinstance(k, KeepOutCircle)]
        polys = [k for k in ocp.constraints.keep_out if isinstance(k, KeepOutPolygon)]
        slices, n_p = param_slices(m.nx, m.nu, n_field, len(circles))
        L = Layout(K=self.K, d=1, nx=m.nx, nu=m.nu, p_slices=slices, n_p=n_p)
        self.layout = L
        self.has_power = ocp.constraints.max_power_W is not None
        self.point_speed = m.surge_index is None and m.options.get("control") == "velocity"
        self.has_speed = ocp.constraints.max_speed_m_s is not None or self.point_speed
        self.has_turn = ocp.constraints.min_turn_radius_m is not None
        P = ca.MX.sym("p", n_p)
        fn = ocp.current.casadi_function() if ocp.current is not None else None
        eff_mask = np.ones(m.nu)
        if ocp.objective.effort_controls is not None:
            eff_mask = np.zeros(m.nu)
            for name in ocp.objective.effort_controls:
                eff_mask[m.control_index(name)] = 1.0
        # One interval: RK4 on [x; l; power terms] with u linear from ua to ub.
        x, ua, ub = ca.SX.sym("x", m.nx), ca.SX.sym("ua", m.nu), ca.SX.sym("ub", m.nu)
        t0, dur, fp = ca.SX.sym("t0"), ca.SX.sym("dur"), ca.SX.sym("fp", n_field)
        we, wn = ca.SX.sym("we"), ca.SX.sym("wn")

        def rhs(xx: Any, uu: Any, tt: Any) -> Any:
            vc = fn(m.current_point(xx, ocp.current), tt, fp) if fn is not None else ca.DM.zeros(2, 1)
            pw = m.power(xx, uu, vc)
            ell = we * ca.sum1(eff_mask * uu**2) + wn * pw[0]
            return ca.vertcat(m.dynamics(xx, uu, vc), ell, pw)

        def interval_function(n_steps: int) -> ca.Function:
            z = ca.vertcat(x, ca.DM.zeros(1 + len(POWER_TERMS)))
            hs = dur / n_steps
            for i in range(n_steps):
                s0, s1 = i / n_steps, (i + 1) / n_steps
                u0, um, u1 = (ua + (ub - ua) * s for s in (s0, 0.5 * (s0 + s1), s1))
                ti = t0 + i * hs
                xx = z[: m.nx]
                k1 = rhs(xx, u0, ti)
                k2 = rhs(xx + hs / 2 * k1[: m.nx], um, ti + hs / 2)
                k3 = rhs(xx + hs / 2 * k2[: m.nx], um, ti + hs / 2)
                k4 = rhs(xx + hs * k3[: m.nx], u1, ti + hs)
                z = z + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            return ca.Function(f"interval_{n_steps}", [x, ua, ub, t0, dur, fp, we, wn], [z])

        T_guess = ocp.timing.guess_s()
        self.n_steps = [max(substeps, int(np.ceil(hk * T_guess / max_step_s))) for hk in self.h]
        funcs = {n: interval_function(n) for n in sorted(set(self.n_steps))}
        self.F_k = [funcs[n] for n in self.n_steps]
        sx, su = P[slices["x_scale"]], P[slices["u_scale"]]
        nz = m.nx + m.nu
        w = ca.MX.sym("w", nz * (self.K + 1) + 1)
        XU = ca.reshape(w[: nz * (self.K + 1)], nz, self.K + 1)
        X, U, T = XU[: m.nx, :], XU[m.nx:, :], w[-1]
        Tn = T * P[slices["T_scale"]]
        g, lbg, ubg = [], [], []
        J = 0
        self._lbg, self._ubg = lbg, ubg
        L.path_rows = {"power": [], "speed": [], "circle": [], "polygon": [], "area": [], "land": [], "turn": [],
                       "control_ends": []}
        self.cont_rows = []
        n_g = 0
        a_n, a_b = (halfplanes(ocp.constraints.operating_area.vertices_m)
                    if ocp.constraints.operating_area else (None, None))

        def add_g(expr: Any, lo: float, hi: float) -> int:
            nonlocal n_g
            g.append(expr)
            row = n_g
            n_g += expr.numel()
            lbg.extend([lo] * expr.numel())
            ubg.extend([hi] * expr.numel())
            return row

        Xs = X * ca.repmat(sx, 1, self.K + 1)
        Us = U * ca.repmat(su, 1, self.K + 1)
        tks = P[slices["t0"]] + Tn * ca.DM(np.asarray(mesh[:-1])).T
        durs = Tn * ca.DM(self.h).T
        K = self.K
        Z = ca.horzcat(*[self.F_k[k](Xs[:, k], Us[:, k], Us[:, k + 1], tks[k], durs[k], P[slices["field"]],
                                      P[slices["w_effort"]], P[slices["w_energy"]]) for k in range(K)])
        defects = (Z[: m.nx, :] - Xs[:, 1:]) / ca.repmat(sx, 1, K)
        for k in range(K):
            self.cont_rows.append(add_g(defects[:, k], 0.0, 0.0))
        J = J + ca.sum2(Z[m.nx, :])
        for k in range(self.K + 1):
            xk, uk = X[:, k] * sx, U[:, k] * su
            tk = P[slices["t0"]] + Tn * mesh[k]
            vc = fn(m.current_point(xk, ocp.current), tk, P[slices["field"]]) if fn is not None else ca.DM.zeros(2, 1)
            self._add_path(ocp, add_g, L, xk, uk, m.power(xk, uk, vc), P, slices, circles, polys, a_n, a_b,
                           settings, m.dynamics(xk, uk, vc))
        X0, XK = X[:, 0] * sx, X[:, self.K] * sx
        J = J + P[slices["w_time"]] * Tn
        J = J + ca.sum1(P[slices["w_final"]] * (XK - P[slices["xf"]]) ** 2)
        J = J + ca.sum1(P[slices["w_initial"]] * (X0 - P[slices["x0"]]) ** 2)
        L.n_w, L.n_g = int(w.numel()), n_g
        L.t_index = L.n_w - 1
        self._J_fn = ca.Function("J", [w, P], [J])
        nlp = {"x": w, "p": P, "f": J / P[slices["J_scale"]], "g": ca.vertcat(*g)}
        opts = {"ipopt.tol": settings.tol, "ipopt.hessian_approximation": hessian,
                "ipopt.max_iter": settings.max_iter, "ipopt.print_level": 0,
                "ipopt.sb": "yes", "print_time": False, "error_on_fail": False,
                "ipopt.max_wall_time": settings.max_wall_time_s, "ipopt.mu_strategy": settings.mu_strategy}
        if expand:
            opts["expand"] = True
        self.solver = ca.nlpsol("shooting", "ipopt", nlp, opts)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self._build_eval_functions(ocp, fn, eff_mask)
        self.build_time_s = time.perf_counter() - t_build
        self.solves = 0

    def _node(self, k: int) -> int:
        return k * (self.model.nx + self.model.nu)

    def bounds(self, ocp: OCP, x_scale: np.ndarray, u_scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, L = self.model, self.layout
        x_lb, x_ub, u_lb, u_ub = ocp.bounds()
        if ocp.constraints.min_speed_m_s is not None and m.surge_index is not None:
            x_lb[m.surge_index] = max(x_lb[m.surge_index], ocp.constraints.min_speed_m_s)
        lbx, ubx = np.full(L.n_w, -np.inf), np.full(L.n_w, np.inf)
        for k in range(self.K + 1):
            o = self._node(k)
            lbx[o:o + m.nx], ubx[o:o + m.nx] = x_lb / x_scale, x_ub / x_scale
            lbx[o + m.nx:o + m.nx + m.nu], ubx[o + m.nx:o + m.nx + m.nu] = u_lb / u_scale, u_ub / u_scale
        for mode, vals, k in ((ocp.initial.mode, ocp.initial.values, 0), (ocp.final.mode, ocp.final.values, self.K)):
            if mode == "hard":
                o = self._node(k)
                for name, v in vals.items():
                    i = m.state_index(name)
                    lbx[o + i] = ubx[o + i] = v / x_scale[i]
        Ts = ocp.timing.guess_s()
        if ocp.timing.free:
            lbx[L.t_index], ubx[L.t_index] = ocp.timing.min_s / Ts, ocp.timing.max_s / Ts  # type: ignore[operator]
        else:
            lbx[L.t_index] = ubx[L.t_index] = 1.0
        return lbx, ubx


def solve_shooting(planner: Any, ocp: OCP, opts: Any, guess: Guess | None, warm: PlanResult | None) -> PlanResult:
    """Plan ``ocp`` by multiple shooting on a graded mesh of ``opts.shooting_intervals``."""
    m = ocp.model
    mesh = meshes.graded(opts.shooting_intervals)
    key = ("shooting", model_key(m), mesh, opts.shooting_substeps, ocp.timing.guess_s(), field_key(ocp.current),
           ocp.constraints.max_power_W is not None, ocp.constraints.max_speed_m_s is not None,
           len(ocp.constraints.keep_out), ocp.constraints.operating_area is not None,
           ocp.constraints.land.key() if ocp.constraints.land is not None else None)
    built, reused = planner._get_built(
        key, lambda: BuiltShooting(ocp, mesh, opts.shooting_substeps, opts.collocation))
    g = guess or straight_line(ocp)
    x_scale, u_scale = scales_from(ocp, g)
    tau = np.asarray(mesh)
    xg, ug = g.at(tau)
    T_guess = g.duration_s if ocp.timing.free else ocp.timing.guess_s()
    w0 = np.concatenate([np.concatenate([xg[k] / x_scale, ug[k] / u_scale]) for k in range(built.K + 1)]
                        + [[T_guess / ocp.timing.guess_s()]])
    J0 = abs(float(built._J_fn(w0, built.parameters(ocp, x_scale, u_scale, 1.0))))
    J_scale = max(J0, 1e-8)
    p = built.parameters(ocp, x_scale, u_scale, J_scale)
    lbx, ubx = built.bounds(ocp, x_scale, u_scale)
    t_solve = time.perf_counter()
    sol = built.solver(x0=np.clip(w0, lbx, ubx), p=p, lbx=lbx, ubx=ubx, lbg=built.lbg, ubg=built.ubg)
    solve_time = time.perf_counter() - t_solve
    st = built.solver.stats()
    status = IPOPT_STATUS.get(st.get("return_status", ""), "error")
    w = np.asarray(sol["x"]).ravel()
    nz = m.nx + m.nu
    XU = w[:-1].reshape(built.K + 1, nz)
    xs, us = XU[:, : m.nx] * x_scale, XU[:, m.nx:] * u_scale
    T = float(w[-1]) * ocp.timing.guess_s()
    t = ocp.t0_s + tau * T
    fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
    energy = np.zeros((built.K + 1, len(POWER_TERMS)))
    for k in range(built.K):
        z = np.asarray(built.F_k[k](xs[k], us[k], us[k + 1], t[k], T * built.h[k], fp, ocp.objective.effort_weight,
                               ocp.objective.energy_weight)).ravel()
        energy[k + 1] = energy[k] + z[m.nx + 1:]
    n = len(t)
    _, pw, out = built.samples(ocp, xs, us, t)
    traj = Trajectory(model_id=m.id, t_s=t, x=xs, u=us, power_W=pw, energy_J=energy, outputs=out, states=m.states,
                      controls=m.controls, output_names=m.output_names,
                      meta={"method": "shooting", "current": ocp.current.spec() if ocp.current else None})
    lam_g = np.asarray(sol["lam_g"]).ravel() * J_scale
    lam = np.zeros((n, m.nx))
    for k, row in enumerate(built.cont_rows):
        lam[k + 1] = -lam_g[row:row + m.nx] / x_scale
    lam[0] = lam[1]
    stats = SolverStats(method=f"shooting/rk4 ({sum(built.n_steps)} steps)", iterations=int(st.get("iter_count", 0)),
                        build_time_s=0.0 if reused else built.build_time_s, solve_time_s=solve_time,
                        n_variables=built.layout.n_w, n_constraints=built.layout.n_g,
                        solver_status=str(st.get("return_status", "")), reused_problem=reused,
                        extra={"intervals": built.K})
    return PlanResult(status=status, message=f"{STATUS_MESSAGES.get(status, status)} (IPOPT: "
                      f"{st.get('return_status')}, {stats.iterations} iterations)",
                      objective=float(sol["f"]) * J_scale, trajectory=traj, stats=stats, costates=lam,
                      objective_terms={"energy_J": float(energy[-1, 0]), "duration_s": T})
