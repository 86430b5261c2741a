"""The optimal-control problem, stated apart from how it is solved.

An :class:`OCP` names a model (models/), a current field, boundary conditions, bounds,
path constraints, timing and an objective. Transcriptions (collocation, multiple
shooting) and the indirect baselines (sweep, BVP) all read the same OCP, so the methods
can be compared on one problem. Plain data except for the model and field objects, which
are themselves rebuilt from plain data (catalogue id + overrides, field spec).

Frames: positions in the local plan frame, x east, y north (m); headings from east,
counter-clockwise (rad). Times in s from the mission start ``t0_s``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from models.base import DynamicsModel
from models.currents.base import CurrentField
from models.errors import ModelInputError

BoundaryMode = Literal["hard", "penalty"]


@dataclass(frozen=True)
class Boundary:
    """Target values for some states at one end of the horizon.

    ``mode="hard"`` makes each given state an equality constraint; ``"penalty"`` adds
    ``weights[name] * (x - value)^2`` to the objective, as the source did (docs/models.md §1.4).
    States not named are free.
    """

    values: Mapping[str, float]
    mode: BoundaryMode = "hard"
    weights: Mapping[str, float] = field(default_factory=dict)

    def validate(self, model: DynamicsModel, where: str) -> None:
        for name, v in self.values.items():
            model.state_index(name)
            if not np.isfinite(v):
                raise ModelInputError(f"{where}.{name}", v, "must be finite")
        if self.mode not in ("hard", "penalty"):
            raise ModelInputError(f"{where}.mode", self.mode, "must be 'hard' or 'penalty'")
        if self.mode == "penalty":
            for name in self.values:
                w = self.weights.get(name)
                if w is None or not np.isfinite(w) or w < 0:
                    raise ModelInputError(f"{where}.weights.{name}", w, "must be given and >= 0 for penalty mode")


@dataclass(frozen=True)
class Objective:
    """J = w_effort int r sum u_i^2 dt + w_energy E_elec + w_time T (+ boundary penalties).

    ``effort_weight`` is the source's r; ``effort_controls`` picks the controls in the
    effort proxy (default: all). Energy is the electrical energy of docs/models.md §5 in J.
    """

    effort_weight: float = 0.0
    energy_weight: float = 0.0
    time_weight: float = 0.0
    effort_controls: tuple[str, ...] | None = None
    track_speed: tuple[tuple[float, float], ...] | None = None
    """Reference speed profile ((t_s, speed_m_s), ...) for velocity-track missions: adds
    track_weight * (surge - v_ref(t))^2 to the running cost (v_ref linear in t)."""
    track_weight: float = 0.0

    @staticmethod
    def effort(r: float = 1.0) -> Objective:
        return Objective(effort_weight=r)

    @staticmethod
    def energy() -> Objective:
        return Objective(energy_weight=1.0)

    @staticmethod
    def time() -> Objective:
        return Objective(time_weight=1.0)

    @property
    def name(self) -> str:
        parts = [n for n, w in (("effort", self.effort_weight), ("energy", self.energy_weight),
                                ("time", self.time_weight), ("track", self.track_weight)) if w]
        return "+".join(parts) or "none"

    def validate(self) -> None:
        for name in ("effort_weight", "energy_weight", "time_weight", "track_weight"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ModelInputError(f"objective.{name}", v, "must be finite and >= 0")
        if self.track_speed is not None:
            ts = [p[0] for p in self.track_speed]
            if len(ts) < 2 or any(b <= a for a, b in zip(ts, ts[1:], strict=False)):
                raise ModelInputError("objective.track_speed", ts[:5], "needs >= 2 points with increasing times")


@dataclass(frozen=True)
class KeepOutCircle:
    """Stay at least ``radius_m`` (plus margin) from ``center_m`` (east, north)."""

    center_m: tuple[float, float]
    radius_m: float

    def validate(self, where: str) -> None:
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise ModelInputError(f"{where}.radius_m", self.radius_m, "must be > 0 m")


@dataclass(frozen=True)
class KeepOutPolygon:
    """Stay outside a convex polygon (vertices counter-clockwise, east/north m)."""

    vertices_m: tuple[tuple[float, float], ...]

    def validate(self, where: str) -> None:
        validate_convex_ccw(self.vertices_m, where)


@dataclass(frozen=True)
class OperatingArea:
    """Stay inside a convex polygon at least ``margin_m`` from its boundary."""

    vertices_m: tuple[tuple[float, float], ...]
    margin_m: float = 0.0

    def validate(self, where: str) -> None:
        validate_convex_ccw(self.vertices_m, where)
        if not (np.isfinite(self.margin_m) and self.margin_m >= 0):
            raise ModelInputError(f"{where}.margin_m", self.margin_m, "must be >= 0 m")


@dataclass(frozen=True, eq=False)
class LandKeepOut:
    """Stay at least ``margin_m`` from an obstacle field (land, shallow seabed): its signed
    distance (models/obstacles.py, a lower bound of the true distance) >= margin_m."""

    obstacle: Any
    """A models.obstacles.ObstacleField."""
    margin_m: float = 0.0

    def validate(self, where: str) -> None:
        if not (np.isfinite(self.margin_m) and self.margin_m >= 0):
            raise ModelInputError(f"{where}.margin_m", self.margin_m, "must be >= 0 m")

    def key(self) -> tuple:
        """What an NLP built with it depends on (the field is baked in as constants)."""
        return (self.obstacle.digest(), float(self.margin_m))


def depth_index(model: DynamicsModel) -> int | None:
    """Index of the model's depth state (m, positive down), or None for a planar model. A model
    with depth declares the state's name as ``options["depth_state"]`` (docs/depth.md §2)."""
    name = model.options.get("depth_state")
    return model.state_index(name) if isinstance(name, str) else None


