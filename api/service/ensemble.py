"""Ensembles: one mission against N current members, a plan per member and one robust plan.

Spec (``kind: ensemble``)::

    mission: {...}                    # or a file path in the CLI
    members:                          # N current members, one of:
      - {kind: uniform, east_m_s: 0.05}       #   a list of current specs (analytic or gridded)
      # or {files: [m0.nc, m1.nc], depth_m: 10}        N NetCDF files (the mission's gridded options)
      # or {netcdf: ens.nc, dimension: member}          one NetCDF file with a member dimension
    robust: {control_dt_s: 1.0, criterion: worst_goal_error_m}
    settings: {objective: energy}

**The robust plan** (documented choice): every member's plan is a candidate control sequence;
each candidate is re-simulated open loop on *every* member (``models.simulate.simulate``, RK4,
the controls held piecewise constant over ``control_dt_s`` as a vehicle's controller would apply
them), and the candidate with the least worst-case goal error (``criterion:
worst_goal_error_m``, default; or ``expected_energy_J`` / ``worst_energy_J``) is the robust plan.
For it the table gives, per member, the re-simulated energy and goal error; over members the
expected energy, the worst-case goal error and the spread (max - min, and the standard
deviation) of the energy. The goal error is the distance of the re-simulated end position from
the candidate plan's planned end position (the mission's goal for a hard goal). The cost is
N x N simulations (each candidate is one Dask task over all members); planning on the
member-mean field would be one plan, but needs a mean of arbitrary fields (analytic members
have none), so it is not offered.

A member dimension is split into one file per member under
``<data dir>/.tidepath-members/<sha256 of the file>/`` (once; the members must be readable
by every worker, i.e. the data directory shared on a remote cluster).
"""

from __future__ import annotations

import copy
import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from api.service.batch import Progress, RunReport, run_tasks
from api.service.batch_spec import MissionLoader, PlanTask, make_task, parse_settings
from api.service.batch_store import BatchStore
from api.service.planning import validate_mission
from missions.build import build_ocp
from missions.datafiles import resolve_data_path
from missions.loader import mission_to_dict
from models.errors import ModelInputError
from models.simulate import PiecewiseConstant, simulate

ENSEMBLE_KEYS = {"kind", "name", "settings", "mission", "members", "robust"}
CRITERIA = {"worst_goal_error_m": "worst-case goal error", "expected_energy_J": "expected energy",
            "worst_energy_J": "worst-case energy"}
"""The robust plan's criteria (what the chosen candidate minimises over the members)."""
MAX_MEMBERS = 200
MEMBER_DIR = ".tidepath-members"
TRACK_POINTS = 120
"""Samples kept of each re-simulated track (for the plot)."""


def _member_currents(raw: Any, base_current: dict[str, Any] | None, data_dir: Path,
                     mission_dir: Path | None) -> list[dict[str, Any]]:
    """The N current specs of ``members`` (see the module docstring)."""
    gridded_opts = {k: v for k, v in (base_current or {}).items()
                    if base_current and base_current.get("kind") == "gridded" and k not in ("kind", "path")}
    if isinstance(raw, list):
        if not raw:
            raise ModelInputError("members", [], "must hold at least 2 members")
        for i, m in enumerate(raw):
            if not isinstance(m, dict) or "kind" not in m:
                raise ModelInputError(f"members[{i}]", m if not isinstance(m, dict) else sorted(m),
                                      "must be a current spec with a kind (uniform, tidal, gridded, ...)")
        return [copy.deepcopy(m) for m in raw]
    if isinstance(raw, dict) and "files" in raw:
        files = raw["files"]
        if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
            raise ModelInputError("members.files", files, "must be a non-empty list of NetCDF paths")
        opts = {**gridded_opts, **{k: v for k, v in raw.items() if k != "files"}}
        return [{"kind": "gridded", "path": f, **opts} for f in files]
    if isinstance(raw, dict) and "netcdf" in raw:
        dim = raw.get("dimension", "member")
        opts = {**gridded_opts, **{k: v for k, v in raw.items() if k not in ("netcdf", "dimension")}}
        paths = split_members(str(raw["netcdf"]), str(dim), data_dir, mission_dir)
        return [{"kind": "gridded", "path": p, **opts} for p in paths]
    raise ModelInputError("members", raw if not isinstance(raw, dict) else sorted(raw),
                          "must be a list of current specs, {files: [...]} or {netcdf: file, dimension: name}")


