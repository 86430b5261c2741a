"""ABE with heave: the planar 3-DOF model plus depth, heave speed and the two vertical thrusters.

docs/depth.md §2. The planar part is :func:`models.vehicles.abe.abe_planar_model` unchanged
(its dynamics, power and outputs are composed, not copied); the heave part adds

    m_h w_r' = T_vf + T_va + B_net - Z_ww w_r|w_r|,     depth' = -w_r,
    Omega_v' = beta V_v - alpha Omega_v|Omega_v|        (each vertical thruster, the same
                                                          identified set as the others)

Frames. Body z up (heave w_r through the water, positive up); ``depth`` is positive down, so
the plan frame's z (up) is -depth: the conversion is here, in depth' = -w_r, and in the
exports (z = -depth). The current has no vertical component (the files give east and north),
so w_r is also the vertical speed over ground. Roll and pitch are not states: ABE's buoyancy
pods ride above its heavy instrument cylinder, so it is stiff in roll and pitch (docs/depth.md
§2.1); the vertical pair's pitch moment is an output, and heave does not couple into the
horizontal motion (the heave drag is taken separable from surge and sway).

The vertical thrusters push up for Omega > 0 (an estimate: [W91] gives no mounting); each has
its controller's 19.2 W quiescent load, so the model's hotel is 7 x 19.2 W plus
``other_hotel_power_W``. ``net_buoyancy_N`` is the trim (buoyancy minus weight, up).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Self

import casadi as ca

from models.base import DynamicsModel, Signal, make_functions, symbols
from models.params import ParameterInfo, pfield
from models.smooth import quadratic_eps, sqabs
from models.thrusters import (
    CP_ID,
    CPThrusterParams,
    ParamBundle,
    check_power_model,
    check_smoothing_eps,
    drivetrain_for,
)
from models.vehicles.abe import (
    PLANAR_THRUSTERS,
    AbeParams,
    AbeThruster,
    _block,
    abe_planar_model,
    abe_thruster,
    cruise_efficiency,
    thruster_label,
)
from models.vehicles.entry import ThrusterVariant, VehicleEntry

VERTICAL_THRUSTERS: tuple[str, ...] = ("vert_fwd", "vert_aft")
DEPTH_STATE = "depth"
"""Name of the depth state (m, positive down) in a model's states; a model declares it with
``options["depth_state"]`` so that planners and exports find it without knowing the vehicle."""
HEAVE_STATE = "w_r"


@dataclass(frozen=True)
class Abe3DParams(AbeParams):
    """ABE's planar hull (abe.yaml, unchanged) plus its heave terms (abe_3d.yaml, docs/depth.md §2)."""

    DATA_FILE = "abe_3d.yaml"

    heave_mass_kg: float = pfield(unit="kg", gt=0.0)
    heave_drag_kg_per_m: float = pfield(unit="kg/m", gt=0.0)
    net_buoyancy_N: float = pfield(unit="N", ge=-5000.0, le=5000.0)
    descent_weight_N: float = pfield(unit="N", gt=0.0)
    ascent_weight_N: float = pfield(unit="N", gt=0.0)
    vertical_forward_x_m: float = pfield(unit="m", gt=0.0)
    vertical_aft_x_m: float = pfield(unit="m", lt=0.0)

    @classmethod
    def load(cls, overrides: Mapping[str, Any] | None = None, data_file: str | None = None) -> Self:
        """The planar file's parameters, then this file's, then the overrides (validated alike)."""
        planar = AbeParams.load()
        values = {f.name: getattr(planar, f.name) for f in dataclasses.fields(AbeParams)}
        return super().load({**values, **dict(overrides or {})}, data_file)

    def parameter_table(self) -> list[ParameterInfo]:
        """Provenance: the planar rows from abe.yaml, the heave rows from abe_3d.yaml."""
        own = {f.name for f in dataclasses.fields(AbeParams)}
        planar = AbeParams(**{n: getattr(self, n) for n in own})
        rows = planar.parameter_table()
        rows += [r for r in super().parameter_table() if r.name not in own]
        return rows

    def passive_speed_m_s(self, weight_N: float) -> float:
        """Terminal vertical speed (m/s) under a net vertical force ``weight_N``: sqrt(W / Z_ww)."""
        return math.sqrt(abs(weight_N) / self.heave_drag_kg_per_m)


