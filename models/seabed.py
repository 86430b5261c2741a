"""The seabed as a smooth surface: depth of the seabed (m, positive down) as a B-spline of (x, y).

What it is for: altitude keeping (docs/depth.md §3). A vehicle with a depth state holds its
altitude above the seabed, seabed_depth(x, y) - depth, within a band along the path; IPOPT
needs that twice differentiable, so the grid of a bathymetry file (models/bathymetry.py:
GEBCO ``elevation``, positive up) becomes a cubic B-spline interpolant (CasADi's ``bspline``,
through the grid values at the nodes). The same spline is the seabed the verification checks
on the re-simulated samples: it is the model of the seabed, as the B-spline of a gridded
current is the model of the current (docs/models.md §6.7). How far it departs from the
bilinear surface between the nodes is measured and reported (:meth:`SeabedSurface.spline_excess_m`).

Frames and units: x east, y north (m, the plan frame); depth positive down (m); arrays indexed
[ix, iy]. Beyond the grid the spline is clamped to its edge values: positions outside the grid
are flagged by :meth:`SeabedSurface.outside`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.interpolate import RegularGridInterpolator

from models.bathymetry import Bathymetry
from models.errors import ModelInputError


@dataclass(frozen=True, eq=False)
class SeabedSurface:
    """Seabed depth (m, positive down) on grid nodes ``x_m`` x ``y_m`` [ix, iy], as a cubic B-spline."""

    x_m: np.ndarray
    y_m: np.ndarray
    depth_m: np.ndarray
    label: str = "seabed"
    _fn: list[Any] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.depth_m, float)
        if d.shape != (len(self.x_m), len(self.y_m)):
            raise ModelInputError("seabed.depth_m", d.shape, f"must be ({len(self.x_m)}, {len(self.y_m)})")
        if not np.all(np.isfinite(d)):
            raise ModelInputError("seabed.depth_m", int(np.sum(~np.isfinite(d))),
                                  "cells without a seabed (land or missing): altitude needs a seabed everywhere "
                                  "on the grid")
        if len(self.x_m) < 4 or len(self.y_m) < 4:
            raise ModelInputError("seabed.grid", (len(self.x_m), len(self.y_m)),
                                  "needs at least 4 x 4 nodes for a cubic B-spline")

    @classmethod
    def from_bathymetry(cls, b: Bathymetry, label: str | None = None) -> SeabedSurface:
        """From a bathymetry grid (elevation positive up): depth = -elevation."""
        return cls(np.asarray(b.x_m, float), np.asarray(b.y_m, float), -np.asarray(b.elevation_m, float),
                   label or f"seabed ({b.variable})")

    def casadi_function(self) -> ca.Function:
        """(x, y) [2] -> seabed depth (m): the cubic B-spline through the node values."""
        if not self._fn:
            spline = ca.interpolant("seabed_depth", "bspline", [self.x_m, self.y_m],
                                    np.asarray(self.depth_m, float).ravel(order="F"))
            p = ca.MX.sym("p", 2)
            x = ca.fmin(ca.fmax(p[0], float(self.x_m[0])), float(self.x_m[-1]))
            y = ca.fmin(ca.fmax(p[1], float(self.y_m[0])), float(self.y_m[-1]))
            self._fn.append(ca.Function("seabed", [p], [spline(ca.vertcat(x, y))]))
        return self._fn[0]

    def depth_at(self, points_m: Any) -> np.ndarray:
        """Seabed depth (m) at (N, 2) points, the same spline the planner constrains."""
        pts = np.atleast_2d(np.asarray(points_m, float))
        return np.asarray(self.casadi_function().map(len(pts))(pts.T)).ravel()

    def bilinear_depth_at(self, points_m: Any) -> np.ndarray:
        """Seabed depth (m) interpolated bilinearly between the nodes (for the spline's excess)."""
        f = RegularGridInterpolator((self.x_m, self.y_m), np.asarray(self.depth_m, float), bounds_error=False,
                                    fill_value=None)
        return f(np.atleast_2d(np.asarray(points_m, float)))

    def outside(self, points_m: Any) -> np.ndarray:
        """True where a point lies outside the grid (the seabed is unknown there)."""
        pts = np.atleast_2d(np.asarray(points_m, float))
        return ((pts[:, 0] < self.x_m[0]) | (pts[:, 0] > self.x_m[-1])
                | (pts[:, 1] < self.y_m[0]) | (pts[:, 1] > self.y_m[-1]))

    def spline_excess_m(self, points_m: Any) -> float:
        """Largest |spline - bilinear| (m) at the points: how much the smooth seabed departs from
        the piecewise-planar one between the nodes."""
        return float(np.max(np.abs(self.depth_at(points_m) - self.bilinear_depth_at(points_m))))

    def digest(self) -> str:
        """What an NLP built with this surface depends on (the spline is baked in as constants)."""
        h = hashlib.sha1()
        for a in (self.x_m, self.y_m, self.depth_m):
            h.update(np.ascontiguousarray(np.asarray(a, float)).tobytes())
        return h.hexdigest()
