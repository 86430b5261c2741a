"""The FastAPI application: :func:`create_app` builds one with its store, pool and service on ``app.state``.

No global state: two apps (say, before and after a "restart" in a test) share nothing but
their database. On creation the app opens the store, marks jobs a previous process left
queued or running as failed ("interrupted by a server restart": not resumed, since a
client may already have re-submitted; never silently lost), and starts the worker pool.
At shutdown (the ASGI lifespan, or :func:`close_app`) it stops the pool and closes the store.

:func:`serve` runs it under uvicorn (``tidepath serve``). One server process per database:
jobs belong to the process that runs them.
"""

from __future__ import annotations

import inspect
import json
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import replace
from importlib import metadata
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.openapi.utils import get_openapi
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from api.http.batches import BatchManager, batch_router
from api.http.jobs import JobManager, WorkerPool, internal_error, jsonable
from api.http.routes import ApiError, AppContext, router
from api.http.routes_compare import router as compare_router
from api.http.schemas import ERR_BODY, ERR_TOO_LARGE
from api.http.settings import Settings
from api.http.store import PlanStore
from api.service import mission_json_schema

log = logging.getLogger("tidepath.http")

HTTP_CODES = {400: "invalid_body", 404: "not_found", 405: "method_not_allowed", 406: "not_acceptable",
              409: "conflict", 413: "body_too_large", 415: "unsupported_media_type", 422: "invalid_request",
              429: "busy", 503: "busy"}


class ServiceAdapter:
    """The planning service the routes call: api.service (default) or any object with the same functions.

    ``validate_mission``, ``plan_mission``, ``replan``, ``compare_mission`` and ``vehicle_catalog`` are taken from the
    target; ``check_data``, ``check_size``, ``new_planner`` and ``normalise`` too when it has them,
    else from api.service (a test's fake service need not carry them).
    """

    def __init__(self, target: Any = None) -> None:
        self._target = target

    def _fn(self, name: str, *, fallback: bool = False) -> Any:
        import api.service as service

        target = self._target if self._target is not None else service
        fn = getattr(target, name, None)
        if fn is None and fallback:
            fn = getattr(service, name)
        if fn is None:
            raise ApiError(501, "not_implemented", f"the planning service has no {name}() yet")
        return fn

    def validate_mission(self, data: dict[str, Any]) -> Any:
        """The validated mission (raises MissionValidationError / ModelInputError)."""
        return self._fn("validate_mission")(data)

    def check_data(self, mission: Any, data_dir: Path) -> None:
        """Raise MissionValidationError if a gridded current's file is not a file inside ``data_dir``."""
        self._fn("check_data", fallback=True)(mission, data_dir)

    def check_limits(self, mission: Any, limits: Any, data_dir: Path) -> None:
        """Raise MissionValidationError naming every size limit a mission breaks (grid size read from
        the current file's header)."""
        own = getattr(self._target, "check_limits", None)
        if own is not None:
            own(mission, limits)
            return
        self._fn("check_size", fallback=True)(mission, limits, data_dir)

    def plan_mission(self, data: dict[str, Any], **kwargs: Any) -> Any:
        """A PlanOutcome (document, result, ocp)."""
        return self._fn("plan_mission")(data, **kwargs)

    def replan(self, previous: Any, *, progress: Any = None, **kwargs: Any) -> Any:
        """A PlanOutcome for the rest of the mission. ``progress`` is passed on only if the service's
        replan takes it (with the plan's own callback the re-plan's problem matches the plan's, so it is
        reused rather than rebuilt)."""
        fn = self._fn("replan")
        if progress is not None and "progress" in inspect.signature(fn).parameters:
            kwargs["progress"] = progress
        return fn(previous, **kwargs)

    def compare_mission(self, data: dict[str, Any], **kwargs: Any) -> Any:
        """The comparison (tidepath.compare/1) of the energy optimum with today's planners."""
        return self._fn("compare_mission")(data, **kwargs)

    def vehicle_catalog(self) -> list[dict[str, Any]]:
        """The vehicle catalogue."""
        return list(self._fn("vehicle_catalog")())

    def new_planner(self) -> Any:
        """A Planner for one solver thread."""
        return self._fn("new_planner", fallback=True)()

    def normalise(self, mission: Any) -> dict[str, Any]:
        """A validated mission as JSON data."""
        return self._fn("normalise", fallback=True)(mission)  # type: ignore[no-any-return]


