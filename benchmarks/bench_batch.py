"""Batch planning on Dask: scaling from 1 to 2 workers, per-task overhead, NLP cache hit rate, an ensemble.

Cases (full / quick):

- ``batch_muv_transits``: 64 / 8 mUV transits (the source transit with an 8 x 8 / 4 x 2 grid of
  goals, 300 s each) planned by a bare in-process loop (one Planner, ``plan_mission`` in turn), and
  by ``api.service.batch.run_tasks`` on an embedded LocalCluster of 1 and of 2 single-threaded
  worker processes (each run on a fresh SQLite store; the loop's process and every worker first plan one small
  warm-up mission of another structure on a throwaway planner, so all start with the solver stack
  loaded and their NLP caches cold). Side by side: both clusters stay up, and each block of BLOCK
  (16) missions is planned by the loop, the 1-worker and the 2-worker cluster in turn (the order
  reversed every other block), PASSES (2) passes in the full run, each from cold NLP caches (the
  workers' planners dropped, a new loop planner). Records: the totals over all blocks, the
  speedup (the median of the blocks' 1 worker / 2 workers; target >= 1.7 on 2 cores), the
  per-task overhead of Dask and the store (the median of the blocks' (1 worker - loop) / loop;
  target <= 10 %), the workers' busy fraction (the sum of the tasks'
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
import statistics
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
BLOCK = 16
"""Missions per block: the loop, 1 worker and 2 workers plan each block in turn, so the machine's
drift (one run of the same loop varies by up to 15 % here, over minutes) cancels in the blocks'
ratios."""
PASSES = 2
"""Full run: the 64 missions this many times, each pass from cold NLP caches."""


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
        t0, c0 = time.perf_counter(), time.process_time()
        report = run_tasks(client, tasks, store, f"bench-{workers}")
        wall, cpu_here = time.perf_counter() - t0, time.process_time() - c0
        summary = batch_summary(tasks, store, report)
        rows = store.plan_rows([t.key for t in tasks])
        busy = sum(float(r["meta"].get("wall_s", 0.0)) for r in rows.values())
        summary["worker_busy_fraction"] = busy / (workers * wall)
        summary["task_cpu_s"] = sum(float(r["meta"].get("cpu_s", 0.0)) for r in rows.values())
        summary["client_cpu_s"] = cpu_here  # this process: the client, the store and the embedded scheduler
        stored = store.counts()["batch_plans"]
        store.close()
    return wall, summary, stored


def _reset_planners(dask_worker: Any) -> None:
    """Drop this worker's planners (``client.run`` on each worker between repetitions): every
    repetition starts with cold NLP caches, as the loop's fresh planner does."""
    dask_worker._tidepath_planners = {}


def _loop(tasks: list[Any], planner: Any) -> tuple[float, float, int]:
    """(wall s, CPU s, verified plans) of the bare in-process loop over ``tasks`` on ``planner``."""
    lib = library_dir()
    t0, c0 = time.perf_counter(), time.process_time()
    ok = sum(bool(plan_mission(t.mission, planner=planner, data_dir=lib).document["success"]) for t in tasks)
    return time.perf_counter() - t0, time.process_time() - c0, ok


def _median(values: list[float]) -> float:
    return float(statistics.median(values))


def _records(n: int, blocks: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The scaling case's records from the interleaved blocks: each configuration's total over all
    blocks, the overhead as the median of the blocks' (1 worker - loop) / loop, the speedup as the
    median of the blocks' 1 worker / 2 workers."""
    def total(cfg: str, i: int = 0) -> float:
        return float(sum(b[cfg][i] for b in blocks))

    def summ(cfg: str, key: str) -> float:
        return float(sum(b[cfg][1][key] for b in blocks))

    over = [b["one"][0] / b["loop"][0] - 1 for b in blocks]
    cpu_over = [b["one"][1]["task_cpu_s"] / b["loop"][1] - 1 for b in blocks]
    speed = [b["one"][0] / b["two"][0] for b in blocks]
    t_loop, t1, t2 = total("loop"), total("one"), total("two")
    s1, s2 = blocks[-1]["one"][1], blocks[-1]["two"][1]
    load = os.getloadavg()[0]
    m = len(blocks)
    return [
        record(CASE, f"bare in-process loop, {n} missions x {m // max(1, n // BLOCK)} passes", [t_loop], missions=n,
               blocks=m, verified=sum(b["loop"][2] for b in blocks), cpu_s=total("loop", 1),
               load_average_1min=load),
        record(CASE, "Dask LocalCluster 1 worker, the same missions", [t1], blocks=m,
               stored=sum(b["one"][2] for b in blocks), overhead_vs_loop=_median(over),
               overhead_vs_loop_blocks=over, overhead_of_totals=t1 / t_loop - 1, overhead_target_max=0.10,
               task_cpu_s=summ("one", "task_cpu_s"), cpu_overhead_vs_loop=_median(cpu_over),
               client_cpu_s=summ("one", "client_cpu_s"),
               worker_busy_fraction=_median([b["one"][1]["worker_busy_fraction"] for b in blocks]),
               cache_hit_rate=s1["cache"]["hit_rate"], plan_reuse_rate=s1["cache"]["plan_reuse_rate"]),
        record(CASE, "Dask LocalCluster 2 workers, the same missions", [t2], blocks=m,
               stored=sum(b["two"][2] for b in blocks), speedup_vs_1_worker=_median(speed),
               speedup_blocks=speed, speedup_of_totals=t1 / t2, speedup_target_min=1.7,
               task_cpu_s=summ("two", "task_cpu_s"), client_cpu_s=summ("two", "client_cpu_s"),
               worker_busy_fraction=_median([b["two"][1]["worker_busy_fraction"] for b in blocks]),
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
    """The scaling case, interleaved: per block of missions the loop, 1 worker and 2 workers in
    turn (the order reversed every other block), every pass from cold NLP caches; then the ensemble
    on the 2 workers."""
    lib = library_dir()
    tasks = prepare_spec(_spec(quick), data_dir=lib, loader=inline_only).tasks
    n = len(tasks)
    _warm_up()
    blocks: list[dict[str, Any]] = []
    with dask_client(None, 1) as one, dask_client(None, 2) as two:
        one.run(_warm_up)
        two.run(_warm_up)
        for _ in range(1 if quick else PASSES):
            planner = new_planner()  # cold caches for every pass, on every side
            one.run(_reset_planners)
            two.run(_reset_planners)
            for k, b0 in enumerate(range(0, n, BLOCK)):
                block = tasks[b0:b0 + BLOCK]
                runs = {"loop": lambda block=block, planner=planner: _loop(block, planner),
                        "one": lambda block=block: _dask_run(block, one, 1),
                        "two": lambda block=block: _dask_run(block, two, 2)}
                order = list(runs) if k % 2 == 0 else list(reversed(runs))
                blocks.append({name: runs[name]() for name in order})
        ens = ensemble(quick, two)
    return _records(n, blocks) + ens


def main(quick: bool = False) -> list[dict[str, Any]]:
    recs = run(quick)
    print_records(recs)
    print(f"threads {THREADS}; wrote {write_results('batch', recs)}")
    return recs


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args(sys.argv[1:]).quick)
