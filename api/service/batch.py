"""Batch planning on Dask distributed: plan tasks out to workers, results into the store as they finish.

- **Cluster.** :func:`dask_client` connects to an existing scheduler (``tcp://host:8786``) or
  starts an embedded ``LocalCluster``: one single-threaded worker process per core (CasADi's
  built NLPs are not thread-safe, and one BLAS thread per process is as fast here).
- **Per-worker NLP cache.** Each worker keeps one :class:`CountingPlanner` per worker thread (one
  per worker with ``threads_per_worker=1``), made on its first task and kept on the Dask worker
  object, so the second and later plans of a problem structure on that worker reuse the built
  NLP. The planner counts its cache lookups; every task reports its hits and lookups.
- **Store as they finish.** :func:`run_tasks` writes each plan to the :class:`BatchStore` the
  moment its future completes (``as_completed``), under the task's content hash; tasks whose
  key is already stored are not submitted (resume), and a key is stored at most once (retries).
- **Faults.** A worker lost mid-task is Dask's to handle: the scheduler re-runs its tasks on the
  other workers (``distributed.scheduler.allowed-failures``); a task that raises is retried once
  (``retries=1``) and then recorded as the batch's error, not stored.

Nothing here holds module state: the client, the store and the tasks are passed in.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from api.service.batch_spec import PlanTask
from api.service.batch_store import BatchStore
from api.service.planning import plan_mission
from models.errors import ModelInputError
from optimizer.planner import Planner

SCHEDULER_ENV = "TIDEPATH_DASK_SCHEDULER"
"""Environment variable naming an existing Dask scheduler (``tcp://host:8786``)."""
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
"""The environment of embedded workers: one BLAS/OpenMP thread per process (see the Makefile)."""
MALLOC_THRESHOLDS = {"MALLOC_TRIM_THRESHOLD_": str(128 << 20), "MALLOC_MMAP_THRESHOLD_": str(32 << 20)}
"""glibc malloc thresholds for worker processes (bytes). Dask's nanny starts workers with
MALLOC_TRIM_THRESHOLD_=65536 (so they hand freed memory back to the OS); fixing it also stops glibc
raising its mmap threshold, so every buffer of 128 kB or more that a solve allocates is a fresh
mapping and every free of the heap's top returns pages: measured, 12,000 minor page faults per mUV
plan in a worker against none in a plain process, and 15 % of the worker's CPU in the kernel. With
these thresholds a worker keeps up to 128 MB free for reuse and maps only buffers of 32 MB or more."""
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 **{f"distributed.nanny.pre-spawn-environ.{k}": v for k, v in MALLOC_THRESHOLDS.items()}}
"""Dask config of embedded workers: no statistical profiler (it samples the solving thread's stack every
10 ms, holding the GIL; for these CPU-bound Python-and-CasADi tasks that is time taken from the solve),
and the malloc thresholds above (set before the worker process starts: glibc reads them once).
Remote workers: the same keys in a Dask config file on the worker machine (docs/batch.md, "A
cluster on other machines"); environment variables cannot carry them: Dask lower-cases their keys."""

Progress = Callable[[str, int, int], None]
"""progress(label, done, total)."""
MAX_RESUBMITS = 3
"""A task whose result was lost (not its own error) is submitted again at most this often."""


class CountingPlanner(Planner):
    """A Planner that counts its built-NLP cache lookups (``hits`` of ``lookups``).

    ``Planner._get_built`` is the one place a built problem is looked up by structure; every
    collocation solve (each refinement round and ladder attempt) asks it once."""

    def __init__(self, cache_size: int = 16) -> None:
        super().__init__(cache_size)
        self.hits = 0
        self.lookups = 0

    def _get_built(self, key: tuple, make: Any) -> tuple[Any, bool]:
        obj, hit = super()._get_built(key, make)
        self.lookups += 1
        self.hits += int(hit)
        return obj, hit


