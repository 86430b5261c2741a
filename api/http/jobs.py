"""Solves off the event loop: a bounded pool of solver lanes, and the jobs they run.

Isolation. With ``isolation="process"`` (the server's default with the real planning
service) every lane hands its solves to its own worker process (:class:`LaneProcess`), so a
native crash (a segfault in a solver or a file library), a job past its wall-clock budget or a
cancelled job costs only that process: the job ends ``failed`` with the reason, the lane
starts a fresh process, the server lives on. With ``isolation="thread"`` (a test's fake
service, or on request) the lane's thread runs the solve itself; a budget is then not
enforced and only queued jobs can be cancelled.

The pool has ``workers`` lanes, each owning one :class:`optimizer.planner.Planner` (in its
thread or its process: built problems are not thread-safe), and admits at most
``workers + queue_size`` solves at once; beyond that :meth:`WorkerPool.submit` raises
:class:`PoolBusyError` (the API's 503), so nothing queues without bound. It is a small pool of
its own rather than a ``ThreadPoolExecutor`` for two reasons: the executor's queue is
unbounded, and a re-plan should run on the thread whose Planner holds the parent plan's
built problem. A re-plan names that thread as preferred; it goes there when that thread is
idle, else to the shared queue that any thread takes from.

A :class:`Job` is announced (written to the store) only when the request that started it
stops waiting for it (202); a job that ends within the request's wait is written once,
finished, by the request, or not at all if its mission proved invalid. The job's lock
orders those two writers.
"""

from __future__ import annotations

import asyncio
import collections
import concurrent.futures
import contextlib
import json
import logging
import multiprocessing
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

import numpy as np
from pydantic import ValidationError

from api.http.solve_tasks import OutcomeCache, RemoteOutcome, SolveTask, run_task
from api.http.store import PlanStore, utcnow
from models.errors import ModelInputError

log = logging.getLogger("tidepath.http")


class PoolBusyError(RuntimeError):
    """Every worker is busy and the queue is full."""

    def __init__(self, workers: int, queued: int) -> None:
        self.workers = workers
        self.queued = queued
        super().__init__(f"all {workers} workers are busy and {queued} solves are queued")


# -- errors as JSON ---------------------------------------------------------------------------
MAX_ECHO_CHARS = 200
"""An error body quotes at most this much of an offending value (never the whole input)."""


