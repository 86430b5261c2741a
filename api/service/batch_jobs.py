"""Batch jobs: a spec of any kind (batch, ensemble, fleet) prepared, run on Dask, resumed and summarised.

The one entry point of ``tidepath batch`` and ``POST /v1/batches``. :func:`prepare_spec`
validates and expands a spec on the caller's side (no cluster needed; bad input raises naming
the field); :func:`execute` opens the batch in the store, runs its tasks on a Dask client and
writes the summary; :func:`resume` runs a stored batch again (its finished plans are kept,
only the rest run). A batch's id is a hash of its kind and its tasks' content keys, so the same
spec run twice is the same batch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from api.service.batch import Progress, RunReport, batch_summary, results_table, run_tasks, tasks_from_json, tasks_json
from api.service.batch_spec import MissionLoader, PlanTask, batch_id, check_kind, expand_batch
from api.service.batch_store import BatchStore
from api.service.ensemble import prepare_ensemble, run_ensemble
from api.service.fleet import fleet_summary, prepare_fleet, run_fleet
from models.errors import ModelInputError


@dataclass
class PreparedBatch:
    """A validated, expanded spec: its id, kind, tasks and what its kind needs afterwards (``extra``)."""

    id: str
    kind: str
    name: str | None
    spec: Any
    tasks: list[PlanTask]
    extra: dict[str, Any] = field(default_factory=dict)


def prepare_spec(spec: Any, *, data_dir: Path, loader: MissionLoader, limits: Any = None) -> PreparedBatch:
    """Validate and expand a spec (raises ModelInputError / MissionValidationError naming the field)."""
    kind = check_kind(spec)
    name = spec.get("name")
    if name is not None and not isinstance(name, str):
        raise ModelInputError("name", name, "must be text")
    if kind == "batch":
        tasks, extra = expand_batch(spec, data_dir=data_dir, loader=loader, limits=limits), {}
    elif kind == "ensemble":
        tasks, extra = prepare_ensemble(spec, data_dir=data_dir, loader=loader, limits=limits)
    else:
        tasks, extra = prepare_fleet(spec, data_dir=data_dir, limits=limits)
    if not tasks:
        raise ModelInputError("spec", kind, "expands to no plans")
    bid = batch_id(kind, [t.key for t in tasks], extra)
    return PreparedBatch(id=bid, kind=kind, name=name, spec=spec, tasks=tasks, extra=extra)


def execute(prepared: PreparedBatch, client: Any, store: BatchStore, *, progress: Progress | None = None,
            on_result: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run a prepared batch on ``client`` (plans stored as they finish) and store its summary.

    An exception (an interrupt) leaves the batch ``interrupted`` with its finished plans stored."""
    store.open_batch(prepared.id, kind=prepared.kind, name=prepared.name,
                     spec={"spec": prepared.spec, "extra": prepared.extra}, tasks=tasks_json(prepared.tasks))
    try:
        report, own = _run_kind(prepared, client, store, progress, on_result)
    except BaseException:
        store.set_state(prepared.id, "interrupted", summary(prepared, store, None))
        raise
    doc = summary(prepared, store, report, own)
    state = "done" if doc["pending"] == 0 and doc["failed"] == 0 else "failed"
    store.set_state(prepared.id, state, doc)
    doc["state"] = state
    return doc


def _run_kind(prepared: PreparedBatch, client: Any, store: BatchStore, progress: Progress | None,
              on_result: Any) -> tuple[RunReport, dict[str, Any] | None]:
    if prepared.kind == "ensemble":
        return run_ensemble(client, prepared.tasks, store, prepared.id, prepared.extra, progress=progress,
                            on_result=on_result)
    if prepared.kind == "fleet":
        return run_fleet(client, prepared.tasks, store, prepared.id, prepared.extra, progress=progress,
                         on_result=on_result)
    return run_tasks(client, prepared.tasks, store, prepared.id, progress=progress, on_result=on_result), None


def summary(prepared: PreparedBatch, store: BatchStore, report: RunReport | None,
            own: dict[str, Any] | None = None) -> dict[str, Any]:
    """The batch's summary: counts, cache, the results table, and the ensemble's or fleet's own part."""
    row = store.batch(prepared.id)
    errors = (row or {}).get("errors") or {}
    doc = {"batch_id": prepared.id, "kind": prepared.kind, "name": prepared.name,
           **batch_summary(prepared.tasks, store, report, errors),
           "results": results_table(prepared.tasks, store, errors)}
    if own is None and prepared.kind == "fleet":
        own = fleet_summary(prepared.extra, store)
    if own is not None:
        doc[prepared.kind] = own
    return doc


def load_prepared(store: BatchStore, bid: str) -> PreparedBatch:
    """A stored batch back as a PreparedBatch (to resume it); raises naming ``batch_id`` if unknown."""
    row = store.batch(bid)
    if row is None:
        raise ModelInputError("batch_id", bid, "is not a stored batch")
    return PreparedBatch(id=row["id"], kind=row["kind"], name=row["name"], spec=row["spec"]["spec"],
                         tasks=tasks_from_json(row["tasks"]), extra=row["spec"].get("extra") or {})


def resume(store: BatchStore, bid: str, client: Any, *, progress: Progress | None = None) -> dict[str, Any]:
    """Run a stored batch's unfinished tasks (finished plans are kept) and its summary again."""
    return execute(load_prepared(store, bid), client, store, progress=progress)


def status(store: BatchStore, bid: str) -> dict[str, Any] | None:
    """A stored batch's state with a live results table (None if unknown)."""
    row = store.batch(bid)
    if row is None:
        return None
    prepared = load_prepared(store, bid)
    doc = summary(prepared, store, None)
    stored = row.get("summary") or {}
    if prepared.kind in stored and prepared.kind not in doc:
        doc[prepared.kind] = stored[prepared.kind]
    if stored.get("last_run"):
        doc["last_run"] = stored["last_run"]
    doc.update({"state": row["state"], "created_at": row["created_at"], "updated_at": row["updated_at"]})
    return doc
