"""Exports of a plan document (``plan.json``, schema tidepath.plan/1) for other tools, found by module.

Every module here that declares ``FORMAT`` (an :class:`ExportFormat`) is an export: the CLI
writes each applicable one next to plan.json, and the API serves it at
``GET /v1/plans/{id}/export?format=<name>``. Adding an export is adding one module. Exports
are pure functions of the document (a plain dict, as :func:`api.service.plan_document` writes
it or as the API stores it); nothing here builds or solves a problem, so an export of a stored
plan is reproducible without the solver.

- ``geojson`` - :func:`track_geojson`, RFC 7946 (track.geojson);
- ``imc`` - :func:`imc_follow_trajectory`, an LSTS IMC FollowTrajectory (DUNE, Neptus);
- ``qgc`` - :func:`qgc_plan`, a QGroundControl .plan (needs a geographic origin);
- ``csv`` - :func:`trajectory_csv`, the trajectory's columns;
- ``png`` - the plan's figure (:mod:`api.plot`).
"""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache
from types import MappingProxyType

from api.exports.common import (
    MissionGeometry,
    Track,
    cumulative_energy_J,
    mission_geometry,
    plan_depth_z_m,
    plan_origin,
    plan_start_time,
    plan_track,
)
from api.exports.format import ExportFormat
from api.exports.geojson import GEOJSON_WGS84_COORDINATES, track_geojson
from api.exports.imc import IMC_FOLLOW_TRAJECTORY_ID, IMC_TRAJECTORY_POINT_ID, imc_follow_trajectory
from api.exports.qgc import decimate_path, qgc_plan
from api.exports.table import trajectory_csv

_NOT_FORMATS = frozenset({"common", "format"})


@cache
def formats() -> MappingProxyType[str, ExportFormat]:
    """Every export format by name, in listing order."""
    found: list[ExportFormat] = []
    for info in pkgutil.iter_modules(__path__):
        if info.name in _NOT_FORMATS:
            continue
        fmt = getattr(importlib.import_module(f"{__name__}.{info.name}"), "FORMAT", None)
        if fmt is not None:
            found.append(fmt)
    return MappingProxyType({f.name: f for f in sorted(found, key=lambda f: (f.order, f.name))})


__all__ = [
    "GEOJSON_WGS84_COORDINATES",
    "IMC_FOLLOW_TRAJECTORY_ID",
    "IMC_TRAJECTORY_POINT_ID",
    "ExportFormat",
    "MissionGeometry",
    "Track",
    "cumulative_energy_J",
    "decimate_path",
    "formats",
    "imc_follow_trajectory",
    "mission_geometry",
    "plan_depth_z_m",
    "plan_origin",
    "plan_start_time",
    "plan_track",
    "qgc_plan",
    "track_geojson",
    "trajectory_csv",
]
