"""The routes of the JSON API: thin over the planning service (no planning logic here).

Status codes
------------
- ``POST /v1/plans``: 201 with the plan when it is ready within the sync wait
  (``settings.sync_timeout_s``, or less with ``?wait_s=``), else 202 with the job to poll;
  422 invalid mission or size limit; 413 body too large; 503 + Retry-After when the pool is full.
- ``GET /v1/plans/{id}``: 200 with plan.json (the exact bytes first returned) when done;
  **202** with a job status while queued or running (so a poller loops while it sees 202);
  200 with ``{"status": "failed", "error": ...}`` when the job failed; 404 unknown id.
- ``GET /v1/plans/{id}/trajectory?format=csv|geojson``: 200 text/csv or application/geo+json;
  409 while not done; 404 unknown id or a plan without a trajectory (infeasible).
- ``POST /v1/plans/{id}/replan``: as POST /v1/plans, the new plan with its own id, its
  ``parent_id`` and ``latency_s``; 409 if the parent is not done.
- ``POST /v1/missions/validate``: 200 ``{"valid": true, "mission": ...}`` or 422.
- ``GET /v1/vehicles``: 200. ``GET /health``: 200, or 503 when the database does not answer.

Every error body is ``{"error": {"code", "message", "field", "errors"}}``.
"""

from __future__ import annotations

import asyncio
import json
import time
import uuid
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from api.http.jobs import Job, JobManager, PoolBusyError, TaskFailedError, input_error
from api.http.schemas import (
    ERR_BODY,
    ERR_BUSY,
    ERR_INTERNAL,
    ERR_INVALID,
    ERR_MEDIA,
    ERR_NOT_FOUND,
    ERR_NOT_READY,
    ERR_REQUEST,
    ERR_TOO_LARGE,
    MISSION_EXAMPLE,
    PLAN_ID_EXAMPLE,
    HealthResponse,
    JobStatus,
    PlanCreated,
    PlanDocument,
    ReplanRequest,
    ValidationResult,
    VehiclesResponse,
)
from api.http.settings import Settings
from api.http.solve_tasks import SolveTask
from api.http.store import PlanRecord, PlanStore
from api.service import MissionValidationError, parse_text
from models.errors import ModelInputError


class ApiError(Exception):
    """An error the API answers with: status, machine-readable code, message, field, errors, headers."""

    def __init__(self, status: int, code: str, message: str, *, field: str | None = None,
                 errors: list[dict[str, Any]] | None = None, headers: dict[str, str] | None = None) -> None:
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        self.errors = errors or []
        self.headers = headers
        super().__init__(message)

    @classmethod
    def from_detail(cls, status: int, detail: dict[str, Any]) -> ApiError:
        """From an error dict (as made by api.http.jobs.input_error)."""
        return cls(status, str(detail.get("code", "internal")), str(detail.get("message", "")),
                   field=detail.get("field"), errors=detail.get("errors"))

    def body(self) -> dict[str, Any]:
        """The JSON body."""
        return {"error": {"code": self.code, "message": self.message, "field": self.field, "errors": self.errors}}

    def response(self) -> JSONResponse:
        """The JSON response."""
        return JSONResponse(self.body(), status_code=self.status, headers=self.headers)


@dataclass
class AppContext:
    """Everything a request needs; lives on ``app.state.ctx`` (no globals)."""

    settings: Settings
    store: PlanStore
    jobs: JobManager
    service: Any
    version: str
    catalog: list[dict[str, Any]] | None = field(default=None)


def get_ctx(request: Request) -> AppContext:
    """The app's context."""
    return request.app.state.ctx  # type: ignore[no-any-return]


router = APIRouter()

PlanId = Annotated[str, Path(description="the plan's id (as returned by POST /v1/plans)",
                             examples=[PLAN_ID_EXAMPLE], max_length=64)]

