"""Strong-current kinds for the savings study (issue 15): a jet and a drifting eddy.

The analytic kinds of :mod:`models.currents.analytic` are steady or spatially uniform apart
from the double gyre; the savings cases also need a narrow jet crossing a transit and an eddy
that drifts across it. Both are registered like every other kind (``@register_field``; the
package scan finds this module), so missions write ``{"kind": "jet", ...}``.

Frame and units as everywhere: x east, y north (m) in the local plan frame, t in s,
velocities (east, north) in m/s, directions in degrees counter-clockwise from east.

- ``jet``: a straight jet along the unit vector d = (cos, sin)(direction_deg) through the
  point (x_m, y_m) with a Gaussian cross-section: v = peak_m_s exp(-(n / width_m)^2) d, where
  n = (p - p0) . d_perp is the signed distance from the jet's axis. Divergence-free (v varies
  only across d). Peak speed ``peak_m_s`` on the axis.
- ``drifting_vortex``: the Lamb-Oseen eddy of :class:`~models.currents.analytic.VortexCurrent`
  whose centre moves at constant velocity: c(t) = (x_m, y_m) + t (drift_east_m_s,
  drift_north_m_s); its azimuthal speed peaks at ``peak_speed_m_s`` (> 0 counter-clockwise)
  at r = 1.12091 core_radius_m. The field is the eddy's swirl only (the water carrying the
  eddy is at rest, as for an eddy propagating as a wave, e.g. a Rossby-wave eddy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from models.currents.analytic import LAMB_OSEEN_PEAK_FACTOR, MAX_PLAUSIBLE_SPEED_M_S
from models.currents.base import CurrentField, _check_spec_keys, _number, register_field


def _from_spec(cls: Any, spec: dict[str, Any], required: set[str]) -> Any:
    names = {f.name for f in fields(cls)}
    _check_spec_keys(cls.kind, spec, names, required)
    return cls(**{k: v for k, v in spec.items() if k != "kind"})


def _spec(obj: Any) -> dict[str, Any]:
    return {"kind": obj.kind, **{f.name: getattr(obj, f.name) for f in fields(obj)}}


@register_field
@dataclass(frozen=True)
class JetCurrent(CurrentField):
    """A straight Gaussian jet: peak_m_s on its axis through (x_m, y_m), flowing along direction_deg."""

    kind: ClassVar[str] = "jet"
    peak_m_s: float
    width_m: float
    x_m: float = 0.0
    y_m: float = 0.0
    direction_deg: float = 90.0

    def __post_init__(self) -> None:
        k = self.kind
        object.__setattr__(self, "peak_m_s", _number(f"current.{k}.peak_m_s", self.peak_m_s,
                                                     abs_le=MAX_PLAUSIBLE_SPEED_M_S))
        object.__setattr__(self, "width_m", _number(f"current.{k}.width_m", self.width_m, gt=0.0))
        for name in ("x_m", "y_m", "direction_deg"):
            object.__setattr__(self, name, _number(f"current.{k}.{name}", getattr(self, name)))

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.peak_m_s, self.width_m, self.x_m, self.y_m, math.radians(self.direction_deg)])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        c, s = ca.cos(p[4]), ca.sin(p[4])
        n = -(xy[0] - p[2]) * s + (xy[1] - p[3]) * c  # signed distance from the axis (left positive)
        speed = p[0] * ca.exp(-(n / p[1]) ** 2)
        return ca.vertcat(speed * c, speed * s)

    @property
    def steady(self) -> bool:
        return True

    def speed_bound(self, *args: Any, **kwargs: Any) -> float:
        """Exact: the axis speed."""
        return abs(self.peak_m_s)

    def spec(self) -> dict[str, Any]:
        return _spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> JetCurrent:
        return _from_spec(cls, spec, {"peak_m_s", "width_m"})


@register_field
@dataclass(frozen=True)
class DriftingVortexCurrent(CurrentField):
    """A Lamb-Oseen eddy whose centre drifts at constant velocity (see the module docstring)."""

    kind: ClassVar[str] = "drifting_vortex"
    x_m: float
    y_m: float
    core_radius_m: float
    peak_speed_m_s: float
    drift_east_m_s: float = 0.0
    drift_north_m_s: float = 0.0

    def __post_init__(self) -> None:
        k = self.kind
        for name in ("x_m", "y_m"):
            object.__setattr__(self, name, _number(f"current.{k}.{name}", getattr(self, name)))
        object.__setattr__(self, "core_radius_m", _number(f"current.{k}.core_radius_m", self.core_radius_m, gt=0.0))
        for name in ("peak_speed_m_s", "drift_east_m_s", "drift_north_m_s"):
            object.__setattr__(self, name, _number(f"current.{k}.{name}", getattr(self, name),
                                                   abs_le=MAX_PLAUSIBLE_SPEED_M_S))

    @property
    def circulation_m2_s(self) -> float:
        """Gamma = 2 pi r_c v_peak / 0.638173 (the Lamb-Oseen peak factor)."""
        return 2.0 * math.pi * self.core_radius_m * self.peak_speed_m_s / LAMB_OSEEN_PEAK_FACTOR

    def centre_m(self, t_s: float) -> tuple[float, float]:
        """The eddy's centre (east, north) m at time t_s."""
        return (self.x_m + self.drift_east_m_s * t_s, self.y_m + self.drift_north_m_s * t_s)

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.core_radius_m, self.circulation_m2_s,
                         self.drift_east_m_s, self.drift_north_m_s])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        dx = xy[0] - (p[0] + p[4] * t)
        dy = xy[1] - (p[1] + p[5] * t)
        s = (dx * dx + dy * dy) / (p[2] * p[2])
        # (1 - e^-s)/s is 0/0 at the centre: a Taylor branch there and a guarded denominator
        # (as VortexCurrent does), so no branch ever yields NaN or a NaN derivative.
        s_safe = ca.if_else(s > 1e-6, s, 1.0)
        h = ca.if_else(s > 1e-6, -ca.expm1(-s_safe) / s_safe, 1.0 - s / 2.0 + s * s / 6.0)
        k = p[3] / (2.0 * math.pi * p[2] * p[2]) * h
        return ca.vertcat(-k * dy, k * dx)

    @property
    def steady(self) -> bool:
        return self.drift_east_m_s == 0.0 and self.drift_north_m_s == 0.0

    def speed_bound(self, *args: Any, **kwargs: Any) -> float:
        """Exact: the eddy's peak azimuthal speed (the swirl is the whole field)."""
        return abs(self.peak_speed_m_s)

    def spec(self) -> dict[str, Any]:
        return _spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> DriftingVortexCurrent:
        return _from_spec(cls, spec, {"x_m", "y_m", "core_radius_m", "peak_speed_m_s"})
