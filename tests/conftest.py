"""Shared fixtures: the HTTP API's fake planning service, app/client factories, a mission, and a real
PostgreSQL server for the store's tests (found, or installed in CI, and started on 127.0.0.1).

Heavy imports (FastAPI, SQLAlchemy) happen inside the fixtures, so test modules that do not
use them pay nothing.
"""

from __future__ import annotations

import contextlib
import copy
import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from missions.errors import MissionValidationError
from models.errors import ModelInputError

REPO = Path(__file__).resolve().parents[1]
LIBRARY = REPO / "missions" / "library"
SOURCE_TRANSIT_YAML = LIBRARY / "muv_source_transit.yaml"

# The source's mUV transit (docs/models.md §1.4) while the mission library has no file for it.
SOURCE_TRANSIT: dict[str, Any] = {
    "schema_version": "1",
    "name": "muv_source_transit",
    "vehicle": {"id": "muv"},
    "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
    "timing": {"mode": "fixed", "duration_s": 300.0},
    "objective": {"kind": "effort"},
    "geometry": {"type": "transit", "goal": {"x_m": 60.0, "y_m": 30.0, "heading_deg": 0.0}},
}

GATE_TIMEOUT_S = 20.0
"""A gated fake solve gives up after this long, so a failing test cannot hang the suite."""


def source_transit_mission() -> dict[str, Any]:
    """The library's muv_source_transit.yaml when it exists, else the same mission as a dict."""
    if SOURCE_TRANSIT_YAML.is_file():
        import yaml

        return yaml.safe_load(SOURCE_TRANSIT_YAML.read_text(encoding="utf-8"))  # type: ignore[no-any-return]
    return copy.deepcopy(SOURCE_TRANSIT)


def real_service_ready() -> bool:
    """True once api.service has the mission functions the HTTP API calls."""
    import api.service as service

    return all(hasattr(service, n) for n in ("validate_mission", "plan_mission", "replan", "vehicle_catalog"))


# -- the fake planning service -----------------------------------------------------------------
def fake_document(goal: tuple[float, float], duration_s: float, *, t0_s: float = 0.0,
                  start: tuple[float, float] = (0.0, 0.0), status: str = "optimal") -> dict[str, Any]:
    """A plan.json-shaped document: a straight track from ``start`` to ``goal``."""
    n = 11
    ts = [t0_s + (duration_s - t0_s) * i / (n - 1) for i in range(n)]
    xs = [start[0] + (goal[0] - start[0]) * i / (n - 1) for i in range(n)]
    ys = [start[1] + (goal[1] - start[1]) * i / (n - 1) for i in range(n)]
    ok = status in ("optimal", "acceptable")
    return {
        "schema": "tidepath.plan/1", "vehicle": "muv", "status": status, "success": ok,
        "message": "converged" if ok else "no feasible plan: the goal is out of reach",
        "diagnosis": [] if ok else ["the goal is out of reach in the time given"],
        "objective": 61.7 if ok else None, "energy_J": {"total": 1520.25} if ok else {},
        "trajectory": {"t_s": ts, "states": {"x_m": xs, "y_m": ys, "u_m_s": [0.2] * n},
                       "controls": {"i1_A": [0.5] * n}, "power_W": [5.0] * n,
                       "power_breakdown_W": {"total": [5.0] * n, "propulsion": [3.0] * n, "actuators": [0.5] * n,
                                             "hotel": [1.5] * n},
                       "units": {"x_m": "m", "y_m": "m", "u_m_s": "m/s", "i1_A": "A"}} if ok else None,
    }


