"""Linear time-varying model-predictive control on OSQP that tracks a plan (issue 5).

What it does, per control step at time t with a measured state x_m:

1. Drift (current) estimate: an alpha-beta observer compares the position predicted one
   step ago (the nonlinear model, the forecast current plus the current estimate d) with
   the measured one, low-pass filters the position and integrates the residual into d, an
   unknown constant current (east, north) in m/s added to the forecast everywhere. It
   absorbs a forecast error and, along track, some model error (see :class:`DriftEstimator`).
2. Reference: the plan sampled on the controller's grid (:class:`Reference`), states at the
   grid times and the interval-mean control (the control is held over a step); past the
   plan's end the final state is rolled forward with the hold control in the forecast.
3. Linearisation along the reference: the discrete map F(x, u, t) is RK4 of the nonlinear
   model over one step with ``substeps`` stages and the input held, and A_k = dF/dx,
   B_k = dF/du are its exact Jacobians (CasADi, one SX Function built once and evaluated
   over the horizon with ``.map(N)``). So the discretisation is "linearise the RK4 map",
   which equals RK4 of the variational (linear) system along the nonlinear substeps; it is
   consistent with the prediction used by the observer and needs no matrix exponential in
   the loop. The residual c_k = F(x_ref_k, u_ref_k) - x_ref_{k+1} (plan discretisation, the
   current estimate) is kept as an affine term. Observer and linearisation are one CasADi
   function with packed input and output, JIT-compiled when a C compiler works.
4. A sparse QP in deviation form, dx_k = x_k - x_ref_k and du_k = u_k - u_ref_k, solved in
   variables divided by characteristic magnitudes (:func:`characteristic_scales`; without
   them the near-rest QPs of a rest-to-rest transit took thousands of ADMM iterations,
   with them tens). States and inputs are all variables and the dynamics are equality
   rows (not condensed); input bounds, optional input-rate bounds and state bounds are
   rows; the cost is
   0.5 sum_k |dx_k|_Q^2 + |du_k|_R^2 + |u_k - u_{k-1}|_Rrate^2 + 0.5 |dx_N|_{f Q}^2.
   The OSQP problem is set up ONCE with a fixed sparsity pattern (structural non-zeros of
   the Jacobians, explicit zeros kept); each step only ``update(q=, l=, u=, Ax=)`` values in
   the stable CSC order (P never changes), and ``warm_start`` from the previous solution
   shifted by one step.
5. Status: every solve's OSQP status is checked. A status other than "solved" is returned
   in the step info and the controller falls back to the reference control plus the
   previous step's correction (u_ref_0 + du_prev), clipped to the bounds: the previous
   correction is the best available estimate of what the plan needs, and holding it for
   one step is what a controller with a missed deadline would do. Such steps are counted.

Frames and units: positions in the plan's local frame, x east, y north (m); headings from
east, counter-clockwise (rad), heading errors wrapped to [-pi, pi]; times in s; currents
(east, north) in m/s.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from models.base import DynamicsModel
from models.currents.base import CurrentField
from models.errors import ModelInputError
from optimizer.control.qp import LTVQP, OSQPSettings

GAUSS_NODES = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
GAUSS_WEIGHTS = np.array([5.0, 8.0, 5.0]) / 9.0


def wrap_angle(a: Any) -> Any:
    """Angle(s) in rad wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


# Settings