@dataclass(frozen=True, eq=False)
class AltitudeBand:
    """Hold the altitude above the seabed, seabed_depth(x, y) - depth, within [min_m, max_m]
    at every collocation point (docs/depth.md §3); needs a vehicle with a depth state."""

    seabed: Any
    """A models.seabed.SeabedSurface (seabed depth, m positive down, a B-spline of x, y)."""
    min_m: float
    max_m: float

    def validate(self, where: str) -> None:
        if not (np.isfinite(self.min_m) and np.isfinite(self.max_m) and 0.0 <= self.min_m <= self.max_m):
            raise ModelInputError(f"{where}.band_m", (self.min_m, self.max_m),
                                  "must be finite with 0 <= min <= max (m above the seabed)")

    def key(self) -> tuple:
        """What an NLP built with it depends on (the seabed is baked in; the band is a row bound)."""
        return (self.seabed.digest(), float(self.min_m), float(self.max_m))


def validate_convex_ccw(vertices: Sequence[Sequence[float]], where: str) -> None:
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise ModelInputError(f"{where}.vertices_m", np.shape(v), "must be at least 3 (east, north) pairs")
    if not np.all(np.isfinite(v)):
        raise ModelInputError(f"{where}.vertices_m", "non-finite", "must be finite")
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if np.any(cross <= 0):
        i = int(np.argmin(cross))
        raise ModelInputError(f"{where}.vertices_m[{(i + 1) % len(v)}]", v[(i + 1) % len(v)].tolist(),
                              "makes the polygon non-convex or clockwise (must be convex, counter-clockwise)")


