"""Write the strong-current missions of the savings study (issue 15; docs/savings.md).

Four fields x two strengths x three vehicles = 24 transits, each a straight-line transit east
from (0, 0) to (D, 0) m (x east, y north) with a deadline, energy objective:

- ``jet``: a Gaussian jet flowing north across the path at x = D/2, 1/e half-width D/8;
- ``eddy``: a Lamb-Oseen eddy (core D/6) starting at (D/2, -D/4), counter-clockwise, drifting
  north at 10 % of the vehicle's top speed, so it crosses the path during the transit;
- ``tide``: a rectilinear M2 tide along the path (phase 4 pi / 3: at t = 0 it runs against the
  vehicle at half its amplitude, slack at 1.04 h, flood peak at 4.14 h), with a departure window
  [0, 4 h]: when to leave matters;
- ``gyre``: the double gyre (Shadden et al. 2005; epsilon 0.1, M2 frequency) sized so the path
  runs at y' = 0.3 from x' = 0.2 to 1.8 across both gyres; its nominal peak pi A is the stated
  strength (the time-varying part adds up to 20 % near the walls).

Strength: the field's peak speed at 50 % and 100 % of the vehicle's top steady speed through
the water (``Planner.top_speed``: mUV 0.350 m/s, ABE 2.588 m/s, Explorer100 2.220 m/s with the
catalogue's default bounds). Distances: mUV 200 m, ABE 1 km, Explorer100 2 km; deadline
3 D / v_top. The mUV and ABE stop at the goal (rest); the Explorer100 passes it at speed (its
propeller runs forward only: docs/models.md §4). The goal heading is left free so a crabbing
vehicle may arrive crabbed.

Run from the repository root: ``.venv/bin/python missions/library/strong_currents/make_strong_missions.py``.
The files are in a subfolder so the library's own tests (which plan every top-level mission)
do not plan them; benchmarks/bench_savings.py and tests/test_savings*.py do.
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
M2_PERIOD_S = 12.4206012 * 3600.0

VEHICLES = {  # id: (distance m, top steady speed m/s, rest at the goal)
    "muv": (200.0, 0.350, True),
    "abe": (1000.0, 2.588, True),
    "explorer100": (2000.0, 2.220, False),
}
FRACTIONS = {"50": 0.5, "100": 1.0}


def current(kind: str, D: float, U: float, v_top: float) -> dict:
    """The field of one case (peak speed U m/s) for a path (0, 0) -> (D, 0)."""
    if kind == "jet":
        return {"kind": "jet", "peak_m_s": U, "width_m": D / 8.0, "x_m": D / 2.0, "y_m": 0.0, "direction_deg": 90.0}
    if kind == "eddy":
        return {"kind": "drifting_vortex", "x_m": D / 2.0, "y_m": -D / 4.0, "core_radius_m": D / 6.0,
                "peak_speed_m_s": U, "drift_east_m_s": 0.0, "drift_north_m_s": round(0.1 * v_top, 6)}
    if kind == "tide":
        return {"kind": "tidal", "amplitude_m_s": U, "direction_deg": 0.0, "phase_rad": round(4.0 * math.pi / 3.0, 9)}
    if kind == "gyre":
        Lg = D / 1.6
        return {"kind": "double_gyre", "amplitude_m_s": round(U / math.pi, 9), "length_m": Lg, "epsilon": 0.1,
                "x0_m": -0.2 * Lg, "y0_m": -0.3 * Lg}
    raise ValueError(kind)


DESCRIPTIONS = {
    "jet": "a Gaussian jet flowing north across the path at mid-way",
    "eddy": "a Lamb-Oseen eddy drifting north across the path",
    "tide": "a reversing M2 tide along the path, departure free within [0, 4 h]",
    "gyre": "a double gyre across the path",
}


def mission(vid: str, kind: str, pct: str) -> dict:
    D, v_top, rest = VEHICLES[vid]
    U = FRACTIONS[pct] * v_top
    T = round(3.0 * D / v_top, 1)
    timing: dict = {"mode": "deadline", "deadline_s": T, "duration_s": round(0.6 * T, 1)}
    if kind == "tide":
        timing["departure_window_s"] = [0.0, 14400.0]
    return {
        "schema_version": "1",
        "name": f"strong_{vid}_{kind}_{pct}",
        "description": f"{vid} {D:g} m transit east through {DESCRIPTIONS[kind]}, peak {U:.4g} m/s = {pct} % of "
                       f"its top speed, deadline {T:g} s, energy objective (issue 15 savings case).",
        "vehicle": {"id": vid},
        "current": current(kind, D, U, v_top),
        "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
        "timing": timing,
        "objective": {"kind": "energy"},
        "geometry": {"type": "transit", "goal": {"x_m": D, "y_m": 0.0, "rest": rest}},
    }


def main() -> list[Path]:
    out = []
    for vid in VEHICLES:
        for kind in DESCRIPTIONS:
            for pct in FRACTIONS:
                doc = mission(vid, kind, pct)
                path = HERE / f"{doc['name']}.yaml"
                head = ("# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that "
                        "script, not this file.\n")
                path.write_text(head + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
                out.append(path)
    return out


if __name__ == "__main__":
    for p in main():
        print(p.name)
