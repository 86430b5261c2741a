"""Mission -> optimal-control problem: the one place where a mission document meets the models.

:func:`build_ocp` turns a validated :class:`missions.schema.Mission` into an
:class:`optimizer.problem.OCP` plus what the interfaces need beside it (a guess hint, the
z of the planar plan, the geographic origin, the geometry's own planning data and notes on
every choice made on the user's behalf). The vehicle, the current, the boundary values,
timing, objective and limits are built by :mod:`missions.parts`; what is particular to a
geometry (a route's waypoints, a survey's lawnmower and leg timing, a station's area, a
velocity track's reference) by its module in :mod:`missions.geometries`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from missions.document import Mission
from missions.errors import MissionValidationError, format_value
from missions.land import build_land
from missions.parts import (
    apply_depth,
    build_current,
    build_vehicle_model,
    depth_guess,
    depth_state_name,
    grid_coverage_notes,
    mission_depth_m,
    planar_current,
)
from missions.schema.endpoints import Origin
from models.currents import GriddedCurrent
from models.errors import ModelInputError
from optimizer.problem import OCP


@dataclass
class BuiltMission:
    """An OCP built from a mission, with what the interfaces report beside the plan."""

    ocp: OCP
    mission: Mission
    guess_hint: Any | None = None
    """An optimizer.guess.Guess for problems whose default straight-line guess is poor."""
    z_m: float | None = None
    """z of the planar plan for exports (m, negative down: z = -depth); None if unknown."""
    origin: Origin | None = None
    legs: Any | None = None
    """The geometry's own planning data (a survey's :class:`SurveyLegs`), else None."""
    notes: list[str] = field(default_factory=list)
    depth_legs: list[Any] = field(default_factory=list)
    """Passive descent and ascent legs (missions.parts.PassiveVerticalLeg) outside the planned
    horizon, for a vehicle with a depth state (docs/depth.md §4)."""

    @property
    def geometry(self) -> Any:
        """The mission's geometry (its :meth:`plan` hook plans this built mission)."""
        return self.mission.geometry


def _check_legs_clear(legs: Any, land: Any) -> None:
    """A survey's straight legs are fixed by its pattern, not optimised: one that comes closer to
    land than the margin is refused naming the leg (its turns keep clear by the constraint)."""
    pattern = getattr(legs, "pattern", None)
    if pattern is None:
        return
    field = land.obstacle
    bad = [i for i, (a, b) in enumerate(pattern.legs) if not field.segment_clear(a, b, land.margin_m)]
    if bad:
        a, b = pattern.legs[bad[0]]
        raise MissionValidationError.single(
            "survey.polygon_m", [list(map(float, a)), list(map(float, b))],
            f"{len(bad)} of the survey's {len(pattern.legs)} legs come closer than the margin {land.margin_m:g} m "
            f"to {field.label} (first: leg {bad[0]} from ({a[0]:.0f}, {a[1]:.0f}) to ({b[0]:.0f}, {b[1]:.0f}) m); "
            "shrink the survey area away from the land")


def build_ocp(mission: Mission, *, data_dir: str | Path, mission_dir: str | Path | None = None) -> BuiltMission:
    """The OCP of a mission (validated); data files are read only from ``data_dir``.

    Raises MissionValidationError for input that only the build can check (a data file
    outside data_dir or unreadable, a survey polygon the lawnmower refuses, an OCP field
    the optimizer refuses); never for an unreachable goal (the planner diagnoses that).
    """
    notes: list[str] = []
    model = build_vehicle_model(mission)
    read = build_current(mission, data_dir=data_dir, mission_dir=mission_dir)
    current = planar_current(mission, model, read, notes)  # a 3-D current at the depth of a planar vehicle
    g = mission.geometry
    gb = g.build(mission, model, current, notes)
    parts = gb.parts
    land, land_notes = build_land(mission, read, data_dir=data_dir, mission_dir=mission_dir)
    notes.extend(land_notes)
    if land is not None:
        if model.position_index is None:
            raise MissionValidationError.single("limits.land", land.obstacle.label,
                                                f"needs a vehicle with a position; {model.id} has none")
        parts["constraints"] = replace(parts["constraints"], land=land)
        _check_legs_clear(gb.extra, land)
    depth_notes, depth_legs = apply_depth(mission, model, read, parts, data_dir=data_dir, mission_dir=mission_dir)
    notes.extend(depth_notes)
    if isinstance(read, GriddedCurrent):
        notes.extend(grid_coverage_notes(read, parts))
    depth = mission_depth_m(mission)
    if depth is None and (mission.altitude_m is not None or g.altitude_hint_m()) and depth_state_name(model) is None:
        # (a vehicle with depth carries its z in the plan: its depth state)
        notes.append("z unknown: the mission gives an altitude but no depth (exports carry no z)")
    ocp = OCP(model=model, current=current, name=mission.name, **parts)
    try:
        ocp.validate()
    except ModelInputError as exc:
        raise MissionValidationError.single(exc.field, exc.value, f"{format_value(exc.value)} {exc.expected}") from exc
    guess_hint = gb.guess_hint
    if guess_hint is None and depth_state_name(model) is not None:
        guess_hint = depth_guess(ocp)
    return BuiltMission(ocp=ocp, mission=mission, guess_hint=guess_hint,
                        z_m=None if depth is None else (-float(depth) if depth else 0.0),
                        origin=mission.origin, legs=gb.extra, notes=notes, depth_legs=depth_legs)