class BodyLimitMiddleware:
    """Answer 413 (JSON) to a request body larger than ``max_bytes``; the body is read before the app sees it."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def _too_large(self, send: Send) -> None:
        err = ApiError(413, "body_too_large", f"request body exceeds {self.max_bytes} bytes",
                       field="max_body_bytes")
        body = json.dumps(err.body()).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            await self._too_large(send)
            return
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await self._too_large(send)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body, replayed = b"".join(chunks), False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


def _version() -> str:
    try:
        return metadata.version("tidepath")
    except metadata.PackageNotFoundError:
        return "unknown"


def _request_errors(exc: RequestValidationError) -> list[dict[str, Any]]:
    out = []
    for e in exc.errors():
        loc = [str(p) for p in e.get("loc", ())]
        if loc and loc[0] in ("body", "query", "path"):
            loc = loc[1:] or loc
        msg = str(e.get("msg", ""))
        if e.get("type") == "json_invalid":
            msg = f"the body is not valid JSON ({(e.get('ctx') or {}).get('error', 'decode error')})"
            loc = ["body"]
        out.append({"field": ".".join(loc) or "body", "value": jsonable(e.get("input")), "message": msg})
    return out


def _install_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def api_error(_request: Request, exc: ApiError) -> JSONResponse:
        return exc.response()

    @app.exception_handler(RequestValidationError)
    async def request_invalid(_request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = _request_errors(exc)
        message = "; ".join(f"{e['field']}: {e['message']}" for e in errors) or "invalid request"
        return ApiError(422, "invalid_request", message, field=errors[0]["field"] if errors else None,
                        errors=errors).response()

    @app.exception_handler(StarletteHTTPException)
    async def http_error(_request: Request, exc: StarletteHTTPException) -> JSONResponse:
        code = HTTP_CODES.get(exc.status_code, "invalid_request" if exc.status_code < 500 else "internal")
        # FastAPI's own 400 is a JSON body it could not read (e.g. not UTF-8): as read_mission's invalid_body
        field = "body" if exc.status_code == 400 else None
        return ApiError(exc.status_code, code, str(exc.detail), field=field,
                        headers=getattr(exc, "headers", None)).response()

    @app.exception_handler(Exception)
    async def last_resort(_request: Request, exc: Exception) -> JSONResponse:
        """The one catch-all: log the traceback, answer 500 with a JSON body and no traceback."""
        log.error("unhandled error", exc_info=exc)
        return ApiError(500, "internal", internal_error(exc)["message"]).response()


def create_app(settings: Settings | None = None, service: Any = None, *, dask_scheduler: str | None = None,
               dask_workers: int | None = None) -> FastAPI:
    """A new application. ``service`` is the planning service (default: api.service); tests pass a fake.

    Batches (``/v1/batches``) run on the Dask scheduler ``dask_scheduler`` (default
    ``$TIDEPATH_DASK_SCHEDULER``), else on an embedded LocalCluster of ``dask_workers`` processes
    (default ``$TIDEPATH_DASK_WORKERS``, else one per core) started on the first batch."""
    settings = settings or Settings.from_env()
    store = PlanStore(settings.resolved_database_url)
    interrupted = store.recover_interrupted()
    if interrupted:
        log.warning("marked %d interrupted job(s) failed: %s", len(interrupted), ", ".join(interrupted))
    adapter = ServiceAdapter(service)
    isolation = settings.isolation if service is None else "thread"  # a service object cannot cross processes
    pool = WorkerPool(settings.workers, settings.queue_size, adapter.new_planner, isolation=isolation,
                      outcome_cache=settings.outcome_cache, report_progress=settings.report_progress,
                      prestart=settings.prestart_workers)
    jobs = JobManager(store, pool, settings.outcome_cache, service=adapter,
                      budget_s=settings.job_budget_s if isolation == "process" else None,
                      report_progress=settings.report_progress)
    ctx = AppContext(settings=settings, store=store, jobs=jobs, service=adapter, version=_version())

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        yield
        close_app(app)

    app = FastAPI(
        title="tidepath", version=ctx.version, lifespan=lifespan, docs_url=None, redoc_url=None,
        summary="Energy-optimal trajectory planning for underwater vehicles",
        description="Plan missions through real vehicle dynamics and currents, fetch plans and trajectories, and "
                    "re-plan from the vehicle's state in a loop. Errors are JSON: "
                    '`{"error": {"code", "message", "field", "errors"}}`.',
        openapi_tags=[{"name": "plans", "description": "Plan, fetch, export and re-plan"},
                      {"name": "missions", "description": "Mission validation"},
                      {"name": "vehicles", "description": "The vehicle catalogue"},
                      {"name": "batches", "description": "Batches, ensembles and fleets on Dask"},
                      {"name": "service", "description": "Health"}],
    )
    app.state.ctx = ctx
    app.state.interrupted = interrupted
    app.state.batches = BatchManager(settings.resolved_database_url, settings.data_dir, settings.limits,
                                     scheduler=dask_scheduler, n_workers=dask_workers)
    _install_handlers(app)
    app.include_router(router)
    app.include_router(batch_router)
    app.include_router(compare_router)
    _install_docs(app)
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    return app


def _openapi_with_mission(app: FastAPI) -> dict[str, Any]:
    """The OpenAPI document with the mission's pydantic schema in its components (the bodies of
    POST /v1/plans and /v1/missions/validate refer to it), built once."""
    if app.openapi_schema is None:
        doc = get_openapi(title=app.title, version=app.version, summary=app.summary, description=app.description,
                          routes=app.routes, tags=app.openapi_tags)
        schema = mission_json_schema()
        components = doc.setdefault("components", {}).setdefault("schemas", {})
        components.update(schema.pop("$defs", {}))
        components["Mission"] = schema
        _document_body_errors(doc)
        app.openapi_schema = doc
    return app.openapi_schema


BODY_ERRORS = {"400": ERR_BODY, "413": ERR_TOO_LARGE}
"""What any operation with a request body may answer before its route runs: 400 from the framework's
body parser (a JSON body that is not UTF-8), 413 from BodyLimitMiddleware."""


def _document_body_errors(doc: dict[str, Any]) -> None:
    """Add the app-level body errors (BODY_ERRORS) to every operation that takes a body and does not
    document them itself."""
    for item in doc.get("paths", {}).values():
        for op in item.values():
            if not isinstance(op, dict) or "requestBody" not in op:
                continue
            responses = op.setdefault("responses", {})
            for status, entry in BODY_ERRORS.items():
                if status not in responses:
                    responses[status] = {"description": entry["description"], "content": {"application/json": {
                        "schema": {"$ref": "#/components/schemas/ErrorBody"},
                        **entry["content"]["application/json"]}}}


def _install_docs(app: FastAPI) -> None:
    """Swagger UI at /docs from the swagger-ui-bundle package's files (no CDN: it works offline,
    at sea), and the typed OpenAPI document at /openapi.json."""
    from swagger_ui_bundle import swagger_ui_path

    app.openapi = lambda: _openapi_with_mission(app)  # type: ignore[method-assign]
    app.mount("/static/swagger-ui", StaticFiles(directory=str(swagger_ui_path)), name="swagger-ui")

    @app.get("/docs", include_in_schema=False)
    async def docs() -> HTMLResponse:
        return get_swagger_ui_html(openapi_url="/openapi.json", title="tidepath API",
                                   swagger_js_url="/static/swagger-ui/swagger-ui-bundle.js",
                                   swagger_css_url="/static/swagger-ui/swagger-ui.css",
                                   swagger_favicon_url="/static/swagger-ui/favicon-32x32.png")


def close_app(app: FastAPI, timeout_s: float = 0.0) -> None:
    """Stop the app's worker pool (queued solves are dropped, to be reported failed at the next start)
    and close its store. Safe to call twice."""
    ctx: AppContext = app.state.ctx
    ctx.jobs.close(timeout_s)
    ctx.store.close()
    batches = getattr(app.state, "batches", None)
    if batches is not None:
        app.state.batches = None
        batches.close()


def serve(host: str = "127.0.0.1", port: int = 8000, settings: Settings | None = None,
          log_level: str = "info") -> None:
    """Run the API under uvicorn until interrupted (``tidepath serve``)."""
    import uvicorn

    settings = settings or Settings.from_env()
    uvicorn.run(create_app(replace(settings, prestart_workers=True)), host=host, port=port, log_level=log_level)
