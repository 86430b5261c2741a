"""Kinematic point vehicle: bounded speed through the water, power k v^3 / eta + hotel.

For long-range routing, where the dynamics do not matter, and for closed-form checks
(Zermelo crossings, optimal cruise speed v* = (eta P_hotel / (2 k))^(1/3), docs/models.md §5).

State x = (x, y): east, north position (m). Controls, by ``control``:
- ``"velocity"`` (default): (v_e, v_n), velocity through the water (m/s), |v| <= v_max as a
  path constraint the optimizer adds (``speed_limit``); smooth everywhere.
- ``"heading"``: (v, psi), speed through the water (m/s) and heading (rad from east, CCW).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca

from models.base import DynamicsModel, Signal, make_functions, symbols
from models.errors import ModelInputError
from models.params import ParamSet, pfield
from models.vehicles.entry import VehicleEntry

PointControl = Literal["velocity", "heading"]


@dataclass(frozen=True)
class PointParams(ParamSet):
    """Point-vehicle parameters; values and provenance in models/data/point.yaml."""

    DATA_FILE = "point.yaml"

    drag_power_coefficient_W_s3_per_m3: float = pfield(unit="W s^3/m^3", gt=0)
    propulsive_efficiency: float = pfield(unit="-", gt=0, le=1)
    hotel_power_W: float = pfield(unit="W", ge=0)
    max_speed_m_s: float = pfield(unit="m/s", gt=0)

    def optimal_cruise_speed_m_s(self) -> float:
        """Speed through the water minimising energy per distance in still water."""
        k, eta = self.drag_power_coefficient_W_s3_per_m3, self.propulsive_efficiency
        return float((eta * self.hotel_power_W / (2.0 * k)) ** (1.0 / 3.0))


def point_model(
    params: PointParams | None = None,
    *,
    smoothing_eps: float = 0.0,
    control: PointControl = "velocity",
) -> DynamicsModel:
    """Point vehicle as a DynamicsModel; ``smoothing_eps`` is unused (the model is smooth)."""
    p = params or PointParams.default()
    if control not in ("velocity", "heading"):
        raise ModelInputError("control", control, "must be 'velocity' or 'heading'")
    x, u, v_c = symbols(2, 2)
    vmax, inf = p.max_speed_m_s, float("inf")
    if control == "velocity":
        v_e, v_n = u[0], u[1]
        speed_sq = v_e**2 + v_n**2
        controls = (
            Signal("v_e", "m/s", "east velocity through the water"),
            Signal("v_n", "m/s", "north velocity through the water"),
        )
        u_lb, u_ub = (-vmax, -vmax), (vmax, vmax)
    else:
        v_e, v_n = u[0] * ca.cos(u[1]), u[0] * ca.sin(u[1])
        speed_sq = u[0] ** 2
        controls = (
            Signal("v", "m/s", "speed through the water"),
            Signal("psi", "rad", "heading, from east counter-clockwise"),
        )
        u_lb, u_ub = (0.0, -inf), (vmax, inf)
    xdot = ca.vertcat(v_e + v_c[0], v_n + v_c[1])
    # |v|^3 is not twice differentiable at rest under AD (sqrt'(0)); smooth it as
    # (|v|^2 + e^2)^1.5 - e^3 with e = 1e-4 m/s: relative power error below 2e-7 at 0.3 m/s.
    e = 1e-4
    speed = ca.sqrt(speed_sq + e * e)
    k, eta = p.drag_power_coefficient_W_s3_per_m3, p.propulsive_efficiency
    propulsion = k * ((speed_sq + e * e) ** 1.5 - e**3) / eta
    hotel = ca.SX(p.hotel_power_W)
    outputs = [speed, ca.sqrt(xdot[0] ** 2 + xdot[1] ** 2)]
    f, pw, y = make_functions(
        "point", x, u, v_c, xdot, [propulsion + hotel, propulsion, ca.SX(0.0), hotel], outputs
    )
    return DynamicsModel(
        id="point",
        description="kinematic point vehicle, power k v^3/eta + hotel (docs/models.md §5)",
        states=(Signal("x", "m", "east position"), Signal("y", "m", "north position")),
        controls=controls,
        dynamics=f,
        power=pw,
        outputs=y,
        output_names=(
            Signal("speed_through_water", "m/s"),
            Signal("speed_over_ground", "m/s"),
        ),
        x_lb=(-inf, -inf),
        x_ub=(inf, inf),
        u_lb=u_lb,
        u_ub=u_ub,
        position_index=(0, 1),
        heading_index=None,
        surge_index=None,
        params=p,
        options={"control": control, "speed_limit_m_s": vmax},
        angle_controls=(1,) if control == "heading" else (),
    )


CATALOG: tuple[VehicleEntry, ...] = (
    VehicleEntry(
        id="point", summary="kinematic point vehicle, power k v^3/eta + hotel", factory=point_model,
        params_class=PointParams, source="docs/models.md §5", controls=("v_e", "v_n"), planar=True, heading=False,
        options={"control": ("velocity", "heading")},
        controls_by_option={"control": {"velocity": ("v_e", "v_n"), "heading": ("v", "psi")}},
        speed_state=False, drag_coefficient=lambda p: p.drag_power_coefficient_W_s3_per_m3,
        cruise_efficiency=lambda p: p.propulsive_efficiency,
        cruise_note="the point model's own drag_power_coefficient / propulsive_efficiency"),
)
