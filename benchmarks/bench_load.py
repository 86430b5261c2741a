"""Case 10: the same statuses on a loaded and an idle machine.

The first campaign missions (benchmarks/campaign.py, the fixed seed; the valid ones) are
planned twice in this process, side by side in one run: once on the quiet machine, once with
one busy-loop process per core running beside the planner. Every planner limit is an IPOPT
iteration count and no plan has a wall-clock budget, so a plan's status, iteration count and
energy must not change with the load; only its wall time may. The records give the missions
whose status, iterations or energy differ (expected: none) and the median wall-time ratio.

    .venv/bin/python -m benchmarks.bench_load            # the first 40 missions
    .venv/bin/python -m benchmarks.bench_load --quick    # 8 of them: 6 point-vehicle missions, 2 mUV routes
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import fix_threads, print_records, record, write_results

THREADS = fix_threads()

from benchmarks.campaign import SEED, generate_missions, plan_case, prepare_data_dir  # noqa: E402


def _burn(stop: Any) -> None:
    """A busy loop until ``stop`` is set (one core's worth of load)."""
    x = 0
    while not stop.is_set():
        for i in range(20000):
            x = (x + i * i) % 1000003


def _plan_all(cases: list[Any], data_dir: Path) -> list[dict[str, Any]]:
    from api.service import new_planner

    planner = new_planner()  # the same sequence of cases on a fresh planner in both runs
    out = []
    for case in cases:
        res, outcome = plan_case(case, data_dir=data_dir, planner=planner)
        doc = outcome.document if outcome is not None else {}
        out.append({"name": case.name, "status": res.status, "iterations": res.iterations, "wall_s": res.wall_s,
                    "energy_J": (doc.get("energy_J") or {}).get("total")})
    return out


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="8 of the first 40 missions: the first 6 valid point-vehicle ones and 2 mUV routes")
    ap.add_argument("--n", type=int, default=None, help="the first n generated missions")
    ap.add_argument("--burners", type=int, default=os.cpu_count() or 2, help="busy-loop processes in the loaded run")
    args = ap.parse_args(argv)
    n = args.n if args.n is not None else 40
    cases = [c for c in generate_missions(n, SEED) if c.expect == "valid"]
    if args.quick and args.n is None:
        cases = ([c for c in cases if c.tags[0] == "point"][:6]
                 + [c for c in cases if c.tags[0] == "muv" and c.tags[1] == "route"][:2])
    data_dir = prepare_data_dir(Path(tempfile.mkdtemp(prefix="tidepath-load-")))
    t0 = time.perf_counter()
    idle = _plan_all(cases, data_dir)
    t_idle = time.perf_counter() - t0
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    burners = [ctx.Process(target=_burn, args=(stop,), daemon=True) for _ in range(args.burners)]
    for p in burners:
        p.start()
    try:
        t1 = time.perf_counter()
        loaded = _plan_all(cases, data_dir)
        t_loaded = time.perf_counter() - t1
    finally:
        stop.set()
        for p in burners:
            p.join(timeout=10)
            if p.is_alive():
                p.terminate()
    differ = [{"mission": a["name"], "idle": [a["status"], a["iterations"], a["energy_J"]],
               "loaded": [b["status"], b["iterations"], b["energy_J"]]}
              for a, b in zip(idle, loaded, strict=True)
              if a["status"] != b["status"] or a["iterations"] != b["iterations"]
              or (a["energy_J"] is not None and b["energy_J"] is not None
                  and abs(a["energy_J"] - b["energy_J"]) > 1e-9 * max(1.0, abs(a["energy_J"])))]
    ratios = [b["wall_s"] / a["wall_s"] for a, b in zip(idle, loaded, strict=True) if a["wall_s"] > 0.05]
    recs = [
        record("statuses idle vs loaded", f"plan_mission, {len(cases)} valid of the first {n} campaign missions, idle",
               [r["wall_s"] for r in idle], missions=len(cases), total_s=t_idle),
        record("statuses idle vs loaded", f"the same, {args.burners} busy-loop processes beside the planner",
               [r["wall_s"] for r in loaded], missions=len(cases), total_s=t_loaded,
               differing_missions=len(differ),
               median_wall_ratio_loaded_over_idle=statistics.median(ratios) if ratios else None,
               statuses=",".join(sorted({r["status"] for r in idle}))),
        {"case": "statuses idle vs loaded", "method": "missions whose status, iterations or energy differ",
         "differ": differ},
    ]
    print_records(recs[:2])
    for d in differ:
        print(f"  DIFFERS: {d}")
    print(f"threads {THREADS}; wrote {write_results('load', recs)}")
    return recs


if __name__ == "__main__":
    main(sys.argv[1:])
