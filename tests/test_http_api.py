"""The JSON API through FastAPI's TestClient: every route, the error shapes, limits, the bounded pool,
the async path, and persistence across a restart (a new app on the same database).

Most tests use the fake planning service of conftest.py (instant, or gated to hold a solve);
the table of invalid missions also runs against the real mission schema once it is there.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

import pytest

from api.http import Settings
from api.http.store import INTERRUPTED
from models.currents import lonlat_to_local_m
from models.errors import ModelInputError
from tests.conftest import SOURCE_TRANSIT, FakeService, real_service_ready, source_transit_mission

POLL_DEADLINE_S = 15.0


def mission(**changes: Any) -> dict[str, Any]:
    """The source transit (as the fake service reads it) with top-level changes."""
    return {**copy.deepcopy(SOURCE_TRANSIT), **changes}


def raw_plan(resp: Any) -> bytes:
    """The plan document's bytes as embedded in a 201 body."""
    body = resp.content
    i = body.index(b',"plan":')
    return body[i + len(b',"plan":'):-1]


def poll(client: Any, plan_id: str) -> Any:
    """GET the plan until it is no longer 202 (bounded)."""
    deadline = time.monotonic() + POLL_DEADLINE_S
    while True:
        r = client.get(f"/v1/plans/{plan_id}")
        if r.status_code != 202 or time.monotonic() > deadline:
            return r
        time.sleep(0.02)


def assert_error(resp: Any, status: int, code: str, field: str | None = None) -> dict[str, Any]:
    """The response is a JSON error with this status, code (and field)."""
    assert resp.status_code == status, resp.text
    assert resp.headers["content-type"].startswith("application/json")
    err = resp.json()["error"]
    assert err["code"] == code, err
    assert isinstance(err["message"], str) and err["message"]
    assert "Traceback" not in resp.text
    if field is not None:
        assert err["field"] == field, err
    return err


def rows(client: Any) -> dict[str, int]:
    return client.app_ctx.store.counts()


