"""A current field interpolated from a gridded product (CF-NetCDF, read through xarray).

What it reads: the eastward/northward sea-water velocity on a rectilinear grid, found by
CF ``standard_name`` (eastward_sea_water_velocity / northward_sea_water_velocity) or by
the common names uo/vo, water_u/water_v, u/v; horizontal coordinates either projected
(x/y in m or km: standard_name projection_x/y_coordinate, or names x/y) or geographic
(longitude/latitude in degrees, mapped to the local plan frame by an equirectangular
projection about an origin, see :func:`lonlat_to_local_m`); optionally a time axis (CF
time is decoded; t = 0 s at the first time, or at ``time_reference``) and a depth axis
(one level is selected, the nearest to ``depth_m``; or, with ``depth_axis: true``, every level
is kept and the field varies with depth: its points are (x, y, depth_m), for a vehicle with a
depth state, docs/depth.md §5).

How it interpolates: a tensor-product B-spline, cubic in x and y (so every axis needs
at least 4 points) and of degree min(3, n - 1) in depth (n levels, when kept) and in time
(n times), that passes through every
grid value (not-a-knot end conditions, as ``casadi.interpolant(..., 'bspline')``; the
two agree to round-off). It is evaluated by a CasADi ``bspline`` node, so the optimizer
gets exact first and second derivatives in position and time, and numeric calls
evaluate the same B-spline node (for a parametric field, with its own coefficients
folded in, which gives the same numbers faster).

Constants or parameters: by default the spline coefficients are constants of the
CasADi function and ``parameter_vector()`` is empty; a new forecast means a new field
(and a rebuilt NLP). With ``parametric=True`` the coefficients (a fixed linear map of
the grid values) are ``parameter_vector()``, so a new forecast on the same grid
(:meth:`GriddedCurrent.with_values`) is just a new parameter vector for an NLP that is
already built. Why that is not the default: in CasADi 3.8 a B-spline whose
coefficients are symbolic costs O(number of coefficients) per evaluation, measured
~5 ns per coefficient (29 x 29 x 13 grid: 126 us per call and 315 us per Jacobian,
against 0.8 us with constant coefficients). CasADi's parametric
``interpolant(name, 'bspline', grid, m)``, which takes the grid values themselves as an
input, is worse still: it refits the spline (a linear solve over the grid) inside every
call, about 1 s per evaluation on that grid. Use ``parametric=True`` for small grids in
an MPC loop; rebuild otherwise.

Error: for a field with bounded fourth derivatives the interpolation error is O(h^4).
The bound tidepath states (and tests/test_currents.py checks on sampled analytic fields)
is |v - v_grid| <= (5/384) sum_i h_i^4 max|d^4 v / d q_i^4| over the axes q = x, y (, t)
at points at least two cells from every edge (the Hall-Meyer 1976 constant of a cubic
spline interpolant, applied per axis), and twice that anywhere in the grid, where the
not-a-knot end conditions are less accurate. Measured: a Lamb-Oseen eddy (r_c = 150 m)
on a 50 m x 40 m grid, 4.0e-5 m/s against a bound of 2.2e-4; a double gyre with time
(50 m, 900 s), 1.2e-5 m/s inside (bound 7.2e-5) and 1.1e-4 m/s at the edges (1.5 x).

Outside the grid: position and time are clamped to the grid box and time coverage, so
the current there is the value at the nearest boundary point (continuous, but its
derivative across the boundary is zero outside, so it jumps at the edge). A B-spline is zero outside its knots and cubic
extrapolation grows without bound, so clamping is the honest choice; keep plans inside
the grid (``x_range_m``/``y_range_m``/``t_range_s``).

Frames and units: x east, y north in metres, t in s, velocity (east, north) in m/s.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar, Literal

import casadi as ca
import numpy as np
from scipy.interpolate import make_interp_spline

from models.currents.base import CurrentField, _check_spec_keys, _number, register_field
from models.currents.hdf5_lock import HDF5_LOCK
from models.currents.roms import is_roms, read_roms
from models.errors import ModelInputError

# WGS-84 ellipsoid (for the local radii of curvature of the equirectangular projection).
WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)

SPATIAL_DEGREE = 3
MIN_SPATIAL_POINTS = SPATIAL_DEGREE + 1  # a not-a-knot cubic spline needs 4 points per axis

EAST_STANDARD_NAME = "eastward_sea_water_velocity"
NORTH_STANDARD_NAME = "northward_sea_water_velocity"
COMMON_NAME_PAIRS: tuple[tuple[str, str], ...] = (("uo", "vo"), ("water_u", "water_v"), ("u", "v"))

FillNan = Literal["error", "zero"]
_FIELD = "current.gridded"


# -- local projection --------------------------------------------------------------------
def _radii_m(lat_deg: float) -> tuple[float, float]:
    """(meridional M, prime-vertical N) radii of curvature of WGS-84 at latitude lat_deg."""
    s2 = math.sin(math.radians(lat_deg)) ** 2
    w = math.sqrt(1.0 - _E2 * s2)
    return WGS84_A_M * (1.0 - _E2) / w**3, WGS84_A_M / w


def _check_origin(origin_lon_deg: float, origin_lat_deg: float) -> tuple[float, float]:
    lon0 = _number(f"{_FIELD}.origin_lon_deg", origin_lon_deg, ge=-360.0, le=360.0)
    lat0 = _number(f"{_FIELD}.origin_lat_deg", origin_lat_deg, ge=-89.0, le=89.0)
    return lon0, lat0


def lonlat_to_local_m(lon_deg: Any, lat_deg: Any, *, origin_lon_deg: float,
                      origin_lat_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Longitude/latitude (degrees) to local plan-frame (x_east_m, y_north_m) about an origin.

    Equirectangular projection with the WGS-84 radii of curvature at the origin:
    x = N(lat0) cos(lat0) dlon, y = M(lat0) dlat (dlon wrapped to [-180, 180) degrees).
    Its scale error grows like tan(lat0) * dlat: about 1e-4 (0.1 m per km) at 1 km north
    or south of an origin at 46 N; fine for survey boxes of tens of km, not basins.
    """
    lon0, lat0 = _check_origin(origin_lon_deg, origin_lat_deg)
    m, n = _radii_m(lat0)
    dlon = (np.asarray(lon_deg, dtype=float) - lon0 + 180.0) % 360.0 - 180.0
    dlat = np.asarray(lat_deg, dtype=float) - lat0
    return np.radians(dlon) * n * math.cos(math.radians(lat0)), np.radians(dlat) * m