@dataclass(frozen=True)
class MPCSettings:
    """Tracking-MPC settings. Weights are given per signal name; names not given take the
    role-based defaults of :func:`default_state_weights` / :func:`default_input_weights`."""

    horizon: int = 30
    """Number of steps N in the prediction horizon."""
    dt_s: float = 1.0
    """Control step in s: the input is held over a step (zero-order hold)."""
    substeps: int = 4
    """RK4 stages per step in the discrete map F (the mUV propeller pole is near -8 1/s at
    full speed: 4 substeps of 0.25 s keep h*lambda inside RK4's stability region)."""
    Q: Mapping[str, float] = field(default_factory=dict)
    """State-error weights by state name (1/unit^2), e.g. {"x": 1.0, "y": 1.0}."""
    R: Mapping[str, float] = field(default_factory=dict)
    """Weights on the input deviation from the plan's input by control name (1/unit^2)."""
    R_rate: Mapping[str, float] = field(default_factory=dict)
    """Weights on the input change per step u_k - u_{k-1} by control name (1/unit^2)."""
    terminal_factor: float = 10.0
    """Terminal weight Q_N = terminal_factor * Q."""
    u_lb: Mapping[str, float] | None = None
    """Lower input bounds by control name; None (or names missing) take the OCP's/model's."""
    u_ub: Mapping[str, float] | None = None
    """Upper input bounds by control name; None (or names missing) take the OCP's/model's."""
    du_max_per_s: Mapping[str, float] | None = None
    """Input-rate bounds |u_k - u_{k-1}| <= du_max * dt_s by control name (unit/s); None or
    missing names: no rate bound (no constraint rows)."""
    x_lb: Mapping[str, float] | None = None
    """Lower state bounds by state name (hard rows for steps 1..N); None: the OCP's finite ones."""
    x_ub: Mapping[str, float] | None = None
    """Upper state bounds by state name (hard rows for steps 1..N); None: the OCP's finite ones."""
    osqp: OSQPSettings = field(default_factory=OSQPSettings)
    """OSQP options."""
    drift_gain: float = 0.1
    """Observer gain beta of the current (drift) estimate: d += beta * residual / dt_s per
    step (0 disables the estimate)."""
    position_filter_gain: float = 0.5
    """Observer gain alpha of the filtered position (1 = use the measured position as is)."""
    max_drift_m_s: float = 0.5
    """Bound on the magnitude of the current estimate (m/s)."""
    accept_inaccurate: bool = False
    """Also use OSQP's 'solved_inaccurate' solutions (default: only 'solved' is used)."""
    hold_control: Mapping[str, float] | None = None
    """Reference control after the plan's end, by control name; default zeros clipped into
    the bounds. The reference beyond the end is the final state rolled forward with this
    control in the forecast current (for a rest-to-rest plan: drifting with the forecast),
    so the last horizon of the plan is consistent and the controller does not fight it."""
    state_scales: Mapping[str, float] = field(default_factory=dict)
    """Scales (unit) the QP's state deviations are divided by, by state name; missing names
    take :func:`characteristic_scales` (see :meth:`LTVQP._set_scaling` for why)."""
    input_scales: Mapping[str, float] = field(default_factory=dict)
    """Scales of the input deviations by control name; missing names: a quarter of the
    bound range (1 when unbounded)."""
    jit: bool = True
    """Compile the per-step CasADi function (observer + linearisation over the horizon) to C
    with the system compiler, about a second once per controller; without a working
    compiler it falls back to CasADi's virtual machine (several times slower)."""

    def validate(self) -> MPCSettings:
        """Check the numbers; returns self so calls chain."""
        if int(self.horizon) != self.horizon or not 1 <= self.horizon <= 500:
            raise ModelInputError("mpc.horizon", self.horizon, "must be an integer in [1, 500]")
        if not (np.isfinite(self.dt_s) and self.dt_s > 0):
            raise ModelInputError("mpc.dt_s", self.dt_s, "must be > 0 s")
        if int(self.substeps) != self.substeps or not 1 <= self.substeps <= 100:
            raise ModelInputError("mpc.substeps", self.substeps, "must be an integer in [1, 100]")
        for name in ("Q", "R", "R_rate"):
            for k, v in getattr(self, name).items():
                if not (np.isfinite(v) and v >= 0):
                    raise ModelInputError(f"mpc.{name}.{k}", v, "must be finite and >= 0")
        if not (np.isfinite(self.terminal_factor) and self.terminal_factor >= 0):
            raise ModelInputError("mpc.terminal_factor", self.terminal_factor, "must be finite and >= 0")
        for k, v in (self.du_max_per_s or {}).items():
            if not v > 0:
                raise ModelInputError(f"mpc.du_max_per_s.{k}", v, "must be > 0 (unit/s)")
        if not (np.isfinite(self.drift_gain) and 0 <= self.drift_gain <= 1):
            raise ModelInputError("mpc.drift_gain", self.drift_gain, "must be in [0, 1]")
        if not (np.isfinite(self.position_filter_gain) and 0 < self.position_filter_gain <= 1):
            raise ModelInputError("mpc.position_filter_gain", self.position_filter_gain, "must be in (0, 1]")
        if not (np.isfinite(self.max_drift_m_s) and self.max_drift_m_s >= 0):
            raise ModelInputError("mpc.max_drift_m_s", self.max_drift_m_s, "must be >= 0 m/s")
        self.osqp.validate("mpc.osqp")
        return self


def default_state_weights(model: DynamicsModel) -> np.ndarray:
    """Role-based state weights: position 1 /m^2, heading 10 /rad^2, surge 10 /(m/s)^2,
    every other state 0 (propeller speeds, rates: left to the dynamics; weighting them
    fights the position objective for nothing)."""
    q = np.zeros(model.nx)
    for i in model.position_index or ():
        if i is not None:
            q[i] = 1.0
    if model.heading_index is not None:
        q[model.heading_index] = 10.0
    if model.surge_index is not None:
        q[model.surge_index] = 10.0
    return q


def default_input_weights(u_lb: np.ndarray, u_ub: np.ndarray, fraction: float) -> np.ndarray:
    """Input weights 1 / (fraction * range)^2 per control (1 for an unbounded control)."""
    rng = np.where(np.isfinite(u_ub - u_lb), u_ub - u_lb, np.nan)
    return np.where(np.isfinite(rng) & (rng > 0), 1.0 / (fraction * np.nan_to_num(rng, nan=1.0)) ** 2, 1.0)