# -- plans ------------------------------------------------------------------------------------------
def test_post_plan_201_then_get_identical_bytes(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    r = c.post("/v1/plans", json=mission(), params={"method": "collocation"})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["status"] == "optimal" and body["plan"]["schema"] == "tidepath.plan/1"
    assert body["parent_id"] is None and r.headers["location"] == f"/v1/plans/{body['plan_id']}"
    g = c.get(f"/v1/plans/{body['plan_id']}")
    assert g.status_code == 200 and g.headers["content-type"].startswith("application/json")
    assert g.content == raw_plan(r)
    assert g.json() == body["plan"]
    assert rows(c) == {"plans": 1, "jobs": 1}


def test_infeasible_mission_is_a_201_plan_with_a_diagnosis(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    r = c.post("/v1/plans", json=mission(geometry={"type": "transit", "goal": {"x_m": 6000.0, "y_m": 3000.0}}))
    assert r.status_code == 201
    plan = r.json()["plan"]
    assert r.json()["status"] == plan["status"] == "infeasible"
    assert plan["success"] is False and plan["diagnosis"]
    t = c.get(f"/v1/plans/{r.json()['plan_id']}/trajectory", params={"format": "csv"})
    assert_error(t, 404, "not_found", "trajectory")


def test_trajectory_csv_and_geojson(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    pid = c.post("/v1/plans", json=mission()).json()["plan_id"]
    csv = c.get(f"/v1/plans/{pid}/trajectory", params={"format": "csv"})
    assert csv.status_code == 200 and csv.headers["content-type"].startswith("text/csv")
    lines = csv.text.strip().splitlines()
    assert lines[0].startswith("t_s") and len(lines) == 12
    # without an origin there is no GeoJSON (its positions are lon/lat), and the 404 says why
    assert_error(c.get(f"/v1/plans/{pid}/trajectory", params={"format": "geojson"}), 404, "not_found", "origin")
    origin = {"lat_deg": 41.52, "lon_deg": -70.67}
    pid = c.post("/v1/plans", json=mission(origin=origin)).json()["plan_id"]
    gj = c.get(f"/v1/plans/{pid}/trajectory", params={"format": "geojson"})
    assert gj.status_code == 200 and gj.headers["content-type"].startswith("application/geo+json")
    doc = gj.json()
    geoms = [f["geometry"] for f in doc["features"]] if doc["type"] == "FeatureCollection" else [doc["geometry"]]
    line = next(g for g in geoms if g["type"] == "LineString")
    assert line["coordinates"][0][:2] == [origin["lon_deg"], origin["lat_deg"]]
    x, y = lonlat_to_local_m(*line["coordinates"][-1][:2], origin_lon_deg=origin["lon_deg"],
                             origin_lat_deg=origin["lat_deg"])
    assert (float(x), float(y)) == pytest.approx((60.0, 30.0), abs=1e-6)
    assert_error(c.get(f"/v1/plans/{pid}/trajectory", params={"format": "kml"}), 422, "invalid_request", "format")
    assert_error(c.get("/v1/plans/nope/trajectory"), 404, "not_found", "plan_id")


def test_async_202_then_poll_until_done(make_client: Any) -> None:
    svc = FakeService(gated=True)
    c = make_client(svc, sync_timeout_s=0.05, report_progress=True)
    r = c.post("/v1/plans", json=mission())
    assert r.status_code == 202, r.text
    body = r.json()
    pid = body["plan_id"]
    assert body["job_id"] == pid and body["status"] == "running" and body["poll"] == f"/v1/plans/{pid}"
    assert r.headers["location"] == body["poll"]
    assert svc.started.acquire(timeout=5)
    running = c.get(f"/v1/plans/{pid}")
    assert running.status_code == 202 and running.json()["state"] == "running"
    assert running.json()["progress"] == {"iteration": 1, "value": 99.0, "solve": 1}
    assert_error(c.get(f"/v1/plans/{pid}/trajectory"), 409, "not_ready")
    assert_error(c.post(f"/v1/plans/{pid}/replan", json={"state": {}, "time_s": 1.0}), 409, "not_ready")
    svc.gate.set()
    done = poll(c, pid)
    assert done.status_code == 200 and done.json()["status"] == "optimal"
    rec = c.app_ctx.store.get(pid)
    assert rec.job_state == "done" and rec.document == done.text and rec.started_at and rec.finished_at


def test_progress_is_off_by_default(make_client: Any) -> None:
    svc = FakeService(gated=True)
    c = make_client(svc, sync_timeout_s=0.0)
    pid = c.post("/v1/plans", json=mission()).json()["plan_id"]
    assert svc.started.acquire(timeout=5)
    assert c.get(f"/v1/plans/{pid}").json()["progress"] is None
    svc.gate.set()
    assert poll(c, pid).status_code == 200


def test_pool_full_answers_503_with_retry_after(make_client: Any) -> None:
    svc = FakeService(gated=True)
    c = make_client(svc, workers=1, queue_size=1, sync_timeout_s=0.0, retry_after_s=7)
    first, second = c.post("/v1/plans", json=mission()), c.post("/v1/plans", json=mission())
    assert (first.status_code, second.status_code) == (202, 202)
    assert second.json()["state"] == "queued"
    health = c.get("/health").json()["workers"]
    assert health == {"busy": 1, "total": 1, "queued": 1, "queue_size": 1}
    full = c.post("/v1/plans", json=mission())
    assert_error(full, 503, "busy")
    assert full.headers["retry-after"] == "7"
    assert rows(c) == {"plans": 2, "jobs": 2}  # the refused request wrote nothing
    svc.gate.set()
    for r in (first, second):
        assert poll(c, r.json()["plan_id"]).json()["status"] == "optimal"


def test_solve_error_is_a_json_500_without_traceback(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    err = assert_error(c.post("/v1/plans", json=mission(explode=True)), 500, "internal")
    assert "RuntimeError" in err["message"]
    assert rows(c) == {"plans": 0, "jobs": 0}


def test_failure_after_202_is_recorded_on_the_job(make_client: Any) -> None:
    svc = FakeService(gated=True)
    c = make_client(svc, sync_timeout_s=0.0)
    bad = c.post("/v1/plans", json=mission(current={"kind": "gridded", "path": "../../etc/passwd"}))
    boom = c.post("/v1/plans", json=mission(explode=True))
    assert (bad.status_code, boom.status_code) == (202, 202)
    svc.gate.set()
    failed = poll(c, bad.json()["plan_id"])
    assert failed.status_code == 200 and failed.json()["status"] == "failed"
    assert failed.json()["error"]["code"] == "invalid_mission" and failed.json()["error"]["field"] == "current.path"
    internal = poll(c, boom.json()["plan_id"]).json()
    assert internal["status"] == "failed" and internal["error"]["code"] == "internal"


# -- validation, limits, malformed requests ------------------------------------------------------------
INVALID_FAKE_MISSIONS = [
    ("unknown vehicle", {"vehicle": {"id": "submarine9"}}, "vehicle.id"),
    ("negative duration", {"timing": {"duration_s": -300.0}}, "timing.duration_s"),
    ("zero duration", {"timing": {"duration_s": 0}}, "timing.duration_s"),
    ("duration as text", {"timing": {"duration_s": "long"}}, "timing.duration_s"),
    ("no goal", {"geometry": {"type": "transit"}}, "transit.goal"),
    ("goal without y", {"geometry": {"type": "transit", "goal": {"x_m": 1.0}}}, "transit.goal"),
]


@pytest.mark.parametrize(("case", "changes", "field"), INVALID_FAKE_MISSIONS, ids=[c[0] for c in INVALID_FAKE_MISSIONS])
def test_invalid_missions_422_and_nothing_written(make_client: Any, fake_service: FakeService, case: str,
                                                  changes: dict[str, Any], field: str) -> None:
    c = make_client(fake_service)
    for route in ("/v1/plans", "/v1/missions/validate"):
        err = assert_error(c.post(route, json=mission(**changes)), 422, "invalid_mission", field)
        assert err["errors"][0]["field"] == field and err["errors"][0]["message"]
    assert rows(c) == {"plans": 0, "jobs": 0}
    assert fake_service.plans == 0


def test_several_problems_are_all_reported(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    err = assert_error(c.post("/v1/plans", json=mission(vehicle={"id": "x"}, timing={"duration_s": -1})), 422,
                       "invalid_mission", "vehicle.id")
    assert [e["field"] for e in err["errors"]] == ["vehicle.id", "timing.duration_s"]
    assert err["errors"][1]["value"] == -1


def test_size_limit_422_names_the_limit(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    for route in ("/v1/plans", "/v1/missions/validate"):
        err = assert_error(c.post(route, json=mission(timing={"duration_s": 1e6})), 422, "limit_exceeded",
                           "timing")
        assert "max_duration_s" in err["message"]
    assert rows(c) == {"plans": 0, "jobs": 0}


def test_current_data_outside_the_data_dir_is_422(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    r = c.post("/v1/plans", json=mission(current={"kind": "gridded", "path": "../../etc/passwd"}))
    err = assert_error(r, 422, "invalid_mission", "current.path")
    assert err["errors"][0]["value"] == "../../etc/passwd"
    assert rows(c) == {"plans": 0, "jobs": 0}


def test_malformed_requests(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service, max_body_bytes=2000)
    headers = {"content-type": "application/json"}
    err = assert_error(c.post("/v1/plans", content=b"{not json", headers=headers), 400, "invalid_body", "body")
    assert "line 1, column 2" in err["message"] and "not json" not in err["message"]  # never echoes the body
    assert_error(c.post("/v1/plans", json=[1, 2]), 422, "invalid_mission", "mission")
    assert_error(c.post("/v1/plans", content=b"goal: 1", headers={"content-type": "text/plain"}), 415,
                 "unsupported_media_type", "content-type")
    nan = json.dumps(mission(timing={"duration_s": float("nan")}))
    assert_error(c.post("/v1/plans", content=nan, headers=headers), 422, "invalid_mission", "mission")
    big = mission(name="x" * 5000)
    assert_error(c.post("/v1/plans", json=big), 413, "body_too_large", "max_body_bytes")
    assert_error(c.post("/v1/plans", content=iter([b"{", b" " * 3000, b"}"]), headers=headers), 413,
                 "body_too_large")
    assert_error(c.post("/v1/plans", json=mission(), params={"wait_s": -1}), 422, "invalid_request", "wait_s")
    assert_error(c.get("/v1/nowhere"), 404, "not_found")
    assert_error(c.delete("/v1/vehicles"), 405, "method_not_allowed")
    assert rows(c) == {"plans": 0, "jobs": 0}


def test_a_yaml_body_is_a_mission_too(make_client: Any, fake_service: FakeService) -> None:
    import yaml

    c = make_client(fake_service)
    text = yaml.safe_dump(mission())
    r = c.post("/v1/missions/validate", content=text, headers={"content-type": "application/yaml"})
    assert r.status_code == 200, r.text
    assert r.json()["mission"]["geometry"]["goal"]["x_m"] == 60.0
    bad = c.post("/v1/plans", content="a: [1, 2\n", headers={"content-type": "application/yaml"})
    assert_error(bad, 400, "invalid_body", "body")


def test_openapi_types_the_mission_and_docs_are_served_locally(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    doc = c.get("/openapi.json").json()
    body = doc["paths"]["/v1/plans"]["post"]["requestBody"]["content"]
    assert body["application/json"]["schema"] == {"$ref": "#/components/schemas/Mission"}
    mission_schema = doc["components"]["schemas"]["Mission"]
    assert {"vehicle", "geometry", "timing"} <= set(mission_schema["properties"])
    refs: set[str] = set()

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            if isinstance(node.get("$ref"), str):
                refs.add(node["$ref"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(doc)
    assert "#/components/schemas/GoalSpec" in refs or len(refs) > 20
    for ref in refs:  # every reference resolves inside the document
        assert ref.startswith("#/components/schemas/") and ref.rsplit("/", 1)[1] in doc["components"]["schemas"], ref
    page = c.get("/docs")
    assert page.status_code == 200 and "/static/swagger-ui/swagger-ui-bundle.js" in page.text
    assert "cdn" not in page.text.lower()
    js = c.get("/static/swagger-ui/swagger-ui-bundle.js")
    assert js.status_code == 200 and len(js.content) > 100_000


def test_validate_returns_the_normalised_mission(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    m = mission()
    m.pop("objective")
    r = c.post("/v1/missions/validate", json=m)
    assert r.status_code == 200
    assert r.json()["valid"] is True and r.json()["mission"]["objective"] == {"kind": "energy"}
    assert rows(c) == {"plans": 0, "jobs": 0}


# -- re-plans -----------------------------------------------------------------------------------------
def test_replan_is_warm_on_the_same_worker(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service, workers=2)
    parent = c.post("/v1/plans", json=mission()).json()
    r = c.post(f"/v1/plans/{parent['plan_id']}/replan",
               json={"state": {"x_m": 30.0, "y_m": 15.0, "u_m_s": 0.2}, "time_s": 150.0})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["parent_id"] == parent["plan_id"] and body["plan_id"] != parent["plan_id"]
    assert body["latency_s"] > 0 and body["solve_s"] >= 0 and body["latency_s"] >= body["solve_s"]
    assert body["plan"]["trajectory"]["t_s"][0] == 150.0
    assert fake_service.replans[-1] == {"warm": True, "same_planner": True,
                                        "state": {"x_m": 30.0, "y_m": 15.0, "u_m_s": 0.2}, "time_s": 150.0}
    got = c.get(f"/v1/plans/{body['plan_id']}")
    assert got.content == raw_plan(r)
    rec = c.app_ctx.store.get(body["plan_id"])
    assert rec.parent_id == parent["plan_id"] and json.loads(rec.request)["time_s"] == 150.0
    # a re-plan of the re-plan
    again = c.post(f"/v1/plans/{body['plan_id']}/replan", json={"state": {"x_m": 45.0}, "time_s": 225.0})
    assert again.status_code == 201 and again.json()["parent_id"] == body["plan_id"]


def test_replan_errors(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    pid = c.post("/v1/plans", json=mission()).json()["plan_id"]
    assert_error(c.post("/v1/plans/nope/replan", json={"state": {}, "time_s": 1.0}), 404, "not_found", "plan_id")
    assert_error(c.post(f"/v1/plans/{pid}/replan", json={"state": {}, "time_s": -1.0}), 422, "invalid_request",
                 "time_s")
    assert_error(c.post(f"/v1/plans/{pid}/replan", json={"state": {"x_m": "far"}, "time_s": 1.0}), 422,
                 "invalid_request", "state.x_m")
    assert_error(c.post(f"/v1/plans/{pid}/replan", json={"state": {}, "time_s": 1.0, "speed": 3}), 422,
                 "invalid_request", "speed")
    assert_error(c.post(f"/v1/plans/{pid}/replan", json={"state": {}, "time_s": 400.0}), 422, "invalid_mission",
                 "time_s")
    assert rows(c) == {"plans": 1, "jobs": 1}


# -- restart ----------------------------------------------------------------------------------------
def test_plans_survive_a_restart_byte_identical(make_client: Any, tmp_path: Path) -> None:
    a = make_client(FakeService())
    created = a.post("/v1/plans", json=mission())
    pid = created.json()["plan_id"]
    before = a.get(f"/v1/plans/{pid}").content
    a.__exit__(None, None, None)  # shut the first app down (lifespan), then start another on the same file
    b = make_client(FakeService())
    after = b.get(f"/v1/plans/{pid}")
    assert after.status_code == 200
    assert after.content == before == raw_plan(created)
    assert (tmp_path / "tidepath.db").is_file()


def test_replan_after_a_restart_is_cold(make_client: Any) -> None:
    a = make_client(FakeService())
    pid = a.post("/v1/plans", json=mission()).json()["plan_id"]
    a.__exit__(None, None, None)
    svc = FakeService()
    b = make_client(svc)
    r = b.post(f"/v1/plans/{pid}/replan", json={"state": {"x_m": 30.0, "y_m": 15.0}, "time_s": 150.0})
    assert r.status_code == 201 and r.json()["parent_id"] == pid
    assert svc.replans[-1]["warm"] is False


def test_interrupted_job_is_reported_failed_after_a_restart(make_client: Any) -> None:
    old_svc = FakeService(gated=True)
    a = make_client(old_svc, sync_timeout_s=0.0)
    running = a.post("/v1/plans", json=mission()).json()["plan_id"]
    queued_svc_plan = a.post("/v1/plans", json=mission()).json()["plan_id"]
    assert old_svc.started.acquire(timeout=5)
    # "restart": a new app on the same database while the old process is presumed dead
    b = make_client(FakeService())
    assert set(b.app.state.interrupted) >= {running, queued_svc_plan}
    for pid in (running, queued_svc_plan):
        r = b.get(f"/v1/plans/{pid}")
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["status"] == "failed" and body["state"] == "failed"
        assert body["error"] == {"code": "interrupted", "message": INTERRUPTED, "field": None, "errors": []}
        assert body["finished_at"]
    # the old process finishing late cannot overwrite the verdict
    old_svc.gate.set()
    a.app_ctx.jobs.close(timeout_s=5)
    assert b.get(f"/v1/plans/{running}").json()["status"] == "failed"
    assert b.app_ctx.store.get(running).document is None


# -- catalogue, health, OpenAPI, settings -------------------------------------------------------------
def test_vehicles_and_health(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service, workers=3, queue_size=5)
    v = c.get("/v1/vehicles")
    assert v.status_code == 200 and [x["id"] for x in v.json()["vehicles"]] == list(FakeService.VEHICLES)
    h = c.get("/health")
    assert h.status_code == 200
    body = h.json()
    assert body["status"] == "ok" and body["database"] == {"ok": True, "backend": "sqlite"}
    assert body["workers"] == {"busy": 0, "total": 3, "queued": 0, "queue_size": 5}
    assert body["version"]


def _has_example(node: Any, components: dict[str, Any]) -> bool:
    if isinstance(node, dict):
        if "example" in node or "examples" in node:
            return True
        ref = node.get("$ref")
        if isinstance(ref, str) and ref.startswith("#/components/schemas/"):
            return _has_example(components.get(ref.rsplit("/", 1)[1], {}), {})
        return any(_has_example(v, components) for v in node.values())
    if isinstance(node, list):
        return any(_has_example(v, components) for v in node)
    return False


def test_openapi_documents_every_route_with_examples(make_client: Any, fake_service: FakeService) -> None:
    c = make_client(fake_service)
    spec = c.get("/openapi.json").json()
    schemas = spec["components"]["schemas"]
    expected = {("/v1/plans", "post"), ("/v1/plans/{plan_id}", "get"), ("/v1/plans/{plan_id}/trajectory", "get"),
                ("/v1/plans/{plan_id}/replan", "post"), ("/v1/missions/validate", "post"), ("/v1/vehicles", "get"),
                ("/health", "get")}
    found = {(p, m) for p, ops in spec["paths"].items() for m in ops}
    assert expected <= found
    for path, method in expected:
        op = spec["paths"][path][method]
        assert op.get("summary") and op.get("description"), (path, method)
        for code, resp in op["responses"].items():
            assert resp.get("description"), (path, method, code)
        ok = next(r for code, r in op["responses"].items() if code.startswith("2"))
        assert _has_example(ok, schemas), (path, method)
        if method == "post":
            assert _has_example(op["requestBody"], schemas), path
    post = spec["paths"]["/v1/plans"]["post"]["responses"]
    assert {"201", "202", "422", "503"} <= post.keys()
    assert "HTTPValidationError" not in schemas  # every 422 is documented with the API's own error body


def test_settings_from_env(tmp_path: Path) -> None:
    env = {"DATABASE_URL": "postgresql+psycopg://u@127.0.0.1:5999/db", "TIDEPATH_WORKERS": "3",
           "TIDEPATH_QUEUE_SIZE": "0", "TIDEPATH_SYNC_TIMEOUT_S": "0.5", "TIDEPATH_DATA_DIR": str(tmp_path),
           "TIDEPATH_MAX_BODY_BYTES": "100", "TIDEPATH_RETRY_AFTER_S": "2", "TIDEPATH_REPORT_PROGRESS": "true"}
    s = Settings.from_env(env)
    assert (s.workers, s.queue_size, s.sync_timeout_s, s.max_body_bytes, s.retry_after_s) == (3, 0, 0.5, 100, 2)
    assert s.report_progress is True and Settings.from_env({}).report_progress is False
    assert s.resolved_database_url == env["DATABASE_URL"] and s.data_dir == tmp_path
    d = Settings.from_env({"TIDEPATH_STATE_DIR": str(tmp_path)})
    assert d.resolved_database_url == f"sqlite:///{tmp_path.resolve() / 'tidepath.db'}"
    assert Settings.from_env({}, workers=4).workers == 4
    with pytest.raises(ModelInputError, match="TIDEPATH_WORKERS"):
        Settings.from_env({"TIDEPATH_WORKERS": "two"})
    with pytest.raises(ModelInputError, match=r"settings\.workers"):
        Settings(workers=0)
    with pytest.raises(ModelInputError, match="not a setting"):
        Settings.from_env({}, wokers=2)


# -- the real mission schema -------------------------------------------------------------------------
def _route_with_inverted_window(m: dict[str, Any]) -> None:
    m["geometry"] = {"type": "route", "goal": {"x_m": 60.0, "y_m": 30.0},
                     "waypoints": [{"x_m": 10.0, "y_m": 0.0, "arrive_after_s": 100.0, "arrive_before_s": 50.0}]}


REAL_INVALID: list[tuple[str, Any, str, str]] = [
    ("unknown vehicle", lambda m: m["vehicle"].update(id="submarine9"), "invalid_mission", "vehicle.id"),
    ("negative duration", lambda m: m["timing"].update(duration_s=-300.0), "invalid_mission", "timing.duration_s"),
    ("missing geometry", lambda m: m.pop("geometry"), "invalid_mission", "geometry"),
    ("start not finite", lambda m: m["start"].update(x_m="nan"), "invalid_mission", "start.x_m"),
    ("unknown key", lambda m: m["timing"].update(duration=300.0), "invalid_mission", "timing.duration"),
    ("window ends before it starts", _route_with_inverted_window, "invalid_mission", "route.waypoints[0]"),
    ("unsupported schema version", lambda m: m.update(schema_version="2"), "invalid_mission", "schema_version"),
    ("unknown objective", lambda m: m.update(objective={"kind": "fastest"}), "invalid_mission", "objective.kind"),
    ("data path escapes the data dir", lambda m: m.update(current={"kind": "gridded", "path": "../../etc/passwd"}),
     "invalid_mission", "current.path"),
    ("horizon over the size limit", lambda m: m["timing"].update(duration_s=1.0e6), "limit_exceeded", "timing"),
]


@pytest.mark.skipif(not real_service_ready(), reason="api.service has no validate_mission/plan_mission yet")
@pytest.mark.parametrize(("case", "edit", "code", "field"), REAL_INVALID, ids=[c[0] for c in REAL_INVALID])
def test_real_schema_invalid_missions_422(make_client: Any, case: str, edit: Any, code: str, field: str) -> None:
    c = make_client(sync_timeout_s=120.0)
    m = source_transit_mission()
    edit(m)
    for route in ("/v1/missions/validate", "/v1/plans"):
        err = assert_error(c.post(route, json=m), 422, code, field)
        assert err["errors"] and err["errors"][0]["field"] == field
        if code == "limit_exceeded":
            assert "max_duration_s" in err["message"]
    assert rows(c) == {"plans": 0, "jobs": 0}


@pytest.mark.skipif(not real_service_ready(), reason="api.service has no validate_mission yet")
def test_real_schema_validate_normalises(make_client: Any) -> None:
    c = make_client(sync_timeout_s=120.0)
    r = c.post("/v1/missions/validate", json=source_transit_mission())
    assert r.status_code == 200, r.text
    m = r.json()["mission"]
    assert m["geometry"]["goal"]["rest"] is True and m["vehicle"]["id"] == "muv"


@pytest.mark.skipif(not real_service_ready(), reason="api.service has no validate_mission yet")
def test_documented_mission_examples_do_what_they_say(make_client: Any) -> None:
    from api.http.routes import MISSION_EXAMPLES

    c = make_client(sync_timeout_s=120.0)
    expected = {"source_transit": (200, None), "unreachable": (200, None), "invalid": (422, "invalid_mission"),
                "too_long": (422, "limit_exceeded")}
    assert set(MISSION_EXAMPLES) == set(expected)
    for name, ex in MISSION_EXAMPLES.items():
        r = c.post("/v1/missions/validate", json=ex["value"])
        status, code = expected[name]
        assert r.status_code == status, (name, r.text)
        if code is not None:
            assert r.json()["error"]["code"] == code
    infeasible = c.post("/v1/plans", json=MISSION_EXAMPLES["unreachable"]["value"])
    assert infeasible.status_code == 201, infeasible.text
    assert infeasible.json()["status"] == "infeasible" and infeasible.json()["plan"]["diagnosis"]


def test_every_export_format_through_the_api_matches_the_cli_renderers(make_client: Any) -> None:
    """GET /v1/plans/{id}/export?format=... on a real plan: the same bytes as the renderer the CLI
    uses; qgc needs an origin (404 naming it without); unknown formats and methods are 422 at once."""
    from typing import get_args

    from api import exports
    from api.http import routes

    c = make_client(sync_timeout_s=120.0)  # the real planning service (201 even on a loaded machine)
    m = source_transit_mission()
    m["origin"] = {"lat_deg": 41.5, "lon_deg": -70.7}
    created = c.post("/v1/plans", json=m)
    assert created.status_code == 201, created.text
    pid = created.json()["plan_id"]
    doc = json.loads(c.get(f"/v1/plans/{pid}").content)
    allowed = get_args(routes.ExportName)
    assert set(allowed) == set(exports.formats())  # the query's choices are the export modules found
    for name, fmt in exports.formats().items():
        r = c.get(f"/v1/plans/{pid}/export", params={"format": name})
        assert r.status_code == 200, (name, r.text)
        assert r.headers["content-type"].startswith(fmt.media_type)
        assert r.content == fmt.content(doc), name
    no_origin = c.post("/v1/plans", json=source_transit_mission()).json()["plan_id"]
    err = assert_error(c.get(f"/v1/plans/{no_origin}/export", params={"format": "qgc"}), 404, "not_found", "format")
    assert "origin" in err["message"]
    assert_error(c.get(f"/v1/plans/{pid}/export", params={"format": "kml"}), 422, "invalid_request", "format")
    assert_error(c.post("/v1/plans", json=m, params={"method": "magic"}), 422, "invalid_request", "method")
    assert_error(c.post("/v1/plans", json=m, params={"objective": "speed"}), 422, "invalid_request", "objective")


def test_server_sent_events_follow_a_job_to_its_end(make_client: Any) -> None:
    """GET /v1/plans/{id}/events: progress events (the status with the solver's progress and the
    solve count) while the job runs, then one `done` with the plan's status."""
    import threading

    svc = FakeService(gated=True)
    c = make_client(svc, workers=1, sync_timeout_s=0.0, report_progress=True)
    pid = c.post("/v1/plans", json=mission()).json()["plan_id"]
    assert svc.started.acquire(timeout=POLL_DEADLINE_S)
    threading.Timer(1.0, svc.gate.set).start()
    text = c.get(f"/v1/plans/{pid}/events").text
    events = [block for block in text.split("\n\n") if block.startswith("event:")]
    kinds = [e.split("\n", 1)[0].removeprefix("event: ") for e in events]
    assert kinds[0] == "progress" and kinds[-1] == "done" and kinds.count("done") == 1
    first = json.loads(events[0].split("data: ", 1)[1])
    assert first["state"] == "running" and first["progress"] == {"iteration": 1, "value": 99.0, "solve": 1}
    assert json.loads(events[-1].split("data: ", 1)[1]) == {"plan_id": pid, "status": "optimal"}
    assert c.get("/v1/plans/nope/events").status_code == 404


def test_compare_runs_on_an_injected_service(make_client: Any, fake_service: FakeService) -> None:
    """POST /v1/compare on thread lanes reaches the injected service's compare_mission (the adapter
    forwards it): 200 with that service's table, not a 500."""
    c = make_client(fake_service)
    mission = {**copy.deepcopy(SOURCE_TRANSIT), "geometry": {"type": "transit", "goal": {"x_m": 40.0, "y_m": 10.0}}}
    r = c.post("/v1/compare?quick=true", json=mission)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["schema"] == "tidepath.compare/1" and body["quick"] is True
    assert body["goal_m"] == [40.0, 10.0]
    assert [row["energy_J"] for row in body["rows"]] == [100.0, 125.0]
