"""What the optimum saves: the energy-optimal plan against today's planners, on one footing.

:func:`compare_plans` plans one OCP four ways and re-simulates every plan's controls through the
same model and current (CVODES; a collocation plan by its verification, the point vehicle's
kinematic baselines by :func:`optimizer.baselines.crabbed.resimulate_controls`):

- ``crabbed_constant_speed`` (a): the waypoint behaviour at the best constant speed through the
  water, heading crabbed against the current (:mod:`optimizer.baselines.crabbed`);
- ``ruckig_legs`` (b): a ruckig-shaped leg along the straight line (:mod:`optimizer.baselines.shaped`);
- ``time_optimal`` (c): the planner's least-time plan within the mission's longest duration,
  with the small effort term :data:`TIME_OPTIMAL_EFFORT_WEIGHT` the planner's own ladder uses (a
  pure minimum-time problem is bang-bang with singular arcs: ABE's ended at the iteration limit in
  the jet and the eddy; regularised, the 50 % jet converges in 1,208 iterations to 396.0 s against
  the unconverged 395.6 s); its energy is what it spends until it arrives, and the regularisation
  can only lower it, so the saving against (c) is, if anything, understated;
- ``optimum``: the planner's energy-optimal plan. A local optimiser can land in a worse local
  optimum than a baseline's path; so the energy plan is also solved from every baseline that
  spent less (its trajectory as the initial guess) and the best verified plan is the optimum
  (``seeded_from`` says which). Its status is the planner's: ``optimal`` only when verified.

Saving against a baseline: 1 - E_optimum / E_baseline (both re-simulated), only where both
reached the goal. Where it is below :data:`SMALL_SAVING`, :func:`why_small` says why: the hotel
load's share of the optimum's energy (no path or speed choice reduces it) or a weak current
gradient along the line (there the straight line at constant speed is near-optimal).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from optimizer.baselines.crabbed import (
    BaselineOutcome,
    crabbed_baseline,
    line_geometry,
    outcome_from_plan,
    time_window,
    top_speed_m_s,
)
from optimizer.baselines.shaped import ruckig_baseline
from optimizer.problem import OCP, Objective, Timing

SMALL_SAVING = 0.05
"""Savings below 5 % are explained (hotel share, weak gradient)."""
CANDIDATE_ITERATIONS = 1500
"""IPOPT iterations of one candidate of a baseline's 1-D search, over all its attempts."""
BASELINES: tuple[str, ...] = ("crabbed_constant_speed", "ruckig_legs", "time_optimal")
TIME_OPTIMAL_EFFORT_WEIGHT = 1e-3
"""Effort weight beside the unit time weight of baseline (c) (as optimizer/planner.py's ladder)."""


@dataclass
class Comparison:
    """The optimum and the baselines of one OCP (plain data apart from the plan objects)."""

    optimum: BaselineOutcome
    baselines: list[BaselineOutcome]
    top_speed_m_s: float
    distance_m: float
    current_variation_m_s: float
    """Largest departure of the current from its mean along the line over the optimum's flight (m/s)."""
    notes: list[str] = field(default_factory=list)

    def savings(self) -> dict[str, float | None]:
        """1 - E_optimum / E_baseline per baseline (None where either did not reach the goal)."""
        out: dict[str, float | None] = {}
        for b in self.baselines:
            ok = self.optimum.ok and b.ok and b.energy_J
            out[b.name] = (1.0 - float(self.optimum.energy_J) / float(b.energy_J)) if ok else None  # type: ignore[arg-type]
        return out

    def rows(self) -> list[dict[str, Any]]:
        """The table: one row per plan (optimum first) with energy, saving and why it is small."""
        sav = self.savings()
        rows = [{**_row(self.optimum), "saving_rel": None, "why_small": None}]
        for b in self.baselines:
            s = sav[b.name]
            rows.append({**_row(b), "saving_rel": s,
                         "why_small": why_small(self, s) if s is not None and s < SMALL_SAVING else None})
        return rows


def _row(o: BaselineOutcome) -> dict[str, Any]:
    d = o.as_dict()
    return {k: d[k] for k in ("name", "status", "energy_J", "duration_s", "departure_s", "closest_approach_m",
                              "speed_m_s", "hotel_J", "note")}