def _named_vector(model_signals: Sequence[Any], given: Mapping[str, float] | None, default: np.ndarray,
                  where: str) -> np.ndarray:
    out = np.array(default, dtype=float, copy=True)
    names = {s.name: i for i, s in enumerate(model_signals)} | {s.key: i for i, s in enumerate(model_signals)}
    for k, v in (given or {}).items():
        if k not in names:
            known = ", ".join(s.name for s in model_signals)
            raise ModelInputError(f"{where}.{k}", v, f"is not a signal; known: {known}")
        out[names[k]] = float(v)
    return out


# ---------------------------------------------------------------------------------------
# The discrete model and its Jacobians


def compile_function(fn: ca.Function, jit: bool) -> tuple[ca.Function, bool]:
    """``fn`` compiled to C by CasADi's JIT (the system C compiler through the 'shell'
    plugin), or ``fn`` itself when ``jit`` is False or no compiler works. Returns the
    function and whether it is compiled. Compiling a controller's step function takes about
    a second once; it then runs several times faster than CasADi's virtual machine."""
    if not jit:
        return fn, False
    tmp = os.path.join(tempfile.gettempdir(), "")
    try:
        ins = fn.mx_in()
        out = ca.Function(fn.name() + "_jit", ins, fn.call(ins), fn.name_in(), fn.name_out(),
                          {"jit": True, "compiler": "shell", "jit_cleanup": True,
                           "jit_name": f"tidepath_{fn.name()}",
                           "jit_options": {"flags": ["-O2", "-w"], "verbose": False, "directory": tmp}})
        out.call([np.zeros(fn.size_in(i)) for i in range(fn.n_in())])  # compiles now, fails here if it cannot
    except RuntimeError:
        return fn, False
    return out, True