def local_m_to_lonlat(x_m: Any, y_m: Any, *, origin_lon_deg: float,
                      origin_lat_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`lonlat_to_local_m`: (lon_deg, lat_deg) of plan-frame points."""
    lon0, lat0 = _check_origin(origin_lon_deg, origin_lat_deg)
    m, n = _radii_m(lat0)
    lon = lon0 + np.degrees(np.asarray(x_m, dtype=float) / (n * math.cos(math.radians(lat0))))
    lat = lat0 + np.degrees(np.asarray(y_m, dtype=float) / m)
    return lon, lat


# -- validation helpers ------------------------------------------------------------------
def _axis(name: str, values: Any, minimum: int, what: str) -> np.ndarray:
    """A 1-D, finite, strictly increasing coordinate with at least `minimum` points."""
    field = f"{_FIELD}.{name}"
    arr = np.array(values, dtype=float)  # a copy: the caller's array stays theirs
    if arr.ndim != 1:
        raise ModelInputError(field, arr.shape, "must be one-dimensional (a rectilinear grid)")
    if arr.size < minimum:
        raise ModelInputError(field, int(arr.size), f"points; {what} needs at least {minimum} per axis")
    if not np.all(np.isfinite(arr)):
        raise ModelInputError(field, int(np.sum(~np.isfinite(arr))), "non-finite coordinate value(s)")
    d = np.diff(arr)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        kind = "duplicates" if d[i] == 0 else "goes back from"
        raise ModelInputError(field, f"{name}[{i + 1}] = {arr[i + 1]:.9g}",
                              f"{kind} {name}[{i}] = {arr[i]:.9g}; coordinates must be strictly increasing")
    return arr


def _nan_report(name: str, data: np.ndarray, axes: Sequence[tuple[str, np.ndarray]]) -> str:
    """'37 of 2000 values are NaN (first at x=..., y=...)'."""
    bad = ~np.isfinite(data)
    first = np.unravel_index(int(np.argmax(bad)), data.shape)
    where = ", ".join(f"{ax}={vals[i]:.6g}" for (ax, vals), i in zip(axes, first, strict=True))
    return f"{int(bad.sum())} of {data.size} values of {name} are NaN or infinite (first at {where})"


# -- the field -----------------------------------------------------------------------------
@register_field
class GriddedCurrent(CurrentField):
    """Current interpolated by a B-spline through values on a rectilinear (x, y[, t]) grid.

    Build it from arrays (``east_m_s``/``north_m_s`` indexed [ix, iy] or [ix, iy, it]), from
    a NetCDF file (:meth:`from_netcdf`) or from a spec: ``{"kind": "gridded", "path": ...,
    options}`` for a file (options: ``depth_m``, ``time_reference``, ``origin_lat_deg``,
    ``origin_lon_deg``, ``fill_nan``, ``east_variable``, ``north_variable``; see
    :meth:`from_netcdf`), or inline ``{"kind": "gridded", "x_m": [...], "y_m": [...],
    "t_s": [...] (optional), "east_m_s": nested lists, "north_m_s": nested lists}``.

    ``parametric`` (spec key too) makes the B-spline coefficients (2 per grid point) the
    parameter vector; by default they are constants (see the module docstring). A
    symbolic call works with SX and MX (for SX the spline enters as a call node).
    """

    kind: ClassVar[str] = "gridded"
    _symbol_type: ClassVar[Any] = ca.MX

    def __init__(
        self,
        x_m: Any,
        y_m: Any,
        east_m_s: Any,
        north_m_s: Any,
        t_s: Any | None = None,
        *,
        parametric: bool = False,
        source: dict[str, Any] | None = None,
        land_mask: Any | None = None,
        depth_levels_m: Any | None = None,
    ) -> None:
        if not isinstance(parametric, bool):
            raise ModelInputError(f"{_FIELD}.parametric", parametric, "must be true or false")
        self.parametric = parametric
        self.x_m = _axis("x_m", x_m, MIN_SPATIAL_POINTS, "a cubic B-spline")
        self.y_m = _axis("y_m", y_m, MIN_SPATIAL_POINTS, "a cubic B-spline")
        self.depth_levels_m = None if depth_levels_m is None else _axis("depth_levels_m", depth_levels_m, 2,
                                                                        "a depth axis")
        """Depths (m, positive down) of the levels when the field varies with depth, else None."""
        self.t_s = None if t_s is None else _axis("t_s", t_s, 2, "a time axis")
        axes = [("x_m", self.x_m), ("y_m", self.y_m)]
        if self.depth_levels_m is not None:
            axes.append(("depth_levels_m", self.depth_levels_m))
        if self.t_s is not None:
            axes.append(("t_s", self.t_s))
        shape = tuple(a.size for _, a in axes)
        labels = ", ".join(n.split("_")[0] for n, _ in axes)
        comps = []
        for name, values in (("east_m_s", east_m_s), ("north_m_s", north_m_s)):
            arr = np.array(values, dtype=float)  # a copy, made read-only below
            if arr.shape != shape:
                raise ModelInputError(f"{_FIELD}.{name}", arr.shape, f"must have shape {shape} ({labels})")
            if not np.all(np.isfinite(arr)):
                raise ModelInputError(f"{_FIELD}.{name}", _nan_report(name, arr, axes),
                                      "; the data must be finite (fill_nan: zero treats NaN as land)")
            comps.append(arr)
        self.east_m_s, self.north_m_s = comps
        for arr in comps:
            arr.setflags(write=False)
        self.source = dict(source) if source is not None else None
        self.land_mask: np.ndarray | None = None
        """Grid nodes [ix, iy] whose value the file did not have (land, masked or fill cells,
        read as zero current under ``fill_nan: zero``); None when every node had data."""
        if land_mask is not None:
            lm = np.array(land_mask, dtype=bool)
            if lm.shape != shape[:2]:
                raise ModelInputError(f"{_FIELD}.land_mask", lm.shape, f"must have shape {shape[:2]} (x, y)")
            if lm.any():
                lm.setflags(write=False)
                self.land_mask = lm
        self.degrees = (SPATIAL_DEGREE, SPATIAL_DEGREE, *(min(SPATIAL_DEGREE, a.size - 1) for _, a in axes[2:]))
        self._knots, coeffs = _fit(axes, np.stack(comps, axis=-1), self.degrees)
        self._coeffs = coeffs
        self._coeffs.setflags(write=False)
        q = ca.MX.sym("q", len(axes))
        c = ca.MX.sym("c", coeffs.size)
        self._spline = ca.Function(
            "gridded_current_spline", [q, c],
            [ca.bspline(q, c, self._knots, list(self.degrees), 2, {})], ["q", "c"], ["v"])
        self._spline_const = ca.Function(
            "gridded_current_spline_const", [q],
            [ca.bspline(q, ca.DM(coeffs), self._knots, list(self.degrees), 2, {})], ["q"], ["v"])

    # -- CurrentField ----------------------------------------------------------------------
    def parameter_vector(self) -> np.ndarray:
        """B-spline coefficients in m/s (value index fastest, then x, y, t) when parametric;
        empty otherwise (the coefficients are then constants of the CasADi function)."""
        return self._coeffs if self.parametric else np.zeros(0)

    @property
    def coefficients(self) -> np.ndarray:
        """The B-spline coefficients (read-only), whether or not they are parameters."""
        return self._coeffs

    def velocity_sym(self, xy: Any, t: Any, p: Any) -> Any:
        q = [ca.fmin(ca.fmax(xy[0], self.x_m[0]), self.x_m[-1]),
             ca.fmin(ca.fmax(xy[1], self.y_m[0]), self.y_m[-1])]
        if self.depth_levels_m is not None:  # clamped to the levels, like position and time
            q.append(ca.fmin(ca.fmax(xy[2], self.depth_levels_m[0]), self.depth_levels_m[-1]))
        if self.t_s is not None:
            q.append(ca.fmin(ca.fmax(t, self.t_s[0]), self.t_s[-1]))
        qv = ca.vertcat(*q)
        if self.parametric and isinstance(p, ca.DM | np.ndarray):
            pn = np.asarray(p, dtype=float).ravel()
            if pn.shape != self._coeffs.shape:
                raise ModelInputError(f"{_FIELD}.p", pn.shape, f"must have shape {self._coeffs.shape}")
            if not np.array_equal(pn, self._coeffs):
                p = ca.SX(ca.DM(pn)) if isinstance(qv, ca.SX) else ca.MX(ca.DM(pn))
            else:
                p = None  # this field's own numbers: fold them in
        use_p = self.parametric and p is not None
        if isinstance(qv, ca.MX):
            return self._spline(qv, p) if use_p else self._spline_const(qv)
        # SX: BSpline nodes have no SX form, so the spline enters as a call node.
        if use_p:
            return self._spline.call([qv, p], False, True)[0]
        return self._spline_const.call([qv], False, True)[0]

    def _numeric_parts(self) -> tuple[ca.Function, ca.DM]:
        """Numeric calls use this field's coefficients folded in: the same B-spline with the
        same numbers (so the same values), without mapping a function whose input is the
        whole coefficient vector (O(n_coefficients) per point in CasADi 3.8)."""
        if not self.parametric:
            return self.casadi_function(), ca.DM.zeros(0, 1)
        fn = getattr(self, "_numeric_fn", None)
        if fn is None:
            xy, t, p0 = ca.MX.sym("xy", self.point_dims), ca.MX.sym("t"), ca.MX.sym("p", 0)
            fn = ca.Function("current_numeric", [xy, t, p0], [self.velocity_sym(xy, t, ca.DM(self._coeffs))],
                             ["xy", "t", "p"], ["v"])
            self._numeric_fn = fn
        return fn, ca.DM.zeros(0, 1)

    @property
    def steady(self) -> bool:
        return self.t_s is None

    @property
    def point_dims(self) -> int:
        return 2 if self.depth_levels_m is None else 3

    def _default_depth_range_m(self) -> tuple[float, float]:
        if self.depth_levels_m is None:
            return (0.0, 0.0)
        return float(self.depth_levels_m[0]), float(self.depth_levels_m[-1])

    @property
    def x_range_m(self) -> tuple[float, float]:
        return float(self.x_m[0]), float(self.x_m[-1])

    @property
    def y_range_m(self) -> tuple[float, float]:
        return float(self.y_m[0]), float(self.y_m[-1])

    @property
    def t_range_s(self) -> tuple[float, float] | None:
        return None if self.t_s is None else (float(self.t_s[0]), float(self.t_s[-1]))

    def _default_extent_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return self.x_range_m, self.y_range_m

    def _default_time_range_s(self) -> tuple[float, float]:
        return self.t_range_s or (0.0, 0.0)

    def with_values(self, east_m_s: Any, north_m_s: Any) -> GriddedCurrent:
        """The same grid with new values (a new forecast): its parameter_vector() has the
        same layout, so it can be passed to an NLP built for this field."""
        return GriddedCurrent(self.x_m, self.y_m, east_m_s, north_m_s, self.t_s, parametric=self.parametric,
                              land_mask=self.land_mask, depth_levels_m=self.depth_levels_m)

    def spec(self) -> dict[str, Any]:
        if self.source is not None:
            out = dict(self.source)
            if self.parametric:
                out["parametric"] = True
            return out
        out = {"kind": self.kind, "x_m": self.x_m.tolist(), "y_m": self.y_m.tolist()}
        if self.depth_levels_m is not None:
            out["depth_levels_m"] = self.depth_levels_m.tolist()
        if self.t_s is not None:
            out["t_s"] = self.t_s.tolist()
        out["east_m_s"] = self.east_m_s.tolist()
        out["north_m_s"] = self.north_m_s.tolist()
        if self.parametric:
            out["parametric"] = True
        return out

    @classmethod
    def from_spec(cls, spec: dict[str, Any]) -> GriddedCurrent:
        if "path" in spec:
            options = {"depth_m", "time_reference", "origin_lat_deg", "origin_lon_deg", "fill_nan",
                       "east_variable", "north_variable", "parametric", "region_m", "depth_axis"}
            # time_coverage is the mission's rule about the file (missions/parts.py), kept in the source
            _check_spec_keys(cls.kind, spec, options | {"path", "time_coverage"}, {"path"})
            return cls.from_netcdf(spec["path"], **{k: v for k, v in spec.items() if k in options})
        _check_spec_keys(cls.kind, spec, {"x_m", "y_m", "t_s", "east_m_s", "north_m_s", "parametric",
                                          "depth_levels_m"}, {"x_m", "y_m", "east_m_s", "north_m_s"})
        return cls(spec["x_m"], spec["y_m"], spec["east_m_s"], spec["north_m_s"], spec.get("t_s"),
                   parametric=spec.get("parametric", False), depth_levels_m=spec.get("depth_levels_m"))

    def __repr__(self) -> str:
        n_t = "" if self.depth_levels_m is None else f" x {self.depth_levels_m.size} depth levels"
        n_t += "" if self.t_s is None else f" x {self.t_s.size} times over {self.t_s[-1] - self.t_s[0]:.0f} s"
        src = f", path={self.source['path']!r}" if self.source else ""
        return (f"GriddedCurrent({self.x_m.size} x {self.y_m.size}{n_t}, x {self.x_range_m} m, "
                f"y {self.y_range_m} m{src})")

    # -- NetCDF ------------------------------------------------------------------------------
    @classmethod
    def from_netcdf(
        cls,
        path: str | os.PathLike[str],
        *,
        depth_m: float | None = None,
        time_reference: str | None = None,
        origin_lat_deg: float | None = None,
        origin_lon_deg: float | None = None,
        fill_nan: FillNan = "error",
        east_variable: str | None = None,
        north_variable: str | None = None,
        parametric: bool = False,
        region_m: tuple[tuple[float, float], tuple[float, float]] | None = None,
        depth_axis: bool = False,
    ) -> GriddedCurrent:
        """Read a CF-NetCDF current product.

        - ``depth_m``: with a depth axis of more than one level, the level nearest to this
          depth (m, positive down) is used; it is required then, and refused when the
          data have no depth axis.
        - ``depth_axis``: keep every depth level instead (at least 2): the field varies
          with depth, interpolated by a spline in depth, for a vehicle with a depth state.
          Not with ``depth_m``.
        - ``time_reference``: ISO-8601 date-time that is t = 0 s (default: the first time).
        - ``origin_lat_deg``/``origin_lon_deg``: origin of the local frame for lon/lat
          grids (default: the centre of the grid).
        - ``fill_nan``: ``"error"`` (default) refuses NaN values; ``"zero"`` sets them to
          0 m/s (land masks).
        - ``east_variable``/``north_variable``: variable names, when discovery by
          standard_name or common name is not enough.
        - ``parametric``: coefficients as the parameter vector (see the class docstring).
        - ``region_m``: ((x0, x1), (y0, y1)) of the mission in the local frame; with
          ``fill_nan="error"`` a file whose NaN (land) all lie outside it is cut to it (plus
          a few cells) instead of refused.
        """
        data = _read_netcdf(Path(path), depth_m=depth_m, time_reference=time_reference,
                            origin_lat_deg=origin_lat_deg, origin_lon_deg=origin_lon_deg,
                            fill_nan=fill_nan, east_variable=east_variable, north_variable=north_variable,
                            region_m=region_m, depth_axis=depth_axis)
        source: dict[str, Any] = {"kind": cls.kind, "path": str(path)}
        source.update({k: v for k, v in data["options"].items() if v is not None})
        return cls(data["x_m"], data["y_m"], data["east"], data["north"], data["t_s"],
                   parametric=parametric, source=source, land_mask=data.get("land"),
                   depth_levels_m=data.get("depth_levels_m"))


def _fit(axes: Sequence[tuple[str, np.ndarray]], values: np.ndarray,
         degrees: Sequence[int]) -> tuple[list[list[float]], np.ndarray]:
    """Knots per axis and the flat coefficient vector of the interpolating tensor B-spline.

    values has shape (n_0, ..., n_{d-1}, 2). The spline is fitted one axis at a time
    (the interpolation operator is a tensor product), with scipy's not-a-knot
    make_interp_spline; the result is ordered as casadi.bspline wants (value fastest,
    then the first axis, ...).
    """
    c = values
    knots = []
    for ax, ((_, grid), k) in enumerate(zip(axes, degrees, strict=True)):
        spl = make_interp_spline(grid, c, k=k, axis=ax)
        c = np.moveaxis(spl.c, 0, ax)
        knots.append([float(v) for v in spl.t])
    return knots, np.ascontiguousarray(np.moveaxis(c, -1, 0).ravel(order="F"))


# -- reading -----------------------------------------------------------------------------
_M_UNITS = {"m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0,
            "km": 1000.0, "kilometer": 1000.0, "kilometers": 1000.0, "kilometre": 1000.0}
_SPEED_UNITS = {"ms-1": 1.0, "m/s": 1.0, "ms^-1": 1.0, "m.s-1": 1.0, "ms**-1": 1.0, "meter/second": 1.0,
                "meters/second": 1.0, "metersecond-1": 1.0, "meterspersecond": 1.0, "metrespersecond": 1.0,
                "cms-1": 0.01, "cm/s": 0.01, "cm.s-1": 0.01, "cms^-1": 0.01}
_TIME_UNITS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "min": 60.0, "minutes": 60.0,
               "h": 3600.0, "hour": 3600.0, "hours": 3600.0}
_LON_UNITS = {"degrees_east", "degree_east", "degrees_e", "degree_e", "degreese", "degreee"}
_LAT_UNITS = {"degrees_north", "degree_north", "degrees_n", "degree_n", "degreesn", "degreen"}


def _units(var: Any) -> str:
    return str(var.attrs.get("units", "")).strip().lower()


def _classify(name: str, var: Any) -> str | None:
    """'x', 'y', 'lon', 'lat', 'time', 'depth' or None for one coordinate variable."""
    std = str(var.attrs.get("standard_name", "")).lower()
    axis = str(var.attrs.get("axis", "")).upper()
    units = _units(var)
    lname = name.lower()
    cftime = var.dtype == object and var.size > 0 and hasattr(var.values.flat[0], "calendar")
    if np.issubdtype(var.dtype, np.datetime64) or cftime or std == "time" or axis == "T" \
            or lname in ("time", "t"):
        return "time"
    if std == "longitude" or units in _LON_UNITS or lname in ("lon", "longitude", "nav_lon"):
        return "lon"
    if std == "latitude" or units in _LAT_UNITS or lname in ("lat", "latitude", "nav_lat"):
        return "lat"
    if std == "projection_x_coordinate" or lname in ("x", "x_m", "easting") or (axis == "X" and units in _M_UNITS):
        return "x"
    if std == "projection_y_coordinate" or lname in ("y", "y_m", "northing") or (axis == "Y" and units in _M_UNITS):
        return "y"
    if std in ("depth", "height", "altitude") or axis == "Z" \
            or lname in ("depth", "z", "lev", "level", "deptht", "depthu", "depthv"):
        return "depth"
    return None


def _find_velocity(ds: Any, path: Path, east_variable: str | None,
                   north_variable: str | None) -> tuple[str, str]:
    names = [str(v) for v in ds.data_vars]
    if east_variable is not None or north_variable is not None:
        for key, given in (("east_variable", east_variable), ("north_variable", north_variable)):
            if given is None:
                raise ModelInputError(f"{_FIELD}.{key}", None, "must be given with the other *_variable option")
            if given not in ds.data_vars:
                raise ModelInputError(f"{_FIELD}.{key}", given, f"is not a variable of {path.name}; it has {names}")
        return str(east_variable), str(north_variable)
    by_std: dict[str, list[str]] = {}
    for name in names:
        std = str(ds[name].attrs.get("standard_name", ""))
        by_std.setdefault(std, []).append(name)
    east, north = by_std.get(EAST_STANDARD_NAME, []), by_std.get(NORTH_STANDARD_NAME, [])
    if east or north:
        for std, found in ((EAST_STANDARD_NAME, east), (NORTH_STANDARD_NAME, north)):
            if len(found) != 1:
                raise ModelInputError(f"{_FIELD}.path", str(path),
                                      f"has {len(found)} variables with standard_name {std} ({found}); "
                                      "name them with east_variable/north_variable")
        return east[0], north[0]
    for u, v in COMMON_NAME_PAIRS:
        if u in ds.data_vars and v in ds.data_vars:
            return u, v
    pairs = ", ".join(f"{u}/{v}" for u, v in COMMON_NAME_PAIRS)
    raise ModelInputError(f"{_FIELD}.path", str(path),
                          f"has no velocity variables: looked for standard_name {EAST_STANDARD_NAME}/"
                          f"{NORTH_STANDARD_NAME} and the names {pairs}; its variables are {names}")


def _coordinate(ds: Any, dim: str, path: Path) -> Any:
    if dim not in ds.variables:
        raise ModelInputError(f"{_FIELD}.path", str(path),
                              f"dimension '{dim}' has no coordinate variable, so its spacing is unknown")
    return ds[dim]


def _time_seconds(var: Any, time_reference: str | None) -> tuple[np.ndarray, str | None]:
    """Seconds from the reference, and the reference used (ISO string) for CF date-times."""
    field = f"{_FIELD}.time_reference"
    values = var.values
    if np.issubdtype(values.dtype, np.datetime64):
        if time_reference is None:
            ref = values[0]
        else:
            try:
                ref = np.datetime64(str(time_reference).rstrip("Z"))
            except ValueError:
                raise ModelInputError(field, time_reference, "must be an ISO-8601 date-time") from None
        seconds = (values - ref) / np.timedelta64(1, "s")
        return np.asarray(seconds, dtype=float), str(np.datetime_as_string(ref, unit="s"))
    if values.dtype == object:  # cftime date-times (non-standard calendars)
        if time_reference is not None:
            raise ModelInputError(field, time_reference, "is not supported for non-standard calendars")
        return np.array([(v - values[0]).total_seconds() for v in values], dtype=float), None
    units = _units(var)
    if units not in _TIME_UNITS:
        raise ModelInputError(f"{_FIELD}.{var.name}", units or "(no units)",
                              "time units; expected CF 'seconds since <date>' or plain s, min, h")
    if time_reference is not None:
        raise ModelInputError(field, time_reference, "needs a CF date-time axis ('<unit> since <date>')")
    return np.asarray(values, dtype=float) * _TIME_UNITS[units], None


def _open_dataset(xr: Any, path: Path) -> Any:
    """The dataset with CF times decoded, leaving out variables whose time units cannot be decoded.

    Why: products carry auxiliary time-like variables that are not CF date-times, e.g. HYCOM's
    ``tau`` ("hours since analysis"), which makes xarray refuse the whole file. Such variables
    are not velocities or coordinates of the grid; they are dropped, never the time axis itself
    (an undecodable time axis still fails, naming the variable)."""
    try:
        return xr.open_dataset(path)
    except ValueError as first:
        raw = xr.open_dataset(path, decode_times=False)
        try:
            bad = []
            for name in list(raw.variables):
                if name in raw.dims:
                    continue  # a dimension's coordinate (the time axis itself) is never dropped
                try:
                    xr.decode_cf(raw[[name]] if name in raw.data_vars else raw.coords[name].to_dataset())
                except (ValueError, TypeError, OverflowError):
                    bad.append(str(name))
        finally:
            raw.close()
        if not bad:
            raise first
        return xr.open_dataset(path, drop_variables=bad)


def _roms_grid(ds: Any, path: Path, *, depth_m: float | None, time_reference: str | None,
               origin_lat_deg: float | None, origin_lon_deg: float | None, fill_nan: str) -> dict[str, Any]:
    """A ROMS file (models/currents/roms.py) on a regular grid, with the reader's NaN rule."""
    data = read_roms(ds, depth_m=depth_m, origin_lat_deg=origin_lat_deg, origin_lon_deg=origin_lon_deg,
                     time_seconds=lambda var: _time_seconds(var, time_reference), lonlat_to_local=lonlat_to_local_m)
    axes = [("x", data["x_m"]), ("y", data["y_m"])] + ([("time", data["t_s"])] if data["t_s"] is not None else [])
    for name, grid in axes[:2]:
        _axis(name, grid, MIN_SPATIAL_POINTS, "a cubic B-spline")
    data["land"] = _land_nodes([data["east"], data["north"]])
    for key, vn in (("east", "u"), ("north", "v")):
        c = data[key]
        bad = ~np.isfinite(c)
        if bad.any():
            if fill_nan == "zero":
                c[bad] = 0.0
            else:
                raise ModelInputError(f"{_FIELD}.{vn}", _nan_report(vn, c, axes),
                                      "(ROMS land cells or cells outside its rotated domain); set fill_nan: zero "
                                      "to treat them as zero current")
    return data


CROP_PAD_CELLS = 4
"""Grid cells kept beyond the mission's region when a file is cropped (the cubic spline's support
and then some), so the field inside the region is what the whole file gives there."""


def _crop_to_region(axes: list[np.ndarray], comps: list[np.ndarray],
                    region_m: tuple[tuple[float, float], tuple[float, float]]) -> tuple[list[np.ndarray],
                                                                                         list[np.ndarray], Any]:
    """The grid cut to ``region_m`` ((x0, x1), (y0, y1)) plus CROP_PAD_CELLS, if that leaves out
    every NaN (land far from the mission is then harmless); else the grid unchanged."""
    keep = []
    for grid, (lo, hi) in zip(axes[:2], region_m, strict=True):
        i0 = max(0, int(np.searchsorted(grid, lo, side="right")) - 1 - CROP_PAD_CELLS)
        i1 = min(grid.size, int(np.searchsorted(grid, hi, side="left")) + 1 + CROP_PAD_CELLS)
        keep.append(slice(i0, i1))
    cut = [c[keep[0], keep[1]] for c in comps]
    if any((~np.isfinite(c)).any() for c in cut) or any(s.stop - s.start < MIN_SPATIAL_POINTS for s in keep):
        return axes, comps, None
    new_axes = [axes[0][keep[0]], axes[1][keep[1]], *axes[2:]]
    return new_axes, cut, [[float(new_axes[0][0]), float(new_axes[0][-1])], [float(new_axes[1][0]),
                                                                              float(new_axes[1][-1])]]


def _read_netcdf(path: Path, **kwargs: Any) -> dict[str, Any]:
    """The file's grid and velocities; under the process's HDF5 lock (models/currents/hdf5_lock.py)."""
    with HDF5_LOCK:
        return _read_netcdf_locked(path, **kwargs)


def _read_netcdf_locked(path: Path, *, depth_m: float | None, time_reference: str | None,
                        origin_lat_deg: float | None, origin_lon_deg: float | None, fill_nan: str,
                        east_variable: str | None, north_variable: str | None,
                        region_m: tuple[tuple[float, float], tuple[float, float]] | None = None,
                        depth_axis: bool = False) -> dict[str, Any]:
    import xarray as xr  # heavy import, only for gridded fields

    if fill_nan not in ("error", "zero"):
        raise ModelInputError(f"{_FIELD}.fill_nan", fill_nan, "must be 'error' or 'zero'")
    if not isinstance(depth_axis, bool):
        raise ModelInputError(f"{_FIELD}.depth_axis", depth_axis, "must be true or false")
    if depth_axis and depth_m is not None:
        raise ModelInputError(f"{_FIELD}.depth_m", depth_m, "cannot be given with depth_axis: true (every level "
                                                            "is kept; the vehicle's depth state selects it)")
    if depth_m is not None:
        depth_m = _number(f"{_FIELD}.depth_m", depth_m)
    if not path.is_file():
        raise ModelInputError(f"{_FIELD}.path", str(path), "does not exist")
    try:
        ds = _open_dataset(xr, path)
    except (OSError, ValueError) as exc:
        raise ModelInputError(f"{_FIELD}.path", str(path), f"could not be read as NetCDF ({exc})") from None
    with ds:
        if is_roms(ds) and east_variable is None:
            if depth_axis:
                raise ModelInputError(f"{_FIELD}.depth_axis", True, "is not supported for ROMS files (sigma "
                                                                    "levels); read them at one depth_m")
            return _roms_grid(ds, path, depth_m=depth_m, time_reference=time_reference,
                              origin_lat_deg=origin_lat_deg, origin_lon_deg=origin_lon_deg, fill_nan=fill_nan)
        uname, vname = _find_velocity(ds, path, east_variable, north_variable)
        u, v = ds[uname], ds[vname]
        if u.dims != v.dims or u.shape != v.shape:
            raise ModelInputError(f"{_FIELD}.{vname}", f"dims {v.dims} shape {v.shape}",
                                  f"must match {uname}: dims {u.dims} shape {u.shape}")
        roles: dict[str, str] = {}
        for dim in u.dims:
            role = _classify(str(dim), _coordinate(ds, str(dim), path)) if dim in ds.variables else None
            if role is None:
                if u.sizes[dim] == 1:
                    roles[str(dim)] = "single"
                    continue
                _coordinate(ds, str(dim), path)  # raises if missing
                raise ModelInputError(f"{_FIELD}.path", str(path),
                                      f"dimension '{dim}' of {uname} is not x/y, lon/lat, time or depth")
            if role in roles.values():
                raise ModelInputError(f"{_FIELD}.path", str(path), f"has two {role} dimensions in {uname}{u.dims}")
            roles[str(dim)] = role
        found = set(roles.values())
        horiz = ("x", "y") if {"x", "y"} <= found else ("lon", "lat") if {"lon", "lat"} <= found else None
        if horiz is None:
            raise ModelInputError(f"{_FIELD}.path", str(path),
                                  f"dims {u.dims} of {uname} need x/y (m) or lon/lat (degrees) coordinates")
        by_role = {r: d for d, r in roles.items()}
        options: dict[str, Any] = {"fill_nan": fill_nan, "east_variable": uname, "north_variable": vname}
        # depth
        sel: dict[str, int] = {d: 0 for d, r in roles.items() if r == "single"}
        levels = None
        if depth_axis and ("depth" not in by_role or ds[by_role["depth"]].size < 2):
            raise ModelInputError(f"{_FIELD}.depth_axis", True, f"needs a depth axis of 2 or more levels in {uname}")
        if "depth" in by_role:
            dvar = ds[by_role["depth"]]
            depths = np.asarray(dvar.values, dtype=float)
            if str(dvar.attrs.get("positive", "")).lower() == "up":
                depths = -depths
            if depth_axis:
                levels = depths
                options["depth_axis"] = True
            elif depth_m is None:
                if depths.size > 1:
                    raise ModelInputError(f"{_FIELD}.depth_m", None,
                                          f"is required: {uname} has {depths.size} depth levels "
                                          f"{np.round(depths, 2).tolist()} m")
                sel[by_role["depth"]] = 0
            else:
                sel[by_role["depth"]] = int(np.argmin(np.abs(depths - depth_m)))
                options["depth_m"] = depth_m
        elif depth_m is not None:
            raise ModelInputError(f"{_FIELD}.depth_m", depth_m, f"was given but {uname} has no depth axis")
        # time
        t_s, t_ref = None, None
        if "time" in by_role:
            t_s, t_ref = _time_seconds(ds[by_role["time"]], time_reference)
            options["time_reference"] = t_ref
        elif time_reference is not None:
            raise ModelInputError(f"{_FIELD}.time_reference", time_reference, f"was given but {uname} has no time axis")
        # horizontal coordinates
        hx = np.asarray(ds[by_role[horiz[0]]].values, dtype=float)
        hy = np.asarray(ds[by_role[horiz[1]]].values, dtype=float)
        if horiz == ("x", "y"):
            for name, given in (("origin_lat_deg", origin_lat_deg), ("origin_lon_deg", origin_lon_deg)):
                if given is not None:
                    raise ModelInputError(f"{_FIELD}.{name}", given,
                                          "applies to lon/lat grids only; this grid is projected x/y")
            scales = []
            for dim in (by_role["x"], by_role["y"]):
                units = _units(ds[dim]) or "m"
                if units not in _M_UNITS:
                    raise ModelInputError(f"{_FIELD}.{dim}", units, f"units; expected one of {sorted(_M_UNITS)}")
                scales.append(_M_UNITS[units])
            x_m, y_m = hx * scales[0], hy * scales[1]
        else:
            lon_u = hx[0] + (hx - hx[0] + 180.0) % 360.0 - 180.0  # continuous across the date line
            lon0 = 0.5 * (lon_u.min() + lon_u.max()) if origin_lon_deg is None else origin_lon_deg
            lat0 = 0.5 * (hy.min() + hy.max()) if origin_lat_deg is None else origin_lat_deg
            x_m, y_m = lonlat_to_local_m(lon_u, hy, origin_lon_deg=lon0, origin_lat_deg=lat0)
            options["origin_lat_deg"], options["origin_lon_deg"] = float(lat0), float(lon0)
        # values as (x, y[, depth][, t]), in m/s
        zdim = [by_role["depth"]] if levels is not None else []
        order = [by_role[horiz[0]], by_role[horiz[1]]] + zdim + ([by_role["time"]] if t_s is not None else [])
        comps = []
        for var, vn in ((u, uname), (v, vname)):
            units = _units(var).replace(" ", "")
            if units and units not in _SPEED_UNITS:
                raise ModelInputError(f"{_FIELD}.{vn}", var.attrs.get("units"),
                                      "units; expected m s-1 (or m/s, cm s-1)")
            arr = np.asarray(var.isel(sel).transpose(*order).values, dtype=float) * _SPEED_UNITS.get(units, 1.0)
            comps.append(arr)
    # flip strictly decreasing axes (e.g. latitude north to south, depth bottom up) so all increase
    axes = [x_m, y_m] + ([levels] if levels is not None else []) + ([t_s] if t_s is not None else [])
    for i, grid in enumerate(axes):
        if grid.size > 1 and np.all(np.diff(grid) < 0):
            axes[i] = grid[::-1]
            comps = [np.flip(c, axis=i) for c in comps]
    names = [by_role[horiz[0]], by_role[horiz[1]]] + zdim + ([by_role["time"]] if t_s is not None else [])
    minima = [MIN_SPATIAL_POINTS] * 2 + [2] * len(zdim) + [1]
    for name, grid, minimum in zip(names, axes, minima, strict=False):
        _axis(name, grid, minimum, "a cubic B-spline" if minimum > 2 else "a depth axis" if minimum == 2
              else "a time axis")
    if region_m is not None and fill_nan == "error" and any((~np.isfinite(c)).any() for c in comps):
        axes, comps, cropped = _crop_to_region(axes, comps, region_m)
        if cropped is not None:
            options["region_m"] = [list(r) for r in region_m]
    land = _land_nodes(comps)
    for c, vn in zip(comps, (uname, vname), strict=True):
        bad = ~np.isfinite(c)
        if bad.any():
            if fill_nan == "zero":
                c[bad] = 0.0
            else:
                raw_axes = list(zip(names, axes, strict=True))
                raise ModelInputError(f"{_FIELD}.{vn}", _nan_report(vn, c, raw_axes),
                                      "; set fill_nan: zero to treat them as land (zero current, kept out of the plan)")
    t_out = axes[-1] if t_s is not None and axes[-1].size > 1 else None
    if t_s is not None and t_out is None:  # a single time: a steady field
        comps = [c[..., 0] for c in comps]
    return {"x_m": axes[0], "y_m": axes[1], "t_s": t_out, "east": comps[0], "north": comps[1],
            "options": options, "land": land, "depth_levels_m": axes[2] if levels is not None else None}


def _land_nodes(comps: Sequence[np.ndarray]) -> np.ndarray:
    """Grid nodes [ix, iy] where either component is missing at any time (land or fill)."""
    bad = np.zeros(comps[0].shape[:2], dtype=bool)
    for c in comps:
        nan = ~np.isfinite(c)
        bad |= nan.reshape(nan.shape[0], nan.shape[1], -1).any(axis=2)
    return bad


# -- writing -----------------------------------------------------------------------------
def write_netcdf(
    field: CurrentField,
    path: str | os.PathLike[str],
    x_m: Any,
    y_m: Any,
    t_s: Any | None = None,
    *,
    origin_lat_deg: float | None = None,
    origin_lon_deg: float | None = None,
    time_reference: str = "2000-01-01T00:00:00",
    depth_m: float | None = None,
    depths_m: Sequence[float] | None = None,
    names: tuple[str, str] = ("uo", "vo"),
    dtype: Literal["float32", "float64"] = "float64",
    compress: bool = True,
    attrs: dict[str, Any] | None = None,
) -> Path:
    """Sample ``field`` on the grid x_m x y_m (x t_s) and write it as CF-1.8 NetCDF.

    Coordinates are projected x/y (m) or, with ``origin_lat_deg``/``origin_lon_deg``,
    longitude/latitude (the inverse of :func:`lonlat_to_local_m` about that origin).
    Times t_s are written as 'seconds since time_reference'. ``depth_m`` adds a depth axis
    of one level; ``depths_m`` one of several levels (m, positive down), at which a
    depth-varying field is sampled (a planar field is the same at every level). Variables
    ``names`` carry the CF standard names eastward/northward sea-water velocity in m s-1,
    dimensions (time, depth, y|lat, x|lon). ``attrs`` are added to the global attributes.
    Returns the path.
    """
    import xarray as xr

    xs = _axis("x_m", x_m, 1, "writing")
    ys = _axis("y_m", y_m, 1, "writing")
    ts = None if t_s is None else _axis("t_s", t_s, 1, "writing")
    if dtype not in ("float32", "float64"):
        raise ModelInputError("dtype", dtype, "must be 'float32' or 'float64'")
    geo = origin_lat_deg is not None or origin_lon_deg is not None
    if geo and (origin_lat_deg is None or origin_lon_deg is None):
        raise ModelInputError("origin_lat_deg/origin_lon_deg", (origin_lat_deg, origin_lon_deg),
                              "must be given together")
    if depth_m is not None and depths_m is not None:
        raise ModelInputError("depths_m", depths_m, "cannot be given with depth_m")
    levels = None if depths_m is None else _axis("depths_m", depths_m, 1, "writing")
    if levels is None and field.point_dims == 3:
        if depth_m is None:
            raise ModelInputError("depths_m", None, f"is required: the {field.kind} field varies with depth")
        levels = np.array([float(depth_m)])
    tt = np.array([0.0]) if ts is None else ts
    zz = np.array([0.0]) if levels is None else levels
    X, Y, Z, T = np.meshgrid(xs, ys, zz, tt, indexing="ij")
    pts = [X.ravel(), Y.ravel()] + ([Z.ravel()] if field.point_dims == 3 else [])
    vel = field.velocity(np.vstack(pts), T.ravel()).reshape(2, *X.shape)
    u, v = (np.transpose(vel[i], (3, 2, 1, 0)) for i in range(2))  # (x, y, z, t) -> (t, z, y, x)
    dims: list[str] = ["time"] if ts is not None else []
    if depth_m is not None or levels is not None:
        dims.append("depth")
    else:
        u, v = u[:, 0], v[:, 0]
    if ts is None:
        u, v = u[0], v[0]
    coords: dict[str, Any] = {}
    if geo:
        lon, _ = local_m_to_lonlat(xs, np.zeros_like(xs), origin_lon_deg=origin_lon_deg,
                                   origin_lat_deg=origin_lat_deg)
        _, lat = local_m_to_lonlat(np.zeros_like(ys), ys, origin_lon_deg=origin_lon_deg,
                                   origin_lat_deg=origin_lat_deg)
        hdims = ["lat", "lon"]
        coords["lon"] = ("lon", lon, {"standard_name": "longitude", "long_name": "longitude",
                                      "units": "degrees_east", "axis": "X"})
        coords["lat"] = ("lat", lat, {"standard_name": "latitude", "long_name": "latitude",
                                      "units": "degrees_north", "axis": "Y"})
    else:
        hdims = ["y", "x"]
        coords["x"] = ("x", xs, {"standard_name": "projection_x_coordinate", "units": "m", "axis": "X",
                                 "long_name": "x (east) in the local plan frame"})
        coords["y"] = ("y", ys, {"standard_name": "projection_y_coordinate", "units": "m", "axis": "Y",
                                 "long_name": "y (north) in the local plan frame"})
    if ts is not None:
        coords["time"] = ("time", ts, {"standard_name": "time", "axis": "T", "calendar": "standard",
                                       "units": f"seconds since {time_reference}"})
    if depth_m is not None or levels is not None:
        coords["depth"] = ("depth", np.array([float(depth_m)]) if levels is None else levels,
                           {"standard_name": "depth", "units": "m", "positive": "down", "axis": "Z"})
    all_dims = dims + hdims
    data_vars = {
        names[0]: (all_dims, u, {"standard_name": EAST_STANDARD_NAME, "units": "m s-1",
                                 "long_name": "eastward sea water velocity"}),
        names[1]: (all_dims, v, {"standard_name": NORTH_STANDARD_NAME, "units": "m s-1",
                                 "long_name": "northward sea water velocity"}),
    }
    gattrs = {"Conventions": "CF-1.8", "source": "tidepath models.currents.gridded.write_netcdf",
              "tidepath_field_spec": json.dumps(field.spec())}
    if geo:
        gattrs["local_frame_origin"] = f"lat {origin_lat_deg} deg, lon {origin_lon_deg} deg (equirectangular)"
    gattrs.update(attrs or {})
    ds = xr.Dataset(data_vars=data_vars, coords=coords, attrs=gattrs)
    enc: dict[str, dict[str, Any]] = {}
    for name in names:
        enc[name] = {"dtype": dtype, "_FillValue": None}
        if compress:
            enc[name].update({"zlib": True, "complevel": 4, "shuffle": True})
    for name in coords:
        enc[name] = {"dtype": "float64", "_FillValue": None}
    out = Path(path)
    with HDF5_LOCK:
        ds.to_netcdf(out, encoding=enc, engine="netcdf4")
    return out
