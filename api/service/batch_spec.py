"""Batch specs: a list of missions, or one mission with sweep axes, expanded into plan tasks.

A spec is plain data (YAML/JSON):

```yaml
kind: batch                       # optional; "ensemble" and "fleet" have their own modules
name: thruster-sweep
settings: {method: collocation, objective: energy}   # optional, for every task
missions:                         # either a list of missions (inline, or file paths in the CLI)
  - {...}
  - other_mission.yaml
# or one mission with sweep axes (their Cartesian product):
mission: muv_source_transit.yaml
sweep:
  vehicle.overrides.hotel_power_W: [2.0, 3.0]       # any dotted path into the mission
  vehicle.thruster: [M316, M88]
  current: [{kind: uniform, east_m_s: 0.05}, ...]   # current members
start_grid: {x_m: [0, 10], y_m: [0, 10]}            # a grid of start positions
goal_grid: {x_m: [50, 60], y_m: [30]}               # a grid of goal positions (geometry.goal)
```

Every expanded mission is validated here, before anything is submitted, so a bad value is
reported naming its place in the spec (``missions[3].timing.duration_s``). A task's key is the
SHA-256 of its normalised mission, its settings and the bytes of any current file it reads:
the same plan asked twice (in one batch, two batches, or after a retry) has one key, so it is
planned and stored once.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from api.service.planning import OBJECTIVES, validate_mission
from missions.datafiles import resolve_data_path
from missions.errors import MissionValidationError, format_value
from missions.loader import load_mission, mission_to_dict
from missions.schema import GriddedCurrentSpec
from models.errors import ModelInputError
from optimizer.planner import METHODS
from optimizer.transcription.collocation import SOLVERS

TASK_SCHEMA = "tidepath.batch-task/1"
MAX_TASKS = 10_000
"""Most tasks one spec may expand to (a sweep's product grows fast)."""
SPEC_KINDS = ("batch", "ensemble", "fleet")


@dataclass(frozen=True)
class PlanSettings:
    """Per-task planner choices (None: the mission's own)."""

    method: str | None = None
    objective: str | None = None
    solver: str | None = None

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"method": self.method, "objective": self.objective}
        if self.solver is not None:  # only when set, so the tasks' content hashes of before stay
            d["solver"] = self.solver
        return d


@dataclass(frozen=True)
class PlanTask:
    """One plan to make: plain, picklable data (it crosses to a Dask worker).

    ``key`` is the content hash (mission, settings, data-file bytes); ``label`` says where in the
    spec it came from; ``data_dir``/``mission_dir`` are where current files are resolved."""

    key: str
    mission: dict[str, Any]
    settings: PlanSettings
    label: str
    data_dir: str
    mission_dir: str | None = None
    axes: dict[str, Any] = field(default_factory=dict)


def parse_settings(raw: Any, where: str = "settings") -> PlanSettings:
    """PlanSettings from a spec's ``settings`` mapping (unknown keys refused)."""
    if raw is None:
        return PlanSettings()
    if not isinstance(raw, dict):
        raise ModelInputError(where, raw, "must be a mapping with method, objective and/or solver")
    unknown = sorted(set(raw) - {"method", "objective", "solver"})
    if unknown:
        raise ModelInputError(f"{where}.{unknown[0]}", raw[unknown[0]],
                              "is not a setting; known: method, objective, solver")
    method, objective, solver = raw.get("method"), raw.get("objective"), raw.get("solver")
    if solver is not None and solver not in SOLVERS:
        raise ModelInputError(f"{where}.solver", solver, f"must be one of {', '.join(SOLVERS)}")
    if method is not None and method not in METHODS:
        raise ModelInputError(f"{where}.method", method, f"must be one of {', '.join(METHODS)}")
    if objective is not None and objective not in OBJECTIVES:
        raise ModelInputError(f"{where}.objective", objective, f"must be one of {', '.join(OBJECTIVES)}")
    return PlanSettings(method=method, objective=objective, solver=solver)