def jsonable(value: Any) -> Any:
    """``value`` if it is small JSON, else a short JSON rendering of it: numpy scalars as numbers,
    long text cut to :data:`MAX_ECHO_CHARS`, mappings and lists longer than that summarised."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bytes | bytearray):
        return f"<{len(value)} bytes>"
    try:
        text = json.dumps(value, allow_nan=False)
    except (TypeError, ValueError, RecursionError):
        text = None
        value = repr(value)
    if isinstance(value, str):
        return value if len(value) <= MAX_ECHO_CHARS else f"{value[:MAX_ECHO_CHARS]}... ({len(value)} characters)"
    if text is not None and len(text) <= MAX_ECHO_CHARS:
        return value
    if isinstance(value, dict):
        return f"<a mapping of {len(value)} keys>"
    if isinstance(value, list | tuple):
        return f"<a list of {len(value)} items>"
    return repr(value)[:MAX_ECHO_CHARS]


def input_error(exc: ModelInputError | ValidationError, code: str = "invalid_mission") -> dict[str, Any]:
    """An error body for invalid input: every field with its value and message; ``field`` is the first."""
    if isinstance(exc, ValidationError):
        items = [{"field": ".".join(str(p) for p in e.get("loc", ())) or "mission",
                  "value": jsonable(e.get("input")), "message": str(e.get("msg"))} for e in exc.errors()]
        message = "; ".join(f"{i['field']}: {i['message']}" for i in items)
    else:
        errors = getattr(exc, "errors", None)
        if isinstance(errors, list) and errors:
            items = [{"field": str(e.get("field", exc.field)), "value": jsonable(e.get("value")),
                      "message": str(e.get("message", ""))} for e in errors if isinstance(e, dict)]
        else:
            items = [{"field": str(exc.field), "value": jsonable(exc.value), "message": str(exc.expected)}]
        message = str(exc)
    first = items[0]["field"] if items else None
    return {"code": code, "field": first, "message": message, "errors": items}


def internal_error(exc: BaseException) -> dict[str, Any]:
    """The public body of an unexpected error: its type and message, never a traceback."""
    return {"code": "internal", "field": None, "message": f"internal error ({type(exc).__name__}): {exc}",
            "errors": []}


# -- the pool -------------------------------------------------------------------------------------
class ProgressRelay:
    """A solver thread's one progress callback, forwarding to the job it is running now.

    The callback given to the planner is part of a built problem's identity (IPOPT's
    iteration callback is compiled into the NLP), so a new callable per job would defeat the
    Planner's reuse of built problems; one relay per thread keeps that identity fixed.
    """

    def __init__(self) -> None:
        self.target: Callable[[int, float], None] | None = None

    def __call__(self, iteration: int, value: float) -> None:
        target = self.target
        if target is not None:
            target(iteration, value)


class TaskFailedError(RuntimeError):
    """A task that ended without a result: ``detail`` is its error body (code, message, field)."""

    def __init__(self, detail: dict[str, Any]) -> None:
        self.detail = detail
        super().__init__(detail.get("message", "task failed"))


def _child_main(conn: Any, outcome_cache: int, report_progress: bool) -> None:
    """A worker process: run the tasks the lane sends, one at a time, with one Planner.

    Messages to the lane: ("progress", {...}), then one of ("done", payload), ("input_error",
    body), ("error", body). SIGINT is ignored (the server's Ctrl-C is the server's to handle)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import api.service as service

    planner = service.new_planner()
    outcomes = OutcomeCache(outcome_cache)
    relay = ProgressRelay()  # one callable for the process's life: built problems are reused

    def send_progress(iteration: int, value: float) -> None:
        v = float(value) if value is not None and np.isfinite(value) else None
        conn.send(("progress", {"iteration": int(iteration), "value": v}))

    relay.target = send_progress
    conn.send(("ready", None))  # imports done, planner made: a job's budget starts after this
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            out = run_task(service, task, planner, relay if report_progress else None, outcomes)
            payload = {"report": out} if task.kind in ("track", "compare") else {"document": out.document}
            conn.send(("done", payload))
        except (ModelInputError, ValidationError) as exc:
            conn.send(("input_error", input_error(exc)))
        except Exception as exc:  # reported to the lane (which logs it); the process stays usable
            import traceback

            traceback.print_exc()
            conn.send(("error", internal_error(exc)))