class DiscreteModel:
    """x_{k+1} = F(x_k, u_k, t_k; d): RK4 of ``model`` over ``dt_s`` with ``substeps`` stages,
    the input held, the current = forecast(position, t) + d (d constant, (east, north) m/s).

    ``lin_fn`` gives F, dF/dx and dF/du at one point, the Jacobians as their structural
    non-zeros (``A_rows``/``A_cols`` give the pattern) so a QP can fill a fixed sparsity
    pattern; ``linearise_many`` maps it over N points in one call.
    """

    def __init__(self, model: DynamicsModel, dt_s: float, substeps: int = 4,
                 current: CurrentField | None = None) -> None:
        self.model, self.dt_s, self.substeps, self.current = model, float(dt_s), int(substeps), current
        nx, nu = model.nx, model.nu
        pvec = np.asarray(current.parameter_vector(), dtype=float).ravel() if current is not None else np.zeros(0)
        self.p = pvec
        x, u, t = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("t")
        p, d = ca.SX.sym("p", pvec.size), ca.SX.sym("d", 2)
        cfn = current.casadi_function() if current is not None else None

        def rhs(xx: Any, tt: Any) -> Any:
            vc = d + (cfn(model.current_point(xx, current), tt, p) if cfn is not None else 0)
            return model.dynamics(xx, u, vc)

        h = self.dt_s / self.substeps
        xk = x
        for i in range(self.substeps):
            ti = t + i * h
            k1 = rhs(xk, ti)
            k2 = rhs(xk + h / 2 * k1, ti + h / 2)
            k3 = rhs(xk + h / 2 * k2, ti + h / 2)
            k4 = rhs(xk + h * k3, ti + h)
            xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        A, B = ca.jacobian(xk, x), ca.jacobian(xk, u)
        self.A_rows, self.A_cols = (np.asarray(v, dtype=int) for v in A.sparsity().get_triplet())
        self.B_rows, self.B_cols = (np.asarray(v, dtype=int) for v in B.sparsity().get_triplet())
        a_nz = ca.vertcat(*A.nonzeros()) if A.nnz() else ca.SX(0, 1)
        b_nz = ca.vertcat(*B.nonzeros()) if B.nnz() else ca.SX(0, 1)
        self.step_fn = ca.Function("F", [x, u, t, p, d], [xk], ["x", "u", "t", "p", "d"], ["x_next"])
        self.lin_fn = ca.Function("F_lin", [x, u, t, p, d], [xk, a_nz, b_nz],
                                  ["x", "u", "t", "p", "d"], ["x_next", "A_nz", "B_nz"])
        xdot = model.dynamics(x, u, d + (cfn(model.current_point(x, current), t, p) if cfn is not None else 0))
        self.continuous_jac_fn = ca.Function("f_jac", [x, u, t, p, d],
                                             [xdot, ca.jacobian(xdot, x), ca.jacobian(xdot, u)])
        self._maps: dict[int, ca.Function] = {}

    @property
    def nnz_A(self) -> int:
        return int(self.A_rows.size)

    @property
    def nnz_B(self) -> int:
        return int(self.B_rows.size)

    def mapped(self, n: int) -> ca.Function:
        """``lin_fn`` mapped over n points (p and d shared)."""
        fn = self._maps.get(n)
        if fn is None:
            fn = self.lin_fn.map(f"F_lin_map{n}", "serial", n, [3, 4], [])
            self._maps[n] = fn
        return fn

    def step(self, x: np.ndarray, u: np.ndarray, t_s: float, drift_m_s: np.ndarray | None = None) -> np.ndarray:
        """One step of the nonlinear discrete map (the prediction)."""
        d = np.zeros(2) if drift_m_s is None else drift_m_s
        return np.asarray(self.step_fn(x, u, t_s, self.p, d)).ravel()

    def linearise(self, x: np.ndarray, u: np.ndarray, t_s: float,
                  drift_m_s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F, A, B) at one point, A and B dense (for tests and diagnostics)."""
        d = np.zeros(2) if drift_m_s is None else drift_m_s
        f, a, b = self.lin_fn(x, u, t_s, self.p, d)
        return np.asarray(f).ravel(), self.dense_A(np.asarray(a).ravel()), self.dense_B(np.asarray(b).ravel())

    def dense_A(self, a_nz: np.ndarray) -> np.ndarray:
        A = np.zeros((self.model.nx, self.model.nx))
        A[self.A_rows, self.A_cols] = a_nz
        return A

    def dense_B(self, b_nz: np.ndarray) -> np.ndarray:
        B = np.zeros((self.model.nx, self.model.nu))
        B[self.B_rows, self.B_cols] = b_nz
        return B

    def continuous_jacobians(self, x: np.ndarray, u: np.ndarray, t_s: float = 0.0,
                             drift_m_s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(xdot, df/dx, df/du) of the continuous model with the same current (dense)."""
        d = np.zeros(2) if drift_m_s is None else drift_m_s
        f, a, b = self.continuous_jac_fn(x, u, t_s, self.p, d)
        return np.asarray(f).ravel(), np.asarray(a), np.asarray(b)

    def linearise_many(self, X: np.ndarray, U: np.ndarray, T: np.ndarray,
                       drift_m_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """F (N, nx), A non-zeros (N, nnz_A), B non-zeros (N, nnz_B) at N points, one call."""
        n = X.shape[0]
        f, a, b = self.mapped(n)(X.T, U.T, T.reshape(1, n), self.p, drift_m_s)
        return np.asarray(f).T, np.asarray(a).T, np.asarray(b).T

    def rollout(self, x0: np.ndarray, u: np.ndarray, t0_s: float, steps: int,
                drift_m_s: np.ndarray | None = None) -> np.ndarray:
        """States (steps+1, nx) from x0 with the input u held, one step per dt_s."""
        out = np.empty((steps + 1, self.model.nx))
        out[0] = x0
        for k in range(steps):
            out[k + 1] = self.step(out[k], u, t0_s + k * self.dt_s, drift_m_s)
        return out


def characteristic_scales(discrete: DiscreteModel, u_lb: np.ndarray, u_ub: np.ndarray,
                          duration_s: float = 60.0) -> tuple[np.ndarray, np.ndarray]:
    """(state scales, input scales) from the model alone: half the largest magnitude each
    state reaches in an open-loop run of ``duration_s`` from rest at half the upper input
    bounds (at least 1e-3), positions 1 m, heading 0.1 rad; inputs a quarter of their
    bound range (1 when unbounded)."""
    m = discrete.model
    u_half = np.where(np.isfinite(u_ub), 0.5 * np.asarray(u_ub, float), 1.0)
    x = np.zeros(m.nx)
    peak = np.zeros(m.nx)
    for k in range(int(math.ceil(duration_s / discrete.dt_s))):
        x = discrete.step(x, u_half, k * discrete.dt_s)
        if not np.all(np.isfinite(x)):
            break
        peak = np.maximum(peak, np.abs(x))
    sx = np.maximum(0.5 * peak, 1e-3)
    for i in m.position_index or ():
        if i is not None:
            sx[i] = 1.0
    if m.heading_index is not None:
        sx[m.heading_index] = 0.1
    rng = np.asarray(u_ub, float) - np.asarray(u_lb, float)
    su = np.where(np.isfinite(rng) & (rng > 0), 0.25 * np.nan_to_num(rng, posinf=1.0), 1.0)
    return sx, su


# ---------------------------------------------------------------------------------------
# Drift estimate


class DriftEstimator:
    """Alpha-beta observer of the position and of an unknown constant current d.

    Each step: predict the position with the nonlinear discrete map from the previous
    estimate and input (forecast + d), take the residual r = p_measured - p_predicted, then
    p_hat = p_pred + alpha r and d += beta r / dt (|d| clipped to ``max_drift_m_s``). With
    alpha = 1 it is a first-order low-pass (gain beta) of the raw one-step drift; alpha < 1
    filters position noise before it reaches d and the controller. A step that does not
    follow the previous one by dt_s (the first one, a restart) skips the update and keeps d.

    The update is written once in CasADi (:meth:`expressions`) so a controller can fuse it
    into its per-step function; :meth:`correct` is the stand-alone numeric path.
    """

    def __init__(self, discrete: DiscreteModel, drift_gain: float, position_gain: float,
                 max_drift_m_s: float, initial_drift_m_s: Sequence[float] | None = None) -> None:
        pi = discrete.model.position_index
        if pi is None or any(i is None for i in pi):
            raise ModelInputError("DriftEstimator.model", discrete.model.id, "needs a model with an (x, y) position")
        self.discrete = discrete
        self.pos = np.array(pi, dtype=int)
        self.beta, self.alpha, self.max = float(drift_gain), float(position_gain), float(max_drift_m_s)
        self.drift_m_s = np.zeros(2) if initial_drift_m_s is None else np.asarray(initial_drift_m_s, float).copy()
        self._prev: tuple[float, np.ndarray, np.ndarray] | None = None
        nx, nu = discrete.model.nx, discrete.model.nu
        syms = [ca.SX.sym("x_meas", nx), ca.SX.sym("x_prev", nx), ca.SX.sym("u_prev", nu), ca.SX.sym("t_prev"),
                ca.SX.sym("p", discrete.p.size), ca.SX.sym("d_prev", 2), ca.SX.sym("on")]
        self.fn = ca.Function("drift_observer", syms, list(self.expressions(*syms)),
                              ["x_meas", "x_prev", "u_prev", "t_prev", "p", "d_prev", "on"], ["x_hat", "d"])

    def expressions(self, xm: Any, xprev: Any, uprev: Any, tprev: Any, p: Any, dprev: Any, on: Any) -> tuple[Any, Any]:
        """(x_hat, d) as CasADi expressions; ``on`` = 0 returns (x_meas, d_prev)."""
        xp = self.discrete.step_fn(xprev, uprev, tprev, p, dprev)
        ix, iy = int(self.pos[0]), int(self.pos[1])
        r = ca.vertcat(xm[ix] - xp[ix], xm[iy] - xp[iy])
        p_hat = ca.vertcat(xp[ix], xp[iy]) + self.alpha * r
        dn = dprev + self.beta * r / self.discrete.dt_s
        norm = ca.sqrt(dn[0] ** 2 + dn[1] ** 2 + 1e-30)
        dn = dn * ca.fmin(1.0, self.max / norm)
        parts = [xm[i] for i in range(xm.size1())]
        parts[ix] = xm[ix] + on * (p_hat[0] - xm[ix])
        parts[iy] = xm[iy] + on * (p_hat[1] - xm[iy])
        return ca.vertcat(*parts), dprev + on * (dn - dprev)

    def inputs(self, t_s: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(x_prev, u_prev, t_prev, on) for an update at t_s."""
        nx, nu = self.discrete.model.nx, self.discrete.model.nu
        if self._prev is None:
            return np.zeros(nx), np.zeros(nu), 0.0, 0.0
        t_prev, x_prev, u_prev = self._prev
        dt = self.discrete.dt_s
        on = 1.0 if abs((t_s - t_prev) - dt) <= 1e-6 * max(1.0, dt) else 0.0
        return x_prev, u_prev, t_prev, on

    def correct(self, t_s: float, x_measured: np.ndarray) -> np.ndarray:
        """The state estimate at t_s (the measurement with the filtered position); updates d."""
        xm = np.asarray(x_measured, dtype=float)
        x_prev, u_prev, t_prev, on = self.inputs(t_s)
        if on == 0.0:
            return xm.copy()
        x_hat, d = self.fn(xm, x_prev, u_prev, t_prev, self.discrete.p, self.drift_m_s, on)
        self.drift_m_s = np.asarray(d).ravel()
        return np.asarray(x_hat).ravel()

    def record(self, t_s: float, x_hat: np.ndarray, u: np.ndarray) -> None:
        """Remember the estimate and the input applied from t_s (for the next prediction)."""
        self._prev = (float(t_s), np.array(x_hat, dtype=float), np.array(u, dtype=float))


# ---------------------------------------------------------------------------------------
# The reference


@dataclass(frozen=True, eq=False)
class Reference:
    """A plan sampled on the controller grid t_i = t0_s + i dt_s, i = 0..M.

    ``x[i]`` is the plan's state at t_i; ``u[i]`` the plan's mean control over [t_i, t_i+dt]
    (3-point Gauss-Legendre), the input a zero-order hold should apply. After the plan's end
    ``t_end_s`` the final state is held with ``hold_control``.
    """

    t0_s: float
    dt_s: float
    t_end_s: float
    x: np.ndarray  # (M+1, nx)
    u: np.ndarray  # (M+1, nu)

    @classmethod
    def from_functions(cls, t0_s: float, t_end_s: float, dt_s: float, horizon: int, state_at: Any,
                       control_at: Any, hold_control: np.ndarray) -> Reference:
        """Tabulate ``state_at(t) -> (n, nx)`` and ``control_at(t) -> (n, nu)`` (vectorised)."""
        M = int(math.ceil((t_end_s - t0_s) / dt_s - 1e-9)) + horizon + 2
        t = t0_s + dt_s * np.arange(M + 1)
        x = state_at(np.minimum(t, t_end_s))
        tg = t[:, None] + dt_s * (0.5 + 0.5 * GAUSS_NODES)[None, :]
        ug = control_at(np.minimum(tg.ravel(), t_end_s)).reshape(M + 1, 3, -1)
        ug[tg > t_end_s + 1e-9] = hold_control
        u = np.einsum("g,igj->ij", GAUSS_WEIGHTS / 2.0, ug)
        return cls(float(t0_s), float(dt_s), float(t_end_s), np.asarray(x, float), u)

    @classmethod
    def from_plan(cls, plan: Any, dt_s: float, horizon: int, hold_control: np.ndarray) -> Reference:
        """From a PlanResult: its collocation polynomials when it has them (exact between
        samples), else linear interpolation of its sampled trajectory."""
        tr = plan.trajectory
        if tr is None:
            raise ModelInputError("plan.trajectory", None, "is missing: the plan has no trajectory to track")
        warm = getattr(plan, "warm", None)
        if hasattr(warm, "state_at") and hasattr(warm, "control_at"):
            t0, t_end = float(warm.t0), float(warm.t0 + warm.T)
            return cls.from_functions(t0, t_end, dt_s, horizon, warm.state_at, warm.control_at, hold_control)
        return cls.from_samples(tr.t_s, tr.x, tr.u, dt_s, horizon, hold_control)

    @classmethod
    def from_samples(cls, t_s: np.ndarray, x: np.ndarray, u: np.ndarray, dt_s: float, horizon: int,
                     hold_control: np.ndarray) -> Reference:
        """From samples (t_s strictly increasing after removing repeats), linear interpolation."""
        t_s = np.asarray(t_s, float)
        tu, iu = np.unique(t_s, return_index=True)
        xs, us = np.asarray(x, float)[iu], np.asarray(u, float)[iu]

        def interp(arr: np.ndarray) -> Any:
            return lambda tt: np.column_stack([np.interp(tt, tu, arr[:, j]) for j in range(arr.shape[1])])

        return cls.from_functions(float(tu[0]), float(tu[-1]), dt_s, horizon, interp(xs), interp(us), hold_control)

    def window(self, t_s: float, horizon: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X (N+1, nx), U (N, nu), T (N,)) for the horizon starting at t_s; between grid
        times the table is blended linearly, beyond it the last row is held."""
        s = (t_s - self.t0_s) / self.dt_s
        i = int(math.floor(s + 1e-9))
        a = min(max(s - i, 0.0), 1.0) if i >= 0 else 0.0
        i = max(i, 0)
        M = self.x.shape[0] - 1
        need = i + horizon + 2
        if need > M + 1:
            pad = need - (M + 1)
            xt = np.vstack([self.x, np.repeat(self.x[-1:], pad, axis=0)])
            ut = np.vstack([self.u, np.repeat(self.u[-1:], pad, axis=0)])
        else:
            xt, ut = self.x, self.u
        X = xt[i:i + horizon + 1]
        U = ut[i:i + horizon]
        if a > 1e-12:
            X = (1.0 - a) * X + a * xt[i + 1:i + horizon + 2]
            U = (1.0 - a) * U + a * ut[i + 1:i + horizon + 1]
        T = t_s + self.dt_s * np.arange(horizon)
        return X, U, T

    def state_at(self, t_s: float) -> np.ndarray:
        """The reference state at t_s (grid blend; held after the end)."""
        return self.window(t_s, 1)[0][0]


# ---------------------------------------------------------------------------------------
# The controller


@dataclass(frozen=True)
class MPCStepInfo:
    """What one control step did and cost."""

    t_s: float
    status: str
    """OSQP status name ('solved', 'max_iter_reached', ...)."""
    iterations: int
    solve_time_s: float
    """OSQP's own solve time."""
    step_time_s: float
    """Wall time of the whole step: estimate, reference, linearisation, updates, solve."""
    fallback: bool
    """True when the QP result was not used (reference control + previous correction)."""
    objective: float
    drift_m_s: tuple[float, float]
    """The current (drift) estimate after this step, (east, north)."""


class LTVMPC:
    """Linear time-varying MPC tracking a plan for ``model`` (see the module docstring).

    Build once per model and settings (the CasADi functions and the OSQP problem are made
    here, OSQP ``setup`` exactly once); ``set_plan`` to give it a plan (again after a
    re-plan); ``step`` every dt_s with the measured state.
    """

    def __init__(self, model: DynamicsModel, settings: MPCSettings | None = None, *,
                 current: CurrentField | None = None,
                 bounds: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None) -> None:
        s = (settings or MPCSettings()).validate()
        self.model, self.settings, self.current = model, s, current
        x_lb, x_ub, u_lb, u_ub = bounds if bounds is not None else (
            np.array(model.x_lb, float), np.array(model.x_ub, float),
            np.array(model.u_lb, float), np.array(model.u_ub, float))
        self.u_lb = _named_vector(model.controls, s.u_lb, u_lb, "mpc.u_lb")
        self.u_ub = _named_vector(model.controls, s.u_ub, u_ub, "mpc.u_ub")
        if np.any(self.u_lb > self.u_ub):
            raise ModelInputError("mpc.u_lb", self.u_lb.tolist(), f"must be <= u_ub {self.u_ub.tolist()}")
        self.x_lb = _named_vector(model.states, s.x_lb, x_lb, "mpc.x_lb")
        self.x_ub = _named_vector(model.states, s.x_ub, x_ub, "mpc.x_ub")
        self.Q = _named_vector(model.states, s.Q, default_state_weights(model), "mpc.Q")
        self.R = _named_vector(model.controls, s.R, default_input_weights(self.u_lb, self.u_ub, 1.0), "mpc.R")
        self.R_rate = _named_vector(model.controls, s.R_rate,
                                    default_input_weights(self.u_lb, self.u_ub, 1.0), "mpc.R_rate")
        du = None
        if s.du_max_per_s:
            du = _named_vector(model.controls, s.du_max_per_s, np.full(model.nu, np.inf), "mpc.du_max_per_s") * s.dt_s
        self.discrete = DiscreteModel(model, s.dt_s, s.substeps, current)
        sx, su = characteristic_scales(self.discrete, self.u_lb, self.u_ub)
        self.state_scale = _named_vector(model.states, s.state_scales, sx, "mpc.state_scales")
        self.input_scale = _named_vector(model.controls, s.input_scales, su, "mpc.input_scales")
        self.qp = LTVQP(model.nx, model.nu, s.horizon, Q=self.Q, Qf=s.terminal_factor * self.Q, R=self.R,
                        R_rate=self.R_rate, A_pattern=(self.discrete.A_rows, self.discrete.A_cols),
                        B_pattern=(self.discrete.B_rows, self.discrete.B_cols), u_lb=self.u_lb, u_ub=self.u_ub,
                        du_max=du, x_lb=self.x_lb, x_ub=self.x_ub, settings=s.osqp,
                        state_scale=self.state_scale, input_scale=self.input_scale,
                        accept_inaccurate=s.accept_inaccurate)
        self.estimator: DriftEstimator | None = None
        if s.drift_gain > 0 and model.position_index is not None and None not in model.position_index:
            self.estimator = DriftEstimator(self.discrete, s.drift_gain, s.position_filter_gain, s.max_drift_m_s)
        self._fused, self.compiled = compile_function(self._fused_function(), s.jit)
        hold = _named_vector(model.controls, s.hold_control, np.zeros(model.nu), "mpc.hold_control")
        self.hold_control = np.clip(hold, self.u_lb, self.u_ub)
        self.reference: Reference | None = None
        self._u_prev: np.ndarray | None = None
        self._correction = np.zeros(model.nu)
        self._drift_fixed = np.zeros(2)
        self.history: list[MPCStepInfo] = []

    @classmethod
    def from_ocp(cls, ocp: Any, settings: MPCSettings | None = None) -> LTVMPC:
        """A controller for an OCP's model, forecast current and (tightened) bounds."""
        return cls(ocp.model, settings, current=ocp.current, bounds=ocp.bounds())

    def _fused_function(self) -> ca.Function:
        """One CasADi function per step: the drift observer, then F, A, B over the horizon
        at the new estimate. Inputs and outputs are packed into one vector each (see
        ``_pack``/``_unpack``): each numpy <-> DM conversion costs ~20 us, which mattered."""
        m, N, dm = self.model, self.settings.horizon, self.discrete
        sizes = [m.nx * N, m.nu * N, N, dm.p.size, m.nx, m.nx, m.nu, 1, 2, 1]
        z = ca.MX.sym("z", sum(sizes))
        parts, k = [], 0
        for n in sizes:
            parts.append(z[k:k + n])
            k += n
        Xv, Uv, Tv, p, xm, xprev, uprev, tprev, dprev, on = parts
        X, U, T = ca.reshape(Xv, m.nx, N), ca.reshape(Uv, m.nu, N), ca.reshape(Tv, 1, N)
        if self.estimator is not None:
            xhat, d = self.estimator.fn(xm, xprev, uprev, tprev, p, dprev, on)
        else:
            xhat, d = xm, dprev
        F, a, b = dm.mapped(N)(X, U, T, p, d)
        out = ca.vertcat(ca.vec(F), ca.vec(a), ca.vec(b), xhat, d)
        return ca.Function("mpc_step", [z], [out], ["packed_in"], ["packed_out"])

    def _unpack(self, out: np.ndarray) -> tuple[np.ndarray, ...]:
        m, N, dm = self.model, self.settings.horizon, self.discrete
        k = 0
        res = []
        for rows, cols in ((N, m.nx), (N, dm.nnz_A), (N, dm.nnz_B), (1, m.nx), (1, 2)):
            res.append(out[k:k + rows * cols].reshape(rows, cols))
            k += rows * cols
        F, a, b, xh, d = res
        return F, a, b, xh[0], d[0]

    # -- plan ------------------------------------------------------------------------
    def set_plan(self, plan: Any) -> Reference:
        """Track ``plan`` (a PlanResult or a Reference) from now on. The current estimate and
        the last input are kept (a re-plan does not change the water). A PlanResult's
        reference is extended past its end by rolling the final state forward with the hold
        control in the forecast current (see ``MPCSettings.hold_control``)."""
        if isinstance(plan, Reference):
            ref = plan
        else:
            ref = Reference.from_plan(plan, self.settings.dt_s, self.settings.horizon, self.hold_control)
            ref = self._extend(ref)
        self.reference = ref
        return ref

    def _extend(self, ref: Reference) -> Reference:
        i_end = int(math.floor((ref.t_end_s - ref.t0_s) / ref.dt_s + 1e-9))
        x = ref.x.copy()
        for i in range(i_end, x.shape[0] - 1):
            x[i + 1] = self.discrete.step(x[i], ref.u[i], ref.t0_s + i * ref.dt_s)
        return Reference(ref.t0_s, ref.dt_s, ref.t_end_s, x, ref.u)

    @property
    def drift_m_s(self) -> np.ndarray:
        """The current (drift) estimate (east, north) in m/s (zeros without an estimator)."""
        return self.estimator.drift_m_s.copy() if self.estimator is not None else self._drift_fixed.copy()

    @property
    def last_input(self) -> np.ndarray | None:
        """The input the last step returned (None before the first step)."""
        return None if self._u_prev is None else self._u_prev.copy()

    def set_drift(self, drift_m_s: Sequence[float]) -> None:
        """Seed the current estimate (e.g. from another controller at a hand-over)."""
        d = np.asarray(drift_m_s, dtype=float).ravel()
        if self.estimator is not None:
            self.estimator.drift_m_s = d.copy()
        else:
            self._drift_fixed = d.copy()

    # -- control step ----------------------------------------------------------------------
    def step(self, t_s: float, x_measured: Sequence[float]) -> tuple[np.ndarray, MPCStepInfo]:
        """The input to apply from t_s to t_s + dt_s, and what the step did."""
        t_start = time.perf_counter()
        ref = self.reference
        if ref is None:
            raise ModelInputError("LTVMPC.reference", None, "is not set: call set_plan(plan) before step()")
        xm = np.asarray(x_measured, dtype=float).ravel()
        if xm.size != self.model.nx or not np.all(np.isfinite(xm)):
            raise ModelInputError("x_measured", xm.tolist(), f"must be {self.model.nx} finite numbers")
        est, N = self.estimator, self.settings.horizon
        X, U, T = ref.window(t_s, N)
        if est is not None:
            x_prev, u_prev, t_prev, on = est.inputs(t_s)
            d_prev = est.drift_m_s
        else:
            x_prev, u_prev, t_prev, on = np.zeros(self.model.nx), np.zeros(self.model.nu), 0.0, 0.0
            d_prev = self._drift_fixed
        packed = np.concatenate([X[:-1].ravel(), U.ravel(), T, self.discrete.p, xm, x_prev, u_prev,
                                 [t_prev], d_prev, [on]])
        F, a, b, x_hat, d = self._unpack(np.asarray(self._fused(packed)).ravel())
        d = d.copy()
        if est is not None:
            est.drift_m_s = d
        c = F - X[1:]
        dx0 = x_hat - X[0]
        hi = self.model.heading_index
        if hi is not None:
            dx0[hi] = wrap_angle(dx0[hi])
        sol = self.qp.solve(dx0, a, b, c, X, U, self._u_prev)
        if sol.usable:
            self._correction = sol.du[0].copy()
        u = np.clip(U[0] + self._correction, self.u_lb, self.u_ub)
        if est is not None:
            est.record(t_s, x_hat, u)
        self._u_prev = u
        info = MPCStepInfo(t_s=float(t_s), status=sol.status, iterations=sol.iterations,
                           solve_time_s=sol.solve_time_s, step_time_s=time.perf_counter() - t_start,
                           fallback=not sol.usable, objective=sol.objective,
                           drift_m_s=(float(d[0]), float(d[1])))
        self.history.append(info)
        return u, info

    def problem_size(self) -> dict[str, int]:
        """Variables, constraint rows and constraint non-zeros of the QP."""
        return {"variables": self.qp.n, "constraints": self.qp.m, "nnz_A": self.qp.nnz,
                "nnz_P": int(self.qp._P.nnz)}


def step_statistics(infos: Sequence[MPCStepInfo]) -> dict[str, Any]:
    """Median/p99 step latency (incl. linearisation), OSQP iterations and statuses (JSON-ready)."""
    if not infos:
        return {"steps": 0}
    lat = np.array([i.step_time_s for i in infos])
    it = np.array([i.iterations for i in infos])
    sol = np.array([i.solve_time_s for i in infos])
    statuses: dict[str, int] = {}
    for i in infos:
        statuses[i.status] = statuses.get(i.status, 0) + 1
    return {"steps": len(infos), "step_latency_median_s": float(np.median(lat)),
            "step_latency_p99_s": float(np.percentile(lat, 99)), "step_latency_max_s": float(lat.max()),
            "osqp_solve_median_s": float(np.median(sol)), "osqp_iterations_median": float(np.median(it)),
            "osqp_iterations_max": int(it.max()), "fallback_steps": int(sum(i.fallback for i in infos)),
            "statuses": statuses}
