"""What the optimum saves, as a service: a transit mission in, the comparison table out.

:func:`compare_mission` plans the mission's energy optimum and today's three baselines
(:mod:`optimizer.baselines.savings`: the crabbed constant-speed waypoint behaviour, ruckig legs
along the line, the time-optimal plan), every plan's controls re-simulated through the same
vehicle model and current, and, when the mission gives ``timing.departure_window_s``, the best
departure in the window against leaving at its start (:mod:`optimizer.departure`). Plain
functions, plain JSON-serialisable results (schema ``tidepath.compare/1``); the CLI
(``tidepath compare``), the HTTP API (``POST /v1/compare``) and benchmarks/bench_savings.py call
it. :func:`compare_table` renders the table as Markdown; :func:`render_compare_png` the plot
(the paths over the current's speed), a pure function of the result.

Frames: the plan's local frame, x east, y north (m); times in s on the current's clock.
"""

from __future__ import annotations

import io
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from api.service.planning import validate_mission
from missions.build import build_ocp
from models.currents import field_from_spec
from models.errors import ModelInputError
from optimizer.baselines.savings import BASELINES, compare_plans, energy_ocp
from optimizer.departure import plan_departure
from optimizer.planner import Planner, PlanOptions
from optimizer.transcription.collocation import CollocationSettings

COMPARE_SCHEMA = "tidepath.compare/1"
FRAME = "local plan frame: x east, y north (m); times in s on the current's clock"
LABELS = {
    "optimum": "optimum (energy)",
    "crabbed_constant_speed": "(a) crabbed, best constant speed",
    "ruckig_legs": "(b) ruckig legs on the line",
    "time_optimal": "(c) time-optimal",
    "optimum_free_departure": "optimum, free departure",
}


def _options(mission: Any) -> PlanOptions:
    cfg = getattr(mission, "planner", None)
    intervals = getattr(cfg, "intervals", None) if cfg is not None else None
    opts = PlanOptions(collocation=CollocationSettings(intervals=intervals or 60))
    tol = getattr(cfg, "tolerance_m", None) if cfg is not None else None
    if tol is not None:
        opts = replace(opts, refinement=replace(opts.refinement, goal_tolerance_m=float(tol)))
    return opts


def compare_mission(data: Any, *, planner: Planner | None = None, data_dir: Path | str | None = None,
                    mission_dir: Path | str | None = None, limits: Any = None, quick: bool = False) -> dict[str, Any]:
    """Compare the optimum of a transit mission with today's baselines (module docstring).

    Invalid input raises ModelInputError (exit 2 / HTTP 422), also a mission that is not a
    transit; a baseline or an optimum that does not reach the goal is a row with its status."""
    t_start = time.perf_counter()
    mission = validate_mission(data, limits)
    if mission.geometry.type != "transit":
        raise ModelInputError("geometry.type", mission.geometry.type,
                              "must be 'transit' for a comparison (the baselines fly one straight line)")
    ddir = Path(data_dir) if data_dir is not None else Path.cwd()
    built = build_ocp(mission, data_dir=ddir, mission_dir=Path(mission_dir) if mission_dir else None)
    opts = _options(mission)
    pl = planner or Planner()
    window = getattr(mission.timing, "departure_window_s", None)
    ocp = built.ocp if window is None else replace(built.ocp, t0_s=float(window[0]))
    comp = compare_plans(pl, ocp, opts, quick=quick)
    rows = comp.rows()
    paths = {o.name: o.as_dict()["path"] for o in [comp.optimum, *comp.baselines]}
    departure = None
    if window is not None:
        search = plan_departure(pl, energy_ocp(built.ocp), window, opts, grid=5 if quick else 7,
                                refine=4 if quick else 8)
        departure = search.as_dict()
        from optimizer.baselines.crabbed import outcome_from_plan

        free = outcome_from_plan("optimum_free_departure", search.result, energy_ocp(search.ocp))
        row = {k: free.as_dict()[k] for k in ("name", "status", "energy_J", "duration_s", "departure_s",
                                               "closest_approach_m", "speed_m_s", "hotel_J", "note")}
        row["saving_rel"] = departure["energy_saving_rel"]
        row["why_small"] = None
        row["note"] = (f"best departure {search.best_t0_s:.0f} s in the window [{window[0]:g}, {window[1]:g}] s; "
                       "saving against the optimum leaving at the window's start") if search.best_t0_s is not None \
            else "no departure in the window gave a verified plan"
        rows.append(row)
        paths[free.name] = free.as_dict()["path"]
    opt = comp.optimum
    return {
        "schema": COMPARE_SCHEMA,
        "mission": mission.name,
        "vehicle": ocp.model.id,
        "frame": FRAME,
        "current": ocp.current.spec() if ocp.current is not None else None,
        "start_m": [float(v) for v in np.asarray(ocp.model.position_of(ocp.start_vector())).ravel()],
        "goal_m": [float(v) for v in np.asarray(ocp.model.position_of(ocp.goal_vector())).ravel()],
        "distance_m": comp.distance_m,
        "top_speed_m_s": comp.top_speed_m_s,
        "current_variation_m_s": comp.current_variation_m_s,
        "departure_s": float(ocp.t0_s),
        "energy_accounting": "every plan's controls re-simulated open-loop by CVODES through the same vehicle "
                             "model and current; energy = the quadrature of the model's electrical power",
        "optimum_status": opt.status,
        "hotel_share": (float(opt.hotel_J) / float(opt.energy_J)) if opt.ok and opt.hotel_J is not None else None,
        "rows": rows,
        "baselines": list(BASELINES),
        "departure": departure,
        "paths": paths,
        "notes": list(comp.notes) + list(built.notes),
        "wall_time_s": time.perf_counter() - t_start,
    }