class LaneProcess:
    """A lane's worker process, started on first use and restarted after a crash, budget or cancel."""

    POLL_S = 0.05

    def __init__(self, lane: int, outcome_cache: int, report_progress: bool) -> None:
        self.lane = lane
        self._outcome_cache = outcome_cache
        self._report_progress = report_progress
        self._mp = multiprocessing.get_context("spawn")
        self.proc: Any = None
        self.conn: Any = None
        self.starts = 0

    def _ensure(self) -> None:
        if self.proc is not None and self.proc.is_alive():
            return
        self._discard()
        parent, child = self._mp.Pipe()
        self.proc = self._mp.Process(target=_child_main, args=(child, self._outcome_cache, self._report_progress),
                                     name=f"tidepath-worker-{self.lane}", daemon=True)
        self.proc.start()
        child.close()
        self.conn = parent
        self.starts += 1
        try:  # wait for its imports (seconds) so that they never count against a job's budget
            while not parent.poll(0.1):
                if not self.proc.is_alive():
                    return
            parent.recv()
        except (EOFError, OSError):
            return

    def _discard(self) -> None:
        if self.conn is not None:
            self.conn.close()
        self.proc, self.conn = None, None

    def kill(self) -> None:
        """Stop the process now (SIGKILL); the next task starts a new one."""
        if self.proc is not None and self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5.0)
        self._discard()

    def _crash_detail(self) -> dict[str, Any]:
        proc = self.proc  # one reference: a shutdown on another thread may discard it meanwhile
        code = proc.exitcode if proc is not None else None
        if proc is not None and code is None:
            proc.join(1.0)
            code = proc.exitcode
        how = f"signal {signal.Signals(-code).name}" if isinstance(code, int) and code < 0 else f"exit code {code}"
        self._discard()
        return {"code": "worker_crashed", "field": None, "errors": [],
                "message": f"the worker process running this job died ({how}); the job is lost, the server and "
                           "its other jobs are not (a fresh worker takes the next job)"}

    def run(self, task: SolveTask, on_progress: Callable[[dict[str, Any]], None], *, budget_s: float | None,
            cancel: threading.Event) -> tuple[str, Any]:
        """Run ``task`` in the process: ("done", payload), ("input_error" | "error" | "worker_crashed" |
        "budget_exceeded" | "cancelled", error body). The budget runs from the task's start in a
        ready worker (a fresh worker's start-up is not counted)."""
        self._ensure()
        if self.proc is None or not self.proc.is_alive():
            return "worker_crashed", self._crash_detail()
        try:
            self.conn.send(task)
        except (BrokenPipeError, OSError):
            return "worker_crashed", self._crash_detail()
        deadline = time.monotonic() + budget_s if budget_s is not None else None
        last: dict[str, Any] | None = None
        while True:
            if cancel.is_set():
                self.kill()
                return "cancelled", {"code": "cancelled", "field": None, "errors": [],
                                     "message": "cancelled by request; the worker was stopped"}
            if deadline is not None and time.monotonic() > deadline:
                self.kill()
                its = f" after {last['iteration']} IPOPT iterations" if last else ""
                return "budget_exceeded", {"code": "budget_exceeded", "field": "job_budget_s", "errors": [],
                                           "message": f"the job ran past its wall-clock budget of {budget_s:g} s"
                                                      f"{its}; the worker was stopped (the budget is the "
                                                      "server's job_budget_s setting)"}
            try:
                ready = self.conn.poll(self.POLL_S)
            except (EOFError, OSError):
                return "worker_crashed", self._crash_detail()
            if not ready:
                if not self.proc.is_alive():
                    return "worker_crashed", self._crash_detail()
                continue
            try:
                kind, payload = self.conn.recv()
            except (EOFError, OSError):
                return "worker_crashed", self._crash_detail()
            if kind == "progress":
                last = payload
                on_progress(payload)
                continue
            return kind, payload

    def stop(self, timeout_s: float = 2.0) -> None:
        """Ask the process to exit, then kill it if it does not."""
        if self.proc is not None and self.proc.is_alive():
            with contextlib.suppress(BrokenPipeError, OSError):
                self.conn.send(None)
            self.proc.join(timeout_s)
        self.kill()


@dataclass
class _Task:
    fn: Callable[[Any], Any]
    future: concurrent.futures.Future[Any]


