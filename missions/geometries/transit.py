"""Transit: from the start to a goal, in a fixed, free or deadline time."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any, ClassVar, Literal

from missions.geometries.base import GeometryBuild, GeometrySpec
from missions.parts import (
    build_constraints,
    build_objective,
    build_timing,
    goal_boundary,
    start_values,
)
from missions.schema.endpoints import GoalSpec
from optimizer.problem import Boundary

if TYPE_CHECKING:
    from missions.document import Mission
    from models.base import DynamicsModel
    from models.currents import CurrentField
    from optimizer.planner import Planner, PlanOptions
    from optimizer.result import PlanResult


class TransitGeometry(GeometrySpec):
    """From the start to a goal."""

    type: Literal["transit"]
    goal: GoalSpec

    requires_timing: ClassVar[bool] = True

    def fixed_points(self, mission: Mission) -> Iterable[tuple[str, tuple[float, float]]]:
        yield ("start", mission.start.xy_m)
        yield (f"{self.type}.goal", (self.goal.x_m, self.goal.y_m))

    def headings(self, mission: Mission) -> Iterable[tuple[str, float | None]]:
        g = self.goal
        yield (f"{self.type}.goal.heading_deg" if g.heading_deg is not None else f"{self.type}.goal.heading_rad",
               g.heading)

    def y_coordinates(self, mission: Mission) -> Iterable[tuple[str, float]]:
        yield (f"{self.type}.goal.y_m", self.goal.y_m)

    def build(self, mission: Mission, model: DynamicsModel, current: CurrentField | None,
              notes: list[str]) -> GeometryBuild:
        return GeometryBuild(endpoint_parts(mission, self.goal, model, current, notes))

    def plan(self, built: Any, planner: Planner, options: PlanOptions) -> PlanResult:
        """One OCP solve; with ``timing.departure_window_s`` the best departure in the window
        (optimizer/departure.py), the search's record in the plan's ``stats.extra["departure"]``."""
        timing = built.mission.timing
        window = getattr(timing, "departure_window_s", None) if timing is not None else None
        if window is None:
            return super().plan(built, planner, options)
        from optimizer.departure import plan_departure

        search = plan_departure(planner, built.ocp, window, options, guess=built.guess_hint)
        search.result.stats.extra["departure"] = search.as_dict()
        return search.result


def endpoint_parts(mission: Mission, goal: GoalSpec, model: DynamicsModel, current: CurrentField | None,
                   notes: list[str]) -> dict:
    """Start, goal, timing, objective and limits of a transit (and of a route's ends)."""
    timing = mission.timing
    assert timing is not None  # the schema requires timing (requires_timing)
    if mission.start.heading is None and model.heading_index is not None:
        notes.append("start heading not given: 0 (east)")
    return {
        "initial": Boundary(start_values(mission, model, current)),
        "final": goal_boundary(mission, model, current, goal),
        "timing": build_timing(timing),
        "objective": build_objective(mission),
        "constraints": build_constraints(mission),
    }


GEOMETRY = TransitGeometry
