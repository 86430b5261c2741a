"""Batch planning on a real Dask LocalCluster (2 worker processes, one thread each).

The batch's plans equal the same missions planned in-process; the store holds each plan once
(after an interrupted and resumed batch, and after a worker is killed mid-batch); an ensemble of
5 current members gets a robust plan whose re-simulated energies match a direct simulation; a
fleet of 3 vehicles on 9 cells gets the assignment a brute force finds optimal.
"""

from __future__ import annotations

import copy
import itertools
import math
import os
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from api.service.batch import MALLOC_THRESHOLDS, run_tasks, solve_plan_task
from api.service.batch_jobs import execute, prepare_spec, resume, status
from api.service.batch_spec import expand_batch, file_loader, inline_only
from api.service.batch_store import BatchStore
from api.service.fleet import assign_cells
from api.service.planning import new_planner, plan_mission, validate_mission
from missions.build import build_ocp
from models.errors import ModelInputError
from models.simulate import PiecewiseConstant, simulate
from tests.conftest import LIBRARY, SOURCE_TRANSIT

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    """A real LocalCluster: 2 worker processes, one thread each (closed after the module)."""
    import dask
    from distributed import Client, LocalCluster, fire_and_forget

    from api.service.batch import WORKER_CONFIG, WORKER_ENV

    with dask.config.set(WORKER_CONFIG):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                               env=dict(WORKER_ENV))
    c = Client(cluster)
    c.wait_for_workers(2)
    for w in c.scheduler_info()["workers"]:  # the workers import the planner while this process plans the reference
        fire_and_forget(c.submit(_warm_up, workers=[w], pure=False))
    yield c
    c.close()
    cluster.close()


def _warm_up() -> None:
    import api.service.planning  # noqa: F401


@pytest.fixture
def store(tmp_path: Path) -> Iterator[BatchStore]:
    s = BatchStore(f"sqlite:///{tmp_path / 'batch.db'}")
    yield s
    s.close()


TRANSIT = {**copy.deepcopy(SOURCE_TRANSIT), "planner": {"intervals": 30}}
"""The source transit on a coarser mesh (30 intervals; it still verifies to 5 cm): cheaper plans."""


def transit(goal_x: float, goal_y: float, duration_s: float = 300.0) -> dict[str, Any]:
    m = copy.deepcopy(TRANSIT)
    m["timing"]["duration_s"] = duration_s
    m["geometry"]["goal"].update({"x_m": goal_x, "y_m": goal_y})
    return m


SPEC8 = {"mission": TRANSIT, "goal_grid": {"x_m": [50.0, 60.0], "y_m": [20.0, 30.0]},
         "sweep": {"timing.duration_s": [280.0, 300.0]}}
"""Eight transits: a 2 x 2 grid of goals at two durations."""


def missions8() -> list[dict[str, Any]]:
    """SPEC8's missions as a plain list (the same content keys as the sweep)."""
    return [transit(x, y, d) for d in (280.0, 300.0) for x in (50.0, 60.0) for y in (20.0, 30.0)]


@pytest.fixture(scope="module")
def reference() -> dict[str, float]:
    """The eight missions planned in this process with one planner: objective by content key."""
    tasks = expand_batch({"missions": missions8()}, data_dir=LIBRARY, loader=inline_only)
    pl = new_planner()
    return {t.key: plan_mission(t.mission, planner=pl, data_dir=LIBRARY).document["objective"] for t in tasks}


def assert_matches(store: BatchStore, tasks: list[Any], reference: dict[str, float]) -> None:
    for t in tasks:
        got = store.plan(t.key)
        assert got is not None and got["success"] and got["mission"] == t.mission
        ref = reference[t.key]
        assert abs(got["objective"] - ref) <= 1e-9 * max(1.0, abs(ref))


