"""GeoJSON (RFC 7946): the track as one LineString with per-point times (``track.geojson``)."""

from __future__ import annotations

from datetime import timedelta
from typing import Any

import numpy as np

from api.exports.common import path_length_m, plan_origin, plan_properties, plan_start_time, plan_track, to_lonlat
from api.exports.format import ExportFormat
from models.errors import ModelInputError

GEOJSON_WGS84_COORDINATES = "wgs84_lon_lat_deg"
"""``properties.coordinates_are``: always WGS-84 longitude/latitude in degrees."""


def track_geojson(doc: dict[str, Any]) -> dict[str, Any]:
    """The planned track as a GeoJSON FeatureCollection with one LineString Feature.

    With an ``origin``: coordinates are [lon, lat] in WGS-84 degrees (RFC 7946 §3.1.1),
    from the local metres by the equirectangular projection of
    :func:`models.currents.gridded.local_m_to_lonlat`; ``lonlat_to_local_m`` inverts it.
    Coordinates are written at full double precision (not RFC 7946's suggested 6
    decimals, ~0.1 m) so the track converts back to the plan to well under 1 mm.

    Without an origin there is no GeoJSON: RFC 7946 positions are WGS-84 longitude and
    latitude only (the 2008 "crs" member is gone), and local metres written there would be
    drawn by any GIS as if they were degrees (a plan near 60 E, 30 N). It raises
    ModelInputError on ``origin``; the CSV export carries the local metres.

    With a known depth ``z_m`` each position gets a third element, z in metres (up
    positive, negative below the sea surface; RFC 7946 calls it altitude or elevation); a
    plan with a depth state (abe_3d) gives each position its own planned z = -depth.

    Properties: ``times_s`` (plan time of each position, s; as many as positions), with a
    ``start_time`` also ``start_time`` (ISO 8601, the wall-clock time of t = 0 s) and
    ``coordTimes`` (ISO 8601 per position, the convention of GPX converters), plus the
    plan's id, vehicle, status and energy.
    """
    track = plan_track(doc)
    origin = plan_origin(doc)
    if origin is None:
        raise ModelInputError("origin", None, "is needed for GeoJSON, whose positions are WGS-84 longitude/latitude "
                                              "(RFC 7946): give the mission an origin or lat/lon positions (the CSV "
                                              "export has the local metres)")
    lon, lat = to_lonlat(track, origin)
    cols = [lon, lat]
    z_series = track.z_series_m()  # the planned depth per point (z = -depth), or the constant z_m
    if z_series is not None:
        cols.append(z_series)
    coords = np.column_stack(cols).tolist()
    props: dict[str, Any] = {
        **plan_properties(doc),
        "coordinates_are": GEOJSON_WGS84_COORDINATES,
        "frame": doc.get("frame"),
        "origin": {"lat_deg": origin[0], "lon_deg": origin[1]},
        "z_m": track.z_m,
        **({"z_per_point": "the planned depth of each position as z = -depth (m, up)"}
           if track.z_points_m is not None else {}),
        "times_s": track.t_s.tolist(),
        "duration_s": float(track.t_s[-1] - track.t_s[0]),
        "length_m": path_length_m(track),
    }
    start = plan_start_time(doc)
    if start is not None:
        props["start_time"] = start.isoformat()
        props["coordTimes"] = [(start + timedelta(seconds=float(t))).isoformat() for t in track.t_s]
    feature: dict[str, Any] = {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coords},
        "properties": props,
    }
    if isinstance(doc.get("plan_id"), str | int) and not isinstance(doc.get("plan_id"), bool):
        feature["id"] = doc["plan_id"]  # RFC 7946 §3.2: a string or a number, else absent
    return {"type": "FeatureCollection", "features": [feature]}


# -- IMC ------------------------------------------------------------------------------------------


def _render(doc: dict[str, Any], current_field: Any = None) -> dict[str, Any]:
    return track_geojson(doc)


FORMAT = ExportFormat("geojson", "track.geojson", "application/geo+json", _render, needs_origin=True, order=20)
