"""Batches over HTTP: ``POST /v1/batches`` runs a spec on Dask in the background, ``GET`` reports it.

- ``POST /v1/batches`` (JSON or YAML spec, as ``tidepath batch``; missions inline, no file paths):
  422 naming the field for a bad spec (nothing stored); else 202 with ``{"batch_id", "state",
  "tasks", "poll"}``. The same spec posted again is the same batch: while it runs, the answer is
  the running batch; once done, it runs again with every plan already stored (nothing re-planned).
- ``GET /v1/batches/{id}``: 202 while running, 200 when ended (``done``, ``failed`` or
  ``interrupted``), with counts, the NLP cache hit rate, the results table (one row per task:
  label, state, status, objective, energy, the plan's URL) and the ensemble's or fleet's summary.
- ``GET /v1/batches/{id}/plans/{key}``: a stored plan (plan.json) of the batch; 404 otherwise.
- ``GET /v1/batches/{id}/plot``: ensemble.png of an ensemble batch; 404 for other kinds or while
  there is no robust plan.
- ``POST /v1/batches/{id}/resume``: run an interrupted (or failed) batch's unfinished tasks; 202.

The :class:`BatchManager` owns the Dask client (an existing scheduler from
``$TIDEPATH_DASK_SCHEDULER`` or the app's ``dask_scheduler``, else an embedded LocalCluster of
``$TIDEPATH_DASK_WORKERS`` processes, default one per core, started on the first batch) and one
thread per running batch. Batches a stopped server left running are marked ``interrupted`` at
start; ``POST .../resume`` continues them, keeping their finished plans.
"""

from __future__ import annotations

import logging
import os
import threading
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Request
from fastapi import Path as PathParam
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response
from pydantic import ValidationError

from api.http.jobs import input_error
from api.http.schemas import (
    ERR_BODY,
    ERR_INVALID,
    ERR_MEDIA,
    ERR_NOT_FOUND,
    ERR_REQUEST,
    ERR_TOO_LARGE,
    BatchAccepted,
    BatchStatus,
)
from api.service import MissionValidationError, parse_text
from api.service.batch import dask_client, scheduler_address
from api.service.batch_jobs import PreparedBatch, execute, load_prepared, prepare_spec, status
from api.service.batch_spec import inline_only
from api.service.batch_store import BatchStore
from models.errors import ModelInputError

log = logging.getLogger("tidepath.http.batches")
WORKERS_ENV = "TIDEPATH_DASK_WORKERS"


class StopBatchError(Exception):
    """Raised in a batch's result hook when the server shuts down: the batch ends ``interrupted``."""


class BatchManager:
    """Runs batches in background threads on one Dask client (made on first use); thread-safe."""

    def __init__(self, store_url: str, data_dir: Path, limits: Any, scheduler: str | None = None,
                 n_workers: int | None = None) -> None:
        self.store = BatchStore(store_url)
        self.data_dir = Path(data_dir)
        self.limits = limits
        self.scheduler = scheduler_address(scheduler)
        env_workers = os.environ.get(WORKERS_ENV)
        self.n_workers = n_workers if n_workers is not None else (int(env_workers) if env_workers else None)
        self._lock = threading.Lock()
        self._client_cm: Any = None
        self._client: Any = None
        self._threads: dict[str, threading.Thread] = {}
        self._stopping = threading.Event()
        for bid in self.store.batches_in(("running",)):
            self.store.set_state(bid, "interrupted")

    def client(self) -> Any:
        """The Dask client (connects or starts the embedded cluster on first use)."""
        with self._lock:
            if self._client is None:
                self._client_cm = dask_client(self.scheduler, self.n_workers)
                self._client = self._client_cm.__enter__()
            return self._client

    def prepare(self, spec: Any) -> PreparedBatch:
        """Validate and expand a spec (raises naming the field)."""
        return prepare_spec(spec, data_dir=self.data_dir, loader=inline_only, limits=self.limits)

    def running(self, bid: str) -> bool:
        t = self._threads.get(bid)
        return t is not None and t.is_alive()

    def start(self, prepared: PreparedBatch) -> None:
        """Run the batch in a background thread unless it is running already."""
        with self._lock:
            if self.running(prepared.id):
                return
            # written before the thread starts, so a GET right after the POST finds the batch
            from api.service.batch import tasks_json

            self.store.open_batch(prepared.id, kind=prepared.kind, name=prepared.name,
                                  spec={"spec": prepared.spec, "extra": prepared.extra},
                                  tasks=tasks_json(prepared.tasks))
            t = threading.Thread(target=self._run, args=(prepared,), name=f"batch-{prepared.id[:8]}", daemon=True)
            self._threads[prepared.id] = t
            t.start()

    def _hook(self, _res: dict[str, Any]) -> None:
        if self._stopping.is_set():
            raise StopBatchError("the server is shutting down")

    def _run(self, prepared: PreparedBatch) -> None:
        try:
            execute(prepared, self.client(), self.store, on_result=self._hook)
        except StopBatchError:
            log.info("batch %s interrupted by shutdown", prepared.id)
        except Exception:  # the batch ends failed with the reason logged; the server carries on
            log.exception("batch %s failed", prepared.id)
            if self.store.batch(prepared.id) is not None:
                self.store.set_state(prepared.id, "failed")

    def resume(self, bid: str) -> PreparedBatch:
        prepared = load_prepared(self.store, bid)
        self.start(prepared)
        return prepared

    def close(self) -> None:
        """Interrupt running batches (their finished plans stay stored) and close the Dask client."""
        self._stopping.set()
        for t in list(self._threads.values()):
            t.join(timeout=10.0)
        with self._lock:
            if self._client_cm is not None:
                try:
                    self._client_cm.__exit__(None, None, None)
                except Exception:  # closing a cluster that lost its workers: nothing left to do
                    log.warning("closing the Dask client failed", exc_info=True)
                self._client_cm = self._client = None
        self.store.close()


