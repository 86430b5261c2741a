"""The planner: one OCP in, one PlanResult out, by a chosen method.

A :class:`Planner` owns the built NLPs it has made (keyed by problem structure), so a
second plan of the same structure - new start, goal, current forecast or weights - reuses
the built problem. It holds no global state: each worker process makes its own.

Methods: ``collocation`` (default; with mesh refinement), ``shooting`` (multiple
shooting, RK4), ``sweep`` (the source's forward-backward sweep) and ``bvp`` (the PMP
boundary-value problem by scipy's solve_bvp, seeded from a collocation solve).
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from models.errors import ModelInputError
from optimizer import mesh as meshes
from optimizer.certificate import certify
from optimizer.diagnosis import check_reachability, check_rest_end, explain_failure, max_steady_speed
from optimizer.guess import Guess, phase_duration_guesses, steady_state_fill, straight_line
from optimizer.land import polyline_guess, water_path
from optimizer.problem import OCP, Objective, Timing
from optimizer.result import STATUS_MESSAGES, PlanResult, SolverStats
from optimizer.transcription.collocation import (
    BuiltCollocation,
    CollocationSettings,
    CollocationSolution,
    field_key,
    model_key,
    scales_from,
    solve_collocation,
    structure_key,
)
from optimizer.verification import VerificationReport, VerificationSettings, Verifier

#: How much wider the smoothing continuation smooths the model's |x| and switches.
SMOOTHING_WIDENING = 3.0

#: Largest relative difference of a wider-smoothed plan's energy on the two models for it to be kept.
SMOOTHING_ENERGY_TOLERANCE = 0.005

#: Bound back-off: rounds, the factor on the re-simulated excess, and the largest back-off
#: as a fraction of the state's range (beyond it the plan is reported bound_violated).
BACKOFF_ROUNDS = 3
BACKOFF_FACTOR = 1.5
BACKOFF_MAX_FRACTION = 0.1

Method = Literal["collocation", "shooting", "sweep", "bvp"]
METHODS: tuple[str, ...] = ("collocation", "shooting", "sweep", "bvp")


@dataclass(frozen=True)
class RefinementSettings:
    """Mesh refinement by re-simulation (see optimizer/accuracy.py)."""

    enabled: bool = True
    goal_tolerance_m: float = 0.05
    """Re-simulated final position must land this close to the goal."""
    local_tolerance: float = 5e-3
    """Largest local error per interval, in units of the state scales."""
    max_rounds: int = 4
    split_fraction: float = 0.25
    """Split every interval whose local error exceeds this fraction of the largest."""
    resim_rtol: float = 1e-8
    """CVODES tolerances of the re-simulation (relative and absolute): its own error on the mUV
    transit is 2e-5 m, 2500 times below the goal tolerance."""


@dataclass(frozen=True)
class PlanOptions:
    """Per-plan choices."""

    method: Method = "collocation"
    collocation: CollocationSettings = field(default_factory=CollocationSettings)
    refinement: RefinementSettings = field(default_factory=RefinementSettings)
    certificate: bool = True
    shooting_intervals: int = 100
    shooting_substeps: int = 8
    sweep: dict[str, Any] = field(default_factory=dict)
    bvp: dict[str, Any] = field(default_factory=dict)
    verification: VerificationSettings = field(default_factory=VerificationSettings)
    """Tolerances of the check that makes a plan ``optimal`` (goal tolerance: refinement's)."""
    ladder: bool = True
    """Retry a failed solve with the convergence ladder's strategies."""
    iteration_budget: int = 3000
    """IPOPT iterations over all attempts of one plan (the ladder stops beyond it)."""
    verify_in: Any = None
    """A current field to verify the plan in instead of the OCP's (when the OCP carries a local
    model of it, as a survey's turns carry an affine fit of the gridded field)."""
    wall_time_budget_s: float | None = None
    """Wall-clock budget of one plan (s), for services; None (default) never limits by time,
    so results do not depend on the machine's load. When it runs out the result says so."""

    def verification_settings(self) -> VerificationSettings:
        """The verification tolerances with the refinement's goal and local tolerances."""
        r = self.refinement
        return replace(self.verification, goal_tolerance_m=r.goal_tolerance_m, local_tolerance=r.local_tolerance,
                       rtol=r.resim_rtol)


def default_mesh(ocp: OCP, intervals: int) -> tuple[float, ...]:
    """Graded single-phase mesh, or one phase per waypoint leg with intervals in proportion
    to the phases' nominal durations (at least 4 each) unless a waypoint sets its own."""
    if not ocp.waypoints:
        return meshes.graded(intervals)
    Tp = phase_duration_guesses(ocp)
    given = [wp.intervals for wp in ocp.waypoints] + [None]
    counts = [g if g is not None else max(4, round(intervals * t / Tp.sum())) for g, t in zip(given, Tp, strict=True)]
    return meshes.phased(counts)


class Planner:
    """Plans OCPs, keeping built problems for reuse (at most ``cache_size`` of them)."""

    def __init__(self, cache_size: int = 16) -> None:
        self._built: OrderedDict[tuple, Any] = OrderedDict()
        self._verifiers: dict[tuple, Verifier] = {}
        self._vmax: dict[tuple, float | None] = {}
        self.cache_size = cache_size

    # -- caches ----------------------------------------------------------------------
    def _verifier(self, ocp: OCP, built: Any, key: tuple, vs: VerificationSettings) -> Verifier:
        """The batched re-simulation of ``built``'s plans in ``ocp``'s model and current (cached)."""
        vkey = (key, vs, field_key(ocp.current), model_key(ocp.model))
        ver = self._verifiers.get(vkey)
        if ver is None:
            ver = self._verifiers[vkey] = Verifier(ocp, built, vs)
        return ver

    def _get_built(self, key: tuple, make: Any) -> tuple[Any, bool]:
        if key in self._built:
            self._built.move_to_end(key)
            return self._built[key], True
        obj = make()
        self._built[key] = obj
        while len(self._built) > self.cache_size:
            old, _ = self._built.popitem(last=False)
            for k in [k for k in self._verifiers if k[0] == old]:
                self._verifiers.pop(k)
        return obj, False

    def steady_table(self, ocp: OCP) -> tuple[np.ndarray, np.ndarray] | None:
        """Steady states and controls over speeds up to the top speed (cached per model and
        control bounds: the top speed, and so the table, depends on the bounds)."""
        if ocp.model.surge_index is None:
            return None
        _, _, u_lb, u_ub = ocp.bounds()
        key = ("steady", model_key(ocp.model), tuple(u_lb), tuple(u_ub))
        if key not in self._vmax:
            vmax = self.top_speed(ocp)
            top = 0.999 * vmax if vmax else 1.0
            self._vmax[key] = steady_state_fill(ocp.model, np.linspace(0.0, top, 8))  # type: ignore[assignment]
        return self._vmax[key]  # type: ignore[return-value]

    def top_speed(self, ocp: OCP) -> float | None:
        _, _, u_lb, u_ub = ocp.bounds()
        key = (model_key(ocp.model), tuple(u_lb), tuple(u_ub))
        if key not in self._vmax:
            self._vmax[key] = max_steady_speed(ocp.model, u_lb, u_ub)
        return self._vmax[key]

    # -- entry point -------------------------------------------------------------------
    def plan(self, ocp: OCP, options: PlanOptions | None = None, *, guess: Guess | None = None,
             warm: PlanResult | None = None) -> PlanResult:
        """Solve ``ocp``; infeasible or unconverged problems come back as results, not errors."""
        opts = options or PlanOptions()
        if opts.method not in METHODS:
            raise ModelInputError("method", opts.method, f"must be one of {', '.join(METHODS)}")
        ocp.validate()
        t_start = time.perf_counter()
        vmax = self.top_speed(ocp)
        reach = check_reachability(ocp, vmax)
        if not reach.feasible:
            return PlanResult(status="infeasible", message=f"no feasible plan: {reach.message}", objective=float("nan"),
                              trajectory=None, stats=SolverStats(method=opts.method,
                                                                 solve_time_s=time.perf_counter() - t_start),
                              diagnosis=[reach.message])
        rest = check_rest_end(ocp, opts.refinement.goal_tolerance_m)
        if not rest.feasible:
            return PlanResult(status="infeasible", message=f"no feasible plan: {rest.message}", objective=float("nan"),
                              trajectory=None, stats=SolverStats(method=opts.method,
                                                                 solve_time_s=time.perf_counter() - t_start),
                              diagnosis=[rest.message])
        land = water_path(ocp)
        if land is not None and land.path_m is None:
            return PlanResult(status="infeasible", message=f"no feasible plan: {land.message}", objective=float("nan"),
                              trajectory=None, stats=SolverStats(method=opts.method,
                                                                 solve_time_s=time.perf_counter() - t_start),
                              diagnosis=[land.message])
        how = None
        if land is not None and land.blocked and guess is None and warm is None and not ocp.waypoints:
            guess = polyline_guess(ocp, land.path_m, steady=self.steady_table(ocp))  # type: ignore[arg-type]
            how = f"a guess along the water path around the land ({land.message})"
        if opts.method == "collocation":
            return self._collocation(ocp, opts, guess, warm, vmax, how=how)
        if ocp.waypoints and opts.method != "collocation":
            raise ModelInputError("method", opts.method, "must be 'collocation' for missions with waypoints "
                                  "(the other methods are single-phase)")
        if opts.method == "shooting":
            from optimizer.transcription.shooting import solve_shooting
            return solve_shooting(self, ocp, opts, guess, warm)
        if opts.method == "sweep":
            from optimizer.baselines.sweep import solve_sweep
            return solve_sweep(ocp, **opts.sweep)
        # bvp: seeded by a collocation solve of the same problem (direct seeds indirect)
        from optimizer.baselines.bvp import solve_bvp_pmp
        seed = warm if warm is not None and warm.trajectory is not None \
            else self._collocation(ocp, opts, guess, None, vmax)
        if not seed.success or seed.trajectory is None or seed.costates is None:
            seed.diagnosis.append("the BVP needs a converged collocation seed; the seed failed")
            return seed
        tr = seed.trajectory
        t_u, ui = np.unique(tr.t_s, return_index=True)
        return solve_bvp_pmp(ocp, t_u, tr.x[ui], seed.costates[ui], **opts.bvp)

    # -- collocation: the convergence ladder ------------------------------------------------
    def _collocation(self, ocp: OCP, opts: PlanOptions, guess: Guess | None, warm: PlanResult | None,
                     vmax: float | None, how: str | None = None) -> PlanResult:
        """Solve by collocation; on a failed solve climb the convergence ladder (README, "Convergence ladder")."""
        t_wall = time.perf_counter()
        cs = opts.collocation
        warm_raw = warm.warm if warm is not None and isinstance(warm.warm, CollocationSolution) else None
        mesh = meshes.validate(cs.mesh) if cs.mesh is not None else default_mesh(ocp, cs.intervals)
        if warm_raw is not None and cs.mesh is None and opts.refinement.enabled:
            mesh = warm_raw.mesh  # re-plan on the mesh the previous plan refined to
        if guess is not None:
            g0, how = guess, how or "the caller's guess"
        elif warm_raw is not None:
            g0, how = warm_raw.as_guess(), "a warm start from the previous plan"
        else:
            g0, how = straight_line(ocp, steady=self.steady_table(ocp)), "a straight-line guess with steady states"
        ledger = _Ledger(t_wall, opts, g0=g0)
        res = self._refined(ocp, opts, g0, warm_raw, mesh, ledger, f"direct solve from {how}")
        for name, strategy in self._ladder(ocp, opts, vmax):
            if res.success or ledger.exhausted():
                break
            res = strategy(ocp, opts, mesh, ledger, name) or res
        if not res.success and ledger.fallback is not None:
            res = self._coarse_fallback(ledger)
        if opts.ladder and res.success and res.verification is not None and not res.verification["passed"] \
                and not ledger.exhausted() and cs.mesh is None and not ledger.finer_tried \
                and not ledger.fit_limited:
            # converged but not verified: once more on a mesh twice as fine
            finer = self._refined(ocp, opts, g0, None, default_mesh(ocp, 2 * (len(mesh) - 1)), ledger,
                                  "a mesh twice as fine (the plan converged but failed its verification)")
            if finer.success and finer.verification is not None and (
                    finer.verification["passed"] or (finer.verification["goal_position_error_m"] or 0.0)
                    < (res.verification["goal_position_error_m"] or 0.0)):
                res = finer
        if opts.ladder and res.success and res.verification is not None and res.verification.get("state_excess") \
                and not ledger.exhausted():
            res = self._backed_off(ocp, opts, res, ledger)
        return self._finish(ocp, opts, res, ledger, vmax)

    def _backed_off(self, ocp: OCP, opts: PlanOptions, res: PlanResult, ledger: _Ledger) -> PlanResult:
        """A converged plan whose re-simulated state crosses a bound between collocation points
        (a state polynomial overshoots where the collocation points sit on the bound, e.g.
        Explorer100's rudder angle): solve again, warm, with that bound pulled in by 1.5 times
        the excess, and verify against the mission's own bounds. The plan kept is optimal for
        the tightened bound and holds the mission's; the back-off is reported
        (``stats.extra.bound_backoff``). Without success the unverified plan stands."""
        solved = getattr(res, "_ocp", ocp)
        if solved.model is not ocp.model:  # a plan of the wider-smoothed model: verified its own way
            return res
        m = ocp.model
        x_lb, x_ub, _, _ = ocp.bounds()
        fixed: dict[str, list[float]] = {}
        for name, v in list(ocp.initial.values.items()) + (list(ocp.final.values.items())
                                                            if ocp.final.mode == "hard" else []):
            fixed.setdefault(name, []).append(float(v))
        margin = {}  # name -> [below, above] in the state's unit
        current = res
        for k in range(BACKOFF_ROUNDS):
            excess = current.verification["state_excess"]  # type: ignore[index]
            bounds: dict[str, tuple[float, float]] = dict(ocp.constraints.state_bounds)
            too_far = None
            for name, (below, above) in excess.items():
                i = m.state_index(name)
                mg = margin.setdefault(name, [0.0, 0.0])
                mg[0] += BACKOFF_FACTOR * below
                mg[1] += BACKOFF_FACTOR * above
                span = x_ub[i] - x_lb[i] if np.isfinite(x_ub[i] - x_lb[i]) else None
                if span is not None and max(mg) > BACKOFF_MAX_FRACTION * span:
                    too_far = name
            if too_far is not None:
                ledger.notes.append(f"bound back-off stopped: {too_far} would be pulled in by more than "
                                    f"{BACKOFF_MAX_FRACTION:.0%} of its range")
                break
            for name, (mlo, mhi) in margin.items():
                i = m.state_index(name)
                lo, hi = x_lb[i] + mlo, x_ub[i] - mhi
                for v in fixed.get(name, []):  # the start and goal values stay inside
                    lo, hi = min(lo, v), max(hi, v)
                bounds[name] = (float(lo), float(hi))
            tight = replace(ocp, constraints=replace(ocp.constraints, state_bounds=bounds))
            raw = current._raw  # type: ignore[attr-defined]
            what = ", ".join(f"{n} to [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in bounds.items() if n in margin)
            trial = self._refined(tight, opts, raw.as_guess(), raw, raw.mesh, ledger,
                                  f"bound back-off {k + 1}: {what}, verified against the mission's bounds",
                                  verify_ocp=ocp)
            if not trial.success or trial.verification is None:
                break
            if trial.verification["passed"]:
                e0 = res.trajectory.total_energy_J if res.trajectory is not None else float("nan")
                e1 = trial.trajectory.total_energy_J if trial.trajectory is not None else float("nan")
                trial.stats.extra["bound_backoff"] = {
                    "states": {n: {"bounds": list(bounds[n]), "mission_bounds": [float(x_lb[m.state_index(n)]),
                                                                               float(x_ub[m.state_index(n)])]}
                               for n in margin},
                    "rounds": k + 1, "energy_J": e1, "unverified_energy_J": e0,
                    "note": f"the collocated plan crossed a state bound between collocation points; optimal with "
                            f"{what} (energy {e1:.6g} J against {e0:.6g} J for the unverified plan)"}
                return trial
            if not trial.verification.get("state_excess"):
                break
            current = trial
        return res

    def _ladder(self, ocp: OCP, opts: PlanOptions, vmax: float | None) -> list[tuple[str, Any]]:
        """The retry strategies, in order (README, "Convergence ladder"; docs/performance.md §9, §11)."""
        if not opts.ladder:
            return []
        steps: list[tuple[str, Any]] = []
        if opts.collocation.mesh is None:
            steps.append(("a mesh twice as fine (the plan's mesh converged to a plan that failed its accuracy check, "
                          "and its refined mesh did not converge)", self._finer_mesh))
        if not ocp.timing.free and not ocp.waypoints and ocp.model.position_index is not None \
                and ocp.final.mode == "hard":
            steps.append(("the time-optimal plan, stretched to the mission's duration", self._time_optimal_seed))
        if ocp.model.resmooth is not None and _smoothing_eps(ocp.model) > 0:
            steps.append(("smoothing continuation: the model smoothed wider first, then the plan's model",
                          self._wider_smoothing_first))
        steps.append(("mesh sequencing: a coarse mesh first, then the plan's mesh", self._coarse_first))
        if ocp.current is not None:
            steps.append(("current continuation: still water first, then the real field", self._still_water_first))
        if ocp.final.mode == "hard" and ocp.final.values:
            steps.append(("terminal continuation: the goal as a penalty first, then as a hard constraint",
                          self._relaxed_goal_first))
        if ocp.model.position_index is not None and not ocp.waypoints:
            steps.append(("a ruckig-shaped speed profile along the straight line", self._shaped_guess))
        if ocp.objective.effort_weight == 0:
            steps.append(("objective continuation: the smooth effort objective first", self._effort_first))
        return steps

    # each strategy returns the attempt's result (or None when it does not apply)
    def _coarse_first(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                      name: str) -> PlanResult | None:
        K = len(mesh) - 1
        coarse = default_mesh(ocp, max(8, K // 3))
        if len(coarse) >= len(mesh):
            return None
        g = straight_line(ocp, steady=self.steady_table(ocp))
        pre = self._refined(ocp, replace(opts, refinement=replace(opts.refinement, enabled=False)), g, None, coarse,
                            ledger, f"{name} (coarse, {len(coarse) - 1} intervals)", final=False)
        if pre.status == "optimal" and pre.verification is not None and pre.verification["passed"] \
                and ledger.fallback is None:
            # a verified plan of the mission itself, on a coarser mesh: kept in case no rung converges
            ledger.fallback = (pre, len(ledger.attempts) - 1, len(mesh) - 1)
        if pre.warm is None:
            return pre
        return self._refined(ocp, opts, pre.warm.as_guess(), None, mesh, ledger, f"{name} (the plan's mesh)")

    def _wider_smoothing_first(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                               name: str) -> PlanResult | None:
        """Solve on the model with its |x| and switches smoothed SMOOTHING_WIDENING times wider
        (its kinks stall IPOPT less), then start the plan's own model from that solution. If the
        plan's model still does not converge, the wider model's plan is kept when it passes
        verification on the plan's own model (the controls re-simulated with it: accuracy and
        every bound) and the two models' energies of it agree within SMOOTHING_ENERGY_TOLERANCE;
        ``stats.extra.smoothing`` says so (docs/performance.md §11)."""
        eps0 = _smoothing_eps(ocp.model)
        eps = SMOOTHING_WIDENING * eps0
        wide = replace(ocp, model=ocp.model.resmooth(eps))  # type: ignore[misc]
        g = straight_line(wide, steady=self.steady_table(wide))
        pre = self._refined(wide, replace(opts, refinement=replace(opts.refinement, enabled=False)), g, None, mesh,
                            ledger, f"{name} (smoothing {eps:g})", final=False)
        if pre.warm is None or not pre.success:
            return None
        res = self._refined(ocp, opts, pre.warm.as_guess(), pre.warm, mesh, ledger, f"{name} (the plan's model)")
        if res.success or ledger.exhausted():
            return res
        kept = self._refined(wide, opts, pre.warm.as_guess(), pre.warm, mesh, ledger,
                             f"{name} (smoothing {eps:g}, verified on the plan's model)", verify_model=ocp.model)
        if kept.success and kept.verification is not None and not kept.verification["passed"] \
                and not ledger.exhausted() and opts.collocation.mesh is None:
            kept = self._refined(wide, opts, kept.warm.as_guess(), None, default_mesh(ocp, 2 * (len(mesh) - 1)),
                                 ledger, f"{name} (smoothing {eps:g}, a mesh twice as fine, verified on the plan's "
                                 "model)", verify_model=ocp.model)
        ver = kept.verification or {}
        e_wide, e_plan = ver.get("plan_energy_J"), ver.get("resim_energy_J")
        agree = (e_wide is not None and e_plan is not None and np.isfinite(e_wide) and np.isfinite(e_plan)
                 and abs(e_plan - e_wide) <= SMOOTHING_ENERGY_TOLERANCE * max(abs(e_plan), 1e-9))
        if not (kept.success and ver.get("passed") and agree):
            if kept.success and ver.get("passed"):
                ledger.notes.append(f"{name}: the plan smoothed {eps:g} was not kept: its energy on the plan's model, "
                                    f"{e_plan:.6g} J, differs from its own {e_wide:.6g} J by more than "
                                    f"{100 * SMOOTHING_ENERGY_TOLERANCE:g} %")
            return res
        kept.stats.extra["smoothing"] = {
            "planned_with_eps": eps, "model_eps": eps0, "energy_J_planned": float(e_wide),
            "energy_J_on_model": float(e_plan),
            "note": (f"the plan's model (smoothing {eps0:g}) did not converge; this plan was solved with the "
                     f"model smoothed {eps:g} and verified on the plan's model"),
        }
        ledger.notes.append(kept.stats.extra["smoothing"]["note"] + f" (energy {e_wide:.6g} J; "
                            f"{e_plan:.6g} J on the plan's model)")
        return kept

    def _finer_mesh(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                    name: str) -> PlanResult | None:
        """Dynamics faster than the mesh resolves (the mUV with its slipstream yaw drive spins at
        30 rad/s on 6 s intervals; campaign c0154): the plan's mesh converges to a plan the
        re-simulation does not follow, and splitting its worst intervals gives an NLP that does not
        converge. Solve the mission afresh on twice as many intervals. Applies only after that
        happened, so it changes no mission whose direct solve converges or verifies."""
        if not ledger.refinement_failed or ledger.finer_tried:
            return None
        ledger.finer_tried = True
        return self._refined(ocp, opts, ledger.g0, None, default_mesh(ocp, 2 * (len(mesh) - 1)), ledger, name)

    @staticmethod
    def _coarse_fallback(ledger: _Ledger) -> PlanResult:
        """The mesh-sequencing rung's coarse plan, when no rung converged on the plan's mesh: it
        solves the mission itself and passed the whole verification (re-simulated within the
        tolerance, every bound held), so it is a plan of the mission on fewer intervals."""
        pre, index, k_plan = ledger.fallback  # type: ignore[misc]
        entry = ledger.attempts[index]
        entry.pop("stage", None)
        entry["kept"] = True
        k = pre.stats.extra.get("intervals")
        note = (f"no rung converged on the plan's mesh of {k_plan} intervals; this plan is the mesh-sequencing "
                f"rung's verified solve on {k} intervals")
        pre.stats.extra["coarse_fallback"] = {"intervals": k, "plan_mesh_intervals": k_plan, "note": note}
        ledger.notes.append(note)
        return pre

    def _still_water_first(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                           name: str) -> PlanResult | None:
        calm = replace(ocp, current=None)
        g = straight_line(calm, steady=self.steady_table(calm))
        pre = self._refined(calm, replace(opts, refinement=replace(opts.refinement, enabled=False)), g, None, mesh,
                            ledger, f"{name} (still water)", final=False)
        if pre.warm is None or not pre.success:
            return None
        return self._refined(ocp, opts, pre.warm.as_guess(), None, mesh, ledger, f"{name} (the real field)")

    def _relaxed_goal_first(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                            name: str) -> PlanResult | None:
        g = straight_line(ocp, steady=self.steady_table(ocp))
        x_scale, _ = scales_from(ocp, g)
        m = ocp.model
        weights = {n: 1e3 / max(float(x_scale[m.state_index(n)]), 1e-6) ** 2 for n in ocp.final.values}
        soft = replace(ocp, final=replace(ocp.final, mode="penalty", weights=weights),
                       objective=replace(ocp.objective, effort_weight=max(ocp.objective.effort_weight, 1e-6)))
        pre = self._refined(soft, replace(opts, refinement=replace(opts.refinement, enabled=False)), g, None, mesh,
                            ledger, f"{name} (penalty)", final=False)
        if pre.warm is None:
            return None
        return self._refined(ocp, opts, pre.warm.as_guess(), None, mesh, ledger, f"{name} (hard)")

    def _shaped_guess(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                      name: str) -> PlanResult | None:
        T = ocp.timing.guess_s()
        p0 = np.asarray(ocp.model.position_of(ocp.start_vector())).ravel()
        p1 = np.asarray(ocp.model.position_of(ocp.goal_vector())).ravel()
        dist = float(np.hypot(*(p1 - p0)))
        if dist <= 0:
            return None
        # jerk-limited ramps of about an eighth of the horizon at each end
        try:
            g = straight_line(ocp, shaping=(8.0 * dist / T**2, 64.0 * dist / T**3), steady=self.steady_table(ocp))
        except ModelInputError:
            return None
        return self._refined(ocp, opts, g, None, mesh, ledger, name)

    def _effort_first(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                      name: str) -> PlanResult | None:
        smooth = replace(ocp, objective=replace(ocp.objective, effort_weight=1.0, energy_weight=0.0))
        g = straight_line(ocp, steady=self.steady_table(ocp))
        pre = self._refined(smooth, replace(opts, refinement=replace(opts.refinement, enabled=False)), g, None, mesh,
                            ledger, f"{name} (effort)", final=False)
        if pre.warm is None or not pre.success:
            return None
        return self._refined(ocp, opts, pre.warm.as_guess(), None, mesh, ledger, f"{name} (the real objective)")

    def _time_optimal_seed(self, ocp: OCP, opts: PlanOptions, mesh: tuple[float, ...], ledger: _Ledger,
                           name: str) -> PlanResult | None:
        """Solve for the least time (with a small effort term); if that plan is faster than the
        mission's duration, stretch it in time as the seed. If it is slower, say so: it is the
        fastest plan the planner found (a local optimum, so evidence, not proof)."""
        T = float(ocp.timing.duration_s)  # type: ignore[arg-type]
        fast = replace(ocp, objective=Objective(time_weight=1.0, effort_weight=1e-3),
                       timing=Timing(duration_s=T, free=True, min_s=max(1e-3 * T, 1e-3), max_s=20.0 * T))
        g = straight_line(ocp, steady=self.steady_table(ocp))
        pre = self._refined(fast, replace(opts, refinement=replace(opts.refinement, enabled=False)), g, None, mesh,
                            ledger, f"{name} (time-optimal)", final=False)
        if pre.warm is None or not pre.success:
            return None
        t_min = float(pre.warm.T)
        if t_min > T * (1 + 1e-6):
            pre.diagnosis.append(f"the fastest plan found takes {t_min:.1f} s, longer than the mission's "
                                 f"{T:g} s (a local optimum of the time-optimal problem)")
            ledger.notes.append(pre.diagnosis[-1])
            ledger.too_slow_s = t_min
            return None
        gt = pre.warm.as_guess()
        stretched = Guess(t_s=gt.t_s * (T / t_min), x=gt.x, u=gt.u, duration_s=T)
        return self._refined(ocp, opts, stretched, None, mesh, ledger, f"{name} (the mission, seeded)")

    # -- one solve with mesh refinement and verification ---------------------------------
    def _refined(self, ocp: OCP, opts: PlanOptions, g: Guess, warm_raw: CollocationSolution | None,
                 mesh: tuple[float, ...], ledger: _Ledger, name: str, final: bool = True,
                 verify_model: Any = None, verify_ocp: OCP | None = None) -> PlanResult:
        """Solve on ``mesh``, verify, refine the mesh where the re-simulation says; the plan is
        verified on ``verify_model`` when given (a plan solved on a model smoothed wider), or
        against ``verify_ocp`` (the mission, for a plan solved with a bound backed off)."""
        cs = opts.collocation
        if ledger.budget_left_s() is not None:
            cs = replace(cs, max_wall_time_s=max(ledger.budget_left_s() or 0.0, 1e-3))
        rounds, total_solve, total_iter, build_total = 0, 0.0, 0, 0.0
        reused_any = False
        vs = opts.verification_settings()
        best: tuple[float, Any, Any, Any, tuple[float, ...]] | None = None  # (error, res, raw, built, mesh)
        while True:
            key = structure_key(ocp, cs, mesh)
            built, reused = self._get_built(
                key, lambda m=mesh: BuiltCollocation(ocp, replace(cs, iteration_callback=None), m))
            reused_any = reused_any or reused
            if not reused:
                build_total += built.build_time_s
            ws = warm_raw if (warm_raw is not None and warm_raw.mesh == mesh) else None
            res, raw = solve_collocation(ocp, built, g, reused=reused, warm=ws, progress=cs.iteration_callback)
            total_solve += res.stats.solve_time_s
            total_iter += res.stats.iterations
            if not res.success:
                if rounds > 0 and best is not None and not best[1].accuracy.get("tolerance_met", True):
                    ledger.refinement_failed = True  # converged, inaccurate, and the refined mesh did not converge
                break
            ocp_v = ocp if verify_model is None else replace(ocp, model=verify_model)
            ocp_v = ocp_v if verify_ocp is None else verify_ocp
            ocp_v = ocp_v if opts.verify_in is None else replace(ocp_v, current=opts.verify_in)
            ver = self._verifier(ocp_v, built, key, vs)
            energy = res.trajectory.total_energy_J if res.trajectory is not None else float("nan")
            rep = ver.check(ocp_v, raw, energy)
            res.verification = rep.as_dict()
            res.accuracy.update(_legacy_accuracy(rep))
            # the judged accuracy: the open-loop path deviation (stable vehicles) or the windowed
            # drift of the interval defects (open-loop unstable ones); the bounds on top
            local_ok = True
            done = rep.accurate and rep.bounds_hold
            # A plan solved in a local fit of the current and verified in the real field: the
            # mesh is judged in the fit (the model it solved). Accurate there, its miss in the
            # real field is the fit's residual, which no finer mesh removes (docs/performance.md §18).
            fit_ver, fit_stop = None, False
            if opts.verify_in is not None and ocp_v is not ocp and not rep.accurate and verify_model is None \
                    and verify_ocp is None:
                fit_ver = self._verifier(ocp, built, key, vs)
                fit_rep = fit_ver.check(ocp, raw, energy)
                if fit_rep.accurate:
                    ledger.fit_limited = True
                    e_fit, e_real = fit_rep.goal_position_error_m or 0.0, rep.goal_position_error_m or 0.0
                    ledger.notes.append(
                        f"{name}: accurate in the local current fit (path error {e_fit:.3g} m) but {e_real:.3g} m "
                        f"off in the real field: the fit's residual, so the mesh is not refined for it")
                    fit_ver, fit_stop = None, rep.bounds_hold
            if done and res.status == "acceptable" and opts.ladder:
                # IPOPT stopped at its looser tolerance: polish once from that point (its
                # multipliers, a small barrier); the polished plan replaces it only if it is
                # optimal and verified too (a sharper optimum can exploit the mesh more)
                pol, praw = solve_collocation(ocp, built, raw.as_guess(), reused=True, warm=raw,
                                              progress=cs.iteration_callback)
                total_solve += pol.stats.solve_time_s
                total_iter += pol.stats.iterations
                kept = False
                if pol.status == "optimal":
                    prep = ver.check(ocp_v, praw, pol.trajectory.total_energy_J if pol.trajectory is not None
                                     else float("nan"))
                    if prep.accurate and prep.bounds_hold:
                        pol.verification = prep.as_dict()
                        pol.accuracy.update(_legacy_accuracy(prep))
                        res, raw, rep, kept = pol, praw, prep, True
                ledger.polished.append((name, pol.status, pol.stats.iterations, kept))
            res.accuracy["tolerance_met"] = bool(rep.accurate and local_ok)
            score = (rep.goal_position_error_m or 0.0) + (0.0 if rep.bounds_hold else 1e6)
            if best is None or score < best[0]:
                best = (score, res, raw, built, mesh)
            over_budget = ledger.iterations + total_iter >= opts.iteration_budget
            if over_budget and not done and opts.refinement.enabled and rounds < opts.refinement.max_rounds:
                ledger.notes.append(f"{name}: mesh refinement stopped after round {rounds}: the plan's budget of "
                                    f"{opts.iteration_budget} IPOPT iterations is spent")
            if not opts.refinement.enabled or done or fit_stop or rounds >= opts.refinement.max_rounds \
                    or over_budget:
                if not done and best[1] is not res:
                    # a refinement round can land on another switching structure and do worse:
                    # keep the most accurate round
                    _, res, raw, built, mesh = best
                break
            split: set[int] = set()
            if not (rep.accurate and local_ok):
                try:
                    if fit_ver is not None:  # the discretisation error, in the model solved
                        local = fit_ver.local_errors(ocp, raw)[0]
                    else:
                        local = rep.local_error if ver.unstable else ver.local_errors(ocp_v, raw)[0]
                except RuntimeError:  # the integrator could not follow the controls: refine everywhere
                    local = np.ones(len(mesh) - 1)
                worst = float(np.max(local))
                split |= set(np.flatnonzero(local >= opts.refinement.split_fraction * worst).tolist())
            split |= set(rep.violating_intervals.tolist())  # bounds crossed between collocation points
            mesh = meshes.split(mesh, sorted(split))
            g = raw.as_guess()
            warm_raw = None
            rounds += 1
        res.stats = replace(res.stats, solve_time_s=total_solve, iterations=total_iter, build_time_s=build_total,
                            refinements=rounds, reused_problem=reused_any)
        res.stats.extra["intervals"] = len(mesh) - 1
        ledger.record(name, res, final)
        res._built = built  # type: ignore[attr-defined]  # for the certificate, dropped in _finish
        res._raw = raw  # type: ignore[attr-defined]
        res._ocp = ocp  # type: ignore[attr-defined]  # the problem solved (its model may be smoothed wider)
        return res

    def _finish(self, ocp: OCP, opts: PlanOptions, res: PlanResult, ledger: _Ledger, vmax: float | None) -> PlanResult:
        built, raw, solved = getattr(res, "_built", None), getattr(res, "_raw", None), getattr(res, "_ocp", ocp)
        for attr in ("_built", "_raw", "_ocp"):
            if hasattr(res, attr):
                delattr(res, attr)
        res.attempts = ledger.attempts
        res.stats = replace(res.stats, iterations=ledger.iterations, build_time_s=ledger.build_s,
                            solve_time_s=ledger.solve_s)
        res.stats.extra["wall_time_s"] = time.perf_counter() - ledger.t0
        res.stats.extra["attempts"] = len(ledger.attempts)
        if ledger.polished:
            res.stats.extra["polish"] = [{"attempt": a, "status": st, "iterations": it, "kept": k}
                                         for a, st, it, k in ledger.polished]
        if ledger.budget_hit:
            res.stats.extra["wall_time_budget_s"] = opts.wall_time_budget_s
        if res.success and res.verification is not None and not res.verification["passed"]:
            fails = res.verification["failures"]
            res.status = "bound_violated" if any(f.startswith("bounds") for f in fails) else "inaccurate"
            res.message = f"{STATUS_MESSAGES[res.status]}: " + "; ".join(f.split(": ", 1)[1] for f in fails)
            res.diagnosis.extend(fails)
            res.diagnosis.extend(n for n in ledger.notes if "mesh refinement stopped" in n)
        if res.success and opts.certificate and res.trajectory is not None and res.costates is not None \
                and built is not None and raw is not None:
            tr = res.trajectory
            res.certificate = certify(solved, built, raw, tr.t_s, tr.x, tr.u, res.costates)
        if not res.success and ledger.too_slow_s is not None:
            res.status = "infeasible"
            res.message = (f"no feasible plan found: the fastest plan takes {ledger.too_slow_s:.1f} s, longer than the "
                           f"mission's {float(ocp.timing.duration_s):g} s")  # type: ignore[arg-type]
        if not res.success:
            if len(ledger.attempts) > 1:
                res.diagnosis.append("convergence ladder: " + "; ".join(
                    f"{a['strategy']}: {a['status']} ({a['iterations']} iterations)" for a in ledger.attempts))
            if ledger.budget_hit:
                res.diagnosis.append(f"the plan's wall-time budget of {opts.wall_time_budget_s:g} s ran out")
            res.diagnosis.extend(ledger.notes)
            if res.trajectory is not None and res.status not in ("inaccurate", "bound_violated"):
                res.diagnosis.extend(explain_failure(ocp, res.trajectory.x, res.trajectory.u, res.trajectory.t_s,
                                                     vmax))
        return res


@dataclass
class _Ledger:
    """The attempts of one plan: what was tried, what it cost, and the wall-time budget."""

    t0: float
    opts: PlanOptions
    attempts: list[dict[str, Any]] = field(default_factory=list)
    iterations: int = 0
    solve_s: float = 0.0
    build_s: float = 0.0
    budget_hit: bool = False
    notes: list[str] = field(default_factory=list)
    too_slow_s: float | None = None
    """Set when the time-optimal plan is slower than the mission allows (the ladder stops)."""
    polished: list[tuple[str, str, int, bool]] = field(default_factory=list)
    g0: Any = None
    """The direct solve's guess (the finer-mesh rung starts from it too)."""
    refinement_failed: bool = False
    """A solve converged to a plan failing its accuracy check and the refined mesh's solve did not converge."""
    finer_tried: bool = False
    fit_limited: bool = False
    """A plan solved in a local current fit was accurate in the fit and missed only in the real
    field: a finer mesh cannot help (the survey re-solves it in the real field)."""
    fallback: tuple[PlanResult, int, int] | None = None
    """A verified coarse-mesh plan of the mission (result, its attempt's index, the plan's mesh
    intervals), returned only if no rung converges on the plan's mesh."""
    """(attempt, status, iterations, kept) of every warm polish of a verified ``acceptable`` solve."""

    def budget_left_s(self) -> float | None:
        b = self.opts.wall_time_budget_s
        return None if b is None else b - (time.perf_counter() - self.t0)

    def exhausted(self) -> bool:
        left = self.budget_left_s()
        if left is not None and left <= 0:
            self.budget_hit = True
            return True
        return self.too_slow_s is not None or self.iterations >= self.opts.iteration_budget

    def record(self, strategy: str, res: PlanResult, final: bool) -> None:
        self.iterations += res.stats.iterations
        self.solve_s += res.stats.solve_time_s
        self.build_s += res.stats.build_time_s
        if res.status == "time_limit" and self.opts.wall_time_budget_s is not None:
            self.budget_hit = True
        entry: dict[str, Any] = {"strategy": strategy, "status": res.status, "iterations": res.stats.iterations,
                                 "intervals": res.stats.extra.get("intervals")}
        if res.verification is not None:
            entry["verified"] = bool(res.verification["passed"])
        if not final:
            entry["stage"] = "continuation"
        self.attempts.append(entry)


def _smoothing_eps(model: Any) -> float:
    """The smoothing width a model was built with (0 when it does not say)."""
    eps = model.options.get("smoothing_eps", 0.0)
    return float(eps) if isinstance(eps, int | float) else 0.0


def _legacy_accuracy(rep: VerificationReport) -> dict[str, Any]:
    """The accuracy keys plan documents carried before verification (kept for readers)."""
    return {
        "resim_goal_position_error_m": rep.goal_position_error_m,
        "resim_final_state_error_scaled": float(rep.final_state_error),
        "max_local_error_scaled": float(np.max(rep.local_error)) if rep.local_error.size else 0.0,
        "resim_integrator": "cvodes",
        "resim_rtol": rep.settings.rtol,
    }