# -- a batch of 8 ------------------------------------------------------------------------------------
def test_a_batch_of_8_missions_is_planned_stored_and_equals_single_plans(client: Any, store: BatchStore,
                                                                         reference: dict[str, float]) -> None:
    prepared = prepare_spec(copy.deepcopy(SPEC8), data_dir=LIBRARY, loader=file_loader(LIBRARY))
    assert len(prepared.tasks) == 8 and {t.key for t in prepared.tasks} == set(reference)
    doc = execute(prepared, client, store)
    assert doc["state"] == "done" and doc["succeeded"] == 8
    assert store.counts()["batch_plans"] == 8
    assert_matches(store, prepared.tasks, reference)
    cache = doc["cache"]
    # 8 plans of one structure on 2 workers: each worker builds it once, every later plan reuses it
    # (a refinement round on a finer mesh is a new structure: a miss of its own)
    assert cache["plans_reusing_a_built_nlp"] >= 6 and cache["hits"] >= 6 and cache["lookups"] >= 8
    assert cache["hit_rate"] == cache["hits"] / cache["lookups"]
    # the same spec again: the same batch, nothing submitted, still 8 plans
    again = execute(prepare_spec(copy.deepcopy(SPEC8), data_dir=LIBRARY, loader=file_loader(LIBRARY)), client, store)
    assert again["batch_id"] == doc["batch_id"] and again["last_run"]["submitted"] == 0
    assert store.counts()["batch_plans"] == 8 and store.counts()["batches"] == 1


class InterruptError(Exception):
    """Stands for a Ctrl-C or a killed client mid-batch."""


def test_an_interrupted_batch_keeps_its_plans_and_resumes_the_rest(client: Any, store: BatchStore,
                                                                   reference: dict[str, float]) -> None:
    prepared = prepare_spec({"missions": missions8()}, data_dir=LIBRARY, loader=inline_only)
    seen: list[str] = []

    def stop_after_three(res: dict[str, Any]) -> None:
        seen.append(res["key"])
        if len(seen) == 3:
            raise InterruptError

    with pytest.raises(InterruptError):
        execute(prepared, client, store, on_result=stop_after_three)
    assert store.present([t.key for t in prepared.tasks]) == set(seen)
    st = status(store, prepared.id)
    assert st is not None and st["state"] == "interrupted" and st["done"] == 3 and st["pending"] == 5
    doc = resume(store, prepared.id, client)
    assert doc["state"] == "done" and doc["last_run"]["already_stored"] == 3 and doc["last_run"]["submitted"] == 5
    assert store.counts()["batch_plans"] == 8
    assert_matches(store, prepared.tasks, reference)


# -- an ensemble of 5 ----------------------------------------------------------------------------------
def _member_currents() -> list[dict[str, Any]]:
    """Five members of a sheared current (the energy of one control sequence differs between them)."""
    return [{"kind": "shear", "east_m_s": 0.01 * k, "north_m_s": -0.004 * k, "deast_dy_per_s": 0.0004 * (k - 2)}
            for k in range(5)]


def zoh(doc: dict[str, Any], dt_s: float) -> tuple[float, PiecewiseConstant]:
    """The plan's controls held over dt_s at their interval midpoints, made here independently."""
    tr = doc["trajectory"]
    t = np.asarray(tr["t_s"])
    keep = np.concatenate([[True], np.diff(t) > 0])
    t = t[keep]
    u = np.column_stack([np.asarray(v)[keep] for v in tr["controls"].values()])
    T = float(t[-1] - t[0])
    starts = t[0] + dt_s * np.arange(math.ceil(T / dt_s - 1e-9))
    vals = [tuple(float(np.interp(min(s + dt_s / 2, t[-1]), t, u[:, j])) for j in range(u.shape[1])) for s in starts]
    return T, PiecewiseConstant(tuple(map(float, starts)), tuple(vals))