MISSION_EXAMPLES = {
    "source_transit": {"summary": "the source's mUV transit (300 s, effort)", "value": MISSION_EXAMPLE},
    "unreachable": {"summary": "a goal too far for the time: answered 201 with status infeasible",
                    "value": {**MISSION_EXAMPLE, "geometry": {"type": "transit", "goal": {"x_m": 6000.0,
                                                                                        "y_m": 3000.0}}}},
    "invalid": {"summary": "an invalid mission: answered 422 naming the field",
                "value": {**MISSION_EXAMPLE, "timing": {"mode": "fixed", "duration_s": -300.0}}},
    "too_long": {"summary": "over a size limit: answered 422 limit_exceeded naming max_duration_s",
                 "value": {**MISSION_EXAMPLE, "timing": {"mode": "fixed", "duration_s": 1.0e6}}},
}
MISSION_MEDIA_TYPES = ("application/json", "application/yaml", "application/x-yaml", "text/yaml")
MISSION_BODY_OPENAPI: dict[str, Any] = {"requestBody": {
    "required": True,
    "description": "a mission (schema tidepath.mission/1) as JSON or YAML (aliases limited, see docs)",
    "content": {
        "application/json": {"schema": {"$ref": "#/components/schemas/Mission"},
                             "examples": MISSION_EXAMPLES},
        "application/yaml": {"schema": {"$ref": "#/components/schemas/Mission"}},
    },
}}
"""The mission body in OpenAPI: the pydantic Mission model (added to the components by the app)."""


async def read_mission(request: Request) -> dict[str, Any]:
    """The request's mission as plain data, from a JSON or YAML body.

    400 ``invalid_body`` when the body does not parse (the message names the line, never echoes
    the body), 415 for another media type, 422 when it is not a mapping or holds more values
    than any mission can (checked before schema validation, whose cost grows with the keys)."""
    ctype = (request.headers.get("content-type") or "application/json").split(";")[0].strip().lower()
    if ctype not in MISSION_MEDIA_TYPES:
        raise ApiError(415, "unsupported_media_type", f"a mission body must be one of "
                       f"{', '.join(MISSION_MEDIA_TYPES)}; got {ctype[:80]!r}", field="content-type")
    raw = await request.body()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ApiError(400, "invalid_body", "the body is not UTF-8 text", field="body") from None
    kind = "json" if ctype == "application/json" else "yaml"
    try:
        data = await run_in_threadpool(parse_text, text, kind=kind, source="the request body")
    except MissionValidationError as exc:
        refused = "values" in str(exc) and "refused" in str(exc)
        raise ApiError(422 if refused else 400, "invalid_mission" if refused else "invalid_body", str(exc),
                       field="mission" if refused else "body") from None
    if not isinstance(data, dict):
        raise ApiError(422, "invalid_mission", f"the mission must be a mapping (an object), not "
                       f"{type(data).__name__}", field="mission")
    return data


RUNNING = {"model": JobStatus, "description": "Not finished within the wait: the job to poll (Location header)."}


# -- helpers ---------------------------------------------------------------------------------
def _json_text(status: int, text: str, headers: dict[str, str] | None = None) -> Response:
    return Response(content=text.encode("utf-8"), status_code=status, media_type="application/json",
                    headers=headers)


def _created_body(job: Job, *, latency_s: float) -> str:
    """The 201 body with the stored document text embedded verbatim (so GET returns the same bytes)."""
    head = json.dumps({"plan_id": job.id, "status": job.status, "parent_id": job.parent_id,
                       "latency_s": latency_s, "solve_s": job.solve_s}, separators=(",", ":"))
    return f'{head[:-1]},"plan":{job.document}}}'


def _dump_mission(data: dict[str, Any]) -> str:
    try:
        return json.dumps(data, allow_nan=False, separators=(",", ":"), ensure_ascii=False)
    except ValueError:
        raise ApiError(422, "invalid_mission", "mission: contains NaN or Infinity, which JSON does not allow",
                       field="mission") from None


async def _validate(ctx: AppContext, data: dict[str, Any]) -> Any:
    """The validated mission; 422 invalid_mission (schema, or a data file outside the data directory) or
    limit_exceeded (a size limit; the message names it). Nothing is written."""
    try:
        mission = await run_in_threadpool(ctx.service.validate_mission, data)
    except (ModelInputError, ValidationError) as exc:
        raise ApiError.from_detail(422, input_error(exc)) from None
    try:
        await run_in_threadpool(ctx.service.check_data, mission, ctx.settings.data_dir)
    except (ModelInputError, ValidationError) as exc:
        raise ApiError.from_detail(422, input_error(exc)) from None
    try:
        await run_in_threadpool(ctx.service.check_limits, mission, ctx.settings.limits, ctx.settings.data_dir)
    except (ModelInputError, ValidationError) as exc:
        raise ApiError.from_detail(422, input_error(exc, "limit_exceeded")) from None
    return mission


