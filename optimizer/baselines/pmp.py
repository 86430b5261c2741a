"""Pontryagin pieces shared by the indirect baselines (sweep, BVP), built from an OCP.

For an :class:`~optimizer.problem.OCP` with fixed duration, this module builds, in CasADi
SX with exact derivatives:

- the dynamics with the current substituted, ``f(x, u, t) = model.dynamics(x, u, v_c(pos(x), t))``;
- the running cost ``l(x, u, t) = w_effort * sum_{i in effort} u_i^2 + w_energy * P_total(x, u, v_c)
  + w_time`` (J/s when the objective is energy; the time weight adds a constant);
- the Hamiltonian ``H = l + lam^T f`` and its partial derivatives ``dH/dx``, ``dH/du``;
- the boundary costs of penalty boundaries, ``phi(x) = sum_i w_i (x_i - xref_i)^2``, and
  their gradients (the transversality conditions ``lam(tf) = dphi_f/dx``,
  ``lam(t0) = -dphi_0/dx``);
- when it exists, the closed-form control of the stationarity condition ``dH/du = 0``.

The closed form. If ``f`` is affine in ``u`` (``f = f0(x, t) + B(x, t) u``) and ``l`` is
quadratic in ``u`` with a constant positive-definite Hessian ``R2`` (the effort objective:
``R2 = 2 r I``), then ``dH/du = g0(x, t) + R2 u + B^T lam = 0`` gives
``u*(x, lam, t) = -R2^{-1} (g0 + B^T lam)``; for the source's effort objective this is
``u* = -B^T lam / (2 r)`` (docs/models.md §1.4: ``2 r u1 + b21 lam2 = 0``,
``2 r u2 + b31 x1|x1| lam3 = 0``). Both conditions are checked (symbolically and on random
samples, which catches ``sign``/``fabs`` terms a symbolic check misses); a problem that
fails them is refused with :class:`~models.errors.ModelInputError` naming the field.

Control bounds. The projected law ``clip(u*, u_lb, u_ub)`` is the PMP minimiser of H over
the box when ``R2`` is diagonal, but it is only piecewise smooth: its derivative jumps
where ``u*`` crosses a bound, which breaks Newton-type solvers (``solve_bvp``) at the
switching times. The BVP therefore uses the unclipped law and reports bound violations;
the clipped law is offered for diagnostics and initial guesses.

Frames and units follow the model (SI; positions east/north in m, headings from east,
counter-clockwise in rad; time in s from ``ocp.t0_s``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from models.errors import ModelInputError
from optimizer.problem import OCP, Boundary
from optimizer.result import Certificate

#: Relative tolerance of the random-sample checks of affinity / quadratic structure.
_STRUCTURE_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class ClosedFormControl:
    """The stationarity solution u*(x, lam, t) of an affine-in-u, quadratic-cost problem.

    ``law(x, lam, t) -> u*`` is smooth (unclipped); ``hessian_uu`` is the constant ``R2``.
    """

    law: ca.Function
    hessian_uu: np.ndarray

    def __call__(self, x: Any, lam: Any, t: Any) -> np.ndarray:
        return np.asarray(self.law(x, lam, t))


@dataclass(frozen=True, eq=False)
class PMPSystem:
    """CasADi functions of the Pontryagin conditions of one OCP.

    All functions take numeric or symbolic arguments and are built once; mapped versions
    for vectorised evaluation are cached on the object (:meth:`mapped`), never globally.

    Functions (``x`` (nx), ``u`` (nu), ``lam`` (nx), ``t`` scalar in s):

    - ``f(x, u, t) -> xdot``
    - ``running(x, u, t) -> [l, effort_integrand, power_total_W]``: the running cost and its
      two parts (``effort_integrand = sum_{effort} u_i^2``, without the weight).
    - ``hamiltonian(x, u, lam, t) -> H``
    - ``dH_dx(x, u, lam, t) -> (nx)``, ``dH_du(x, u, lam, t) -> (nu)``
    - ``df_dx(x, u, t) -> (nx, nx)``, ``df_du(x, u, t) -> (nx, nu)``
    - ``dl_dx(x, u, t) -> (nx)``
    - ``terminal(x) -> [phi_f, dphi_f/dx]`` and ``initial(x) -> [phi_0, dphi_0/dx]``: the
      penalty costs of the goal and start boundaries (zero when the boundary is hard).
    """

    ocp: OCP
    nx: int
    nu: int
    f: ca.Function
    running: ca.Function
    hamiltonian: ca.Function
    dH_dx: ca.Function
    dH_du: ca.Function
    df_dx: ca.Function
    df_du: ca.Function
    dl_dx: ca.Function
    terminal: ca.Function
    initial: ca.Function
    effort_mask: np.ndarray  # (nu,) 1.0 for controls in the effort term
    symbols: dict[str, ca.SX] = field(repr=False)
    _maps: dict[tuple[str, int], ca.Function] = field(default_factory=dict, repr=False)
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def t0(self) -> float:
        return float(self.ocp.t0_s)

    @property
    def tf(self) -> float:
        return float(self.ocp.t0_s + self.ocp.timing.guess_s())

    def mapped(self, name: str, n: int) -> ca.Function:
        """Function ``name`` (an attribute of this object) mapped over n columns, cached here."""
        key = (name, n)
        fn = self._maps.get(key)
        if fn is None:
            if len(self._maps) >= 32:  # meshes change size each BVP iteration: keep it bounded
                self._maps.pop(next(iter(self._maps)))
            fn = getattr(self, name).map(n)
            self._maps[key] = fn
        return fn

    def closed_form_control(self) -> ClosedFormControl:
        """u*(x, lam, t) from dH/du = 0; refuses problems where it does not exist in closed form."""
        cached = self._cache.get("closed_form")
        if cached is None:
            cached = _closed_form(self)
            self._cache["closed_form"] = cached
        return cached


def build_pmp(ocp: OCP) -> PMPSystem:
    """Build the PMP functions of ``ocp`` (validated first).

    The current field's parameters are embedded as constants (the baselines solve one
    problem; a new forecast means a new build, which takes milliseconds).
    """
    ocp.validate()
    model = ocp.model
    nx, nu = model.nx, model.nu
    x, u, lam, t = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("lam", nx), ca.SX.sym("t")
    if ocp.current is not None:
        p = ca.DM(np.asarray(ocp.current.parameter_vector(), dtype=float).reshape(-1, 1))
        v_c = ocp.current.casadi_function()(model.current_point(x, ocp.current), t, p)
    else:
        v_c = ca.DM.zeros(2, 1)
    xdot = model.dynamics(x, u, v_c)
    obj = ocp.objective
    mask = _effort_mask(ocp)
    effort = ca.sum1(ca.DM(mask) * u**2)
    power_total = model.power(x, u, v_c)[0]
    ell = obj.effort_weight * effort + obj.energy_weight * power_total + obj.time_weight
    ham = ell + ca.dot(lam, xdot)
    phi_f, phi_0 = _penalty(ocp.final, ocp, x), _penalty(ocp.initial, ocp, x)
    xs, us, ls = ["x", "u", "t"], ["x", "u", "lam", "t"], ["x"]
    return PMPSystem(
        ocp=ocp, nx=nx, nu=nu,
        f=ca.Function("pmp_f", [x, u, t], [xdot], xs, ["xdot"]),
        running=ca.Function("pmp_running", [x, u, t], [ca.vertcat(ell, effort, power_total)], xs, ["l"]),
        hamiltonian=ca.Function("pmp_H", [x, u, lam, t], [ham], us, ["H"]),
        dH_dx=ca.Function("pmp_dH_dx", [x, u, lam, t], [ca.gradient(ham, x)], us, ["dH_dx"]),
        dH_du=ca.Function("pmp_dH_du", [x, u, lam, t], [ca.gradient(ham, u)], us, ["dH_du"]),
        df_dx=ca.Function("pmp_df_dx", [x, u, t], [ca.jacobian(xdot, x)], xs, ["df_dx"]),
        df_du=ca.Function("pmp_df_du", [x, u, t], [ca.jacobian(xdot, u)], xs, ["df_du"]),
        dl_dx=ca.Function("pmp_dl_dx", [x, u, t], [ca.gradient(ell, x)], xs, ["dl_dx"]),
        terminal=ca.Function("pmp_terminal", [x], [phi_f, ca.gradient(phi_f, x)], ls, ["phi", "dphi_dx"]),
        initial=ca.Function("pmp_initial", [x], [phi_0, ca.gradient(phi_0, x)], ls, ["phi", "dphi_dx"]),
        effort_mask=mask,
        symbols={"x": x, "u": u, "lam": lam, "t": t, "xdot": xdot, "l": ell, "H": ham},
    )


def _effort_mask(ocp: OCP) -> np.ndarray:
    model, names = ocp.model, ocp.objective.effort_controls
    mask = np.ones(model.nu) if names is None else np.zeros(model.nu)
    for name in names or ():
        mask[model.control_index(name)] = 1.0
    return mask


def _penalty(boundary: Boundary, ocp: OCP, x: ca.SX) -> ca.SX:
    phi = ca.SX(0.0)
    if boundary.mode != "penalty":
        return phi
    for name, value in boundary.values.items():
        i = ocp.model.state_index(name)
        phi = phi + float(boundary.weights[name]) * (x[i] - float(value)) ** 2
    return phi


# -- refusals shared by the baselines -------------------------------------------------------
def require_fixed_time(ocp: OCP, method: str) -> None:
    """Refuse free final time: both baselines integrate over a fixed horizon."""
    if ocp.timing.free:
        raise ModelInputError("timing.free", True,
                              f"must be False for the {method}: it works on a fixed horizon "
                              "(solve the free-time problem with collocation)")


def require_no_path_constraints(ocp: OCP, method: str) -> None:
    """Refuse constraints the indirect methods cannot impose (state bounds, power, keep-out...).

    Control bounds are not refused here: the sweep projects onto them and the BVP reports
    violations.
    """
    c = ocp.constraints
    x_lb, x_ub, _, _ = ocp.bounds()
    finite = np.flatnonzero(np.isfinite(x_lb) | np.isfinite(x_ub))
    if finite.size:
        name = ocp.model.states[int(finite[0])].name
        raise ModelInputError(f"limits.states.{name}", (float(x_lb[finite[0]]), float(x_ub[finite[0]])),
                              f"cannot be imposed by the {method} (state bounds need a direct method)")
    for fld in ("max_power_W", "max_speed_m_s", "min_speed_m_s", "operating_area"):
        if getattr(c, fld) is not None:
            raise ModelInputError(f"limits.{fld}", getattr(c, fld),
                                  f"cannot be imposed by the {method}; remove it or use collocation")
    if c.keep_out:
        raise ModelInputError("limits.keep_out", len(c.keep_out),
                              f"cannot be imposed by the {method}; remove it or use collocation")
    if c.land is not None:
        raise ModelInputError("limits.land", c.land.obstacle.label,
                              f"cannot be imposed by the {method}; use collocation or shooting")


# -- the closed-form control ---------------------------------------------------------------
def _closed_form(pmp: PMPSystem) -> ClosedFormControl:
    s = pmp.symbols
    x, u, lam, t, xdot, ell = s["x"], s["u"], s["lam"], s["t"], s["xdot"], s["l"]
    B = ca.jacobian(xdot, u)
    if ca.depends_on(B, u):
        raise ModelInputError(f"model.{pmp.ocp.model.id}.dynamics", "non-affine in u",
                              "must be affine in the controls for the closed-form stationary control")
    grad_l = ca.gradient(ell, u)
    R2 = ca.jacobian(grad_l, u)
    if ca.depends_on(R2, ca.vertcat(x, u, t)):
        raise ModelInputError(
            "objective", pmp.ocp.objective.name,
            "must be quadratic in the controls with a constant Hessian for the closed-form control "
            "(the energy objective is not, e.g. max(K_E w I, 0) in the mUV's power); use the sweep or collocation",
        )
    R2n = np.asarray(ca.evalf(R2), dtype=float)
    eig = np.linalg.eigvalsh(0.5 * (R2n + R2n.T))
    if eig.min() <= 1e-12 * max(1.0, float(np.abs(eig).max())):
        raise ModelInputError(
            "objective.effort_controls", pmp.ocp.objective.effort_controls,
            "must make the running cost strictly convex in every control (each control needs an "
            f"effort weight > 0); d2l/du2 has eigenvalues {eig.tolist()}",
        )
    g0 = ca.substitute(grad_l, u, ca.DM.zeros(pmp.nu, 1))
    f0 = ca.substitute(xdot, u, ca.DM.zeros(pmp.nu, 1))
    _check_structure(pmp, f0, B, g0, R2n)
    ustar = -ca.solve(ca.DM(R2n), g0 + ca.mtimes(B.T, lam))
    law = ca.Function("pmp_ustar", [x, lam, t], [ustar], ["x", "lam", "t"], ["u"])
    return ClosedFormControl(law=law, hessian_uu=R2n)


def _check_structure(pmp: PMPSystem, f0: ca.SX, B: ca.SX, g0: ca.SX, R2n: np.ndarray) -> None:
    """Numerically confirm f = f0 + B u and dl/du = g0 + R2 u on random samples.

    A symbolic check misses non-smooth terms whose derivative is identically zero in
    CasADi (``sign``, ``fabs`` with eps = 0): they make the structure piecewise only.
    """
    s = pmp.symbols
    x, u, t = s["x"], s["u"], s["t"]
    fun = ca.Function("chk", [x, u, t], [s["xdot"] - f0 - ca.mtimes(B, u),
                                         ca.gradient(s["l"], u) - g0 - ca.mtimes(ca.DM(R2n), u)])
    rng = np.random.default_rng(12345)
    _, _, u_lb, u_ub = pmp.ocp.bounds()
    lo = np.where(np.isfinite(u_lb), u_lb, -1.0)
    hi = np.where(np.isfinite(u_ub), u_ub, 1.0)
    for _ in range(20):
        xs = rng.normal(size=pmp.nx) * 2.0
        us = rng.uniform(lo, hi)
        ts = pmp.t0 + rng.uniform() * (pmp.tf - pmp.t0)
        ef, eg = (np.abs(np.asarray(v, dtype=float)).max(initial=0.0) for v in fun(xs, us, ts))
        fscale = 1.0 + float(np.abs(np.asarray(pmp.f(xs, us, ts))).max())
        if ef > _STRUCTURE_RTOL * fscale:
            raise ModelInputError(f"model.{pmp.ocp.model.id}.dynamics", f"residual {ef:.3g}",
                                  "must be affine in the controls for the closed-form stationary control")
        if eg > _STRUCTURE_RTOL * (1.0 + float(np.abs(R2n).max()) * float(np.abs(us).max())):
            raise ModelInputError(
                "objective", pmp.ocp.objective.name,
                f"must be quadratic in the controls (residual {eg:.3g} at a sample point) for the "
                "closed-form control; use the sweep or collocation",
            )


class FastFunction:
    """Low-overhead numeric evaluation of a CasADi Function (one point at a time).

    A plain call from Python costs some 20-60 us of argument conversion; integrators call
    the right-hand side thousands of times per pass. CasADi's ``Function.buffer()`` (3.6+)
    evaluates into preallocated numpy arrays in about 1 us. Outputs are densified and
    returned as copies, matrices in numpy (row-major) layout. Falls back to ordinary
    calls when ``buffer`` is unavailable.
    """

    def __init__(self, fn: ca.Function) -> None:
        ins = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
        outs = [ca.densify(o) for o in fn.call(ins)]
        self.fn = ca.Function(f"{fn.name()}_dense", ins, outs)
        self.shapes = [(o.size1(), o.size2()) for o in outs]
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.res = [np.zeros(r * c) for r, c in self.shapes]
        self._eval: Any = None
        if hasattr(self.fn, "buffer"):
            buf, self._eval = self.fn.buffer()
            for i, a in enumerate(self.args):
                buf.set_arg(i, memoryview(a))
            for i, r in enumerate(self.res):
                buf.set_res(i, memoryview(r))
            self._buf = buf  # keep the buffer alive as long as the evaluator

    def __call__(self, *args: Any) -> list[np.ndarray]:
        """Outputs as numpy arrays: vectors (n,), matrices (n, m)."""
        if self._eval is None:
            out = self.fn(*args)
            out = out if isinstance(out, tuple | list) else [out]
            vals = [np.asarray(o, dtype=float) for o in out]
        else:
            for dst, a in zip(self.args, args, strict=True):
                dst[:] = np.ravel(a, order="F") if np.ndim(a) > 1 else a
            self._eval()
            vals = [r.reshape(shape, order="F") for r, shape in zip(self.res, self.shapes, strict=True)]
        return [v.ravel().copy() if shape[1] == 1 else v.reshape(shape).copy()
                for v, shape in zip(vals, self.shapes, strict=True)]


def clip_controls(u: np.ndarray, ocp: OCP) -> np.ndarray:
    """Project controls (N, nu) or (nu,) onto the OCP's control box (non-smooth at the bounds)."""
    _, _, u_lb, u_ub = ocp.bounds()
    return np.clip(u, u_lb, u_ub)


