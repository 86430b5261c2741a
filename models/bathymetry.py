"""A bathymetry grid (GEBCO-style NetCDF) in the local plan frame, and the seabed as an obstacle.

What it reads: GEBCO's convention, ``elevation`` (m, positive up, negative below sea level) on
``lat``/``lon`` in degrees; also a variable with standard_name ``sea_floor_depth_below_geoid``
or ``sea_floor_depth_below_sea_surface`` or named ``depth`` (m, positive down), and projected
``x``/``y`` axes in metres. Longitudes and latitudes are projected about an origin with the same
equirectangular projection as the current files (models/currents/gridded.py), so the seabed
and the current share the plan frame (x east, y north, m).

Why an obstacle: a planar plan runs at one depth; where the seabed is shallower than that
depth plus a clearance the vehicle would hit it, so those cells become keep-out cells
(:mod:`models.obstacles`), as land does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from models.currents.gridded import _classify, lonlat_to_local_m
from models.currents.hdf5_lock import HDF5_LOCK
from models.errors import ModelInputError
from models.obstacles import ObstacleField

_FIELD = "limits.land.bathymetry"
ELEVATION_NAMES = ("elevation", "z", "topo", "height")
DEPTH_STANDARD_NAMES = ("sea_floor_depth_below_geoid", "sea_floor_depth_below_sea_surface",
                        "sea_floor_depth_below_mean_sea_level")
ELEVATION_STANDARD_NAMES = ("height_above_mean_sea_level", "height_above_reference_ellipsoid",
                            "surface_altitude")


@dataclass(frozen=True)
class Bathymetry:
    """Seabed elevation (m, positive up; -depth) at grid nodes ``x_m`` x ``y_m`` [ix, iy]."""

    x_m: np.ndarray
    y_m: np.ndarray
    elevation_m: np.ndarray
    variable: str
    origin_lat_deg: float | None = None
    origin_lon_deg: float | None = None

    def obstacle(self, depth_m: float, clearance_m: float) -> ObstacleField | None:
        """Cells where the seabed is shallower than ``depth_m + clearance_m`` (or land); beyond
        the grid the seabed is unknown, so the plan is kept inside it."""
        limit = -(float(depth_m) + float(clearance_m))
        blocked = ~np.isfinite(self.elevation_m) | (self.elevation_m > limit)
        return ObstacleField.from_cells(self.x_m, self.y_m, blocked,
                                        f"seabed shallower than {-limit:g} m (depth {depth_m:g} m + clearance "
                                        f"{clearance_m:g} m) or outside the bathymetry grid", outside_blocked=True)


def _pick_variable(ds: Any, path: Path, variable: str | None) -> tuple[str, float]:
    """(name, sign) of the seabed variable: sign +1 for elevation (up), -1 for depth (down)."""
    names = [str(v) for v in ds.data_vars]
    if variable is not None:
        if variable not in ds.data_vars:
            raise ModelInputError(f"{_FIELD}.variable", variable, f"is not a variable of {path.name}; it has {names}")
        std = str(ds[variable].attrs.get("standard_name", "")).lower()
        positive = str(ds[variable].attrs.get("positive", "")).lower()
        down = std in DEPTH_STANDARD_NAMES or positive == "down" or variable.lower() == "depth"
        return variable, -1.0 if down else 1.0
    for name in names:
        std = str(ds[name].attrs.get("standard_name", "")).lower()
        if std in ELEVATION_STANDARD_NAMES:
            return name, 1.0
        if std in DEPTH_STANDARD_NAMES:
            return name, -1.0
    for name in ELEVATION_NAMES:
        if name in ds.data_vars and ds[name].ndim == 2:
            return name, 1.0
    if "depth" in ds.data_vars and ds["depth"].ndim == 2:
        return "depth", -1.0
    raise ModelInputError(f"{_FIELD}.path", path.name,
                          f"has no seabed variable: looked for standard_name {', '.join(ELEVATION_STANDARD_NAMES)} "
                          f"(up) or {', '.join(DEPTH_STANDARD_NAMES)} (down), and the names "
                          f"{', '.join(ELEVATION_NAMES)} or depth; its variables are {names}")


def read_bathymetry(path: str | Path, *, variable: str | None = None, origin_lat_deg: float | None = None,
                    origin_lon_deg: float | None = None) -> Bathymetry:
    """Read a bathymetry grid; lon/lat grids are projected about the origin (default: the
    grid's centre). Raises ModelInputError naming the variable or dimension it could not use."""
    import xarray as xr  # heavy import, only when a bathymetry file is used

    p = Path(path)
    if not p.is_file():
        raise ModelInputError(f"{_FIELD}.path", p.name, "does not exist")
    with HDF5_LOCK:
        try:
            ds = xr.open_dataset(p)
        except (OSError, ValueError) as exc:
            raise ModelInputError(f"{_FIELD}.path", p.name, f"could not be read as NetCDF ({exc})") from None
        with ds:
            name, sign = _pick_variable(ds, p, variable)
            var = ds[name]
            if var.ndim != 2:
                raise ModelInputError(f"{_FIELD}.variable", name,
                                      f"must be 2-D (lat, lon or y, x); it has dims {var.dims}")
            roles: dict[str, str] = {}
            for dim in var.dims:
                if dim not in ds.variables:
                    raise ModelInputError(f"{_FIELD}.path", p.name, f"dimension '{dim}' of {name} has no coordinate")
                role = _classify(str(dim), ds[dim])
                if role not in ("lon", "lat", "x", "y"):
                    raise ModelInputError(f"{_FIELD}.path", p.name,
                                          f"dimension '{dim}' of {name} is not lon/lat or x/y")
                roles[role] = str(dim)
            if {"lon", "lat"} <= set(roles):
                hx, hy, order = "lon", "lat", (roles["lon"], roles["lat"])
            elif {"x", "y"} <= set(roles):
                hx, hy, order = "x", "y", (roles["x"], roles["y"])
            else:
                raise ModelInputError(f"{_FIELD}.path", p.name, f"dims {var.dims} of {name} need lon/lat or x/y")
            ax = np.asarray(ds[roles[hx]].values, dtype=float)
            ay = np.asarray(ds[roles[hy]].values, dtype=float)
            values = sign * np.asarray(var.transpose(*order).values, dtype=float)
    lat0 = lon0 = None
    if hx == "lon":
        lon_u = ax[0] + (ax - ax[0] + 180.0) % 360.0 - 180.0
        lon0 = 0.5 * (lon_u.min() + lon_u.max()) if origin_lon_deg is None else float(origin_lon_deg)
        lat0 = 0.5 * (ay.min() + ay.max()) if origin_lat_deg is None else float(origin_lat_deg)
        x_m, y_m = lonlat_to_local_m(lon_u, ay, origin_lon_deg=lon0, origin_lat_deg=lat0)
    else:
        x_m, y_m = ax, ay
    for i, grid in enumerate((x_m, y_m)):
        if grid.size > 1 and np.all(np.diff(grid) < 0):
            if i == 0:
                x_m, values = x_m[::-1], values[::-1, :]
            else:
                y_m, values = y_m[::-1], values[:, ::-1]
    for dim, grid in ((order[0], x_m), (order[1], y_m)):
        if grid.size < 2 or np.any(np.diff(grid) <= 0):
            raise ModelInputError(f"{_FIELD}.path", p.name, f"axis '{dim}' must be strictly monotonic with >= 2 points")
    return Bathymetry(np.asarray(x_m, float), np.asarray(y_m, float), values, name, lat0, lon0)


def write_gebco_netcdf(path: str | Path, lon_deg: np.ndarray, lat_deg: np.ndarray, elevation_m: np.ndarray) -> Path:
    """Write a GEBCO-style file: int16 ``elevation`` (m, positive up) [lat, lon] on lat/lon axes
    in degrees (for tests and examples)."""
    import xarray as xr

    ds = xr.Dataset(
        {"elevation": (("lat", "lon"), np.round(np.asarray(elevation_m, float).T).astype("int16"),
                       {"standard_name": "height_above_mean_sea_level", "units": "m",
                        "long_name": "Elevation relative to sea level"})},
        coords={"lat": ("lat", np.asarray(lat_deg, float), {"standard_name": "latitude", "units": "degrees_north"}),
                "lon": ("lon", np.asarray(lon_deg, float), {"standard_name": "longitude", "units": "degrees_east"})},
        attrs={"Conventions": "CF-1.6", "title": "GEBCO-style synthetic bathymetry"})
    out = Path(path)
    with HDF5_LOCK:
        ds.to_netcdf(out)
    return out