class WorkerPool:
    """``workers`` solver lanes with one Planner each (in the lane's thread or its worker process);
    at most ``workers + queue_size`` solves admitted."""

    def __init__(self, workers: int, queue_size: int, planner_factory: Callable[[], Any], *,
                 isolation: str = "thread", outcome_cache: int = 32, report_progress: bool = False,
                 prestart: bool = False) -> None:
        if isolation not in ("thread", "process"):
            raise ValueError(f"isolation must be 'thread' or 'process', not {isolation!r}")
        self.isolation = isolation
        self._prestart = prestart and isolation == "process"
        self._outcome_cache = outcome_cache
        self._report_progress = report_progress
        self._processes: list[LaneProcess] = []
        self.workers = workers
        self.queue_size = queue_size
        self.capacity = workers + queue_size
        self._planner_factory = planner_factory
        self._local = threading.local()
        self._cond = threading.Condition()
        self._shared: collections.deque[_Task] = collections.deque()
        self._own: list[collections.deque[_Task]] = [collections.deque() for _ in range(workers)]
        self._busy = [False] * workers
        self._admitted = 0
        self._closed = False
        self._threads = [threading.Thread(target=self._loop, args=(i,), name=f"tidepath-solver-{i}", daemon=True)
                         for i in range(workers)]
        for t in self._threads:
            t.start()

    def progress_relay(self) -> ProgressRelay:
        """The calling solver thread's own progress callback (one object per thread, see ProgressRelay)."""
        r = getattr(self._local, "relay", None)
        if r is None:
            r = ProgressRelay()
            self._local.relay = r
        return r

    def planner(self) -> Any:
        """The calling lane's worker: its own Planner (thread isolation) or its LaneProcess (process
        isolation), made on first use."""
        p = getattr(self._local, "planner", None)
        if p is None:
            if self.isolation == "process":
                p = LaneProcess(self.current_lane() or 0, self._outcome_cache, self._report_progress)
                with self._cond:
                    self._processes.append(p)
            else:
                p = self._planner_factory()
            self._local.planner = p
        return p

    def lane_outcomes(self) -> OutcomeCache:
        """The calling solver thread's own outcome cache (thread isolation)."""
        c = getattr(self._local, "outcomes", None)
        if c is None:
            c = OutcomeCache(self._outcome_cache)
            self._local.outcomes = c
        return c

    def submit(self, fn: Callable[[Any], Any], *, prefer: int | None = None) -> concurrent.futures.Future[Any]:
        """Run ``fn(planner)`` on a solver thread; raises :class:`PoolBusyError` when the pool is full."""
        fut: concurrent.futures.Future[Any] = concurrent.futures.Future()
        task = _Task(fn, fut)
        with self._cond:
            if self._closed:
                raise PoolBusyError(self.workers, self._admitted - sum(self._busy))
            if self._admitted >= self.capacity:
                raise PoolBusyError(self.workers, self._admitted - sum(self._busy))
            self._admitted += 1
            if prefer is not None and 0 <= prefer < self.workers and not self._busy[prefer] \
                    and not self._own[prefer]:
                self._own[prefer].append(task)
            else:
                self._shared.append(task)
            self._cond.notify_all()
        return fut

    def _loop(self, lane: int) -> None:
        self._local.lane = lane
        if self._prestart:
            self.planner()._ensure()
        while True:
            with self._cond:
                while not self._closed and not self._own[lane] and not self._shared:
                    self._cond.wait()
                if self._closed:
                    return
                task = self._own[lane].popleft() if self._own[lane] else self._shared.popleft()
                self._busy[lane] = True
            try:
                if task.future.set_running_or_notify_cancel():
                    try:
                        task.future.set_result(task.fn(self.planner()))
                    except (ModelInputError, ValidationError, TaskFailedError) as exc:  # reported, not logged
                        task.future.set_exception(exc)
                    except BaseException as exc:  # handed to whoever waits on the future, and logged
                        log.exception("solver thread %d: task failed", lane)
                        task.future.set_exception(exc)
            finally:
                with self._cond:
                    self._busy[lane] = False
                    self._admitted -= 1
                    self._cond.notify_all()

    @staticmethod
    def current_lane() -> int | None:
        """The lane (thread index) of the calling solver thread, or None off the pool."""
        name = threading.current_thread().name
        return int(name.rsplit("-", 1)[1]) if name.startswith("tidepath-solver-") else None

    def stats(self) -> dict[str, int]:
        """busy, total, queued and queue_size, for /health."""
        with self._cond:
            busy = sum(self._busy)
            return {"busy": busy, "total": self.workers, "queued": self._admitted - busy,
                    "queue_size": self.queue_size}

    def shutdown(self, timeout_s: float = 0.0) -> None:
        """Stop taking work, cancel what is queued, and wait up to ``timeout_s`` for running solves."""
        with self._cond:
            self._closed = True
            pending = list(self._shared) + [t for q in self._own for t in q]
            self._shared.clear()
            for q in self._own:
                q.clear()
            self._admitted -= len(pending)
            self._cond.notify_all()
        for t in pending:
            t.future.cancel()
        deadline = time.monotonic() + timeout_s
        for th in self._threads:
            th.join(max(0.0, deadline - time.monotonic()))
        with self._cond:
            procs = list(self._processes)
        for p in procs:
            p.stop()


