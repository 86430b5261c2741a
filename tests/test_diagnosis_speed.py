"""A failure's speed argument uses the time the mission allows, never the failed iterate's."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from missions.build import build_ocp
from missions.loader import parse_mission
from optimizer.diagnosis import explain_failure

# campaign case c0039: 111.2 m of route in a 113 s deadline for a 2.22 m/s vehicle (reachable)
ROUTE = {"schema_version": "1", "name": "c0039_explorer100_route", "vehicle": {"id": "explorer100"},
         "current": {"kind": "uniform", "east_m_s": 0.1277, "north_m_s": 0.0878},
         "start": {"heading_deg": 34.5}, "timing": {"mode": "deadline", "deadline_s": 113.0},
         "objective": {"kind": "energy"},
         "geometry": {"type": "route", "goal": {"x_m": 65.37, "y_m": 60.26, "heading_deg": 101.7, "rest": False},
                      "waypoints": [{"x_m": 14.55, "y_m": 10.0, "arrive_after_s": 0.0, "arrive_before_s": 37.8},
                                    {"x_m": 52.81, "y_m": 24.11, "arrive_after_s": 27.6},
                                    {"x_m": 72.06, "y_m": 27.8, "arrive_after_s": 59.2,
                                     "arrive_before_s": 99.0}]}}


def _notes(mission: dict, t_end_s: float, tmp: Path) -> list[str]:
    ocp = build_ocp(parse_mission(mission), data_dir=tmp).ocp
    n = 11
    x = np.tile(ocp.start_vector(), (n, 1))
    u = np.zeros((n, ocp.model.nu))
    return explain_failure(ocp, x, u, np.linspace(0.0, t_end_s, n), 2.22)


def test_a_reachable_route_gets_no_speed_argument_from_a_collapsed_iterate(tmp_path: Path) -> None:
    # the failed solve returned a point whose durations had collapsed to 1 s in all; the old
    # note read "the mission needs 111 m/s over ground on average (111.2 m in 1 s)"
    notes = _notes(ROUTE, 1.0, tmp_path)
    assert not any("over ground" in s for s in notes), notes


def test_a_deadline_too_short_is_named_with_its_own_numbers(tmp_path: Path) -> None:
    short = {**ROUTE, "timing": {"mode": "deadline", "deadline_s": 55.0}}
    short["geometry"] = {**ROUTE["geometry"], "waypoints": [
        {k: v for k, v in w.items() if not k.startswith("arrive")} for w in ROUTE["geometry"]["waypoints"]]}
    notes = [s for s in _notes(short, 1.0, tmp_path) if "over ground" in s]
    assert len(notes) == 1 and "in 55 s" in notes[0] and "111.2 m" in notes[0], notes
    assert "2.02 m/s" in notes[0]  # 111.2 m / 55 s, 91 % of 2.22 m/s
