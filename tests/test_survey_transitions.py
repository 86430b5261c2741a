"""Survey transitions: which way round a turn goes, and what goes to the worker processes."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from missions.patterns import dubins_turn_rad
from missions.survey_planning import (
    _Context,
    _seed_arrays,
    _transition,
    for_workers,
    seed_chains,
    similar_shapes,
)
from models.catalog import build_vehicle
from optimizer.planner import PlanOptions
from optimizer.transcription.collocation import CollocationSettings


def _state(m, x: float, y: float, psi: float, speed: float = 1.0) -> np.ndarray:
    v = np.zeros(m.nx)
    v[m.position_index[0]], v[m.position_index[1]], v[m.heading_index] = x, y, psi
    v[m.surge_index] = speed
    return v


@pytest.mark.parametrize("psi_written", [3.10, 3.10 - 2 * math.pi])
def test_a_turn_ends_at_its_start_heading_plus_the_dubins_rotation(psi_written: float) -> None:
    # A U-turn onto the next line 60 m to the left (north of an eastward line) at a 30 m
    # radius: a left turn of about pi, however the next line's heading is written. Written as
    # -3.18 rad, the end constraint psi(T) = -3.18 would force a right turn the long way round.
    m = build_vehicle("abe")
    names = [s.name for s in m.states]
    x_from = _state(m, 0.0, 0.0, 0.02)
    final = {"x": 0.0, "y": 60.0, "psi": psi_written, "u_r": 1.0}
    tr = _transition(m, "turn0", x_from, final, 150.0, 0.0, 30.0)
    turn = tr.final["psi"] - x_from[names.index("psi")]
    assert turn == pytest.approx(3.08)
    assert tr.shape[1] == 1.0 and tr.shape[2] == pytest.approx(3.08)  # left, the signed turn
    # the same turn to the right: the rotation's sign follows the side of the next line
    right = _transition(m, "turn1", x_from, {**final, "y": -60.0}, 150.0, 0.0, 30.0)
    assert right.final["psi"] - 0.02 == pytest.approx(3.08 - 2 * math.pi)
    assert not similar_shapes(right.shape, tr.shape)
    assert final["psi"] == psi_written  # the caller's dict is not modified


def test_a_seed_keeps_its_heading_within_a_half_turn_of_the_new_start() -> None:
    # seeding turn k from turn k-2 moves the trajectory to the new start; a heading written a
    # whole turn apart is moved by whole turns, never by a fraction (that would change the turn)
    from types import SimpleNamespace

    m = build_vehicle("abe")
    ih = m.heading_index
    t = np.linspace(0.0, 150.0, 31)
    x = np.tile(_state(m, 5.0, 7.0, 0.0), (31, 1))
    x[:, ih] = np.linspace(-3.1, -3.1 + 3.0, 31)
    rep = SimpleNamespace(trajectory=SimpleNamespace(t_s=t, x=x, u=np.zeros((31, m.nu))))
    tr = _transition(m, "turn2", _state(m, 100.0, 0.0, 3.15), {"x": 100.0, "y": 60.0, "psi": 0.0}, 150.0, 0.0, 30.0)
    _, xs, _ = _seed_arrays(m, rep, tr)
    assert xs[0, ih] == pytest.approx(-3.1 + 2 * math.pi)
    assert xs[-1, ih] - xs[0, ih] == pytest.approx(3.0)  # the shape of the turn is kept
    assert xs[0, m.position_index[0]] == pytest.approx(100.0)


def test_the_worker_context_pickles_without_the_progress_display() -> None:
    # The CLI's progress display is a closure; a survey solved in worker processes must not
    # try to send it there (it failed: "Can't pickle local object '_progress.<locals>.show'").
    seen: list[int] = []

    def show(it: int, f: float) -> None:
        seen.append(it)

    opts = PlanOptions(collocation=CollocationSettings(intervals=40, iteration_callback=show))
    ctx = _Context(model=build_vehicle("abe"), current=None, constraints=None, radius_m=30.0, options=opts,
                   settings=None)
    with pytest.raises((AttributeError, pickle.PicklingError)):
        pickle.dumps(ctx)
    sent = pickle.loads(pickle.dumps(for_workers(ctx)))
    assert sent.options.collocation.iteration_callback is None
    assert sent.options.collocation.intervals == 40 and sent.radius_m == 30.0
    assert ctx.options.collocation.iteration_callback is show  # this process keeps its display


def test_dubins_rotation_of_a_turn_without_a_radius_limit() -> None:
    # no radius (0): toward the goal first, then onto the end heading (never a loop)
    assert abs(dubins_turn_rad((0, 0), 0.0, (0, 10), 3.1, 0.0)) < math.pi


def test_turns_that_drift_slowly_stay_in_one_chain() -> None:
    # the library survey's left U-turns drift from 3.36 to 2.94 rad and back (crab angles):
    # neighbours are similar, so they form one chain; a bin edge at 3.25 split them before
    turns = [3.36, 3.26, 3.12, 3.00, 2.94, 2.96, 3.05, 3.20]
    shapes = [("turn", 1.0, a, 60.0, 157.1) for a in turns]
    shapes.insert(3, ("turn", -1.0, -3.4, 60.0, 157.1))  # a right turn between them
    shapes.append(("turn", 1.0, 3.2, 80.0, 157.1))  # longer by a third: its own
    shapes.append(("recovery", 1.0, 3.2, 60.0, 157.1))  # another kind: its own
    assert seed_chains(shapes) == [[0, 1, 2, 4, 5, 6, 7, 8], [3], [9], [10]]


def test_a_survey_over_its_time_limit_is_not_optimal():
    """A survey that ends after the mission's time limit (campaign c0231: an ABE survey of
    3,117.5 s under a 3,035 s deadline was reported optimal) is bound_violated, with the numbers."""
    from types import SimpleNamespace

    import numpy as np

    from missions.survey_planning import _check_duration
    from optimizer.problem import Timing
    from optimizer.result import PlanResult, SolverStats

    def result(duration_s: float) -> PlanResult:
        return PlanResult(status="optimal", message="survey", objective=1.0,
                          trajectory=SimpleNamespace(t_s=np.array([10.0, 10.0 + duration_s])),
                          stats=SolverStats(method="survey"), verification={"passed": True, "failures": []})

    ocp = SimpleNamespace(timing=Timing(duration_s=2962.26, free=True, min_s=1.0, max_s=3035.0))
    late = result(3117.48)
    _check_duration(ocp, late, 600.0, 682.48)
    assert late.status == "bound_violated" and not late.verification["passed"]
    for text in ("3117.5 s", "3035 s by 82.5 s", "682.5 s of it, 600.0 s planned"):
        assert text in late.message
    assert late.diagnosis and late.verification["failures"][0].startswith("bounds: ")
    on_time = result(3035.0)
    _check_duration(ocp, on_time, 600.0, 600.0)
    assert on_time.status == "optimal" and on_time.verification["passed"] and not on_time.diagnosis
    fixed = result(3000.5)
    _check_duration(SimpleNamespace(timing=Timing(duration_s=3000.0)), fixed, 600.0, 600.5)
    assert fixed.status == "bound_violated"


def test_worker_processes_give_the_plan_of_this_process(monkeypatch: pytest.MonkeyPatch) -> None:
    """A short survey's transitions solved in two spawned worker processes (the context sent
    through a file) and in this process: the same statuses, iterations and energy, bit for bit."""
    import missions.survey_planning as sp
    from missions.build import build_ocp
    from missions.loader import parse_mission
    from missions.survey_planning import SurveySettings, plan_survey
    from optimizer.planner import Planner

    mission = parse_mission({
        "schema_version": "1", "name": "survey_4_legs", "vehicle": {"id": "abe"},
        "current": {"kind": "tidal", "amplitude_m_s": 0.08, "direction_deg": 20.0, "mean_m_s": 0.02},
        "start": {"x_m": -20.0, "y_m": -20.0, "heading_deg": 90.0},
        "timing": {"mode": "deadline", "deadline_s": 20000.0},
        "geometry": {"type": "survey", "polygon_m": [[0.0, 0.0], [200.0, 0.0], [200.0, 150.0], [0.0, 150.0]],
                     "line_spacing_m": 50.0, "orientation_deg": 90.0, "turn_radius_m": 25.0,
                     "survey_speed_m_s": 0.5, "depth_m": 100.0},
    })
    built = build_ocp(mission, data_dir=Path("."))
    # under pytest-xdist the main module has no file, where the planner keeps a survey in its own
    # process; spawned workers need none (they import what the context's pickle names)
    monkeypatch.setattr(sp, "_worker_count", lambda ss, n, n_chains: min(ss.workers, n_chains))
    runs = {w: plan_survey(built, Planner(), settings=SurveySettings(workers=w)) for w in (1, 2)}
    one, two = runs[1], runs[2]
    assert two.stats.extra["workers"] == 2 and one.stats.extra["workers"] == 1
    assert one.status == two.status == "optimal"
    assert one.stats.extra["transition_iterations"] == two.stats.extra["transition_iterations"]
    assert one.trajectory.total_energy_J == two.trajectory.total_energy_J