def test_an_ensemble_of_5_members_has_plans_and_a_robust_plan_that_resimulates(client: Any,
                                                                               store: BatchStore) -> None:
    spec = {"kind": "ensemble", "mission": copy.deepcopy(TRANSIT), "members": _member_currents(),
            "robust": {"control_dt_s": 1.0}}
    prepared = prepare_spec(spec, data_dir=LIBRARY, loader=inline_only)
    doc = execute(prepared, client, store)
    ens = doc["ensemble"]
    assert doc["succeeded"] == 5 and len(ens["candidates"]) == 5 and ens["simulations"] == 25
    rb = ens["robust"]
    worst = [c["worst_goal_error_m"] for c in ens["candidates"]]
    assert rb["worst_goal_error_m"] == min(worst)
    kb = rb["candidate_member"]
    chosen = store.plan(prepared.tasks[kb].key)
    T, pc = zoh(chosen, 1.0)
    energies = []
    for k, task in enumerate(prepared.tasks):
        ocp = build_ocp(validate_mission(task.mission), data_dir=LIBRARY).ocp
        sim = simulate(ocp.model, ocp.start_vector(), pc, T, current=ocp.current, dt_s=1.0, method="rk4", substeps=4)
        energies.append(sim.total_energy_J)
        row = ens["members"][k]
        assert abs(row["robust_energy_J"] - sim.total_energy_J) <= 1e-9 * sim.total_energy_J
        end = sim.x[-1, [ocp.model.state_index("x"), ocp.model.state_index("y")]]
        goal = (chosen["trajectory"]["states"]["x_m"][-1], chosen["trajectory"]["states"]["y_m"][-1])
        assert abs(row["robust_goal_error_m"] - math.dist(end, goal)) <= 1e-9
    assert abs(rb["expected_energy_J"] - float(np.mean(energies))) <= 1e-9 * rb["expected_energy_J"]
    assert abs(rb["energy_spread_J"] - (max(energies) - min(energies))) <= 1e-6
    # each plan re-simulated on its own member reproduces its planned energy (controls held over 1 s)
    for c in ens["candidates"]:
        own = ens["members"][c["candidate_member"]]["plan_energy_J"]
        assert abs(c["own_member_energy_J"] - own) <= 0.01 * own
        assert c["own_member_goal_error_m"] < 1.0


# -- a fleet of 3 on 9 cells ---------------------------------------------------------------------------
FLEET = {"kind": "fleet", "name": "three on nine", "cruise_speed_m_s": 0.2, "return_to_start": True,
         "mission": {"planner": {"tolerance_m": 0.3}},
         "vehicles": [{"name": "a", "vehicle": {"id": "muv"}, "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
                       "capacity": 3},
                      {"name": "b", "vehicle": {"id": "muv"}, "start": {"x_m": 60.0, "y_m": 0.0, "heading_deg": 90.0},
                       "capacity": 3},
                      {"name": "c", "vehicle": {"id": "muv"}, "start": {"x_m": 30.0, "y_m": 60.0,
                                                                         "heading_deg": 0.0}, "capacity": 3}],
         "cells": [{"x_m": 10.0 + 20.0 * i, "y_m": 10.0 + 20.0 * j} for j in range(3) for i in range(3)]}


def brute_force(cost: np.ndarray, capacity: list[int]) -> float:
    best = math.inf
    for owner in itertools.product(range(cost.shape[0]), repeat=cost.shape[1]):
        if all(owner.count(k) <= capacity[k] for k in range(cost.shape[0])):
            best = min(best, sum(cost[o, j] for j, o in enumerate(owner)))
    return best


def test_assignment_is_optimal_against_brute_force_on_random_costs() -> None:
    rng = np.random.default_rng(7)
    for _ in range(3):
        cost = rng.uniform(1.0, 100.0, size=(3, 9))
        owner = assign_cells(cost, [3, 3, 3])
        assert sorted(owner.count(k) for k in range(3)) == [3, 3, 3]
        assert abs(sum(cost[o, j] for j, o in enumerate(owner)) - brute_force(cost, [3, 3, 3])) <= 1e-9
    uneven = rng.uniform(1.0, 100.0, size=(3, 9))
    owner = assign_cells(uneven, [5, 2, 4])
    assert abs(sum(uneven[o, j] for j, o in enumerate(owner)) - brute_force(uneven, [5, 2, 4])) <= 1e-9


