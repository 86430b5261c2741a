"""The JSON API on a real uvicorn server on 127.0.0.1 (a subprocess, a free port, bounded waits, always
stopped): a restart that keeps plans byte-identical, and the source mUV transit planned end to end
by the real planning service, fetched back, exported, and re-planned from mid-trajectory.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from models.currents import lonlat_to_local_m
from tests.conftest import REPO, SOURCE_TRANSIT, free_port, real_service_ready, source_transit_mission

READY_TIMEOUT_S = 60.0
STOP_TIMEOUT_S = 15.0

SERVER_CODE = """
import os, sys
from api.http.app import serve
from api.http.settings import Settings
service = None
if os.environ.get("TIDEPATH_TEST_FAKE_SERVICE"):
    from tests.conftest import FakeService
    service = FakeService()
if service is None:
    serve("127.0.0.1", int(sys.argv[1]), Settings.from_env(), log_level="warning")
else:
    import uvicorn
    from api.http.app import create_app
    uvicorn.run(create_app(Settings.from_env(), service=service), host="127.0.0.1", port=int(sys.argv[1]),
                log_level="warning")
"""


class Server:
    """A uvicorn subprocess serving the API on 127.0.0.1."""

    def __init__(self, state_dir: Path, *, fake: bool, env: dict[str, str] | None = None) -> None:
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.log_path = state_dir / f"server-{self.port}.log"
        e = {**os.environ, "TIDEPATH_STATE_DIR": str(state_dir), "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1",
             **(env or {})}
        e.pop("DATABASE_URL", None)
        if fake:
            e["TIDEPATH_TEST_FAKE_SERVICE"] = "1"
        else:  # real solves in worker processes: answer 201 even on a slow, loaded machine
            e.setdefault("TIDEPATH_SYNC_TIMEOUT_S", "120")
        self._log = self.log_path.open("wb")
        self.proc = subprocess.Popen([sys.executable, "-c", SERVER_CODE, str(self.port)], cwd=REPO, env=e,
                                     stdout=self._log, stderr=subprocess.STDOUT)
        self._wait_ready()

    def _wait_ready(self) -> None:
        deadline = time.monotonic() + READY_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the server exited with {self.proc.returncode}: {self.log()}")
            try:
                if httpx.get(f"{self.base}/health", timeout=1.0).status_code == 200:
                    return
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"the server did not become ready in {READY_TIMEOUT_S} s: {self.log()}")

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")[-2000:]

    def stop(self) -> None:
        """SIGTERM (uvicorn shuts down gracefully), then SIGKILL if it lingers."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(STOP_TIMEOUT_S)
        self._log.close()


@pytest.fixture
def start_server(tmp_path: Path) -> Iterator[Callable[..., Server]]:
    """``start_server(fake=..., env=...)``: a server on this test's state dir; all stopped at the end."""
    servers: list[Server] = []

    def start(*, fake: bool, env: dict[str, str] | None = None) -> Server:
        s = Server(tmp_path, fake=fake, env=env)
        servers.append(s)
        return s

    yield start
    for s in servers:
        s.stop()


def test_restart_keeps_plans_byte_identical(start_server: Callable[..., Server]) -> None:
    first = start_server(fake=True)
    with httpx.Client(base_url=first.base, timeout=10.0) as c:
        created = c.post("/v1/plans", json=SOURCE_TRANSIT)
        assert created.status_code == 201, created.text
        pid = created.json()["plan_id"]
        before = c.get(f"/v1/plans/{pid}").content
        assert c.get("/openapi.json").json()["info"]["title"] == "tidepath"
        assert c.post("/v1/plans", json={"vehicle": {"id": "nope"}}).status_code == 422
    first.stop()
    assert first.proc.returncode in (0, -signal.SIGTERM), first.log()  # uvicorn re-raises the SIGTERM it handled
    second = start_server(fake=True)
    with httpx.Client(base_url=second.base, timeout=10.0) as c:
        after = c.get(f"/v1/plans/{pid}")
        assert after.status_code == 200
        assert after.content == before
        assert created.content.endswith(b',"plan":' + before + b"}")
        assert c.get("/health").json()["database"]["ok"] is True


