"""Issue 15: what the optimum saves against today's planners, in currents as strong as the vehicle.

The 24 strong-current missions of ``missions/library/strong_currents/`` (a jet crossing the path,
a drifting eddy, a reversing tide with a departure window, a double gyre; each at 50 % and 100 %
of the vehicle's top speed; mUV, ABE, Explorer100) and the same mUV fields flown by the point
vehicle (the kinematic reference with the mUV's top speed). For each: the energy optimum, (a)
the crabbed constant-speed waypoint behaviour at its best speed, (b) ruckig legs along the
straight line, (c) the time-optimal plan - every plan's controls re-simulated through the same
model and current (api.service.compare) - the saving of the optimum against each, and why it is
small where it is; for the tide, the best departure in the window against leaving at its start.
Writes one JSON per run (benchmarks/results/), and with ``--plots DIR`` a plot per case and the
Markdown table (``DIR/table.md``).

``--quick`` (the suite's smoke test, < 30 s): two point-vehicle cases with short searches.
The full run plans every case (minutes; ``--jobs 2`` runs the cases in two processes).
Limits are IPOPT iteration counts, never wall time.
"""

from __future__ import annotations

import argparse
import copy
import fnmatch
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from benchmarks.common import fix_threads, print_records, record, timed, write_results

THREADS = fix_threads()

from api.service.compare import compare_mission, compare_table, render_compare_png  # noqa: E402
from missions import LIBRARY_DIR  # noqa: E402
from missions.loader import safe_yaml_load  # noqa: E402
from models.errors import ModelInputError  # noqa: E402

STRONG_DIR = LIBRARY_DIR / "strong_currents"
QUICK = ("strong_point_jet_50", "strong_point_gyre_50")


def case_missions() -> dict[str, dict[str, Any]]:
    """Every case by name: the library's strong-current missions and their point-vehicle twins
    (the mUV missions with vehicle ``point``, whose top speed is the mUV's 0.35 m/s)."""
    out: dict[str, dict[str, Any]] = {}
    for path in sorted(STRONG_DIR.glob("strong_*.yaml")):
        doc = safe_yaml_load(path.read_text(encoding="utf-8"))
        out[doc["name"]] = doc
        if doc["vehicle"]["id"] == "muv":
            twin = copy.deepcopy(doc)
            twin["name"] = doc["name"].replace("_muv_", "_point_")
            twin["vehicle"] = {"id": "point"}
            twin["description"] = doc["description"].replace("muv ", "point vehicle (mUV top speed) ", 1)
            out[twin["name"]] = twin
    return out


def run_case(name: str, doc: dict[str, Any], quick: bool, plots: str | None) -> dict[str, Any]:
    """One case: the comparison, as a benchmark record (and its plot)."""
    (t,), res = timed(lambda: compare_mission(doc, data_dir=STRONG_DIR, mission_dir=STRONG_DIR, quick=quick),
                      1, warmup=0)
    rows = {r["name"]: r for r in res["rows"]}
    rec = record("savings", name, [t], vehicle=res["vehicle"], optimum_status=res["optimum_status"],
                 optimum_J=rows["optimum"]["energy_J"], hotel_share=res["hotel_share"],
                 current_variation_m_s=res["current_variation_m_s"], top_speed_m_s=res["top_speed_m_s"])
    for key in ("crabbed_constant_speed", "ruckig_legs", "time_optimal"):
        r = rows[key]
        rec[f"{key}_J"] = r["energy_J"]
        rec[f"{key}_status"] = r["status"]
        rec[f"saving_vs_{key}"] = r["saving_rel"]
        if r["status"] == "unreachable":
            rec[f"{key}_closest_approach_m"] = r["closest_approach_m"]
        if r.get("why_small"):
            rec[f"why_small_vs_{key}"] = r["why_small"]
    dep = res.get("departure")
    if dep:
        rec["best_departure_s"] = dep["best_departure_s"]
        rec["free_departure_J"] = dep["energy_at_best_J"]
        rec["departure_saving_rel"] = dep["energy_saving_rel"]
    rec["table"] = compare_table(res)
    if plots:
        out = Path(plots)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{name}.png").write_bytes(render_compare_png(res))
    return rec