def split_members(path: str, dimension: str, data_dir: Path, mission_dir: Path | None) -> list[str]:
    """One NetCDF file per member of ``dimension`` (paths relative to ``data_dir``), written once."""
    import xarray as xr

    from models.currents.hdf5_lock import HDF5_LOCK

    src = resolve_data_path(path, mission_dir=mission_dir, data_dir=data_dir, field="members.netcdf")
    digest = hashlib.sha256(src.read_bytes()).hexdigest()[:24]
    out_dir = Path(data_dir).resolve() / MEMBER_DIR / f"{digest}-{dimension}"
    with HDF5_LOCK, xr.open_dataset(src) as ds:
        if dimension not in ds.dims:
            raise ModelInputError("members.dimension", dimension,
                                  f"is not a dimension of {path}; its dimensions: {', '.join(map(str, ds.dims))}")
        n = int(ds.sizes[dimension])
        if not 2 <= n <= MAX_MEMBERS:
            raise ModelInputError("members.dimension", n, f"must have between 2 and {MAX_MEMBERS} members")
        names = [f"member_{k:03d}.nc" for k in range(n)]
        if not all((out_dir / nm).is_file() for nm in names):
            out_dir.mkdir(parents=True, exist_ok=True)
            for k, nm in enumerate(names):
                part = ds.isel({dimension: k}, drop=True).load()
                tmp = out_dir / (nm + ".tmp")
                part.to_netcdf(tmp)
                tmp.replace(out_dir / nm)
    return [str((out_dir / nm).relative_to(Path(data_dir).resolve())) for nm in names]


def prepare_ensemble(spec: dict[str, Any], *, data_dir: Path, loader: MissionLoader,
                     limits: Any = None) -> tuple[list[PlanTask], dict[str, Any]]:
    """The member plan tasks and the ensemble's own settings (``robust``, the member currents)."""
    unknown = sorted(set(spec) - ENSEMBLE_KEYS)
    if unknown:
        raise ModelInputError(unknown[0], spec[unknown[0]], f"is not an ensemble spec field; known: "
                              f"{', '.join(sorted(ENSEMBLE_KEYS))}")
    if "mission" not in spec:
        raise ModelInputError("mission", None, "is required: the mission to plan against every member")
    if "members" not in spec:
        raise ModelInputError("members", None, "is required: the current members")
    settings = parse_settings(spec.get("settings"))
    data, mdir = loader(spec["mission"], "mission")
    base = copy.deepcopy(data if isinstance(data, dict) else mission_to_dict(data))
    currents = _member_currents(spec["members"], base.get("current"), data_dir, mdir)
    if not 2 <= len(currents) <= MAX_MEMBERS:
        raise ModelInputError("members", len(currents), f"must hold between 2 and {MAX_MEMBERS} members")
    robust = spec.get("robust") or {}
    if not isinstance(robust, dict) or set(robust) - {"control_dt_s", "criterion"}:
        raise ModelInputError("robust", robust, "must be a mapping with control_dt_s and/or criterion")
    dt = robust.get("control_dt_s", 1.0)
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not 0.01 <= float(dt) <= 60.0:
        raise ModelInputError("robust.control_dt_s", dt, "must be a number between 0.01 and 60 s")
    criterion = robust.get("criterion", "worst_goal_error_m")
    if criterion not in CRITERIA:
        raise ModelInputError("robust.criterion", criterion, f"must be one of {', '.join(CRITERIA)}")
    tasks = []
    for k, cur in enumerate(currents):
        doc = {**copy.deepcopy(base), "current": cur}
        tasks.append(make_task(doc, settings, f"members[{k}]", data_dir=data_dir, mission_dir=mdir,
                               axes={"member": k}, limits=limits))
    return tasks, {"control_dt_s": float(dt), "criterion": criterion, "members": currents}


