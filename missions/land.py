"""The mission's land and shallow seabed as one keep-out field (``limits.land``).

Sources: the current file's cells without data (land, masked or fill values, which
``fill_nan: zero`` reads as zero current) and, when given, a bathymetry grid whose seabed is
shallower than the mission depth plus a clearance. Both become one signed distance field
(models/obstacles.py) that the plan keeps ``margin_m`` from (docs/models.md §6.9).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from missions.datafiles import display_path, resolve_data_path
from missions.document import Mission
from missions.errors import MissionValidationError, format_value
from missions.parts import mission_depth_m
from models.bathymetry import read_bathymetry
from models.currents import GriddedCurrent
from models.currents.base import CurrentField
from models.errors import ModelInputError
from models.obstacles import ObstacleField
from optimizer.problem import LandKeepOut

LAND_LABEL = "land (cells the current file has no data for)"


def build_land(mission: Mission, current: CurrentField | None, *, data_dir: str | Path,
               mission_dir: str | Path | None = None) -> tuple[LandKeepOut | None, list[str]]:
    """The mission's land keep-out (None: nothing to keep out) and notes on what was used."""
    spec = mission.limits.land
    notes: list[str] = []
    fields: list[ObstacleField | None] = []
    land_mask = current.land_mask if isinstance(current, GriddedCurrent) else None
    if land_mask is not None:
        n = int(land_mask.sum())
        if spec is not None and not spec.from_current:
            notes.append(f"the current file's {n} land cells are not kept out (limits.land.from_current: false); "
                         "the plan may cross them, where the current reads zero")
        else:
            fields.append(ObstacleField.from_cells(current.x_m, current.y_m, land_mask, LAND_LABEL))  # type: ignore[union-attr]
    if spec is not None and spec.bathymetry is not None:
        fields.append(_seabed(mission, current, spec, data_dir=data_dir, mission_dir=mission_dir))
    field = ObstacleField.union(fields, " and ".join(f.label for f in fields if f is not None) or None)
    if field is None:
        if spec is not None and spec.bathymetry is not None:
            notes.append(f"the seabed is deeper than depth + clearance everywhere in {spec.bathymetry.path!r}; "
                         "nothing to keep out")
        return None, notes
    margin = spec.margin_m if spec is not None else 0.0
    keep = LandKeepOut(obstacle=field, margin_m=margin)
    notes.append(f"kept out: {field.label}, {field.cells} cells, margin {margin:g} m "
                 f"(distance field on a {field.pixel_m:.3g} m raster)")
    _check_points(mission, keep)
    return keep, notes


def _seabed(mission: Mission, current: CurrentField | None, spec: Any, *, data_dir: str | Path,
            mission_dir: str | Path | None) -> ObstacleField | None:
    bs = spec.bathymetry
    depth = mission_depth_m(mission)
    where = "limits.land.bathymetry"
    if depth is None:
        raise MissionValidationError.single(
            f"{where}.path", bs.path, "needs the mission's depth (depth_m) to know which seabed is too shallow")
    path = resolve_data_path(bs.path, mission_dir=mission_dir, data_dir=data_dir, field=f"{where}.path")
    lat0 = lon0 = None
    if mission.origin is not None:
        lat0, lon0 = mission.origin.lat_deg, mission.origin.lon_deg
    elif isinstance(current, GriddedCurrent) and current.source and "origin_lat_deg" in current.source:
        lat0, lon0 = current.source["origin_lat_deg"], current.source["origin_lon_deg"]
    try:
        bathy = read_bathymetry(path, variable=bs.variable, origin_lat_deg=lat0, origin_lon_deg=lon0)
    except ModelInputError as exc:
        name = exc.field if exc.field.startswith(where) else f"{where}.path"
        value = bs.path if name == f"{where}.path" else exc.value
        raise MissionValidationError.single(
            name, value, display_path(f"{format_value(value)} {exc.expected}", bs.path, path, data_dir)) from exc
    except (OSError, RuntimeError, ValueError, KeyError, IndexError) as exc:
        reason = display_path(" ".join(str(exc).split()), bs.path, path, data_dir)
        raise MissionValidationError.single(f"{where}.path", bs.path,
                                            f"{bs.path!r} could not be read as NetCDF ({type(exc).__name__}: "
                                            f"{reason})") from exc
    if bathy.origin_lat_deg is not None and lat0 is None:
        raise MissionValidationError.single(
            f"{where}.path", bs.path, "is on lon/lat: give the mission's origin (or a lon/lat current file) so the "
                                      "seabed and the mission share one frame")
    return bathy.obstacle(depth, bs.clearance_m)


def _check_points(mission: Mission, keep: LandKeepOut) -> None:
    """The plan's fixed points (start, goal, waypoints, station) must lie in open water, at
    least the margin from land; else the mission is refused naming each point."""
    pts = [(path, [float(p[0]), float(p[1])]) for path, p in mission.geometry.fixed_points(mission)]
    if not pts:
        return
    d = keep.obstacle.distance_m(np.array([p for _, p in pts]))
    label, margin = keep.obstacle.label, keep.margin_m
    problems = [{"field": name, "value": p,
                 "message": f"({p[0]:g}, {p[1]:g}) m lies on {label}" if dist < 0 else
                 f"({p[0]:g}, {p[1]:g}) m is {dist:.1f} m from {label} (at least; the keep-out's distance field on "
                 f"a {keep.obstacle.pixel_m:.3g} m raster), inside the margin {margin:g} m"}
                for (name, p), dist in zip(pts, d, strict=True) if dist < margin]
    if problems:
        raise MissionValidationError(problems)
