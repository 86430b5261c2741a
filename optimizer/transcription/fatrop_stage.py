"""FATROP on the collocation NLP stated stage by stage (``CollocationSettings.solver = 'fatrop'``).

FATROP (Vanroye, Sathya, De Schutter, Decré, "FATROP: A Fast Constrained Optimal Control
Problem Solver for Robot Trajectory Optimization and Control", IROS 2023) is an interior-point
method like IPOPT, but it factorises each Newton system by a Riccati recursion over the stages
of an optimal-control problem instead of a general sparse LDL' factorisation (MUMPS). It
needs the NLP in stage order: the variables stage by stage (the stage's state x_k, then its
controls u_k), the rows stage by stage (the gap-closing rows x_{k+1} - F_k(x_k, u_k) = 0
first, then the stage's other rows), and no row or Hessian entry that couples two stages.

tidepath's collocation NLP (optimizer/transcription/collocation.py) is nearly that already.
The stage is a mesh interval; its state is the interval-start state X_k, its controls the
interval's collocation states and controls. Three things change (docs/performance.md §20):

- the phase durations T: IPOPT's NLP has one copy, used by every interval, which would couple
  every stage. Here each stage carries a copy, joined by T_{k+1} = T_k. Only stage 0's copy is
  bounded: bounding the others too would repeat the equalities of a fixed duration, and FATROP
  then meets a rank-deficient constraint Jacobian (measured: 444 iterations and no solution
  on the mUV transit, against 25);
- the continuity row X_end - X_{k+1} = 0 is negated (FATROP wants +I on x_{k+1}) and moved to
  the front of its interval's rows;
- the rows outside the intervals (waypoint passage windows, functions of T only) are the last
  stage's.

Starts, bounds, solutions and multipliers are translated to and from the planner's ordering,
so the rest of the planner (verification, certificate, refinement) is the same for both
solvers. The interface takes no starting multipliers, so a warm start with FATROP starts from
the neighbouring primal point only.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

FATROP_CONVERGED = "Fatrop_Solve_Succeeded"
FATROP_ITERATION_LIMIT = "Fatrop_Maximum_Iterations_Exceeded"
FATROP_EXCEPTION = "Fatrop_Exception"
"""Return flags as reported in a plan's stats. FATROP 1.1 (the build CasADi ships) returns 0 when
converged to its tolerance and 1 when it stops at max_iter (restoration iterations count);
-1 for an exception. Any other flag is reported as Fatrop_Return_<flag>."""


class StageOrderedFatrop:
    """A FATROP solver of one BuiltCollocation's NLP, called like a CasADi nlpsol in the planner's
    own variable and row ordering (``x0, p, lbx, ubx, lbg, ubg``; returns ``x, f, g, lam_x, lam_g``)."""

    def __init__(self, built: Any, loc: dict[str, Any], outer: dict[str, Any], options: dict[str, Any]) -> None:
        L, K, d = built.layout, built.K, built.d
        nx, nu, NP = built.model.nx, built.model.nu, built.n_phases
        rows, ng_k = loc["rows"], int(loc["lb"].size)
        cont = list(range(rows["continuity"][0], rows["continuity"][0] + nx))
        path = [i for i in range(ng_k) if i not in set(cont)]
        n_ctrl = d * (nx + nu)
        ns = nx + NP + n_ctrl  # one stage's variables: X_k, T_k, then Xc_k, Uc_k
        n_z = K * ns + nx + NP
        z = ca.MX.sym("z", n_z)
        Z = ca.reshape(z[:K * ns], ns, K)
        XK, TK = z[K * ns:K * ns + nx], z[K * ns + nx:]
        Xs, Ts_k, U = Z[:nx, :], Z[nx:nx + NP, :], Z[nx + NP:, :]
        X_next = ca.horzcat(Xs[:, 1:], XK) if K > 1 else XK
        T_next = ca.horzcat(Ts_k[:, 1:], TK) if K > 1 else TK
        P = ca.MX.sym("p", L.n_p)
        sl = L.p_slices
        T_scale, t0 = P[sl["T_scale"]], P[sl["t0"]]
        phase = [int(q) for q in built.phase]
        a_row = ca.horzcat(*[Ts_k[phase[k], k] for k in range(K)])
        t_base = ca.horzcat(*[t0 + (ca.dot(Ts_k[:phase[k], k], T_scale[:phase[k]]) if phase[k] > 0 else 0)
                              for k in range(K)])
        mesh, tau = built.mesh, built.tau_root
        s_kj = np.array([[mesh[k] - phase[k] + float(built.h[k]) * tau[j] for j in range(1, d + 1)]
                         for k in range(K)])
        args = [ca.vertcat(Xs, U, X_next), a_row, t_base, T_scale[phase].T, ca.DM(built.h.reshape(1, -1)),
                ca.DM(s_kj.T)]
        G = loc["Fg"].map("stage_g", "serial", K, [6], [])(*args, P)
        Q = loc["Fq"].map("stage_q", "serial", K, [6], [])(*args, P)
        J_out, g_out = outer["F"](Xs[:, 0], XK, TK, P)
        n_out = int(g_out.numel())
        g = ca.vertcat(ca.vec(ca.vertcat(-G[cont, :], T_next - Ts_k, G[path, :])), g_out)
        f = (ca.sum1(ca.vec(Q)) + J_out) / P[sl["J_scale"]]
        # index maps: w (planner order) <- z (stage order); our rows <- stage rows
        w_of_z = np.zeros(L.n_w, dtype=int)
        for k in range(K + 1):
            w_of_z[L.x_start[k]:L.x_start[k] + nx] = k * ns + np.arange(nx)
        for k in range(K):
            w_of_z[L.xc[k][0]:L.xc[k][0] + n_ctrl] = k * ns + nx + NP + np.arange(n_ctrl)
        w_of_z[L.t_index:L.t_index + NP] = nx + np.arange(NP)  # stage 0's copy of T
        self._w_of_z = w_of_z
        self._t_copies = np.array([k * ns + nx + np.arange(NP) for k in range(1, K + 1)], dtype=int).ravel()
        self._t_src = np.tile(L.t_index + np.arange(NP), K)
        per = nx + NP + len(path)
        n_gz = K * per + n_out
        row_of = np.full(n_gz, -1, dtype=int)
        sign = np.ones(n_gz)
        for k in range(K):
            b = k * per
            row_of[b:b + nx] = k * ng_k + np.asarray(cont)
            sign[b:b + nx] = -1.0
            row_of[b + nx + NP:b + per] = k * ng_k + np.asarray(path, dtype=int)
        row_of[K * per:] = K * ng_k + np.arange(n_out)
        self._row_of, self._sign = row_of, sign
        self._mapped = row_of >= 0
        self.n_w, self.n_g, self.n_z, self.n_gz = L.n_w, L.n_g, n_z, n_gz
        self.max_iter = int(options.get("max_iter", 500))
        opts = {
            "structure_detection": "manual", "N": K,
            "nx": [nx + NP] * (K + 1), "nu": [n_ctrl] * K + [0], "ng": [len(path)] * K + [n_out],
            "expand": True, "print_time": False, "error_on_fail": False,
            "fatrop": {"print_level": 0, **options},
        }
        self.nlp_function = ca.Function("stage_nlp", [z, P], [f, g], ["z", "p"], ["f", "g"])
        """The stage-ordered objective and rows (for checks of the reordering)."""
        t = time.perf_counter()
        self.solver = ca.nlpsol("collocation_fatrop", "fatrop", {"x": z, "p": P, "f": f, "g": g}, opts)
        self.build_time_s = time.perf_counter() - t
        self._stats: dict[str, Any] = {}

    # -- translation between the planner's ordering (w, rows) and the stage ordering (z, stage rows)
    def to_stage(self, w: np.ndarray) -> np.ndarray:
        """The stage-ordered vector of a planner-ordered one (each stage gets its copy of T)."""
        z = np.zeros(self.n_z)
        z[self._w_of_z] = w
        z[self._t_copies] = w[self._t_src]
        return z

    def _g_bounds(self, lbg: np.ndarray, ubg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.zeros(self.n_gz), np.zeros(self.n_gz)  # the T gaps: 0 = T_{k+1} - T_k
        m, s, r = self._mapped, self._sign[self._mapped], self._row_of[self._mapped]
        lo[m] = np.where(s > 0, lbg[r], -ubg[r])
        hi[m] = np.where(s > 0, ubg[r], -lbg[r])
        return lo, hi

    def rows_back(self, v: np.ndarray) -> np.ndarray:
        """The planner-ordered rows of stage-ordered ones (the T gaps dropped, continuity negated back)."""
        out = np.zeros(self.n_g)
        m = self._mapped
        out[self._row_of[m]] = v[m] * self._sign[m]
        return out

    def __call__(self, *, x0: Any, p: Any, lbx: Any, ubx: Any, lbg: Any, ubg: Any,
                 lam_x0: Any = None, lam_g0: Any = None) -> dict[str, Any]:
        """Solve from ``x0`` (planner ordering). Starting multipliers are not passed on (the
        interface takes none)."""
        w0 = np.asarray(x0, float).ravel()
        lz, uz = self.to_stage(np.asarray(lbx, float).ravel()), self.to_stage(np.asarray(ubx, float).ravel())
        lz[self._t_copies], uz[self._t_copies] = -np.inf, np.inf
        lgz, ugz = self._g_bounds(np.asarray(lbg, float).ravel(), np.asarray(ubg, float).ravel())
        t = time.perf_counter()
        try:
            sol = self.solver(x0=self.to_stage(w0), p=p, lbx=lz, ubx=uz, lbg=lgz, ubg=ugz)
        except RuntimeError as exc:  # a solver exception is a result with a status, not a crash
            self._stats = {"return_status": FATROP_EXCEPTION, "iter_count": 0, "success": False,
                           "t_wall_total": time.perf_counter() - t, "error": str(exc).splitlines()[-1][:300]}
            nan_g = np.full(self.n_g, np.nan)
            return {"x": w0, "f": np.nan, "g": nan_g, "lam_x": np.zeros(self.n_w), "lam_g": np.zeros(self.n_g)}
        st = self.solver.stats()
        flag = int(st.get("return_status", -1))
        name = {0: FATROP_CONVERGED, 1: FATROP_ITERATION_LIMIT, -1: FATROP_EXCEPTION}.get(flag, f"Fatrop_Return_{flag}")
        its = int(st.get("iter_count", 0))
        self._stats = {"return_status": name, "iter_count": its, "success": bool(st.get("success", False)),
                       "t_wall_total": time.perf_counter() - t, "fatrop": dict(st.get("fatrop", {}))}
        z = np.asarray(sol["x"]).ravel()
        lam_xz = np.asarray(sol["lam_x"]).ravel()
        return {"x": z[self._w_of_z], "f": float(sol["f"]), "g": self.rows_back(np.asarray(sol["g"]).ravel()),
                "lam_x": lam_xz[self._w_of_z], "lam_g": self.rows_back(np.asarray(sol["lam_g"]).ravel())}

    def stats(self) -> dict[str, Any]:
        """The last solve's statistics, with IPOPT's keys where they mean the same."""
        return dict(self._stats)
