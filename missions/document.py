"""The mission document, schema version 1, and the rules that involve more than one part.

A mission names a catalogued vehicle, the current field, the start, the timing, the
objective, the limits and exactly one geometry (a union tagged by ``type``, one module of
:mod:`missions.geometries` each). It knows nothing about CasADi or the optimizer;
:mod:`missions.build` turns it into an OCP.

Validation problems are reported all at once as a
:class:`missions.errors.MissionValidationError` whose fields are paths into the document:
the geometry appears under its type (``survey.line_spacing_m``, ``route.waypoints[3]``),
everything else under its key (``timing.duration_s``). Messages name the value and the
bound: ``"survey.line_spacing_m: -5 must be > 0 m"``.

Frames and units: positions in the local plan frame, x east and y north in metres, about
the optional geographic ``origin``; headings in degrees (or radians with ``heading_rad``)
from east, counter-clockwise; times in seconds from the mission start (``start.time`` is
the wall-clock time of t = 0, optional); speeds in m/s, power in W. The plan is planar:
``depth_m`` only sets the z recorded in exports, z = -depth.

What is not validated here, on purpose: whether the goal is reachable in the time or the
current (the planner's diagnosis answers that, with reasons), and whether a gridded current
file exists (that needs the data directory; see :mod:`missions.datafiles`).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from missions.errors import MissionValidationError, format_value
from missions.geo_positions import localise_positions
from missions.geometries import geometry_union
from missions.messages import errors_from_pydantic
from missions.schema.base import Problem, SchemaModel, raise_problems
from missions.schema.current import CurrentSpec
from missions.schema.endpoints import Origin, StartSpec
from missions.schema.limits import LimitsSpec
from missions.schema.objective import ObjectiveSpec
from missions.schema.planner import PlannerSpec
from missions.schema.timing import TimingSpec
from missions.schema.vehicle import VehicleSpec

Geometry = geometry_union()


class Mission(SchemaModel):
    """A mission document, schema version 1."""

    schema_version: Literal["1"]
    name: str = Field(min_length=1, max_length=100, pattern=r"^[\w][\w .\-]*$")
    description: str = ""
    vehicle: VehicleSpec
    current: CurrentSpec | None = None
    """None: still water."""
    origin: Origin | None = None
    start: StartSpec = Field(default_factory=StartSpec)
    timing: TimingSpec | None = None
    """Required for transit and route; optional for survey (default: free, up to 1.5 x the
    convex leg-timing optimum); station keeping and velocity tracks take their durations
    from the geometry."""
    objective: ObjectiveSpec | None = None
    """Default: energy (velocity tracks have their own; see VelocityTrackGeometry)."""
    limits: LimitsSpec = Field(default_factory=LimitsSpec)
    depth_m: float | None = Field(default=None, ge=0)
    altitude_m: float | None = Field(default=None, gt=0)
    planner: PlannerSpec | None = None
    geometry: Geometry  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _cross_field(self) -> Mission:
        raise_problems(list(_cross_field_problems(self)))
        return self

    @property
    def geometry_type(self) -> str:
        return self.geometry.type

    @property
    def duration_bound_s(self) -> float | None:
        """The longest the mission can last (s), if the document says."""
        own = self.geometry.own_duration_s
        if own is not None:
            return own
        return self.timing.upper_s if self.timing is not None else None


def _cross_field_problems(m: Mission) -> Iterable[Problem]:
    """Rules that involve more than one part of the mission; the geometry adds its own."""
    g = m.geometry
    gname = g.type
    shape = m.vehicle.entry
    vid = m.vehicle.id
    t = m.timing
    own = g.own_duration_s
    # -- timing against the geometry
    if g.requires_timing and t is None:
        yield ("timing", None, f"is required for a {gname} (mode fixed with duration_s, free with max_s, "
                               "or deadline with deadline_s)")
    if t is not None and t.mode == "free" and t.max_s is None and not g.derives_duration_bound:
        yield ("timing.max_s", None, f"is required for mode free in a {gname} (only a survey derives "
                                     "it from the leg timing)")
    if own is not None and t is not None and (t.mode != "fixed" or t.duration_s != own):
        yield ("timing", t.model_dump(exclude_none=True),
               f"a {gname} takes its duration from the geometry ({own:g} s); omit timing "
               f"or give mode fixed with duration_s {own:g}")
    # -- objective
    o = m.objective
    if o is not None:
        if not g.takes_objective:
            yield ("objective", o.model_dump(exclude_none=True),
                   f"a {gname} sets its own objective ({g.own_objective})")
        fixed = own is not None or (t is not None and t.mode == "fixed")
        if o.kind == "time" and fixed:
            yield ("objective.kind", o.kind, "'time' needs a free duration (timing mode free or deadline)")
    # -- vehicle against the geometry
    if g.vehicle_ids is not None and vid not in g.vehicle_ids:
        yield ("vehicle.id", vid, f"{vid!r}: {gname} missions use " + " or ".join(repr(v) for v in g.vehicle_ids))
    if g.needs_planar and not shape.planar:
        yield ("vehicle.id", vid, f"{vid!r} moves along x only; a {gname} needs a planar vehicle")
    if not shape.planar:
        msg = f"must be 0: {vid} is a 1-D model along x (east)"
        ys = [("start.y_m", m.start.y_m)] if m.start.y_m not in (None, 0.0) else []
        ys += [(p, y) for p, y in g.y_coordinates(m) if y != 0.0]
        for path, y in ys:
            yield (path, y, f"{format_value(y)} {msg}")
    if not shape.heading:
        start_path = "start.heading_deg" if m.start.heading_deg is not None else "start.heading_rad"
        for path, h in [(start_path, m.start.heading), *g.headings(m)]:
            if h is not None and h != 0.0:
                yield (path, h, f"{format_value(h)}: {vid} has no heading state (give 0 or omit it)")
    if m.start.speed_m_s > 0 and not shape.speed_state:
        yield ("start.speed_m_s", m.start.speed_m_s,
               f"the {vid} vehicle has no speed state (its velocity is a control); use 0")
    fs = g.fixed_start()
    if fs is not None:
        where, own_xy = fs
        given = [(v, o) for v, o in zip((m.start.x_m, m.start.y_m), own_xy, strict=True) if v is not None]
        if any(v != o for v, o in given) or m.start.speed_m_s != 0.0:
            yield ("start", m.start.model_dump(exclude_none=True, mode="json"),
                   f"a {gname} starts at rest at {where}; omit start.x_m/y_m/speed_m_s")
    # -- limits against the vehicle
    names = m.vehicle.control_names()
    for name in m.limits.controls:
        if name not in names:
            hint = difflib.get_close_matches(name, names, n=1)
            yield (f"limits.controls.{name}", name,
                   f"{name!r} is not a control of {vid}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
                   + f"; known: {', '.join(names)}")
    # -- the plan's fixed points against keep-outs and the operating area
    for path, pt in g.fixed_points(m):
        for k, zone in enumerate(m.limits.keep_out):
            if zone.contains(pt):
                yield (path, list(pt), f"{format_value(list(pt))} lies inside limits.keep_out[{k}]")
        area = m.limits.operating_area
        if area is not None and not area.contains(pt):
            yield (path, list(pt), f"{format_value(list(pt))} lies outside limits.operating_area "
                                   f"(or closer than margin_m {area.margin_m:g} m to its edge)")
    # -- a free departure is a transit's (the other geometries would ignore it)
    window = getattr(m.timing, "departure_window_s", None) if m.timing is not None else None
    if window is not None and gname != "transit":
        yield ("timing.departure_window_s", list(window),
               f"is for transits (the planner searches one straight start-to-goal plan over the window); "
               f"a {gname} leaves at t = 0")
    # -- depth and altitude
    if m.depth_m is not None and m.altitude_m is not None:
        yield ("altitude_m", m.altitude_m, "give depth_m or altitude_m, not both")
    yield from g.problems(m)


def validate_mission(data: Mapping[str, Any]) -> Mission:
    """A Mission from plain data, or a MissionValidationError listing every problem."""
    if not isinstance(data, Mapping):
        raise MissionValidationError.single("mission", type(data).__name__,
                                            "must be a mapping with schema_version, name, vehicle, geometry, ...")
    data = localise_positions(data)  # points given in lat/lon become local metres about the origin
    try:
        return Mission.model_validate(data)
    except ValidationError as exc:
        raise errors_from_pydantic(exc, Mission) from None
