"""Path limits: power, speed, control bounds, keep-out zones and the operating area."""

from __future__ import annotations

import math
from collections.abc import Sequence

from pydantic import Field, field_validator, model_validator

from missions.schema.base import XY, Polygon, Problem, SchemaModel, bound_text, raise_problems
from missions.schema.polygons import distance_to_polygon_edge_m, point_in_polygon, polygon_problems


class CircleSpec(SchemaModel):
    center_m: XY
    radius_m: float = Field(gt=0)


class KeepOutSpec(SchemaModel):
    """One keep-out zone: ``{circle: {center_m, radius_m}}`` or ``{polygon: [[x, y], ...]}``
    (convex, either orientation)."""

    circle: CircleSpec | None = None
    polygon: Polygon | None = None

    @model_validator(mode="after")
    def _check(self) -> KeepOutSpec:
        if (self.circle is None) == (self.polygon is None):
            raise_problems([("", None, "give exactly one of circle or polygon")])
        if self.polygon is not None:
            raise_problems([(f"polygon{p}", v, m) for p, v, m in polygon_problems(self.polygon, convex=True)])
        return self

    def contains(self, p: Sequence[float]) -> bool:
        if self.circle is not None:
            c = self.circle
            return math.hypot(p[0] - c.center_m[0], p[1] - c.center_m[1]) < c.radius_m
        return point_in_polygon(p, self.polygon or []) and \
            distance_to_polygon_edge_m(p, self.polygon or []) > 1e-9


class OperatingAreaSpec(SchemaModel):
    """Stay inside a convex polygon, at least margin_m from its edges."""

    polygon: Polygon
    margin_m: float = Field(default=0.0, ge=0)

    @field_validator("polygon")
    @classmethod
    def _polygon(cls, v: Polygon) -> Polygon:
        raise_problems(polygon_problems(v, convex=True))
        return v

    def contains(self, p: Sequence[float]) -> bool:
        return point_in_polygon(p, self.polygon) and \
            distance_to_polygon_edge_m(p, self.polygon) >= self.margin_m - 1e-9


class BathymetrySpec(SchemaModel):
    """A seabed grid (GEBCO-style NetCDF: ``elevation`` m, positive up, on lat/lon) in the data
    directory; where the seabed is shallower than the mission depth plus ``clearance_m`` the
    cells are kept out like land (models/bathymetry.py)."""

    path: str = Field(min_length=1, max_length=1024)
    """Relative to the mission file's directory or to the data directory; never outside it."""
    variable: str | None = Field(default=None, min_length=1, max_length=200)
    """The seabed variable, when discovery by standard_name or name is not enough."""
    clearance_m: float = Field(default=5.0, ge=0, le=1e4)
    """Least water under the vehicle (m): seabed within depth + clearance is an obstacle."""

    @field_validator("path")
    @classmethod
    def _path(cls, v: str) -> str:
        if "\x00" in v:
            raise_problems([("", v, "must not contain NUL characters")])
        return v


class LandSpec(SchemaModel):
    """Land and shallow seabed as keep-out regions (docs/models.md §6.9).

    Without this section the current file's land (the cells it has no data for, read as zero
    current under ``fill_nan: zero``) is kept out with no margin. ``from_current: false`` plans
    through them (stated in the plan's notes); ``bathymetry`` adds the seabed."""

    from_current: bool = True
    bathymetry: BathymetrySpec | None = None
    margin_m: float = Field(default=0.0, ge=0, le=1e5)
    """Least distance (m) between the plan and land or shallow seabed."""


