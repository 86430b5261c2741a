"""Explorer100 AUV: surge and heading with propeller-hull interaction (docs/models.md §4).

Frames and units: plan frame x east, y north (m); heading psi from east, counter-clockwise
(rad); u is the surge speed through the water (m/s); the propeller speed n is in rev/s
(the unit of the open-water curves, J = V_a / (n D)); everything else SI.

State  x = (u, n, r, psi, x, y, delta)   r yaw rate (rad/s), delta rudder angle (rad)
Control  = (I_m, delta_rate)             motor current (A), rudder rate command (rad/s)

Propeller-hull interaction (docs/models.md §4), with open-water curves from
:mod:`models.propeller`. The ``propeller`` option chooses them (docs/models.md §4, §8.8):

- ``designed`` (default): the designed propeller of [Z22] by a lifting-line calculation
  (:class:`models.propeller.LiftingLineCurves`: Betz-optimum design at the published
  self-propulsion point J = 0.45, K_T = 14.351 N / (rho n^2 D^4), analysed off design), its
  torque scaled by one constant so that eta_0 = 0.80 there, as published;
- ``lifting_line``: the same calculation without the torque scale (eta_0 0.63 at J = 0.45
  with the estimated section drag), for what-if studies;
- ``b_series``: the Wageningen B3-30.8 at the geometric P/D 1.0, the curve used before
  (3.2 times the published thrust at the published point), for what-if studies.

    V_a = (1 - w) u                       advance speed
    T = rho n|n| D^4 K_T(J),  Q = rho n|n| D^5 K_Q(J)   (J regularised near n = 0)
    (m + X_udot) u' = (1 - t) T - k_R u|u| - R_rudder
    2 pi I_p n'     = K_t I_m - b 2 pi n - Q
    I_z r'          = N_delta u|u| delta - d_ur u r - d_rr r|r|
    psi' = r,  x' = u cos psi + v_c,east,  y' = u sin psi + v_c,north,  delta' = delta_rate

k_R = R_towed / V_design^2 = 11.88 N / (1.543 m/s)^2 (docs/models.md §4): the model calibrates
to the *towed* resistance, not to the 14.32 N "resistance" of the self-propulsion point.
That number is the hull force with the propeller running, R_towed / (1 - t): indeed
14.351 N x (1 - 0.24) = 10.91 N, and k_R x 1.481^2 = 10.95 N, 0.4 % apart. Calibrating
to 14.32 N and also applying (1 - t) would count the thrust deduction twice.

Rudder: a pair of vertical tail fins; yaw moment N_delta = rho A_r C_L,alpha x_r / 2 per
(m/s)^2 per rad, induced drag R_rudder = rho A_r k_i (C_L,alpha delta)^2 u|u| / 2 (holding
a deflection costs propulsion energy) and a servo whose electrical power is
P_idle + (max(M_h delta_rate, 0) + tau_f |delta_rate|) / eta_servo with the hinge moment
M_h = rho A_r C_L,alpha delta u|u| e_h / 2 (moving a fin costs energy, docs/models.md §5 and the
feasibility note that free fin motion is unphysical). There is no sway: turning is
resisted by the calibrated yaw damping alone, and the drift-angle drag of a turn is not
modelled.

Energy (docs/models.md §5), power = [total, propulsion, actuators, hotel] in W:
propulsion = max(I_m^2 R + K_E omega I_m, 0) (copper loss + back-EMF power, omega = 2 pi n;
K_E = K_t in SI) minus a regeneration_efficiency share of its negative part (0 by
default), plus the controller's quiescent power; actuators = servo power; hotel = hotel
power.

Smoothing (``smoothing_eps``, dimensionless; 0 = exact, for the simulator): the J clamp
of the curves uses width eps; u|u|, n|n| and |delta_rate| use eps in their own units
(m/s, rev/s, rad/s); max(P, 0) uses eps x 10 W. Planning uses eps = 1e-3 (the catalogue
entry): with 1e-4 the rudder's |delta_rate| and the power's max(., 0) are so sharp where a
straight transit sits (delta_rate = 0) that IPOPT stalls at a scaled dual infeasibility of
4e-5 for hundreds of iterations (a randomized free-time transit: 1,343 iterations, 16.7 s);
with 1e-3 the same plan takes 256 iterations (3.7 s) and its energy moves by +0.03 %
(library transit: 54,760.6 J -> 54,775.3 J, 29 -> 26 iterations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache, partial
from typing import ClassVar

import casadi as ca
import numpy as np

from models.base import DynamicsModel, Signal, make_functions, symbols
from models.errors import ModelInputError
from models.params import ParamSet, pfield
from models.propeller import LiftingLineCurves, OpenWaterCurves, WageningenB, thrust_torque
from models.smooth import sabs, spos, sqabs
from models.vehicles.entry import VehicleEntry

#: Reference power for the width of the smoothed max(P, 0), W.
_POWER_SCALE_W = 10.0

#: Published self-propulsion point of the designed propeller (docs/models.md §4, [Z22]).
PUBLISHED_SELF_PROPULSION: dict[str, float] = {
    "rpm": 1000.0,
    "advance_ratio": 0.45,
    "thrust_N": 14.351,
    "resistance_N": 14.32,
    "speed_mps": 1.481,
    "open_water_efficiency": 0.80,
}
#: The other two propellers of [Z22] (docs/models.md §4): the nominal-wake design at 1000 rpm
#: and the vehicle's original propeller (free running; its rpm and curves are not given).
PUBLISHED_NOMINAL_WAKE_DESIGN: dict[str, float] = {
    "rpm": 1000.0, "thrust_N": 12.897, "speed_mps": 1.389, "open_water_efficiency": 0.78,
}
PUBLISHED_ORIGINAL_PROPELLER: dict[str, float] = {"speed_mps": 1.215}

#: Values of the ``propeller`` model option (docs/models.md §4).
PROPELLER_OPTIONS: tuple[str, ...] = ("designed", "lifting_line", "b_series")


@dataclass(frozen=True)
class Explorer100Params(ParamSet):
    """Explorer100 parameters; values and provenance in models/data/explorer100.yaml."""

    DATA_FILE: ClassVar[str] = "explorer100.yaml"

    water_density_kg_per_m3: float = pfield(unit="kg/m^3", gt=0)
    design_speed_mps: float = pfield(unit="m/s", gt=0)
    towed_resistance_at_design_N: float = pfield(unit="N", gt=0)
    propeller_diameter_m: float = pfield(unit="m", gt=0)
    pitch_ratio: float = pfield(unit="-", gt=0)
    expanded_area_ratio: float = pfield(unit="-", gt=0)
    blade_count: int = pfield(unit="-", ge=1)
    hub_ratio: float = pfield(unit="-", ge=0, lt=1)
    self_propulsion_rpm: float = pfield(unit="rev/min", gt=0)
    self_propulsion_advance_ratio: float = pfield(unit="-", gt=0)
    self_propulsion_thrust_N: float = pfield(unit="N", gt=0)
    self_propulsion_open_water_efficiency: float = pfield(unit="-", gt=0, lt=1)
    section_drag_coefficient: float = pfield(unit="-", ge=0)
    section_lift_slope_per_rad: float = pfield(unit="1/rad", gt=0)
    section_max_lift_coefficient: float = pfield(unit="-", gt=0)
    section_drag_rise_per_rad2: float = pfield(unit="1/rad^2", ge=0)
    wake_fraction: float = pfield(unit="-", ge=0, lt=1)
    thrust_deduction: float = pfield(unit="-", ge=0, lt=1)
    mass_kg: float = pfield(unit="kg", gt=0)
    added_mass_surge_kg: float = pfield(unit="kg", ge=0)
    yaw_inertia_kg_m2: float = pfield(unit="kg m^2", gt=0)
    yaw_damping_linear_kg_m: float = pfield(unit="kg m", ge=0)
    yaw_damping_quadratic_kg_m2: float = pfield(unit="kg m^2", ge=0)
    rudder_area_m2: float = pfield(unit="m^2", ge=0)
    rudder_lift_slope_per_rad: float = pfield(unit="1/rad", ge=0)
    rudder_arm_m: float = pfield(unit="m", ge=0)
    rudder_induced_drag_factor: float = pfield(unit="-", ge=0)
    rudder_max_rad: float = pfield(unit="rad", gt=0, le=math.pi / 2)
    rudder_rate_max_rad_per_s: float = pfield(unit="rad/s", gt=0)
    rudder_hinge_arm_m: float = pfield(unit="m", ge=0)
    rudder_friction_torque_Nm: float = pfield(unit="N m", ge=0)
    servo_efficiency: float = pfield(unit="-", gt=0, le=1)
    servo_idle_power_W: float = pfield(unit="W", ge=0)
    motor_torque_constant_Nm_per_A: float = pfield(unit="N m/A", gt=0)
    motor_resistance_ohm: float = pfield(unit="ohm", ge=0)
    motor_viscous_friction_Nm_s_per_rad: float = pfield(unit="N m s/rad", ge=0)
    rotor_inertia_kg_m2: float = pfield(unit="kg m^2", gt=0)
    motor_current_max_A: float = pfield(unit="A", gt=0)
    bus_voltage_V: float = pfield(unit="V", gt=0)
    controller_quiescent_power_W: float = pfield(unit="W", ge=0)
    hotel_power_W: float = pfield(unit="W", ge=0)
    regeneration_efficiency: float = pfield(unit="-", ge=0, le=1)
    propeller_speed_max_rps: float = pfield(unit="rev/s", gt=0)
    surge_speed_max_mps: float = pfield(unit="m/s", gt=0)
    yaw_rate_max_rad_per_s: float = pfield(unit="rad/s", gt=0)
    advance_ratio_regularisation_rps: float = pfield(unit="rev/s", gt=0)

    @property
    def resistance_coefficient_N_s2_per_m2(self) -> float:
        """k_R in R = k_R u|u|, from the towed resistance at the design speed (docs/models.md §4)."""
        return self.towed_resistance_at_design_N / self.design_speed_mps**2

    @property
    def rudder_moment_coefficient_kg_per_rad(self) -> float:
        """N_delta = rho A_r C_L,alpha x_r / 2: yaw moment per (m/s)^2 per rad of rudder."""
        return 0.5 * self.water_density_kg_per_m3 * self.rudder_area_m2 * (
            self.rudder_lift_slope_per_rad * self.rudder_arm_m
        )

    @property
    def self_propulsion_thrust_coefficient(self) -> float:
        """K_T = T / (rho n^2 D^4) of the published self-propulsion point (docs/models.md §4)."""
        n = self.self_propulsion_rpm / 60.0
        return self.self_propulsion_thrust_N / (
            self.water_density_kg_per_m3 * n * n * self.propeller_diameter_m**4
        )

    def propeller_curves(self, kind: str = "designed") -> OpenWaterCurves:
        """Open-water curves of the ``propeller`` option ``kind`` (docs/models.md §4, §8.8).

        ``designed``: the lifting-line design through the published self-propulsion point,
        torque scaled to the published eta_0; ``lifting_line``: the same calculation
        unscaled; ``b_series``: B3-30.8 at the geometric P/D. Cached per parameter set.
        """
        if kind not in PROPELLER_OPTIONS:
            raise ModelInputError("propeller", kind, f"must be one of {', '.join(PROPELLER_OPTIONS)}")
        return _curves(self, kind)


@lru_cache(maxsize=32)
def _curves(p: Explorer100Params, kind: str) -> OpenWaterCurves:
    """The curves of one option for one (hashable, frozen) parameter set."""
    if kind == "b_series":
        return WageningenB(p.blade_count, p.expanded_area_ratio, p.pitch_ratio)
    scaled = kind == "designed"
    return LiftingLineCurves(
        blade_count=p.blade_count,
        hub_ratio=p.hub_ratio,
        expanded_area_ratio=p.expanded_area_ratio,
        design_advance_ratio=p.self_propulsion_advance_ratio,
        design_thrust_coefficient=p.self_propulsion_thrust_coefficient,
        section_drag_coefficient=p.section_drag_coefficient,
        section_lift_slope_per_rad=p.section_lift_slope_per_rad,
        section_max_lift_coefficient=p.section_max_lift_coefficient,
        section_drag_rise_per_rad2=p.section_drag_rise_per_rad2,
        design_efficiency=p.self_propulsion_open_water_efficiency if scaled else None,
        name="Explorer100 designed propeller" + ("" if scaled else " (lifting line, unscaled torque)"),
        source="lifting-line design at the self-propulsion point of [Z22], docs/models.md §4"
        + ("; K_Q scaled to the published eta_0" if scaled else ""),
    )


STATES: tuple[Signal, ...] = (
    Signal("u", "m/s", "surge speed through the water"),
    Signal("n", "rev/s", "propeller speed"),
    Signal("r", "rad/s", "yaw rate"),
    Signal("psi", "rad", "heading from east, counter-clockwise"),
    Signal("x", "m", "east position"),
    Signal("y", "m", "north position"),
    Signal("delta", "rad", "rudder angle (positive turns to port, counter-clockwise)"),
)
CONTROLS: tuple[Signal, ...] = (
    Signal("I_m", "A", "motor current (torque K_t I_m)"),
    Signal("delta_rate", "rad/s", "rudder rate command"),
)
OUTPUTS: tuple[Signal, ...] = (
    Signal("advance_ratio", "-", "regularised J = V_a n / (D (n^2 + n_reg^2))"),
    Signal("thrust", "N", "open-water propeller thrust T"),
    Signal("effective_thrust", "N", "(1 - t) T"),
    Signal("prop_torque", "N m", "propeller torque Q"),
    Signal("hull_resistance", "N", "k_R u|u| (towed, fins at zero)"),
    Signal("rudder_drag", "N", "induced drag of the rudder deflection"),
    Signal("motor_torque", "N m", "K_t I_m"),
    Signal("shaft_power", "W", "motor mechanical output K_t I_m omega"),
    Signal("delivered_power", "W", "2 pi n Q, power into the propeller"),
    Signal("copper_loss", "W", "I_m^2 R"),
    Signal("friction_loss", "W", "b omega^2 (bearings, seal)"),
    Signal("thrust_power", "W", "T V_a"),
    Signal("effective_power", "W", "k_R u|u| u, towing power of the bare hull"),
    Signal("servo_power", "W", "rudder servo electrical power"),
    Signal("terminal_voltage", "V", "I_m R + K_E omega (keep <= bus_voltage_V)"),
)


def _resolve_curves(p: Explorer100Params, propeller: str | OpenWaterCurves | None) -> tuple[str, OpenWaterCurves]:
    """(option name, curves) for a ``propeller`` argument: an option name or curves."""
    if propeller is None:
        propeller = "designed"
    if isinstance(propeller, str):
        return propeller, p.propeller_curves(propeller)
    if not isinstance(propeller, OpenWaterCurves):
        raise ModelInputError(
            "explorer100_model.propeller", type(propeller).__name__,
            f"must be one of {', '.join(PROPELLER_OPTIONS)} or an OpenWaterCurves instance",
        )
    return "custom", propeller


def explorer100_model(
    params: Explorer100Params | None = None,
    *,
    smoothing_eps: float = 0.0,
    propeller: str | OpenWaterCurves | None = None,
) -> DynamicsModel:
    """The Explorer100 surge-and-heading model as CasADi functions (see module docstring).

    ``propeller``: an option of :data:`PROPELLER_OPTIONS` (default ``designed``, the
    lifting-line curves through the published self-propulsion point) or open-water curves of
    one's own (for example :class:`models.propeller.TabulatedCurves` of measured K_T, K_Q);
    the diameter, wake and thrust deduction stay those of ``params``.
    """
    p = params if params is not None else Explorer100Params.default()
    if not isinstance(p, Explorer100Params):
        raise ModelInputError("explorer100_model.params", type(p).__name__, "must be Explorer100Params")
    if isinstance(smoothing_eps, bool) or not isinstance(smoothing_eps, int | float) or not (
        math.isfinite(smoothing_eps) and smoothing_eps >= 0
    ):
        raise ModelInputError("explorer100_model.smoothing_eps", smoothing_eps, "must be a finite number >= 0")
    eps = float(smoothing_eps)
    option, curves = _resolve_curves(p, propeller)

    x, u, v_c = symbols(len(STATES), len(CONTROLS))
    speed, n, r, psi, delta = x[0], x[1], x[2], x[3], x[6]
    current, delta_rate = u[0], u[1]

    rho, D = p.water_density_kg_per_m3, p.propeller_diameter_m
    v_a = (1.0 - p.wake_fraction) * speed
    T, Q, J = thrust_torque(
        curves, v_a, n, rho_kg_per_m3=rho, diameter_m=D,
        n_reg_rps=p.advance_ratio_regularisation_rps, smoothing_eps=eps,
    )
    u2 = sqabs(speed, eps)
    omega = 2.0 * math.pi * n

    hull_R = p.resistance_coefficient_N_s2_per_m2 * u2
    c_l = p.rudder_lift_slope_per_rad * delta
    rudder_R = 0.5 * rho * p.rudder_area_m2 * p.rudder_induced_drag_factor * c_l * c_l * u2
    eff_T = (1.0 - p.thrust_deduction) * T
    motor_torque = p.motor_torque_constant_Nm_per_A * current
    friction_torque = p.motor_viscous_friction_Nm_s_per_rad * omega

    surge_mass = p.mass_kg + p.added_mass_surge_kg
    yaw_moment = (
        p.rudder_moment_coefficient_kg_per_rad * u2 * delta
        - p.yaw_damping_linear_kg_m * speed * r
        - p.yaw_damping_quadratic_kg_m2 * sqabs(r, eps)
    )
    xdot = ca.vertcat(
        (eff_T - hull_R - rudder_R) / surge_mass,
        (motor_torque - friction_torque - Q) / (2.0 * math.pi * p.rotor_inertia_kg_m2),
        yaw_moment / p.yaw_inertia_kg_m2,
        r,
        speed * ca.cos(psi) + v_c[0],
        speed * ca.sin(psi) + v_c[1],
        delta_rate,
    )

    copper = p.motor_resistance_ohm * current * current
    shaft = motor_torque * omega
    electrical = copper + shaft
    eps_p = eps * _POWER_SCALE_W
    propulsion = (
        spos(electrical, eps_p)
        - p.regeneration_efficiency * spos(-electrical, eps_p)
        + p.controller_quiescent_power_W
    )
    hinge_moment = 0.5 * rho * p.rudder_area_m2 * c_l * u2 * p.rudder_hinge_arm_m
    servo = p.servo_idle_power_W + (
        spos(hinge_moment * delta_rate, eps_p) + p.rudder_friction_torque_Nm * sabs(delta_rate, eps)
    ) / p.servo_efficiency
    hotel = ca.SX(p.hotel_power_W)
    power_terms = [propulsion + servo + hotel, propulsion, servo, hotel]

    outputs = [
        J, T, eff_T, Q, hull_R, rudder_R, motor_torque, shaft, omega * Q, copper,
        friction_torque * omega, T * v_a, hull_R * speed, servo,
        p.motor_resistance_ohm * current + p.motor_torque_constant_Nm_per_A * omega,
    ]
    f, pw, y = make_functions("explorer100", x, u, v_c, xdot, power_terms, outputs)
    inf = math.inf
    return DynamicsModel(
        id="explorer100",
        description="Explorer100 AUV, surge and heading with propeller-hull interaction (docs/models.md §4)",
        states=STATES,
        controls=CONTROLS,
        dynamics=f,
        power=pw,
        outputs=y,
        output_names=OUTPUTS,
        x_lb=(0.0, 0.0, -p.yaw_rate_max_rad_per_s, -inf, -inf, -inf, -p.rudder_max_rad),
        x_ub=(p.surge_speed_max_mps, p.propeller_speed_max_rps, p.yaw_rate_max_rad_per_s,
              inf, inf, inf, p.rudder_max_rad),
        u_lb=(0.0, -p.rudder_rate_max_rad_per_s),
        u_ub=(p.motor_current_max_A, p.rudder_rate_max_rad_per_s),
        position_index=(4, 5),
        heading_index=3,
        surge_index=0,
        params=p,
        resmooth=partial(_resmoothed, p, propeller) if eps > 0 else None,
        # n >= 0 only: the braking near rest is drag and a windmilling propeller, both at most
        # O(u) there (thrust < 0 needs J = v_a / (n D) past K_T's zero, so |T| <= C u^2)
        stops_in_finite_time=False,
        options={
            "smoothing_eps": eps,
            "propeller_option": option,
            "propeller": curves.describe(),
            "propeller_speed_unit": "rev/s",
            "resistance_calibration": "towed, 11.88 N at 3 knots (docs/models.md §4)",
        },
    )


def _resmoothed(params: Explorer100Params, propeller: str | OpenWaterCurves | None,
                smoothing_eps: float) -> DynamicsModel:
    """The model again at another smoothing width (``DynamicsModel.resmooth``)."""
    return explorer100_model(params, smoothing_eps=smoothing_eps, propeller=propeller)


# -- steady operating points -----------------------------------------------------------


@dataclass(frozen=True)
class SteadyPoint:
    """A steady straight run at a speed through the water (no current needed: u is relative)."""

    speed_mps: float
    propeller_speed_rps: float
    motor_current_A: float
    advance_ratio: float
    thrust_N: float
    required_thrust_N: float
    torque_Nm: float
    delivered_power_W: float
    electrical_power_W: dict[str, float]
    open_water_efficiency: float
    terminal_voltage_V: float

    @property
    def rpm(self) -> float:
        return 60.0 * self.propeller_speed_rps


def _eval(fn: ca.Function, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.asarray(fn(x, u, np.zeros(2))).ravel()


def _surge_accel(model: DynamicsModel, speed: float, n_rps: float) -> float:
    x = np.array([speed, n_rps, 0, 0, 0, 0, 0], dtype=float)
    return float(_eval(model.dynamics, x, np.zeros(2))[0])


def steady_straight_run(
    speed_mps: float,
    params: Explorer100Params | None = None,
    *,
    propeller: str | OpenWaterCurves | None = None,
) -> SteadyPoint:
    """Propeller speed, motor current and power for a steady straight run at ``speed_mps``.

    Solves (1 - t) T(u, n) = k_R u^2 for n (brentq on the model's own surge equation), then
    the torque balance K_t I = b omega + Q for I.
    """
    from scipy.optimize import brentq

    if not (math.isfinite(speed_mps) and speed_mps > 0):
        raise ModelInputError("steady_straight_run.speed_mps", speed_mps, "must be > 0")
    model = explorer100_model(params, propeller=propeller)
    p: Explorer100Params = model.params
    n_hi = 4.0 * p.propeller_speed_max_rps
    if _surge_accel(model, speed_mps, n_hi) <= 0:
        raise ModelInputError("steady_straight_run.speed_mps", speed_mps,
                              f"needs more than {60 * n_hi:.0f} rpm")
    n_ss = float(brentq(lambda n: _surge_accel(model, speed_mps, n), 1e-3, n_hi, xtol=1e-13))
    return _operating_point(model, speed_mps, n_ss)


def _operating_point(model: DynamicsModel, speed: float, n_rps: float) -> SteadyPoint:
    p: Explorer100Params = model.params
    x = np.array([speed, n_rps, 0, 0, 0, 0, 0], dtype=float)
    y = dict(zip((s.name for s in model.output_names), _eval(model.outputs, x, np.zeros(2)), strict=True))
    current = (y["prop_torque"] + p.motor_viscous_friction_Nm_s_per_rad * 2 * math.pi * n_rps) / (
        p.motor_torque_constant_Nm_per_A
    )
    uvec = np.array([current, 0.0])
    y = dict(zip((s.name for s in model.output_names), _eval(model.outputs, x, uvec), strict=True))
    pw = dict(zip(("total", "propulsion", "actuators", "hotel"), _eval(model.power, x, uvec), strict=True))
    return SteadyPoint(
        speed_mps=float(speed),
        propeller_speed_rps=float(n_rps),
        motor_current_A=float(current),
        advance_ratio=float(y["advance_ratio"]),
        thrust_N=float(y["thrust"]),
        required_thrust_N=float(y["hull_resistance"] / (1.0 - p.thrust_deduction)),
        torque_Nm=float(y["prop_torque"]),
        delivered_power_W=float(y["delivered_power"]),
        electrical_power_W={k: float(v) for k, v in pw.items()},
        open_water_efficiency=float(y["thrust_power"] / y["delivered_power"]),
        terminal_voltage_V=float(y["terminal_voltage"]),
    )


def steady_speed_at_rpm(
    rpm: float,
    params: Explorer100Params | None = None,
    *,
    propeller: str | OpenWaterCurves | None = None,
) -> SteadyPoint:
    """Steady straight-run speed at a held propeller speed: (1 - t) T(u, n) = k_R u^2."""
    from scipy.optimize import brentq

    if not (math.isfinite(rpm) and rpm > 0):
        raise ModelInputError("steady_speed_at_rpm.rpm", rpm, "must be > 0")
    model = explorer100_model(params, propeller=propeller)
    n = rpm / 60.0
    speed = float(brentq(lambda v: _surge_accel(model, v, n), 1e-6, 20.0, xtol=1e-13))
    return _operating_point(model, speed, n)


@dataclass(frozen=True)
class SelfPropulsionComparison:
    """The published self-propulsion point (docs/models.md §4, [Z22]) against a set of curves.

    The unprefixed values are the curves at the published rpm and J (the open-water point);
    ``self_propelled`` is where the model with these curves actually settles at that rpm,
    and :meth:`errors` compares it with ``published``. ``equivalent_pitch_ratio`` is the
    B-series P/D that would give the published thrust at the published rpm and J (same Z,
    A_E/A_0), with its eta_0 there.
    """

    rpm: float
    advance_ratio: float
    speed_mps: float
    thrust_coefficient: float
    torque_coefficient: float
    open_water_efficiency: float
    thrust_N: float
    torque_Nm: float
    delivered_power_W: float
    towed_resistance_N: float
    required_thrust_N: float
    published_thrust_coefficient: float
    published_towed_resistance_N: float
    equivalent_pitch_ratio: float | None
    equivalent_pitch_efficiency: float | None
    self_propelled: SteadyPoint
    published: dict[str, float]

    def errors(self) -> dict[str, float]:
        """Relative errors of the self-propelled point against the publication (model / published - 1)."""
        sp, pub = self.self_propelled, self.published
        return {
            "speed": sp.speed_mps / pub["speed_mps"] - 1.0,
            "thrust": sp.thrust_N / pub["thrust_N"] - 1.0,
            "advance_ratio": sp.advance_ratio / pub["advance_ratio"] - 1.0,
            "open_water_efficiency": sp.open_water_efficiency / pub["open_water_efficiency"] - 1.0,
        }


def self_propulsion_comparison(
    params: Explorer100Params | None = None,
    *,
    propeller: str | OpenWaterCurves | None = None,
    rpm: float = PUBLISHED_SELF_PROPULSION["rpm"],
    advance_ratio: float = PUBLISHED_SELF_PROPULSION["advance_ratio"],
) -> SelfPropulsionComparison:
    """Evaluate open-water curves at the published self-propulsion point (docs/models.md §4).

    V = J n D / (1 - w); T = rho n^2 D^4 K_T(J); required thrust R(V) / (1 - t) with the
    towed resistance; the published thrust implies K_T = T_pub / (rho n^2 D^4) and a towed
    resistance T_pub (1 - t). ``self_propelled`` is where the model with these curves
    actually settles at that rpm. ``propeller`` as in :func:`explorer100_model`.
    """
    from scipy.optimize import brentq

    p = params if params is not None else Explorer100Params.default()
    _, curves = _resolve_curves(p, propeller)
    n = rpm / 60.0
    rho, D = p.water_density_kg_per_m3, p.propeller_diameter_m
    speed = advance_ratio * n * D / (1.0 - p.wake_fraction)
    kt, kq = float(curves.kt(advance_ratio)), float(curves.kq(advance_ratio))
    thrust = rho * n**2 * D**4 * kt
    torque = rho * n**2 * D**5 * kq
    towed = p.resistance_coefficient_N_s2_per_m2 * speed**2
    kt_pub = PUBLISHED_SELF_PROPULSION["thrust_N"] / (rho * n**2 * D**4)

    pd_eq: float | None = None
    eta_eq: float | None = None

    def kt_at(pd: float) -> float:
        return float(WageningenB(p.blade_count, p.expanded_area_ratio, pd).kt(advance_ratio)) - kt_pub

    lo, hi = 0.5, 1.4
    if kt_at(lo) < 0 < kt_at(hi):
        pd_eq = float(brentq(kt_at, lo, hi, xtol=1e-12))
        eta_eq = float(WageningenB(p.blade_count, p.expanded_area_ratio, pd_eq).eta0(advance_ratio))

    return SelfPropulsionComparison(
        rpm=rpm,
        advance_ratio=advance_ratio,
        speed_mps=speed,
        thrust_coefficient=kt,
        torque_coefficient=kq,
        open_water_efficiency=advance_ratio * kt / (2 * math.pi * kq),
        thrust_N=thrust,
        torque_Nm=torque,
        delivered_power_W=2 * math.pi * n * torque,
        towed_resistance_N=towed,
        required_thrust_N=towed / (1.0 - p.thrust_deduction),
        published_thrust_coefficient=kt_pub,
        published_towed_resistance_N=PUBLISHED_SELF_PROPULSION["thrust_N"] * (1.0 - p.thrust_deduction),
        equivalent_pitch_ratio=pd_eq,
        equivalent_pitch_efficiency=eta_eq,
        self_propelled=steady_speed_at_rpm(rpm, p, propeller=curves),
        published=dict(PUBLISHED_SELF_PROPULSION),
    )


@dataclass(frozen=True)
class HullCheck:
    """One published propeller of [Z22] against this model's hull (docs/models.md §4).

    ``hull_speed_mps`` is where (1 - t) T_pub = k_R u^2 with the towed calibration, i.e. the
    speed the model's hull reaches with the published thrust; None where no thrust is
    published. ``implied_*`` are the advance ratio and K_T the published speed implies at the
    published rpm with this model's w, t and resistance (None where no rpm is published).
    """

    name: str
    published_speed_mps: float
    published_thrust_N: float | None
    hull_speed_mps: float | None
    towed_resistance_at_published_speed_N: float
    implied_advance_ratio: float | None
    implied_thrust_coefficient: float | None

    @property
    def speed_error(self) -> float | None:
        """hull_speed / published_speed - 1, or None."""
        return None if self.hull_speed_mps is None else self.hull_speed_mps / self.published_speed_mps - 1.0


def published_hull_checks(params: Explorer100Params | None = None) -> tuple[HullCheck, ...]:
    """The three published propellers of [Z22] against the model's hull (resistance, w, t).

    The designed and nominal-wake propellers have a published thrust at 1000 rpm, so the hull
    equilibrium speed is a check of k_R and t; the original propeller has only its speed
    (free running, rpm not published), so only the resistance there is reported.
    """
    p = params if params is not None else Explorer100Params.default()
    k_r, t, w = p.resistance_coefficient_N_s2_per_m2, p.thrust_deduction, p.wake_fraction
    rho, D = p.water_density_kg_per_m3, p.propeller_diameter_m
    cases = (("designed (effective wake)", PUBLISHED_SELF_PROPULSION),
             ("nominal-wake design", PUBLISHED_NOMINAL_WAKE_DESIGN),
             ("original propeller", PUBLISHED_ORIGINAL_PROPELLER))
    out = []
    for name, pub in cases:
        v = pub["speed_mps"]
        thrust = pub.get("thrust_N")
        rpm = pub.get("rpm")
        j = kt = None
        if rpm is not None:
            n = rpm / 60.0
            j = (1.0 - w) * v / (n * D)
            kt = k_r * v * v / (1.0 - t) / (rho * n * n * D**4)
        out.append(HullCheck(
            name=name, published_speed_mps=v, published_thrust_N=thrust,
            hull_speed_mps=None if thrust is None else math.sqrt((1.0 - t) * thrust / k_r),
            towed_resistance_at_published_speed_N=k_r * v * v,
            implied_advance_ratio=j, implied_thrust_coefficient=kt,
        ))
    return tuple(out)


CATALOG: tuple[VehicleEntry, ...] = (
    VehicleEntry(
        id="explorer100", summary="Explorer100 AUV, surge and heading with propeller-hull interaction",
        factory=explorer100_model, params_class=Explorer100Params, source="docs/models.md §4",
        controls=("I_m", "delta_rate"), planar=True, heading=True, smoothing_eps=1e-3,
        rest_states=("u", "n", "r"), propeller_states=("n",), centred_at_start=("delta",),
        options={"propeller": PROPELLER_OPTIONS},
        drag_coefficient=lambda p: p.resistance_coefficient_N_s2_per_m2, cruise_efficiency=0.63,
        cruise_note="c = k_R = 11.88 N / (1.543 m/s)^2 (docs/models.md §4); eta = drag power over the model's "
                    "propulsion power less the 2 W controller draw at 1.0-1.54 m/s with the designed propeller: "
                    "0.62-0.64 (lifting_line 0.50-0.51, b_series 0.52-0.54)."),
)
