"""Integrate a DynamicsModel under a control schedule or a feedback law, in a current field.

Two integrators, selectable:
- ``"rk4"``: fixed-step classical Runge-Kutta with ``substeps`` per sample interval. For an
  open-loop schedule the control is evaluated at each stage time (exact for
  piecewise-constant schedules whose switches fall on the grid, fourth order for smooth
  ones); a feedback law is sampled once per interval and held (a digital controller).
- ``"cvodes"``: CasADi's CVODES (BDF, adaptive) per substep with the control held over it;
  tolerances ``rtol``/``atol``; use it as the tight reference.

Electrical energy per power term is integrated as four extra quadrature states, so the
reported energy is independent of the sampled power (tests compare the two).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from models.base import POWER_TERMS, DynamicsModel
from models.currents.base import CurrentField
from models.errors import ModelInputError
from models.trajectory import Trajectory

Method = Literal["rk4", "cvodes"]
FeedbackLaw = Callable[[float, np.ndarray], Sequence[float]]


@dataclass(frozen=True)
class PiecewiseConstant:
    """Open-loop controls: ``values[i]`` applies from ``times_s[i]`` until the next switch."""

    times_s: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        if len(self.times_s) != len(self.values) or not self.times_s:
            raise ModelInputError("control.times_s", len(self.times_s),
                                  f"must match the {len(self.values)} control values (and be non-empty)")
        if any(b <= a for a, b in zip(self.times_s, self.times_s[1:], strict=False)):
            raise ModelInputError("control.times_s", list(self.times_s), "must be strictly increasing")

    def __call__(self, t: float) -> np.ndarray:
        i = int(np.searchsorted(np.asarray(self.times_s), t, side="right")) - 1
        return np.asarray(self.values[max(i, 0)], dtype=float)


@dataclass(frozen=True)
class Sampled:
    """Open-loop controls sampled at times, linearly interpolated (held beyond the ends)."""

    t_s: np.ndarray
    u: np.ndarray  # (N, nu)

    def __call__(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t_s, self.u[:, j]) for j in range(self.u.shape[1])])


OpenLoop = PiecewiseConstant | Sampled | Callable[[float], Sequence[float]]


def constant(values: Sequence[float]) -> PiecewiseConstant:
    """A constant control over the whole run."""
    return PiecewiseConstant((0.0,), (tuple(float(v) for v in values),))


@dataclass
class _Compiled:
    step: ca.Function  # (z, u0, um, u1, p, t, h) -> z_next (one RK4 step)
    zoh: ca.Function  # (z, u, p, t, h) -> z_next (substeps, control held)
    rhs_aug: ca.Function  # (z, u, p, t) -> zdot


def _field_parts(model: DynamicsModel, current: CurrentField | None) -> tuple[ca.Function | None, np.ndarray]:
    if current is None:
        return None, np.zeros(0)
    return current.casadi_function(), np.asarray(current.parameter_vector(), dtype=float).ravel()


def _compile(model: DynamicsModel, current: CurrentField | None, substeps: int) -> _Compiled:
    nx, nu = model.nx, model.nu
    fn, pvec = _field_parts(model, current)
    z = ca.SX.sym("z", nx + len(POWER_TERMS))
    uu = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", pvec.size)
    t = ca.SX.sym("t")
    x = z[:nx]
    v_c = fn(model.current_point(x, current), t, p) if fn is not None else ca.DM.zeros(2, 1)
    zdot = ca.vertcat(model.dynamics(x, uu, v_c), model.power(x, uu, v_c))
    rhs = ca.Function("rhs_aug", [z, uu, p, t], [zdot])
    u0, um, u1, h = ca.SX.sym("u0", nu), ca.SX.sym("um", nu), ca.SX.sym("u1", nu), ca.SX.sym("h")
    k1 = rhs(z, u0, p, t)
    k2 = rhs(z + h / 2 * k1, um, p, t + h / 2)
    k3 = rhs(z + h / 2 * k2, um, p, t + h / 2)
    k4 = rhs(z + h * k3, u1, p, t + h)
    step = ca.Function("rk4", [z, u0, um, u1, p, t, h], [z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    zk, hs = z, h / substeps
    for i in range(substeps):
        zk = step(zk, uu, uu, uu, p, t + i * hs, hs)
    zoh = ca.Function("rk4_zoh", [z, uu, p, t, h], [zk])
    return _Compiled(step=step, zoh=zoh, rhs_aug=rhs)


def simulate(
    model: DynamicsModel,
    x0: Sequence[float],
    control: OpenLoop | FeedbackLaw,
    duration_s: float,
    *,
    current: CurrentField | None = None,
    dt_s: float = 0.1,
    method: Method = "rk4",
    substeps: int = 4,
    t0_s: float = 0.0,
    feedback: bool = False,
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> Trajectory:
    """Simulate ``model`` from ``x0`` for ``duration_s`` and sample every ``dt_s``.

    ``control`` is an open-loop schedule ``u(t)`` or, with ``feedback=True``, a law
    ``u(t, x)`` evaluated once per sample interval on the true state.
    """
    x0a = np.asarray(x0, dtype=float).ravel()
    if x0a.size != model.nx:
        names = ", ".join(s.name for s in model.states)
        raise ModelInputError("x0", x0a.size, f"must have {model.nx} entries ({names})")
    if not np.all(np.isfinite(x0a)):
        raise ModelInputError("x0", x0a.tolist(), "must be finite")
    for name, val in (("duration_s", duration_s), ("dt_s", dt_s)):
        if not np.isfinite(val) or val <= 0:
            raise ModelInputError(name, val, "must be > 0 s")
    if substeps < 1:
        raise ModelInputError("substeps", substeps, "must be >= 1")
    if method not in ("rk4", "cvodes"):
        raise ModelInputError("method", method, "must be 'rk4' or 'cvodes'")
    n = max(1, int(np.ceil(duration_s / dt_s - 1e-9)))
    t = np.round(t0_s + np.minimum(np.arange(n + 1) * dt_s, duration_s), 12)
    comp = _compile(model, current, substeps)
    _, pvec = _field_parts(model, current)
    nz = model.nx + len(POWER_TERMS)
    z = np.zeros((n + 1, nz))
    z[0, : model.nx] = x0a
    us = np.zeros((n + 1, model.nu))
    integ = _cvodes(model, current, rtol, atol) if method == "cvodes" else None

    def u_at(tk: float, xk: np.ndarray) -> np.ndarray:
        val = control(tk, xk) if feedback else control(tk)  # type: ignore[call-arg]
        arr = np.asarray(val, dtype=float).ravel()
        if arr.size != model.nu:
            raise ModelInputError("control", arr.tolist(), f"must have {model.nu} entries")
        return arr

    for k in range(n):
        tk, h = t[k], t[k + 1] - t[k]
        uk = u_at(tk, z[k, : model.nx])
        us[k] = uk
        if method == "rk4" and (feedback or isinstance(control, PiecewiseConstant)):
            z[k + 1] = np.asarray(comp.zoh(z[k], uk, pvec, tk, h)).ravel()
        elif method == "rk4":
            zk, hs = z[k], h / substeps
            for i in range(substeps):
                ts = tk + i * hs
                zk = comp.step(zk, u_at(ts, zk[: model.nx]), u_at(ts + hs / 2, zk[: model.nx]),
                               u_at(ts + hs, zk[: model.nx]), pvec, ts, hs)
            z[k + 1] = np.asarray(zk).ravel()
        else:
            zk, hs = z[k], h / substeps
            for i in range(substeps):
                ts = tk + i * hs
                uu = uk if feedback else u_at(ts + hs / 2, zk[: model.nx])
                zk = integ(x0=zk, p=ca.vertcat(uu, pvec, ts, hs))["xf"]  # type: ignore[misc]
            z[k + 1] = np.asarray(zk).ravel()
        if not np.all(np.isfinite(z[k + 1])):
            raise ModelInputError("simulation", float(t[k + 1]), "state became non-finite at this time (s)")
    us[n] = u_at(t[n], z[n, : model.nx])
    return _assemble(model, current, t, z, us, meta={"method": method, "dt_s": dt_s, "substeps": substeps})


def _cvodes(model: DynamicsModel, current: CurrentField | None, rtol: float, atol: float) -> ca.Function:
    fn, pvec = _field_parts(model, current)
    nz = model.nx + len(POWER_TERMS)
    z = ca.SX.sym("z", nz)
    pp = ca.SX.sym("p", model.nu + pvec.size + 2)
    tau = ca.SX.sym("tau")
    uu, fp, t0, h = pp[: model.nu], pp[model.nu : model.nu + pvec.size], pp[-2], pp[-1]
    x = z[: model.nx]
    tt = t0 + tau * h
    v_c = fn(model.current_point(x, current), tt, fp) if fn is not None else ca.DM.zeros(2, 1)
    zdot = h * ca.vertcat(model.dynamics(x, uu, v_c), model.power(x, uu, v_c))
    dae = {"x": z, "p": pp, "t": tau, "ode": zdot}
    return ca.integrator("sim", "cvodes", dae, 0.0, 1.0,
                         {"reltol": rtol, "abstol": atol, "max_num_steps": 100000})


def _assemble(
    model: DynamicsModel, current: CurrentField | None, t: np.ndarray, z: np.ndarray,
    us: np.ndarray, meta: dict[str, Any] | None = None,
) -> Trajectory:
    nx = model.nx
    x = z[:, :nx]
    fn, pvec = _field_parts(model, current)
    if fn is not None:
        pos = model.current_point(x.T, current)
        vc = np.asarray(fn.map(len(t))(pos, t.reshape(1, -1), np.tile(pvec.reshape(-1, 1), (1, len(t)))))
    else:
        vc = np.zeros((2, len(t)))
    n = len(t)
    pw = np.asarray(model.power.map(n)(x.T, us.T, vc)).T
    out = np.asarray(model.outputs.map(n)(x.T, us.T, vc)).T.reshape(n, -1)
    return Trajectory(
        model_id=model.id, t_s=t, x=x, u=us, power_W=pw, energy_J=z[:, nx:], outputs=out,
        states=model.states, controls=model.controls, output_names=model.output_names,
        meta={**(meta or {}), "current": current.spec() if current is not None else None},
    )


def evaluate_trajectory(
    model: DynamicsModel, t_s: np.ndarray, x: np.ndarray, u: np.ndarray,
    current: CurrentField | None = None, meta: dict[str, Any] | None = None,
) -> Trajectory:
    """A Trajectory from given samples (e.g. an optimizer's solution); energy by trapezoid."""
    t_s = np.asarray(t_s, dtype=float)
    tmp = _assemble(model, current, t_s, np.column_stack([x, np.zeros((len(t_s), 4))]), np.asarray(u), meta)
    e = np.zeros_like(tmp.power_W)
    e[1:] = np.cumsum(0.5 * (tmp.power_W[1:] + tmp.power_W[:-1]) * np.diff(t_s)[:, None], axis=0)
    return Trajectory(**{**tmp.__dict__, "energy_J": e})