batch_router = APIRouter()
BatchId = Annotated[str, PathParam(description="the batch's id (as returned by POST /v1/batches)", max_length=64)]
PlanKey = Annotated[str, PathParam(description="a task's content key (from the batch's results)", max_length=64)]
SPEC_MEDIA_TYPES = ("application/json", "application/yaml", "application/x-yaml", "text/yaml")


def _manager(request: Request) -> BatchManager:
    return request.app.state.batches  # type: ignore[no-any-return]


def _error(status_code: int, code: str, message: str, field: str | None = None,
           errors: list[dict[str, Any]] | None = None) -> JSONResponse:
    return JSONResponse({"error": {"code": code, "message": message, "field": field, "errors": errors or []}},
                        status_code=status_code)


async def _read_spec(request: Request) -> Any:
    ctype = (request.headers.get("content-type") or "application/json").split(";")[0].strip().lower()
    if ctype not in SPEC_MEDIA_TYPES:
        return _error(415, "unsupported_media_type", f"a batch spec must be one of {', '.join(SPEC_MEDIA_TYPES)}; "
                      f"got {ctype[:80]!r}", "content-type")
    try:
        text = (await request.body()).decode("utf-8")
    except UnicodeDecodeError:
        return _error(400, "invalid_body", "the body is not UTF-8 text", "body")
    try:
        return await run_in_threadpool(parse_text, text, kind="json" if ctype == "application/json" else "yaml",
                                       source="the request body")
    except MissionValidationError as exc:
        return _error(400, "invalid_body", str(exc), "body")


def _links(bid: str, doc: dict[str, Any]) -> dict[str, Any]:
    for r in doc.get("results", []):
        r["plan"] = f"/v1/batches/{bid}/plans/{r['key']}" if r["state"] == "done" else None
    return doc


@batch_router.post("/v1/batches", tags=["batches"], status_code=202, response_model=BatchAccepted,
                   summary="Plan a batch (missions, a sweep, an ensemble or a fleet) on Dask",
                   responses={400: ERR_BODY, 413: ERR_TOO_LARGE, 415: ERR_MEDIA, 422: ERR_INVALID})
async def create_batch(request: Request) -> Response:
    """Validate and expand the spec (422 naming the field), then run it in the background: 202 with the
    batch to poll at GET /v1/batches/{id}."""
    mgr = _manager(request)
    spec = await _read_spec(request)
    if isinstance(spec, Response):
        return spec
    try:
        prepared = await run_in_threadpool(mgr.prepare, spec)
    except (ModelInputError, ValidationError) as exc:
        body = input_error(exc, "invalid_spec")
        return _error(422, "invalid_spec", body["message"], body["field"], body["errors"])
    await run_in_threadpool(mgr.start, prepared)
    poll = f"/v1/batches/{prepared.id}"
    body = BatchAccepted(batch_id=prepared.id, kind=prepared.kind, state="running", tasks=len(prepared.tasks),
                         poll=poll)
    return JSONResponse(body.model_dump(mode="json"), status_code=202, headers={"Location": poll, "Retry-After": "1"})


