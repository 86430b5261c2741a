"""JSON documents tidepath writes: versioned, plain, SI units, frames stated."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from optimizer.problem import OCP
from optimizer.result import PlanResult

PLAN_SCHEMA = "tidepath.plan/1"
FRAME = "local plan frame: x east, y north (m), z up; heading from east, counter-clockwise (rad)"


def plan_document(result: PlanResult, ocp: OCP, *, problem: str, method: str) -> dict[str, Any]:
    """plan.json: status, objective, energy, statistics, certificate and trajectory."""
    doc: dict[str, Any] = {
        "schema": PLAN_SCHEMA,
        "problem": problem,
        "method": method,
        "vehicle": ocp.model.id,
        "frame": FRAME,
        "objective_kind": ocp.objective.name,
        **result.summary(),
    }
    if result.trajectory is not None:
        traj = result.trajectory.to_dict()
        if result.costates is not None:
            traj["costates"] = {f"lambda_{s.key}": [float(v) for v in result.costates[:, i]]
                                for i, s in enumerate(ocp.model.states)}
        doc["trajectory"] = traj
    doc["current"] = ocp.current.spec() if ocp.current is not None else None
    return _finite(doc)


def _finite(v: Any) -> Any:
    """Replace non-finite floats by None so the document is strict JSON."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_finite(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def mission_json_schema(ref_template: str = "#/components/schemas/{model}") -> dict[str, Any]:
    """The mission schema (tidepath.mission/1) as JSON Schema, from the pydantic models that
    validate it, so generated clients and the OpenAPI document never drift from the validator.
    Returns the top-level schema with its definitions under ``$defs``."""
    from missions.document import Mission

    schema = Mission.model_json_schema(ref_template=ref_template)
    for spec in schema.get("$defs", {}).values():
        _lat_lon_alternative(spec)
    return schema


LAT_LON_PROPERTIES: dict[str, Any] = {
    "lat_deg": {"type": "number", "minimum": -89.0, "maximum": 89.0, "title": "Lat Deg",
                "description": "latitude (deg, WGS-84) instead of x_m/y_m: converted to the local frame about "
                               "the mission's origin, or about the mean of the given positions, which the plan "
                               "then states as its origin (docs/models.md §6.8)"},
    "lon_deg": {"type": "number", "minimum": -180.0, "maximum": 360.0, "title": "Lon Deg",
                "description": "longitude (deg, WGS-84), with lat_deg instead of x_m/y_m"},
}


def _lat_lon_alternative(spec: dict[str, Any]) -> None:
    """A point (x_m and y_m) may be given as lat_deg/lon_deg instead (missions/geo_positions.py
    converts it before validation); the schema says so, so clients and fuzzers see both forms."""
    props = spec.get("properties")
    if not isinstance(props, dict) or "x_m" not in props or "y_m" not in props:
        return
    props.update(copy.deepcopy(LAT_LON_PROPERTIES))
    required = spec.pop("required", None)
    if required and {"x_m", "y_m"} <= set(required):
        rest = [r for r in required if r not in ("x_m", "y_m")]
        if rest:
            spec["required"] = rest
        spec["oneOf"] = [{"required": ["x_m", "y_m"], "not": {"anyOf": [{"required": ["lat_deg"]},
                                                                         {"required": ["lon_deg"]}]}},
                         {"required": ["lat_deg", "lon_deg"], "not": {"anyOf": [{"required": ["x_m"]},
                                                                                 {"required": ["y_m"]}]}}]
    elif required:
        spec["required"] = required