def pmp_certificate(
    pmp: PMPSystem,
    t: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    lam: np.ndarray,
    *,
    costate_residual: float,
    transversality_residual: float | None,
    notes: list[str],
) -> Certificate:
    """Stationarity and Hamiltonian checks at samples (t (N,), x (N, nx), u (N, nu), lam (N, nx)).

    Normalised as optimizer/certificate.py does for collocation, so the methods compare:
    stationarity = max |projected dH/du| / (max |dl/du| + max |lam^T df/du|), a control
    counting as at a bound within 1e-6 of its range (there dH/du may point outwards);
    H's variation = (max H - min H) / max(1e-12, mean |l| + mean |lam^T f|).
    """
    n = t.size
    tt = t.reshape(1, n)
    H = np.asarray(pmp.mapped("hamiltonian", n)(x.T, u.T, lam.T, tt)).ravel()
    dHdu = np.asarray(pmp.mapped("dH_du", n)(x.T, u.T, lam.T, tt)).T.reshape(n, pmp.nu)
    zero = np.zeros_like(lam.T)
    dldu = np.asarray(pmp.mapped("dH_du", n)(x.T, u.T, zero, tt)).T.reshape(n, pmp.nu)
    ell = np.asarray(pmp.mapped("running", n)(x.T, u.T, tt))[0]
    lf = H - ell
    _, _, u_lb, u_ub = pmp.ocp.bounds()
    span = np.maximum(u_ub - u_lb, 1e-12)
    tol_b = 1e-6 * np.where(np.isfinite(span), span, 1.0)
    at_lo = np.isfinite(u_lb) & (u_lb + tol_b >= u)
    at_hi = np.isfinite(u_ub) & (u_ub - tol_b <= u)
    proj = np.where(at_lo, np.minimum(dHdu, 0.0), np.where(at_hi, np.maximum(dHdu, 0.0), dHdu))
    scale = float(np.abs(dldu).max(initial=0.0) + np.abs(dHdu - dldu).max(initial=0.0))
    current = pmp.ocp.current
    return Certificate(
        hamiltonian_mean=float(np.mean(H)),
        hamiltonian_variation=float((H.max() - H.min()) / max(1e-12, np.mean(np.abs(ell)) + np.mean(np.abs(lf)))),
        hamiltonian_expected_constant=bool(not pmp.ocp.timing.free and (current is None or current.steady)),
        stationarity_residual=float(np.abs(proj).max(initial=0.0) / (scale if scale > 0 else 1.0)),
        costate_residual=float(costate_residual),
        transversality_residual=transversality_residual,
        notes=list(notes),
    )
