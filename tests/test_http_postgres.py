"""The plan store on a real PostgreSQL server (conftest.py starts one on 127.0.0.1; in CI, as root, it is
installed first when missing): plans survive a restart byte-identical, interrupted jobs are reported
failed, invalid missions write nothing, and a real plan document round-trips exactly.
"""

from __future__ import annotations

import importlib.util
import time
from typing import Any

import pytest

from api.http.store import INTERRUPTED
from tests.conftest import SOURCE_TRANSIT, FakeService, real_service_ready, source_transit_mission


def _poll(client: Any, plan_id: str, deadline_s: float = 15.0) -> Any:
    end = time.monotonic() + deadline_s
    while True:
        r = client.get(f"/v1/plans/{plan_id}")
        if r.status_code != 202 or time.monotonic() > end:
            return r
        time.sleep(0.02)


def test_postgres_restart_keeps_plans_and_reports_interrupted_jobs(make_client: Any, postgres_url: str) -> None:
    gated = FakeService(gated=True)
    a = make_client(FakeService(), database_url=postgres_url)
    assert a.get("/health").json()["database"] == {"ok": True, "backend": "postgresql"}
    created = a.post("/v1/plans", json=dict(SOURCE_TRANSIT))
    assert created.status_code == 201
    pid = created.json()["plan_id"]
    before = a.get(f"/v1/plans/{pid}").content
    a.__exit__(None, None, None)

    b = make_client(gated, database_url=postgres_url, sync_timeout_s=0.0)
    assert b.get(f"/v1/plans/{pid}").content == before
    running = b.post("/v1/plans", json=dict(SOURCE_TRANSIT))
    assert running.status_code == 202
    rid = running.json()["plan_id"]
    assert gated.started.acquire(timeout=5)

    c = make_client(FakeService(), database_url=postgres_url)  # the restart: b is presumed dead
    r = c.get(f"/v1/plans/{rid}")
    assert r.status_code == 200 and r.json()["status"] == "failed"
    assert r.json()["error"]["message"] == INTERRUPTED
    gated.gate.set()
    b.app_ctx.jobs.close(timeout_s=5)
    assert c.get(f"/v1/plans/{rid}").json()["status"] == "failed"
    assert c.get(f"/v1/plans/{pid}").content == before
    assert c.app_ctx.store.counts() == {"plans": 2, "jobs": 2}


def test_postgres_async_job_and_invalid_missions(make_client: Any, postgres_url: str) -> None:
    svc = FakeService(gated=True)
    c = make_client(svc, database_url=postgres_url, sync_timeout_s=0.0)
    for bad in ({"vehicle": {"id": "nope"}}, {"timing": {"duration_s": -1}}, {"timing": {"duration_s": 1e7}}):
        r = c.post("/v1/plans", json={**dict(SOURCE_TRANSIT), **bad})
        assert r.status_code == 422 and r.json()["error"]["code"] in ("invalid_mission", "limit_exceeded")
    assert c.app_ctx.store.counts() == {"plans": 0, "jobs": 0}
    accepted = c.post("/v1/plans", json=dict(SOURCE_TRANSIT))
    assert accepted.status_code == 202
    pid = accepted.json()["plan_id"]
    assert c.get(f"/v1/plans/{pid}").status_code == 202
    svc.gate.set()
    done = _poll(c, pid)
    assert done.status_code == 200 and done.json()["status"] == "optimal"
    rec = c.app_ctx.store.get(pid)
    assert rec.job_state == "done" and rec.document == done.text
    assert rec.queued_at <= rec.started_at <= rec.finished_at


@pytest.mark.skipif(not real_service_ready() or importlib.util.find_spec("missions.build") is None,
                    reason="the mission planning service is not complete yet")
def test_postgres_real_plan_round_trips_exactly(make_client: Any, postgres_url: str) -> None:
    a = make_client(database_url=postgres_url, workers=1, sync_timeout_s=120.0)  # a fresh worker process
    created = a.post("/v1/plans", json=source_transit_mission())
    assert created.status_code == 201, created.text
    pid = created.json()["plan_id"]
    a.__exit__(None, None, None)
    b = make_client(database_url=postgres_url, workers=1, sync_timeout_s=120.0)
    got = b.get(f"/v1/plans/{pid}")
    assert got.status_code == 200
    assert created.content.endswith(b',"plan":' + got.content + b"}")
