"""Closed-form current fields: uniform, linear shear, vortex, tidal, double gyre, and sums.

Each field is a frozen dataclass whose constructor validates its numbers, registered by
``kind`` so ``field_from_spec({"kind": "vortex", ...})`` builds it. The law is written
once in CasADi (``velocity_sym``), so the optimizer gets exact first and second
derivatives and the simulator evaluates the same expression.

Frame and units (as everywhere in tidepath): x east, y north in metres in the local plan
frame; t in s; velocity (east, north) in m/s; angles counter-clockwise from east.

Magnitudes: docs/models.md §1.5 quotes 2-6 cm/s near the sea floor and 5-20 cm/s (maxima
20-40 cm/s) at mid depth; speeds above ``MAX_PLAUSIBLE_SPEED_M_S`` are refused as a
likely unit slip (cm/s typed as m/s).

References:
- Lamb-Oseen vortex: v_theta(r) = Gamma / (2 pi r) (1 - exp(-r^2 / r_c^2)); its peak
  is at r = 1.12091 r_c and equals 0.638173 Gamma / (2 pi r_c).
- Smoothed Rankine: the Vatistas (1991) family v_theta = Gamma r / (2 pi (r_c^(2n) +
  r^(2n))^(1/n)); n -> infinity is the Rankine vortex (solid body inside r_c, potential
  outside), finite n is C-infinity with its peak exactly at r_c.
- Double gyre: Shadden, Lekien and Marsden, Physica D 212 (2005) 271-304, eq. (5.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Literal

import casadi as ca
import numpy as np

from models.currents.base import (
    CurrentField,
    _check_spec_keys,
    _checked_range,
    _number,
    field_from_spec,
    register_field,
)
from models.errors import ModelInputError

MAX_PLAUSIBLE_SPEED_M_S = 10.0
"""No ocean current is faster (tidal races reach about 5 m/s); larger values are unit slips."""

M2_PERIOD_S = 12.4206012 * 3600.0
"""Period of the principal lunar semi-diurnal tide M2 (12.4206012 h = 44714.2 s)."""

LAMB_OSEEN_PEAK_S = 1.2564312086261697
"""s* = (r_peak / r_c)^2 of the Lamb-Oseen vortex: the root of exp(s) = 1 + 2 s."""

LAMB_OSEEN_PEAK_RADIUS_RATIO = math.sqrt(LAMB_OSEEN_PEAK_S)  # 1.12091
LAMB_OSEEN_PEAK_FACTOR = -math.expm1(-LAMB_OSEEN_PEAK_S) / LAMB_OSEEN_PEAK_RADIUS_RATIO
"""v_peak = LAMB_OSEEN_PEAK_FACTOR * Gamma / (2 pi r_c), about 0.638173."""


def _dataclass_from_spec(cls: Any, spec: dict[str, Any], required: set[str]) -> Any:
    """Build a flat dataclass field from its spec: unknown or missing keys are refused."""
    names = {f.name for f in fields(cls)}
    _check_spec_keys(cls.kind, spec, names, required)
    return cls(**{k: v for k, v in spec.items() if k != "kind"})


def _dataclass_spec(obj: Any) -> dict[str, Any]:
    return {"kind": obj.kind, **{f.name: getattr(obj, f.name) for f in fields(obj)}}


def _set(obj: Any, name: str, value: Any) -> None:
    """Store a validated (coerced) value on a frozen dataclass."""
    object.__setattr__(obj, name, value)


def _speed(kind: str, name: str, value: Any, *, ge: float | None = None) -> float:
    return _number(f"current.{kind}.{name}", value, ge=ge, abs_le=MAX_PLAUSIBLE_SPEED_M_S)


# --------------------------------------------------------------------------------------
@register_field
@dataclass(frozen=True)
class UniformCurrent(CurrentField):
    """The same current everywhere and always: (east_m_s, north_m_s)."""

    kind: ClassVar[str] = "uniform"
    east_m_s: float = 0.0
    north_m_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("east_m_s", "north_m_s"):
            _set(self, name, _speed(self.kind, name, getattr(self, name)))

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.east_m_s, self.north_m_s])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        return ca.vertcat(p[0], p[1])

    @property
    def steady(self) -> bool:
        return True

    def spec(self) -> dict[str, Any]:
        return _dataclass_spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> UniformCurrent:
        return _dataclass_from_spec(cls, spec, set())

    def speed_bound(self, *args: Any, **kwargs: Any) -> float:
        """Exact: the speed is the same everywhere (no box needed)."""
        return math.hypot(self.east_m_s, self.north_m_s)


# --------------------------------------------------------------------------------------
@register_field
@dataclass(frozen=True)
class ShearCurrent(CurrentField):
    """Linear shear: v = v_ref + G (xy - xy_ref), G the constant velocity gradient in 1/s.

    (east_m_s, north_m_s) is the current at the reference point (x_ref_m, y_ref_m);
    ``deast_dy_per_s`` etc. are the entries of G. The classic case u = u0 + s y is
    ``ShearCurrent(east_m_s=u0, deast_dy_per_s=s)``. Divergence is deast_dx + dnorth_dy
    (zero unless you set those); speed grows without bound away from the reference, so
    keep the plan's box in mind (``speed_bound``).
    """

    kind: ClassVar[str] = "shear"
    east_m_s: float = 0.0
    north_m_s: float = 0.0
    deast_dx_per_s: float = 0.0
    deast_dy_per_s: float = 0.0
    dnorth_dx_per_s: float = 0.0
    dnorth_dy_per_s: float = 0.0
    x_ref_m: float = 0.0
    y_ref_m: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            field = f"current.{self.kind}.{f.name}"
            value = getattr(self, f.name)
            if f.name.endswith("_m_s"):
                _set(self, f.name, _speed(self.kind, f.name, value))
            elif f.name.endswith("_per_s"):
                _set(self, f.name, _number(field, value, abs_le=1.0))  # 1/s: far beyond any ocean shear
            else:
                _set(self, f.name, _number(field, value))

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.east_m_s, self.north_m_s, self.deast_dx_per_s, self.deast_dy_per_s,
                         self.dnorth_dx_per_s, self.dnorth_dy_per_s, self.x_ref_m, self.y_ref_m])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        dx, dy = xy[0] - p[6], xy[1] - p[7]
        return ca.vertcat(p[0] + p[2] * dx + p[3] * dy, p[1] + p[4] * dx + p[5] * dy)

    @property
    def steady(self) -> bool:
        return True

    def spec(self) -> dict[str, Any]:
        return _dataclass_spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> ShearCurrent:
        return _dataclass_from_spec(cls, spec, set())


# --------------------------------------------------------------------------------------
VortexProfile = Literal["lamb_oseen", "rankine"]


def _sharpness(value: Any) -> int:
    """Vatistas exponent n: an integer in [2, 20] (n = 1 has a singular Hessian at the centre
    through s^n, and s^n overflows far out for n > 20)."""
    n = _number("current.vortex.rankine_sharpness", value, ge=2.0, le=20.0)
    if not n.is_integer():
        raise ModelInputError("current.vortex.rankine_sharpness", value, "must be an integer in [2, 20]")
    return int(n)


@register_field
@dataclass(frozen=True)
class VortexCurrent(CurrentField):
    """An axisymmetric eddy centred at (x_m, y_m); circulation_m2_s > 0 turns counter-clockwise.

    Velocity = Gamma / (2 pi r_c^2) h(r^2 / r_c^2) (-(y - y_c), x - x_c) with
    - ``lamb_oseen`` (default, preferred for optimisation): h(s) = (1 - exp(-s)) / s,
      C-infinity; peak speed 0.638173 Gamma / (2 pi r_c) at r = 1.12091 r_c;
    - ``rankine``: h(s) = (1 + s^n)^(-1/n) with n = ``rankine_sharpness`` (Vatistas
      1991), a C-infinity smoothing of the Rankine vortex (which is only C0 at r = r_c):
      peak 2^(-1/n) Gamma / (2 pi r_c) exactly at r_c; the relative departure from the
      true Rankine profile is largest at r_c (1 - 2^(-1/n), 8.3 % for n = 8) and decays
      like s^(+-n) away from it. Larger n is sharper but stiffer for IPOPT.
    Both decay like Gamma / (2 pi r) far away. Give the strength either as
    ``circulation_m2_s`` or (spec key ``peak_speed_m_s``, signed like Gamma; or
    :meth:`from_peak_speed`) as the peak azimuthal speed.
    """

    kind: ClassVar[str] = "vortex"
    x_m: float
    y_m: float
    core_radius_m: float
    circulation_m2_s: float
    profile: VortexProfile = "lamb_oseen"
    rankine_sharpness: int = 8

    def __post_init__(self) -> None:
        k = self.kind
        _set(self, "x_m", _number(f"current.{k}.x_m", self.x_m))
        _set(self, "y_m", _number(f"current.{k}.y_m", self.y_m))
        _set(self, "core_radius_m", _number(f"current.{k}.core_radius_m", self.core_radius_m, gt=0.0))
        _set(self, "circulation_m2_s", _number(f"current.{k}.circulation_m2_s", self.circulation_m2_s))
        if self.profile not in ("lamb_oseen", "rankine"):
            raise ModelInputError(f"current.{k}.profile", self.profile, "must be 'lamb_oseen' or 'rankine'")
        _set(self, "rankine_sharpness", _sharpness(self.rankine_sharpness))
        if abs(self.peak_speed_m_s) > MAX_PLAUSIBLE_SPEED_M_S:
            raise ModelInputError(f"current.{k}.circulation_m2_s", self.circulation_m2_s,
                                  f"gives a peak speed of {self.peak_speed_m_s:.3g} m/s; "
                                  f"must give |peak| <= {MAX_PLAUSIBLE_SPEED_M_S} m/s")

    @property
    def _peak_factor(self) -> float:
        """v_peak / (Gamma / (2 pi r_c)) for this profile."""
        if self.profile == "lamb_oseen":
            return LAMB_OSEEN_PEAK_FACTOR
        return 2.0 ** (-1.0 / self.rankine_sharpness)

    @property
    def peak_radius_m(self) -> float:
        """Radius of the largest azimuthal speed."""
        ratio = LAMB_OSEEN_PEAK_RADIUS_RATIO if self.profile == "lamb_oseen" else 1.0
        return ratio * self.core_radius_m

    @property
    def peak_speed_m_s(self) -> float:
        """Largest azimuthal speed (signed like the circulation: > 0 counter-clockwise)."""
        return self._peak_factor * self.circulation_m2_s / (2.0 * math.pi * self.core_radius_m)

    @classmethod
    def from_peak_speed(cls, x_m: float, y_m: float, core_radius_m: float, peak_speed_m_s: float,
                        profile: VortexProfile = "lamb_oseen", rankine_sharpness: int = 8,
                        ) -> VortexCurrent:
        """The vortex whose largest azimuthal speed is peak_speed_m_s (> 0 counter-clockwise)."""
        r_c = _number("current.vortex.core_radius_m", core_radius_m, gt=0.0)
        v = _speed("vortex", "peak_speed_m_s", peak_speed_m_s)
        n = _sharpness(rankine_sharpness)
        factor = LAMB_OSEEN_PEAK_FACTOR if profile == "lamb_oseen" else 2.0 ** (-1.0 / n)
        return cls(x_m, y_m, r_c, 2.0 * math.pi * r_c * v / factor, profile, n)

    def azimuthal_speed_m_s(self, r_m: Any) -> np.ndarray:
        """v_theta(r) in m/s (> 0 counter-clockwise), numpy, for plots and checks."""
        r = np.asarray(r_m, dtype=float)
        s = (r / self.core_radius_m) ** 2
        if self.profile == "lamb_oseen":
            h = np.where(s > 0, -np.expm1(-s) / np.where(s > 0, s, 1.0), 1.0)
        else:
            h = (1.0 + s**self.rankine_sharpness) ** (-1.0 / self.rankine_sharpness)
        return self.circulation_m2_s / (2.0 * math.pi * self.core_radius_m**2) * r * h

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.core_radius_m, self.circulation_m2_s])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        dx, dy = xy[0] - p[0], xy[1] - p[1]
        s = (dx * dx + dy * dy) / (p[2] * p[2])
        if self.profile == "lamb_oseen":
            # (1 - e^-s)/s is 0/0 at the centre: a Taylor branch there (error < s^3/24 < 1e-19),
            # and a guarded denominator so no branch ever produces NaN (or a NaN derivative).
            s_safe = ca.if_else(s > 1e-6, s, 1.0)
            h = ca.if_else(s > 1e-6, -ca.expm1(-s_safe) / s_safe, 1.0 - s / 2.0 + s * s / 6.0)
        else:
            n = self.rankine_sharpness
            h = (1.0 + s**n) ** (-1.0 / n)
        k = p[3] / (2.0 * math.pi * p[2] * p[2]) * h
        return ca.vertcat(-k * dy, k * dx)

    @property
    def steady(self) -> bool:
        return True

    def spec(self) -> dict[str, Any]:
        return _dataclass_spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> VortexCurrent:
        names = {f.name for f in fields(cls)}
        _check_spec_keys(cls.kind, spec, names | {"peak_speed_m_s"}, {"x_m", "y_m", "core_radius_m"})
        has_gamma, has_peak = "circulation_m2_s" in spec, "peak_speed_m_s" in spec
        if has_gamma == has_peak:
            raise ModelInputError("current.vortex", sorted(k for k in spec if k != "kind"),
                                  "must give exactly one of circulation_m2_s or peak_speed_m_s")
        if has_gamma:
            return cls(**{k: v for k, v in spec.items() if k != "kind"})
        rest = {k: v for k, v in spec.items() if k not in ("kind", "circulation_m2_s")}
        return cls.from_peak_speed(**rest)


# --------------------------------------------------------------------------------------
@register_field
@dataclass(frozen=True)
class TidalCurrent(CurrentField):
    """A spatially uniform, time-periodic (tidal) current.

    With theta = 2 pi t / period_s + phase_rad, d = (cos, sin)(direction_deg) the flood
    direction (counter-clockwise from east: 0 = eastward, 90 = northward) and d_perp = d
    turned 90 degrees counter-clockwise::

        v(t) = (mean_m_s + amplitude_m_s cos theta) d + minor_amplitude_m_s sin theta d_perp

    ``minor_amplitude_m_s = 0`` (default) is a rectilinear tide; otherwise the tip of v
    traces a tidal ellipse, counter-clockwise for minor_amplitude_m_s > 0. The default
    period is M2 (12.4206 h). The field is uniform in space: over a survey box of a few km
    a tide varies little; add structure with a ``sum`` of fields.
    """

    kind: ClassVar[str] = "tidal"
    amplitude_m_s: float
    direction_deg: float = 0.0
    period_s: float = M2_PERIOD_S
    phase_rad: float = 0.0
    mean_m_s: float = 0.0
    minor_amplitude_m_s: float = 0.0

    def __post_init__(self) -> None:
        k = self.kind
        _set(self, "amplitude_m_s", _speed(k, "amplitude_m_s", self.amplitude_m_s, ge=0.0))
        _set(self, "minor_amplitude_m_s", _speed(k, "minor_amplitude_m_s", self.minor_amplitude_m_s))
        _set(self, "mean_m_s", _speed(k, "mean_m_s", self.mean_m_s))
        _set(self, "direction_deg", _number(f"current.{k}.direction_deg", self.direction_deg))
        _set(self, "period_s", _number(f"current.{k}.period_s", self.period_s, gt=0.0))
        _set(self, "phase_rad", _number(f"current.{k}.phase_rad", self.phase_rad))

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.mean_m_s, self.amplitude_m_s, self.minor_amplitude_m_s, self.period_s,
                         self.phase_rad, math.radians(self.direction_deg)])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        theta = 2.0 * math.pi * t / p[3] + p[4]
        along = p[0] + p[1] * ca.cos(theta)
        across = p[2] * ca.sin(theta)
        c, s = ca.cos(p[5]), ca.sin(p[5])
        return ca.vertcat(along * c - across * s, along * s + across * c)

    @property
    def steady(self) -> bool:
        return self.amplitude_m_s == 0.0 and self.minor_amplitude_m_s == 0.0

    def _default_time_range_s(self) -> tuple[float, float]:
        return (0.0, self.period_s)

    def speed_bound(
        self,
        x_range_m: tuple[float, float] | None = None,
        y_range_m: tuple[float, float] | None = None,
        t_range_s: tuple[float, float] | None = None,
        *,
        n_xy: int = 41,
        n_t: int = 25,
    ) -> float:
        """Largest speed over t_range_s (default: one full period), sampled at 0.1 degree of
        phase or finer; the field is uniform in space, so the box is not needed."""
        t0, t1 = _checked_range("t_range_s", t_range_s if t_range_s is not None
                                else self._default_time_range_s())
        n = max(n_t, int(np.ceil(3600 * (t1 - t0) / self.period_s)) + 1)
        theta = 2.0 * math.pi * np.linspace(t0, t1, n) / self.period_s + self.phase_rad
        along = self.mean_m_s + self.amplitude_m_s * np.cos(theta)
        return float(np.max(np.hypot(along, self.minor_amplitude_m_s * np.sin(theta))))

    def spec(self) -> dict[str, Any]:
        return _dataclass_spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> TidalCurrent:
        return _dataclass_from_spec(cls, spec, {"amplitude_m_s"})


# --------------------------------------------------------------------------------------
@register_field
@dataclass(frozen=True)
class DoubleGyreCurrent(CurrentField):
    """The double-gyre benchmark (Shadden et al. 2005) scaled to metres.

    With x' = (x - x0_m) / L, y' = (y - y0_m) / L (L = ``length_m``; the gyres fill
    [0, 2L] x [0, L] from the origin (x0_m, y0_m)), a(t) = epsilon sin(omega t),
    b(t) = 1 - 2 a(t) and f = a x'^2 + b x', the stream function is
    psi = A L sin(pi f) sin(pi y') (A = ``amplitude_m_s``) and

        u = -dpsi/dy = -pi A sin(pi f) cos(pi y'),
        v =  dpsi/dx =  pi A cos(pi f) sin(pi y') df/dx'.

    It is divergence-free exactly and its peak speed is pi A (at the walls when epsilon =
    0). epsilon = 0 (or omega = 0) is steady: two counter-rotating gyres, clockwise on the
    left for A > 0. epsilon must stay below 0.5 so f stays monotone on the domain. The
    default omega is the M2 tidal frequency. Outside the domain the formula continues
    (periodic in y', a polynomial argument in x'): keep plans inside it.
    """

    kind: ClassVar[str] = "double_gyre"
    amplitude_m_s: float
    length_m: float
    epsilon: float = 0.0
    omega_rad_s: float = 2.0 * math.pi / M2_PERIOD_S
    x0_m: float = 0.0
    y0_m: float = 0.0

    def __post_init__(self) -> None:
        k = self.kind
        _set(self, "amplitude_m_s",
             _number(f"current.{k}.amplitude_m_s", self.amplitude_m_s, abs_le=MAX_PLAUSIBLE_SPEED_M_S / math.pi))
        _set(self, "length_m", _number(f"current.{k}.length_m", self.length_m, gt=0.0))
        _set(self, "epsilon", _number(f"current.{k}.epsilon", self.epsilon, ge=0.0, lt=0.5))
        _set(self, "omega_rad_s", _number(f"current.{k}.omega_rad_s", self.omega_rad_s, ge=0.0))
        _set(self, "x0_m", _number(f"current.{k}.x0_m", self.x0_m))
        _set(self, "y0_m", _number(f"current.{k}.y0_m", self.y0_m))

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.amplitude_m_s, self.length_m, self.epsilon, self.omega_rad_s,
                         self.x0_m, self.y0_m])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        A, L, eps, omega = p[0], p[1], p[2], p[3]
        xs, ys = (xy[0] - p[4]) / L, (xy[1] - p[5]) / L
        a = eps * ca.sin(omega * t)
        b = 1.0 - 2.0 * a
        f = a * xs * xs + b * xs
        df_dx = 2.0 * a * xs + b
        u = -math.pi * A * ca.sin(math.pi * f) * ca.cos(math.pi * ys)
        v = math.pi * A * ca.cos(math.pi * f) * ca.sin(math.pi * ys) * df_dx
        return ca.vertcat(u, v)

    @property
    def steady(self) -> bool:
        return self.epsilon == 0.0 or self.omega_rad_s == 0.0

    def _default_extent_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return ((self.x0_m, self.x0_m + 2.0 * self.length_m), (self.y0_m, self.y0_m + self.length_m))

    def _default_time_range_s(self) -> tuple[float, float]:
        return (0.0, 0.0) if self.steady else (0.0, 2.0 * math.pi / self.omega_rad_s)

    def spec(self) -> dict[str, Any]:
        return _dataclass_spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> DoubleGyreCurrent:
        return _dataclass_from_spec(cls, spec, {"amplitude_m_s", "length_m"})


# --------------------------------------------------------------------------------------
@register_field
@dataclass(frozen=True)
class SumCurrent(CurrentField):
    """The superposition of several fields (e.g. a mean flow + an eddy + a tide).

    The parameter vector is the concatenation of the parts' vectors, in order.
    Spec: ``{"kind": "sum", "fields": [spec, spec, ...]}``.
    """

    kind: ClassVar[str] = "sum"
    fields: tuple[CurrentField, ...]

    def __post_init__(self) -> None:
        parts = tuple(self.fields) if isinstance(self.fields, list | tuple) else None
        if not parts or not all(isinstance(f, CurrentField) for f in parts):
            raise ModelInputError("current.sum.fields", self.fields, "must be a non-empty list of current fields")
        _set(self, "fields", parts)

    def _sizes(self) -> list[int]:
        return [f.n_parameters for f in self.fields]

    def parameter_vector(self) -> np.ndarray:
        return np.concatenate([np.asarray(f.parameter_vector(), dtype=float).ravel() for f in self.fields])

    @property
    def point_dims(self) -> int:
        """3 when any part varies with depth (the planar parts then read (x, y) only)."""
        return max(f.point_dims for f in self.fields)

    def _default_depth_range_m(self) -> tuple[float, float]:
        ranges = [f._default_depth_range_m() for f in self.fields if f.point_dims == 3]
        return (min(r[0] for r in ranges), max(r[1] for r in ranges)) if ranges else (0.0, 0.0)

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        total, start = 0, 0
        for f, n in zip(self.fields, self._sizes(), strict=True):
            pt = xy if f.point_dims == 3 else ca.vertcat(xy[0], xy[1])
            total = total + f.velocity_sym(pt, t, p[start:start + n])
            start += n
        return total

    def _numeric_parts(self) -> tuple[ca.Function, ca.DM]:
        """Numeric calls sum each part's own numeric function, so a part that folds its
        parameters in (a parametric gridded field) stays fast inside a sum too."""
        parts = [f._numeric_parts() for f in self.fields]
        if all(p.numel() == f.n_parameters for f, (_, p) in zip(self.fields, parts, strict=True)):
            return super()._numeric_parts()
        fn = getattr(self, "_numeric_fn", None)
        if fn is None:
            xy, t, p0 = ca.MX.sym("xy", self.point_dims), ca.MX.sym("t"), ca.MX.sym("p", 0)
            total = sum((f_fn(xy if f.point_dims == 3 else xy[:2], t, f_p)
                         for f, (f_fn, f_p) in zip(self.fields, parts, strict=True)), ca.MX.zeros(2, 1))
            fn = ca.Function("current_numeric", [xy, t, p0], [total], ["xy", "t", "p"], ["v"])
            object.__setattr__(self, "_numeric_fn", fn)
        return fn, ca.DM.zeros(0, 1)

    @property
    def steady(self) -> bool:
        return all(f.steady for f in self.fields)

    def _default_extent_m(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        boxes = [b for b in (f._default_extent_m() for f in self.fields) if b is not None]
        if not boxes:
            return None
        return ((min(b[0][0] for b in boxes), max(b[0][1] for b in boxes)),
                (min(b[1][0] for b in boxes), max(b[1][1] for b in boxes)))

    def _default_time_range_s(self) -> tuple[float, float]:
        ranges = [f._default_time_range_s() for f in self.fields]
        return (min(r[0] for r in ranges), max(r[1] for r in ranges))

    def spec(self) -> dict[str, Any]:
        return {"kind": self.kind, "fields": [f.spec() for f in self.fields]}

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> SumCurrent:
        _check_spec_keys(cls.kind, spec, {"fields"}, {"fields"})
        parts = spec["fields"]
        if not isinstance(parts, list | tuple) or not parts:
            raise ModelInputError("current.sum.fields", parts, "must be a non-empty list of field specs")
        return cls(tuple(field_from_spec(p) for p in parts))
