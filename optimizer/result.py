"""The result of a plan: never an exception for a solve that did not converge.

A :class:`PlanResult` carries a status from a fixed table, a diagnosis when it failed,
the trajectory (states, controls, power, energy), costates and the optimality
certificate, and solver statistics. Plain data: it pickles and serialises to JSON.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from models.trajectory import Trajectory

Status = Literal[
    "optimal", "acceptable", "inaccurate", "bound_violated", "infeasible", "iteration_limit", "time_limit",
    "restoration_failed", "diverged", "invalid_problem", "error",
]

STATUS_MESSAGES: dict[str, str] = {
    "optimal": "converged to a local optimum within the requested tolerance",
    "acceptable": "converged to the acceptable (looser) tolerance only; verified like an optimal plan",
    "inaccurate": "converged, but the re-simulated controls miss the accuracy tolerance",
    "bound_violated": "converged, but the re-simulated trajectory leaves a bound",
    "infeasible": "no trajectory satisfies the constraints",
    "iteration_limit": "stopped at the iteration limit before converging",
    "time_limit": "stopped at the wall-time limit before converging",
    "restoration_failed": "the solver could not restore feasibility (likely infeasible)",
    "diverged": "the iterates diverged",
    "invalid_problem": "the problem evaluated to NaN or Inf",
    "error": "the solver stopped with an error",
}

IPOPT_STATUS: dict[str, Status] = {
    "Solve_Succeeded": "optimal",
    "Solved_To_Acceptable_Level": "acceptable",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "iteration_limit",
    "Maximum_CpuTime_Exceeded": "time_limit",
    "Maximum_WallTime_Exceeded": "time_limit",
    "Restoration_Failed": "restoration_failed",
    "Diverging_Iterates": "diverged",
    "Invalid_Number_Detected": "invalid_problem",
    "Search_Direction_Becomes_Too_Small": "acceptable",
}

FATROP_STATUS: dict[str, Status] = {
    "Fatrop_Solve_Succeeded": "optimal",
    "Fatrop_Maximum_Iterations_Exceeded": "iteration_limit",
    "Fatrop_Exception": "error",
}
"""FATROP's return flags as optimizer/transcription/fatrop_stage.py names them."""

SOLVER_STATUS: dict[str, Status] = {**IPOPT_STATUS, **FATROP_STATUS}

SUCCESS: frozenset[str] = frozenset({"optimal", "acceptable"})


@dataclass
class SolverStats:
    """What the solve cost."""

    method: str
    iterations: int = 0
    build_time_s: float = 0.0
    solve_time_s: float = 0.0
    n_variables: int = 0
    n_constraints: int = 0
    solver_status: str = ""
    reused_problem: bool = False
    refinements: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Certificate:
    """Pontryagin check of a solution (see optimizer/certificate.py for definitions)."""

    hamiltonian_mean: float = float("nan")
    hamiltonian_variation: float = float("nan")  # (max - min) / scale over the interval boundaries
    hamiltonian_variation_all: float = float("nan")  # the same including the end intervals
    hamiltonian_expected_constant: bool = False
    stationarity_residual: float = float("nan")  # max |dH/du| (projected at bounds), normalised
    costate_residual: float = float("nan")  # |lambda' + dH/dx| / scale
    transversality_residual: float | None = None
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {k: _plain(v) for k, v in self.__dict__.items()}


@dataclass
class PlanResult:
    """Outcome of one solve."""

    status: Status
    message: str
    objective: float
    trajectory: Trajectory | None
    stats: SolverStats
    costates: np.ndarray | None = None  # (N, nx) at trajectory.t_s
    certificate: Certificate | None = None
    diagnosis: list[str] = field(default_factory=list)
    accuracy: dict[str, Any] = field(default_factory=dict)
    verification: dict[str, Any] | None = None
    """optimizer.verification.VerificationReport.as_dict() of the returned plan (None: not verified)."""
    attempts: list[dict[str, Any]] = field(default_factory=list)
    """The convergence ladder's attempts: strategy, status, iterations (optimizer/planner.py)."""
    objective_terms: dict[str, float] = field(default_factory=dict)
    warm: Any = None  # transcription-specific warm-start data (not serialised)

    @property
    def success(self) -> bool:
        return self.status in SUCCESS

    def energy_breakdown_J(self) -> dict[str, float]:
        return self.trajectory.energy_breakdown_J() if self.trajectory is not None else {}

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary without the sampled series."""
        e = self.energy_breakdown_J()
        return {
            "status": self.status,
            "success": self.success,
            "message": self.message,
            "diagnosis": list(self.diagnosis),
            "objective": _plain(self.objective),
            "objective_terms": {k: _plain(v) for k, v in self.objective_terms.items()},
            "energy_J": {k: _plain(v) for k, v in e.items()},
            "energy_Wh": {k: _plain(v / 3600.0) for k, v in e.items()},
            "stats": {k: _plain(v) for k, v in self.stats.__dict__.items()},
            "certificate": self.certificate.as_dict() if self.certificate else None,
            "accuracy": {k: _plain(v) for k, v in self.accuracy.items()},
            "verification": _plain(self.verification) if self.verification is not None else None,
            "attempts": _plain(self.attempts),
        }


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v