def _file_digest(mission: Any, data_dir: Path, mission_dir: Path | None) -> str | None:
    """SHA-256 of the current file a mission reads (so a changed file is a new task), or None."""
    current = getattr(mission, "current", None)
    if not isinstance(current, GriddedCurrentSpec):
        return None
    path = resolve_data_path(current.path, mission_dir=mission_dir, data_dir=data_dir)
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def content_key(mission: dict[str, Any], settings: PlanSettings, data_digest: str | None = None) -> str:
    """The task's key: SHA-256 of the canonical JSON of (schema, mission, settings, data digest)."""
    text = json.dumps({"schema": TASK_SCHEMA, "mission": mission, "settings": settings.as_dict(),
                       "data": data_digest}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def make_task(data: Any, settings: PlanSettings, label: str, *, data_dir: Path, mission_dir: Path | None = None,
              axes: dict[str, Any] | None = None, limits: Any = None) -> PlanTask:
    """Validate one mission (errors name ``label``) and make its task."""
    try:
        mission = validate_mission(data, limits)
        digest = _file_digest(mission, data_dir, mission_dir)
    except MissionValidationError as exc:
        raise MissionValidationError([{**e, "field": f"{label}.{e['field']}"} for e in exc.errors]) from None
    except ModelInputError as exc:
        raise MissionValidationError.single(f"{label}.{exc.field}", exc.value,
                                            f"{format_value(exc.value)} {exc.expected}") from None
    plain = mission_to_dict(mission)
    return PlanTask(key=content_key(plain, settings, digest), mission=plain, settings=settings, label=label,
                    data_dir=str(data_dir), mission_dir=str(mission_dir) if mission_dir else None,
                    axes=dict(axes or {}))


MissionLoader = Callable[[Any, str], tuple[Any, Path | None]]
"""(entry, where) -> (mission data, its directory): resolves a spec's mission entry."""


def inline_only(entry: Any, where: str) -> tuple[Any, Path | None]:
    """The HTTP API's loader: missions must be inline mappings (no file paths from a request)."""
    if not isinstance(entry, dict):
        raise ModelInputError(where, entry if isinstance(entry, str | int | float) else type(entry).__name__,
                              "must be a mission mapping (file paths are not accepted here)")
    return entry, None


def file_loader(base_dir: Path) -> MissionLoader:
    """The CLI's loader: a mapping as is, or a .yaml/.json path relative to ``base_dir``."""
    def load(entry: Any, where: str) -> tuple[Any, Path | None]:
        if isinstance(entry, dict):
            return entry, None
        if not isinstance(entry, str):
            raise ModelInputError(where, type(entry).__name__, "must be a mission mapping or a mission file path")
        path = Path(entry) if Path(entry).is_absolute() else base_dir / entry
        if not path.is_file():
            raise ModelInputError(where, entry, f"is not a mission file (looked in {base_dir})")
        return load_mission(path), path.parent
    return load


def _set_path(doc: dict[str, Any], path: str, value: Any, where: str) -> None:
    """Set ``a.b.c`` in a nested mapping, creating mappings on the way."""
    parts = path.split(".")
    node: Any = doc
    for p in parts[:-1]:
        if not isinstance(node, dict):
            raise ModelInputError(where, path, f"cannot set {path}: {p!r} is not a mapping in the mission")
        node = node.setdefault(p, {})
    if not isinstance(node, dict):
        raise ModelInputError(where, path, f"cannot set {path}: its parent is not a mapping in the mission")
    node[parts[-1]] = copy.deepcopy(value)


def _grid(raw: Any, where: str) -> list[dict[str, Any]]:
    """A grid axis ``{x_m: [...], y_m: [...], ...}`` as the list of its points (Cartesian product)."""
    if not isinstance(raw, dict) or not raw:
        raise ModelInputError(where, raw, "must be a mapping of field to a list of values, e.g. {x_m: [0, 10]}")
    names = sorted(raw)
    for n in names:
        if not isinstance(raw[n], list) or not raw[n]:
            raise ModelInputError(f"{where}.{n}", raw[n], "must be a non-empty list of values")
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*(raw[n] for n in names))]


def _base_mission(entry: Any, loader: MissionLoader, where: str) -> tuple[dict[str, Any], Path | None]:
    data, mdir = loader(entry, where)
    if not isinstance(data, dict):  # a Mission object from a file
        data = mission_to_dict(data)
    return copy.deepcopy(data), mdir


