"""A survey's leg timing keeps the whole survey inside the mission's time limit: the approach, the
turns, and the end (the final stop's slow-down on the last line, or the return to the start).
Campaign c0231: the timing had reserved twice the approach for both ends, the stop at the last
line's end took 155.2 s more than cruising it, and an ABE survey of 3,117.5 s under a 3,035 s
deadline came out. Here ABE in still water over the same 6-line polygon."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from api.service import plan_mission
from api.service.planning import build_ocp, validate_mission
from missions.survey_planning import SurveySettings, end_stop_m

SURVEY = {
    "schema_version": "1", "name": "deadline survey", "vehicle": {"id": "abe"},
    "start": {"x_m": 90.62, "y_m": -164.24, "heading_deg": 90.0},
    "geometry": {"type": "survey", "polygon_m": [[90.62, -126.35], [90.62, 93.4], [-117.76, 93.4], [-117.76, -126.35]],
                 "line_spacing_m": 37.89, "turn_radius_m": 15.44, "survey_speed_m_s": 0.581, "orientation_deg": 90,
                 "return_to_start": False, "altitude_m": 13.6},
}


def _mission(deadline_s: float, return_to_start: bool = False) -> dict:
    m = copy.deepcopy(SURVEY)
    m["timing"] = {"mode": "deadline", "deadline_s": deadline_s}
    m["geometry"]["return_to_start"] = return_to_start
    return m


def _layout(deadline_s: float, return_to_start: bool = False):
    """(built mission, the survey's laid-out duration: approach + legs + turns + end)."""
    b = build_ocp(validate_mission(_mission(deadline_s, return_to_start), None), data_dir=Path("."))
    legs = b.legs
    L, D = legs.lengths_m, legs.durations_s
    end = (b.ocp.final_duration_guess_s if return_to_start
           else end_stop_m(SurveySettings(), float(L[-1])) * float(D[-1]) / float(L[-1]))
    return b, float(b.ocp.waypoints[0].duration_guess_s + D.sum() + legs.turn_durations_s.sum() + end)


def test_a_loose_deadline_leaves_the_legs_at_the_still_water_optimum():
    b, total = _layout(5000.0)
    legs = b.legs
    v_star = (legs.hotel_power_W / (2.0 * legs.drag_coefficient_W_s3_m3)) ** (1.0 / 3.0)  # d/dv (k v^3 + P)/v = 0
    np.testing.assert_allclose(legs.timing.speeds_through_water_m_s, v_star, rtol=1e-4)
    assert total < 5000.0 - 2000.0


@pytest.mark.parametrize(("deadline_s", "return_to_start"), [(2550.0, False), (2750.0, True)])
def test_a_binding_deadline_holds_with_both_ends_reserved(deadline_s, return_to_start):
    # at the still-water optimum the survey takes 2,607 s (stop at the last line) or 2,811 s
    # (return to the start): both deadlines bind, and the old reserve (twice the approach) let
    # both run over
    _, free_total = _layout(5000.0, return_to_start)
    assert free_total > deadline_s + 50.0
    b, total = _layout(deadline_s, return_to_start)
    assert str(b.legs.timing.status).startswith("optimal")
    assert deadline_s - 1.0 <= total <= deadline_s + 1e-3  # uses the time it has, and no more
    v = b.legs.timing.speeds_through_water_m_s
    assert np.all(v <= b.legs.max_speed_m_s + 1e-9) and np.all(v >= b.legs.min_speed_m_s - 1e-9)


def test_the_planned_survey_ends_by_its_deadline():
    _, total = _layout(2550.0)
    out = plan_mission(_mission(2550.0))
    doc = out.document
    assert doc["status"] == "optimal", doc["message"]
    t = np.asarray(doc["trajectory"]["t_s"])
    assert t[-1] - t[0] <= 2550.0 + 1e-6
    assert t[-1] - t[0] == pytest.approx(total, abs=1e-3)  # the flown survey is the laid-out one
    tr = out.result.trajectory
    t_u, i = np.unique(tr.t_s, return_index=True)
    assert np.trapezoid(tr.power_W[i, 0], t_u) == pytest.approx(tr.total_energy_J, rel=5e-3)