def halfplanes(vertices: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals n_i and offsets b_i: inside is n_i . p <= b_i for all i."""
    v = np.asarray(vertices, dtype=float)
    e = np.roll(v, -1, axis=0) - v
    n = np.column_stack([e[:, 1], -e[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, v)


@dataclass(frozen=True)
class PathConstraints:
    """Limits along the whole trajectory.

    Bounds given here tighten the model's own (never loosen them). ``max_speed_m_s``
    bounds the speed through the water (the model's surge state, or |v| of the point
    vehicle); ``max_power_W`` bounds total electrical power.
    """

    control_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    state_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    max_power_W: float | None = None
    max_speed_m_s: float | None = None
    min_speed_m_s: float | None = None
    keep_out: tuple[KeepOutCircle | KeepOutPolygon, ...] = ()
    operating_area: OperatingArea | None = None
    min_turn_radius_m: float | None = None
    """Turns no tighter than this radius: |turn rate| R <= speed through the water (with a
    0.02 m/s floor, so the vehicle may still turn slowly from rest); vehicles with a heading."""
    land: LandKeepOut | None = None
    """Land and shallow seabed kept out with a margin (from the current file's masked cells
    and/or a bathymetry grid)."""
    altitude: AltitudeBand | None = None
    """Altitude above a seabed surface held within a band (vehicles with a depth state)."""

    def validate(self, model: DynamicsModel) -> None:
        for name, (lo, hi) in self.control_bounds.items():
            model.control_index(name)
            if not lo <= hi:
                raise ModelInputError(f"limits.controls.{name}", (lo, hi), "lower bound must be <= upper bound")
        for name, (lo, hi) in self.state_bounds.items():
            model.state_index(name)
            if not lo <= hi:
                raise ModelInputError(f"limits.states.{name}", (lo, hi), "lower bound must be <= upper bound")
        if self.min_turn_radius_m is not None:
            if not (np.isfinite(self.min_turn_radius_m) and self.min_turn_radius_m > 0):
                raise ModelInputError("limits.min_turn_radius_m", self.min_turn_radius_m, "must be > 0 m")
            if model.heading_index is None or model.surge_index is None:
                raise ModelInputError("limits.min_turn_radius_m", self.min_turn_radius_m,
                                      f"needs a vehicle with a heading and a surge speed; {model.id} has none")
        for name in ("max_power_W", "max_speed_m_s", "min_speed_m_s"):
            v = getattr(self, name)
            if v is not None and (not np.isfinite(v) or v < 0):
                raise ModelInputError(f"limits.{name}", v, "must be finite and >= 0")
        for i, k in enumerate(self.keep_out):
            k.validate(f"limits.keep_out[{i}]")
        if self.operating_area is not None:
            self.operating_area.validate("limits.operating_area")
        if self.land is not None:
            if model.position_index is None:
                raise ModelInputError("limits.land", self.land.obstacle.label,
                                      f"needs a vehicle with a position; {model.id} has none")
            self.land.validate("limits.land")
        if self.altitude is not None:
            if depth_index(model) is None or model.position_index is None:
                raise ModelInputError("limits.altitude", self.altitude.seabed.label,
                                      f"needs a vehicle with a position and a depth state; {model.id} has none")
            self.altitude.validate("limits.altitude")


@dataclass(frozen=True)
class Timing:
    """Fixed duration, or free duration within [min_s, max_s] (a deadline is max_s)."""

    duration_s: float | None = 300.0
    free: bool = False
    min_s: float = 1.0
    max_s: float | None = None

    def validate(self) -> None:
        if not self.free:
            if self.duration_s is None or not np.isfinite(self.duration_s) or self.duration_s <= 0:
                raise ModelInputError("timing.duration_s", self.duration_s, "must be > 0 s for a fixed duration")
        else:
            if self.max_s is None or not np.isfinite(self.max_s) or self.max_s <= self.min_s:
                raise ModelInputError("timing.max_s", self.max_s, f"must be finite and > min_s = {self.min_s} s")
            if self.min_s <= 0:
                raise ModelInputError("timing.min_s", self.min_s, "must be > 0 s")

    def guess_s(self) -> float:
        if not self.free:
            return float(self.duration_s)  # type: ignore[arg-type]
        if self.duration_s is not None:
            return float(np.clip(self.duration_s, self.min_s, self.max_s))
        return float(0.5 * (self.min_s + self.max_s))  # type: ignore[operator]


@dataclass(frozen=True)
class Waypoint:
    """A position the vehicle must pass, ending a phase of the trajectory.

    The trajectory is split into phases at the waypoints; each phase has its own duration
    (a decision variable), so the passage time is free within ``window_s`` (absolute
    times from the mission start, seconds; either end may be None). ``duration_guess_s``
    seeds the phase that ends here (e.g. from the convex leg timing); ``intervals`` is its
    mesh size (None: proportional to the guess).
    """

    position_m: tuple[float, float]
    window_s: tuple[float | None, float | None] | None = None
    duration_guess_s: float | None = None
    intervals: int | None = None

    def validate(self, where: str) -> None:
        if len(self.position_m) != 2 or not all(np.isfinite(v) for v in self.position_m):
            raise ModelInputError(f"{where}.position_m", self.position_m, "must be two finite numbers (east, north) m")
        if self.window_s is not None:
            lo, hi = self.window_s
            if lo is not None and hi is not None and hi < lo:
                raise ModelInputError(f"{where}.window_s", self.window_s, "arrival window ends before it starts")
        if self.duration_guess_s is not None and not (np.isfinite(self.duration_guess_s) and self.duration_guess_s > 0):
            raise ModelInputError(f"{where}.duration_guess_s", self.duration_guess_s, "must be > 0 s")
        if self.intervals is not None and not 1 <= self.intervals <= 2000:
            raise ModelInputError(f"{where}.intervals", self.intervals, "must be between 1 and 2000")


@dataclass(frozen=True, eq=False)
class OCP:
    """An optimal-control problem for one vehicle in one current field."""

    model: DynamicsModel
    initial: Boundary
    final: Boundary
    objective: Objective
    timing: Timing = field(default_factory=Timing)
    current: CurrentField | None = None
    constraints: PathConstraints = field(default_factory=PathConstraints)
    t0_s: float = 0.0
    name: str = "ocp"
    waypoints: tuple[Waypoint, ...] = ()
    final_duration_guess_s: float | None = None
    """Guess of the last phase (waypoint to goal) when there are waypoints."""

    def validate(self) -> OCP:
        """Check every field against the model; returns self so calls chain."""
        for i, wp in enumerate(self.waypoints):
            wp.validate(f"route.waypoints[{i}]")
        if self.waypoints and self.model.position_index is None:
            raise ModelInputError("route.waypoints", len(self.waypoints),
                                  f"need a model with a position; {self.model.id} has none")
        self.initial.validate(self.model, "start")
        self.final.validate(self.model, "goal")
        self.objective.validate()
        self.timing.validate()
        self.constraints.validate(self.model)
        if self.timing.free and self.objective.time_weight == 0 and self.objective.energy_weight == 0 \
                and self.objective.effort_weight > 0:
            # With free time and only an effort cost, the optimum stretches time to its bound;
            # that is allowed but worth knowing: not an error.
            pass
        return self

    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x_lb, x_ub, u_lb, u_ub): the model's bounds tightened by the path constraints."""
        m = self.model
        x_lb, x_ub = np.array(m.x_lb, float), np.array(m.x_ub, float)
        u_lb, u_ub = np.array(m.u_lb, float), np.array(m.u_ub, float)
        for name, (lo, hi) in self.constraints.state_bounds.items():
            i = m.state_index(name)
            x_lb[i], x_ub[i] = max(x_lb[i], lo), min(x_ub[i], hi)
        for name, (lo, hi) in self.constraints.control_bounds.items():
            i = m.control_index(name)
            u_lb[i], u_ub[i] = max(u_lb[i], lo), min(u_ub[i], hi)
        return x_lb, x_ub, u_lb, u_ub

    def start_vector(self) -> np.ndarray:
        x0 = np.zeros(self.model.nx)
        for name, v in self.initial.values.items():
            x0[self.model.state_index(name)] = v
        return x0

    def goal_vector(self) -> np.ndarray:
        xf = np.zeros(self.model.nx)
        for name, v in self.final.values.items():
            xf[self.model.state_index(name)] = v
        return xf