class FakeService:
    """Validates a minimal transit mission and plans it instantly (or when released, if gated).

    Missions: ``vehicle.id`` in the catalogue, ``timing.duration_s`` > 0, a ``geometry.goal``.
    A goal farther than 0.5 m/s allows is planned "infeasible"; ``current.path`` outside the
    data directory raises ModelInputError from the solve, as the real service does; a mission
    with ``"explode": true`` raises RuntimeError inside the solve.
    """

    VEHICLES = ("muv", "abe_surge", "abe", "explorer100", "point")

    def __init__(self, *, gated: bool = False) -> None:
        self.gate = threading.Event()
        if not gated:
            self.gate.set()
        self.started = threading.Semaphore(0)
        self.plans = 0
        self.replans: list[dict[str, Any]] = []
        self.planners: set[int] = set()
        self._lock = threading.Lock()

    def validate_mission(self, data: dict[str, Any]) -> dict[str, Any]:
        errors = []
        vid = (data.get("vehicle") or {}).get("id")
        if vid not in self.VEHICLES:
            errors.append({"field": "vehicle.id", "value": vid,
                           "message": f"must be one of {', '.join(self.VEHICLES)}"})
        d = (data.get("timing") or {}).get("duration_s")
        if not isinstance(d, int | float) or isinstance(d, bool) or d <= 0:
            errors.append({"field": "timing.duration_s", "value": d, "message": "must be > 0 s"})
        goal = (data.get("geometry") or {}).get("goal")
        if not isinstance(goal, dict) or not {"x_m", "y_m"} <= goal.keys():
            errors.append({"field": "transit.goal", "value": goal, "message": "must give x_m and y_m"})
        if errors:
            raise MissionValidationError(errors)
        return {**data, "objective": data.get("objective", {"kind": "energy"})}

    def check_limits(self, mission: dict[str, Any], limits: Any) -> None:
        d = mission["timing"]["duration_s"]
        if d > 172_800:
            raise MissionValidationError.single("timing", d, f"{d:g} exceeds the limit max_duration_s (s) = 172800")

    def new_planner(self) -> Any:
        return SimpleNamespace(thread=threading.get_ident())

    def _wait_gate(self) -> None:
        self.started.release()
        if not self.gate.wait(GATE_TIMEOUT_S):
            raise TimeoutError("the test never released the gated fake solve")

    def plan_mission(self, data: dict[str, Any], *, planner: Any, data_dir: Path, method: str | None = None,
                     objective: str | None = None, progress: Callable[[int, float], None] | None = None,
                     solver: str | None = None) -> Any:
        if progress is not None:
            progress(1, 99.0)
        self._wait_gate()
        with self._lock:
            self.plans += 1
            self.planners.add(id(planner))
        path = (data.get("current") or {}).get("path")
        if path is not None and not (Path(data_dir) / path).resolve().is_relative_to(Path(data_dir).resolve()):
            raise ModelInputError("current.path", path, f"must name a file inside the data directory {data_dir}")
        if data.get("explode"):
            raise RuntimeError("the fake solver exploded")
        if progress is not None:
            progress(3, 12.5)
        g = data["geometry"]["goal"]
        d = float(data["timing"]["duration_s"])
        reachable = (g["x_m"] ** 2 + g["y_m"] ** 2) ** 0.5 <= 0.5 * d
        doc = fake_document((g["x_m"], g["y_m"]), d, status="optimal" if reachable else "infeasible")
        doc["origin"] = data.get("origin")
        return SimpleNamespace(document=doc, result=("result", id(planner)), ocp=None, goal=(g["x_m"], g["y_m"]),
                               duration_s=d)

    def replan(self, previous: Any, *, state: dict[str, float], time_s: float, current: dict[str, Any] | None,
               planner: Any, data_dir: Path) -> Any:
        self._wait_gate()
        warm = not isinstance(previous, dict)
        same_planner = warm and previous.result[1] == id(planner)
        self.replans.append({"warm": warm, "same_planner": same_planner, "state": state, "time_s": time_s})
        if warm:
            goal, d = previous.goal, previous.duration_s
        else:
            traj = previous["trajectory"]
            goal, d = (traj["states"]["x_m"][-1], traj["states"]["y_m"][-1]), traj["t_s"][-1]
        if time_s >= d:
            raise ModelInputError("time_s", time_s, f"must be before the end of the mission ({d} s)")
        doc = fake_document(goal, d, t0_s=time_s, start=(state.get("x_m", 0.0), state.get("y_m", 0.0)))
        return SimpleNamespace(document=doc, result=("result", id(planner)), ocp=None, goal=goal, duration_s=d)

    def compare_mission(self, data: dict[str, Any], *, planner: Any, data_dir: Path, quick: bool = False) -> Any:
        """A comparison-shaped dict (schema tidepath.compare/1) with one optimum and one baseline row."""
        self._wait_gate()
        g = data["geometry"]["goal"]
        return {"schema": "tidepath.compare/1", "quick": quick,
                "rows": [{"name": "optimum", "energy_J": 100.0, "saving_pct": None},
                         {"name": "crabbed_constant_speed", "energy_J": 125.0, "saving_pct": 20.0}],
                "goal_m": [g["x_m"], g["y_m"]]}

    def vehicle_catalog(self) -> list[dict[str, Any]]:
        return [{"id": v, "summary": f"the {v}", "source": "fake", "parameters": []} for v in self.VEHICLES]


@pytest.fixture
def fake_service() -> FakeService:
    """An instant fake planning service."""
    return FakeService()


@pytest.fixture
def make_client(tmp_path: Path) -> Iterator[Callable[..., Any]]:
    """``make_client(service=None, database_url=None, **settings)``: a TestClient on a new app whose
    default database is ``tmp_path/tidepath.db``; every client is closed (its app shut down) at the end.
    ``client.app_ctx`` is the app's context (store, jobs, settings)."""
    from fastapi.testclient import TestClient

    from api.http import Settings, create_app

    clients: list[Any] = []

    def make(service: Any = None, **overrides: Any) -> Any:
        opts: dict[str, Any] = {"state_dir": tmp_path, "data_dir": tmp_path / "data", "workers": 2,
                                "queue_size": 2, "sync_timeout_s": 5.0}
        opts.update(overrides)
        app = create_app(Settings(**opts), service=service)
        client = TestClient(app, raise_server_exceptions=False)
        client.__enter__()
        client.app_ctx = app.state.ctx  # type: ignore[attr-defined]
        clients.append(client)
        return client

    yield make
    for c in reversed(clients):
        c.__exit__(None, None, None)


