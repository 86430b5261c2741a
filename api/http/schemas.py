"""Request and response models of the JSON API, with the examples shown in /openapi.json.

The mission and plan documents themselves are defined elsewhere (missions.schema and
api.service.documents); here they are open objects with examples, so the OpenAPI schema never
drifts from the domain schema that validates them.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

# -- examples ---------------------------------------------------------------------------------
MISSION_EXAMPLE: dict[str, Any] = {
    "schema_version": "1",
    "name": "muv_source_transit",
    "vehicle": {"id": "muv"},
    "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
    "timing": {"mode": "fixed", "duration_s": 300.0},
    "objective": {"kind": "effort"},
    "geometry": {"type": "transit", "goal": {"x_m": 60.0, "y_m": 30.0, "heading_deg": 0.0}},
}
"""The source's mUV transit: start (0, 0) heading 0 at rest, goal (60, 30) heading 0 at rest, 300 s."""

PLAN_ID_EXAMPLE = "5f0c6b0e2c1d4b4f9a7e3d2c1b0a9f8e"

PLAN_DOCUMENT_EXAMPLE: dict[str, Any] = {
    "schema": "tidepath.plan/1",
    "vehicle": "muv",
    "status": "optimal",
    "success": True,
    "message": "converged to a local optimum within the requested tolerance",
    "diagnosis": [],
    "objective": 61.7,
    "energy_J": {"total": 1520.4, "propulsion": 410.2, "actuators": 3.1, "hotel": 1107.1},
    "energy_Wh": {"total": 0.4223},
    "stats": {"method": "collocation", "iterations": 27, "build_time_s": 0.35, "solve_time_s": 0.21},
    "trajectory": {"t_s": [0.0, 1.5, 3.0], "states": {"x": [0.0, 0.0, 0.01]}, "controls": {"i1": [0.0, 0.1, 0.2]},
                   "units": {"x": "m", "i1": "A"}},
}

INFEASIBLE_DOCUMENT_EXAMPLE: dict[str, Any] = {
    "schema": "tidepath.plan/1",
    "status": "infeasible",
    "success": False,
    "message": "no feasible plan: the goal is 6708 m away but at most 660 m can be covered in 300 s",
    "diagnosis": ["the goal is 6708 m away but at most 660 m can be covered in 300 s"],
    "trajectory": None,
}


# -- errors -------------------------------------------------------------------------------------
class FieldError(BaseModel):
    """One invalid field: its dotted path, the value given and what was expected."""

    field: str = Field(description="dotted path of the field, e.g. survey.line_spacing_m")
    value: Any = Field(None, description="the value given (JSON), if any")
    message: str = Field(description="what was wrong and the bound it broke")


class ErrorDetail(BaseModel):
    """A machine-readable error."""

    code: str = Field(description="invalid_mission, limit_exceeded, invalid_request, invalid_body, "
                                  "unsupported_media_type, not_found, not_ready, busy, body_too_large, "
                                  "method_not_allowed, interrupted, budget_exceeded, cancelled, worker_crashed, "
                                  "internal")
    message: str = Field(description="one line for a person")
    field: str | None = Field(None, description="the field or limit at fault, if one is")
    errors: list[FieldError] = Field(default_factory=list, description="every invalid field, for validation errors")


class ErrorBody(BaseModel):
    """Every error response has this shape (never a traceback)."""

    error: ErrorDetail

    model_config = ConfigDict(json_schema_extra={"examples": [{
        "error": {"code": "invalid_mission", "field": "survey.line_spacing_m",
                  "message": "survey.line_spacing_m: -5 must be > 0",
                  "errors": [{"field": "survey.line_spacing_m", "value": -5, "message": "must be > 0"}]}}]})


def error_response(description: str, example: dict[str, Any]) -> dict[str, Any]:
    """An OpenAPI ``responses`` entry for an error status with one example."""
    return {"model": ErrorBody, "description": description,
            "content": {"application/json": {"example": {"error": example}}}}


ERR_INVALID = error_response(
    "The mission is invalid (`invalid_mission`), breaks a size limit (`limit_exceeded`, the limit named in "
    "`field`), or the request is malformed (`invalid_request`). Nothing is stored.",
    {"code": "invalid_mission", "field": "timing.duration_s", "message": "timing.duration_s: -300 must be > 0",
     "errors": [{"field": "timing.duration_s", "value": -300, "message": "must be > 0"}]})