def why_small(c: Comparison, saving: float) -> str:
    """Why the optimum saves little against a baseline: the hotel load's share of the optimum's
    energy, and how much the current varies along the line relative to the vehicle's top speed."""
    parts = []
    o = c.optimum
    if o.hotel_J is not None and o.energy_J:
        share = float(o.hotel_J) / float(o.energy_J)
        if share >= 0.4:
            parts.append(f"hotel load is {100 * share:.0f} % of the optimum's energy (no path or speed choice "
                         "reduces it)")
    rel = c.current_variation_m_s / c.top_speed_m_s if c.top_speed_m_s > 0 else 0.0
    if rel < 0.15:
        parts.append(f"weak gradient: the current varies by {c.current_variation_m_s:.3g} m/s ({100 * rel:.0f} % "
                     "of the top speed) along the line, where the straight line is near-optimal")
    if not parts:
        parts.append("the baseline's speed and path are close to the optimum's in this field")
    return "; ".join(parts)


def _variation(ocp: OCP, duration_s: float) -> float:
    if ocp.current is None:
        return 0.0
    p0, p1, _ = line_geometry(ocp)
    s = np.linspace(0.0, 1.0, 41)
    ts = ocp.t0_s + np.linspace(0.0, duration_s, 21)
    pts = p0[:, None] + (p1 - p0)[:, None] * s[None, :]
    v = np.concatenate([ocp.current.velocity(pts, t) for t in ts], axis=1)
    return float(np.max(np.hypot(*(v - v.mean(axis=1, keepdims=True)))))


def time_optimal_ocp(ocp: OCP) -> OCP:
    """The least-time version of ``ocp`` (with the small effort term of :data:`TIME_OPTIMAL_EFFORT_WEIGHT`),
    free duration up to the mission's longest."""
    T_max, fixed = time_window(ocp)
    lo = ocp.timing.min_s if ocp.timing.free else max(1e-3 * T_max, 1.0)
    return replace(ocp, objective=Objective(time_weight=1.0, effort_weight=TIME_OPTIMAL_EFFORT_WEIGHT),
                   timing=Timing(duration_s=0.5 * T_max if fixed else ocp.timing.guess_s(), free=True,
                                 min_s=lo, max_s=T_max)).validate()


def energy_ocp(ocp: OCP) -> OCP:
    """``ocp`` with the energy objective (the comparison is in energy whatever the mission minimises)."""
    return replace(ocp, objective=Objective.energy()).validate()


def compare_plans(planner: Any, ocp: OCP, options: Any, *, ruckig: tuple[float, float] | None = None,
                  quick: bool = False) -> Comparison:
    """Plan ``ocp`` as the optimum and the three baselines and re-simulate each (module docstring).

    ``quick`` shortens the dynamic vehicles' 1-D searches (3 grid points, 2 refinements). A
    candidate of a baseline's search is planned with at most :data:`CANDIDATE_ITERATIONS` IPOPT
    iterations (a candidate that needs more does not count; the search moves on)."""
    grid, refine = (3, 2) if quick else (5, 4)
    cand = replace(options, iteration_budget=min(options.iteration_budget, CANDIDATE_ITERATIONS))
    L = line_geometry(ocp)[2]
    v_top = top_speed_m_s(planner, ocp)
    e_ocp = energy_ocp(ocp)
    res = planner.plan(e_ocp, options)
    opt = outcome_from_plan("optimum", res, e_ocp)
    a = crabbed_baseline(planner, ocp, cand, grid=grid, refine=refine)
    b = ruckig_baseline(planner, ocp, cand, limits=ruckig, grid=grid, refine=refine)
    t_ocp = time_optimal_ocp(ocp)
    c = outcome_from_plan("time_optimal", planner.plan(t_ocp, options), t_ocp)
    notes: list[str] = []
    for base in (a, b, c):
        if not (base.ok and base.guess is not None):
            continue
        if opt.ok and float(base.energy_J) >= float(opt.energy_J):  # type: ignore[arg-type]
            continue
        seeded = outcome_from_plan("optimum", planner.plan(e_ocp, options, guess=base.guess), e_ocp)
        if seeded.ok and (not opt.ok or float(seeded.energy_J) < float(opt.energy_J)):  # type: ignore[arg-type]
            notes.append(f"the optimum was re-solved from the {base.name} plan's path (the default start found a "
                         f"worse local optimum{'' if opt.ok else ' or none'})")
            seeded.note = f"seeded from {base.name}"
            opt = seeded
    var = _variation(ocp, opt.duration_s if opt.duration_s else time_window(ocp)[0])
    return Comparison(optimum=opt, baselines=[a, b, c], top_speed_m_s=v_top, distance_m=L,
                      current_variation_m_s=var, notes=notes)