@batch_router.get("/v1/batches/{batch_id}", tags=["batches"], response_model=BatchStatus,
                  summary="A batch's state and results",
                  responses={202: {"model": BatchStatus, "description": "Still running: poll again."},
                             404: ERR_NOT_FOUND, 422: ERR_REQUEST})
async def get_batch(request: Request, batch_id: BatchId) -> JSONResponse:
    """Counts, cache hit rate, one row per task, and the ensemble's or fleet's summary."""
    mgr = _manager(request)
    doc = await run_in_threadpool(status, mgr.store, batch_id)
    if doc is None:
        return _error(404, "not_found", f"no batch with id {batch_id!r}", "batch_id")
    running = mgr.running(batch_id) or doc["state"] == "running"
    doc["running"] = running
    return JSONResponse(_links(batch_id, doc), status_code=202 if running else 200,
                        headers={"Retry-After": "1"} if running else None)


@batch_router.get("/v1/batches/{batch_id}/plans/{key}", tags=["batches"], summary="A plan of a batch",
                  responses={404: ERR_NOT_FOUND, 422: ERR_REQUEST})
async def get_batch_plan(request: Request, batch_id: BatchId, key: PlanKey) -> JSONResponse:
    """plan.json of one of the batch's finished tasks."""
    mgr = _manager(request)
    row = await run_in_threadpool(mgr.store.batch, batch_id)
    if row is None:
        return _error(404, "not_found", f"no batch with id {batch_id!r}", "batch_id")
    if key not in {t["key"] for t in row["tasks"]}:
        return _error(404, "not_found", f"batch {batch_id} has no task {key!r}", "key")
    doc = await run_in_threadpool(mgr.store.plan, key)
    if doc is None:
        return _error(404, "not_found", f"task {key} of batch {batch_id} has no plan yet", "key")
    return JSONResponse(doc)


@batch_router.get("/v1/batches/{batch_id}/plot", tags=["batches"], summary="ensemble.png of an ensemble batch",
                  response_class=Response,
                  responses={200: {"content": {"image/png": {}}, "description": "ensemble.png"},
                             404: ERR_NOT_FOUND, 422: ERR_REQUEST})
async def get_batch_plot(request: Request, batch_id: BatchId) -> Response:
    """The robust controls re-simulated on every member, energies and goal errors per member."""
    from api.batch_plot import ensemble_png

    mgr = _manager(request)
    doc = await run_in_threadpool(status, mgr.store, batch_id)
    if doc is None:
        return _error(404, "not_found", f"no batch with id {batch_id!r}", "batch_id")
    ens = doc.get("ensemble")
    if not ens or not ens.get("robust"):
        return _error(404, "not_found", f"batch {batch_id} has no robust plan to draw (kind {doc['kind']}, state "
                      f"{doc['state']})", "batch_id")
    return Response(await run_in_threadpool(ensemble_png, ens), media_type="image/png")


@batch_router.post("/v1/batches/{batch_id}/resume", tags=["batches"], status_code=202, response_model=BatchAccepted,
                   summary="Resume a batch (its finished plans are kept)",
                   responses={404: ERR_NOT_FOUND, 422: ERR_REQUEST})
async def resume_batch(request: Request, batch_id: BatchId) -> JSONResponse:
    """Run the unfinished tasks of an interrupted or failed batch."""
    mgr = _manager(request)
    if await run_in_threadpool(mgr.store.batch, batch_id) is None:
        return _error(404, "not_found", f"no batch with id {batch_id!r}", "batch_id")
    prepared = await run_in_threadpool(mgr.resume, batch_id)
    poll = f"/v1/batches/{batch_id}"
    body = BatchAccepted(batch_id=batch_id, kind=prepared.kind, state="running", tasks=len(prepared.tasks), poll=poll)
    return JSONResponse(body.model_dump(mode="json"), status_code=202, headers={"Location": poll})
