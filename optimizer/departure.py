"""Free departure time: the best time to leave within a window, as an outer search over ``t0_s``.

A current that changes in time (a tide reverses every 6.2 h) makes the departure time a
decision: the same transit can cost several times more against the ebb than with the flood.
The OCP's start time ``t0_s`` is an NLP parameter (the current is read at t0_s + t), so the
search is outside the OCP, over complete plans:

1. a coarse grid of ``grid`` departures spanning the window [t_lo, t_hi] (s on the current's
   clock, the mission's t = 0), each a full plan - reachability check, collocation, mesh
   refinement, verification - warm-started from the nearest departure already planned;
2. a bounded 1-D refinement (scipy's bounded Brent, at most ``refine`` more plans) on the grid
   interval either side of the best grid departure.

A departure counts only if its plan is verified (``optimal`` or ``acceptable``); the score is
the plan's objective (the mission's own: energy, effort, time or weighted). The search is
local: with ``grid`` points a window holds at most ``grid - 1`` separate basins that can be
told apart, so a window spanning many tidal cycles needs a finer grid. The result keeps the plan
at the window's start, so the saving of a free departure against leaving at once is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from models.errors import ModelInputError
from optimizer.planner import Planner, PlanOptions
from optimizer.problem import OCP
from optimizer.result import PlanResult


@dataclass
class DepartureSearch:
    """The best departure and every departure planned (times in s on the current's clock)."""

    window_s: tuple[float, float]
    best_t0_s: float | None
    result: PlanResult
    """The plan at the best departure (or, when no departure was verified, the window start's plan)."""
    ocp: OCP
    """The OCP at the best departure (``t0_s`` set)."""
    at_window_start: PlanResult
    evaluations: list[dict[str, Any]] = field(default_factory=list)

    @property
    def saving_rel(self) -> float | None:
        """1 - objective(best) / objective(window start), when both are verified plans."""
        a, b = self.at_window_start, self.result
        if not (_verified(a) and _verified(b)) or not a.objective:
            return None
        return 1.0 - float(b.objective) / float(a.objective)

    def energy_J(self, res: PlanResult) -> float | None:
        """The re-simulated energy of a verified plan (J)."""
        return float(res.verification["resim_energy_J"]) if _verified(res) else None  # type: ignore[index]

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON data: the window, the best departure, the saving, every evaluation."""
        e0, e1 = self.energy_J(self.at_window_start), self.energy_J(self.result)
        return {
            "window_s": [float(self.window_s[0]), float(self.window_s[1])],
            "best_departure_s": self.best_t0_s,
            "objective_at_window_start": _num(self.at_window_start.objective) if _verified(self.at_window_start)
            else None,
            "objective_at_best": _num(self.result.objective) if _verified(self.result) else None,
            "energy_at_window_start_J": e0, "energy_at_best_J": e1,
            "status_at_window_start": self.at_window_start.status,
            "saving_rel": self.saving_rel,
            "energy_saving_rel": (1.0 - e1 / e0) if (e0 and e1 is not None) else None,
            "evaluations": self.evaluations,
            "method": "coarse grid over the window, then bounded Brent on the best grid interval; each "
                      "departure a full verified plan, warm-started from the nearest planned departure",
        }


def _num(v: Any) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _verified(res: PlanResult) -> bool:
    return bool(res.success and res.verification is not None and res.verification.get("passed"))


def check_window(window_s: Any) -> tuple[float, float]:
    """A departure window (t_lo, t_hi) of finite times with t_lo <= t_hi, else ModelInputError."""
    try:
        lo, hi = (float(v) for v in window_s)
    except (TypeError, ValueError):
        raise ModelInputError("timing.departure_window_s", window_s, "must be a pair [t_lo, t_hi] of times in s") \
            from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
        raise ModelInputError("timing.departure_window_s", [lo, hi], "must be finite with t_lo <= t_hi")
    return lo, hi


def plan_departure(planner: Planner, ocp: OCP, window_s: tuple[float, float], options: PlanOptions | None = None,
                   *, grid: int = 7, refine: int = 8, guess: Any = None) -> DepartureSearch:
    """Plan ``ocp`` at the best departure within ``window_s`` (module docstring). ``ocp.t0_s`` is
    ignored; ``guess`` seeds the first (window start) plan."""
    lo, hi = check_window(window_s)
    if not isinstance(grid, int) or grid < 1:
        raise ModelInputError("departure.grid", grid, "must be an integer >= 1")
    opts = options or PlanOptions()
    plans: dict[float, PlanResult] = {}
    evaluations: list[dict[str, Any]] = []

    def plan_at(t0: float) -> PlanResult:
        t0 = float(t0)
        if t0 in plans:
            return plans[t0]
        done = [t for t, r in plans.items() if _verified(r)]
        warm = plans[min(done, key=lambda t: abs(t - t0))] if done else None
        res = planner.plan(replace(ocp, t0_s=t0), opts, guess=guess if warm is None else None, warm=warm)
        plans[t0] = res
        evaluations.append({"departure_s": t0, "status": res.status,
                            "objective": _num(res.objective) if _verified(res) else None,
                            "energy_J": float(res.verification["resim_energy_J"]) if _verified(res) else None,
                            "warm_started": warm is not None})
        return res

    def score(t0: float) -> float:
        r = plan_at(t0)
        return float(r.objective) if _verified(r) else math.inf

    ts = np.linspace(lo, hi, grid) if grid > 1 and hi > lo else np.array([lo])
    vals = np.array([score(t) for t in ts])
    start = plans[float(lo)]
    if not np.any(np.isfinite(vals)):
        return DepartureSearch((lo, hi), None, start, replace(ocp, t0_s=lo), start, evaluations)
    i = int(np.argmin(vals))
    if refine > 0 and len(ts) > 1:
        a, b = float(ts[max(i - 1, 0)]), float(ts[min(i + 1, len(ts) - 1)])
        finite = vals[np.isfinite(vals)]
        big = float(np.max(np.abs(finite))) * 10.0 + 1.0
        minimize_scalar(lambda t: score(t) if np.isfinite(score(t)) else big, bounds=(a, b), method="bounded",
                        options={"maxiter": refine, "xatol": max(1e-3 * (hi - lo) / max(grid - 1, 1), 1e-6)})
    best_t = min((t for t, r in plans.items() if _verified(r)), key=lambda t: float(plans[t].objective))
    return DepartureSearch((lo, hi), best_t, plans[best_t], replace(ocp, t0_s=best_t), start, evaluations)
