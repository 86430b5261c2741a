"""How accurate a collocation solution is: re-simulate its controls with a fine integrator.

Two measures, both from CVODES at tight tolerance driven by the solution's own control
polynomials:
- local error per interval: start each interval at the collocated X_k and compare the
  integrated end state with X_{k+1}, in units of the state scales (drives mesh refinement);
- global error: integrate the whole horizon from the start state and compare the end
  with the collocated end and the goal (what a vehicle flying the controls open-loop gets).
Both are built once per mesh and reused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from optimizer.problem import OCP
from optimizer.transcription.collocation import BuiltCollocation, CollocationSolution


@dataclass
class AccuracyReport:
    local_error: np.ndarray  # (K,) scaled max-norm per interval
    final_state_sim: np.ndarray
    final_state_colloc: np.ndarray
    goal_position_error_m: float | None
    final_state_error: float  # scaled max-norm between simulated and collocated end
    dt_s: float
    substeps: int

    def as_dict(self) -> dict[str, Any]:
        return {
            "resim_goal_position_error_m": self.goal_position_error_m,
            "resim_final_state_error_scaled": float(self.final_state_error),
            "max_local_error_scaled": float(np.max(self.local_error)) if self.local_error.size else 0.0,
            "resim_integrator": "cvodes",
            "resim_rtol": self.dt_s,
        }


class ResimulationChecker:
    """Tight-tolerance re-simulation (CVODES, BDF) of a built problem's solutions.

    Each interval is integrated in its normalised time with the interval's control
    polynomial (a Lagrange polynomial through the collocation controls) written
    symbolically, so the controls are exactly the solution's, not a hold or a sample.
    """

    def __init__(self, ocp: OCP, built: BuiltCollocation, T_s: float, rtol: float = 1e-10,
                 atol: float = 1e-10) -> None:
        m = ocp.model
        self.model, self.built, self.rtol = m, built, rtol
        nodes = built.tau_root[1:]
        n_field = ocp.current.n_parameters if ocp.current is not None else 0
        fn = ocp.current.casadi_function() if ocp.current is not None else None
        x, tau = ca.SX.sym("x", m.nx), ca.SX.sym("tau")
        U = ca.SX.sym("U", m.nu * built.d)
        t0, dur, fp = ca.SX.sym("t0"), ca.SX.sym("dur"), ca.SX.sym("fp", n_field)
        basis = []
        for j in range(built.d):
            lj = 1
            for s_ in range(built.d):
                if s_ != j:
                    lj = lj * (tau - nodes[s_]) / (nodes[j] - nodes[s_])
            basis.append(lj)
        Um = ca.reshape(U, m.nu, built.d)
        u = ca.mtimes(Um, ca.vertcat(*basis))
        t = t0 + dur * tau
        vc = fn(m.current_point(x, ocp.current), t, fp) if fn is not None else ca.DM.zeros(2, 1)
        dae = {"x": x, "p": ca.vertcat(U, t0, dur, fp), "t": tau, "ode": dur * m.dynamics(x, u, vc)}
        self.integrator = ca.integrator("resim", "cvodes", dae, 0.0, 1.0,
                                        {"reltol": rtol, "abstol": atol, "max_num_steps": 200000})
        self.dt_s = float("nan")
        self.n_sub = 0

    def _run(self, x0: np.ndarray, Uk: np.ndarray, t0: float, dur: float, fp: np.ndarray) -> np.ndarray:
        p = np.concatenate([Uk.T.ravel(order="F"), [t0, dur], fp])
        return np.asarray(self.integrator(x0=x0, p=p)["xf"]).ravel()

    def check(self, ocp: OCP, raw: CollocationSolution) -> AccuracyReport:
        built = self.built
        mesh = np.asarray(raw.mesh)
        durs = raw.interval_durations()
        t_starts = raw.time_of(mesh[:-1])
        fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
        local = np.zeros(built.K)
        x = raw.xs[0].copy()
        for k in range(built.K):
            Uk = raw.uc[k]  # (d, nu)
            end_local = self._run(raw.xs[k], Uk, t_starts[k], durs[k], fp)
            local[k] = float(np.max(np.abs(end_local - raw.xs[k + 1]) / raw.x_scale))
            x = self._run(x, Uk, t_starts[k], durs[k], fp)
        x_end = x
        m = self.model
        goal_err = None
        names = set(ocp.final.values)
        if m.position_index is not None:
            idx = [i for i in m.position_index if i is not None]
            if idx and {m.states[i].name for i in idx} <= names:
                goal = ocp.goal_vector()
                goal_err = float(np.linalg.norm([x_end[i] - goal[i] for i in idx]))
        fse = float(np.max(np.abs(x_end - raw.xs[-1]) / raw.x_scale))
        return AccuracyReport(local, x_end, raw.xs[-1], goal_err, fse, self.rtol, 0)
