"""Mission planning as a service: mission data in, a plan document out (CLI and HTTP call this).

Stateless apart from the Planner the caller passes (which owns the built NLPs for reuse),
so it runs in worker threads or processes. Frames: the plan's local frame, x east, y north
(m), z up; the mission's optional geographic origin maps it to lon/lat in the exports.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from api.service.documents import plan_document
from missions import LIBRARY_DIR
from missions.build import build_ocp
from missions.datafiles import resolve_data_path
from missions.document import Mission
from missions.loader import mission_to_dict, parse_mission
from missions.parts import depth_report
from missions.schema import GriddedCurrentSpec, PlannerSpec, SizeLimits, check_limits
from models.currents import field_from_spec
from models.errors import ModelInputError
from optimizer.control.replanning import remaining_problem
from optimizer.planner import METHODS, Planner, PlanOptions
from optimizer.problem import OCP, Objective
from optimizer.reference_problems import source_muv_problem
from optimizer.result import PlanResult
from optimizer.transcription.collocation import SOLVERS, CollocationSettings

OBJECTIVES = {"effort": Objective.effort(1.0), "energy": Objective.energy(), "time": Objective.time()}


@dataclass
class PlanOutcome:
    """A plan: its JSON document plus, in memory only, what a re-plan reuses."""

    document: dict[str, Any]
    result: PlanResult
    ocp: OCP
    mission: Any
    built: Any


def validate_mission(data: Any, limits: Any = None) -> Any:
    """Parse and validate mission data (dict, JSON/YAML text or a Mission); raises
    MissionValidationError (a ModelInputError) naming every bad field."""

    mission = data if isinstance(data, Mission) else parse_mission(data)
    if limits is not None:
        check_limits(mission, limits)
    return mission


@dataclass(frozen=True)
class _ProgressAdapter:
    """(iteration, objective) reporting for IPOPT's (iteration, objective, infeasibility)."""

    fn: Callable[[int, float], None]

    def __call__(self, it: int, f: float, _inf: float) -> None:
        self.fn(it, f)


def _options(mission: Any, method: str | None, progress: Callable[[int, float], None] | None) -> PlanOptions:
    planner_cfg = getattr(mission, "planner", None)
    m = method or (getattr(planner_cfg, "method", None) if planner_cfg else None) or "collocation"
    if m not in METHODS:
        raise ModelInputError("method", m, f"must be one of {', '.join(METHODS)}")
    intervals = getattr(planner_cfg, "intervals", None) if planner_cfg else None
    solver = getattr(planner_cfg, "solver", "ipopt") if planner_cfg else "ipopt"
    if solver != "ipopt" and m != "collocation":
        raise ModelInputError("planner.solver", solver, f"applies to method 'collocation' only, not '{m}'")
    cs = CollocationSettings(intervals=intervals or 60, solver=solver,
                             iteration_callback=_ProgressAdapter(progress) if progress else None)
    opts = PlanOptions(method=m, collocation=cs)  # type: ignore[arg-type]
    tol = getattr(planner_cfg, "tolerance_m", None) if planner_cfg else None
    if tol is not None:
        opts = replace(opts, refinement=replace(opts.refinement, goal_tolerance_m=float(tol)))
    return opts


def plan_mission(
    data: Any, *, planner: Planner | None = None, data_dir: Path | str | None = None,
    mission_dir: Path | str | None = None, method: str | None = None, objective: str | None = None,
    progress: Callable[[int, float], None] | None = None, limits: Any = None, solver: str | None = None,
) -> PlanOutcome:
    """Plan a mission. Invalid input raises (exit 2 / HTTP 422); an infeasible or
    unconverged plan is an outcome whose document says so (exit 3 / a plan with a status).
    ``solver`` overrides the mission's planner.solver and is written into the plan's mission, so
    a re-plan uses the same solver."""

    t_start = time.perf_counter()
    mission = with_solver(validate_mission(data, limits), solver)
    ddir = Path(data_dir) if data_dir is not None else Path.cwd()
    built = build_ocp(mission, data_dir=ddir, mission_dir=Path(mission_dir) if mission_dir else None)
    ocp = built.ocp
    if objective is not None:
        if objective not in OBJECTIVES:
            raise ModelInputError("objective", objective, f"must be one of {', '.join(OBJECTIVES)}")
        ocp = replace(ocp, objective=OBJECTIVES[objective]).validate()
    opts = _options(mission, method, progress)
    pl = planner or Planner()
    if ocp is not built.ocp:
        built = replace(built, ocp=ocp)
    result = mission.geometry.plan(built, pl, opts)
    doc = _document(result, ocp, mission, built, opts.method, mission_to_dict(mission))
    doc["latency_s"] = time.perf_counter() - t_start
    return PlanOutcome(doc, result, ocp, mission, built)