def _state_at(doc: dict[str, Any], i: int) -> tuple[dict[str, float], float]:
    traj = doc["trajectory"]
    return {k: float(v[i]) for k, v in traj["states"].items()}, float(traj["t_s"][i])


@pytest.mark.skipif(not real_service_ready() or importlib.util.find_spec("missions.build") is None,
                    reason="the mission planning service (api.service.planning + missions.build) is not complete yet")
def test_source_transit_end_to_end(start_server: Callable[..., Server]) -> None:
    server = start_server(fake=False)
    mission = source_transit_mission()
    mission["origin"] = {"lat_deg": 41.52, "lon_deg": -70.67}  # GeoJSON is lon/lat: it needs an origin
    with httpx.Client(base_url=server.base, timeout=60.0) as c:
        t0 = time.perf_counter()
        r = c.post("/v1/plans", json=mission)
        plan_latency = time.perf_counter() - t0
        assert r.status_code == 201, r.text
        body = r.json()
        plan = body["plan"]
        assert body["status"] == plan["status"] and plan["success"] is True, plan.get("diagnosis")
        assert plan["schema"] == "tidepath.plan/1"
        pid = body["plan_id"]

        got = c.get(f"/v1/plans/{pid}")
        assert got.status_code == 200 and r.content.endswith(b',"plan":' + got.content + b"}")

        gj = c.get(f"/v1/plans/{pid}/trajectory", params={"format": "geojson"})
        assert gj.status_code == 200 and gj.headers["content-type"].startswith("application/geo+json")
        feature = gj.json()["features"][0]
        assert feature["geometry"]["type"] == "LineString"
        end = feature["geometry"]["coordinates"][-1]
        x, y = lonlat_to_local_m(end[0], end[1], origin_lon_deg=-70.67, origin_lat_deg=41.52)
        assert abs(float(x) - 60.0) < 0.5 and abs(float(y) - 30.0) < 0.5
        csv = c.get(f"/v1/plans/{pid}/trajectory", params={"format": "csv"})
        assert csv.status_code == 200 and csv.headers["content-type"].startswith("text/csv")
        assert len(csv.text.strip().splitlines()) == len(plan["trajectory"]["t_s"]) + 1

        # re-plan from the plan's own state at mid-trajectory: the loop an on-board planner runs
        latencies = []
        parent, doc = pid, plan
        for frac in (0.5, 0.75):
            state, t_now = _state_at(doc, int(frac * (len(doc["trajectory"]["t_s"]) - 1)))
            t1 = time.perf_counter()
            rp = c.post(f"/v1/plans/{parent}/replan", json={"state": state, "time_s": t_now})
            wall = time.perf_counter() - t1
            assert rp.status_code == 201, rp.text
            rb = rp.json()
            assert rb["parent_id"] == parent and rb["plan"]["success"] is True
            assert rb["latency_s"] > 0 and wall >= rb["latency_s"]
            assert rb["plan"]["trajectory"]["t_s"][0] == pytest.approx(t_now)
            latencies.append((rb["latency_s"], wall, rb["plan"].get("replan", {}).get("reused_problem")))
            parent, doc = rb["plan_id"], rb["plan"]
        assert c.get(f"/v1/plans/{parent}").json()["replan"]["from_time_s"] == pytest.approx(t_now)
    print(f"\nHTTP plan of the source transit: {plan_latency:.3f} s (client wall clock); "
          + "; ".join(f"replan {i + 1}: latency_s {lat:.3f} s, client wall {w:.3f} s, reused problem {reu}"
                      for i, (lat, w, reu) in enumerate(latencies)))


LIBRARY_DEADLINE_S = 180.0
SLOW_LIBRARY_MISSIONS: dict[str, str] = {}
"""Missions left out of the default run (none now: the survey plans as legs joined by
collocation turns in about a minute); TIDEPATH_API_LIBRARY_ALL=1 would run them too."""


