"""Fleets: K vehicles and a set of survey cells; cells assigned by a cost matrix, routes planned in parallel.

Spec (``kind: fleet``)::

    vehicles:
      - {name: muv-a, vehicle: {id: muv}, start: {x_m: 0, y_m: 0, heading_deg: 0}, capacity: 3}
    cells: [{x_m: 20, y_m: 0}, {x_m: 20, y_m: 20, name: c2}, ...]   # cell centres / waypoints (m)
    cruise_speed_m_s: 0.2          # the speed of the cost estimate and of each route's timing
    return_to_start: true          # each route ends back at its vehicle's start (at rest)
    mission: {planner: {intervals: 60}, current: {...}}   # optional fields of every route mission
    settings: {objective: energy}

**Assignment (documented method).** The cost of giving cell j to vehicle k is a cheap estimate
of the energy of an out-and-back trip from k's start to j at the cruise speed:
``C[k, j] = P_k(v) * 2 d_kj / v``, with ``P_k(v)`` the vehicle's electrical power (all terms:
propulsion, actuators, hotel) in steady straight motion at ``v`` through still water (from
the planner's steady-state table of that vehicle and its parameters). The out-and-back sum
bounds the energy of a closed tour through a vehicle's cells from above (triangle
inequality), and it is additive over cells, so the assignment is a linear assignment: every
vehicle's column is replicated ``capacity`` times and scipy's ``linear_sum_assignment``
(Jonker-Volgenant, exact) assigns each cell one slot at least total cost. Each vehicle then
visits its cells in the order of the shortest tour from its start (exact over all orders up
to 8 cells, else nearest neighbour improved by 2-opt), and its route is one mission
(geometry ``route``, fixed duration = tour length / cruise speed) planned with the others in
parallel on Dask. Fleet total energy = the sum of the planned routes' energies; makespan =
the longest route's duration.
"""

from __future__ import annotations

import copy
import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from api.service.batch import Progress, RunReport, run_tasks
from api.service.batch_spec import PlanTask, make_task, parse_settings
from api.service.batch_store import BatchStore
from api.service.planning import validate_mission
from missions.build import build_ocp
from models.errors import ModelInputError
from optimizer.planner import Planner

FLEET_KEYS = {"kind", "name", "settings", "vehicles", "cells", "cruise_speed_m_s", "return_to_start", "mission"}
VEHICLE_KEYS = {"name", "vehicle", "start", "capacity"}
MAX_VEHICLES, MAX_CELLS = 100, 2000
EXACT_TOUR_CELLS = 8


def cruise_power_W(vehicle: dict[str, Any], speed_m_s: float, where: str) -> float:
    """Electrical power (W, all terms) of ``vehicle`` in steady straight motion at ``speed_m_s`` through
    still water, interpolated in the planner's steady-state table (8 speeds up to the top speed)."""
    probe = {"schema_version": "1", "name": "cruise-probe", "vehicle": vehicle,
             "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
             "timing": {"mode": "fixed", "duration_s": 100.0}, "objective": {"kind": "energy"},
             "geometry": {"type": "transit", "goal": {"x_m": 10.0, "y_m": 0.0, "heading_deg": 0.0}}}
    try:
        mission = validate_mission(probe)
    except ModelInputError as exc:
        raise ModelInputError(f"{where}.vehicle.{exc.field}", exc.value, exc.expected) from None
    ocp = build_ocp(mission, data_dir=Path.cwd()).ocp
    model = ocp.model
    planner = Planner()
    table = planner.steady_table(ocp)
    vmax = planner.top_speed(ocp)
    if table is None or vmax is None:
        raise ModelInputError(f"{where}.vehicle.id", vehicle.get("id"), "has no surge speed to cruise at")
    if not 0 < speed_m_s < 0.999 * vmax:
        raise ModelInputError("cruise_speed_m_s", speed_m_s, f"must be > 0 and below {where}'s top speed "
                              f"{0.999 * vmax:.3f} m/s")
    xs, us = table
    speeds = xs[:, model.surge_index]
    x = np.array([np.interp(speed_m_s, speeds, xs[:, i]) for i in range(model.nx)])
    u = np.array([np.interp(speed_m_s, speeds, us[:, i]) for i in range(model.nu)])
    return float(np.asarray(model.power(x, u, np.zeros(2))).ravel()[0])


def assign_cells(cost: np.ndarray, capacity: list[int]) -> list[int]:
    """The vehicle of every cell minimising the total cost, each vehicle k taking at most capacity[k]
    cells: linear assignment on the cost matrix with vehicle k's column replicated capacity[k] times."""
    from scipy.optimize import linear_sum_assignment

    cost = np.asarray(cost, dtype=float)
    K, M = cost.shape
    if sum(capacity) < M:
        raise ModelInputError("vehicles.capacity", sum(capacity), f"must add up to at least the {M} cells")
    slots = [k for k in range(K) for _ in range(min(capacity[k], M))]
    rows, cols = linear_sum_assignment(cost[slots, :].T)  # cells x slots
    out = [-1] * M
    for j, s in zip(rows, cols, strict=True):
        out[int(j)] = slots[int(s)]
    return out