# -- PostgreSQL ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PostgresServer:
    """A running throwaway PostgreSQL cluster on 127.0.0.1."""

    bindir: Path
    port: int
    user: str | None
    """The OS user postgres runs as when the tests run as root (postgres refuses root)."""

    def run(self, *args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
        """Run a PostgreSQL program (from bindir) as the cluster's OS user."""
        cmd = [str(self.bindir / args[0]), *args[1:]]
        if self.user is not None:
            cmd = ["runuser", "-u", self.user, "--", *cmd]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)

    def url(self, database: str) -> str:
        """SQLAlchemy URL of a database on this server."""
        return f"postgresql+psycopg://postgres@127.0.0.1:{self.port}/{database}"


def _postgres_bindir() -> Path | None:
    initdb = shutil.which("initdb")
    if initdb and shutil.which("pg_ctl"):
        return Path(os.path.realpath(initdb)).parent
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"),
                   key=lambda p: [int(x) for x in Path(p).parent.parent.name.split(".") if x.isdigit()])
    return Path(found[-1]).parent if found else None


def _install_postgres() -> str | None:
    """apt-get install postgresql (CI, as root); None on success, else why not."""
    steps = (["apt-get", "update"], ["apt-get", "install", "-y", "--no-install-recommends", "postgresql"])
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for cmd in steps:
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return f"{' '.join(cmd)} failed: {exc}"
        if res.returncode != 0:
            return f"{' '.join(cmd)} exited {res.returncode}: {res.stderr.strip()[-300:]}"
    return None


def _os_user_for_postgres() -> str:
    """A non-root OS user to run postgres as: 'postgres' if it exists, else one made for the tests."""
    for name in ("postgres", "tidepath-pg"):
        with contextlib.suppress(KeyError):
            pwd.getpwnam(name)
            return name
    subprocess.run(["useradd", "--system", "--no-create-home", "--shell", "/usr/sbin/nologin", "tidepath-pg"],
                   check=True, capture_output=True, timeout=30)
    return "tidepath-pg"


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="session")
def postgres_server() -> Iterator[PostgresServer]:
    """A PostgreSQL server for this test session on 127.0.0.1 (skipped, with the reason, when it cannot
    be had; in CI as root it is installed with apt-get when missing, and must start)."""
    try:
        import psycopg  # noqa: F401
    except ImportError:
        pytest.skip("psycopg is not installed (pip install 'psycopg[binary]')")
    bindir = _postgres_bindir()
    is_root = hasattr(os, "geteuid") and os.geteuid() == 0
    if bindir is None:
        if not (is_root and os.environ.get("CI")):
            pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) not found; in CI as root they are installed")
        why = _install_postgres()
        bindir = _postgres_bindir()
        if bindir is None:
            pytest.fail(f"could not install PostgreSQL in CI: {why}")
    user = _os_user_for_postgres() if is_root else None
    root = Path(tempfile.mkdtemp(prefix="tidepath-pg-"))
    if user is not None:
        os.chmod(root, 0o755)
        shutil.chown(root, user=user)
    data, log = root / "data", root / "server.log"
    server = PostgresServer(bindir=bindir, port=free_port(), user=user)
    init = server.run("initdb", "-D", str(data), "-U", "postgres", "-A", "trust", "-E", "UTF8", "--no-sync",
                      timeout=120)
    if init.returncode != 0:
        shutil.rmtree(root, ignore_errors=True)
        pytest.fail(f"initdb failed: {init.stderr.strip()[-500:]}")
    opts = f"-h 127.0.0.1 -p {server.port} -k {root} -c fsync=off -c full_page_writes=off"
    start = server.run("pg_ctl", "-D", str(data), "-l", str(log), "-o", opts, "-w", "-t", "60", "start", timeout=90)
    try:
        if start.returncode != 0:
            text = log.read_text(errors="replace")[-800:] if log.exists() else ""
            pytest.fail(f"PostgreSQL did not start: {start.stderr.strip()[-300:]} {text}")
        yield server
    finally:
        server.run("pg_ctl", "-D", str(data), "-m", "fast", "-w", "-t", "30", "stop", timeout=60)
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture
def postgres_url(postgres_server: PostgresServer) -> str:
    """A new empty database on the session's PostgreSQL server."""
    import uuid

    name = f"tidepath_{uuid.uuid4().hex[:12]}"
    res = postgres_server.run("createdb", "-h", "127.0.0.1", "-p", str(postgres_server.port), "-U", "postgres", name)
    if res.returncode != 0:
        pytest.fail(f"createdb failed: {res.stderr.strip()}")
    return postgres_server.url(name)
