"""Case 1: the source's mUV problem by collocation (IPOPT and FATROP), shooting, BVP and the sweep.

Reports median solve times, iterations, objectives, accuracy, the re-plan latency with the
built NLP reused, and the speed ratio against the sweep: time for the sweep (from the
source's initial guess) to come within 1 % of the optimal objective, over the collocation
time. If the sweep does not get there inside the cap, the cap and the remaining gap are
reported and the ratio is a lower bound.
"""

from __future__ import annotations

import argparse
import sys
import time

from benchmarks.common import fix_threads, peak_memory_mb, print_records, record, timed, write_results

THREADS = fix_threads()

from optimizer.baselines.sweep import solve_sweep  # noqa: E402
from optimizer.planner import Planner, PlanOptions  # noqa: E402
from optimizer.reference_problems import source_muv_problem  # noqa: E402
from optimizer.transcription.collocation import CollocationSettings  # noqa: E402

SOURCE_SWEEP_HOURS = 18.0  # docs/models.md §1.4


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--sweep-cap-s", type=float, default=600.0)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeats, args.sweep_cap_s = 3, 20.0
    recs = []
    hard = source_muv_problem("hard")
    planner = Planner()
    first = planner.plan(hard)  # builds the NLP (reported separately)
    build_s = first.stats.build_time_s

    def cold() -> object:
        return Planner().plan(hard)

    def solve_reused() -> object:
        return planner.plan(hard)

    times, r = timed(solve_reused, args.repeats)
    recs.append(record("muv_source_hard", "collocation (built NLP reused, cold guess)", times,
                       solve_time_median_s=_median([planner.plan(hard).stats.solve_time_s for _ in range(3)]),
                       iterations=r.stats.iterations, objective=r.objective,
                       energy_J=r.trajectory.total_energy_J, build_time_s=build_s,
                       goal_error_m=r.accuracy.get("resim_goal_position_error_m"),
                       pmp_stationarity=r.certificate.stationarity_residual,
                       pmp_costate=r.certificate.costate_residual,
                       hamiltonian_variation=r.certificate.hamiltonian_variation))
    recs.extend(_fatrop_side_by_side(hard, planner, args.repeats))
    times_cold, _ = timed(cold, max(3, args.repeats // 3))
    mem, _ = peak_memory_mb(cold)
    recs.append(record("muv_source_hard", "collocation (build + solve)", times_cold, peak_python_heap_MB=mem))
    moved = source_muv_problem("hard", goal={"x": 58.0, "y": 31.0})
    t_re, r_re = timed(lambda: planner.plan(moved, warm=first), args.repeats)
    recs.append(record("muv_source_replan", "collocation warm, reused NLP", t_re, iterations=r_re.stats.iterations,
                       solve_time_s=r_re.stats.solve_time_s))
    t_sh, r_sh = timed(lambda: planner.plan(hard, PlanOptions(method="shooting")), max(1, args.repeats // 3))
    recs.append(record("muv_source_hard", "multiple shooting (RK4)", t_sh, iterations=r_sh.stats.iterations,
                       objective=r_sh.objective, rel_diff_vs_collocation=abs(r_sh.objective / r.objective - 1)))
    t_bvp, r_bvp = timed(lambda: planner.plan(hard, PlanOptions(method="bvp"), warm=first), max(1, args.repeats // 3))
    recs.append(record("muv_source_hard", "indirect BVP (solve_bvp, seeded by collocation)", t_bvp,
                       iterations=r_bvp.stats.iterations, objective=r_bvp.objective,
                       rel_diff_vs_collocation=abs(r_bvp.objective / r.objective - 1)))
    pen = source_muv_problem("penalty")
    t_pen, r_pen = timed(lambda: planner.plan(pen), args.repeats)
    colloc_pen_s = _median(t_pen)
    sw = solve_sweep(pen, time_limit_s=args.sweep_cap_s, max_iter=100000, target_objective=r_pen.objective,
                     target_rel_gap=0.01, stop_at_target=True)
    hist = sw.stats.extra.get("history", [])
    tt = sw.stats.extra.get("time_to_target_s")
    gap = sw.objective / r_pen.objective - 1.0
    ratio = (tt if tt is not None else args.sweep_cap_s) / colloc_pen_s
    recs.append(record("muv_source_penalty", "collocation", t_pen, objective=r_pen.objective,
                       iterations=r_pen.stats.iterations))
    recs.append({"case": "muv_source_penalty", "method": "forward-backward sweep (source guess, Radau, Armijo)",
                 "cap_s": args.sweep_cap_s, "iterations": len(hist), "objective": sw.objective,
                 "remaining_gap_rel": gap, "time_to_1pct_s": tt,
                 "speed_ratio_vs_collocation": ratio, "ratio_is_lower_bound": tt is None,
                 "history_sampled": hist[:: max(1, len(hist) // 20)],
                 "source_sweep_time_h": SOURCE_SWEEP_HOURS,
                 "source_ratio_vs_collocation": SOURCE_SWEEP_HOURS * 3600 / colloc_pen_s})
    print_records(recs)
    path = write_results("muv_source", recs)
    print(f"threads {THREADS}; wrote {path}")
    return recs


def _fatrop_side_by_side(ocp: object, ipopt_planner: Planner, repeats: int) -> list[dict]:
    """The same plan with IPOPT and with FATROP (docs/performance.md §20), built NLPs reused, cold
    guess, calls alternated so both see the same machine; medians and their ratios. At the
    default 60 intervals, and at 40 and 30 (the smaller meshes measured against the speed target)."""
    recs = []
    for n in (60, 40, 30):
        ip_opts = PlanOptions(collocation=CollocationSettings(intervals=n))
        fat_opts = PlanOptions(collocation=CollocationSettings(intervals=n, solver="fatrop"))
        ip, fat = (ipopt_planner, Planner()) if n == 60 else (Planner(), Planner())
        build_fat = fat.plan(ocp, fat_opts).stats.build_time_s
        ip.plan(ocp, ip_opts)
        t_ip, t_fa, s_ip, s_fa = [], [], [], []
        r_ip = r_fa = None
        for _ in range(max(3, repeats)):
            t = time.perf_counter()
            r_ip = ip.plan(ocp, ip_opts)
            t_ip.append(time.perf_counter() - t)
            t = time.perf_counter()
            r_fa = fat.plan(ocp, fat_opts)
            t_fa.append(time.perf_counter() - t)
            s_ip.append(r_ip.stats.solve_time_s)
            s_fa.append(r_fa.stats.solve_time_s)
        case = "muv_source_hard" if n == 60 else f"muv_source_hard_{n}_intervals"
        recs += [record(case, "collocation, IPOPT (side by side with FATROP)", t_ip,
                        solve_time_median_s=_median(s_ip), iterations=r_ip.stats.iterations,
                        objective=r_ip.objective, goal_error_m=r_ip.accuracy.get("resim_goal_position_error_m")),
                 record(case, "collocation, FATROP on the stage-ordered NLP", t_fa,
                        solve_time_median_s=_median(s_fa), iterations=r_fa.stats.iterations, objective=r_fa.objective,
                        status=r_fa.status, build_time_s=build_fat,
                        goal_error_m=r_fa.accuracy.get("resim_goal_position_error_m"),
                        rel_diff_vs_ipopt=abs(r_fa.objective / r_ip.objective - 1),
                        solve_ratio_ipopt_over_fatrop=_median(s_ip) / _median(s_fa),
                        plan_ratio_ipopt_over_fatrop=_median(t_ip) / _median(t_fa))]
    return recs


def _median(v: list[float]) -> float:
    import statistics
    return statistics.median(v)


if __name__ == "__main__":
    main(sys.argv[1:])
