"""Land in planning: is there a water path at all, and a first guess that goes around the land.

Why: a straight-line guess across land starts IPOPT deep inside the keep-out constraint, where
the signed distance's gradient points out of the land on both sides of a ridge, and a plan
between two basins joined by no water at all is infeasible, which should be said with the
geometry, not found by an unconverged solve. The water path is a grid shortest path on the
obstacle raster (models/obstacles.py) at the margin plus the spline pad, shortened by
string pulling; the guess runs along it with the straight-line guess's speed profile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimizer.guess import Guess, _smooth_trapezoid, kinematic_controls, straight_line
from optimizer.problem import OCP

GUESS_CLEARANCE_PIXELS = 1.0
"""The guess keeps this many raster pixels beyond the margin (the constraint's pad and then some)."""


@dataclass(frozen=True)
class LandPath:
    """A water path (m, (n, 2) polyline; None when there is none) and what to say about it."""

    path_m: np.ndarray | None
    blocked: bool
    """The straight line start-goal comes closer to land than the margin."""
    message: str


def _endpoints(ocp: OCP) -> tuple[np.ndarray, np.ndarray] | None:
    m = ocp.model
    if m.position_index is None:
        return None
    p0 = np.asarray(m.position_of(ocp.start_vector()), float).ravel()
    names = set(ocp.final.values)
    if ocp.final.mode != "hard" or not all(m.states[i].name in names for i in m.position_index if i is not None):
        return None
    return p0, np.asarray(m.position_of(ocp.goal_vector()), float).ravel()


def water_path(ocp: OCP) -> LandPath | None:
    """The water path from start to goal through the waypoints (None without land or a goal)."""
    land = ocp.constraints.land
    ends = _endpoints(ocp)
    if land is None or ends is None:
        return None
    field = land.obstacle
    clear = land.margin_m + GUESS_CLEARANCE_PIXELS * field.pixel_m
    pts = [ends[0], *(np.asarray(w.position_m, float) for w in ocp.waypoints), ends[1]]
    names = ["start", *(f"waypoint {i}" for i in range(len(ocp.waypoints))), "goal"]
    for p, name in zip(pts, names, strict=True):
        d = float(field.distance_m(p)[0])
        if d < land.margin_m:
            return LandPath(None, True, f"the {name} ({p[0]:.0f}, {p[1]:.0f}) m is {d:.1f} m from "
                                        f"{field.label}, inside the margin {land.margin_m:g} m")
    legs, blocked = [], False
    for a, b, na, nb in zip(pts, pts[1:], names, names[1:], strict=False):
        if field.segment_clear(a, b, land.margin_m):
            legs.append(np.vstack([a, b]))
            continue
        blocked = True
        leg = field.shortest_path_m(a, b, clear)
        if leg is None:
            leg = field.shortest_path_m(a, b, land.margin_m)
        if leg is None:
            return LandPath(None, True, f"no water path from the {na} to the {nb} keeps the margin "
                                        f"{land.margin_m:g} m from {field.label} (searched on a "
                                        f"{field.pixel_m:.3g} m raster)")
        legs.append(leg)
    path = np.vstack([legs[0]] + [leg[1:] for leg in legs[1:]])
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    straight = float(np.sum([np.hypot(*(b - a)) for a, b in zip(pts, pts[1:], strict=False)]))
    msg = (f"the straight line crosses {field.label}; the water path around it is {length:.0f} m "
           f"against {straight:.0f} m straight" if blocked else f"the straight line keeps clear of {field.label}")
    return LandPath(path, blocked, msg)


def polyline_guess(ocp: OCP, path_m: np.ndarray, steady: tuple[np.ndarray, np.ndarray] | None = None,
                   n: int = 201) -> Guess:
    """The straight-line guess re-laid along a polyline: same timing and speed profile scaled to
    the polyline's length, positions along it, heading along its tangent (blended into the
    boundary headings in the ramps, as the straight-line guess does)."""
    g = straight_line(ocp, n=n, steady=steady)
    m = ocp.model
    ix, iy = m.position_index  # type: ignore[misc]
    seg = np.diff(path_m, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    keep = seg_len > 1e-9
    seg, seg_len = seg[keep], seg_len[keep]
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    total = float(cum[-1])
    verts = np.vstack([path_m[0], path_m[1:][keep]])
    s = g.t_s / g.duration_s
    progress, _ = _smooth_trapezoid(s, 0.05)
    arc = progress * total
    x = g.x.copy()
    x[:, ix] = np.interp(arc, cum, verts[:, 0])
    x[:, iy] = np.interp(arc, cum, verts[:, 1])
    if m.heading_index is not None:
        k = np.clip(np.searchsorted(cum, arc, side="right") - 1, 0, len(seg) - 1)
        psi = np.unwrap(np.arctan2(seg[k, 1], seg[k, 0]))
        th0 = g.x[0, m.heading_index]
        psi += 2 * np.pi * np.round((th0 - psi[0]) / (2 * np.pi))
        ramp = 0.05
        blend = np.clip(np.minimum(s, 1.0 - s) / ramp, 0.0, 1.0) ** 2
        base = np.where(s < 0.5, th0, g.x[-1, m.heading_index])
        x[:, m.heading_index] = (1 - blend) * base + blend * psi
    p0 = np.asarray(m.position_of(ocp.start_vector()), float).ravel()
    p1 = np.asarray(m.position_of(ocp.goal_vector()), float).ravel()
    straight = float(np.hypot(*(p1 - p0)))
    if m.surge_index is not None and straight > 0:
        x[:, m.surge_index] *= total / straight
    u = g.u.copy()
    if kinematic_controls(m, np.zeros((1, 2))) is not None:
        # a point vehicle steered by its velocity through the water: along the path's tangent
        k = np.clip(np.searchsorted(cum, arc, side="right") - 1, 0, len(seg) - 1)
        speed = np.gradient(arc, g.t_s)
        u[:] = kinematic_controls(m, np.column_stack([speed * seg[k, 0] / seg_len[k], speed * seg[k, 1] / seg_len[k]]))
    x_lb, x_ub, u_lb, u_ub = ocp.bounds()
    return Guess(g.t_s, np.clip(x, x_lb, x_ub), np.clip(u, u_lb, u_ub), g.duration_s)