def _submit(ctx: AppContext, job: Job, task: SolveTask, prefer: int | None = None) -> None:
    try:
        ctx.jobs.submit(job, task, prefer=prefer)
    except PoolBusyError as exc:
        retry = ctx.settings.retry_after_s
        raise ApiError(503, "busy", f"{exc}; retry in {retry} s", headers={"Retry-After": str(retry)}) from None


def _poll(plan_id: str) -> str:
    return f"/v1/plans/{plan_id}"


def _status_body(rec: PlanRecord, job: Job | None) -> dict[str, Any]:
    state = rec.job_state or "failed"
    started = rec.started_at
    if job is not None and state == "queued" and job.started_at is not None:
        state, started = "running", job.started_at.isoformat()
    body = JobStatus(plan_id=rec.id, job_id=rec.id, status="failed" if state == "failed" else "running",
                     state=state if state in ("queued", "running") else "failed",  # type: ignore[arg-type]
                     poll=_poll(rec.id), parent_id=rec.parent_id, queued_at=rec.queued_at, started_at=started,
                     finished_at=rec.finished_at, progress=job.progress if job is not None else None,
                     error=rec.job_error)
    return body.model_dump(mode="json")


def _accepted(job: Job) -> JSONResponse:
    state = "running" if job.started_at is not None else "queued"
    body = JobStatus(plan_id=job.id, job_id=job.id, status="running", state=state, poll=_poll(job.id),
                     parent_id=job.parent_id, queued_at=job.queued_at.isoformat(),
                     started_at=job.started_at.isoformat() if job.started_at else None, progress=job.progress)
    return JSONResponse(body.model_dump(mode="json"), status_code=202,
                        headers={"Location": _poll(job.id), "Retry-After": "1"})


async def _finish_or_accept(ctx: AppContext, job: Job, wait_s: float, t0: float) -> Response:
    """201 with the plan if it ends within ``wait_s``, else 202 (the job is then written to the store)."""
    done = await ctx.jobs.wait(job, wait_s)
    if not done and await run_in_threadpool(ctx.jobs.announce, job):
        return _accepted(job)
    if not job.done:
        raise ApiError(500, "internal", "internal error: the solve ended without an outcome (see the server log)")
    if job.error is not None:
        status = 422 if job.error.get("code") in ("invalid_mission", "limit_exceeded") else 500
        raise ApiError.from_detail(status, job.error)
    await run_in_threadpool(ctx.jobs.record_finished, job)
    return _json_text(201, _created_body(job, latency_s=time.perf_counter() - t0), headers={"Location": _poll(job.id)})


def _wait_s(ctx: AppContext, wait_s: float | None) -> float:
    limit = ctx.settings.sync_timeout_s
    return limit if wait_s is None else min(wait_s, limit)


async def _record(ctx: AppContext, plan_id: str) -> PlanRecord:
    rec = await run_in_threadpool(ctx.store.get, plan_id)
    if rec is None:
        raise ApiError(404, "not_found", f"no plan with id {plan_id!r}", field="plan_id")
    return rec


def _new_id() -> str:
    return uuid.uuid4().hex


WaitS = Annotated[float | None, Query(ge=0, description="wait at most this long (s) before answering 202; "
                                      "capped at the server's sync timeout")]


# -- routes --------------------------------------------------------------------------------
@router.post("/v1/plans", tags=["plans"], status_code=201, response_model=PlanCreated,
             summary="Plan a mission",
             response_description="The plan, finished within the wait (an infeasible plan is a finished plan).",
             openapi_extra=MISSION_BODY_OPENAPI,
             responses={202: RUNNING, 400: ERR_BODY, 413: ERR_TOO_LARGE, 415: ERR_MEDIA, 422: ERR_INVALID,
                        500: ERR_INTERNAL, 503: ERR_BUSY})