# -- re-simulation of a control sequence -----------------------------------------------------------
def control_sequence(doc: dict[str, Any], dt_s: float) -> tuple[float, float, PiecewiseConstant]:
    """(t0_s, duration_s, the plan's controls held piecewise constant over ``dt_s``: each interval's
    value is the plan's control at the interval's midpoint, linearly interpolated in the plan's samples)."""
    tr = doc.get("trajectory") or {}
    t = np.asarray(tr.get("t_s") or [], dtype=float)
    if t.size < 2:
        raise ModelInputError("plan.trajectory", None, "is missing: only successful plans have controls")
    t_u, idx = np.unique(t, return_index=True)
    u = np.column_stack([np.asarray(v, dtype=float)[idx] for v in tr["controls"].values()])
    t0, T = float(t_u[0]), float(t_u[-1] - t_u[0])
    n = max(1, math.ceil(T / dt_s - 1e-9))
    starts = t0 + np.arange(n) * dt_s
    mids = np.minimum(starts + dt_s / 2, t_u[-1])
    vals = tuple(tuple(float(np.interp(m, t_u, u[:, j])) for j in range(u.shape[1])) for m in mids)
    return t0, T, PiecewiseConstant(tuple(float(s) for s in starts), vals)


def planned_end_xy(doc: dict[str, Any]) -> tuple[float, float]:
    """The plan's planned end position (x east, y north, m)."""
    st = doc["trajectory"]["states"]
    return float(st["x_m"][-1]), float(st["y_m"][-1])