def _run(args: tuple[str, dict[str, Any], bool, str | None]) -> dict[str, Any]:
    """One case; an error is a record that says so (the other cases still run)."""
    try:
        rec = run_case(*args)
    except (ModelInputError, RuntimeError, ValueError) as exc:  # reported in the record and the table
        rec = record("savings", args[0], [], error=f"{type(exc).__name__}: {exc}", table="")
    print(f"  done {args[0]}: " + ("error " + rec["error"] if "error" in rec else
                                   f"optimum {rec['optimum_status']}"), flush=True)
    if args[3]:  # each case's record as it finishes (a long run's partial results survive)
        with open(Path(args[3]) / "records.jsonl", "a", encoding="utf-8") as fh:
            fh.write(json.dumps(rec, default=float) + "\n")
    return rec


def summary_table(recs: list[dict[str, Any]]) -> str:
    """The savings table (Markdown): one row per case."""
    def pct(v: Any) -> str:
        return "-" if v is None else f"{100 * v:.1f}"

    def e(rec: dict[str, Any], key: str) -> str:
        v = rec.get(f"{key}_J")
        if v is not None:
            return f"{v:.4g}"
        st = rec.get(f"{key}_status")
        ca = rec.get(f"{key}_closest_approach_m") if st == "unreachable" else None
        return f"{st}" + (f" (closest {ca:.3g} m)" if ca is not None else "")

    lines = ["| case | optimum J | (a) crabbed J | saving % | (b) ruckig J | saving % | (c) time-opt J | saving % | "
             "free departure | why small |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in recs:
        if "error" in r:
            lines.append(f"| {r['method']} | error: {r['error'][:120]} |  |  |  |  |  |  |  |  |")
            continue
        opt = f"{r['optimum_J']:.4g}" if r.get("optimum_J") is not None else r.get("optimum_status", "")
        dep = "-"
        if r.get("departure_saving_rel") is not None:
            dep = f"{pct(r['departure_saving_rel'])} % (leave at {r['best_departure_s']:.0f} s)"
        tags = {"crabbed_constant_speed": "(a)", "ruckig_legs": "(b)", "time_optimal": "(c)"}
        whys: dict[str, list[str]] = {}
        for key, tag in tags.items():
            if r.get(f"why_small_vs_{key}"):
                whys.setdefault(r[f"why_small_vs_{key}"], []).append(tag)
        why = "; ".join(f"{' '.join(t)}: {w}" for w, t in whys.items())
        lines.append(f"| {r['method']} | {opt} | {e(r, 'crabbed_constant_speed')} | "
                     f"{pct(r.get('saving_vs_crabbed_constant_speed'))} | {e(r, 'ruckig_legs')} | "
                     f"{pct(r.get('saving_vs_ruckig_legs'))} | {e(r, 'time_optimal')} | "
                     f"{pct(r.get('saving_vs_time_optimal'))} | {dep} | {why} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="two point-vehicle cases, short searches (< 30 s)")
    ap.add_argument("--only", default=None, help="run the cases whose name matches this glob")
    ap.add_argument("--jobs", type=int, default=1, help="cases in this many processes")
    ap.add_argument("--plots", default=None, help="directory for a plot per case and table.md")
    ap.add_argument("--short-searches", action="store_true",
                    help="the baselines' short 1-D searches (3 grid points, 2 refinements) for every case")
    args = ap.parse_args(argv)
    cases = case_missions()
    order = {"point": 0, "muv": 1, "explorer100": 2, "abe": 3}  # the quick vehicles first
    names = list(QUICK) if args.quick else sorted(cases, key=lambda n: (order.get(n.split("_")[1], 9), n))
    if args.only:
        names = [n for n in names if fnmatch.fnmatch(n, args.only)]
    work = [(n, cases[n], args.quick or args.short_searches, args.plots) for n in names]
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            recs = list(pool.map(_run, work))
    else:
        recs = [_run(w) for w in work]
    table = summary_table(recs)
    if args.plots:
        Path(args.plots, "table.md").write_text(table + "\n" + "\n".join(r["table"] for r in recs), encoding="utf-8")
    for r in recs:
        r.pop("table", None)
    print_records(recs)
    print(table)
    print(f"threads {THREADS}; wrote {write_results('savings' + ('_quick' if args.quick else ''), recs)}")
    return recs


if __name__ == "__main__":
    main(sys.argv[1:])
