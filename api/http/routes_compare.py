"""``POST /v1/compare``: a transit mission in (JSON or YAML), the comparison table out.

Thin over the service's ``compare_mission`` (api/service/compare.py): the energy optimum against
the crabbed constant-speed, ruckig-legs and time-optimal baselines, every plan re-simulated
through the same model and current (schema ``tidepath.compare/1``; the paths are in the body, no
plot). The comparison runs as a job in a solver lane, like a plan (in its worker process, under
the job budget; the request waits for it): it plans a dozen or more times, seconds for the point
vehicle and the mUV, minutes for ABE or Explorer100 in full mode; ``?quick=true`` shortens the
searches. Status codes: 200 with the table; 400/413/415 as
``POST /v1/plans`` for the body; 422 ``invalid_mission`` naming the field (schema, a mission that
is not a transit, a data file outside the data directory) or ``limit_exceeded``; 503 when every
lane is busy; 500 with the reason when the job failed (a crashed worker, the budget). Error bodies
are ``{"error": {"code", "message", "field", "errors"}}``. Wired in by including ``router``.
"""

from __future__ import annotations

import asyncio
import json
import uuid

from fastapi import APIRouter, Query, Request
from fastapi.responses import JSONResponse
from pydantic import ValidationError

from api.http.jobs import PoolBusyError, TaskFailedError, input_error
from api.http.routes import MISSION_BODY_OPENAPI, ApiError, _validate, get_ctx, read_mission
from api.http.schemas import ERR_BODY, ERR_BUSY, ERR_INTERNAL, ERR_INVALID, ERR_MEDIA, ERR_TOO_LARGE
from api.http.solve_tasks import SolveTask
from models.errors import ModelInputError

router = APIRouter()


@router.post("/v1/compare", tags=["plans"], summary="Compare the energy optimum with today's planners",
             response_description="The comparison (tidepath.compare/1): one row per plan with its re-simulated "
                                  "energy, the saving and why it is small, and the paths.",
             openapi_extra=MISSION_BODY_OPENAPI,
             responses={400: ERR_BODY, 413: ERR_TOO_LARGE, 415: ERR_MEDIA, 422: ERR_INVALID, 500: ERR_INTERNAL,
                        503: ERR_BUSY})
async def compare(request: Request, quick: bool = Query(False, description="shorter 1-D searches")) -> JSONResponse:
    """Plan a transit mission's optimum and baselines and return the table (the request waits)."""
    ctx = get_ctx(request)
    try:
        data = await read_mission(request)
        await _validate(ctx, data)
    except ApiError as exc:
        return exc.response()
    task = SolveTask("compare", uuid.uuid4().hex, {"mission": json.loads(json.dumps(data, default=str)),
                                                   "data_dir": str(ctx.settings.data_dir), "quick": bool(quick)})
    try:
        fut = ctx.jobs.run_plain(task)
    except PoolBusyError as exc:
        retry = ctx.settings.retry_after_s
        return ApiError(503, "busy", f"{exc}; retry in {retry} s", headers={"Retry-After": str(retry)}).response()
    try:
        result = await asyncio.wrap_future(fut)
    except TaskFailedError as exc:
        code = exc.detail.get("code")
        return ApiError.from_detail(422 if code in ("invalid_mission", "limit_exceeded") else 500,
                                    exc.detail).response()
    except (ModelInputError, ValidationError) as exc:
        return ApiError.from_detail(422, input_error(exc)).response()
    return JSONResponse(result, status_code=200)