def test_a_fleet_of_3_vehicles_on_9_cells(client: Any, store: BatchStore) -> None:
    prepared = prepare_spec(copy.deepcopy(FLEET), data_dir=LIBRARY, loader=inline_only)
    plan = prepared.extra
    cost = np.asarray(plan["cost_J"])
    assert cost.shape == (3, 9)
    assert abs(plan["assignment_cost_J"] - brute_force(cost, [3, 3, 3])) <= 1e-9
    assert sorted(plan["assignment"].count(n) for n in "abc") == [3, 3, 3]
    doc = execute(prepared, client, store)
    fleet = doc["fleet"]
    assert doc["succeeded"] == 3 and fleet["all_routes_planned"]
    energies = [store.plan(r["plan_key"])["energy_J"]["total"] for r in fleet["routes"]]
    assert abs(fleet["fleet_total_energy_J"] - sum(energies)) <= 1e-9 * sum(energies)
    assert fleet["makespan_s"] == max(r["duration_s"] for r in fleet["routes"])
    for r in fleet["routes"]:
        d = store.plan(r["plan_key"])
        assert abs(d["trajectory"]["t_s"][-1] - d["trajectory"]["t_s"][0] - r["duration_s"]) <= 1e-6
        wps = d["mission"]["geometry"]["waypoints"]
        assert len(wps) == 3 and d["mission"]["geometry"]["goal"]["x_m"] == d["mission"]["start"]["x_m"]
        # the cheap estimate bounds the planned route's energy from above (out-and-back trips)
        assert d["energy_J"]["total"] <= r["estimated_energy_J"]


# -- bad specs -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("spec", "field"), [
    ({"missions": [SOURCE_TRANSIT, {**SOURCE_TRANSIT, "timing": {"mode": "fixed", "duration_s": -5.0}}]},
     "missions[1].timing.duration_s"),
    ({"mission": SOURCE_TRANSIT, "sweep": {"timing.duration_s": []}}, "sweep.timing.duration_s"),
    ({"mission": SOURCE_TRANSIT, "sweep": {"x": list(range(200)), "y": list(range(200))}}, "sweep"),
    ({"kind": "swarm", "missions": [SOURCE_TRANSIT]}, "kind"),
    ({"missions": ["muv_source_transit.yaml"]}, "missions[0]"),
    ({"kind": "ensemble", "mission": SOURCE_TRANSIT, "members": [{"kind": "uniform", "east_m_s": 0.1}]}, "members"),
    ({"kind": "ensemble", "mission": SOURCE_TRANSIT, "members": [{"kind": "uniform"}] * 2,
      "robust": {"criterion": "luck"}}, "robust.criterion"),
    ({**FLEET, "cruise_speed_m_s": 2.0}, "cruise_speed_m_s"),
    ({**FLEET, "vehicles": [{**FLEET["vehicles"][0], "capacity": 2}]}, "vehicles.capacity"),
])
def test_bad_specs_name_the_field(spec: dict[str, Any], field: str) -> None:
    with pytest.raises(ModelInputError) as err:
        prepare_spec(copy.deepcopy(spec), data_dir=LIBRARY, loader=inline_only)
    assert err.value.field == field, str(err.value)


# -- the CLI and the HTTP API --------------------------------------------------------------------------
def test_cli_batch_plans_a_sweep_writes_outputs_and_resumes(client: Any, tmp_path: Path,
                                                            reference: dict[str, float]) -> None:
    import json as _json
    import shutil

    import yaml
    from typer.testing import CliRunner

    from api.cli import app

    shutil.copy(LIBRARY / "muv_source_transit.yaml", tmp_path / "transit.yaml")
    spec = tmp_path / "sweep.yaml"
    spec.write_text(yaml.safe_dump({"name": "two goals", "mission": "transit.yaml",
                                    "goal_grid": {"x_m": [50.0, 60.0], "y_m": [20.0]}}), encoding="utf-8")
    args = ["batch", str(spec), "--scheduler", client.scheduler.address, "--store", str(tmp_path / "b.db")]
    runner = CliRunner()
    r = runner.invoke(app, [*args, "--out", str(tmp_path / "out"), "--json"])
    assert r.exit_code == 0, r.output
    doc = _json.loads(r.stdout)
    assert doc["state"] == "done" and doc["tasks"] == 2 and doc["last_run"]["stored"] == 2
    assert len(list((tmp_path / "out" / "plans").glob("*.json"))) == 2
    assert _json.loads((tmp_path / "out" / "batch.json").read_text())["batch_id"] == doc["batch_id"]
    again = runner.invoke(app, args)
    assert again.exit_code == 0 and "0 submitted" in again.stdout and "2 already stored" in again.stdout
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"mission": "transit.yaml", "sweep": {"timing.duration_s": [300.0, -1.0]}}))
    r = runner.invoke(app, ["batch", str(bad), "--scheduler", client.scheduler.address,
                            "--store", str(tmp_path / "b.db")])
    assert r.exit_code == 2 and "timing.duration_s" in r.stderr and "-1.0" in r.stderr