def abe_3d_model(
    params: Abe3DParams | None = None,
    thruster: str | AbeThruster = "M316",
    *,
    smoothing_eps: float = 0.0,
    power_model: str = "identified",
) -> DynamicsModel:
    """ABE planar 3-DOF plus heave: depth as a state, two vertical thrusters (docs/depth.md §2).

    State x = the planar model's 11 states (u_r, v_r, r, psi, x, y, five thruster states), then
    w_r [m/s] heave speed through the water (body z, up), depth [m] (positive down),
    Omega_vert_fwd, Omega_vert_aft [rad/s] (thrust_pitch_vert_* [rad] for the CP thruster).
    Control u = the planar model's five, then V_vert_fwd, V_vert_aft [V] (fixed pitch) or
    thrust_pitch_rate_vert_* [rad/s] (CP). power() = [total, propulsion (seven thrusters),
    actuators, hotel (7 x 19.2 W + other_hotel_power_W)].
    """
    eps = check_smoothing_eps(smoothing_eps)
    check_power_model(power_model)
    p = params if params is not None else Abe3DParams.default()
    s = abe_thruster(thruster)
    cp = isinstance(s, CPThrusterParams)
    dt = None if cp else drivetrain_for(s)
    label = thruster_label(s)
    planar = abe_planar_model(AbeParams(**{f.name: getattr(p, f.name) for f in dataclasses.fields(AbeParams)}),
                              s, smoothing_eps=eps, power_model=power_model)
    n_p, m_p = planar.nx, planar.nu
    model_id = f"abe_3d_{label}"
    x, u, v_c = symbols(n_p + 4, m_p + 2)
    xp, up = x[:n_p], u[:m_p]
    w_r, depth = x[n_p], x[n_p + 1]
    blocks = [_block(s, dt, x[n_p + 2 + i], u[m_p + i], eps, power_model, name)
              for i, name in enumerate(VERTICAL_THRUSTERS)]
    thrust_fwd, thrust_aft = blocks[0].thrust, blocks[1].thrust
    heave_drag = p.heave_drag_kg_per_m * sqabs(w_r, quadratic_eps(eps))
    w_dot = (thrust_fwd + thrust_aft + p.net_buoyancy_N - heave_drag) / p.heave_mass_kg
    xdot = ca.vertcat(planar.dynamics(xp, up, v_c), w_dot, -w_r, *[b.state_dot for b in blocks])
    pw_p = planar.power(xp, up, v_c)
    prop_v = blocks[0].propulsion + blocks[1].propulsion
    act_v = blocks[0].actuators + blocks[1].actuators
    hotel_v = blocks[0].hotel + blocks[1].hotel
    power_terms = [pw_p[0] + prop_v + act_v + hotel_v, pw_p[1] + prop_v, pw_p[2] + act_v, pw_p[3] + hotel_v]
    y_p = planar.outputs(xp, up, v_c)
    outputs: list[tuple[Signal, Any]] = [(sig, y_p[i]) for i, sig in enumerate(planar.output_names)]
    outputs += [
        (Signal("thrust_vert_fwd", "N", "thrust of the forward vertical thruster, up"), thrust_fwd),
        (Signal("thrust_vert_aft", "N", "thrust of the aft vertical thruster, up"), thrust_aft),
        (Signal("force_heave", "N", "vertical thruster force, up"), thrust_fwd + thrust_aft),
        (Signal("heave_drag", "N", "Z_ww w_r|w_r|, opposing the heave speed"), heave_drag),
        (Signal("moment_pitch", "N m", "pitch moment of the vertical pair (bow up positive); pitch is not a state"),
         p.vertical_forward_x_m * thrust_fwd + p.vertical_aft_x_m * thrust_aft),
        (Signal("z", "m", "plan-frame z (up), -depth"), -depth),
        (Signal("propulsion_heave", "W", "electrical propulsion power of the two vertical thrusters"), prop_v),
    ]
    f, pw, y = make_functions(model_id, x, u, v_c, xdot, power_terms, [e for _, e in outputs])
    w = blocks[0].x_bound
    inf = math.inf
    states = (
        *planar.states,
        Signal(HEAVE_STATE, "m/s", "heave speed through the water (body z, up)"),
        Signal(DEPTH_STATE, "m", "depth below the surface (positive down; plan z = -depth)"),
        *(b.state for b in blocks),
    )
    return DynamicsModel(
        id=model_id,
        description=f"ABE planar 3-DOF plus heave, seven thrusters {label} (docs/depth.md §2, docs/models.md §2.1)",
        states=states, controls=(*planar.controls, *(b.control for b in blocks)),
        dynamics=f, power=pw, outputs=y, output_names=tuple(sig for sig, _ in outputs),
        x_lb=(*planar.x_lb, -inf, 0.0, -w, -w), x_ub=(*planar.x_ub, inf, inf, w, w),
        u_lb=(*planar.u_lb, -blocks[0].u_bound, -blocks[1].u_bound),
        u_ub=(*planar.u_ub, blocks[0].u_bound, blocks[1].u_bound),
        position_index=planar.position_index, heading_index=planar.heading_index, surge_index=planar.surge_index,
        params=_bundle(p, s, dt),
        options={**planar.options, "thrusters": (*PLANAR_THRUSTERS, *VERTICAL_THRUSTERS),
                 "depth_state": DEPTH_STATE, "heave_state": HEAVE_STATE,
                 "heave_power_output": "propulsion_heave"},
        open_loop_unstable=True,
    )


