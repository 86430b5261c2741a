"""Batch planning on Dask: scaling from 1 to 2 workers, per-task overhead, NLP cache hit rate, an ensemble.

Cases (full / quick):

- ``batch_muv_transits``: 64 / 8 mUV transits (the source transit with an 8 x 8 / 4 x 2 grid of
  goals, 300 s each) planned by a bare in-process loop (one Planner, ``plan_mission`` in turn), and
  by ``api.service.batch.run_tasks`` on an embedded LocalCluster of 1 and of 2 single-threaded
  worker processes (each run on a fresh SQLite store; the loop's process and every worker first plan one small
  warm-up mission of another structure on a throwaway planner, so all start with the solver stack
  loaded and their NLP caches cold). Records: wall time, speedup
  (1 worker / 2 workers; target >= 1.7 on 2 cores), the per-task overhead of Dask and the store
  ((1 worker - loop) / loop; target <= 10 %), the workers' busy fraction (the sum of the tasks'
  own wall times over workers x the run's wall time: 1 - it is the time Dask, the transfers and
  the store cost, a measure that a loaded machine distorts less than the ratios), and the NLP
  cache hit rate of the batch. On a machine other work loads, wall-clock ratios mean little; the
  CPU time of the tasks against the loop's (``cpu_overhead_vs_loop``) and the 1-minute load average
  at the end are recorded too.
- ``ensemble_muv_transit``: the source transit against 20 / 4 members of a sheared current on the
  2 workers of the scaling run (their NLP caches warm from it): member plans, then every member
  plan re-simulated on every member (N x N) for the robust plan. Records: wall time, the robust
  plan's expected energy, worst-case goal error and spread.

Run standalone::

    .venv/bin/python -m benchmarks.bench_batch            # 64 missions, 20 members
    .venv/bin/python -m benchmarks.bench_batch --quick    # 8 missions, 4 members (about 30 s)
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import fix_threads, print_records, record, write_results

THREADS = fix_threads()

import yaml  # noqa: E402

from api.service import library_dir, new_planner, plan_mission  # noqa: E402
from api.service.batch import batch_summary, dask_client, run_tasks  # noqa: E402
from api.service.batch_jobs import execute, prepare_spec  # noqa: E402
from api.service.batch_spec import inline_only  # noqa: E402
from api.service.batch_store import BatchStore  # noqa: E402

CASE = "batch_muv_transits"


def _transit() -> dict[str, Any]:
    return yaml.safe_load((library_dir() / "muv_source_transit.yaml").read_text(encoding="utf-8"))


def _spec(quick: bool) -> dict[str, Any]:
    xs = [40.0, 50.0, 60.0, 70.0] if quick else [40.0 + 5.0 * i for i in range(8)]
    ys = [20.0, 30.0] if quick else [10.0 + 5.0 * j for j in range(8)]
    return {"name": "goal grid", "mission": _transit(), "goal_grid": {"x_m": xs, "y_m": ys}}


def _warm_up() -> None:
    """Load the solver stack (imports, IPOPT's library, CasADi's first builds) with one small plan on a
    throwaway planner, so the timed runs start warm but with cold NLP caches (the loop's and the workers')."""
    mission = {**_transit(), "planner": {"intervals": 12}, "name": "warm-up"}
    plan_mission(mission, planner=new_planner(), data_dir=library_dir())


def _dask_run(tasks: list[Any], client: Any, workers: int) -> tuple[float, dict[str, Any], int]:
    """(wall s, the batch summary, plans stored) of ``tasks`` on ``client``'s ``workers``, on a fresh store."""
    with tempfile.TemporaryDirectory() as tmp:
        store = BatchStore(f"sqlite:///{Path(tmp) / 'bench.db'}")
        t0 = time.perf_counter()
        report = run_tasks(client, tasks, store, f"bench-{workers}")
        wall = time.perf_counter() - t0
        summary = batch_summary(tasks, store, report)
        rows = store.plan_rows([t.key for t in tasks])
        busy = sum(float(r["meta"].get("wall_s", 0.0)) for r in rows.values())
        summary["worker_busy_fraction"] = busy / (workers * wall)
        summary["task_cpu_s"] = sum(float(r["meta"].get("cpu_s", 0.0)) for r in rows.values())
        stored = store.counts()["batch_plans"]
        store.close()
    return wall, summary, stored


