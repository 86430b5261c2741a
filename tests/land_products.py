"""Small files with land and seabed for the land tests, in the products' own conventions.

- :func:`write_cmems_peninsula`: a Copernicus-Marine-style current (float32 ``uo``/``vo``,
  NaN over land) on a fine lon/lat grid with a peninsula reaching from the south edge across
  the line between the test mission's start and goal.
- :func:`write_gebco_ridge`: a GEBCO-style ``elevation`` grid (int16 m, positive up) with a
  ridge shallower than the mission depth across the same line and a gap at its north end.

Both grids start at (ORIGIN_LON_DEG, ORIGIN_LAT_DEG), which the missions use as their origin,
so a node's local position is its offset from the corner (x east, y north, m).
"""

from __future__ import annotations

from pathlib import Path

import netCDF4
import numpy as np

from models.bathymetry import write_gebco_netcdf
from models.currents import local_m_to_lonlat

ORIGIN_LAT_DEG, ORIGIN_LON_DEG = 41.52, -70.67
CELL_M = 10.0
X_M = np.arange(0.0, 301.0, CELL_M)
Y_M = np.arange(0.0, 201.0, CELL_M)
PENINSULA = {"x_m": (100.0, 130.0), "y_max_m": 110.0}
"""Land nodes: x in [100, 130] m and y <= 110 m (each owns its 10 m cell)."""
CURRENT_EAST_M_S = 0.02


def _lonlat() -> tuple[np.ndarray, np.ndarray]:
    lon, _ = local_m_to_lonlat(X_M, np.zeros_like(X_M), origin_lon_deg=ORIGIN_LON_DEG, origin_lat_deg=ORIGIN_LAT_DEG)
    _, lat = local_m_to_lonlat(np.zeros_like(Y_M), Y_M, origin_lon_deg=ORIGIN_LON_DEG, origin_lat_deg=ORIGIN_LAT_DEG)
    return np.asarray(lon), np.asarray(lat)


def peninsula_mask() -> np.ndarray:
    """Land nodes [ix, iy] of :func:`write_cmems_peninsula`."""
    X, Y = np.meshgrid(X_M, Y_M, indexing="ij")
    x0, x1 = PENINSULA["x_m"]
    return (X - x0 > -1e-6) & (x1 - X > -1e-6) & (PENINSULA["y_max_m"] - Y > -1e-6)


def land_cells_distance_m(points_m: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Exact distance (m) from points (n, 2) to the union of the land nodes' 10 m cells."""
    ix, iy = np.nonzero(mask)
    cx, cy = X_M[ix], Y_M[iy]
    p = np.atleast_2d(points_m)
    dx = np.maximum(np.abs(p[:, None, 0] - cx[None, :]) - 0.5 * CELL_M, 0.0)
    dy = np.maximum(np.abs(p[:, None, 1] - cy[None, :]) - 0.5 * CELL_M, 0.0)
    return np.min(np.hypot(dx, dy), axis=1)


def write_cmems_peninsula(path: Path) -> Path:
    """A steady CMEMS-style current: 0.02 m/s east in the water, NaN on the peninsula."""
    lon, lat = _lonlat()
    land = peninsula_mask()
    with netCDF4.Dataset(str(path), "w") as ds:
        for dim, n in (("time", 1), ("depth", 1), ("latitude", lat.size), ("longitude", lon.size)):
            ds.createDimension(dim, n)
        t = ds.createVariable("time", "f8", ("time",))
        t.units, t.standard_name, t.calendar = "hours since 1950-01-01", "time", "gregorian"
        t[:] = [671496.0]  # 2026-08-10T00:00Z; a single time is a steady field
        d = ds.createVariable("depth", "f4", ("depth",))
        d.units, d.positive, d.standard_name = "m", "down", "depth"
        d[:] = [0.494]
        la = ds.createVariable("latitude", "f8", ("latitude",))
        la.units, la.standard_name = "degrees_north", "latitude"
        la[:] = lat
        lo = ds.createVariable("longitude", "f8", ("longitude",))
        lo.units, lo.standard_name = "degrees_east", "longitude"
        lo[:] = lon
        for name, std, value in (("uo", "eastward_sea_water_velocity", CURRENT_EAST_M_S),
                                 ("vo", "northward_sea_water_velocity", 0.0)):
            var = ds.createVariable(name, "f4", ("time", "depth", "latitude", "longitude"), fill_value=np.nan)
            var.units, var.standard_name = "m s-1", std
            data = np.full((1, 1, lat.size, lon.size), value)
            data[0, 0][land.T] = np.nan
            var[:] = data
    return path


RIDGE = {"x_m": (140.0, 170.0), "gap_y_m": 160.0, "top_m": -12.0, "floor_m": -60.0}
"""A ridge (elevation -12 m) at x in [140, 170] m from the south edge to y < 160 m; -60 m elsewhere."""


def ridge_mask(depth_m: float, clearance_m: float) -> np.ndarray:
    X, Y = np.meshgrid(X_M, Y_M, indexing="ij")
    x0, x1 = RIDGE["x_m"]
    ridge = (X - x0 > -1e-6) & (x1 - X > -1e-6) & (RIDGE["gap_y_m"] - Y > 0)
    elev = np.where(ridge, RIDGE["top_m"], RIDGE["floor_m"])
    return elev > -(depth_m + clearance_m)


def write_gebco_ridge(path: Path) -> Path:
    """The ridge as a GEBCO file (elevation int16, m, positive up, [lat, lon])."""
    lon, lat = _lonlat()
    X, Y = np.meshgrid(X_M, Y_M, indexing="ij")
    x0, x1 = RIDGE["x_m"]
    ridge = (X - x0 > -1e-6) & (x1 - X > -1e-6) & (RIDGE["gap_y_m"] - Y > 0)
    elev = np.where(ridge, RIDGE["top_m"], RIDGE["floor_m"])
    return write_gebco_netcdf(path, lon, lat, elev)