ERR_REQUEST = error_response("A query or path parameter is invalid (`invalid_request`, the parameter in `field`).",
                             {"code": "invalid_request", "field": "format",
                              "message": "format: Input should be 'csv' or 'geojson'",
                              "errors": [{"field": "format", "value": "kml",
                                          "message": "Input should be 'csv' or 'geojson'"}]})
ERR_BODY = error_response("The body does not parse as JSON or YAML (`invalid_body`; the message names the line "
                          "and column, never echoes the body).",
                          {"code": "invalid_body", "field": "body", "errors": [],
                           "message": "invalid JSON in the request body at line 1, column 12: Expecting value"})
ERR_MEDIA = error_response("The body's Content-Type is not application/json or application/yaml "
                           "(`unsupported_media_type`).",
                           {"code": "unsupported_media_type", "field": "content-type", "errors": [],
                            "message": "a mission body must be one of application/json, application/yaml, "
                                       "application/x-yaml, text/yaml; got 'text/plain'"})
ERR_NOT_FOUND = error_response("No plan has this id.",
                               {"code": "not_found", "field": "plan_id", "message": "no plan with id 'nope'"})
ERR_BUSY = error_response("Every worker is busy and the queue is full: retry after the Retry-After header (s).",
                          {"code": "busy", "message": "all 2 workers are busy and 4 solves are queued; retry in 5 s"})
ERR_TOO_LARGE = error_response("The request body is larger than the server's limit.",
                               {"code": "body_too_large", "field": "max_body_bytes",
                                "message": "request body exceeds 1048576 bytes"})
ERR_NOT_READY = error_response("The plan is still being solved, or failed, so this cannot be done yet.",
                               {"code": "not_ready", "field": "plan_id",
                                "message": "plan 5f0c... is running; poll /v1/plans/5f0c..."})
ERR_INTERNAL = error_response("An unexpected error; logged on the server. The body never carries a traceback.",
                              {"code": "internal", "message": "internal error (RuntimeError)"})


# -- plans ------------------------------------------------------------------------------------
class PlanDocument(BaseModel):
    """plan.json (schema tidepath.plan/1): status, objective, energy, statistics, certificate, trajectory."""

    model_config = ConfigDict(extra="allow", json_schema_extra={"examples": [PLAN_DOCUMENT_EXAMPLE]})

    schema_: str = Field("tidepath.plan/1", alias="schema")
    status: str = Field(description="optimal, acceptable, infeasible, iteration_limit, ...")
    success: bool
    diagnosis: list[str] = Field(default_factory=list, description="why a plan failed, when it did")
    trajectory: dict[str, Any] | None = Field(None, description="named states and controls in SI units")


class PlanCreated(BaseModel):
    """A finished plan (201). An infeasible mission is a finished plan too: see plan.status and plan.diagnosis."""

    plan_id: str
    status: str = Field(description="the plan's status (plan.status)")
    parent_id: str | None = Field(None, description="the plan this one re-planned, if any")
    latency_s: float = Field(description="request received to plan stored, on the server (s)")
    solve_s: float | None = Field(None, description="time in the planning service (s)")
    plan: PlanDocument

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"plan_id": PLAN_ID_EXAMPLE, "status": "optimal", "parent_id": None, "latency_s": 1.21, "solve_s": 1.18,
         "plan": PLAN_DOCUMENT_EXAMPLE},
        {"plan_id": PLAN_ID_EXAMPLE, "status": "infeasible", "parent_id": None, "latency_s": 0.05, "solve_s": 0.04,
         "plan": INFEASIBLE_DOCUMENT_EXAMPLE},
    ]})


class Progress(BaseModel):
    """The solver's last reported iteration (with ``report_progress`` on)."""

    iteration: int = Field(description="IPOPT iteration within the current solve")
    value: float | None = Field(None, description="the objective at that iteration, in the mission's units "
                                                  "(J for energy, s for time)")
    solve: int = Field(1, description="which solve of the plan this is (the convergence ladder, refinement "
                                      "rounds and survey transitions each solve once or more), counted from 1")


