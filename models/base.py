"""The common shape of every dynamic model: named signals with units and CasADi functions.

A :class:`DynamicsModel` is what the optimizer and the simulator both consume. Its
functions are built once from a parameter set; evaluating them on numbers (``DM`` or
numpy) is the simulator, evaluating them on symbols is the optimizer, so the two can
never disagree.

Conventions (all SI):
- ``dynamics(x, u, v_c) -> xdot`` where ``v_c`` is the 2-vector (east, north) of the
  ambient current velocity in m/s at the vehicle's position, in the local plan frame
  (x east, y north). Models without a position ignore it.
- ``power(x, u, v_c) -> p`` with ``p = [total, propulsion, actuators, hotel]`` in W: the
  electrical power drawn from the battery (docs/models.md §5). Regeneration is not recovered.
- ``outputs(x, u, v_c) -> y``: further named algebraic outputs (thrust_N, shaft_power_W...),
  named in ``output_names``.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from models.errors import ModelInputError

POWER_TERMS: tuple[str, ...] = ("total", "propulsion", "actuators", "hotel")


@dataclass(frozen=True)
class Signal:
    """A named state, control or output with its unit.

    ``name`` is the short symbol (``I_net``); ``key`` adds the unit (``I_net_A``) and is
    what files and JSON use.
    """

    name: str
    unit: str
    description: str = ""

    @property
    def key(self) -> str:
        if self.unit in ("", "-", "1"):
            return self.name
        slug = self.unit.replace("/", "_").replace("^", "").replace(" ", "")
        slug = re.sub(r"[^A-Za-z0-9_]", "", slug)
        return f"{self.name}_{slug}"


@dataclass(frozen=True, eq=False)
class DynamicsModel:
    """A vehicle or actuator model declared once in CasADi.

    ``position_index`` gives the state indices of (x_east_m, y_north_m); either may be None
    for models that move along a line (index None means that coordinate is 0) or do not
    move at all. ``heading_index`` is the state index of the heading in rad (from east,
    counter-clockwise) or None.
    """

    id: str
    description: str
    states: tuple[Signal, ...]
    controls: tuple[Signal, ...]
    dynamics: ca.Function
    power: ca.Function
    outputs: ca.Function
    output_names: tuple[Signal, ...]
    x_lb: tuple[float, ...]
    x_ub: tuple[float, ...]
    u_lb: tuple[float, ...]
    u_ub: tuple[float, ...]
    position_index: tuple[int | None, int | None] | None = None
    heading_index: int | None = None
    surge_index: int | None = None
    params: Any = None
    options: dict[str, Any] = field(default_factory=dict)
    open_loop_unstable: bool = False
    """Straight running is unstable without feedback (sway and yaw grow): any open-loop plan
    drifts off, so a plan's accuracy is judged by its per-interval defects, not by flying
    its controls open-loop from the start (optimizer/verification.py)."""
    stops_in_finite_time: bool = True
    """False when no admissible control brakes the surge faster than in proportion to the speed
    near rest (u' >= -L u for u >= 0, as with a forward-only propeller against drag): a vehicle
    moving through the water then never returns to rest in finite time (Gronwall: u(t) >=
    u(t0) exp(-L (t - t0)) > 0), so a plan that ends at rest can only drift at rest throughout.
    The planner checks that drift before solving (optimizer/diagnosis.py, check_rest_end)."""
    resmooth: Callable[[float], DynamicsModel] | None = field(default=None, repr=False)
    """The same model at another smoothing width (``resmooth(eps)``; None when it has no
    smoothing to widen): the planner's smoothing continuation solves a failed plan on a model
    smoothed wider first and starts the plan's own model from that solution."""
    angle_controls: tuple[int, ...] = ()
    """Indices of controls that are angles in rad entering the model only through cos and sin
    (the point vehicle's heading): a solution is the same with any of their samples shifted by
    2 pi, so the transcription unwraps them along time before their samples are interpolated."""

    def __post_init__(self) -> None:
        nx, nu = len(self.states), len(self.controls)
        for name, seq, n in (
            ("x_lb", self.x_lb, nx), ("x_ub", self.x_ub, nx),
            ("u_lb", self.u_lb, nu), ("u_ub", self.u_ub, nu),
        ):
            if len(seq) != n:
                raise ModelInputError(f"{self.id}.{name}", len(seq), f"must have length {n}")
        checks = (
            (self.dynamics, nx), (self.power, len(POWER_TERMS)), (self.outputs, len(self.output_names)),
        )
        for fn, nout in checks:
            if fn.n_in() != 3 or fn.size1_in(0) != nx or fn.size1_in(1) != nu or fn.size1_in(2) != 2:
                raise ModelInputError(
                    f"{self.id}.{fn.name()}", [fn.size_in(i) for i in range(fn.n_in())],
                    f"inputs must be (x[{nx}], u[{nu}], v_c[2])",
                )
            if fn.size1_out(0) != nout:
                raise ModelInputError(f"{self.id}.{fn.name()}", fn.size1_out(0), f"must output {nout}")

    @property
    def nx(self) -> int:
        return len(self.states)

    @property
    def nu(self) -> int:
        return len(self.controls)

    def state_index(self, name: str) -> int:
        return _index(self.states, name, f"{self.id}.states")

    def control_index(self, name: str) -> int:
        return _index(self.controls, name, f"{self.id}.controls")

    def position_of(self, x: Any) -> Any:
        """(x_east, y_north) of a state (symbolic or numeric, column or (nx, N) array)."""
        if self.position_index is None:
            return np.zeros(2) if not isinstance(x, ca.SX | ca.MX) else ca.DM.zeros(2, 1)
        ix, iy = self.position_index
        if isinstance(x, ca.SX | ca.MX):
            zero = ca.DM(0.0)
            return ca.vertcat(x[ix] if ix is not None else zero, x[iy] if iy is not None else zero)
        x = np.asarray(x, dtype=float)
        shape = x.shape[1:] if x.ndim > 1 else ()
        px = x[ix] if ix is not None else np.zeros(shape)
        py = x[iy] if iy is not None else np.zeros(shape)
        return np.stack([px, py])

    def current_point(self, x: Any, current: Any) -> Any:
        """Where ``current`` is read for state x: (x_east_m, y_north_m), plus the depth (m,
        positive down) when the field varies with depth (``current.point_dims == 3``); symbolic
        or numeric like :meth:`position_of`. A depth-varying field needs a depth state
        (``options["depth_state"]``): a planar model reads such a field at a fixed depth instead
        (``models.currents.AtDepth``, applied where missions are built)."""
        p = self.position_of(x)
        if current is None or current.point_dims == 2:
            return p
        name = self.options.get("depth_state")
        if not isinstance(name, str):
            raise ModelInputError("current", current.kind,
                                  f"varies with depth; {self.id} has no depth state: read it at one depth (AtDepth)")
        i = self.state_index(name)
        if isinstance(x, ca.SX | ca.MX):
            return ca.vertcat(p, x[i])
        return np.concatenate([p, np.asarray(x, dtype=float)[i][None]], axis=0)

    def describe(self) -> dict[str, Any]:
        """Plain-data description: signals, bounds and parameters with provenance."""
        def sig(s: Signal, lb: float | None = None, ub: float | None = None) -> dict[str, Any]:
            d: dict[str, Any] = {"name": s.name, "key": s.key, "unit": s.unit, "description": s.description}
            if lb is not None:
                d["lower"] = None if not np.isfinite(lb) else lb
                d["upper"] = None if not np.isfinite(ub) else ub
            return d

        return {
            "id": self.id,
            "description": self.description,
            "states": [sig(s, lb, ub) for s, lb, ub in zip(self.states, self.x_lb, self.x_ub, strict=True)],
            "controls": [sig(s, lb, ub) for s, lb, ub in zip(self.controls, self.u_lb, self.u_ub, strict=True)],
            "outputs": [sig(s) for s in self.output_names],
            "power_terms_W": list(POWER_TERMS),
            "options": dict(self.options),
            "parameters": [p.as_dict() for p in self.params.parameter_table()]
            if hasattr(self.params, "parameter_table") else [],
        }


def _index(signals: Sequence[Signal], name: str, where: str) -> int:
    for i, s in enumerate(signals):
        if name in (s.name, s.key):
            return i
    known = ", ".join(s.name for s in signals)
    raise ModelInputError(where, name, f"is not a signal; known: {known}")


def symbols(nx: int, nu: int, kind: type = ca.SX) -> tuple[Any, Any, Any]:
    """Fresh (x, u, v_c) symbols for building a model's functions."""
    return kind.sym("x", nx), kind.sym("u", nu), kind.sym("v_c", 2)


def make_functions(
    model_id: str,
    x: Any,
    u: Any,
    v_c: Any,
    xdot: Any,
    power_terms: Sequence[Any],
    outputs: Sequence[Any],
) -> tuple[ca.Function, ca.Function, ca.Function]:
    """The three CasADi functions of a model from its expressions."""
    ins, names = [x, u, v_c], ["x", "u", "v_c"]
    f = ca.Function(f"{model_id}_dynamics", ins, [xdot], names, ["xdot"])
    p = ca.Function(f"{model_id}_power", ins, [ca.vertcat(*power_terms)], names, ["power_W"])
    out = ca.vertcat(*outputs) if outputs else ca.SX(0, 1)
    y = ca.Function(f"{model_id}_outputs", ins, [out], names, ["y"])
    return f, p, y
