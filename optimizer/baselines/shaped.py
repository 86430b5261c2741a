"""Baseline (b): ruckig-shaped legs along the straight line, flown through the vehicle model.

The planner of today's second kind shapes the leg's along-track motion with ruckig (jerk- and
acceleration-limited, rest to rest over ground: :func:`optimizer.shaping.legs.shape_leg`, the
same profiles the library savings benchmark and the collocation guesses use) and the vehicle
flies it on the straight line, crabbing: its velocity through the water is
w(t) = s'(t) e - c(p(t), t), e the line's direction, p(t) = p0 + s(t) e (x east, y north, m).
The leg's duration: the mission's, when fixed; otherwise the least-energy duration among
those the vehicle can fly (|w| within its top speed) by the deadline - a 1-D search.

Flown like baseline (a) (:mod:`optimizer.baselines.crabbed`): the point vehicle's controls are
w(t) itself, re-simulated by CVODES; a vehicle with dynamics tracks the surge-speed reference
|w(t)| by collocation inside the line's corridor and the plan's verification re-simulates it.

Ruckig limits by vehicle (:data:`RUCKIG_LIMITS`): those of the library savings benchmark
(benchmarks/bench_library_savings.py) and the survey's ruckig legs; the point vehicle takes
Explorer100's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from models.errors import ModelInputError
from optimizer.baselines.crabbed import (
    BaselineOutcome,
    corridor_half_width_m,
    fly_reference,
    line_geometry,
    outcome_from_plan,
    point_controls,
    resimulate_controls,
    search_1d,
    time_window,
    top_speed_m_s,
)
from optimizer.problem import OCP, Timing
from optimizer.shaping.legs import LegProfile, shape_leg

RUCKIG_LIMITS: dict[str, tuple[float, float]] = {
    "muv": (0.02, 0.01),
    "abe": (0.04, 0.02),
    "explorer100": (0.05, 0.02),
    "point": (0.05, 0.02),
}
"""(a_max m/s^2, j_max m/s^3) of the ruckig legs per vehicle id."""


def ruckig_limits(model_id: str) -> tuple[float, float]:
    """The ruckig legs' acceleration and jerk limits for a vehicle (see :data:`RUCKIG_LIMITS`), by its
    catalogue id or a model id built from it (``abe_planar_M316`` is ABE's)."""
    for key, lim in RUCKIG_LIMITS.items():
        if model_id == key or model_id.startswith(f"{key}_"):
            return lim
    raise ModelInputError("vehicle.id", model_id, f"has no ruckig leg limits; known: {sorted(RUCKIG_LIMITS)}")


def _profile(L: float, T: float, a_max: float, j_max: float) -> LegProfile:
    return shape_leg(L, v_max_m_s=2.0 * L / T, a_max_m_s2=a_max, j_max_m_s3=j_max, duration_s=T, n=2001)


def shaped_water_velocity(ocp: OCP, prof: LegProfile) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(absolute t_s, positions (N, 2), water velocity (N, 2)) of flying ``prof`` on the line."""
    p0, p1, L = line_geometry(ocp)
    e = (p1 - p0) / L
    t = prof.t_s + ocp.t0_s
    xy = p0[None, :] + prof.s_m[:, None] * e[None, :]
    c = ocp.current.velocity(xy.T, t).T if ocp.current is not None else np.zeros_like(xy)
    return t, xy, prof.v_m_s[:, None] * e[None, :] - c


def ruckig_baseline(planner: Any, ocp: OCP, options: Any, *, limits: tuple[float, float] | None = None,
                    grid: int = 5, refine: int = 4, point_grid: int = 9, point_refine: int = 12) -> BaselineOutcome:
    """Baseline (b): the ruckig leg along the line at the mission's (or the best) duration."""
    _p0, _p1, L = line_geometry(ocp)
    T_max, fixed = time_window(ocp)
    v_top = top_speed_m_s(planner, ocp)
    a_max, j_max = limits if limits is not None else ruckig_limits(ocp.model.id)
    point = ocp.model.surge_index is None
    try:
        T_fast = shape_leg(L, v_max_m_s=v_top, a_max_m_s2=a_max, j_max_m_s3=j_max).duration_s
    except ModelInputError as exc:
        return BaselineOutcome("ruckig_legs", "unreachable", note=f"ruckig refused the leg: {exc.expected}")
    if T_fast > T_max * (1 + 1e-9):
        return BaselineOutcome("ruckig_legs", "unreachable", departure_s=ocp.t0_s,
                               note=f"the fastest ruckig leg at {v_top:.3g} m/s takes {T_fast:.1f} s, longer than "
                                    f"{T_max:g} s")
    evaluations: list[dict[str, Any]] = []
    m = ocp.model

    def needed(T: float) -> tuple[LegProfile, np.ndarray, np.ndarray, np.ndarray, float]:
        prof = _profile(L, T, a_max, j_max)
        t, xy, w = shaped_water_velocity(ocp, prof)
        return prof, t, xy, w, float(np.max(np.hypot(w[:, 0], w[:, 1])))

    if point:
        def energy(T: float) -> float:
            _prof, t, xy, w, peak = needed(T)
            if peak > v_top * (1 + 1e-9):
                evaluations.append({"duration_s": T, "status": "unreachable", "peak_water_speed_m_s": peak})
                return math.inf
            c = ocp.current.velocity(xy.T, t) if ocp.current is not None else np.zeros((2, len(t)))
            u = point_controls(m, w)
            pw = np.asarray(m.power.map(len(t))(xy.T, np.asarray(u).T, c))[0]
            e = float(np.trapezoid(pw, t))
            evaluations.append({"duration_s": T, "status": "reached", "energy_J": e})
            return e

        best_T = T_max if fixed else search_1d(energy, T_fast, T_max, grid=point_grid, refine=point_refine,
                                               xatol=1e-5 * T_max)[0]
        if best_T is None or (fixed and not np.isfinite(energy(T_max))):
            return BaselineOutcome("ruckig_legs", "unreachable", evaluations=evaluations, departure_s=ocp.t0_s,
                                   note="no leg duration keeps the needed speed through the water within the "
                                        f"top speed {v_top:.3g} m/s")
        _prof, t, xy, w, _ = needed(best_T)
        u = point_controls(m, w)
        rs = resimulate_controls(ocp, t, np.asarray(u))
        from optimizer.guess import Guess
        return BaselineOutcome(
            "ruckig_legs", "reached" if rs.goal_miss_m <= 0.05 else "inaccurate", energy_J=rs.energy_J,
            duration_s=best_T, departure_s=ocp.t0_s, closest_approach_m=rs.goal_miss_m,
            hotel_J=rs.energy_terms_J.get("hotel"), path_t_s=rs.t_s, path_xy_m=rs.xy_m, evaluations=evaluations,
            guess=Guess(t - t[0], xy, np.asarray(u), best_T),
            note=f"ruckig a_max {a_max:g} m/s^2, j_max {j_max:g} m/s^3; re-simulated goal miss {rs.goal_miss_m:.3g} m")

    hw = corridor_half_width_m(L)
    plans: dict[float, Any] = {}

    def flown_energy(T: float) -> float:
        _prof, t, _xy, w, peak = needed(T)
        if peak > v_top:
            evaluations.append({"duration_s": T, "status": "unreachable", "peak_water_speed_m_s": peak})
            return math.inf
        idx = np.unique(np.linspace(0, len(t) - 1, 161).astype(int))
        speed = np.hypot(w[idx, 0], w[idx, 1])
        ref = tuple((float(t[i] - t[0]), float(v)) for i, v in zip(idx, speed, strict=True))
        res = fly_reference(planner, ocp, options, ref, Timing(duration_s=T), hw)
        plans[T] = res
        ver = res.verification or {}
        ok = res.success and bool(ver.get("passed"))
        e = float(ver["resim_energy_J"]) if ok else math.inf
        evaluations.append({"duration_s": T, "status": res.status if ok or not res.success else "inaccurate",
                            "energy_J": e if ok else None})
        return e

    if fixed:
        best: float | None = T_max if np.isfinite(flown_energy(T_max)) else None
    else:
        best = search_1d(flown_energy, T_fast, T_max, grid=grid, refine=refine, xatol=1e-3 * T_max)[0]
    if best is None:
        last = next((plans[T] for T in reversed(list(plans))), None)
        peaks = [e["peak_water_speed_m_s"] for e in evaluations if "peak_water_speed_m_s" in e]
        why = (f"; the leg needs at least {min(peaks):.3g} m/s through the water, above the top speed "
               f"{v_top:.3g} m/s" if peaks and last is None else "")
        return BaselineOutcome("ruckig_legs", "unreachable" if last is None else last.status,
                               evaluations=evaluations, departure_s=ocp.t0_s,
                               note="no leg duration was flown to the goal and verified" + why)
    out = outcome_from_plan("ruckig_legs", plans[best], ocp, evaluations=evaluations)
    out.note = (f"ruckig a_max {a_max:g} m/s^2, j_max {j_max:g} m/s^3; flown by collocation tracking the needed "
                f"speed through the water in a corridor of +-{hw:.3g} m")
    return out