def worker_planner() -> CountingPlanner:
    """This Dask worker thread's planner (made on first use, kept on the worker object).

    Outside a Dask worker (a task function called directly) a fresh planner, so no state is
    shared through the module."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):
        return CountingPlanner()
    planners = getattr(worker, "_tidepath_planners", None)
    if planners is None:
        planners = {}
        worker._tidepath_planners = planners  # type: ignore[attr-defined]
    tid = threading.get_ident()
    if tid not in planners:
        planners[tid] = CountingPlanner()
    return planners[tid]  # type: ignore[no-any-return]


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return "local"


def solve_plan_task(task: PlanTask) -> dict[str, Any]:
    """Plan one task on this worker (the Dask task function). Plain data in and out.

    Returns ``{"key", "ok": True, "summary", "document_json", "meta"}``, or ``{"key", "ok": False,
    "error"}`` when the mission is invalid here (e.g. a current file missing on this worker's disk).
    The document travels as its JSON text, made here: the worker serialises it in parallel with the
    others, and the client only writes it (its CPU is shared with the workers on a small machine)."""
    planner = worker_planner()
    hits0, lookups0 = planner.hits, planner.lookups
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        outcome = plan_mission(task.mission, planner=planner, data_dir=task.data_dir, mission_dir=task.mission_dir,
                               method=task.settings.method, objective=task.settings.objective,
                               solver=task.settings.solver)
    except ModelInputError as exc:
        return {"key": task.key, "ok": False, "error": f"{task.label}: {exc}"}
    doc = outcome.document
    doc.pop("latency_s", None)  # a wall time: the stored document is a function of the task alone
    meta = {"worker": _worker_name(), "pid": os.getpid(), "wall_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - c0,
            "cache_hits": planner.hits - hits0, "cache_lookups": planner.lookups - lookups0,
            "reused_problem": bool((doc.get("stats") or {}).get("reused_problem")), "label": task.label}
    summary = {k: doc.get(k) for k in ("status", "success", "objective", "energy_J")}
    return {"key": task.key, "ok": True, "summary": summary, "document_json": json.dumps(doc, allow_nan=False),
            "meta": meta}


# -- the cluster -----------------------------------------------------------------------------------
def scheduler_address(explicit: str | None = None, env: dict[str, str] | None = None) -> str | None:
    """The scheduler to use: ``explicit``, else ``$TIDEPATH_DASK_SCHEDULER``, else None (embedded)."""
    addr = explicit or ((env if env is not None else os.environ).get(SCHEDULER_ENV) or "")
    addr = addr.strip()
    if not addr:
        return None
    if "://" not in addr:
        raise ModelInputError("scheduler", addr, "must be a Dask scheduler address such as tcp://host:8786")
    return addr


def local_cluster(n_workers: int | None = None, *, threads_per_worker: int = 1) -> Any:
    """An embedded LocalCluster: ``n_workers`` worker processes (default: one per core), dashboard on a free port."""
    import dask
    from distributed import LocalCluster

    n = n_workers if n_workers is not None else max(1, os.cpu_count() or 1)
    if not isinstance(n, int) or n < 1:
        raise ModelInputError("workers", n_workers, "must be an integer >= 1")
    with dask.config.set(WORKER_CONFIG):  # the nannies hand this config to their workers
        return LocalCluster(n_workers=n, threads_per_worker=threads_per_worker, processes=True,
                            dashboard_address=":0", silence_logs=logging.WARNING, env=dict(WORKER_ENV))


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, n_workers: int | None = None, *,
                timeout_s: float = 30.0) -> Iterator[Any]:
    """A Dask client on ``scheduler`` (or $TIDEPATH_DASK_SCHEDULER), else on an embedded
    LocalCluster of ``n_workers`` processes (closed on exit)."""
    from distributed import Client

    addr = scheduler_address(scheduler)
    if addr is not None:
        try:
            client = Client(addr, timeout=timeout_s)
        except OSError as exc:
            raise ModelInputError("scheduler", addr, f"does not answer ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = local_cluster(n_workers)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


# -- running tasks ---------------------------------------------------------------------------------
@dataclass
class RunReport:
    """What one run of a batch's tasks did."""

    total: int
    already_stored: int = 0
    submitted: int = 0
    stored: int = 0
    duplicates: int = 0
    """Results whose key was already stored when they arrived (a task that ran twice): not written."""
    failed: int = 0
    interrupted: bool = False
    wall_s: float = 0.0
    errors: dict[str, str] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"total": self.total, "already_stored": self.already_stored, "submitted": self.submitted,
                "stored": self.stored, "duplicates": self.duplicates, "failed": self.failed,
                "interrupted": self.interrupted, "wall_s": self.wall_s}


def run_tasks(client: Any, tasks: list[PlanTask], store: BatchStore, batch_id: str, *,
              progress: Progress | None = None, on_result: Callable[[dict[str, Any]], None] | None = None,
              retries: int = 1) -> RunReport:
    """Plan every task not yet stored on the client's workers; store each result as it arrives.

    ``on_result`` is called after each stored result (the CLI's progress, a test's interruption: an
    exception raised there cancels the rest and propagates, leaving the finished plans stored)."""
    from distributed import as_completed

    t0 = time.perf_counter()
    report = RunReport(total=len(tasks))
    stored = store.present([t.key for t in tasks])
    todo = [t for t in tasks if t.key not in stored]
    report.already_stored = len(tasks) - len(todo)
    report.submitted = len(todo)
    done = report.already_stored
    if progress:
        progress("plans", done, len(tasks))
    if not todo:
        report.wall_s = time.perf_counter() - t0
        return report
    by_key = {t.key: t for t in todo}
    fut_key: dict[str, str] = {}
    resubmits: dict[str, int] = {}

    def submit(t: PlanTask) -> Any:
        fut = client.submit(solve_plan_task, t, key=f"tidepath-plan-{t.key[:24]}-{uuid.uuid4().hex[:8]}",
                            retries=retries, pure=False)
        fut_key[fut.key] = t.key
        return fut

    futures = [submit(t) for t in todo]
    pending = set(futures)
    ac = as_completed(futures)
    try:
        for fut in ac:
            pending.discard(fut)
            key = fut_key[fut.key]
            try:
                res = fut.result()
            except Exception as exc:
                if fut.status != "error" and resubmits.get(key, 0) < MAX_RESUBMITS:
                    # not the task's own error (its result was lost with a worker before it was fetched,
                    # or it was cancelled under us): run it again
                    resubmits[key] = resubmits.get(key, 0) + 1
                    fut.release()
                    again = submit(by_key[key])
                    pending.add(again)
                    ac.add(again)
                    continue
                # the task raised on every try: the batch's error, not stored
                res = {"key": key, "ok": False, "error": f"{by_key[key].label}: {type(exc).__name__}: {exc}"}
            fut.release()
            if res.get("ok"):
                if store.put_plan(key, res["summary"], res["meta"], document_json=res["document_json"]):
                    report.stored += 1
                else:
                    report.duplicates += 1
                store.clear_error(batch_id, key)
            else:
                report.failed += 1
                report.errors[key] = str(res.get("error"))
                store.record_error(batch_id, key, report.errors[key])
            done += 1
            if progress:
                progress(by_key[key].label[:60], done, len(tasks))
            if on_result is not None:
                on_result(res)
    except BaseException:
        report.interrupted = True
        client.cancel(list(pending))
        raise
    finally:
        report.wall_s = time.perf_counter() - t0
    return report