def with_solver(mission: Mission, solver: str | None) -> Mission:
    """The mission with its planner.solver set to ``solver`` (unchanged for None)."""
    if solver is None:
        return mission
    if solver not in SOLVERS:
        raise ModelInputError("solver", solver, f"must be one of {', '.join(SOLVERS)}")
    spec = mission.planner or PlannerSpec()
    return mission.model_copy(update={"planner": spec.model_copy(update={"solver": solver})})


def _document(result: PlanResult, ocp: OCP, mission: Any, built: Any, method: str, mission_dict: dict) -> dict:
    doc = plan_document(result, ocp, problem=getattr(mission, "name", "mission"), method=method)
    origin = getattr(built, "origin", None)
    doc["origin"] = _plain(origin)
    doc["z_m"] = getattr(built, "z_m", None)
    doc["mission"] = mission_dict
    legs = getattr(built, "legs", None)
    if legs is not None:
        doc["survey_legs"] = _plain(legs.to_dict() if hasattr(legs, "to_dict") else legs)
    doc["notes"] = list(getattr(built, "notes", []) or [])
    land = ocp.constraints.land
    if land is not None:
        doc["land"] = land_document(land)
    depth = depth_report(ocp, result.trajectory, getattr(built, "depth_legs", None) or [])
    if depth is not None:  # a vehicle with depth: heave energy, altitude profile, passive legs
        doc["depth"] = depth
        if "altitude" in depth:
            doc["altitude"] = depth["altitude"]
        legs_energy = (result.stats.extra or {}).get("survey_leg_energy")
        if legs_energy is not None:  # a survey: each line's energy and its heave share
            terms = result.objective_terms
            depth["survey_legs"] = _plain(legs_energy)
            depth["survey_legs_total"] = {k: _finite_or_none(terms.get(k)) for k in (
                "legs_energy_J", "legs_propulsion_J", "legs_heave_energy_J", "legs_heave_share_of_propulsion",
                "transitions_energy_J", "transitions_heave_energy_J")}
    return doc


def _finite_or_none(v: Any) -> float | None:
    return float(v) if v is not None and np.isfinite(v) else None


def land_document(land: Any) -> dict[str, Any]:
    """The plan's land keep-out as plain data: what it is, its margin, and its outlines
    (the obstacle's edge and the margin line, local frame m) for plots, exports and viewers."""
    field = land.obstacle
    return {"label": field.label, "margin_m": float(land.margin_m), "cells": int(field.cells),
            "raster_m": float(field.pixel_m),
            "edge_m": [np.round(ln, 3).tolist() for ln in field.contours_m(0.0)],
            "margin_line_m": [np.round(ln, 3).tolist() for ln in field.contours_m(float(land.margin_m))]
            if land.margin_m > 0 else []}


def _plain(v: Any) -> Any:
    if v is None or isinstance(v, str | int | float | bool):
        return v
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if hasattr(v, "model_dump"):
        return v.model_dump(mode="json")
    if hasattr(v, "__dataclass_fields__"):
        return {k: _plain(getattr(v, k)) for k in v.__dataclass_fields__}
    return str(v)


