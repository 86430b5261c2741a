"""The service layer: plain functions over plain data that every interface calls.

The CLI (:mod:`api.cli`), the HTTP API (:mod:`api.http`), the benchmarks and batch runs call
these and nothing below them. Mission in, plan document out; plan in, tracking report out.
The service imports no interface code (no CLI, HTTP, exports or plots), holds no global
state (the :class:`optimizer.planner.Planner` a caller passes owns the built NLPs), and its
inputs and outputs pickle, so it runs in worker processes.

- :mod:`api.service.planning` - validate, plan and re-plan missions and reference problems;
- :mod:`api.service.documents` - the versioned plan document (``tidepath.plan/1``);
- :mod:`api.service.tracking` - closed-loop tracking of a plan against a "true" vehicle;
- :mod:`api.service.simulation` - open-loop simulation and the vehicle catalogue;
- :mod:`api.service.thrusters` - the thruster study.
"""

from api.service.compare import compare_mission
from api.service.documents import PLAN_SCHEMA, mission_json_schema, plan_document
from api.service.planning import (
    OBJECTIVES,
    REFERENCE_PROBLEMS,
    PlanOutcome,
    PlanRequest,
    check_data,
    check_size,
    default_limits,
    library_dir,
    new_planner,
    normalise,
    plan_mission,
    replan,
    run_plan,
    validate_mission,
)
from api.service.simulation import SimulationRequest, run_simulation, simulation_document, vehicle_catalog
from api.service.thrusters import compare_thrusters
from api.service.tracking import track_plan
from missions.errors import MissionValidationError
from missions.loader import check_value_count, load_mission, parse_text, safe_yaml_load

__all__ = [
    "OBJECTIVES",
    "PLAN_SCHEMA",
    "REFERENCE_PROBLEMS",
    "MissionValidationError",
    "PlanOutcome",
    "PlanRequest",
    "SimulationRequest",
    "check_data",
    "check_size",
    "check_value_count",
    "compare_mission",
    "compare_thrusters",
    "default_limits",
    "library_dir",
    "load_mission",
    "mission_json_schema",
    "new_planner",
    "normalise",
    "parse_text",
    "plan_document",
    "plan_mission",
    "replan",
    "run_plan",
    "run_simulation",
    "safe_yaml_load",
    "simulation_document",
    "track_plan",
    "validate_mission",
    "vehicle_catalog",
]