class JobStatus(BaseModel):
    """A plan that is not (yet) a document: queued, running, or failed."""

    plan_id: str
    job_id: str = Field(description="the same as plan_id: one job per plan")
    status: Literal["running", "failed"]
    state: Literal["queued", "running", "failed"]
    poll: str = Field(description="where to GET the plan")
    parent_id: str | None = None
    queued_at: str | None = None
    started_at: str | None = None
    finished_at: str | None = None
    progress: Progress | None = None
    error: ErrorDetail | None = Field(None, description="why the job failed")

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"plan_id": PLAN_ID_EXAMPLE, "job_id": PLAN_ID_EXAMPLE, "status": "running", "state": "running",
         "poll": f"/v1/plans/{PLAN_ID_EXAMPLE}", "queued_at": "2026-05-01T12:00:00+00:00",
         "started_at": "2026-05-01T12:00:00.2+00:00", "progress": {"iteration": 14, "value": 62.3}},
        {"plan_id": PLAN_ID_EXAMPLE, "job_id": PLAN_ID_EXAMPLE, "status": "failed", "state": "failed",
         "poll": f"/v1/plans/{PLAN_ID_EXAMPLE}", "finished_at": "2026-05-01T12:03:00+00:00",
         "error": {"code": "interrupted", "message": "interrupted by a server restart"}},
    ]})


class ReplanRequest(BaseModel):
    """The vehicle's state now, the mission time now, and optionally a new current forecast."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {"state": {"u": 0.21, "w": 0.0, "r": 0.001, "theta": 0.35, "x": 29.8, "y": 14.1}, "time_s": 150.0,
         "current": {"kind": "uniform", "east_m_s": 0.05, "north_m_s": 0.0}}]})

    state: dict[str, Annotated[float, Field(allow_inf_nan=False)]] = Field(
        description="state name -> value in SI units (names as in the plan's trajectory.states)")
    time_s: Annotated[float, Field(ge=0, allow_inf_nan=False)] = Field(description="mission time now (s)")
    current: dict[str, Any] | None = Field(None, description="a new current spec, as in a mission")


# -- other routes ---------------------------------------------------------------------------
class ValidationResult(BaseModel):
    """A valid mission, normalised (defaults filled in)."""

    valid: Literal[True] = True
    mission: dict[str, Any]

    model_config = ConfigDict(json_schema_extra={"examples": [{"valid": True, "mission": MISSION_EXAMPLE}]})


class VehiclesResponse(BaseModel):
    """The vehicle catalogue: every vehicle with its signals, bounds and parameters (value, unit, provenance)."""

    vehicles: list[dict[str, Any]]

    model_config = ConfigDict(json_schema_extra={"examples": [{"vehicles": [
        {"id": "muv", "summary": "micro-UUV of the source", "source": "source, Appendix A", "takes_thruster": False,
         "parameters": [{"name": "hull_diameter_m", "value": 0.1524, "unit": "m", "source": "docs/models.md §1.1",
                         "estimate": False}]}]}]})


class DatabaseHealth(BaseModel):
    """Whether the store answers."""

    ok: bool
    backend: str


class WorkerHealth(BaseModel):
    """The solver pool."""

    busy: int = Field(description="workers solving now")
    total: int = Field(description="worker threads")
    queued: int = Field(description="accepted solves waiting for a worker")
    queue_size: int = Field(description="how many may wait before 503")


class HealthResponse(BaseModel):
    """Liveness and readiness: 200 when the database answers, else 503 with the same body."""

    status: Literal["ok", "degraded"]
    version: str
    database: DatabaseHealth
    workers: WorkerHealth

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"status": "ok", "version": "0.1.0", "database": {"ok": True, "backend": "sqlite"},
         "workers": {"busy": 1, "total": 2, "queued": 0, "queue_size": 4}}]})


# -- batches ------------------------------------------------------------------------------------
class BatchAccepted(BaseModel):
    """A batch accepted (or resumed): poll its status at ``poll``."""

    batch_id: str = Field(description="the batch's id: a hash of its kind and its tasks' content keys")
    kind: Literal["batch", "ensemble", "fleet"]
    state: Literal["running"]
    tasks: int = Field(description="plans in the batch (duplicates by content counted once)")
    poll: str = Field(description="GET this for the batch's status and results")


class BatchStatus(BaseModel):
    """A batch's state, counts, NLP cache hit rate and one row per task (open object: see docs/batch.md)."""

    model_config = ConfigDict(extra="allow")
    batch_id: str
    kind: Literal["batch", "ensemble", "fleet"]
    state: Literal["running", "done", "failed", "interrupted"]
    tasks: int
    done: int
    failed: int
    pending: int
    succeeded: int
    total_energy_J: float | None = None
    cache: dict[str, Any] = Field(default_factory=dict, description="lookups, hits, hit_rate, plan_reuse_rate, workers")
    results: list[dict[str, Any]] = Field(default_factory=list, description="key, label, axes, state, status, "
                                          "objective, energy_J, plan (URL)")