def replan(
    previous: PlanOutcome | dict[str, Any], *, state: dict[str, float], time_s: float,
    current: dict[str, Any] | None = None, planner: Planner | None = None, data_dir: Path | str | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> PlanOutcome:
    """A new plan for the rest of the mission from the vehicle's state at ``time_s``.

    With a PlanOutcome in memory the re-plan is warm-started from the previous solution
    (shifted to the new start time) and reuses its built NLP; from a stored document (after
    a restart) it rebuilds the mission and plans cold. ``current`` replaces the forecast.
    """
    t_start = time.perf_counter()
    pl = planner or Planner()
    prev = plan_mission(previous["mission"], planner=pl, data_dir=data_dir) if isinstance(previous, dict) \
        else previous
    ocp0, res0 = prev.ocp, prev.result
    geometry = prev.mission.geometry
    if not geometry.replannable:
        raise ModelInputError("replan", geometry.type,
                              f"re-planning a {geometry.type} mid-way is not supported: plan the "
                              "remaining part as a new mission")
    if not np.isfinite(time_s) or time_s < ocp0.t0_s:
        raise ModelInputError("time_s", time_s, f"must be >= the plan's start time {ocp0.t0_s} s")
    m = ocp0.model
    raw = res0.warm if res0 is not None else None
    tr0 = res0.trajectory if res0 is not None else None
    t_end = ocp0.t0_s + (raw.T if raw is not None else float(ocp0.timing.guess_s()))
    if raw is None and tr0 is not None:
        t_end = float(tr0.t_s[-1])
    if time_s >= t_end - 1e-6:
        raise ModelInputError("time_s", time_s, f"must be before the plan's end {t_end:.1f} s")
    if raw is not None:
        x_now = raw.state_at(np.array([time_s]))[0]
    elif tr0 is not None:
        x_now = np.array([np.interp(time_s, tr0.t_s, tr0.x[:, i]) for i in range(m.nx)])
    else:
        x_now = ocp0.start_vector()
    for name, v in state.items():
        if not np.isfinite(v):
            raise ModelInputError(f"state.{name}", v, "must be finite")
        x_now[m.state_index(name)] = float(v)
    cur = field_from_spec(current) if current is not None else None
    opts = _options(prev.mission, None, progress)
    own = geometry.replan(prev.built, pl, opts, float(time_s), x_now, cur)
    passed = 0
    if own is not None:
        result, built = own
        ocp = built.ocp
    else:
        built = prev.built
        ocp, guess, passed = remaining_problem(ocp0, raw, time_s, x_now, t_end, cur)
        same_structure = len(ocp.waypoints) == len(ocp0.waypoints)
        result = pl.plan(ocp, opts, guess=guess, warm=res0 if same_structure else None)
    doc = _document(result, ocp, prev.mission, built, opts.method, mission_to_dict(prev.mission))
    doc["replan"] = {"from_time_s": float(time_s), "state": {k: float(v) for k, v in state.items()},
                     "new_current": current is not None, "waypoints_passed": passed,
                     "reused_problem": bool(result.stats.reused_problem)}
    doc["latency_s"] = time.perf_counter() - t_start
    return PlanOutcome(doc, result, ocp, prev.mission, built)


REFERENCE_PROBLEMS = ("source-muv", "source-muv-penalty")


@dataclass
class PlanRequest:
    """A plan of a reference problem (missions arrive with the mission schema)."""

    problem: str = "source-muv"
    method: str = "collocation"
    objective: str | None = None
    current: dict[str, Any] | None = None
    intervals: int | None = None
    solver: str = "ipopt"


def build_reference_ocp(req: PlanRequest) -> Any:

    if req.problem not in REFERENCE_PROBLEMS:
        raise ModelInputError("problem", req.problem, f"must be one of {', '.join(REFERENCE_PROBLEMS)}")
    objectives = {"effort": Objective.effort(1.0), "energy": Objective.energy(), "time": Objective.time()}
    if req.objective is not None and req.objective not in objectives:
        raise ModelInputError("objective", req.objective, f"must be one of {', '.join(objectives)}")
    form = "penalty" if req.problem.endswith("penalty") else "hard"
    current = field_from_spec(req.current) if req.current is not None else None
    return source_muv_problem(form, objective=objectives.get(req.objective or "effort"), current=current)


def run_plan(req: PlanRequest, planner: Any = None) -> tuple[Any, Any]:
    """Plan a request; returns (PlanResult, OCP). Infeasible plans are results, not errors."""

    if req.method not in METHODS:
        raise ModelInputError("method", req.method, f"must be one of {', '.join(METHODS)}")
    ocp = build_reference_ocp(req)
    if req.solver not in SOLVERS:
        raise ModelInputError("solver", req.solver, f"must be one of {', '.join(SOLVERS)}")
    if req.solver != "ipopt" and req.method != "collocation":
        raise ModelInputError("solver", req.solver, f"applies to method 'collocation' only, not '{req.method}'")
    cs = CollocationSettings(intervals=req.intervals or 60, solver=req.solver)
    if req.intervals is not None and not 4 <= req.intervals <= 2000:
        raise ModelInputError("intervals", req.intervals, "must be between 4 and 2000")
    opts = PlanOptions(method=req.method, collocation=cs)  # type: ignore[arg-type]
    return (planner or Planner()).plan(ocp, opts), ocp


def check_data(mission: Mission, data_dir: Path | str) -> None:
    """Raise MissionValidationError if a gridded current's file does not resolve inside ``data_dir``."""
    current = getattr(mission, "current", None)
    if isinstance(current, GriddedCurrentSpec):
        resolve_data_path(current.path, mission_dir=None, data_dir=data_dir)


def check_size(mission: Mission, limits: SizeLimits | None, data_dir: Path | str | None = None) -> None:
    """Raise MissionValidationError naming every size limit the mission breaks (a grid's size
    read from the current file's header)."""
    if limits is not None:
        check_limits(mission, limits, data_dir=data_dir)


def normalise(mission: Mission | dict[str, Any]) -> dict[str, Any]:
    """A validated mission as plain JSON data (a dict passes through)."""
    return mission_to_dict(mission) if isinstance(mission, Mission) else dict(mission)


def default_limits() -> SizeLimits:
    """The default size limits of a service (the same for the CLI and the API)."""
    return SizeLimits()


def library_dir() -> Path:
    """The example missions' folder; its ``data/`` holds the shipped current fields."""
    return LIBRARY_DIR


def new_planner() -> Planner:
    """A Planner (it owns the built NLPs it makes; one per worker)."""
    return Planner()