def _tour_length(start: tuple[float, float], pts: list[tuple[float, float]], back: bool) -> float:
    path = [start, *pts, *([start] if back else [])]
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(path)))


def order_cells(start: tuple[float, float], pts: list[tuple[float, float]], back: bool) -> list[int]:
    """The visiting order of ``pts`` from ``start`` with the shortest path (closed if ``back``): exact up
    to EXACT_TOUR_CELLS points, else nearest neighbour then 2-opt."""
    n = len(pts)
    if n <= EXACT_TOUR_CELLS:
        best = min(itertools.permutations(range(n)), key=lambda p: _tour_length(start, [pts[i] for i in p], back))
        return list(best)
    left, order, here = set(range(n)), [], start
    while left:
        j = min(left, key=lambda i: math.dist(here, pts[i]))
        order.append(j)
        left.discard(j)
        here = pts[j]
    improved = True
    while improved:
        improved = False
        for a in range(n - 1):
            for b in range(a + 1, n):
                cand = order[:a] + order[a:b + 1][::-1] + order[b + 1:]
                if _tour_length(start, [pts[i] for i in cand], back) < \
                        _tour_length(start, [pts[i] for i in order], back) - 1e-9:
                    order, improved = cand, True
    return order


def _point(raw: Any, where: str) -> tuple[float, float]:
    if not isinstance(raw, dict):
        raise ModelInputError(where, raw, "must be a mapping with x_m and y_m")
    try:
        x, y = raw["x_m"], raw["y_m"]
    except KeyError as exc:
        raise ModelInputError(f"{where}.{exc.args[0]}", None, "is required (m)") from None
    for name, v in (("x_m", x), ("y_m", y)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ModelInputError(f"{where}.{name}", v, "must be a finite number (m)")
    return float(x), float(y)


def prepare_fleet(spec: dict[str, Any], *, data_dir: Path, limits: Any = None) -> tuple[list[PlanTask], dict]:
    """Cost matrix, assignment and one route task per vehicle with cells; (tasks, the fleet plan)."""
    unknown = sorted(set(spec) - FLEET_KEYS)
    if unknown:
        raise ModelInputError(unknown[0], spec[unknown[0]], f"is not a fleet spec field; known: "
                              f"{', '.join(sorted(FLEET_KEYS))}")
    vehicles, cells = spec.get("vehicles"), spec.get("cells")
    if not isinstance(vehicles, list) or not 1 <= len(vehicles) <= MAX_VEHICLES:
        raise ModelInputError("vehicles", vehicles if not isinstance(vehicles, list) else len(vehicles),
                              f"must be a list of 1 to {MAX_VEHICLES} vehicles")
    if not isinstance(cells, list) or not 1 <= len(cells) <= MAX_CELLS:
        raise ModelInputError("cells", cells if not isinstance(cells, list) else len(cells),
                              f"must be a list of 1 to {MAX_CELLS} cells")
    v = spec.get("cruise_speed_m_s", 0.2)
    if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
        raise ModelInputError("cruise_speed_m_s", v, "must be a number > 0 m/s")
    back = spec.get("return_to_start", True)
    if not isinstance(back, bool):
        raise ModelInputError("return_to_start", back, "must be true or false")
    template = spec.get("mission") or {}
    if not isinstance(template, dict):
        raise ModelInputError("mission", template, "must be a mapping of mission fields for every route")
    for k in ("vehicle", "start", "geometry", "timing"):
        if k in template:
            raise ModelInputError(f"mission.{k}", template[k], "is set per vehicle by the fleet; leave it out")
    settings = parse_settings(spec.get("settings"))
    pts = [_point(c, f"cells[{j}]") for j, c in enumerate(cells)]
    names_c = [str(c.get("name", f"cell{j}")) for j, c in enumerate(cells)]
    fleet: list[dict[str, Any]] = []
    for k, veh in enumerate(vehicles):
        w = f"vehicles[{k}]"
        if not isinstance(veh, dict):
            raise ModelInputError(w, veh, "must be a mapping with name, vehicle, start, capacity")
        bad = sorted(set(veh) - VEHICLE_KEYS)
        if bad:
            raise ModelInputError(f"{w}.{bad[0]}", veh[bad[0]], f"is not a vehicle field; known: "
                                  f"{', '.join(sorted(VEHICLE_KEYS))}")
        cap = veh.get("capacity", len(cells))
        if isinstance(cap, bool) or not isinstance(cap, int) or cap < 0:
            raise ModelInputError(f"{w}.capacity", cap, "must be an integer >= 0 (cells)")
        start = veh.get("start") or {"x_m": 0.0, "y_m": 0.0}
        sxy = _point(start, f"{w}.start")
        vspec = veh.get("vehicle") or {"id": "muv"}
        fleet.append({"name": str(veh.get("name", f"vehicle{k}")), "vehicle": vspec, "start": dict(start),
                      "start_xy": sxy, "capacity": cap, "cruise_power_W": cruise_power_W(vspec, float(v), w)})
    dist = np.array([[math.dist(f["start_xy"], p) for p in pts] for f in fleet])
    cost = np.array([[f["cruise_power_W"] * 2.0 * d / float(v) for d in row] for f, row in zip(fleet, dist,
                                                                                                 strict=True)])
    owner = assign_cells(cost, [f["capacity"] for f in fleet])
    tasks, routes = [], []
    for k, f in enumerate(fleet):
        mine = [j for j in range(len(pts)) if owner[j] == k]
        route: dict[str, Any] = {"vehicle": f["name"], "cells": [], "estimated_energy_J": 0.0}
        if mine:
            order = order_cells(f["start_xy"], [pts[j] for j in mine], back)
            seq = [mine[i] for i in order]
            length = _tour_length(f["start_xy"], [pts[j] for j in seq], back)
            duration = length / float(v)
            wps = [{"x_m": pts[j][0], "y_m": pts[j][1]} for j in seq]
            goal = {"x_m": f["start_xy"][0], "y_m": f["start_xy"][1], "rest": True} if back \
                else {**wps.pop(), "rest": True}
            geometry = {"type": "route", "waypoints": wps, "goal": goal} if wps else {"type": "transit", "goal": goal}
            mission = {"schema_version": "1", "name": f"fleet-{f['name']}", **copy.deepcopy(template),
                       "vehicle": f["vehicle"], "start": f["start"],
                       "timing": {"mode": "fixed", "duration_s": round(duration, 6)},
                       "objective": template.get("objective", {"kind": "energy"}), "geometry": geometry}
            task = make_task(mission, settings, f"vehicles[{k}] ({f['name']})", data_dir=data_dir,
                             axes={"vehicle": f["name"]}, limits=limits)
            tasks.append(task)
            route.update({"cells": [names_c[j] for j in seq], "cell_indices": seq, "length_m": length,
                          "duration_s": duration, "plan_key": task.key,
                          "estimated_energy_J": float(sum(cost[k, j] for j in seq))})
        routes.append(route)
    plan = {"method": "linear assignment (scipy linear_sum_assignment, columns replicated by capacity) on the "
                      "out-and-back cruise-energy estimates; shortest tour per vehicle; routes planned in parallel",
            "cruise_speed_m_s": float(v), "return_to_start": back, "cells": names_c,
            "vehicles": [{k: f[k] for k in ("name", "vehicle", "capacity", "cruise_power_W")} for f in fleet],
            "cost_J": cost.tolist(), "assignment": [fleet[o]["name"] for o in owner],
            "assignment_cost_J": float(sum(cost[owner[j], j] for j in range(len(pts)))), "routes": routes}
    return tasks, plan


def fleet_summary(plan: dict[str, Any], store: BatchStore) -> dict[str, Any]:
    """The fleet plan with every route's planned energy, the fleet's total energy and its makespan."""
    out = copy.deepcopy(plan)
    total, makespan, ok = 0.0, 0.0, True
    for r in out["routes"]:
        if "plan_key" not in r:
            continue
        doc = store.plan(r["plan_key"])
        if doc is None:
            r["status"], ok = "pending", False
            continue
        r["status"] = doc.get("status")
        r["energy_J"] = (doc.get("energy_J") or {}).get("total")
        ok = ok and bool(doc.get("success"))
        total += float(r["energy_J"] or 0.0)
        makespan = max(makespan, float(r["duration_s"]))
    out["fleet_total_energy_J"] = total if ok else None
    out["makespan_s"] = makespan
    out["all_routes_planned"] = ok
    return out


def fleet_markdown(summary: dict[str, Any]) -> str:
    """The fleet's table: per vehicle its cells, route length, duration and energies."""
    lines = ["| vehicle | cells | route (m) | duration (s) | estimated (J) | planned energy (J) | status |",
             "|---|---|---:|---:|---:|---:|---|"]
    for r in summary["routes"]:
        lines.append(f"| {r['vehicle']} | {', '.join(r['cells']) or '-'} | {r.get('length_m', 0.0):.1f} | "
                     f"{r.get('duration_s', 0.0):.1f} | {r['estimated_energy_J']:.1f} | "
                     f"{'-' if r.get('energy_J') is None else format(r['energy_J'], '.1f')} | {r.get('status', '-')} |")
    te = summary.get("fleet_total_energy_J")
    lines += ["", f"Fleet total energy {'-' if te is None else format(te, '.1f')} J; makespan "
                  f"{summary['makespan_s']:.1f} s. Assignment: {summary['method']}."]
    return "\n".join(lines) + "\n"


def run_fleet(client: Any, tasks: list[PlanTask], store: BatchStore, batch_id: str, plan: dict[str, Any], *,
              progress: Progress | None = None, on_result: Any = None) -> tuple[RunReport, dict[str, Any]]:
    """Plan every vehicle's route in parallel; (run report, fleet summary)."""
    report = run_tasks(client, tasks, store, batch_id, progress=progress, on_result=on_result)
    return report, fleet_summary(plan, store)