def test_http_batches_post_poll_results_and_errors(client: Any, tmp_path: Path, reference: dict[str, float]) -> None:
    from fastapi.testclient import TestClient

    from api.http import Settings, create_app

    app = create_app(Settings(state_dir=tmp_path, sync_timeout_s=120.0), dask_scheduler=client.scheduler.address)
    with TestClient(app, raise_server_exceptions=False) as http:
        spec = {"name": "three", "missions": missions8()[:3]}
        r = http.post("/v1/batches", json=spec)
        assert r.status_code == 202, r.text
        bid = r.json()["batch_id"]
        assert r.headers["location"] == f"/v1/batches/{bid}" and r.json()["tasks"] == 3
        body = poll_batch(http, bid)
        assert body["state"] == "done" and body["succeeded"] == 3 and body["cache"]["lookups"] >= 3
        for row in body["results"]:
            plan = http.get(row["plan"])
            assert plan.status_code == 200
            ref = reference[row["key"]]
            assert abs(plan.json()["objective"] - ref) <= 1e-9 * max(1.0, abs(ref))
        r2 = http.post("/v1/batches", json=spec)
        assert r2.status_code == 202 and r2.json()["batch_id"] == bid
        again = poll_batch(http, bid)
        assert again["last_run"]["submitted"] == 0 and app.state.batches.store.counts()["batch_plans"] == 3
        bad = http.post("/v1/batches", json={"missions": [SOURCE_TRANSIT, {**SOURCE_TRANSIT, "timing": {
            "mode": "fixed", "duration_s": -300.0}}]})
        assert bad.status_code == 422
        err = bad.json()["error"]
        assert err["code"] == "invalid_spec" and err["field"] == "missions[1].timing.duration_s"
        assert http.post("/v1/batches", json={"missions": ["a.yaml"]}).json()["error"]["field"] == "missions[0]"
        assert http.get("/v1/batches/nope").status_code == 404
        assert http.get(f"/v1/batches/{bid}/plans/{'0' * 64}").status_code == 404
        assert http.get(f"/v1/batches/{bid}/plot").status_code == 404


def poll_batch(http: Any, bid: str, deadline_s: float = 120.0) -> dict[str, Any]:
    import time

    t_end = time.monotonic() + deadline_s
    while True:
        r = http.get(f"/v1/batches/{bid}")
        if r.status_code != 202 or time.monotonic() > t_end:
            assert r.status_code == 200, r.text
            return r.json()  # type: ignore[no-any-return]
        time.sleep(0.05)


# -- faults (last: the cluster then restarts the killed worker in the background) -----------------------
def test_a_worker_killed_mid_batch_loses_nothing_and_stores_nothing_twice(client: Any, store: BatchStore,
                                                                          reference: dict[str, float]) -> None:
    tasks = expand_batch({"missions": missions8()}, data_dir=LIBRARY, loader=inline_only)
    killed: list[int] = []

    def kill_a_busy_worker(_res: dict[str, Any]) -> None:
        if killed:
            return
        busy = [w for w, keys in client.processing().items() if keys]
        pids = client.run(os.getpid, workers=busy[:1])
        for pid in pids.values():
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    report = run_tasks(client, tasks, store, "killed-batch", on_result=kill_a_busy_worker)
    assert killed, "no worker was busy to kill"
    assert report.stored == 8 and report.failed == 0 and report.duplicates == 0
    assert store.counts()["batch_plans"] == 8
    assert_matches(store, tasks, reference)
    for t in tasks:  # a late second result of the same task is refused by the store
        assert store.put_plan(t.key, store.plan(t.key), {}) is False
    assert store.counts()["batch_plans"] == 8