def cache_summary(rows: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The NLP cache over a batch's stored plans: lookup hit rate and the share of plans that reused a
    built problem (from each plan's meta, so a resumed batch counts its earlier runs too)."""
    hits = sum(int(r["meta"].get("cache_hits", 0)) for r in rows.values())
    lookups = sum(int(r["meta"].get("cache_lookups", 0)) for r in rows.values())
    reused = sum(1 for r in rows.values() if r["meta"].get("reused_problem"))
    workers = sorted({str(r["meta"].get("worker")) for r in rows.values() if r["meta"].get("worker")})
    return {"lookups": lookups, "hits": hits, "hit_rate": hits / lookups if lookups else None,
            "plans": len(rows), "plans_reusing_a_built_nlp": reused,
            "plan_reuse_rate": reused / len(rows) if rows else None, "workers": workers}


def results_table(tasks: list[PlanTask], store: BatchStore, errors: dict[str, str] | None = None) -> list[dict]:
    """One row per task: key, label, axes, state (done/failed/pending), status, objective, energy."""
    rows = store.plan_rows([t.key for t in tasks])
    out = []
    for t in tasks:
        r = rows.get(t.key)
        state = "done" if r is not None else ("failed" if errors and t.key in errors else "pending")
        out.append({"key": t.key, "label": t.label, "axes": t.axes, "state": state,
                    "status": r["status"] if r else None, "success": r["success"] if r else None,
                    "objective": r["objective"] if r else None, "energy_J": r["energy_J"] if r else None,
                    "error": (errors or {}).get(t.key)})
    return out


def batch_summary(tasks: list[PlanTask], store: BatchStore, report: RunReport | None,
                  errors: dict[str, str] | None = None) -> dict[str, Any]:
    """Counts, energies and the cache hit rate of a batch's tasks, from the store."""
    rows = store.plan_rows([t.key for t in tasks])
    energies = [r["energy_J"] for r in rows.values() if r["energy_J"] is not None and r["success"]]
    return {"tasks": len(tasks), "done": len(rows), "failed": len(errors or {}),
            "pending": len(tasks) - len(rows) - len([k for k in (errors or {}) if k not in rows]),
            "succeeded": sum(1 for r in rows.values() if r["success"]),
            "total_energy_J": float(sum(energies)) if energies else None,
            "cache": cache_summary(rows), "last_run": report.as_dict() if report else None}


def tasks_json(tasks: list[PlanTask]) -> list[dict[str, Any]]:
    """The tasks as stored with the batch (enough to resume it: missions, settings, dirs)."""
    return [{"key": t.key, "label": t.label, "axes": t.axes, "mission": t.mission, "settings": t.settings.as_dict(),
             "data_dir": t.data_dir, "mission_dir": t.mission_dir} for t in tasks]


def tasks_from_json(rows: list[dict[str, Any]]) -> list[PlanTask]:
    """PlanTasks back from :func:`tasks_json`."""
    from api.service.batch_spec import PlanSettings

    return [PlanTask(key=r["key"], mission=r["mission"], settings=PlanSettings(**r["settings"]), label=r["label"],
                     data_dir=r["data_dir"], mission_dir=r.get("mission_dir"), axes=r.get("axes") or {})
            for r in rows]


def write_plans(tasks: list[PlanTask], store: BatchStore, out: Path) -> list[str]:
    """Write every stored plan of the batch to ``out/plans/<n>-<key8>.json``; returns the file names."""
    d = out / "plans"
    d.mkdir(parents=True, exist_ok=True)
    names = []
    for i, t in enumerate(tasks):
        doc = store.plan(t.key)
        if doc is None:
            continue
        name = f"{i:04d}-{t.key[:8]}.json"
        (d / name).write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
        names.append(name)
    return names