def _library_params() -> list[Any]:
    out = []
    for p in sorted((REPO / "missions" / "library").glob("*.yaml")):
        why = SLOW_LIBRARY_MISSIONS.get(p.stem)
        marks = [pytest.mark.skip(reason=f"{p.stem}: {why}; set TIDEPATH_API_LIBRARY_ALL=1 to run it")] \
            if why and not os.environ.get("TIDEPATH_API_LIBRARY_ALL") else []
        out.append(pytest.param(p, id=p.stem, marks=marks))
    return out


def _json_ready(value: Any) -> Any:
    """YAML data as JSON data (YAML timestamps become ISO 8601 strings)."""
    import json

    return json.loads(json.dumps(value, default=lambda o: o.isoformat() if hasattr(o, "isoformat") else str(o)))


@pytest.fixture(scope="module")
def library_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One real server (real planning service) for every library mission."""
    server = Server(tmp_path_factory.mktemp("library"), fake=False)
    yield server
    server.stop()


@pytest.mark.skipif(not real_service_ready() or importlib.util.find_spec("missions.build") is None,
                    reason="the mission planning service is not complete yet")
@pytest.mark.parametrize("path", _library_params())
def test_library_mission_plans_through_the_api(library_server: Server, path: Path) -> None:
    import yaml

    data = _json_ready(yaml.safe_load(path.read_text(encoding="utf-8")))
    with httpx.Client(base_url=library_server.base, timeout=LIBRARY_DEADLINE_S) as c:
        r = c.post("/v1/plans", json=data)
        assert r.status_code in (201, 202), r.text
        pid = r.json()["plan_id"]
        deadline = time.monotonic() + LIBRARY_DEADLINE_S
        got = c.get(f"/v1/plans/{pid}")
        while got.status_code == 202 and time.monotonic() < deadline:
            time.sleep(0.2)
            got = c.get(f"/v1/plans/{pid}")
        assert got.status_code == 200, got.text
        plan = got.json()
        assert plan.get("success") is True, (plan.get("status"), plan.get("diagnosis"), plan.get("error"))
        gj = c.get(f"/v1/plans/{pid}/trajectory", params={"format": "geojson"})
        if plan.get("origin"):
            assert gj.status_code == 200, gj.text
        else:  # GeoJSON positions are lon/lat: a plan in local metres only has none, and says why
            assert gj.status_code == 404 and gj.json()["error"]["field"] == "origin", gj.text


def test_a_hundred_concurrent_netcdf_requests_leave_the_server_alive(
        start_server: Callable[..., Server], tmp_path: Path) -> None:
    """HDF5 is not thread-safe: concurrent requests that read NetCDF files once killed the
    server (segfault in libhdf5). Every read now holds one process-wide lock."""
    import concurrent.futures

    import numpy as np

    from models.currents import UniformCurrent
    from models.currents.gridded import write_netcdf

    data = tmp_path / "data"
    data.mkdir()
    x = np.linspace(-100.0, 200.0, 31)
    for i in range(4):
        write_netcdf(UniformCurrent(0.01 * i, 0.02), data / f"c{i}.nc", x, x, np.array([0.0, 600.0]))
    server = start_server(fake=False, env={"TIDEPATH_DATA_DIR": str(data), "TIDEPATH_WORKERS": "2"})

    def one(i: int) -> int:
        m = {**SOURCE_TRANSIT, "current": {"kind": "gridded", "path": f"c{i % 4}.nc"}}
        with httpx.Client(base_url=server.base, timeout=120.0) as c:
            return c.post("/v1/missions/validate", json=m).status_code

    with concurrent.futures.ThreadPoolExecutor(100) as pool:
        codes = list(pool.map(one, range(100)))
    assert codes == [200] * 100, (codes, server.log())
    assert server.proc.poll() is None, server.log()
    assert httpx.get(f"{server.base}/health", timeout=10.0).status_code == 200