def test_an_ensemble_from_a_netcdf_member_dimension_splits_into_one_file_per_member(tmp_path: Path) -> None:
    import xarray as xr

    from models.currents.analytic import UniformCurrent
    from models.currents.gridded import write_netcdf

    xy = np.arange(-50.0, 151.0, 25.0)
    parts = []
    for k in range(3):
        p = write_netcdf(UniformCurrent(east_m_s=0.02 * k, north_m_s=-0.01 * k), tmp_path / f"m{k}.nc", xy, xy)
        with xr.open_dataset(p) as ds:
            parts.append(ds.load())
    xr.concat(parts, dim="member").to_netcdf(tmp_path / "ens.nc")
    mission = {**copy.deepcopy(TRANSIT), "current": {"kind": "gridded", "path": "ens.nc"}}
    spec = {"kind": "ensemble", "mission": mission, "members": {"netcdf": "ens.nc", "dimension": "member"}}
    prepared = prepare_spec(spec, data_dir=tmp_path, loader=inline_only)
    assert len(prepared.tasks) == 3 and len({t.key for t in prepared.tasks}) == 3
    for k, task in enumerate(prepared.tasks):
        cur = task.mission["current"]
        assert cur["kind"] == "gridded" and cur["path"].startswith(".tidepath-members/")
        with xr.open_dataset(tmp_path / cur["path"]) as got:
            assert "member" not in got.dims
            assert np.allclose(got["uo"].values, parts[k]["uo"].values)
            assert np.allclose(got["vo"].values, parts[k]["vo"].values)
    again = prepare_spec(spec, data_dir=tmp_path, loader=inline_only)  # split once: the same files, keys
    assert [t.key for t in again.tasks] == [t.key for t in prepared.tasks]
    with pytest.raises(ModelInputError) as err:
        prepare_spec({**spec, "members": {"netcdf": "ens.nc", "dimension": "ensemble"}}, data_dir=tmp_path,
                     loader=inline_only)
    assert err.value.field == "members.dimension"


def _malloc_environment(dask_worker: Any) -> dict[str, Any]:
    import resource

    return {**{k: os.environ.get(k) for k in MALLOC_THRESHOLDS},
            "minflt": resource.getrusage(resource.RUSAGE_SELF).ru_minflt}


def test_embedded_workers_keep_their_freed_memory_for_reuse(client: Any) -> None:
    """Dask's nanny fixes MALLOC_TRIM_THRESHOLD_ at 64 kB, which made every large buffer of a solve a
    fresh mapping (12,000 page faults per plan, docs/batch.md "Measured"): the embedded workers start
    with tidepath's thresholds instead, and planning the same mission again faults few pages."""
    envs = client.run(_malloc_environment)
    assert envs and all({k: e[k] for k in MALLOC_THRESHOLDS} == MALLOC_THRESHOLDS for e in envs.values())
    task = prepare_spec({"missions": [transit(60.0, 20.0)]}, data_dir=LIBRARY, loader=inline_only).tasks[0]
    worker = next(iter(envs))
    client.submit(solve_plan_task, task, pure=False, workers=[worker]).result()  # warm: caches and heap
    before = client.run(_malloc_environment, workers=[worker])[worker]["minflt"]
    for _ in range(3):
        client.submit(solve_plan_task, task, pure=False, workers=[worker]).result()
    after = client.run(_malloc_environment, workers=[worker])[worker]["minflt"]
    assert (after - before) / 3 < 2000, after - before  # per plan: 34 here, 8,400 with the nanny's threshold
