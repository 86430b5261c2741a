"""Run every benchmark case on this machine and write one JSON file and a Markdown table.

`make bench` (or `tidepath bench`) runs the full suite; `make bench-quick` a reduced set in
under two minutes, which CI runs as a smoke test: it checks the suite runs and its records
are well formed, never absolute times. Thread counts are fixed to one and recorded.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import math
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from benchmarks.common import fix_threads, machine

THREADS = fix_threads()

CASES: tuple[tuple[str, str], ...] = (
    ("1 source mUV problem, four methods", "benchmarks.bench_muv_source"),
    ("2 scaling with mesh and mission length", "benchmarks.bench_scaling"),
    ("3 currents and baselines", "benchmarks.bench_currents"),
    ("3 library missions: saving over ruckig legs", "benchmarks.bench_library_savings"),
    ("5 MPC step latency", "benchmarks.bench_mpc"),
    ("5 ruckig shaping throughput", "benchmarks.bench_shaping"),
    ("6 closed-form problems", "benchmarks.bench_analytic"),
    ("10 peers: the same mUV problem in rockit", "benchmarks.bench_peers"),
    ("10 NLP build and solve cost", "benchmarks.bench_build"),
    ("10 the same statuses on a loaded and an idle machine", "benchmarks.bench_load"),
    ("10 surveys: the library survey, 128 legs, randomized surveys", "benchmarks.bench_surveys"),
    ("12 API throughput and latency at 30 clients", "benchmarks.bench_api"),
    ("14 batch on Dask: scaling, overhead, cache", "benchmarks.bench_batch"),
    ("15 savings against today's planners in strong currents", "benchmarks.bench_savings"),
)
REQUIRED = ("case", "method")


def check_record(rec: dict[str, Any], where: str) -> None:
    """A record names its case and method; any timing fields are finite and non-negative."""
    for k in REQUIRED:
        if not isinstance(rec.get(k), str) or not rec[k]:
            raise ValueError(f"{where}: record without '{k}': {rec}")
    for k in ("median_s", "min_s", "max_s"):
        if k in rec and not (isinstance(rec[k], int | float) and math.isfinite(rec[k]) and rec[k] >= 0):
            raise ValueError(f"{where}: {k} = {rec[k]!r} must be a finite time >= 0")


def markdown(records: list[dict[str, Any]], info: dict[str, Any]) -> str:
    lines = [f"# tidepath benchmarks, {info['date']} on {info['host']}", "",
             f"CPU: {info['cpu']} ({info['cores']} cores); threads: {info['threads']}; "
             f"versions: {info['versions']}", "",
             "| case | method | median s | min s | max s | notes |", "|---|---|---|---|---|---|"]
    for r in records:
        notes = ", ".join(f"{k}={_fmt(v)}" for k, v in r.items()
                          if k not in ("case", "method", "median_s", "min_s", "max_s", "history_sampled")
                          and not isinstance(v, list | dict))
        lines.append(f"| {r['case']} | {r['method']} | {_fmt(r.get('median_s'))} | {_fmt(r.get('min_s'))} | "
                     f"{_fmt(r.get('max_s'))} | {notes} |")
    return "\n".join(lines) + "\n"


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="reduced set, under two minutes")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = ap.parse_args(argv)
    records: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for k, (title, module) in enumerate(CASES, start=1):
        print(f"== [{k}/{len(CASES)}, {time.perf_counter() - t0:.0f} s] {title} ({module})", flush=True)
        mod = importlib.import_module(module)
        if "quick" in inspect.signature(mod.main).parameters:
            recs = mod.main(quick=args.quick)
        else:
            recs = mod.main(["--quick"] if args.quick else [])
        for rec in recs:
            check_record(rec, module)
        records.extend(recs)
    info = machine()
    info["wall_time_s"] = time.perf_counter() - t0
    info["quick"] = args.quick
    args.out.mkdir(parents=True, exist_ok=True)
    stem = f"{datetime.now(UTC).strftime('%Y-%m-%d')}-{info['host']}" + ("-quick" if args.quick else "")
    path = args.out / f"{stem}.json"
    path.write_text(json.dumps({"machine": info, "records": records}, indent=1, default=float) + "\n")
    (args.out / f"{stem}.md").write_text(markdown(records, info))
    print()
    print(markdown(records, info))
    print(f"wrote {path} and {stem}.md ({info['wall_time_s']:.0f} s)")
    return path


if __name__ == "__main__":
    main(sys.argv[1:])