# -- jobs ---------------------------------------------------------------------------------------
@dataclass
class Job:
    """One solve: a plan or a re-plan. Its lock orders the request's and the worker's writes."""

    id: str
    mission: str
    request: str | None
    parent_id: str | None
    queued_at: datetime = field(default_factory=utcnow)
    started_at: datetime | None = None
    finished_at: datetime | None = None
    t_started: float | None = None
    t_finished: float | None = None
    persisted: bool = False
    done: bool = False
    outcome: Any = None
    document: str | None = None
    status: str | None = None
    error: dict[str, Any] | None = None
    lane: int | None = None
    progress: dict[str, Any] | None = None
    future: concurrent.futures.Future[Any] | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    cancel_event: threading.Event = field(default_factory=threading.Event)

    def on_progress(self, iteration: int, value: float) -> None:
        """The service's progress callback: the last iteration, its objective, and which solve it is
        (an iteration count that does not grow starts the plan's next solve)."""
        v = float(value) if value is not None and np.isfinite(value) else None
        prev = self.progress
        solve = 1 if prev is None else int(prev.get("solve", 1)) + (int(iteration) <= int(prev["iteration"]))
        self.progress = {"iteration": int(iteration), "value": v, "solve": solve}

    def on_progress_message(self, payload: dict[str, Any]) -> None:
        """Progress reported by a worker process (plain data)."""
        self.on_progress(int(payload["iteration"]), payload.get("value"))  # type: ignore[arg-type]

    @property
    def solve_s(self) -> float | None:
        """Time the worker spent on it (s)."""
        if self.t_started is None or self.t_finished is None:
            return None
        return self.t_finished - self.t_started


def dump_document(document: dict[str, Any]) -> str:
    """The one serialisation of a plan document: compact strict JSON; stored and served verbatim."""
    return json.dumps(document, allow_nan=False, separators=(",", ":"), ensure_ascii=False)


