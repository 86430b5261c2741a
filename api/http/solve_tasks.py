"""What a solver worker runs: a job as plain data (:class:`SolveTask`) and the one function that
carries it out against the planning service (:func:`run_task`), in a solver thread or in a
worker process alike.

A task holds only plain, picklable data (the mission, the stored plan document, settings), so
it can cross into a worker process; what a re-plan or a track would like to reuse (the parent
plan's built problem and solver state) is looked up by plan id in the executing worker's own
outcome cache and, when that worker no longer has it, rebuilt from the stored document (cold).
"""

from __future__ import annotations

import collections
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

TaskKind = Literal["plan", "replan", "track", "compare"]


@dataclass(frozen=True)
class SolveTask:
    """One solve as plain data. ``plan_id`` is the new plan's id (plan, replan) or the tracked plan's."""

    kind: TaskKind
    plan_id: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    parent_id: str | None = None


@dataclass(frozen=True)
class RemoteOutcome:
    """A plan made in a worker process: its document here, its solver state there."""

    document: dict[str, Any]


class OutcomeCache:
    """Finished outcomes by plan id (oldest dropped first), for warm re-plans in the same worker."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: collections.OrderedDict[str, Any] = collections.OrderedDict()

    def put(self, plan_id: str, outcome: Any) -> None:
        if self.size <= 0:
            return
        self._items[plan_id] = outcome
        self._items.move_to_end(plan_id)
        while len(self._items) > self.size:
            self._items.popitem(last=False)

    def get(self, plan_id: str | None) -> Any:
        return self._items.get(plan_id) if plan_id is not None else None


def run_task(service: Any, task: SolveTask, planner: Any, progress: Callable[[int, float], None] | None,
             outcomes: OutcomeCache) -> Any:
    """Carry out ``task`` with ``service`` (api.service or an adapter with the same functions).

    Returns the outcome (with ``.document``) for plan and replan, the report dict for track, the
    comparison dict for compare.
    Input errors propagate as the service raises them (ModelInputError / ValidationError)."""
    kw = task.kwargs
    if task.kind == "plan":
        extra = {"solver": kw["solver"]} if kw.get("solver") is not None else {}  # only when asked for
        outcome = service.plan_mission(kw["mission"], planner=planner, data_dir=kw["data_dir"],
                                       method=kw.get("method"), objective=kw.get("objective"), progress=progress,
                                       **extra)
        outcomes.put(task.plan_id, outcome)
        return outcome
    if task.kind == "replan":
        previous = outcomes.get(task.parent_id)
        if previous is None or isinstance(previous, RemoteOutcome):
            previous = kw["previous_document"]
        outcome = service.replan(previous, state=dict(kw["state"]), time_s=kw["time_s"], current=kw.get("current"),
                                 planner=planner, data_dir=kw["data_dir"], progress=progress)
        outcomes.put(task.plan_id, outcome)
        return outcome
    if task.kind == "track":
        from api.service import track_plan

        outcome = outcomes.get(task.plan_id)
        if outcome is None or isinstance(outcome, RemoteOutcome):
            outcome = service.plan_mission(kw["previous_document"]["mission"], planner=planner,
                                           data_dir=kw["data_dir"])
        return track_plan(outcome, None, kw.get("truth"), kw.get("settings"), planner=planner)
    if task.kind == "compare":
        return service.compare_mission(kw["mission"], planner=planner, data_dir=kw["data_dir"],
                                       quick=bool(kw.get("quick")))
    raise ValueError(f"unknown task kind {task.kind!r}")
