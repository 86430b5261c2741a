"""Baselines the direct-collocation solver is compared against (docs/models.md §1.4).

- :mod:`optimizer.baselines.sweep`: the source's forward-backward sweep (gradient method on
  the controls, costates integrated backward), penalty boundaries only.
- :mod:`optimizer.baselines.bvp`: the indirect method, the PMP two-point boundary-value
  problem solved by ``scipy.integrate.solve_bvp`` (controls eliminated in closed form).
- :mod:`optimizer.baselines.pmp`: the shared symbolic Pontryagin pieces.

What today's planners do, against which the optimum's energy saving is reported (issue 15,
docs/savings.md); import them from their modules:

- :mod:`optimizer.baselines.crabbed`: (a) the waypoint behaviour at the best constant speed
  through the water, heading crabbed against the current, and the shared re-simulation;
- :mod:`optimizer.baselines.shaped`: (b) ruckig-shaped legs along the straight line;
- :mod:`optimizer.baselines.savings`: the optimum, (a), (b) and (c) the time-optimal plan on
  one footing, the savings and why they are small.
"""

from optimizer.baselines.bvp import HamiltonianBVP, build_hamiltonian_bvp, solve_bvp_pmp, straight_line_guess
from optimizer.baselines.pmp import ClosedFormControl, PMPSystem, build_pmp
from optimizer.baselines.sweep import (
    SweepEvaluation,
    SweepIntegrationError,
    solve_sweep,
    sweep_gradient,
    sweep_objective,
)

__all__ = [
    "ClosedFormControl",
    "HamiltonianBVP",
    "PMPSystem",
    "SweepEvaluation",
    "SweepIntegrationError",
    "build_hamiltonian_bvp",
    "build_pmp",
    "solve_bvp_pmp",
    "solve_sweep",
    "straight_line_guess",
    "sweep_gradient",
    "sweep_objective",
]