async def create_plan(
    request: Request,
    method: Annotated[Literal["collocation", "shooting", "sweep", "bvp"] | None,
                      Query(description="collocation (default), shooting, sweep or bvp")] = None,
    objective: Annotated[Literal["effort", "energy", "time"] | None,
                         Query(description="override the mission's objective: effort, energy, time")] = None,
    solver: Annotated[Literal["ipopt", "fatrop"] | None,
                      Query(description="override the mission's planner.solver: ipopt (default) or fatrop")] = None,
    wait_s: WaitS = None,
) -> Response:
    """Validate and plan a mission. Answers 201 with the plan if it is ready within the sync wait, else 202
    with a job to poll at GET /v1/plans/{id}. Invalid missions and size limits answer 422 and store nothing."""
    t0 = time.perf_counter()
    ctx = get_ctx(request)
    mission = await read_mission(request)
    mission_text = _dump_mission(mission)
    await _validate(ctx, mission)
    job = Job(id=_new_id(), mission=mission_text, parent_id=None,
              request=json.dumps({"method": method, "objective": objective, "solver": solver}))

    task = SolveTask("plan", job.id, {"mission": mission, "data_dir": str(ctx.settings.data_dir), "method": method,
                                      "objective": objective, "solver": solver})
    _submit(ctx, job, task)
    return await _finish_or_accept(ctx, job, _wait_s(ctx, wait_s), t0)


@router.get("/v1/plans/{plan_id}", tags=["plans"], response_model=PlanDocument | JobStatus, summary="Get a plan",
            response_description="plan.json, byte-identical to the plan first returned (also after a restart); "
                                 "or, for a failed job, its status with the error.",
            responses={202: {"model": JobStatus, "description": "Still queued or running: poll again."},
                       404: ERR_NOT_FOUND, 422: ERR_REQUEST})
async def get_plan(request: Request, plan_id: PlanId) -> Response:
    """plan.json of a finished plan (200); a job status while it is queued or running (202) or when it
    failed (200, status "failed", with the error, e.g. "interrupted by a server restart")."""
    ctx = get_ctx(request)
    rec = await _record(ctx, plan_id)
    if rec.document is not None:
        return _json_text(200, rec.document)
    body = _status_body(rec, ctx.jobs.running(plan_id))
    if body["status"] == "running":
        return JSONResponse(body, status_code=202, headers={"Retry-After": "1"})
    return JSONResponse(body, status_code=200)


EVENTS_POLL_S = 0.25
EVENTS_KEEPALIVE_S = 15.0


@router.get("/v1/plans/{plan_id}/events", tags=["plans"], summary="Follow a plan's job as server-sent events",
            response_class=Response,
            responses={200: {"description": "text/event-stream: `progress` events (the job status, with the "
                                            "solver's progress when reported) whenever it changes, then one "
                                            "`done` (plan_id, status) or `failed` (the error) and the stream ends.",
                             "content": {"text/event-stream": {"example": 'event: progress\ndata: {"state": '
                                                                         '"running", "progress": {"iteration": 14, '
                                                                         '"value": 62.3, "solve": 1}}\n\n'}}},
                       404: ERR_NOT_FOUND, 422: ERR_REQUEST})
async def plan_events(request: Request, plan_id: PlanId) -> Response:
    """Server-sent events of one plan: what polling GET /v1/plans/{id} shows, pushed as it changes."""
    from fastapi.responses import StreamingResponse

    ctx = get_ctx(request)
    await _record(ctx, plan_id)

    async def stream() -> Any:
        last: str | None = None
        quiet_since = time.monotonic()
        while True:
            rec = await run_in_threadpool(ctx.store.get, plan_id)
            if rec is None:
                return
            if rec.document is not None:
                status = json.loads(rec.document).get("status")
                yield f"event: done\ndata: {json.dumps({'plan_id': plan_id, 'status': status})}\n\n"
                return
            body = _status_body(rec, ctx.jobs.running(plan_id))
            if body["status"] == "failed":
                yield f"event: failed\ndata: {json.dumps(body, allow_nan=False)}\n\n"
                return
            text = json.dumps(body, allow_nan=False)
            if text != last:
                last, quiet_since = text, time.monotonic()
                yield f"event: progress\ndata: {text}\n\n"
            elif time.monotonic() - quiet_since > EVENTS_KEEPALIVE_S:
                quiet_since = time.monotonic()
                yield ": keep-alive\n\n"
            if await request.is_disconnected():
                return
            await asyncio.sleep(EVENTS_POLL_S)

    return StreamingResponse(stream(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})


