"""Currents that vary with depth, and reading one at a fixed depth.

- :class:`DepthJetCurrent` (kind ``depth_jet``): horizontally uniform, steady, with a
  subsurface jet: v(depth) = v_background + v_jet exp(-((depth - core_depth_m) / width_m)^2).
  The shape of an equatorial undercurrent or a tidal shear layer; an analytic test case for
  choosing a transit's depth (docs/depth.md §5). Smooth in depth, so the NLP gets exact
  derivatives with respect to the depth state.
- :class:`AtDepth` (kind ``at_depth``): any depth-varying field read at one depth, i.e. a
  planar field. This is how a planar vehicle (whose depth only labels the exports) sees a
  3-D current file: at its mission depth.

Points of a depth-varying field are (x_east_m, y_north_m, depth_m), depth positive down; the
vertical current is 0 (the products give east and north components only).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from models.currents.analytic import MAX_PLAUSIBLE_SPEED_M_S, _dataclass_from_spec, _dataclass_spec
from models.currents.base import CurrentField, _check_spec_keys, _number, field_from_spec, register_field
from models.errors import ModelInputError

MAX_DEPTH_M = 11000.0
"""Deeper than the deepest ocean: depths beyond it are typing errors."""


@register_field
@dataclass(frozen=True)
class DepthJetCurrent(CurrentField):
    """A horizontally uniform, steady current with a Gaussian jet in depth (m/s, east/north).

    ``east_m_s``/``north_m_s``: the background at every depth; ``jet_east_m_s``/
    ``jet_north_m_s``: the jet's added velocity at its core; ``core_depth_m`` (m, positive
    down) and ``width_m`` (the depth offset where the jet has fallen to 1/e).
    """

    kind: ClassVar[str] = "depth_jet"
    east_m_s: float = 0.0
    north_m_s: float = 0.0
    jet_east_m_s: float = 0.0
    jet_north_m_s: float = 0.0
    core_depth_m: float = 50.0
    width_m: float = 20.0

    def __post_init__(self) -> None:
        k = f"current.{self.kind}"
        for name in ("east_m_s", "north_m_s", "jet_east_m_s", "jet_north_m_s"):
            object.__setattr__(self, name, _number(f"{k}.{name}", getattr(self, name),
                                                   abs_le=MAX_PLAUSIBLE_SPEED_M_S))
        object.__setattr__(self, "core_depth_m", _number(f"{k}.core_depth_m", self.core_depth_m, ge=0.0,
                                                         le=MAX_DEPTH_M))
        object.__setattr__(self, "width_m", _number(f"{k}.width_m", self.width_m, gt=0.0, le=MAX_DEPTH_M))

    @property
    def point_dims(self) -> int:
        return 3

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.east_m_s, self.north_m_s, self.jet_east_m_s, self.jet_north_m_s,
                         self.core_depth_m, self.width_m])

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        g = ca.exp(-(((xy[2] - p[4]) / p[5]) ** 2))
        return ca.vertcat(p[0] + p[2] * g, p[1] + p[3] * g)

    @property
    def steady(self) -> bool:
        return True

    def _default_depth_range_m(self) -> tuple[float, float]:
        return (max(0.0, self.core_depth_m - 3 * self.width_m), self.core_depth_m + 3 * self.width_m)

    def speed_bound(self, *args: Any, **kwargs: Any) -> float:
        """Exact over all depths: the largest of the background and the background plus the jet."""
        return float(max(np.hypot(self.east_m_s, self.north_m_s),
                         np.hypot(self.east_m_s + self.jet_east_m_s, self.north_m_s + self.jet_north_m_s)))

    def spec(self) -> dict[str, Any]:
        return _dataclass_spec(self)

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> DepthJetCurrent:
        return _dataclass_from_spec(cls, spec, set())


@register_field
class AtDepth(CurrentField):
    """A depth-varying field read at one depth (m, positive down): a planar field.

    Spec: ``{"kind": "at_depth", "depth_m": 30.0, "field": <spec of a depth-varying field>}``.
    The parameter vector is the inner field's.
    """

    kind: ClassVar[str] = "at_depth"

    def __init__(self, field: CurrentField, depth_m: float) -> None:
        if not isinstance(field, CurrentField) or field.point_dims != 3:
            raise ModelInputError("current.at_depth.field", getattr(field, "kind", field),
                                  "must be a current field that varies with depth")
        self.field = field
        self.depth_m = _number("current.at_depth.depth_m", depth_m, ge=0.0, le=MAX_DEPTH_M)
        lo, hi = field._default_depth_range_m()
        self._symbol_type = field._symbol_type  # type: ignore[misc]
        if hasattr(field, "depth_levels_m") and not lo - 1e-9 <= self.depth_m <= hi + 1e-9:
            raise ModelInputError("current.at_depth.depth_m", depth_m,
                                  f"is outside the file's depth levels [{lo:g}, {hi:g}] m")

    def parameter_vector(self) -> np.ndarray:
        return self.field.parameter_vector()

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        return self.field.velocity_sym(ca.vertcat(xy[0], xy[1], self.depth_m), t, p)

    def _numeric_parts(self) -> tuple[ca.Function, ca.DM]:
        fn, p = self.field._numeric_parts()
        folded = getattr(self, "_numeric_fn", None)
        if folded is None:
            sym = ca.MX if self._symbol_type is ca.MX else ca.SX
            xy, t, pp = sym.sym("xy", 2), sym.sym("t"), sym.sym("p", p.numel())
            folded = ca.Function("current_at_depth", [xy, t, pp], [fn(ca.vertcat(xy, self.depth_m), t, pp)],
                                 ["xy", "t", "p"], ["v"])
            self._numeric_fn = folded
        return folded, p

    @property
    def steady(self) -> bool:
        return self.field.steady

    def _default_extent_m(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        return self.field._default_extent_m()

    def _default_time_range_s(self) -> tuple[float, float]:
        return self.field._default_time_range_s()

    def spec(self) -> dict[str, Any]:
        return {"kind": self.kind, "depth_m": self.depth_m, "field": self.field.spec()}

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> AtDepth:
        _check_spec_keys(cls.kind, spec, {"depth_m", "field"}, {"depth_m", "field"})
        return cls(field_from_spec(spec["field"]), spec["depth_m"])

    def __repr__(self) -> str:
        return f"AtDepth({self.field!r}, depth_m={self.depth_m:g})"


def planar_view(field: CurrentField | None, depth_m: float) -> CurrentField | None:
    """``field`` as a planar field: a depth-varying one read at ``depth_m`` (clamped to the depths
    it describes), any other unchanged. For maps of a depth-varying current (the plot)."""
    if field is None or field.point_dims == 2:
        return field
    lo, hi = field._default_depth_range_m()
    return AtDepth(field, float(min(max(depth_m, lo), hi)) if hi > lo else max(float(depth_m), 0.0))
