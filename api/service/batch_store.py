"""The batch plan store: plans by content hash, and batches as lists of those hashes (SQLAlchemy Core).

Tables (in the same database as the HTTP plan store, by default ``<state dir>/tidepath.db``,
but their own tables, so neither knows the other):

``batch_plans``: ``key`` (primary key: the task's content hash, see api.service.batch_spec),
``created_at``, ``status`` (the plan document's), ``success``, ``objective``, ``energy_J``,
``document`` (plan.json text), ``meta`` (JSON: worker, wall time, NLP cache lookups).
A key is written once: :meth:`BatchStore.put_plan` inserts only if the key is absent, in one
transaction, so a task that ran twice (a retry after a lost worker, a resumed batch) is stored
once.

``batches``: ``id``, ``created_at``, ``updated_at``, ``kind``, ``name``, ``state`` (``running``,
``done``, ``interrupted``, ``failed``), ``spec`` (JSON as given), ``tasks`` (JSON list of
``{"key", "label", "axes"}``), ``summary`` (JSON: counts, cache hit rate, robust plan, fleet).

``batch_errors``: (``batch_id``, ``key``) -> ``message``: a task that raised (kept until it
succeeds on a resume).
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import (
    Boolean,
    Column,
    DateTime,
    Engine,
    Float,
    MetaData,
    String,
    Table,
    Text,
    create_engine,
    delete,
    event,
    func,
    insert,
    select,
    update,
)
from sqlalchemy.engine import make_url
from sqlalchemy.exc import IntegrityError

metadata = MetaData()

batch_plans = Table(
    "batch_plans", metadata,
    Column("key", String(64), primary_key=True),
    Column("created_at", DateTime(timezone=True), nullable=False),
    Column("status", String(32), nullable=False),
    Column("success", Boolean, nullable=False),
    Column("objective", Float, nullable=True),
    Column("energy_J", Float, nullable=True),
    Column("document", Text, nullable=False),
    Column("meta", Text, nullable=True),
)

batches = Table(
    "batches", metadata,
    Column("id", String(64), primary_key=True),
    Column("created_at", DateTime(timezone=True), nullable=False),
    Column("updated_at", DateTime(timezone=True), nullable=False),
    Column("kind", String(16), nullable=False),
    Column("name", String(200), nullable=True),
    Column("state", String(16), nullable=False),
    Column("spec", Text, nullable=False),
    Column("tasks", Text, nullable=False),
    Column("summary", Text, nullable=True),
)

batch_errors = Table(
    "batch_errors", metadata,
    Column("batch_id", String(64), primary_key=True),
    Column("key", String(64), primary_key=True),
    Column("message", Text, nullable=False),
)


def _now() -> datetime:
    return datetime.now(UTC)


def _finite(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if f == f and abs(f) != float("inf") else None


class BatchStore:
    """Batch plans and batches in one database (SQLite file or PostgreSQL URL); thread-safe."""

    def __init__(self, url: str) -> None:
        self.url = url
        u = make_url(url)
        kwargs: dict[str, Any] = {"pool_pre_ping": True}
        if u.get_backend_name() == "sqlite":
            if u.database and u.database != ":memory:":
                Path(u.database).parent.mkdir(parents=True, exist_ok=True)
            kwargs["connect_args"] = {"check_same_thread": False, "timeout": 30}
        self.engine: Engine = create_engine(url, **kwargs)
        if u.get_backend_name() == "sqlite":
            event.listen(self.engine, "connect", _sqlite_pragmas)
        metadata.create_all(self.engine)

    # -- plans ---------------------------------------------------------------------------------
    def put_plan(self, key: str, document: dict[str, Any], meta: dict[str, Any] | None = None, *,
                 document_json: str | None = None) -> bool:
        """Store a finished plan under its content key; False (nothing written) if the key is stored.

        ``document_json``: the document as JSON text already (a worker's); ``document`` then needs
        only its status, success, objective and energy_J for the summary columns."""
        energy = (document.get("energy_J") or {}).get("total") if isinstance(document.get("energy_J"), dict) else None
        text = document_json if document_json is not None else json.dumps(document, allow_nan=False)
        row = {"key": key, "created_at": _now(), "status": str(document.get("status")),
               "success": bool(document.get("success")), "objective": _finite(document.get("objective")),
               "energy_J": _finite(energy), "document": text,
               "meta": json.dumps(meta or {}, allow_nan=False, default=str)}
        try:
            with self.engine.begin() as conn:
                conn.execute(insert(batch_plans).values(**row))
        except IntegrityError:
            return False
        return True

    def present(self, keys: list[str]) -> set[str]:
        """Which of ``keys`` are stored."""
        out: set[str] = set()
        with self.engine.connect() as conn:
            for i in range(0, len(keys), 500):
                chunk = keys[i:i + 500]
                out |= {r[0] for r in conn.execute(select(batch_plans.c.key).where(batch_plans.c.key.in_(chunk)))}
        return out

    def plan(self, key: str) -> dict[str, Any] | None:
        """The stored plan document of ``key``, or None."""
        with self.engine.connect() as conn:
            row = conn.execute(select(batch_plans.c.document).where(batch_plans.c.key == key)).first()
        return json.loads(row[0]) if row is not None else None

    def plan_rows(self, keys: list[str]) -> dict[str, dict[str, Any]]:
        """Summary rows (status, success, objective, energy_J, meta) of the stored ``keys``."""
        out: dict[str, dict[str, Any]] = {}
        cols = (batch_plans.c.key, batch_plans.c.status, batch_plans.c.success, batch_plans.c.objective,
                batch_plans.c.energy_J, batch_plans.c.meta)
        with self.engine.connect() as conn:
            for i in range(0, len(keys), 500):
                for r in conn.execute(select(*cols).where(batch_plans.c.key.in_(keys[i:i + 500]))).mappings():
                    out[r["key"]] = {"status": r["status"], "success": bool(r["success"]),
                                     "objective": r["objective"], "energy_J": r["energy_J"],
                                     "meta": json.loads(r["meta"]) if r["meta"] else {}}
        return out

    # -- batches -------------------------------------------------------------------------------
    def open_batch(self, batch_id: str, *, kind: str, name: str | None, spec: Any, tasks: list[dict[str, Any]]) -> bool:
        """Create the batch (state running), or mark an existing one running again; True if it was new."""
        now = _now()
        try:
            with self.engine.begin() as conn:
                conn.execute(insert(batches).values(id=batch_id, created_at=now, updated_at=now, kind=kind,
                                                    name=(name or "")[:200] or None, state="running",
                                                    spec=json.dumps(spec, allow_nan=False, default=str),
                                                    tasks=json.dumps(tasks, allow_nan=False, default=str)))
            return True
        except IntegrityError:
            with self.engine.begin() as conn:
                conn.execute(update(batches).where(batches.c.id == batch_id).values(state="running", updated_at=now))
            return False

    def set_state(self, batch_id: str, state: str, summary: dict[str, Any] | None = None) -> None:
        """The batch's state (and its summary, when given)."""
        values: dict[str, Any] = {"state": state, "updated_at": _now()}
        if summary is not None:
            values["summary"] = json.dumps(summary, allow_nan=False, default=str)
        with self.engine.begin() as conn:
            conn.execute(update(batches).where(batches.c.id == batch_id).values(**values))

    def batch(self, batch_id: str) -> dict[str, Any] | None:
        """The batch row as plain data (spec, tasks and summary parsed), or None."""
        with self.engine.connect() as conn:
            r = conn.execute(select(batches).where(batches.c.id == batch_id)).mappings().first()
            errs = conn.execute(select(batch_errors.c.key, batch_errors.c.message)
                                .where(batch_errors.c.batch_id == batch_id)).all() if r is not None else []
        if r is None:
            return None
        return {"id": r["id"], "kind": r["kind"], "name": r["name"], "state": r["state"],
                "created_at": _iso(r["created_at"]), "updated_at": _iso(r["updated_at"]),
                "spec": json.loads(r["spec"]), "tasks": json.loads(r["tasks"]),
                "summary": json.loads(r["summary"]) if r["summary"] else None,
                "errors": {k: m for k, m in errs}}

    def batches_in(self, states: tuple[str, ...]) -> list[str]:
        """Ids of the batches in any of ``states`` (e.g. running ones a stopped server left)."""
        with self.engine.connect() as conn:
            return [r[0] for r in conn.execute(select(batches.c.id).where(batches.c.state.in_(states)))]

    def record_error(self, batch_id: str, key: str, message: str) -> None:
        """A task of the batch raised (replaces an earlier error of the same task)."""
        with self.engine.begin() as conn:
            conn.execute(delete(batch_errors).where(batch_errors.c.batch_id == batch_id, batch_errors.c.key == key))
            conn.execute(insert(batch_errors).values(batch_id=batch_id, key=key, message=message[:2000]))

    def clear_error(self, batch_id: str, key: str) -> None:
        with self.engine.begin() as conn:
            conn.execute(delete(batch_errors).where(batch_errors.c.batch_id == batch_id, batch_errors.c.key == key))

    def counts(self) -> dict[str, int]:
        """Row counts (for tests and health)."""
        with self.engine.connect() as conn:
            return {t.name: int(conn.execute(select(func.count()).select_from(t)).scalar_one())
                    for t in (batch_plans, batches, batch_errors)}

    def close(self) -> None:
        self.engine.dispose()


def _iso(t: datetime | None) -> str | None:
    if t is None:
        return None
    return (t if t.tzinfo else t.replace(tzinfo=UTC)).isoformat()


def _sqlite_pragmas(dbapi_conn: Any, _record: Any) -> None:
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA busy_timeout=30000")
    cur.close()