@router.get("/v1/plans/{plan_id}/trajectory", tags=["plans"], summary="Get a plan's trajectory as CSV or GeoJSON",
            response_class=Response,
            responses={200: {"description": "The trajectory: one row per sample (CSV), or a LineString with "
                                            "per-point times (GeoJSON).",
                             "content": {"text/csv": {"example": "t_s,u,w,r,theta,x,y,i1,i2,power_W\n"
                                                                 "0,0,0,0,0,0,0,0,0,4.2\n"},
                                         "application/geo+json": {"example": {
                                             "type": "Feature",
                                             "geometry": {"type": "LineString", "coordinates": [[0, 0], [0.1, 0]]},
                                             "properties": {"times_s": [0.0, 1.5]}}}}},
                       404: ERR_NOT_FOUND, 409: ERR_NOT_READY, 422: ERR_REQUEST})
async def get_trajectory(
    request: Request, plan_id: PlanId,
    format: Annotated[Literal["csv", "geojson"], Query(description="csv or geojson")] = "geojson",
) -> Response:
    """The trajectory of a finished plan, for a mission planner or a map."""
    ctx = get_ctx(request)
    rec = await _record(ctx, plan_id)
    if rec.document is None:
        raise ApiError(409, "not_ready", f"plan {plan_id} is {rec.status}; it has no trajectory yet"
                       if rec.status == "running" else f"plan {plan_id} failed; it has no trajectory",
                       field="plan_id")
    doc = json.loads(rec.document)
    if not doc.get("trajectory"):
        raise ApiError(404, "not_found", f"plan {plan_id} has no trajectory (status {doc.get('status')})",
                       field="trajectory")
    from api import exports

    try:
        if format == "csv":
            text = await run_in_threadpool(exports.trajectory_csv, doc)
            return Response(text, media_type="text/csv",
                            headers={"Content-Disposition": f'attachment; filename="{plan_id}.csv"'})
        gj = await run_in_threadpool(exports.track_geojson, doc)
    except ModelInputError as exc:  # the stored plan lacks what the export needs (e.g. positions)
        raise ApiError(404, "not_found", f"plan {plan_id} cannot be exported as {format}: {exc}",
                       field=exc.field) from None
    text = gj if isinstance(gj, str) else json.dumps(gj, allow_nan=False)
    return Response(text, media_type="application/geo+json")


ExportName = Literal["geojson", "imc", "qgc", "csv", "png"]
"""The formats of api.exports (a test checks the two lists agree)."""


@router.get("/v1/plans/{plan_id}/export", tags=["plans"], summary="Export a plan for another tool",
            response_class=Response,
            responses={200: {"description": "The exported file: QGroundControl .plan (qgc, needs an origin), LSTS "
                                            "IMC FollowTrajectory JSON (imc), GeoJSON (geojson), CSV (csv) or the "
                                            "plan's figure (png).",
                             "content": {"application/json": {}, "application/geo+json": {}, "text/csv": {},
                                         "image/png": {}}},
                       404: ERR_NOT_FOUND, 409: ERR_NOT_READY, 422: ERR_REQUEST})
async def export_plan(
    request: Request, plan_id: PlanId,
    format: Annotated[ExportName, Query(description="qgc, imc, geojson, csv or png")],
) -> Response:
    """A finished plan in another tool's format, rendered from the stored plan document (the same
    bytes the CLI writes next to plan.json; no solver runs)."""
    from api import exports

    ctx = get_ctx(request)
    rec = await _record(ctx, plan_id)
    if rec.document is None:
        raise ApiError(409, "not_ready", f"plan {plan_id} is {rec.status}; it cannot be exported yet"
                       if rec.status == "running" else f"plan {plan_id} failed; it cannot be exported",
                       field="plan_id")
    doc = json.loads(rec.document)
    fmt = exports.formats()[format]
    if not fmt.applies(doc):
        why = "has no trajectory" if not doc.get("trajectory") else "has no geographic origin (mission.origin)"
        raise ApiError(404, "not_found", f"plan {plan_id} cannot be exported as {format}: it {why}",
                       field="format")
    try:
        content = await run_in_threadpool(fmt.content, doc)
    except ModelInputError as exc:
        raise ApiError(404, "not_found", f"plan {plan_id} cannot be exported as {format}: {exc}",
                       field=exc.field) from None
    return Response(content, media_type=fmt.media_type,
                    headers={"Content-Disposition": f'attachment; filename="{plan_id}-{fmt.filename}"'})


