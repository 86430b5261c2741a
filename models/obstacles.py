"""Land and seabed as obstacles: a signed distance field on a raster, in the local plan frame.

What it is for: the masked (land) cells of a current file and the cells of a bathymetry grid
whose seabed is shallower than the mission depth plus a clearance are regions the vehicle
must keep out of, with a margin. The optimizer needs that as a differentiable constraint
``distance(x, y) >= margin``; this module turns a boolean grid of obstacle cells into a signed
distance field (metres, positive in open water, negative inside an obstacle) that a CasADi
B-spline interpolates, plus the exact numeric checks and a grid shortest path for guesses.

Geometry: each obstacle grid node owns its cell, the rectangle between the midpoints to its
neighbours (the outer cells extend half a spacing past the outer nodes); the obstacle is the
union of those cells. The cells are rasterised ``RASTER_FACTOR`` pixels per cell and the
Euclidean distance transform gives, for every pixel centre, the distance to the nearest pixel
centre on the other side. Subtracting 1.05 pixels h makes the field, interpolated bilinearly, a
lower bound of the distance to the obstacle cells in open water: half a pixel diagonal for the
pixel centres, the rest for the chord error of interpolating a convex distance cone near a
corner (measured at 20,000 random points around a block of cells: 0.10 h above the true
distance when subtracting h / sqrt 2, still 0.006 h above with h, below it with 1.05 h). The
plan therefore keeps at least its margin from the true cells, and up to about one pixel more. Outside the grid nothing
is known: a current file's land field calls it open water (the current itself is clamped
there, with a note); a seabed grid calls it an obstacle (``outside_blocked``), so a plan over
bathymetry stays on the grid.

Frames and units: x east, y north, metres; arrays indexed [ix, iy].
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy import ndimage
from scipy.interpolate import RegularGridInterpolator
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from models.errors import ModelInputError

RASTER_FACTOR = 4
"""Pixels per grid cell along each axis of the distance raster."""
MAX_RASTER_PIXELS = 320
"""Most pixels along an axis (large grids get fewer pixels per cell)."""
PAD_CELLS = 2
"""Open-water cells added around the grid, so the field is defined just outside it."""
SAFETY_PIXELS = 1.05
"""Pixels subtracted from the pixel-centre distances so the bilinear field is a lower bound of
the true distance (see the module docstring)."""


def _cell_edges(centres: np.ndarray) -> np.ndarray:
    """Edges of the cells around increasing node coordinates (midpoints, half a spacing outside)."""
    c = np.asarray(centres, dtype=float)
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


@dataclass(frozen=True, eq=False)
class ObstacleField:
    """A signed distance field (m, > 0 in open water) on a regular raster ``x_m`` x ``y_m``.

    ``label`` says what the obstacle is ("land (masked cells of the current file)", "seabed
    shallower than 31 m"); ``cells`` is the number of obstacle grid cells it came from.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    sdf_m: np.ndarray
    label: str
    cells: int
    pixel_m: float
    edge_clear_m: float
    outside_blocked: bool
    """Least distance (per axis) from the raster's edge to an obstacle pixel: outside the raster
    the distance is at least the distance to its box plus this."""
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_cells(cls, x_m: np.ndarray, y_m: np.ndarray, obstacle: np.ndarray, label: str, *,
                   outside_blocked: bool = False) -> ObstacleField | None:
        """The field of the obstacle cells ``obstacle[ix, iy]`` on node axes ``x_m``, ``y_m``
        (increasing); None when no cell is an obstacle. ``outside_blocked``: everything beyond
        the grid's cells is an obstacle too (a seabed grid: the seabed outside it is unknown)."""
        x = np.asarray(x_m, dtype=float)
        y = np.asarray(y_m, dtype=float)
        mask = np.asarray(obstacle, dtype=bool)
        if mask.shape != (x.size, y.size):
            raise ModelInputError("land", mask.shape, f"obstacle mask must have shape {(x.size, y.size)}")
        if x.size < 2 or y.size < 2 or np.any(np.diff(x) <= 0) or np.any(np.diff(y) <= 0):
            raise ModelInputError("land", (x.size, y.size), "needs increasing axes of at least 2 nodes")
        if not mask.any():
            return None
        ex, ey = _cell_edges(x), _cell_edges(y)
        dx, dy = float(np.min(np.diff(ex))), float(np.min(np.diff(ey)))
        x0, x1 = ex[0] - PAD_CELLS * dx, ex[-1] + PAD_CELLS * dx
        y0, y1 = ey[0] - PAD_CELLS * dy, ey[-1] + PAD_CELLS * dy
        h = max(min(dx, dy) / RASTER_FACTOR, max(x1 - x0, y1 - y0) / MAX_RASTER_PIXELS)
        nx, ny = int(math.ceil((x1 - x0) / h)), int(math.ceil((y1 - y0) / h))
        xc = x0 + h * (np.arange(nx) + 0.5)
        yc = y0 + h * (np.arange(ny) + 0.5)
        ix = np.searchsorted(ex, xc) - 1
        iy = np.searchsorted(ey, yc) - 1
        inside_x = (ix >= 0) & (ix < x.size)
        inside_y = (iy >= 0) & (iy < y.size)
        raster = np.zeros((nx, ny), dtype=bool)
        sub = mask[np.clip(ix, 0, x.size - 1)][:, np.clip(iy, 0, y.size - 1)]
        raster[np.ix_(inside_x, inside_y)] = sub[np.ix_(inside_x, inside_y)]
        if outside_blocked:
            raster[~inside_x, :] = True
            raster[:, ~inside_y] = True
        return cls.from_raster(xc, yc, raster, label, cells=int(mask.sum()), outside_blocked=outside_blocked)

    @classmethod
    def from_raster(cls, xc: np.ndarray, yc: np.ndarray, raster: np.ndarray, label: str, *,
                    cells: int | None = None, outside_blocked: bool = False) -> ObstacleField | None:
        """The field of obstacle pixels ``raster[ix, iy]`` centred on uniform axes ``xc``, ``yc``."""
        raster = np.asarray(raster, dtype=bool)
        if not raster.any():
            return None
        h = float(xc[1] - xc[0])
        diag = SAFETY_PIXELS * h
        if raster.all():
            sdf = np.full(raster.shape, -diag)
        else:
            out = ndimage.distance_transform_edt(~raster, sampling=h)  # free pixel -> nearest obstacle pixel
            inn = ndimage.distance_transform_edt(raster, sampling=h)   # obstacle pixel -> nearest free pixel
            sdf = np.where(raster, -(inn - 0.5 * h), out - diag)  # <= 0 on every obstacle pixel
        sdf.setflags(write=False)
        ii, jj = np.nonzero(raster)
        nx, ny = raster.shape
        edge = h * (float(min(ii.min(), nx - 1 - ii.max(), jj.min(), ny - 1 - jj.max())) - 0.5)
        return cls(np.asarray(xc, float), np.asarray(yc, float), sdf, label,
                   int(raster.sum()) if cells is None else cells, h, edge, outside_blocked)

    @staticmethod
    def union(fields: list[ObstacleField | None], label: str | None = None) -> ObstacleField | None:
        """One field for several obstacles (the smallest distance wins), on the finest raster
        covering them all; None when there are none."""
        present = [f for f in fields if f is not None]
        if not present:
            return None
        if len(present) == 1:
            return present[0]
        h = min(f.pixel_m for f in present)
        x0 = min(f.x_m[0] for f in present)
        x1 = max(f.x_m[-1] for f in present)
        y0 = min(f.y_m[0] for f in present)
        y1 = max(f.y_m[-1] for f in present)
        nx = min(int(math.ceil((x1 - x0) / h)) + 1, 2 * MAX_RASTER_PIXELS)
        ny = min(int(math.ceil((y1 - y0) / h)) + 1, 2 * MAX_RASTER_PIXELS)
        xc, yc = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
        X, Y = np.meshgrid(xc, yc, indexing="ij")
        pts = np.column_stack([X.ravel(), Y.ravel()])
        raster = np.zeros(X.size, dtype=bool)
        for f in present:
            raster |= f.distance_m(pts) < 0.0
        return ObstacleField.from_raster(xc, yc, raster.reshape(X.shape),
                                         label or " and ".join(f.label for f in present),
                                         cells=sum(f.cells for f in present),
                                         outside_blocked=any(f.outside_blocked for f in present))

    # -- numeric evaluation --------------------------------------------------------------
    def distance_m(self, points_m: Any) -> np.ndarray:
        """Signed distance (m) at points (n, 2): bilinear on the raster, open water outside it."""
        p = np.atleast_2d(np.asarray(points_m, dtype=float))
        interp = self._cache.get("numeric")
        if interp is None:
            interp = RegularGridInterpolator((self.x_m, self.y_m), self.sdf_m, method="linear",
                                             bounds_error=False, fill_value=None)
            self._cache["numeric"] = interp
        d = interp(p)
        # outside the raster every obstacle lies at least edge_clear_m inside its box, so the
        # distance is at least the distance to the box plus that (a lower bound, as inside)
        ox = np.maximum(np.maximum(self.x_m[0] - p[:, 0], p[:, 0] - self.x_m[-1]), 0.0)
        oy = np.maximum(np.maximum(self.y_m[0] - p[:, 1], p[:, 1] - self.y_m[-1]), 0.0)
        beyond = np.hypot(ox, oy)
        outside = -beyond - 0.5 * self.pixel_m if self.outside_blocked else beyond + self.edge_clear_m
        return np.where((ox > 0) | (oy > 0), outside, d)

    def digest(self) -> str:
        """Content hash (an NLP built with this field bakes it in as constants)."""
        got = self._cache.get("digest")
        if got is None:
            hsh = hashlib.sha1(np.ascontiguousarray(self.sdf_m).tobytes())
            hsh.update(np.ascontiguousarray(self.x_m).tobytes())
            hsh.update(np.ascontiguousarray(self.y_m).tobytes())
            got = hsh.hexdigest()
            self._cache["digest"] = got
        return got

    def casadi_function(self) -> ca.Function:
        """distance(q) for q = (x, y), a cubic B-spline through the raster (SX or MX calls).

        Outside the raster the spline is clamped to it: the obstacle is never outside it, so a
        point outside reads the edge value (open water), which is all the constraint needs.
        """
        got = self._cache.get("casadi")
        if got is None:
            spline = ca.interpolant("land_sdf_spline", "bspline", [self.x_m.tolist(), self.y_m.tolist()],
                                    np.asarray(self.sdf_m).ravel(order="F").tolist())
            q = ca.MX.sym("q", 2)
            lo = ca.DM([self.x_m[0], self.y_m[0]])
            hi = ca.DM([self.x_m[-1], self.y_m[-1]])
            got = ca.Function("land_sdf", [q], [spline(ca.fmin(ca.fmax(q, lo), hi))], ["q"], ["d"])
            self._cache["casadi"] = got
        return got

    def contours_m(self, level_m: float = 0.0, max_points: int = 4000) -> list[np.ndarray]:
        """Lines (m, each (n, 2)) where the distance equals ``level_m`` (0: the obstacle's edge),
        thinned to at most about ``max_points`` points in all (for plots and exports)."""
        import contourpy

        gen = contourpy.contour_generator(self.x_m, self.y_m, np.asarray(self.sdf_m).T)
        lines = [np.asarray(ln, float) for ln in gen.lines(float(level_m)) if len(ln) >= 2]
        total = sum(len(ln) for ln in lines)
        step = max(1, int(math.ceil(total / max_points)))
        if step > 1:
            lines = [np.vstack([ln[::step], ln[-1:]]) for ln in lines]
        return lines

    # -- paths ---------------------------------------------------------------------------
    def segment_clear(self, a: Any, b: Any, clearance_m: float) -> bool:
        """True when the straight segment a-b keeps ``clearance_m`` everywhere (sampled at a
        quarter pixel)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(2, int(np.hypot(*(b - a)) / (0.25 * self.pixel_m)) + 1)
        s = np.linspace(0.0, 1.0, n)[:, None]
        return bool(np.all(self.distance_m(a + s * (b - a)) >= clearance_m))

    def shortest_path_m(self, start_m: Any, goal_m: Any, clearance_m: float) -> np.ndarray | None:
        """A short polyline (m, (n, 2)) from start to goal keeping ``clearance_m`` from the
        obstacle: Dijkstra on the raster's 8-neighbour graph of pixels with that clearance,
        then shortened by dropping vertices while the chord stays clear. None when the
        clearance separates start from goal (or either lies inside it)."""
        a, b = np.asarray(start_m, float), np.asarray(goal_m, float)
        if self.segment_clear(a, b, clearance_m):
            return np.vstack([a, b])
        free = self.sdf_m >= clearance_m
        nx, ny = free.shape
        ids = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, w = [], [], []
        h = self.pixel_m
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            i0, i1 = max(0, -di), nx - max(0, di)
            j0, j1 = max(0, -dj), ny - max(0, dj)
            src = ids[i0:i1, j0:j1]
            dst = ids[i0 + di:i1 + di, j0 + dj:j1 + dj]
            ok = free[i0:i1, j0:j1] & free[i0 + di:i1 + di, j0 + dj:j1 + dj]
            rows.append(src[ok])
            cols.append(dst[ok])
            w.append(np.full(int(ok.sum()), h * math.hypot(di, dj)))
        r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
        graph = coo_matrix((np.concatenate([ww, ww]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                           shape=(nx * ny, nx * ny)).tocsr()

        def nearest_free(p: np.ndarray) -> int | None:
            i = int(np.clip(np.searchsorted(self.x_m, p[0]), 0, nx - 1))
            j = int(np.clip(np.searchsorted(self.y_m, p[1]), 0, ny - 1))
            best = None
            for di in range(-2, 3):
                for dj in range(-2, 3):
                    ii, jj = i + di, j + dj
                    if 0 <= ii < nx and 0 <= jj < ny and free[ii, jj] \
                            and self.segment_clear(p, (self.x_m[ii], self.y_m[jj]), clearance_m):
                        d = math.hypot(self.x_m[ii] - p[0], self.y_m[jj] - p[1])
                        if best is None or d < best[0]:
                            best = (d, int(ids[ii, jj]))
            return None if best is None else best[1]

        s_id, g_id = nearest_free(a), nearest_free(b)
        if s_id is None or g_id is None:
            return None
        dist, pred = dijkstra(graph, indices=s_id, return_predecessors=True)
        if not np.isfinite(dist[g_id]):
            return None
        chain = [g_id]
        while chain[-1] != s_id:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        pix = np.column_stack([self.x_m[np.array(chain) // ny], self.y_m[np.array(chain) % ny]])
        pts = np.vstack([a, pix, b])
        # string pulling: from each kept vertex, jump to the farthest one in clear sight
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            j = len(pts) - 1
            while j > i + 1 and not self.segment_clear(pts[i], pts[j], clearance_m):
                j -= 1
            out.append(pts[j])
            i = j
        return np.asarray(out)