def _bundle(p: Abe3DParams, s: AbeThruster, dt: object) -> ParamBundle:
    if isinstance(s, CPThrusterParams):
        return ParamBundle((("abe", p), ("thruster", s)))
    return ParamBundle((("abe", p), ("thruster", s), ("drivetrain", dt)))


_ALL = (*PLANAR_THRUSTERS, *VERTICAL_THRUSTERS)
_PROPELLERS = tuple(f"Omega_{n}" for n in _ALL)
_PITCHES = tuple(f"thrust_pitch_{n}" for n in _ALL)

CATALOG: tuple[VehicleEntry, ...] = (
    VehicleEntry(
        id="abe_3d", summary="ABE with heave: planar 3-DOF plus depth (3 main, 2 athwartship, 2 vertical thrusters)",
        factory=abe_3d_model, params_class=Abe3DParams, source="docs/depth.md §2",
        controls=tuple(f"V_{n}" for n in _ALL),
        planar=True, heading=True, takes_thruster=True, smoothing_eps=1.0,
        rest_states=("u_r", "v_r", "r", HEAVE_STATE, *_PROPELLERS), propeller_states=_PROPELLERS,
        thruster_variants={CP_ID: ThrusterVariant(controls=tuple(f"thrust_pitch_rate_{n}" for n in _ALL),
                                                  rest_states=("u_r", "v_r", "r", HEAVE_STATE, *_PITCHES),
                                                  propeller_states=_PITCHES)},
        options={"power_model": ("identified", "drivetrain")},
        drag_coefficient=lambda p: p["abe"].surge_drag_kg_per_m, cruise_efficiency=cruise_efficiency,
        cruise_note="as 'abe' (horizontal legs at constant depth): c = 3 x C'_D = 68.0 kg/m; the vertical pair "
                    "adds its 2 x 19.2 W quiescent load to the power at rest."),
)