@router.post("/v1/plans/{plan_id}/replan", tags=["plans"], status_code=201, response_model=PlanCreated,
             summary="Re-plan the rest of a mission from the vehicle's state now",
             response_description="The new plan (its own plan_id, parent_id = the plan re-planned, latency_s).",
             responses={202: RUNNING, 404: ERR_NOT_FOUND, 409: ERR_NOT_READY, 422: ERR_INVALID, 500: ERR_INTERNAL,
                        503: ERR_BUSY})
async def replan(request: Request, plan_id: PlanId, body: ReplanRequest, wait_s: WaitS = None) -> Response:
    """A new plan for the rest of the mission from the vehicle's current state and time (and optionally a
    new current forecast), warm-started from the plan re-planned and reusing its built problem when this
    server process made it (after a restart it re-plans cold). ``latency_s`` runs from the request's
    arrival to the stored plan; ``solve_s`` is the time in the solver service."""
    t0 = time.perf_counter()
    ctx = get_ctx(request)
    rec = await _record(ctx, plan_id)
    if rec.document is None:
        raise ApiError(409, "not_ready", f"plan {plan_id} is {rec.status}; only finished plans can be re-planned",
                       field="plan_id")
    cached = ctx.jobs.outcome(plan_id)
    prefer = cached[1] if cached is not None else None
    job = Job(id=_new_id(), mission=rec.mission, parent_id=plan_id, request=body.model_dump_json())
    task = SolveTask("replan", job.id, {"previous_document": json.loads(rec.document), "state": dict(body.state),
                                        "time_s": body.time_s, "current": body.current,
                                        "data_dir": str(ctx.settings.data_dir)}, parent_id=plan_id)
    _submit(ctx, job, task, prefer=prefer)
    return await _finish_or_accept(ctx, job, _wait_s(ctx, wait_s), t0)


@router.post("/v1/plans/{plan_id}/cancel", tags=["plans"], status_code=202, response_model=JobStatus,
             summary="Cancel a queued or running plan",
             response_description="The job: failed with code cancelled (queued: at once; running: its worker "
                                  "process is stopped, the state reads failed within a second).",
             responses={404: ERR_NOT_FOUND, 409: ERR_NOT_READY, 422: ERR_REQUEST})
async def cancel_plan(request: Request, plan_id: PlanId) -> JSONResponse:
    """Stop a job that answered 202: a queued one never runs; a running one has its worker process
    stopped (process isolation). Its plan then reads ``failed`` with ``error.code = "cancelled"``.
    A finished plan cannot be cancelled (409)."""
    ctx = get_ctx(request)
    rec = await _record(ctx, plan_id)
    if rec.document is not None or (rec.job_state not in ("queued", "running")):
        raise ApiError(409, "not_ready", f"plan {plan_id} has ended ({rec.status}); only queued or running jobs "
                       "can be cancelled", field="plan_id")
    outcome = await run_in_threadpool(ctx.jobs.cancel, plan_id)
    if outcome == "running":
        raise ApiError(409, "conflict", f"plan {plan_id} is running on a solver thread, which cannot be stopped; "
                       "run the server with process isolation to cancel running jobs", field="plan_id")
    if outcome == "cancelling":
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and ctx.jobs.running(plan_id) is not None:
            await asyncio.sleep(0.05)
    rec = await _record(ctx, plan_id)
    return JSONResponse(_status_body(rec, ctx.jobs.running(plan_id)), status_code=202)


@router.delete("/v1/plans/{plan_id}", tags=["plans"], status_code=202, response_model=JobStatus,
               summary="Cancel a queued or running plan (as POST .../cancel)",
               responses={404: ERR_NOT_FOUND, 409: ERR_NOT_READY, 422: ERR_REQUEST})
async def delete_plan(request: Request, plan_id: PlanId) -> JSONResponse:
    """The same as POST /v1/plans/{id}/cancel; stored finished plans are never deleted."""
    return await cancel_plan(request, plan_id)