class JobManager:
    """Runs jobs on the pool, writes their state changes to the store, remembers which lane made
    which plan (a re-plan prefers that lane, whose worker keeps the plan's solver state)."""

    def __init__(self, store: PlanStore, pool: WorkerPool, outcome_cache: int, *, service: Any = None,
                 budget_s: float | None = None, report_progress: bool = False) -> None:
        self.store = store
        self.pool = pool
        self.service = service
        self.budget_s = budget_s
        self.report_progress = report_progress
        self._jobs: dict[str, Job] = {}
        self._outcomes: collections.OrderedDict[str, tuple[Any, int | None]] = collections.OrderedDict()
        self._outcome_cache = outcome_cache
        self._lock = threading.Lock()

    # -- running ---------------------------------------------------------------------------
    def submit(self, job: Job, task: SolveTask, *, prefer: int | None = None) -> Job:
        """Admit ``job``, which runs ``task`` on a lane; raises PoolBusyError when full."""
        job.future = self.pool.submit(lambda worker: self._execute(job, task, worker), prefer=prefer)
        return job

    def run_plain(self, task: SolveTask, *, prefer: int | None = None) -> concurrent.futures.Future[Any]:
        """Run a task whose result is returned, not stored (a track report, a comparison); raises PoolBusyError.
        The future raises ModelInputError/ValidationError (thread lanes) or TaskFailedError."""
        def call(worker: Any) -> Any:
            if isinstance(worker, LaneProcess):
                kind, payload = worker.run(task, lambda _p: None, budget_s=self.budget_s, cancel=threading.Event())
                if kind == "done":
                    return payload["report"]
                raise TaskFailedError(payload)
            return run_task(self.service, task, worker, None, self.pool.lane_outcomes())

        return self.pool.submit(call, prefer=prefer)

    def _execute(self, job: Job, task: SolveTask, worker: Any) -> None:
        with job.lock:
            job.started_at, job.t_started, job.lane = utcnow(), time.perf_counter(), self.pool.current_lane()
            if job.persisted:
                self.store.mark_running(job.id, job.started_at)
        outcome, document, status, error = None, None, None, None
        if isinstance(worker, LaneProcess):
            kind, payload = worker.run(task, job.on_progress_message, budget_s=self.budget_s,
                                       cancel=job.cancel_event)
            if kind == "done":
                outcome = RemoteOutcome(payload["document"])
                document = dump_document(outcome.document)
                status = str(outcome.document.get("status", "unknown"))
            else:
                error = payload
                if kind in ("error", "worker_crashed"):
                    log.error("plan %s failed in worker process %d: %s", job.id, worker.lane, payload.get("message"))
        else:
            relay = self.pool.progress_relay()
            relay.target = job.on_progress
            try:
                outcome = run_task(self.service, task, worker, relay if self.report_progress else None,
                                   self.pool.lane_outcomes())
                document = dump_document(outcome.document)
                status = str(outcome.document.get("status", "unknown"))
            except (ModelInputError, ValidationError) as exc:
                error = input_error(exc)
            except Exception as exc:  # the job's last resort: recorded as its error (and logged), never lost
                log.exception("plan %s failed", job.id)
                error = internal_error(exc)
            finally:
                relay.target = None
        with job.lock:
            job.t_finished, job.finished_at = time.perf_counter(), utcnow()
            job.outcome, job.document, job.status, job.error, job.done = outcome, document, status, error, True
            if job.persisted:
                self._record_end(job)
        if error is None:
            self.remember(job.id, outcome, job.lane)

    def cancel(self, plan_id: str) -> str:
        """Cancel an announced job: "cancelled" (it was queued, now failed), "cancelling" (its worker
        process is being stopped), "running" (a thread lane cannot be stopped), or "absent"."""
        job = self.running(plan_id)
        if job is None or job.future is None:
            return "absent"
        if job.future.cancel():  # still queued: it will never run
            err = {"code": "cancelled", "field": None, "errors": [], "message": "cancelled by request while queued"}
            with job.lock:
                job.error, job.done = err, True
                job.finished_at = utcnow()
                self._record_end(job)
            return "cancelled"
        if self.pool.isolation == "process":
            job.cancel_event.set()
            return "cancelling"
        return "running"

    def _record_end(self, job: Job) -> None:
        """Write the end of an announced job (called with its lock held)."""
        try:
            if job.error is None and job.document is not None and job.status is not None:
                written = self.store.finish(job.id, document=job.document, status=job.status)
            else:
                written = self.store.fail(job.id, job.error or {"code": "internal", "message": "no outcome"})
            if not written:
                log.warning("plan %s ended after it had been marked ended; result dropped", job.id)
        finally:
            with self._lock:
                self._jobs.pop(job.id, None)

    async def wait(self, job: Job, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for the job; True if it is done. Never cancels it."""
        if job.future is None:
            return job.done
        if timeout_s > 0 and not job.future.done():
            await asyncio.wait({asyncio.wrap_future(job.future)}, timeout=timeout_s)
        return job.future.done()

    def announce(self, job: Job) -> bool:
        """Write a still-running job to the store (the request returns 202); False if it is already done."""
        with job.lock:
            if job.done:
                return False
            self.store.add_pending(job.id, mission=job.mission, request=job.request, parent_id=job.parent_id,
                                   queued_at=job.queued_at, started_at=job.started_at)
            job.persisted = True
            with self._lock:
                self._jobs[job.id] = job  # until it ends: GET shows its progress
            return True

    def record_finished(self, job: Job) -> None:
        """Store a job that finished within its request's wait (never announced)."""
        if job.document is None or job.status is None:
            raise ValueError(f"plan {job.id} has no document to store")
        self.store.add_finished(job.id, mission=job.mission, request=job.request, document=job.document,
                                status=job.status, parent_id=job.parent_id, queued_at=job.queued_at,
                                started_at=job.started_at)

    def running(self, plan_id: str) -> Job | None:
        """The in-memory job of an announced plan still being solved, if any."""
        with self._lock:
            return self._jobs.get(plan_id)

    # -- outcomes kept for re-plans ------------------------------------------------------------
    def remember(self, plan_id: str, outcome: Any, lane: int | None) -> None:
        """Keep a finished outcome (its solver state) for warm-started re-plans; oldest dropped first."""
        if self._outcome_cache <= 0:
            return
        with self._lock:
            self._outcomes[plan_id] = (outcome, lane)
            self._outcomes.move_to_end(plan_id)
            while len(self._outcomes) > self._outcome_cache:
                self._outcomes.popitem(last=False)

    def outcome(self, plan_id: str) -> tuple[Any, int | None] | None:
        """(outcome, lane) of a plan finished by this process, if still kept."""
        with self._lock:
            return self._outcomes.get(plan_id)

    def close(self, timeout_s: float = 0.0) -> None:
        """Stop the pool; announced jobs left unfinished are marked failed at the next start."""
        self.pool.shutdown(timeout_s)