class DepthSpec(SchemaModel):
    """Depth for a vehicle with a depth state (abe_3d; docs/depth.md §4). Depths in m, positive
    down (the plan frame's z is -depth). Start and goal default to the mission's ``depth_m``."""

    start_m: float | None = Field(default=None, ge=0, le=11000)
    goal_m: float | None = Field(default=None, ge=0, le=11000)
    band_m: tuple[float, float] | None = None
    """[shallowest, deepest] depth (m) along the whole path: bounds on the depth state."""
    descent: bool = False
    """Add the passive descent on the descent weight from the surface to the start depth
    ([W91]: thrusters idle, the weight's pull against the heave drag); its time is reported."""
    ascent: bool = False
    """Add the passive ascent from the goal depth to the surface after dropping the ascent weight."""
    choose: bool = False
    """The path chooses its depth within ``band_m``: the start and goal depths are free, not
    boundary values (docs/depth.md §5); with a current that varies with depth the planner
    flies where it costs least. Needs band_m; not with start_m, goal_m, descent or ascent."""

    @model_validator(mode="after")
    def _check(self) -> DepthSpec:
        p: list[Problem] = []
        if self.choose:
            if self.band_m is None:
                p.append(("band_m", None, "is required with choose: true (the depths to choose from)"))
            for name in ("start_m", "goal_m"):
                if getattr(self, name) is not None:
                    p.append((name, getattr(self, name), "cannot be given with choose: true (the depth is free)"))
            for name in ("descent", "ascent"):
                if getattr(self, name):
                    p.append((name, True, "is not supported with choose: true yet (the passive leg's length is "
                                          "known only after the plan): give start_m/goal_m instead"))
        if self.band_m is not None:
            lo, hi = self.band_m
            if not 0 <= lo <= hi:
                p.append(("band_m", list(self.band_m), f"[{lo:g}, {hi:g}]: need 0 <= shallowest <= deepest (m)"))
            for name in ("start_m", "goal_m"):
                v = getattr(self, name)
                if v is not None and not lo <= v <= hi:
                    p.append((name, v, f"{v:g} m lies outside band_m [{lo:g}, {hi:g}] m"))
        raise_problems(p)
        return self


class AltitudeSpec(SchemaModel):
    """Hold the altitude above the seabed within a band along the path (docs/depth.md §3): the
    seabed of a GEBCO-style grid (``elevation`` m, positive up) as a smooth B-spline of (x, y)."""

    bathymetry: BathymetrySpec
    """The seabed grid (its ``clearance_m`` is not used here: the band is the clearance)."""
    band_m: tuple[float, float]
    """[lowest, highest] altitude above the seabed (m), e.g. [18, 22] for 20 +/- 2 m photography."""

    @model_validator(mode="after")
    def _check(self) -> AltitudeSpec:
        lo, hi = self.band_m
        if not 0 <= lo <= hi:
            raise_problems([("band_m", list(self.band_m), f"[{lo:g}, {hi:g}]: need 0 <= lowest <= highest (m)")])
        return self


class LimitsSpec(SchemaModel):
    """Path limits; they tighten the model's own bounds, never loosen them."""

    max_power_W: float | None = Field(default=None, gt=0)
    max_speed_m_s: float | None = Field(default=None, gt=0)
    min_speed_m_s: float | None = Field(default=None, ge=0)
    min_turn_radius_m: float | None = Field(default=None, gt=0)
    """Turn no tighter than this (m): |turn rate| x radius <= speed through the water (vehicles
    with a heading). Off by default: ABE's energy-optimal turns slow down and pivot on the
    athwartship thrusters, which a radius forbids (docs/models.md §2.1)."""
    controls: dict[str, tuple[float, float]] = Field(default_factory=dict)
    """Control bounds by control name: {I_net: [-1.0, 1.0]} (units of the control)."""
    keep_out: list[KeepOutSpec] = Field(default_factory=list)
    operating_area: OperatingAreaSpec | None = None
    land: LandSpec | None = None
    depth: DepthSpec | None = None
    """Start, goal and band of the depth, and the passive descent and ascent (vehicles with depth)."""
    altitude: AltitudeSpec | None = None
    """An altitude band above a bathymetry grid (vehicles with depth)."""

    @model_validator(mode="after")
    def _check(self) -> LimitsSpec:
        p: list[Problem] = []
        if self.min_speed_m_s is not None and self.max_speed_m_s is not None \
                and self.min_speed_m_s > self.max_speed_m_s:
            p.append(("min_speed_m_s", self.min_speed_m_s,
                      bound_text(self.min_speed_m_s, "<=", self.max_speed_m_s, "m/s") + " (max_speed_m_s)"))
        for name, (lo, hi) in self.controls.items():
            if lo > hi:
                p.append((f"controls.{name}", [lo, hi], f"[{lo:g}, {hi:g}]: the lower bound must be <= the upper"))
        raise_problems(p)
        return self