def _records(n: int, t_loop: float, c_loop: float, loop_ok: int, one: tuple, two: tuple) -> list[dict[str, Any]]:
    (t1, s1, n1), (t2, s2, n2) = one, two
    load = os.getloadavg()[0]
    return [
        record(CASE, f"bare in-process loop, {n} missions", [t_loop], missions=n, verified=loop_ok,
               per_task_s=t_loop / n, cpu_s=c_loop, load_average_1min=load),
        record(CASE, f"Dask LocalCluster 1 worker, {n} missions", [t1], missions=n, stored=n1,
               verified=s1["succeeded"], per_task_s=t1 / n, overhead_vs_loop=(t1 - t_loop) / t_loop,
               overhead_target_max=0.10, task_cpu_s=s1["task_cpu_s"],
               cpu_overhead_vs_loop=s1["task_cpu_s"] / c_loop - 1,
               worker_busy_fraction=s1["worker_busy_fraction"],
               cache_hit_rate=s1["cache"]["hit_rate"], plan_reuse_rate=s1["cache"]["plan_reuse_rate"]),
        record(CASE, f"Dask LocalCluster 2 workers, {n} missions", [t2], missions=n, stored=n2,
               verified=s2["succeeded"], per_task_s=t2 / n, speedup_vs_1_worker=t1 / t2, speedup_target_min=1.7,
               worker_busy_fraction=s2["worker_busy_fraction"],
               cache_hit_rate=s2["cache"]["hit_rate"], plan_reuse_rate=s2["cache"]["plan_reuse_rate"]),
    ]


def ensemble(quick: bool, client: Any) -> list[dict[str, Any]]:
    """The source transit against N sheared-current members on ``client`` (2 workers), with the robust plan."""
    n = 4 if quick else 20
    members = [{"kind": "shear", "east_m_s": 0.05 * (k / (n - 1) - 0.5), "north_m_s": -0.02 * k / (n - 1),
                "deast_dy_per_s": 0.001 * (k / (n - 1) - 0.5)} for k in range(n)]
    spec = {"kind": "ensemble", "name": f"{n} members", "mission": copy.deepcopy(_transit()), "members": members}
    prepared = prepare_spec(spec, data_dir=library_dir(), loader=inline_only)
    with tempfile.TemporaryDirectory() as tmp:
        store = BatchStore(f"sqlite:///{Path(tmp) / 'bench.db'}")
        t0 = time.perf_counter()
        doc = execute(prepared, client, store)
        wall = time.perf_counter() - t0
        store.close()
    rb = doc["ensemble"]["robust"] or {}
    return [record("ensemble_muv_transit", f"{n} members, 2 workers: member plans + {n} x {n} re-simulations", [wall],
                   members=n, verified=doc["succeeded"], simulations=doc["ensemble"].get("simulations"),
                   robust_member=rb.get("candidate_member"), expected_energy_J=rb.get("expected_energy_J"),
                   worst_goal_error_m=rb.get("worst_goal_error_m"), energy_spread_J=rb.get("energy_spread_J"),
                   cache_hit_rate=doc["cache"]["hit_rate"])]


def run(quick: bool) -> list[dict[str, Any]]:
    """Every case: the loop, 1 worker, 2 workers (the same missions), then the ensemble on the 2 workers."""
    lib = library_dir()
    tasks = prepare_spec(_spec(quick), data_dir=lib, loader=inline_only).tasks
    n = len(tasks)
    _warm_up()
    planner = new_planner()
    t0, c0 = time.perf_counter(), time.process_time()
    loop_ok = sum(bool(plan_mission(t.mission, planner=planner, data_dir=lib).document["success"]) for t in tasks)
    t_loop, c_loop = time.perf_counter() - t0, time.process_time() - c0
    with dask_client(None, 1) as client:
        client.run(_warm_up)
        one = _dask_run(tasks, client, 1)
    with dask_client(None, 2) as client:
        client.run(_warm_up)
        two = _dask_run(tasks, client, 2)
        ens = ensemble(quick, client)
    return _records(n, t_loop, c_loop, loop_ok, one, two) + ens


def main(quick: bool = False) -> list[dict[str, Any]]:
    recs = run(quick)
    print_records(recs)
    print(f"threads {THREADS}; wrote {write_results('batch', recs)}")
    return recs


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args(sys.argv[1:]).quick)