def evaluate_controls(mission: dict[str, Any], pc: PiecewiseConstant, t0_s: float, duration_s: float,
                      target_xy: tuple[float, float], *, data_dir: str, mission_dir: str | None, dt_s: float,
                      track_points: int = TRACK_POINTS) -> dict[str, Any]:
    """Simulate a control sequence on one member (its mission: vehicle, start, current) by RK4 with the
    controls held over each ``dt_s``; the energy (J), the end position and its distance from ``target_xy``."""
    m = validate_mission(mission)
    ocp = build_ocp(m, data_dir=Path(data_dir), mission_dir=Path(mission_dir) if mission_dir else None).ocp
    model = ocp.model
    traj = simulate(model, ocp.start_vector(), pc, duration_s, current=ocp.current, dt_s=dt_s, method="rk4",
                    substeps=4, t0_s=t0_s)
    ix, iy = model.state_index("x"), model.state_index("y")
    xe, ye = float(traj.x[-1, ix]), float(traj.x[-1, iy])
    step = max(1, len(traj.t_s) // track_points)
    return {"energy_J": traj.total_energy_J, "end_xy_m": [xe, ye],
            "goal_error_m": float(math.hypot(xe - target_xy[0], ye - target_xy[1])),
            "track_x_m": [*traj.x[::step, ix].tolist(), xe], "track_y_m": [*traj.x[::step, iy].tolist(), ye]}


def evaluate_candidate(doc: dict[str, Any], members: list[dict[str, Any]], dt_s: float) -> list[dict[str, Any]]:
    """One candidate plan's controls re-simulated on every member (a Dask task). ``members`` are
    ``{"mission", "data_dir", "mission_dir"}``."""
    t0, T, pc = control_sequence(doc, dt_s)
    target = planned_end_xy(doc)
    return [evaluate_controls(mb["mission"], pc, t0, T, target, data_dir=mb["data_dir"],
                              mission_dir=mb["mission_dir"], dt_s=dt_s) for mb in members]


def _stats(rows: list[dict[str, Any]]) -> dict[str, float]:
    e = np.array([r["energy_J"] for r in rows])
    g = np.array([r["goal_error_m"] for r in rows])
    return {"expected_energy_J": float(e.mean()), "worst_energy_J": float(e.max()), "best_energy_J": float(e.min()),
            "energy_spread_J": float(e.max() - e.min()), "energy_std_J": float(e.std()),
            "worst_goal_error_m": float(g.max()), "mean_goal_error_m": float(g.mean())}


def robust_plan(client: Any, tasks: list[PlanTask], store: BatchStore, extra: dict[str, Any],
                progress: Progress | None = None) -> dict[str, Any]:
    """Evaluate every successful member plan on every member (one Dask task per candidate) and
    choose the robust plan by the ensemble's criterion. Returns the ensemble summary."""
    from distributed import as_completed

    dt = float(extra["control_dt_s"])
    criterion = str(extra["criterion"])
    members = [{"mission": t.mission, "data_dir": t.data_dir, "mission_dir": t.mission_dir} for t in tasks]
    docs = {k: store.plan(t.key) for k, t in enumerate(tasks)}
    cands = [k for k, d in docs.items() if d is not None and d.get("success") and d.get("trajectory")]
    member_rows = [{"member": k, "label": t.label, "current": t.mission.get("current"),
                    "plan_status": (docs[k] or {}).get("status"),
                    "plan_energy_J": ((docs[k] or {}).get("energy_J") or {}).get("total")} for k, t in enumerate(tasks)]
    if not cands:
        return {"members": member_rows, "candidates": [], "robust": None, "criterion": criterion,
                "control_dt_s": dt, "note": "no member plan succeeded: no candidate control sequence"}
    futs = {client.submit(evaluate_candidate, docs[k], members, dt, pure=False): k for k in cands}
    evals: dict[int, list[dict[str, Any]]] = {}
    for n, fut in enumerate(as_completed(list(futs)), start=1):
        evals[futs[fut]] = fut.result()
        if progress:
            progress("robust evaluation", n, len(cands))
    candidates = []
    for k in cands:
        candidates.append({"candidate_member": k, **_stats(evals[k]),
                           "own_member_energy_J": evals[k][k]["energy_J"],
                           "own_member_goal_error_m": evals[k][k]["goal_error_m"]})
    best = min(candidates, key=lambda c: (c[criterion], c["expected_energy_J"]))
    kb = best["candidate_member"]
    for k, row in enumerate(member_rows):
        row["robust_energy_J"] = evals[kb][k]["energy_J"]
        row["robust_goal_error_m"] = evals[kb][k]["goal_error_m"]
        row["robust_end_xy_m"] = evals[kb][k]["end_xy_m"]
    tracks = [{"member": k, "x_m": r["track_x_m"], "y_m": r["track_y_m"]} for k, r in enumerate(evals[kb])]
    own = {k: {"x_m": docs[k]["trajectory"]["states"]["x_m"], "y_m": docs[k]["trajectory"]["states"]["y_m"]}
           for k in cands}
    return {"criterion": criterion, "control_dt_s": dt, "members": member_rows, "candidates": candidates,
            "robust": {"candidate_member": kb, "plan_key": tasks[kb].key, **{c: best[c] for c in best
                                                                              if c != "candidate_member"}},
            "robust_tracks": tracks, "member_plan_tracks": own, "simulations": len(cands) * len(tasks),
            "method": f"the member plan with the least {CRITERIA[criterion]} when its controls are re-simulated "
                      "on every member"}


def ensemble_markdown(summary: dict[str, Any]) -> str:
    """The ensemble's tables: per member (own plan, robust controls), and per candidate."""
    rb = summary.get("robust")
    lines = ["| member | own plan status | own plan energy (J) | robust energy (J) | robust goal error (m) |",
             "|---:|---|---:|---:|---:|"]
    for r in summary["members"]:
        lines.append(f"| {r['member']} | {r['plan_status']} | {_num(r['plan_energy_J'])} | "
                     f"{_num(r.get('robust_energy_J'))} | {_num(r.get('robust_goal_error_m'), 3)} |")
    lines += ["", "| candidate (member plan) | expected energy (J) | worst energy (J) | spread (J) | std (J) | "
              "worst goal error (m) | mean goal error (m) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for c in summary["candidates"]:
        mark = " **robust**" if rb and c["candidate_member"] == rb["candidate_member"] else ""
        lines.append(f"| {c['candidate_member']}{mark} | {_num(c['expected_energy_J'])} | {_num(c['worst_energy_J'])} "
                     f"| {_num(c['energy_spread_J'])} | {_num(c['energy_std_J'])} | "
                     f"{_num(c['worst_goal_error_m'], 3)} | {_num(c['mean_goal_error_m'], 3)} |")
    if rb:
        lines += ["", f"Robust plan: member {rb['candidate_member']}'s controls ({summary['method']}; controls held "
                      f"over {summary['control_dt_s']:g} s): expected energy {rb['expected_energy_J']:.1f} J, "
                      f"worst-case goal error {rb['worst_goal_error_m']:.3f} m, energy spread "
                      f"{rb['energy_spread_J']:.1f} J (std {rb['energy_std_J']:.1f} J)."]
    return "\n".join(lines) + "\n"


def _num(v: Any, digits: int = 1) -> str:
    return "-" if v is None else f"{float(v):.{digits}f}"


def run_ensemble(client: Any, tasks: list[PlanTask], store: BatchStore, batch_id: str, extra: dict[str, Any], *,
                 progress: Progress | None = None, on_result: Any = None) -> tuple[RunReport, dict[str, Any]]:
    """Plan every member, then the robust plan; (the plans' run report, the ensemble summary)."""
    report = run_tasks(client, tasks, store, batch_id, progress=progress, on_result=on_result)
    return report, robust_plan(client, tasks, store, extra, progress)
