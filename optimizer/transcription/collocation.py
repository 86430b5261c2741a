"""Direct collocation (Legendre-Gauss-Radau or Legendre points) solved by IPOPT via CasADi.

Transcription: on each mesh interval k of normalised length h_k the state is a degree-d
Lagrange polynomial through the interval start X_k and d collocation points; controls are
free at the collocation points (a degree d-1 polynomial on the interval). The dynamics
hold at the collocation points, the running cost is integrated by the collocation
quadrature, continuity joins the intervals. Variables are scaled by nominal magnitudes.

Everything that changes between plans of one structure - start and goal values, penalty
and objective weights, the duration, the current field's parameters, scales, limit values
- enters as an NLP parameter or as a variable bound, so a built problem is reused across
plans (``BuiltCollocation``); only the model, the field's kind, the mesh, the scheme and
which path constraints exist are structural.

Costates come from the multipliers of the collocation equations, lambda(t_kj) = mu_kj / B_j
(the Radau pseudospectral costate mapping), see optimizer/certificate.py.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca
import numpy as np

from models.base import POWER_TERMS
from models.errors import ModelInputError
from models.trajectory import Trajectory
from optimizer.guess import Guess, guess_phase_durations, phase_duration_guesses
from optimizer.problem import OCP, KeepOutCircle, KeepOutPolygon, depth_index, halfplanes
from optimizer.result import SOLVER_STATUS, PlanResult, SolverStats
from optimizer.transcription.fatrop_stage import StageOrderedFatrop

Scheme = Literal["radau", "legendre"]
SOLVERS: tuple[str, ...] = ("ipopt", "fatrop")
TURN_SPEED_FLOOR_M_S = 0.02
LAND_SPLINE_PAD = 0.05
"""Extra land clearance, in pixels of the obstacle raster, for the spline's excess over the
bilinear distance that verification checks (measured at most 0.033 pixel)."""
"""The turn-radius constraint allows |turn rate| R up to sqrt(v^2 + floor^2): turning slowly from rest."""


@dataclass(frozen=True)
class CollocationSettings:
    """How to transcribe and solve; every field is documented because users tune them."""

    scheme: Scheme = "radau"
    """Collocation points: 'radau' (LGR, includes the interval end; stiff-accurate) or 'legendre'."""
    degree: int = 3
    """Collocation points per interval (polynomial degree of the state)."""
    mesh: tuple[float, ...] | None = None
    """Normalised interval boundaries on [0, 1]; None means ``meshes.graded(intervals)``."""
    intervals: int = 60
    """Number of intervals when ``mesh`` is None."""
    tol: float = 1e-8
    """IPOPT convergence tolerance (scaled NLP; the objective is scaled to about 1). Looser
    tolerances leave the multipliers, and so the PMP certificate, under-converged."""
    acceptable_tol: float = 1e-5
    max_iter: int = 500
    """IPOPT iteration limit per solve: the limit that decides a result (machine-independent)."""
    max_wall_time_s: float = 1e20
    """IPOPT wall-clock limit per solve (s). Unlimited by default, so a result never depends on
    the machine's load; a service's per-plan budget is PlanOptions.wall_time_budget_s."""
    print_level: int = 0
    solver: str = "ipopt"
    """The NLP solver: 'ipopt' (sparse LDL' by MUMPS) or 'fatrop' (a Riccati recursion over the
    mesh intervals on the stage-ordered NLP, optimizer/transcription/fatrop_stage.py). Both are
    interior-point methods with the same tolerance and iteration limit; IPOPT's options below
    (linear solver, barrier strategy, adaptive retry, warm-start duals) apply to IPOPT only."""
    fatrop_mu_init: float = 1e-2
    """FATROP's initial barrier parameter (measured on the mUV transit: 35 iterations at 0.1, 26 at
    1e-2; docs/performance.md §20)."""
    linear_solver: str = "mumps"
    ipopt_extra: tuple[tuple[str, Any], ...] = ()
    """Further IPOPT options as (name, value) pairs."""
    mu_strategy: str = "monotone"
    mu_init: float = 0.1
    retry_adaptive: bool = True
    """A cold solve that ends at ``max_iter`` cycling near an optimum under the monotone barrier
    update (``stalled_near_optimum``) is solved once more from the same start with IPOPT's
    adaptive update (docs/performance.md §9)."""
    warm_mu_init: float = 1e-6
    """Initial barrier parameter of a warm-started solve (a re-plan from a neighbouring optimum,
    with its multipliers): small, so IPOPT does not first move away from the optimum."""
    polygon_smoothing_m: float = 0.2
    """Log-sum-exp length for keep-out polygons; the constraint keeps the true max >= 0."""
    iteration_callback: Any = None
    """Optional callable(iteration:int, objective:float, inf_pr:float) for progress display."""


@dataclass
class Layout:
    """Index bookkeeping of the decision vector and the parameter vector."""

    K: int
    d: int
    nx: int
    nu: int
    n_w: int = 0
    x_start: list[int] = field(default_factory=list)  # offset of X_k, k = 0..K
    xc: list[list[int]] = field(default_factory=list)  # offset of Xc_kj
    uc: list[list[int]] = field(default_factory=list)  # offset of Uc_kj
    t_index: int = 0  # offset of the phase durations T_p (n_phases of them)
    n_phases: int = 1
    window_rows: list[int] = field(default_factory=list)  # cumulative time at the end of phase p
    total_row: int = -1  # sum of phase durations (multi-phase only)
    defect_rows: list[list[int]] = field(default_factory=list)  # first row of defect (k, j)
    continuity_rows: list[int] = field(default_factory=list)  # first row of continuity k
    path_rows: dict[str, list[list[int]]] = field(default_factory=dict)
    n_g: int = 0
    p_slices: dict[str, slice] = field(default_factory=dict)
    n_p: int = 0


def param_slices(nx: int, nu: int, n_field: int, n_circles: int, n_phases: int = 1) -> tuple[dict[str, slice], int]:
    sizes = [
        ("x0", nx), ("xf", nx), ("w_final", nx), ("w_initial", nx),
        ("w_effort", 1), ("w_energy", 1), ("w_time", 1), ("t0", 1), ("J_scale", 1), ("T_scale", n_phases),
        ("w_track", 1),
        ("x_scale", nx), ("u_scale", nu), ("field", n_field),
        ("max_power", 1), ("max_speed", 1), ("turn_radius", 1), ("circles", 3 * n_circles),
    ]
    out, off = {}, 0
    for name, n in sizes:
        out[name] = slice(off, off + n)
        off += n
    return out, off


def model_key(model: Any) -> tuple:
    """What makes two models the same NLP structure: id, parameter values and options."""
    return (model.id, model.params, tuple(sorted((k, repr(v)) for k, v in model.options.items())))


def field_key(current: Any) -> tuple | None:
    """Structure of a current field: its kind and parameter count, plus a digest of any
    data baked into its CasADi function as constants (a non-parametric grid)."""
    if current is None:
        return None
    if hasattr(current, "fields"):
        return ("sum", tuple(field_key(f) for f in current.fields))
    baked = None
    if current.n_parameters == 0 and hasattr(current, "coefficients"):
        import hashlib
        baked = hashlib.sha1(np.ascontiguousarray(current.coefficients).tobytes()).hexdigest()
    return (type(current).__name__, current.n_parameters, baked, getattr(current, "t_s", None) is None)


def structure_key(ocp: OCP, settings: CollocationSettings, mesh: tuple[float, ...]) -> tuple:
    c = ocp.constraints
    polys = tuple(k.vertices_m for k in c.keep_out if isinstance(k, KeepOutPolygon))
    area = (c.operating_area.vertices_m, c.operating_area.margin_m) if c.operating_area else None
    eff = ocp.objective.effort_controls
    track = ocp.objective.track_speed  # baked into the NLP as an interpolant
    s = settings
    return (
        "collocation", model_key(ocp.model), field_key(ocp.current), mesh, s.scheme, s.degree, track,
        c.max_power_W is not None, c.max_speed_m_s is not None, c.min_turn_radius_m is not None,
        sum(isinstance(k, KeepOutCircle) for k in c.keep_out), polys, area, eff,
        c.land.key() if c.land is not None else None,
        c.altitude.key() if c.altitude is not None else None,
        s.polygon_smoothing_m, s.tol, s.acceptable_tol, s.max_iter, s.max_wall_time_s, s.print_level,
        s.linear_solver, s.mu_strategy, s.mu_init, s.warm_mu_init, s.ipopt_extra, s.solver, s.fatrop_mu_init,
    )


class _Progress(ca.Callback):
    """IPOPT iteration callback forwarding to a user function (progress display)."""

    def __init__(self, name: str, nx: int, ng: int, np_: int, fn: Any) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_, self.fn, self.it = nx, ng, np_, fn, 0
        self.scale = 1.0  # the solve's J_scale: progress shows the objective in the mission's units
        self.construct(name, {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = ca.nlpsol_out(i)
        if n in ("f",):
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        if n == "lam_p":
            return ca.Sparsity.dense(self.np_)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list[Any]) -> list[Any]:
        self.it += 1
        if self.fn is not None:
            with contextlib.suppress(Exception):  # a display problem must never break a solve
                self.fn(self.it, float(arg[1]) * self.scale, float("nan"))
        return [0]


class BuiltCollocation:
    """A transcribed NLP for one structure, reusable across plans (no global state)."""

    def __init__(self, ocp: OCP, settings: CollocationSettings, mesh: tuple[float, ...]) -> None:
        t_build = time.perf_counter()
        c = self._setup(ocp, settings, mesh)
        L, K, d, nx, nu, NP = self.layout, self.K, self.d, self.model.nx, self.model.nu, self.n_phases
        slices = L.p_slices
        # One interval's rows and quadrature terms as a Function, mapped over the mesh: the NLP
        # of the per-interval loop (_build_loop), row for row and variable for variable. Its
        # derivatives are taken once, on one interval, and assembled (see _derivative_functions),
        # so the build costs little more than a fixed amount, whatever K.
        loc = self._interval_function(ocp, c)
        rows, lb_k, ub_k = loc["rows"], loc["lb"], loc["ub"]
        nb = d * (nx + nu) + nx  # an interval's own variables: Xc_k1..d, Uc_k1..d, X_k+1
        ng_k = lb_k.size
        L.x_start = [0] + [nx + k * nb + d * (nx + nu) for k in range(K)]
        L.xc = [[nx + k * nb + j * nx for j in range(d)] for k in range(K)]
        L.uc = [[nx + k * nb + d * nx + j * nu for j in range(d)] for k in range(K)]
        L.defect_rows = [[k * ng_k + r for r in rows["defect"]] for k in range(K)]
        L.continuity_rows = [k * ng_k + rows["continuity"][0] for k in range(K)]
        L.path_rows = {name: [k * ng_k + r for k in range(K) for r in rows[name]]
                       for name in ("power", "speed", "circle", "polygon", "area", "land", "altitude", "turn",
                                    "control_ends")}
        n_w = nx + K * nb + NP
        L.t_index = nx + K * nb
        self._running = []
        P = ca.MX.sym("p", L.n_p)
        wv = ca.MX.sym("w", n_w)
        X0_s = wv[:nx]
        V = ca.reshape(wv[nx:nx + K * nb], nb, K)
        T = wv[L.t_index:]
        Ts = P[slices["T_scale"]]
        Tn_p = T * Ts  # phase durations in s
        t0 = P[slices["t0"]]
        t_base = ca.vertcat(*[t0 + (ca.sum1(Tn_p[:q]) if q > 0 else 0) for q in range(NP)])
        phase = [int(q) for q in self.phase]
        X_starts = ca.horzcat(X0_s, V[nb - nx:, :K - 1]) if K > 1 else X0_s
        tau = self.tau_root
        s_kj = np.array([[mesh[k] - int(self.phase[k]) + float(self.h[k]) * tau[j] for j in range(1, d + 1)]
                         for k in range(K)])
        # the mapped Functions' arguments: the interval's variables (X_k with its own), its
        # phase's scaled duration and the start time of that phase, then constants and p
        args = [ca.vertcat(X_starts, V), T[phase].T, t_base[phase].T, Ts[phase].T,
                ca.DM(self.h.reshape(1, -1)), ca.DM(s_kj.T)]
        G = loc["Fg"].map("intervals_g", "serial", K, [6], [])(*args, P)
        Q = loc["Fq"].map("intervals_q", "serial", K, [6], [])(*args, P)
        g_int = ca.vec(G)
        lbg, ubg = [np.tile(lb_k, K)], [np.tile(ub_k, K)]
        if NP > 1:
            # passage time of each waypoint (end of phase p) and the total duration (_outer_function)
            L.window_rows = [K * ng_k + q for q in range(NP - 1)]
            L.total_row = K * ng_k + NP - 1
            lbg.append(np.full(NP, -np.inf))
            ubg.append(np.full(NP, np.inf))
        L.n_w, L.n_g = n_w, K * ng_k + (NP if NP > 1 else 0)
        outer = self._outer_function()
        XK_s = V[nb - nx:, K - 1]
        J_out, g_out = outer["F"](X0_s, XK_s, T, P)
        J = ca.sum1(ca.vec(Q)) + J_out
        self._J_fn = ca.Function("J", [wv, P], [J])
        nlp = {"x": wv, "p": P, "f": J / P[slices["J_scale"]], "g": ca.vertcat(g_int, g_out)}
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        if settings.solver == "fatrop":
            self._fatrop = StageOrderedFatrop(self, loc, outer, {
                "tol": settings.tol, "max_iter": settings.max_iter, "mu_init": settings.fatrop_mu_init})
            self._finish_build(ocp, c, nlp, t_build, None)
            return
        derivs = self._derivative_functions(loc, outer, wv, P, args, (X0_s, XK_s, T), ng_k)
        self._finish_build(ocp, c, nlp, t_build, derivs)

    def _outer_function(self) -> dict[str, Any]:
        """The rows and objective terms outside the intervals, as an SX Function of (X_0, X_K,
        T, p) and with its derivatives in (X_0, X_K, T)."""
        L, NP, nx = self.layout, self.n_phases, self.model.nx
        slices = L.p_slices
        X0_s, XK_s, T, P = ca.SX.sym("X0", nx), ca.SX.sym("XK", nx), ca.SX.sym("T", NP), ca.SX.sym("p", L.n_p)
        sx = P[slices["x_scale"]]
        Tn_p = T * P[slices["T_scale"]]
        Tn = ca.sum1(Tn_p)
        g = []
        if NP > 1:
            # passage time of each waypoint (end of phase p), bounded per solve by its window,
            # and the total duration (fixed, free or a deadline)
            # (rows scaled by the nominal total duration so IPOPT's tolerance is relative)
            S = ca.sum1(P[slices["T_scale"]])
            g = [ca.sum1(Tn_p[: q + 1]) / S for q in range(NP - 1)] + [Tn / S]
        X0, XK = X0_s * sx, XK_s * sx
        J = P[slices["w_time"]] * Tn
        J = J + ca.sum1(P[slices["w_final"]] * (XK - P[slices["xf"]]) ** 2)
        J = J + ca.sum1(P[slices["w_initial"]] * (X0 - P[slices["x0"]]) ** 2)
        G = ca.vertcat(*g) if g else ca.SX(0, 1)
        y = ca.vertcat(X0_s, XK_s, T)
        lam, sig = ca.SX.sym("lam", G.numel()), ca.SX.sym("sigma")
        jac, hess = ca.jacobian(G, y), ca.hessian(sig * J + ca.dot(lam, G), y)[0]
        ins, names = [X0_s, XK_s, T, P], ["X0", "XK", "T", "p"]
        return {
            "F": ca.Function("outer", ins, [J, G], names, ["J", "g"]),
            "Fj": ca.Function("outer_jac", ins, [jac.nz[:]], names, ["jac_g"]),
            "Fgrad": ca.Function("outer_grad", ins, [ca.densify(ca.gradient(J, y))], names, ["grad_J"]),
            "Fh": ca.Function("outer_hess", [*ins, sig, lam], [hess.nz[:]], [*names, "sigma", "lam"], ["hess"]),
            "Fh_triu": ca.Function("outer_hess_triu", [*ins, sig, lam], [ca.triu(hess).nz[:]],
                                   [*names, "sigma", "lam"], ["hess"]),
            "sp_jac": jac.sparsity(), "sp_hess": hess.sparsity(), "sp_hess_triu": ca.triu(hess).sparsity(),
        }

    def _derivative_functions(self, loc: dict[str, Any], outer: dict[str, Any], wv: Any, P: Any, args: list[Any],
                              ends: tuple[Any, Any, Any], ng_k: int) -> dict[str, ca.Function]:
        """IPOPT's derivative functions (grad_f, jac_g, hess_lag) assembled from one interval's.

        Interval k's differentiable inputs y_k = (X_k and its own variables, its phase's scaled
        duration T_p, the start time of that phase) are linear in w: y = M w with M constant
        but for the start times (sum_{q<p} T_q T_scale_q), so jac g = blockdiag(J_k) M,
        hess = M' blockdiag(H_k) M (their sums where intervals share X_k), grad = M' (g_k);
        the rows and terms outside the intervals (waypoint windows, the terminal and time terms
        of J) likewise through (X_0, X_K, T) = E w. The sparsity is that of the differentiated
        loop NLP, entry for entry."""
        K, L = self.K, self.layout
        n_w, NP = L.n_w, self.n_phases
        n_z = loc["n_z"]
        n_y = n_z + 2
        tb = n_z + 1
        sp_j, sp_h = loc["sp_jac"], loc["sp_hess"]
        uses_tb = NP > 1 and (sp_j.colind()[tb + 1] > sp_j.colind()[tb] or sp_h.colind()[tb + 1] > sp_h.colind()[tb]
                              or tb in loc["sp_grad"].row())
        if not uses_tb:
            # the start times of the phases do not enter (no time-varying current or track): M
            # is a constant selection, and the assembly a fixed scatter of the nonzeros
            return self._derivative_functions_constant(loc, outer, wv, P, args, ends, ng_k)
        Ts = P[L.p_slices["T_scale"]]
        # M: row k n_y + i is the local input i of interval k
        r_, c_, src = [], [], []  # src 0: coefficient 1, q + 1: T_scale_q
        base = np.arange(K) * n_y
        x_start = np.asarray(L.x_start[:K])
        r_.append((base[:, None] + np.arange(n_z)[None, :]).ravel())
        c_.append((x_start[:, None] + np.arange(n_z)[None, :]).ravel())
        src.append(np.zeros(K * n_z, int))
        r_.append(base + n_z)
        c_.append(L.t_index + self.phase)
        src.append(np.zeros(K, int))
        for k in range(K):
            ph = int(self.phase[k])
            if ph > 0:
                r_.append(np.full(ph, base[k] + n_z + 1))
                c_.append(L.t_index + np.arange(ph))
                src.append(np.arange(ph) + 1)
        M = _sparse_mx(K * n_y, n_w, np.concatenate(r_), np.concatenate(c_),
                       ca.vertcat(1, Ts) if NP > 1 else ca.DM(1), np.concatenate(src))
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", L.n_g)
        sig = lam_f / P[L.p_slices["J_scale"]]
        lam_k = ca.reshape(lam_g[:K * ng_k], ng_k, K)
        Js = P[L.p_slices["J_scale"]]
        Gk, Jk = loc["Fj"].map("intervals_jac", "serial", K, [6], [])(*args, P)
        Qk, gk = loc["Fgrad"].map("intervals_grad", "serial", K, [6], [])(*args, P)
        Hk = loc["Fh"].map("intervals_hess", "serial", K, [6, 7], [])(*args, P, sig, lam_k)
        J_blk = ca.MX(ca.diagcat(*[loc["sp_jac"]] * K), ca.vec(Jk))
        H_blk = ca.MX(ca.diagcat(*[loc["sp_hess"]] * K), ca.vec(Hk))
        # E: (X_0, X_K, T) from w
        nx = self.model.nx
        e_col = np.concatenate([np.arange(nx), L.x_start[K] + np.arange(nx), L.t_index + np.arange(NP)])
        E = _sparse_mx(e_col.size, n_w, np.arange(e_col.size), e_col, ca.DM(1), np.zeros(e_col.size, int))
        J_out, g_out = outer["F"](*ends, P)
        J_o = ca.MX(outer["sp_jac"], outer["Fj"](*ends, P))
        H_o = ca.MX(outer["sp_hess"], outer["Fh"](*ends, P, sig, lam_g[K * ng_k:]))
        g = ca.vertcat(ca.vec(Gk), g_out)
        jac = ca.vertcat(ca.mtimes(J_blk, M), ca.mtimes(J_o, E))
        f = (ca.sum1(ca.vec(Qk)) + J_out) / Js
        grad = (ca.mtimes(M.T, ca.vec(gk)) + ca.mtimes(E.T, outer["Fgrad"](*ends, P))) / Js
        hess = ca.triu(ca.mtimes(M.T, ca.mtimes(H_blk, M)) + ca.mtimes(E.T, ca.mtimes(H_o, E)))
        return {
            "grad_f": ca.Function("nlp_grad_f", [wv, P], [f, ca.densify(grad)], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [wv, P], [g, jac], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [wv, P, lam_f, lam_g], [hess],
                                    ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]),
        }

    def _derivative_functions_constant(self, loc: dict[str, Any], outer: dict[str, Any], wv: Any, P: Any,
                                       args: list[Any], ends: tuple[Any, Any, Any], ng_k: int
                                       ) -> dict[str, ca.Function]:
        """_derivative_functions where every local input is one variable (w index gmap[k, i]):
        the Jacobian's nonzeros are a permutation of the intervals', the Hessian's and the
        gradient's sums of them (where intervals share X_k) by constant sparse matrices."""
        K, L, nx = self.K, self.layout, self.model.nx
        n_w, NP, n_z = L.n_w, self.n_phases, loc["n_z"]
        Js = P[L.p_slices["J_scale"]]
        gmap = np.column_stack([np.asarray(L.x_start[:K])[:, None] + np.arange(n_z)[None, :],
                                L.t_index + self.phase])  # (K, n_z + 1): local input -> w
        e_col = np.concatenate([np.arange(nx), L.x_start[K] + np.arange(nx), L.t_index + np.arange(NP)])
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", L.n_g)
        sig = lam_f / Js
        lam_k = ca.reshape(lam_g[:K * ng_k], ng_k, K)
        Gk, Jk = loc["Fj"].map("intervals_jac", "serial", K, [6], [])(*args, P)
        Qk, gk = loc["Fgrad"].map("intervals_grad", "serial", K, [6], [])(*args, P)
        Hk = loc["Fh_triu"].map("intervals_hess", "serial", K, [6, 7], [])(*args, P, sig, lam_k)
        J_out, g_out = outer["F"](*ends, P)
        # Jacobian: interval nonzeros (k, e) then the outer rows', each to one entry
        rj, cj = (np.asarray(v, dtype=int) for v in loc["sp_jac"].get_triplet())
        ro, co = (np.asarray(v, dtype=int) for v in outer["sp_jac"].get_triplet())
        tb = n_z + 1  # the start time of the phase: a constant here, its entries dropped
        ej = np.flatnonzero(cj != tb)
        rows = np.concatenate([(np.arange(K)[:, None] * ng_k + rj[ej][None, :]).ravel(), K * ng_k + ro])
        cols = np.concatenate([gmap[:, cj[ej]].ravel(), e_col[co]])
        src = np.concatenate([(np.arange(K)[:, None] * rj.size + ej[None, :]).ravel(),
                              K * rj.size + np.arange(ro.size)])
        order = np.lexsort((rows, cols))
        sp_jac = ca.Sparsity(L.n_g, n_w, np.searchsorted(cols[order], np.arange(n_w + 1)).tolist(),
                             rows[order].tolist())
        jac = ca.MX(sp_jac, ca.vertcat(ca.vec(Jk), outer["Fj"](*ends, P))[src[order].tolist()])
        # Hessian (upper triangle; gmap and e_col keep the local order, so triu maps to triu)
        rh, ch = (np.asarray(v, dtype=int) for v in loc["sp_hess_triu"].get_triplet())
        roh, coh = (np.asarray(v, dtype=int) for v in outer["sp_hess_triu"].get_triplet())
        eh = np.flatnonzero((rh != tb) & (ch != tb))
        hr = np.concatenate([gmap[:, rh[eh]].ravel(), e_col[roh]])
        hc = np.concatenate([gmap[:, ch[eh]].ravel(), e_col[coh]])
        src = np.concatenate([(np.arange(K)[:, None] * rh.size + eh[None, :]).ravel(),
                              K * rh.size + np.arange(roh.size)])
        H_vals = ca.vertcat(ca.vec(Hk), outer["Fh_triu"](*ends, P, sig, lam_g[K * ng_k:]))
        hess = _summed(n_w, n_w, hr, hc, src, K * rh.size + roh.size, H_vals)
        # gradient: the intervals' (but for the unused start time) and the outer terms'
        keep = np.arange(n_z + 1)
        gr = np.concatenate([gmap.ravel(), e_col])
        g_src = np.concatenate([(np.arange(K)[:, None] * (n_z + 2) + keep[None, :]).ravel(),
                                K * (n_z + 2) + np.arange(e_col.size)])
        A = ca.DM(ca.Sparsity.triplet(n_w, K * (n_z + 2) + e_col.size, gr.tolist(), g_src.tolist()), 1.0)
        grad = ca.mtimes(A, ca.vertcat(ca.vec(gk), outer["Fgrad"](*ends, P))) / Js
        f = (ca.sum1(ca.vec(Qk)) + J_out) / Js
        g = ca.vertcat(ca.vec(Gk), g_out)
        return {
            "grad_f": ca.Function("nlp_grad_f", [wv, P], [f, ca.densify(grad)], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [wv, P], [g, jac], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [wv, P, lam_f, lam_g], [hess],
                                    ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]),
        }

    def _setup(self, ocp: OCP, settings: CollocationSettings, mesh: tuple[float, ...]) -> dict[str, Any]:
        """Attributes and structural data shared by the mapped build and the loop reference."""
        self.settings, self.mesh = settings, mesh
        m = ocp.model
        self.model = m
        self.K, self.d = len(mesh) - 1, settings.degree
        if self.d < 1 or self.d > 9:
            raise ModelInputError("collocation.degree", self.d, "must be between 1 and 9")
        if settings.scheme not in ("radau", "legendre"):
            raise ModelInputError("collocation.scheme", settings.scheme, "must be 'radau' or 'legendre'")
        if settings.solver not in SOLVERS:
            raise ModelInputError("planner.solver", settings.solver, f"must be one of {', '.join(SOLVERS)}")
        if settings.solver == "fatrop" and not ca.has_nlpsol("fatrop"):
            raise ModelInputError("planner.solver", settings.solver, "this CasADi build has no FATROP plugin")
        self.h = np.diff(np.asarray(mesh))
        # Phases: the mesh runs over [0, n_phases]; phase p covers [p, p + 1] and has its own
        # duration T_p, so waypoint passage times are free (single phase: the classic form).
        self.n_phases = int(round(mesh[-1]))
        mid = 0.5 * (np.asarray(mesh[:-1]) + np.asarray(mesh[1:]))  # an interval's phase: that of its midpoint
        self.phase = np.minimum(np.floor(mid).astype(int), self.n_phases - 1)
        if self.n_phases != len(ocp.waypoints) + 1:
            raise ModelInputError("mesh", self.n_phases, f"must span {len(ocp.waypoints) + 1} phases")
        tau = np.append(0.0, ca.collocation_points(self.d, settings.scheme))
        self.tau_root = tau
        self.C, self.D, self.B = _collocation_coefficients(tau)
        n_field = ocp.current.n_parameters if ocp.current is not None else 0
        circles = [k for k in ocp.constraints.keep_out if isinstance(k, KeepOutCircle)]
        polys = [k for k in ocp.constraints.keep_out if isinstance(k, KeepOutPolygon)]
        slices, n_p = param_slices(m.nx, m.nu, n_field, len(circles), self.n_phases)
        self.layout = Layout(K=self.K, d=self.d, nx=m.nx, nu=m.nu, p_slices=slices, n_p=n_p, n_phases=self.n_phases)
        self.has_power = ocp.constraints.max_power_W is not None
        self.point_speed = m.surge_index is None and m.options.get("control") == "velocity"
        self.has_speed = ocp.constraints.max_speed_m_s is not None or self.point_speed
        self.has_turn = ocp.constraints.min_turn_radius_m is not None
        track = ocp.objective.track_speed
        vref_fn = None
        if track is not None and m.surge_index is not None:
            tt = [float(a) for a, _ in track]
            vv = [float(b) for _, b in track]
            vref_fn = ca.interpolant("v_ref", "linear", [tt], vv)
        self._vref_fn = vref_fn
        fn = ocp.current.casadi_function() if ocp.current is not None else None
        eff_mask = np.ones(m.nu)
        if ocp.objective.effort_controls is not None:
            eff_mask = np.zeros(m.nu)
            for name in ocp.objective.effort_controls:
                eff_mask[m.control_index(name)] = 1.0
        # The control is a polynomial through the collocation points. Between them, and before
        # Radau's first point (the interval start is extrapolated), it can leave the control
        # bounds, which an actuator would clip (near a switch of a bang-bang control by up to 17 %
        # of the range, measured). Its values at the interval start (and end, for Legendre) and
        # midway between consecutive points are rows bounded like the controls (g_bounds).
        nodes_ = np.asarray(tau[1:])
        end_taus = [0.0, *(0.5 * (nodes_[:-1] + nodes_[1:]))] + ([] if settings.scheme == "radau" else [1.0])
        self.control_sample_taus = np.asarray(end_taus)
        L_ends = lagrange_basis(nodes_, self.control_sample_taus)
        a_n, a_b = (halfplanes(ocp.constraints.operating_area.vertices_m)
                    if ocp.constraints.operating_area else (None, None))
        return {"circles": circles, "polys": polys, "fn": fn, "eff_mask": eff_mask, "end_taus": end_taus,
                "L_ends": L_ends, "a_n": a_n, "a_b": a_b}

    def _interval_function(self, ocp: OCP, c: dict[str, Any]) -> dict[str, Any]:
        """The rows and quadrature terms of one interval as an SX Function of (z: X_k and the
        interval's variables Xc_k1..d, Uc_k1..d, X_k+1; a: its phase's scaled duration; t_base:
        the start time of its phase; ts: the phase's duration scale; h_k; the phase-relative
        normalised times of its collocation points; p), with its derivatives in (z, a, t_base),
        the rows' offsets per group and their bounds. Row order: the control samples, then per
        collocation point its defect and path rows, then continuity (as _build_loop)."""
        m, d, settings, L = self.model, self.d, self.settings, self.layout
        nx, nu, slices = m.nx, m.nu, L.p_slices
        nb = d * (nx + nu) + nx
        P = ca.SX.sym("p", L.n_p)
        z = ca.SX.sym("z", nx + nb)
        a, t_base, ts, hk, s = ca.SX.sym("a"), ca.SX.sym("t_base"), ca.SX.sym("ts"), ca.SX.sym("hk"), ca.SX.sym("s", d)
        Tk = a * ts
        sx, su = P[slices["x_scale"]], P[slices["u_scale"]]
        t0 = P[slices["t0"]]
        fpar = P[slices["field"]]
        fn, eff_mask, end_taus, L_ends = c["fn"], c["eff_mask"], c["end_taus"], c["L_ends"]
        g: list[Any] = []
        lb: list[float] = []
        ub: list[float] = []
        n_g = 0

        def add_g(expr: Any, lo: float, hi: float) -> int:
            nonlocal n_g
            g.append(expr)
            row = n_g
            n = expr.numel()
            n_g += n
            lb.extend([lo] * n)
            ub.extend([hi] * n)
            return row

        rows: dict[str, list[int]] = {"power": [], "speed": [], "circle": [], "polygon": [], "area": [], "land": [],
                                      "altitude": [], "turn": [],
                                      "control_ends": [], "defect": [], "continuity": []}
        Lr = _Rows(rows)
        Xs = [z[j * nx:(j + 1) * nx] for j in range(d + 1)]
        Us = [z[(d + 1) * nx + j * nu:(d + 1) * nx + (j + 1) * nu] for j in range(d)]
        q = []
        for e in range(len(end_taus)):
            u_end = su * sum(float(L_ends[e, j]) * Us[j] for j in range(d))
            rows["control_ends"].append(add_g(u_end, -ca.inf, ca.inf))
        Xend_s = self.D[0] * Xs[0]
        for r in range(1, d + 1):
            Xend_s = Xend_s + self.D[r] * Xs[r]
        for j in range(1, d + 1):
            xp_s = self.C[0, j] * Xs[0]
            for r in range(1, d + 1):
                xp_s = xp_s + self.C[r, j] * Xs[r]
            x = Xs[j] * sx
            u = Us[j - 1] * su
            tkj = t_base + Tk * s[j - 1]
            v_c = fn(m.current_point(x, ocp.current), tkj, fpar) if fn is not None else ca.DM.zeros(2, 1)
            f = m.dynamics(x, u, v_c)
            # Defect in scaled units: h T f / s_x - sum C x_scaled = 0
            rows["defect"].append(add_g(hk * Tk * f / sx - xp_s, 0.0, 0.0))
            pw = m.power(x, u, v_c)
            ell = P[slices["w_effort"]] * ca.sum1(eff_mask * u**2) + P[slices["w_energy"]] * pw[0]
            if self._vref_fn is not None:
                ell = ell + P[slices["w_track"]] * (x[m.surge_index] - self._vref_fn(tkj - t0)) ** 2
            q.append(hk * Tk * self.B[j] * ell)
            self._add_path(ocp, add_g, Lr, x, u, pw, P, slices, c["circles"], c["polys"], c["a_n"], c["a_b"],
                           settings, f)
        rows["continuity"].append(add_g(Xend_s - z[nx + nb - nx:], 0.0, 0.0))
        G, Q = ca.vertcat(*g), ca.vertcat(*q)
        ins, names = [z, a, t_base, ts, hk, s, P], ["z", "a", "t_base", "ts", "hk", "s", "p"]
        y = ca.vertcat(z, a, t_base)
        jac = ca.jacobian(G, y)
        lam, sig = ca.SX.sym("lam", G.numel()), ca.SX.sym("sigma")
        hess = ca.hessian(sig * ca.sum1(Q) + ca.dot(lam, G), y)[0]
        hess_u, grad = ca.triu(hess), ca.gradient(ca.sum1(Q), y)
        return {
            "Fg": ca.Function("interval_g", ins, [G], names, ["g"]),
            "Fq": ca.Function("interval_q", ins, [Q], names, ["q"]),
            "Fj": ca.Function("interval_jac", ins, [G, jac.nz[:]], names, ["g", "jac_g"]),
            "Fgrad": ca.Function("interval_grad", ins, [Q, ca.densify(grad)], names, ["q", "grad_q"]),
            "Fh": ca.Function("interval_hess", [*ins, sig, lam], [hess.nz[:]], [*names, "sigma", "lam"], ["hess"]),
            "Fh_triu": ca.Function("interval_hess_triu", [*ins, sig, lam], [hess_u.nz[:]], [*names, "sigma", "lam"],
                                   ["hess"]),
            "sp_jac": jac.sparsity(), "sp_hess": hess.sparsity(), "sp_hess_triu": hess_u.sparsity(),
            "sp_grad": grad.sparsity(), "n_z": nx + nb,
            "rows": rows, "lb": np.asarray(lb, float), "ub": np.asarray(ub, float),
        }

    def _finish_build(self, ocp: OCP, c: dict[str, Any], nlp: dict[str, Any], t_build: float,
                      derivs: dict[str, ca.Function] | None) -> None:
        settings, L = self.settings, self.layout
        opts: dict[str, Any] = {
            "ipopt.tol": settings.tol,
            "ipopt.acceptable_tol": settings.acceptable_tol,
            "ipopt.max_iter": settings.max_iter,
            "ipopt.max_wall_time": settings.max_wall_time_s,
            "ipopt.print_level": settings.print_level,
            "ipopt.linear_solver": settings.linear_solver,
            **{f"ipopt.{k}": v for k, v in settings.ipopt_extra},
            "ipopt.sb": "yes",
            "ipopt.mu_strategy": settings.mu_strategy,
            "ipopt.mu_init": settings.mu_init,
            "print_time": False,
            "error_on_fail": False,
            **(derivs or {}),
        }
        # Always install the progress callback; its target is set per solve (set_progress), so
        # a display does not change the problem's structure or force a rebuild.
        self._callback = _Progress("progress", L.n_w, L.n_g, L.n_p, settings.iteration_callback)
        opts["iteration_callback"] = self._callback
        self._nlp, self._opts = nlp, opts
        # FATROP: the stage-ordered solver (built in __init__); IPOPT: the mapped NLP with its
        # assembled derivatives
        self.solver = self._fatrop if derivs is None else ca.nlpsol("collocation", "ipopt", nlp, opts)
        self._warm_solver: Any = None
        self._adaptive_solver: Any = None
        self.lbg, self.ubg = np.array(self._lbg), np.array(self._ubg)
        self._build_eval_functions(ocp, c["fn"], c["eff_mask"])
        self.build_time_s = time.perf_counter() - t_build
        self.solves = 0

    @property
    def adaptive_solver(self) -> Any:
        """An IPOPT instance of the same NLP with the adaptive barrier update (the retry of a
        cold solve that ran out of iterations); made on first use, its derivatives shared."""
        if self._adaptive_solver is None:
            o = dict(self._opts)
            o["ipopt.mu_strategy"] = "adaptive"
            t = time.perf_counter()
            self._adaptive_solver = ca.nlpsol("collocation_adaptive", "ipopt", self._nlp, o)
            self.build_time_s += time.perf_counter() - t
        return self._adaptive_solver

    @property
    def warm_solver(self) -> Any:
        """An IPOPT instance of the same NLP for warm starts (small initial barrier, the given
        primal and dual point trusted); made on first use, its derivatives shared."""
        if self._warm_solver is None:
            o = dict(self._opts)
            push = 1e-9
            o.update({"ipopt.mu_init": self.settings.warm_mu_init, "ipopt.warm_start_init_point": "yes",
                      "ipopt.warm_start_bound_push": push, "ipopt.warm_start_bound_frac": push,
                      "ipopt.warm_start_slack_bound_push": push, "ipopt.warm_start_slack_bound_frac": push,
                      "ipopt.warm_start_mult_bound_push": push})
            t = time.perf_counter()
            self._warm_solver = ca.nlpsol("collocation_warm", "ipopt", self._nlp, o)
            self.build_time_s += time.perf_counter() - t
        return self._warm_solver

    def release_control_bounds(self, lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray,
                               ubg: np.ndarray) -> None:
        """Drop the control bounds (in place): for a solve whose controls stay well inside them,
        where the bounds would only feed IPOPT's barrier."""
        L, nu = self.layout, self.model.nu
        for k in range(self.K):
            for j in range(self.d):
                o = L.uc[k][j]
                lbx[o:o + nu], ubx[o:o + nu] = -np.inf, np.inf
        for r in L.path_rows["control_ends"]:
            lbg[r:r + nu], ubg[r:r + nu] = -np.inf, np.inf

    # -- path constraints ---------------------------------------------------------------
    def _add_path(self, ocp, add_g, L, x, u, pw, P, slices, circles, polys, a_n, a_b, settings, f) -> None:
        m = self.model
        if self.has_turn:
            # |turn rate| R <= sqrt(v^2 + floor^2) as two smooth rows, in units of the speed's scale
            v, rate, R = x[m.surge_index], f[m.heading_index], P[slices["turn_radius"]]
            allowed = ca.sqrt(v**2 + TURN_SPEED_FLOOR_M_S**2)
            v_ref = P[slices["x_scale"]][m.surge_index]
            L.path_rows["turn"].append(add_g(ca.vertcat(rate * R - allowed, -rate * R - allowed) / v_ref,
                                             -ca.inf, 0.0))
        if self.has_power:
            L.path_rows["power"].append(add_g(pw[0] / P[slices["max_power"]], -ca.inf, 1.0))
        if self.has_speed:
            if m.surge_index is not None:
                v = x[m.surge_index]
                L.path_rows["speed"].append(add_g(v / P[slices["max_speed"]], -ca.inf, 1.0))
            elif self.point_speed:
                L.path_rows["speed"].append(add_g(ca.sumsqr(u) / P[slices["max_speed"]] ** 2, -ca.inf, 1.0))
        pos = m.position_of(x)
        cp = P[slices["circles"]]
        for i in range(len(circles)):
            cx, cy, rad = cp[3 * i], cp[3 * i + 1], cp[3 * i + 2]
            L.path_rows["circle"].append(add_g(((pos[0] - cx) ** 2 + (pos[1] - cy) ** 2) / rad**2, 1.0, ca.inf))
        kappa = 1.0 / settings.polygon_smoothing_m
        for poly in polys:
            n, b = halfplanes(poly.vertices_m)
            z = ca.mtimes(ca.DM(n), pos) - ca.DM(b)
            lse = ca.log(ca.sum1(ca.exp(kappa * z))) / kappa
            L.path_rows["polygon"].append(add_g(lse, float(np.log(len(b)) / kappa), ca.inf))
        if a_n is not None:
            margin = ocp.constraints.operating_area.margin_m
            L.path_rows["area"].append(add_g(ca.mtimes(ca.DM(a_n), pos) - ca.DM(a_b), -ca.inf, -margin))
        land = ocp.constraints.land
        if land is not None:
            # signed distance >= margin, plus the spline's measured excess over the bilinear field
            # that verification checks (docs/models.md §6.9: at most 0.033 pixel; 0.05 kept)
            d = land.obstacle.casadi_function()(pos)
            L.path_rows["land"].append(add_g(d, land.margin_m + LAND_SPLINE_PAD * land.obstacle.pixel_m, ca.inf))
        alt = ocp.constraints.altitude
        if alt is not None:
            # altitude above the seabed spline, seabed_depth(x, y) - depth, in the band (docs/depth.md §3)
            altitude = alt.seabed.casadi_function()(pos) - x[depth_index(m)]
            L.path_rows.setdefault("altitude", []).append(add_g(altitude, alt.min_m, alt.max_m))

    # -- evaluation helpers ----------------------------------------------------------------
    def _build_eval_functions(self, ocp: OCP, fn: Any, eff_mask: np.ndarray) -> None:
        m = self.model
        fs = self.layout.p_slices["field"]
        x, u, t, fp = ca.SX.sym("x", m.nx), ca.SX.sym("u", m.nu), ca.SX.sym("t"), ca.SX.sym("fp", fs.stop - fs.start)
        v_c = fn(m.current_point(x, ocp.current), t, fp) if fn is not None else ca.DM.zeros(2, 1)
        self.vc_fn = ca.Function("vc", [x, t, fp], [v_c])
        self._samples = ca.Function("samples", [x, u, t, fp], [v_c, m.power(x, u, v_c), m.outputs(x, u, v_c)])
        self._sample_maps: dict[int, ca.Function] = {}
        lam = ca.SX.sym("lam", m.nx)
        we, wn, wt, t0 = ca.SX.sym("we"), ca.SX.sym("wn"), ca.SX.sym("wt"), ca.SX.sym("t0")
        f = m.dynamics(x, u, v_c)
        pw = m.power(x, u, v_c)
        ell = we * ca.sum1(eff_mask * u**2) + wn * pw[0]
        if self._vref_fn is not None:
            ell = ell + wt * (x[m.surge_index] - self._vref_fn(t - t0)) ** 2
        H = ell + ca.dot(lam, f)
        self._H9 = ca.Function("H", [x, u, lam, t, fp, we, wn, wt, t0],
                               [H, ca.gradient(H, x), ca.gradient(H, u), ell, f])
        self._H_maps: dict[int, ca.Function] = {}

    def samples(self, ocp: OCP, xs: np.ndarray, us: np.ndarray, t_s: np.ndarray) -> tuple[np.ndarray, ...]:
        """(current (2, N) m/s, power terms (N, n_terms) W, outputs (N, n_out)) at N solution
        points, in one mapped call (the mapped function is kept per N: re-plans reuse it)."""
        n = len(t_s)
        fn = self._sample_maps.get(n)
        if fn is None:
            fn = self._sample_maps[n] = self._samples.map(n)
        fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
        vc, pw, out = fn(xs.T, us.T, np.asarray(t_s, float).reshape(1, -1), np.tile(fp.reshape(-1, 1), (1, n)))
        return np.asarray(vc), np.asarray(pw).T, np.asarray(out).T.reshape(n, -1)

    def hamiltonian_batch(self, ocp: OCP, X: np.ndarray, U: np.ndarray, LAM: np.ndarray,
                          T: np.ndarray) -> tuple[np.ndarray, ...]:
        """(H (N,), dH/dx (N, nx), dH/du (N, nu), l (N,), f (N, nx)) at N points, in one mapped call."""
        n = len(T)
        fn = self._H_maps.get(n)
        if fn is None:
            fn = self._H_maps[n] = self._H9.map(n)
        fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
        o = ocp.objective
        out = fn(X.T, U.T, LAM.T, np.asarray(T).reshape(1, -1), np.tile(fp.reshape(-1, 1), (1, n)),
                 o.effort_weight, o.energy_weight, o.track_weight, ocp.t0_s)
        H, hx, hu, ell, f = (np.asarray(v) for v in out)
        return H.ravel(), hx.T, hu.T, ell.ravel(), f.T

    def hamiltonian(self, ocp: OCP, x: Any, u: Any, lam: Any, t: float) -> list[Any]:
        """[H, dH/dx, dH/du, l, f] at one point for this OCP's weights and current."""
        fp = ocp.current.parameter_vector() if ocp.current is not None else np.zeros(0)
        o = ocp.objective
        return self._H9(x, u, lam, t, fp, o.effort_weight, o.energy_weight, o.track_weight, ocp.t0_s)

    def parameters(self, ocp: OCP, x_scale: np.ndarray, u_scale: np.ndarray, J_scale: float) -> np.ndarray:
        S, m = self.layout.p_slices, self.model
        p = np.zeros(self.layout.n_p)
        p[S["x0"]] = ocp.start_vector()
        p[S["xf"]] = ocp.goal_vector()
        if ocp.final.mode == "penalty":
            for name, wv in ocp.final.weights.items():
                p[S["w_final"].start + m.state_index(name)] = wv
        if ocp.initial.mode == "penalty":
            for name, wv in ocp.initial.weights.items():
                p[S["w_initial"].start + m.state_index(name)] = wv
        p[S["w_effort"]] = ocp.objective.effort_weight
        p[S["w_energy"]] = ocp.objective.energy_weight
        p[S["w_time"]] = ocp.objective.time_weight
        p[S["t0"]] = ocp.t0_s
        p[S["J_scale"]] = J_scale
        p[S["T_scale"]] = phase_duration_guesses(ocp)
        p[S["w_track"]] = ocp.objective.track_weight
        p[S["x_scale"]] = x_scale
        p[S["u_scale"]] = u_scale
        if ocp.current is not None:
            p[S["field"]] = ocp.current.parameter_vector()
        c = ocp.constraints
        p[S["max_power"]] = c.max_power_W if c.max_power_W is not None else 1.0
        vmax = c.max_speed_m_s
        if self.point_speed:
            own = float(m.options.get("speed_limit_m_s", np.inf))
            vmax = own if vmax is None else min(vmax, own)
        p[S["max_speed"]] = vmax if vmax is not None else 1.0
        p[S["turn_radius"]] = c.min_turn_radius_m if c.min_turn_radius_m is not None else 1.0
        circles = [k for k in c.keep_out if isinstance(k, KeepOutCircle)]
        for i, cir in enumerate(circles):
            p[S["circles"].start + 3 * i: S["circles"].start + 3 * i + 3] = [*cir.center_m, cir.radius_m]
        return p

    def bounds(self, ocp: OCP, x_scale: np.ndarray, u_scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        L, m = self.layout, self.model
        x_lb, x_ub, u_lb, u_ub = ocp.bounds()
        if ocp.constraints.min_speed_m_s is not None and m.surge_index is not None:
            x_lb[m.surge_index] = max(x_lb[m.surge_index], ocp.constraints.min_speed_m_s)
        lbx, ubx = np.full(L.n_w, -np.inf), np.full(L.n_w, np.inf)
        for k in range(self.K + 1):
            o = L.x_start[k]
            lbx[o:o + m.nx], ubx[o:o + m.nx] = x_lb / x_scale, x_ub / x_scale
        for k in range(self.K):
            for j in range(self.d):
                o = L.xc[k][j]
                lbx[o:o + m.nx], ubx[o:o + m.nx] = x_lb / x_scale, x_ub / x_scale
                o = L.uc[k][j]
                lbx[o:o + m.nu], ubx[o:o + m.nu] = u_lb / u_scale, u_ub / u_scale
        if ocp.initial.mode == "hard":
            o = L.x_start[0]
            for name, v in ocp.initial.values.items():
                i = m.state_index(name)
                lbx[o + i] = ubx[o + i] = v / x_scale[i]
        if ocp.final.mode == "hard":
            o = L.x_start[self.K]
            for name, v in ocp.final.values.items():
                i = m.state_index(name)
                lbx[o + i] = ubx[o + i] = v / x_scale[i]
        Ts = phase_duration_guesses(ocp)
        if L.n_phases == 1:
            if ocp.timing.free:
                lbx[L.t_index], ubx[L.t_index] = ocp.timing.min_s / Ts[0], ocp.timing.max_s / Ts[0]  # type: ignore[operator]
            else:
                lbx[L.t_index] = ubx[L.t_index] = 1.0
        else:
            # each phase lasts at least 1 % of its guess; the total is a constraint row
            sl = slice(L.t_index, L.t_index + L.n_phases)
            lbx[sl], ubx[sl] = 0.01, np.inf
        # Waypoint passage at the first node of each later phase: a hard position bound.
        ix, iy = m.position_index if m.position_index is not None else (None, None)
        for q, wp in enumerate(ocp.waypoints):
            k0 = int(np.searchsorted(np.asarray(self.mesh), q + 1 - 1e-12))
            o = L.x_start[k0]
            for i, v in ((ix, wp.position_m[0]), (iy, wp.position_m[1])):
                if i is not None:
                    lbx[o + i] = ubx[o + i] = v / x_scale[i]
        return lbx, ubx

    def g_bounds(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray]:
        """Constraint bounds for this OCP: the built ones plus waypoint windows and the total time."""
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        L = self.layout
        if L.n_phases > 1:
            S = float(np.sum(phase_duration_guesses(ocp)))
            for q, wp in enumerate(ocp.waypoints):
                lo, hi = wp.window_s if wp.window_s is not None else (None, None)
                r = L.window_rows[q]
                lbg[r] = -np.inf if lo is None else (lo - ocp.t0_s) / S
                ubg[r] = np.inf if hi is None else (hi - ocp.t0_s) / S
            if ocp.timing.free:
                lbg[L.total_row], ubg[L.total_row] = ocp.timing.min_s / S, ocp.timing.max_s / S  # type: ignore[operator]
            else:
                lbg[L.total_row] = ubg[L.total_row] = float(ocp.timing.duration_s) / S  # type: ignore[arg-type]
        _, _, u_lb, u_ub = ocp.bounds()
        for r in L.path_rows["control_ends"]:
            lbg[r:r + self.model.nu], ubg[r:r + self.model.nu] = u_lb, u_ub
        return lbg, ubg

    def node_taus(self) -> tuple[np.ndarray, np.ndarray]:
        """Normalised times of (interval starts, collocation points (K, d))."""
        starts = np.asarray(self.mesh)
        pts = starts[:-1, None] + self.h[:, None] * self.tau_root[None, 1:]
        return starts, pts

    def pack(self, xs: np.ndarray, xc: np.ndarray, uc: np.ndarray, T: Any, ocp: OCP,
             x_scale: np.ndarray, u_scale: np.ndarray) -> np.ndarray:
        """Decision vector from states at starts (K+1, nx), colloc states (K, d, nx), controls (K, d, nu)."""
        L = self.layout
        w = np.zeros(L.n_w)
        for k in range(self.K + 1):
            w[L.x_start[k]:L.x_start[k] + L.nx] = xs[k] / x_scale
        for k in range(self.K):
            for j in range(self.d):
                w[L.xc[k][j]:L.xc[k][j] + L.nx] = xc[k, j] / x_scale
                w[L.uc[k][j]:L.uc[k][j] + L.nu] = uc[k, j] / u_scale
        w[L.t_index:L.t_index + L.n_phases] = np.broadcast_to(np.asarray(T, float), (L.n_phases,)) \
            / phase_duration_guesses(ocp)
        return w

    def unpack(self, w: np.ndarray, ocp: OCP, x_scale: np.ndarray, u_scale: np.ndarray):
        L = self.layout
        xs = np.array([w[L.x_start[k]:L.x_start[k] + L.nx] * x_scale for k in range(self.K + 1)])
        xc = np.array([[w[L.xc[k][j]:L.xc[k][j] + L.nx] * x_scale for j in range(self.d)] for k in range(self.K)])
        uc = np.array([[w[L.uc[k][j]:L.uc[k][j] + L.nu] * u_scale for j in range(self.d)] for k in range(self.K)])
        T = w[L.t_index:L.t_index + L.n_phases] * phase_duration_guesses(ocp)
        return xs, xc, uc, T


def _collocation_coefficients(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """C[r, j] = l_r'(tau_j), D[r] = l_r(1), B[j] = int_0^1 l_j for the Lagrange basis on tau."""
    d = len(tau) - 1
    C, D, B = np.zeros((d + 1, d + 1)), np.zeros(d + 1), np.zeros(d + 1)
    for r in range(d + 1):
        poly = np.poly1d([1.0])
        for s in range(d + 1):
            if s != r:
                poly *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        D[r] = poly(1.0)
        dp = np.polyder(poly)
        for j in range(d + 1):
            C[r, j] = dp(tau[j])
        B[r] = np.polyint(poly)(1.0)
    return C, D, B


def lagrange_basis(nodes: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Matrix M[i, j] = l_j(at_i) for the Lagrange basis on ``nodes``."""
    at = np.atleast_1d(np.asarray(at, dtype=float))
    M = np.ones((at.size, nodes.size))
    for j in range(nodes.size):
        for s in range(nodes.size):
            if s != j:
                M[:, j] *= (at - nodes[s]) / (nodes[j] - nodes[s])
    return M


@dataclass
class CollocationSolution:
    """Raw solution on the collocation grid, kept for warm starts and refinement.

    The mesh runs over [0, n_phases] (global normalised time); ``T_phases`` are the phase
    durations in s. ``time_of``/``tau_of`` map between global normalised and absolute time.
    """

    mesh: tuple[float, ...]
    xs: np.ndarray
    xc: np.ndarray
    uc: np.ndarray
    T_phases: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    w: np.ndarray
    x_scale: np.ndarray
    u_scale: np.ndarray
    tau_root: np.ndarray
    t0: float
    lam_ends: np.ndarray | None = None  # costates at the K+1 interval boundaries (left limits)
    lam_starts: np.ndarray | None = None  # costates at the K interval starts (right limits)

    @property
    def T(self) -> float:
        return float(np.sum(self.T_phases))

    @property
    def n_phases(self) -> int:
        return len(self.T_phases)

    def time_of(self, gtau: Any) -> np.ndarray:
        g = np.clip(np.asarray(gtau, dtype=float), 0.0, float(self.n_phases))
        p = np.minimum(np.floor(g + 1e-12).astype(int), self.n_phases - 1)
        cum = np.concatenate([[0.0], np.cumsum(self.T_phases)])
        return self.t0 + cum[p] + self.T_phases[p] * (g - p)

    def tau_of(self, t_s: Any) -> np.ndarray:
        rel = np.asarray(t_s, dtype=float) - self.t0
        cum = np.concatenate([[0.0], np.cumsum(self.T_phases)])
        p = np.clip(np.searchsorted(cum, rel, side="right") - 1, 0, self.n_phases - 1)
        return np.clip(p + (rel - cum[p]) / self.T_phases[p], 0.0, float(self.n_phases))

    def interval_durations(self) -> np.ndarray:
        mesh = np.asarray(self.mesh)
        ph = np.minimum(np.floor(0.5 * (mesh[:-1] + mesh[1:])).astype(int), self.n_phases - 1)
        return np.diff(mesh) * self.T_phases[ph]

    def _locate(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau = self.tau_of(np.atleast_1d(t_s))
        mesh = np.asarray(self.mesh)
        k = np.clip(np.searchsorted(mesh, tau, side="right") - 1, 0, len(mesh) - 2)
        return k, (tau - mesh[k]) / (mesh[k + 1] - mesh[k])

    def control_at(self, t_s: np.ndarray) -> np.ndarray:
        """The solution's control polynomials evaluated at absolute times (held past the ends)."""
        k, s = self._locate(t_s)
        out = np.zeros((k.size, self.uc.shape[2]))
        nodes = self.tau_root[1:]
        for kk in np.unique(k):
            sel = k == kk
            out[sel] = lagrange_basis(nodes, s[sel]) @ self.uc[kk]
        return out

    def state_at(self, t_s: np.ndarray) -> np.ndarray:
        """The solution's state polynomials evaluated at absolute times."""
        k, s = self._locate(t_s)
        out = np.zeros((k.size, self.xs.shape[1]))
        for kk in np.unique(k):
            sel = k == kk
            pts = np.vstack([self.xs[kk][None, :], self.xc[kk]])
            out[sel] = lagrange_basis(self.tau_root, s[sel]) @ pts
        return out

    def as_guess(self) -> Guess:
        taus = [0.0]
        xs = [self.xs[0]]
        us = [self.control_at(np.array([self.t0]))[0]]
        mesh = np.asarray(self.mesh)
        for k in range(len(mesh) - 1):
            for j in range(len(self.tau_root) - 1):
                taus.append(mesh[k] + (mesh[k + 1] - mesh[k]) * self.tau_root[j + 1])
                xs.append(self.xc[k, j])
                us.append(self.uc[k, j])
            if self.tau_root[-1] < 1.0:
                taus.append(mesh[k + 1])
                xs.append(self.xs[k + 1])
                us.append(self.control_at(self.time_of(np.array([mesh[k + 1]])))[0])
        t = self.time_of(np.asarray(taus))
        return Guess(t - self.t0, np.asarray(xs), np.asarray(us), self.T, tuple(float(v) for v in self.T_phases))


def _sparse_mx(n_row: int, n_col: int, row: np.ndarray, col: np.ndarray, values: Any, src: np.ndarray) -> Any:
    """An MX matrix with entries values[src[i]] at (row[i], col[i]) (no duplicates)."""
    order = np.lexsort((row, col))
    colind = np.searchsorted(col[order], np.arange(n_col + 1))
    sp = ca.Sparsity(n_row, n_col, colind.tolist(), row[order].tolist())
    return ca.MX(sp, ca.vec(values[src[order].tolist()]))


def _summed(n_row: int, n_col: int, row: np.ndarray, col: np.ndarray, src: np.ndarray, n_src: int,
            values: Any) -> Any:
    """An MX matrix whose entry (row[i], col[i]) is the sum of the values[src[i]] given for it
    (``values`` has n_src entries)."""
    key = col.astype(np.int64) * n_row + row
    uniq, target = np.unique(key, return_inverse=True)
    A = ca.DM(ca.Sparsity.triplet(uniq.size, n_src, target.tolist(), src.tolist()), 1.0)
    u_col, u_row = np.divmod(uniq, n_row)  # np.unique sorts by column, then row: CCS order
    sp = ca.Sparsity(n_row, n_col, np.searchsorted(u_col, np.arange(n_col + 1)).tolist(), u_row.tolist())
    return ca.MX(sp, ca.mtimes(A, values))


@dataclass
class _Rows:
    """Stands in for a Layout in ``_add_path`` when recording one interval's row offsets."""

    path_rows: dict[str, list[int]]


def _build_loop(ocp: OCP, settings: CollocationSettings, mesh: tuple[float, ...]) -> dict[str, Any]:
    """Reference: the NLP built by the per-interval loop (the transcription before the mapped
    build; tests compare the two). Returns the SX NLP dict ("x", "p", "f", "g"), its
    constraint bounds ("lbg", "ubg"), the Layout ("layout") and the unscaled objective ("J")."""
    self = BuiltCollocation.__new__(BuiltCollocation)
    cfg = self._setup(ocp, settings, mesh)
    m, L, NP = self.model, self.layout, self.n_phases
    slices, n_p, tau = L.p_slices, L.n_p, self.tau_root
    circles, polys, fn, eff_mask = cfg["circles"], cfg["polys"], cfg["fn"], cfg["eff_mask"]
    end_taus, L_ends, a_n, a_b, vref_fn = cfg["end_taus"], cfg["L_ends"], cfg["a_n"], cfg["a_b"], self._vref_fn
    P = ca.SX.sym("p", n_p)
    sx, su = P[slices["x_scale"]], P[slices["u_scale"]]
    T = ca.SX.sym("T_scaled", NP)
    Tn_p = T * P[slices["T_scale"]]  # phase durations in s
    Tn = ca.sum1(Tn_p)
    t_phase0 = [ca.sum1(Tn_p[:q]) if q > 0 else 0 for q in range(NP)]
    t0 = P[slices["t0"]]
    fpar = P[slices["field"]]
    w: list[Any] = []
    g: list[Any] = []
    n_w = 0
    n_g = 0
    J = 0
    lbg: list[float] = []
    ubg: list[float] = []
    L.path_rows = {"power": [], "speed": [], "circle": [], "polygon": [], "area": [], "land": [], "altitude": [],
                   "turn": [],
                   "control_ends": []}

    def add_g(expr: Any, lo: float, hi: float) -> int:
        nonlocal n_g
        g.append(expr)
        row = n_g
        n = expr.numel()
        n_g += n
        lbg.extend([lo] * n)
        ubg.extend([hi] * n)
        return row

    def new_var(n: int, name: str) -> tuple[Any, int]:
        nonlocal n_w
        v = ca.SX.sym(name, n)
        w.append(v)
        off = n_w
        n_w += n
        return v, off

    Xk_s, off = new_var(m.nx, "X0")
    L.x_start.append(off)
    for k in range(self.K):
        hk = float(self.h[k])
        ph = int(self.phase[k])
        Tk = Tn_p[ph]
        Xs = [Xk_s]
        L.xc.append([])
        L.uc.append([])
        L.defect_rows.append([])
        for j in range(1, self.d + 1):
            xv, off = new_var(m.nx, f"X{k}_{j}")
            L.xc[k].append(off)
            Xs.append(xv)
        Us = []
        for j in range(1, self.d + 1):
            uv, off = new_var(m.nu, f"U{k}_{j}")
            L.uc[k].append(off)
            Us.append(uv)
        for e in range(len(end_taus)):
            u_end = su * sum(float(L_ends[e, j]) * Us[j] for j in range(self.d))
            L.path_rows["control_ends"].append(add_g(u_end, -ca.inf, ca.inf))
        Xend_s = self.D[0] * Xs[0]
        for r in range(1, self.d + 1):
            Xend_s = Xend_s + self.D[r] * Xs[r]
        for j in range(1, self.d + 1):
            xp_s = self.C[0, j] * Xs[0]
            for r in range(1, self.d + 1):
                xp_s = xp_s + self.C[r, j] * Xs[r]
            x = Xs[j] * sx
            u = Us[j - 1] * su
            tkj = t0 + t_phase0[ph] + Tk * (mesh[k] - ph + hk * tau[j])
            v_c = fn(m.current_point(x, ocp.current), tkj, fpar) if fn is not None else ca.DM.zeros(2, 1)
            f = m.dynamics(x, u, v_c)
            # Defect in scaled units: h T f / s_x - sum C x_scaled = 0
            row = add_g(hk * Tk * f / sx - xp_s, 0.0, 0.0)
            L.defect_rows[k].append(row)
            pw = m.power(x, u, v_c)
            ell = P[slices["w_effort"]] * ca.sum1(eff_mask * u**2) + P[slices["w_energy"]] * pw[0]
            if vref_fn is not None:
                ell = ell + P[slices["w_track"]] * (x[m.surge_index] - vref_fn(tkj - t0)) ** 2
            J = J + hk * Tk * self.B[j] * ell
            self._add_path(ocp, add_g, L, x, u, pw, P, slices, circles, polys, a_n, a_b, settings, f)
        Xk_s, off = new_var(m.nx, f"X{k + 1}")
        L.x_start.append(off)
        L.continuity_rows.append(add_g(Xend_s - Xk_s, 0.0, 0.0))
    w.append(T)
    L.t_index = n_w
    n_w += NP
    if NP > 1:
        S = ca.sum1(P[slices["T_scale"]])
        for q in range(NP - 1):
            L.window_rows.append(add_g(ca.sum1(Tn_p[: q + 1]) / S, -ca.inf, ca.inf))
        L.total_row = add_g(Tn / S, -ca.inf, ca.inf)
    L.n_w, L.n_g = n_w, n_g
    X0 = ca.vertcat(*[w[0]]) * sx
    XK = Xk_s * sx
    J = J + P[slices["w_time"]] * Tn
    J = J + ca.sum1(P[slices["w_final"]] * (XK - P[slices["xf"]]) ** 2)
    J = J + ca.sum1(P[slices["w_initial"]] * (X0 - P[slices["x0"]]) ** 2)
    return {"x": ca.vertcat(*w), "p": P, "f": J / P[slices["J_scale"]], "g": ca.vertcat(*g), "J": J,
            "lbg": np.array(lbg), "ubg": np.array(ubg), "layout": L}


def scales_from(ocp: OCP, guess: Guess) -> tuple[np.ndarray, np.ndarray]:
    """Nominal magnitudes per state and control: the guess's and the boundary values' max."""
    m = ocp.model
    xs = np.max(np.abs(guess.x), axis=0)
    xs = np.maximum(xs, np.abs(ocp.start_vector()))
    xs = np.maximum(xs, np.abs(ocp.goal_vector()))
    x_lb, x_ub, u_lb, u_ub = ocp.bounds()
    for i in range(m.nx):
        if xs[i] < 1e-6:
            finite = [abs(b) for b in (x_lb[i], x_ub[i]) if np.isfinite(b)]
            xs[i] = min(finite) if finite and min(finite) > 0 else 1.0
    us = np.max(np.abs(guess.u), axis=0)
    for j in range(m.nu):
        finite = [abs(b) for b in (u_lb[j], u_ub[j]) if np.isfinite(b) and abs(b) > 0]
        bound = min(finite) if finite else 1.0
        # The guess's magnitude, but no less than a tenth of the bound (a control the guess
        # leaves at zero, or far inside wide bounds, must still move on the NLP's scale).
        us[j] = min(max(us[j], 0.1 * bound), bound) if us[j] > 1e-6 else bound
    return xs, us


def solve_collocation(
    ocp: OCP, built: BuiltCollocation, guess: Guess, *, reused: bool = False,
    warm: CollocationSolution | None = None, progress: Any = None,
) -> tuple[PlanResult, CollocationSolution]:
    """Solve a built collocation NLP for one OCP from a guess; never raises on non-convergence."""
    m = ocp.model
    x_scale, u_scale = (warm.x_scale, warm.u_scale) if warm is not None else scales_from(ocp, guess)
    starts, pts = built.node_taus()
    Tg = guess_phase_durations(ocp, guess)
    if not ocp.timing.free and built.n_phases == 1:
        Tg = np.array([ocp.timing.guess_s()])
    xs_g, _ = guess.at_global(starts, Tg)
    xc_g, uc_g = guess.at_global(pts.ravel(), Tg)
    xc_g = xc_g.reshape(built.K, built.d, m.nx)
    uc_g = uc_g.reshape(built.K, built.d, m.nu)
    w0 = built.pack(xs_g, xc_g, uc_g, Tg, ocp, x_scale, u_scale)
    p_unit = built.parameters(ocp, x_scale, u_scale, 1.0)
    J0 = abs(float(built._J_fn(w0, p_unit)))
    J_scale = max(J0, 1e-8)
    p = built.parameters(ocp, x_scale, u_scale, J_scale)
    lbx, ubx = built.bounds(ocp, x_scale, u_scale)
    w0 = np.clip(w0, lbx, ubx)
    lbg, ubg = built.g_bounds(ocp)
    args: dict[str, Any] = {"x0": w0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
    solver = built.solver
    released = False
    if warm is not None and built.settings.solver == "ipopt" and warm.lam_g.size == len(lbg) \
            and warm.lam_x.size == len(lbx):
        # a warm start from a neighbouring optimum: its multipliers too, a small barrier, and
        # the control bounds dropped when the previous controls kept 2 % of the range clear of them
        # (IPOPT only: FATROP's interface takes no multipliers, it starts from the guess alone)
        solver = built.warm_solver
        args["lam_g0"] = warm.lam_g / J_scale
        args["lam_x0"] = warm.lam_x / J_scale
        if _controls_clear(ocp, warm, margin=0.02):
            built.release_control_bounds(lbx, ubx, lbg, ubg)
            args["lam_x0"] = np.where(np.isfinite(lbx) | np.isfinite(ubx), args["lam_x0"], 0.0)
            released = True
    built._callback.fn, built._callback.it, built._callback.scale = progress, 0, J_scale
    t_solve = time.perf_counter()
    sol = solver(**args)
    st = solver.stats()
    if released and not _controls_within(ocp, built, np.asarray(sol["x"]).ravel(), x_scale, u_scale):
        # the bounds were needed after all: solve again with them, from this point
        lbx, ubx = built.bounds(ocp, x_scale, u_scale)
        lbg, ubg = built.g_bounds(ocp)
        first = int(st.get("iter_count", 0))
        sol = solver(x0=np.clip(np.asarray(sol["x"]).ravel(), lbx, ubx), p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                     lam_g0=np.asarray(sol["lam_g"]).ravel(), lam_x0=np.zeros(len(lbx)))
        st = dict(solver.stats())
        st["iter_count"] = first + int(st.get("iter_count", 0))
        released = False
    warm_started = solver is not built.solver
    retry: dict[str, Any] | None = None
    if (not warm_started and st.get("return_status") == "Maximum_Iterations_Exceeded"
            and built.settings.retry_adaptive and built.settings.mu_strategy == "monotone"
            and stalled_near_optimum(st)):
        first = int(st.get("iter_count", 0))
        sol2 = built.adaptive_solver(**args)
        st2 = dict(built.adaptive_solver.stats())
        retry = {"monotone_iterations": first, "adaptive_iterations": int(st2.get("iter_count", 0)),
                 "adaptive_status": str(st2.get("return_status", ""))}
        if SOLVER_STATUS.get(retry["adaptive_status"]) in ("optimal", "acceptable"):
            sol, st = sol2, st2
        else:
            st = dict(st)
        st["iter_count"] = first + retry["adaptive_iterations"]
    solve_time = time.perf_counter() - t_solve
    built.solves += 1
    status = SOLVER_STATUS.get(st.get("return_status", ""), "error")
    w = unwrap_angle_controls(m, built.layout, np.asarray(sol["x"]).ravel(), u_scale)
    xs, xc, uc, T = built.unpack(w, ocp, x_scale, u_scale)
    raw = CollocationSolution(
        mesh=built.mesh, xs=xs, xc=xc, uc=uc, T_phases=np.asarray(T, float),
        lam_g=np.asarray(sol["lam_g"]).ravel() * J_scale,
        lam_x=np.asarray(sol["lam_x"]).ravel() * J_scale, w=w, x_scale=x_scale, u_scale=u_scale,
        tau_root=built.tau_root, t0=ocp.t0_s,
    )
    J = float(sol["f"]) * J_scale
    stats = SolverStats(
        method=f"collocation/{built.settings.scheme}{built.d}", iterations=int(st.get("iter_count", 0)),
        build_time_s=0.0 if reused else built.build_time_s, solve_time_s=solve_time,
        n_variables=built.layout.n_w, n_constraints=built.layout.n_g,
        solver_status=str(st.get("return_status", "")), reused_problem=reused,
        extra={"intervals": built.K, "degree": built.d, "t_wall_total_s": st.get("t_wall_total"),
               "solver": built.settings.solver,
               "warm_start": warm_started, "control_bounds_released": released},
    )
    if retry is not None:
        stats.extra["adaptive_retry"] = retry
    traj, costates = _trajectory(ocp, built, raw)
    violations = constraint_violations(built, np.asarray(sol["g"]).ravel(), lbg, ubg)
    terms = _objective_terms(ocp, built, raw, traj)
    res = PlanResult(status=status, message=_message(status, st), objective=J, trajectory=traj,
                     stats=stats, costates=costates, objective_terms=terms, warm=raw)
    res.accuracy["max_constraint_violation"] = violations
    if status not in ("optimal", "acceptable"):
        for group, v in violations.items():
            if v > 1e-6:
                res.diagnosis.append(f"at the returned point the {group} constraints are violated by up to {v:.3g}"
                                     + (" (scaled state units)" if group == "dynamics" else ""))
    return res, raw


def stalled_near_optimum(stats: dict[str, Any], last: int = 20) -> bool:
    """Whether an IPOPT run that hit its iteration limit was cycling close to an optimum: over
    its last ``last`` iterations the barrier at most 1e-5 and, at some iteration, both the
    scaled primal and dual infeasibility at most 1e-3. Only such runs are retried with the
    adaptive update; a run still far from converging would only spend the plan's budget."""
    it = stats.get("iterations") or {}
    mu, pr, du = (list(it.get(k, []))[-last:] for k in ("mu", "inf_pr", "inf_du"))
    if len(mu) < last or len(pr) < last or len(du) < last:
        return False
    return max(mu) <= 1e-5 and min(max(p, d) for p, d in zip(pr, du, strict=True)) <= 1e-3


def unwrap_angle_controls(model: Any, layout: Layout, w: np.ndarray, u_scale: np.ndarray) -> np.ndarray:
    """``w`` with the model's angle controls unwrapped along time (consecutive samples at most
    pi apart). The NLP sees an angle control only through cos and sin, so IPOPT may return
    samples that differ by whole turns (where the speed is near zero the heading is free and
    drifts); the shifted point has the same objective, constraints and multipliers, but its
    control polynomials no longer spin through those turns between the samples."""
    if not model.angle_controls:
        return w
    w = w.copy()
    for i in model.angle_controls:
        idx = np.array([o + i for row in layout.uc for o in row])
        w[idx] = np.unwrap(w[idx] * u_scale[i]) / u_scale[i]
    return w


def _controls_clear(ocp: OCP, raw: CollocationSolution, margin: float) -> bool:
    """True when every collocation control of ``raw`` keeps ``margin`` of its range from its bounds."""
    _, _, u_lb, u_ub = ocp.bounds()
    span = u_ub - u_lb
    finite = np.isfinite(span)
    margin_u = margin * np.where(finite, span, 0.0)  # an unbounded control keeps no margin (and no inf - inf)
    lo = np.where(finite, u_lb + margin_u, -np.inf)
    hi = np.where(finite, u_ub - margin_u, np.inf)
    u = raw.uc.reshape(-1, raw.uc.shape[-1])
    return bool(np.all(u >= lo) and np.all(u <= hi))


def _controls_within(ocp: OCP, built: BuiltCollocation, w: np.ndarray, x_scale: np.ndarray,
                     u_scale: np.ndarray) -> bool:
    """True when a solution's control polynomials respect the bounds at the collocation points and
    at the bounded sample points between them (to IPOPT's bound tolerance)."""
    _, _, uc, _ = built.unpack(w, ocp, x_scale, u_scale)
    _, _, u_lb, u_ub = ocp.bounds()
    ends = np.einsum("ed,kdu->keu", lagrange_basis(built.tau_root[1:], built.control_sample_taus), uc)
    u = np.concatenate([uc.reshape(-1, uc.shape[-1]), ends.reshape(-1, uc.shape[-1])])
    tol = 1e-8 * np.maximum(1.0, np.abs(np.where(np.isfinite(u_ub), u_ub, 1.0)))
    return bool(np.all(u >= u_lb - tol) and np.all(u <= u_ub + tol))


def constraint_violations(built: BuiltCollocation, g: np.ndarray, lbg: np.ndarray | None = None,
                          ubg: np.ndarray | None = None) -> dict[str, float]:
    """Largest violation of each constraint group at a point (dynamics in scaled units)."""
    lbg = built.lbg if lbg is None else lbg
    ubg = built.ubg if ubg is None else ubg
    viol = np.maximum(np.maximum(lbg - g, g - ubg), 0.0)
    viol[~np.isfinite(viol)] = 0.0
    out = {"dynamics": 0.0}
    path_rows = {r for rows in built.layout.path_rows.values() for r in rows}
    groups = {name: rows for name, rows in built.layout.path_rows.items() if rows}
    dyn = np.ones(viol.size, bool)
    for name, rows in groups.items():
        idx = np.asarray(rows)
        out[name] = float(np.max(viol[idx])) if idx.size else 0.0
        dyn[idx] = False
    del path_rows
    out["dynamics"] = float(np.max(viol[dyn])) if dyn.any() else 0.0
    return out


def _message(status: str, st: dict[str, Any]) -> str:
    from optimizer.result import STATUS_MESSAGES
    solver = "FATROP" if str(st.get("return_status", "")).startswith("Fatrop") else "IPOPT"
    return f"{STATUS_MESSAGES.get(status, status)} ({solver}: {st.get('return_status', '?')}, " \
           f"{st.get('iter_count', 0)} iterations)"


def _grid(built: BuiltCollocation, raw: CollocationSolution):
    """Output grid: t0, then every collocation point (and interval ends for Legendre)."""
    mesh = np.asarray(built.mesh)
    taus, xs, us, lam_rows, kj = [0.0], [raw.xs[0]], [raw.control_at(np.array([raw.t0]))[0]], [None], [None]
    for k in range(built.K):
        for j in range(built.d):
            taus.append(mesh[k] + built.h[k] * built.tau_root[j + 1])
            xs.append(raw.xc[k, j])
            us.append(raw.uc[k, j])
            lam_rows.append(built.layout.defect_rows[k][j])
            kj.append((k, j))
        if built.tau_root[-1] < 1.0 - 1e-12:
            taus.append(mesh[k + 1])
            xs.append(raw.xs[k + 1])
            us.append(raw.control_at(raw.time_of(np.array([mesh[k + 1]])))[0])
            lam_rows.append(None)
            kj.append(None)
    return np.asarray(taus), np.asarray(xs), np.asarray(us), lam_rows, kj


def _trajectory(ocp: OCP, built: BuiltCollocation, raw: CollocationSolution) -> tuple[Trajectory, np.ndarray]:
    m = ocp.model
    taus, xs, us, lam_rows, kj = _grid(built, raw)
    t = raw.time_of(taus)
    n = len(t)
    _, pw, out = built.samples(ocp, xs, us, t)
    # Cumulative energy by the collocation quadrature: exact at interval ends; inside an
    # interval, the integral of the power's interpolant through the collocation points.
    energy = np.zeros((n, len(POWER_TERMS)))
    durs = raw.interval_durations()
    A = _partial_integration(built.tau_root)
    acc = np.zeros(len(POWER_TERMS))
    idx = 1
    for k in range(built.K):
        pk = pw[idx: idx + built.d]
        scale = durs[k]
        for j in range(built.d):
            energy[idx + j] = acc + scale * (A[j] @ pk)
        acc = acc + scale * (built.B[1:] @ pk)
        idx += built.d
        if built.tau_root[-1] < 1.0 - 1e-12:
            energy[idx] = acc
            idx += 1
    # Costates from the multipliers: mu_kj / B_j at the interior collocation points; at an
    # interval end (Radau's last point) the continuity multiplier nu_k, which integration by
    # parts of the collocation equations identifies with lambda(t_k+1); at t0 the identity
    # lambda(t0) = -sum_j C[0, j] mu_0j.
    # The series reported is mu_kj / B_j at every collocation point (it satisfies the NLP's
    # stationarity exactly); the interval-end values nu_k are kept for the costate check.
    lam = np.full((n, m.nx), np.nan)
    for i, row in enumerate(lam_rows):
        if row is not None:
            k, j = kj[i]
            lam[i] = raw.lam_g[row:row + m.nx] / raw.x_scale / built.B[j + 1]
    # lambda at the start of every interval, -sum_j C[0, j] mu_kj: equal to the previous
    # interval's end value except where a waypoint makes the costate jump.
    starts = []
    for k in range(built.K):
        mu_k = np.array([raw.lam_g[built.layout.defect_rows[k][j]:built.layout.defect_rows[k][j] + m.nx]
                         for j in range(built.d)]) / raw.x_scale
        starts.append(-(built.C[0, 1:] @ mu_k))
    raw.lam_starts = np.asarray(starts)
    lam_t0 = raw.lam_starts[0]
    lam[0] = lam_t0
    raw.lam_ends = np.vstack([lam_t0] + [raw.lam_g[r:r + m.nx] / raw.x_scale
                                         for r in built.layout.continuity_rows])
    lam = _fill_nan_rows(t, lam)
    traj = Trajectory(model_id=m.id, t_s=t, x=xs, u=us, power_W=pw, energy_J=energy, outputs=out,
                      states=m.states, controls=m.controls, output_names=m.output_names,
                      meta={"method": "collocation", "current": ocp.current.spec() if ocp.current else None})
    return traj, lam


def _fill_nan_rows(t: np.ndarray, lam: np.ndarray) -> np.ndarray:
    ok = ~np.isnan(lam[:, 0])
    if ok.all() or not ok.any():
        return lam
    return np.column_stack([np.interp(t, t[ok], lam[ok, i]) for i in range(lam.shape[1])])


def _partial_integration(tau: np.ndarray) -> np.ndarray:
    """A[j, i] = int_0^{tau_{j+1}} l_i(s) ds for the Lagrange basis on the collocation points."""
    nodes = tau[1:]
    d = nodes.size
    A = np.zeros((d, d))
    for i in range(d):
        poly = np.poly1d([1.0])
        for s in range(d):
            if s != i:
                poly *= np.poly1d([1.0, -nodes[s]]) / (nodes[i] - nodes[s])
        ip = np.polyint(poly)
        for j in range(d):
            A[j, i] = ip(nodes[j]) - ip(0.0)
    return A


def _objective_terms(ocp: OCP, built: BuiltCollocation, raw: CollocationSolution, traj: Trajectory) -> dict[str, float]:
    m = ocp.model
    eff_mask = np.ones(m.nu)
    if ocp.objective.effort_controls is not None:
        eff_mask = np.zeros(m.nu)
        for name in ocp.objective.effort_controls:
            eff_mask[m.control_index(name)] = 1.0
    effort = 0.0
    durs = raw.interval_durations()
    for k in range(built.K):
        u2 = np.sum(eff_mask * raw.uc[k] ** 2, axis=1)
        effort += durs[k] * float(built.B[1:] @ u2)
    xK = raw.xs[-1]
    pen_f = sum(w * (xK[m.state_index(n)] - ocp.final.values[n]) ** 2 for n, w in ocp.final.weights.items()) \
        if ocp.final.mode == "penalty" else 0.0
    x0 = raw.xs[0]
    pen_i = sum(w * (x0[m.state_index(n)] - ocp.initial.values[n]) ** 2 for n, w in ocp.initial.weights.items()) \
        if ocp.initial.mode == "penalty" else 0.0
    return {
        "effort_A2s": effort,
        "energy_J": traj.total_energy_J,
        "duration_s": raw.T,
        "phase_durations_s": [float(v) for v in raw.T_phases],
        "terminal_penalty": float(pen_f),
        "initial_penalty": float(pen_i),
    }