def _fmt(v: Any, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def compare_table(result: dict[str, Any]) -> str:
    """The comparison as a Markdown table: energy of each plan, saving %, and why it is small."""
    lines = [f"{result['mission']} ({result['vehicle']}): {result['distance_m']:.0f} m, top speed "
             f"{result['top_speed_m_s']:.3g} m/s, current varies by {result['current_variation_m_s']:.3g} m/s "
             "along the line", "",
             "| plan | status | energy J | duration s | saving % | closest approach m | why small / note |",
             "|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        saving = None if r.get("saving_rel") is None else 100.0 * r["saving_rel"]
        why = r.get("why_small") or ""
        if r["status"] not in ("optimal", "acceptable", "reached") and r.get("note"):
            why = r["note"]
        elif r["name"] == "optimum_free_departure":
            why = r.get("note", "")
        lines.append(f"| {LABELS.get(r['name'], r['name'])} | {r['status']} | {_fmt(r.get('energy_J'), '.5g')} | "
                     f"{_fmt(r.get('duration_s'), '.1f')} | {_fmt(saving, '.1f')} | "
                     f"{_fmt(r.get('closest_approach_m'), '.3g')} | {why} |")
    return "\n".join(lines) + "\n"


def render_compare_png(result: dict[str, Any], *, width_in: float = 7.0) -> bytes:
    """The plot of one comparison: every plan's path over the current's speed (colour) and
    direction (arrows) at the optimum's mid-flight time. PNG bytes (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = {k: v for k, v in result["paths"].items() if v}
    pts = [np.column_stack([p["x_m"], p["y_m"]]) for p in paths.values()]
    pts.append(np.array([result["start_m"], result["goal_m"]]))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.15 * max(float(np.max(hi - lo)), 1.0)
    lo, hi = lo - pad, hi + pad
    fig, ax = plt.subplots(figsize=(width_in, width_in * 0.7))
    opt_path = paths.get("optimum")
    t_mid = float(np.mean(opt_path["t_s"])) if opt_path else result["departure_s"]
    if result.get("current") is not None:
        field = field_from_spec(result["current"])
        xs, ys = np.linspace(lo[0], hi[0], 60), np.linspace(lo[1], hi[1], 45)
        X, Y = np.meshgrid(xs, ys)
        v = field.velocity(np.vstack([X.ravel(), Y.ravel()]), t_mid)
        speed = np.hypot(v[0], v[1]).reshape(X.shape)
        im = ax.pcolormesh(X, Y, speed, shading="auto", cmap="Blues")
        fig.colorbar(im, ax=ax, label=f"current speed at t = {t_mid:.0f} s (m/s)")
        q = (slice(None, None, 4), slice(None, None, 4))
        ax.quiver(X[q], Y[q], v[0].reshape(X.shape)[q], v[1].reshape(X.shape)[q], color="0.35", width=0.002)
    styles = {"optimum": ("C3", "-", 2.2), "crabbed_constant_speed": ("C0", "--", 1.5),
              "ruckig_legs": ("C2", "-.", 1.5), "time_optimal": ("C1", ":", 1.8),
              "optimum_free_departure": ("C4", "-", 1.5)}
    energy = {r["name"]: r for r in result["rows"]}
    for name, p in paths.items():
        c, ls, lw = styles.get(name, ("k", "-", 1.0))
        r = energy.get(name, {})
        lab = f"{LABELS.get(name, name)}: {r['energy_J']:.4g} J" if r.get("energy_J") is not None \
            else f"{LABELS.get(name, name)}: {r.get('status', '')}"
        ax.plot(p["x_m"], p["y_m"], color=c, ls=ls, lw=lw, label=lab)
    ax.plot(*result["start_m"], "ko", ms=5)
    ax.plot(*result["goal_m"], "k*", ms=10)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_title(f"{result['mission']}: optimum vs baselines", fontsize=10)
    ax.legend(fontsize=7, loc="best")
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