class TrackRequest(BaseModel):
    """The "true" vehicle and world for a closed-loop run of the MPC tracking a stored plan."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {"truth": {"current_scale": 1.3, "noise": {"position_sigma_m": 0.05, "seed": 1}},
         "settings": {"replan_threshold_m": 1.0, "hold_s": 60}}]})

    truth: dict[str, Any] = Field(default_factory=dict, description="current_scale, rotation_deg, eddy, "
                                  "overrides, factors, thruster_overrides, thruster_factors, noise")
    settings: dict[str, Any] = Field(default_factory=dict, description="mpc, station_keeping, replan_threshold_m, "
                                     "hold_s, hindsight, ...")


@router.post("/v1/plans/{plan_id}/track", tags=["plans"], summary="Track a plan in closed loop (MPC on OSQP)",
             response_description="RMS and maximum tracking error, goal error, energy against the plan and "
             "against the plan re-solved with the true current, constraint violations, re-plans, MPC latency.",
             responses={404: ERR_NOT_FOUND, 409: ERR_NOT_READY, 422: ERR_INVALID, 503: ERR_BUSY})
async def track(request: Request, plan_id: PlanId, body: TrackRequest) -> JSONResponse:
    """Simulate the MPC following the plan on a vehicle whose current, parameters and measurements differ
    from the plan's (the truth), re-planning when the deviation exceeds the threshold."""
    import asyncio

    ctx = get_ctx(request)
    rec = await _record(ctx, plan_id)
    if rec.document is None:
        raise ApiError(409, "not_ready", f"plan {plan_id} is {rec.status}; only finished plans can be tracked",
                       field="plan_id")
    cached = ctx.jobs.outcome(plan_id)
    prefer = cached[1] if cached is not None else None
    task = SolveTask("track", plan_id, {"previous_document": json.loads(rec.document), "truth": body.truth,
                                        "settings": body.settings, "data_dir": str(ctx.settings.data_dir)})
    try:
        fut = ctx.jobs.run_plain(task, prefer=prefer)
    except PoolBusyError as exc:
        retry = ctx.settings.retry_after_s
        raise ApiError(503, "busy", f"{exc}; retry in {retry} s", headers={"Retry-After": str(retry)}) from None
    try:
        report = await asyncio.wrap_future(fut)
    except TaskFailedError as exc:
        code = exc.detail.get("code")
        raise ApiError.from_detail(422 if code in ("invalid_mission", "limit_exceeded") else 500, exc.detail) from None
    except (ModelInputError, ValidationError) as exc:
        raise ApiError.from_detail(422, input_error(exc)) from None
    return JSONResponse({"plan_id": plan_id, "report": report})


@router.post("/v1/missions/validate", tags=["missions"], response_model=ValidationResult,
             summary="Validate a mission without planning it",
             response_description="The mission is valid; here normalised (defaults filled in).",
             openapi_extra=MISSION_BODY_OPENAPI,
             responses={400: ERR_BODY, 413: ERR_TOO_LARGE, 415: ERR_MEDIA, 422: ERR_INVALID})
async def validate_mission(request: Request) -> dict[str, Any]:
    """Validate a mission against the schema and the server's size limits; nothing is stored."""
    ctx = get_ctx(request)
    mission = await read_mission(request)
    _dump_mission(mission)
    parsed = await _validate(ctx, mission)
    return {"valid": True, "mission": ctx.service.normalise(parsed)}


@router.get("/v1/vehicles", tags=["vehicles"], response_model=VehiclesResponse, summary="The vehicle catalogue",
            response_description="Every vehicle with its signals, bounds and parameters (value, unit, provenance).")
async def vehicles(request: Request) -> dict[str, Any]:
    """The vehicles a mission can name, with their parameters and provenance."""
    ctx = get_ctx(request)
    if ctx.catalog is None:
        ctx.catalog = await run_in_threadpool(ctx.service.vehicle_catalog)
    return {"vehicles": ctx.catalog}


@router.get("/health", tags=["service"], response_model=HealthResponse, summary="Liveness and readiness",
            response_description="The service is up and its database answers.",
            responses={503: {"model": HealthResponse, "description": "The database does not answer."}})
async def health(request: Request) -> JSONResponse:
    """Status, version, database and worker pool."""
    ctx = get_ctx(request)
    ok = await run_in_threadpool(ctx.store.ping)
    body = HealthResponse(status="ok" if ok else "degraded", version=ctx.version,
                          database={"ok": ok, "backend": ctx.store.backend},  # type: ignore[arg-type]
                          workers=ctx.jobs.pool.stats())  # type: ignore[arg-type]
    return JSONResponse(body.model_dump(mode="json"), status_code=200 if ok else 503)