def sweep_missions(spec: dict[str, Any], loader: MissionLoader) -> tuple[list[tuple[str, dict, Path | None, dict]],
                                                                        int]:
    """(label, mission dict, mission dir, axis values) of every mission a spec names, and the count.

    Raises ModelInputError naming the spec's field (``missions[2]``, ``sweep.vehicle.thruster``,
    ``tasks``) for a bad entry or a spec that expands past MAX_TASKS."""
    has_list, has_one = "missions" in spec, "mission" in spec
    if has_list == has_one:
        raise ModelInputError("missions", None, "give either 'missions' (a list) or 'mission' with sweep axes")
    out: list[tuple[str, dict, Path | None, dict]] = []
    if has_list:
        for name in ("sweep", "start_grid", "goal_grid"):
            if name in spec:
                raise ModelInputError(name, spec[name], "applies to 'mission' (one mission), not to a 'missions' list")
        items = spec["missions"]
        if not isinstance(items, list) or not items:
            raise ModelInputError("missions", items if not isinstance(items, list) else [],
                                  "must be a non-empty list of missions")
        if len(items) > MAX_TASKS:
            raise ModelInputError("missions", len(items), f"must hold at most {MAX_TASKS} missions")
        for i, entry in enumerate(items):
            data, mdir = _base_mission(entry, loader, f"missions[{i}]")
            out.append((f"missions[{i}]", data, mdir, {}))
        return out, len(out)
    base, mdir = _base_mission(spec["mission"], loader, "mission")
    axes: list[tuple[str, list[Any]]] = []
    sweep = spec.get("sweep") or {}
    if not isinstance(sweep, dict):
        raise ModelInputError("sweep", sweep, "must be a mapping of a dotted mission path to a list of values")
    for path, values in sweep.items():
        if not isinstance(path, str) or not path or any(not p for p in path.split(".")):
            raise ModelInputError("sweep", path, "keys must be dotted mission paths such as vehicle.thruster")
        if not isinstance(values, list) or not values:
            raise ModelInputError(f"sweep.{path}", values, "must be a non-empty list of values")
        axes.append((path, values))
    for grid, prefix in (("start_grid", "start"), ("goal_grid", "geometry.goal")):
        if grid in spec:
            axes.append((f"{prefix}.*", _grid(spec[grid], grid)))
    count = 1
    for _, values in axes:
        count *= len(values)
    if count > MAX_TASKS:
        raise ModelInputError("sweep", count, f"expands to {count} missions; at most {MAX_TASKS} are allowed")
    for combo in itertools.product(*(v for _, v in axes)):
        doc = copy.deepcopy(base)
        taken: dict[str, Any] = {}
        for (path, _), value in zip(axes, combo, strict=True):
            if path.endswith(".*"):
                for k, v in value.items():
                    _set_path(doc, f"{path[:-2]}.{k}", v, "sweep")
                    taken[f"{path[:-2]}.{k}"] = v
            else:
                _set_path(doc, path, value, f"sweep.{path}")
                taken[path] = value
        label = ", ".join(f"{k}={json.dumps(v, separators=(',', ':'))}" for k, v in taken.items()) or "mission"
        out.append((label, doc, mdir, taken))
    return out, count


def check_kind(spec: Any) -> str:
    """The spec's kind (batch, ensemble or fleet); raises naming ``kind`` otherwise."""
    if not isinstance(spec, dict):
        raise ModelInputError("spec", type(spec).__name__, "must be a mapping (kind, missions or mission, ...)")
    kind = spec.get("kind", "batch")
    if kind not in SPEC_KINDS:
        raise ModelInputError("kind", kind, f"must be one of {', '.join(SPEC_KINDS)}")
    return str(kind)


BATCH_KEYS = {"kind", "name", "settings", "missions", "mission", "sweep", "start_grid", "goal_grid"}


def expand_batch(spec: dict[str, Any], *, data_dir: Path, loader: MissionLoader, limits: Any = None) -> list[PlanTask]:
    """The plan tasks of a ``kind: batch`` spec, each mission validated (duplicates kept once)."""
    unknown = sorted(set(spec) - BATCH_KEYS)
    if unknown:
        raise ModelInputError(unknown[0], spec[unknown[0]], f"is not a batch spec field; known: "
                              f"{', '.join(sorted(BATCH_KEYS))}")
    settings = parse_settings(spec.get("settings"))
    missions, _ = sweep_missions(spec, loader)
    tasks = [make_task(data, settings, label, data_dir=data_dir, mission_dir=mdir, axes=axes, limits=limits)
             for label, data, mdir, axes in missions]
    return unique(tasks)


def unique(tasks: list[PlanTask]) -> list[PlanTask]:
    """The tasks with repeated keys dropped (the first label kept)."""
    seen: set[str] = set()
    out = []
    for t in tasks:
        if t.key not in seen:
            seen.add(t.key)
            out.append(t)
    return out


def batch_id(kind: str, keys: list[str], extra: Any = None) -> str:
    """A batch's id: a hash of its kind, its tasks' keys and anything else that defines it, so the
    same spec run again is the same batch (and resumes)."""
    text = json.dumps({"kind": kind, "keys": keys, "extra": extra}, sort_keys=True, separators=(",", ":"),
                      default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]
