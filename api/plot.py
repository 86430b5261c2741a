"""plan.png: one figure that shows what a plan does and what it costs.

Panels: (1) the path in the local plan frame (x east, y north, m; equal aspect) over the
current field as arrows, with the start, the goal, waypoints, keep-out zones and the
operating area of the mission; (2) speed through the water and over ground; (3) the
controls, one y axis per unit; (4) electrical power (total and its terms) and the
cumulative energy in Wh; (5) for a plan with a depth state (abe_3d) the depth profile with its
band and, when the document carries it, the seabed under the path and the altitude band. A
plan without a trajectory (infeasible, solver error) still gets a plan.png: a page that says
so, with the solver's message and diagnosis, so the output directory always explains itself.

Rendering uses matplotlib's Agg canvas on a bare :class:`~matplotlib.figure.Figure`
(no pyplot, no display, no global backend state), so it is safe in the HTTP server's
worker threads. About 0.3 s per figure.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from api.exports.common import cumulative_energy_J, mission_geometry, plan_track
from models.currents.base import CurrentField
from models.currents.depth import AtDepth, planar_view
from models.errors import ModelInputError

FIGSIZE_IN = (12.0, 9.0)
DPI = 100
PNG_SIZE_PX = (int(FIGSIZE_IN[0] * DPI), int(FIGSIZE_IN[1] * DPI))
"""(width, height) of plan.png in pixels."""
QUIVER_POINTS_LONG_SIDE = 21
PATH_PANEL_ASPECT = 1.25  # height / width of the path panel (left column, full height)
POWER_TERMS_PLOTTED = ("propulsion", "actuators", "hotel")


def plot_plan(doc: dict[str, Any], path: str | Path, *, current_field: CurrentField | None = None) -> Path:
    """Write plan.png for a plan document to ``path`` and return the path.

    ``current_field`` (a models.currents field) draws the current under the path,
    sampled on a grid covering the path and the mission geometry with a margin, at the
    plan's mid time; None draws no arrows. A document without a trajectory gives a page
    stating the plan's status, message and diagnosis (it does not raise).
    """
    fig = plan_figure(doc, current_field=current_field)
    out = Path(path)
    FigureCanvasAgg(fig).print_png(str(out))
    return out


def plan_figure(doc: dict[str, Any], *, current_field: CurrentField | None = None) -> Figure:
    """The plan.png figure (not saved), for callers that render elsewhere and for tests."""
    if not isinstance(doc, dict):
        raise ModelInputError("plan", type(doc).__name__, "must be a plan document (a JSON object)")
    fig = Figure(figsize=FIGSIZE_IN, dpi=DPI, layout="constrained")
    if not isinstance(doc.get("trajectory"), dict):
        _no_trajectory_page(fig, doc)
        return fig
    track = plan_track(doc)
    traj = doc["trajectory"]
    units: dict[str, str] = traj.get("units") or {}
    if current_field is not None and current_field.point_dims == 3:  # maps of a depth-varying current:
        z = track.z_points_m                                        # at the plan's median depth
        current_field = planar_view(current_field, float(np.median(-np.asarray(z))) if z is not None else 0.0)
    instants = _instants_s(current_field, track, _bbox(track, mission_geometry(doc))) if current_field else []
    n_right = 3 if track.z_points_m is None else 4  # a plan with a depth state gets a depth profile
    if instants:  # a current that changes over the plan: a row of maps at several instants
        grid = fig.add_gridspec(n_right + 1, 2, width_ratios=(1.05, 1.0), height_ratios=(1.0,) * n_right + (1.25,))
        row = grid[n_right, :].subgridspec(1, len(instants))
        vmax = _max_speed_m_s(current_field, track, _bbox(track, mission_geometry(doc)), instants)
        for k, t in enumerate(instants):
            _instant_panel(fig.add_subplot(row[0, k]), doc, track, current_field, t, vmax)
    else:
        grid = fig.add_gridspec(n_right, 2, width_ratios=(1.05, 1.0))
    ax_path = fig.add_subplot(grid[:n_right, 0])
    ax_speed = fig.add_subplot(grid[0, 1])
    ax_ctrl = fig.add_subplot(grid[1, 1], sharex=ax_speed)
    ax_power = fig.add_subplot(grid[2, 1], sharex=ax_speed)
    _path_panel(ax_path, doc, track, current_field)
    _speed_panel(ax_speed, doc, track, current_field)
    _controls_panel(ax_ctrl, traj, track.t_s, units)
    _power_panel(ax_power, doc, traj, track.t_s)
    last = ax_power
    if n_right == 4:
        last = fig.add_subplot(grid[3, 1], sharex=ax_speed)
        _depth_panel(last, doc, track)
    last.set_xlabel("time t (s)")
    fig.suptitle(_title(doc, track), fontsize=12)
    return fig


# -- panels -------------------------------------------------------------------------------------
def _land_lines(ax: Axes, land: Any) -> None:
    """The land or seabed outline (solid) and the margin the plan keeps from it (dashed); lines,
    not fills, because the outline of a seabed grid's free water is closed around the water."""
    if not isinstance(land, dict):
        return
    label = str(land.get("label", "land"))
    short = label.split(" (")[0]
    for i, line in enumerate(land.get("edge_m") or []):
        p = np.asarray(line, float)
        if p.ndim == 2 and len(p) >= 2:
            ax.plot(p[:, 0], p[:, 1], color="saddlebrown", lw=1.8, zorder=2, label=short if i == 0 else None)
    for i, line in enumerate(land.get("margin_line_m") or []):
        p = np.asarray(line, float)
        if p.ndim == 2 and len(p) >= 2:
            ax.plot(p[:, 0], p[:, 1], color="saddlebrown", ls="--", lw=0.9, zorder=2,
                    label=f"margin {land.get('margin_m', 0):g} m" if i == 0 else None)



def _title(doc: dict[str, Any], track: Any) -> str:
    e = doc.get("energy_J")
    total_J = e.get("total") if isinstance(e, dict) else None
    status = str(doc.get("status", "unknown"))
    flag = "" if doc.get("success") else " (NOT CONVERGED: do not execute)"
    energy = f"{total_J:.1f} J = {total_J / 3600.0:.4f} Wh" if isinstance(total_J, int | float) else "energy n/a"
    duration_s = float(track.t_s[-1] - track.t_s[0])
    return f"{doc.get('vehicle', '?')}: {status}{flag}, {energy} electrical over {duration_s:.0f} s"


def _bbox(track: Any, geo: Any) -> tuple[float, float, float, float]:
    xs = [track.x_east_m.min(), track.x_east_m.max()]
    ys = [track.y_north_m.min(), track.y_north_m.max()]
    for (cx, cy), r in geo.keep_out_circles:
        xs += [cx - r, cx + r]
        ys += [cy - r, cy + r]
    areas = [a for a in (geo.operating_area, geo.survey_area) if a is not None]
    for poly in [*geo.keep_out_polygons, *areas]:
        xs += [p[0] for p in poly]
        ys += [p[1] for p in poly]
    for p in [*geo.waypoints, *([geo.goal] if geo.goal else [])]:
        xs.append(p[0])
        ys.append(p[1])
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    margin = max(0.12 * max(x1 - x0, y1 - y0), 2.0)
    x0, x1, y0, y1 = x0 - margin, x1 + margin, y0 - margin, y1 + margin
    # Widen the short side towards the panel's shape, so an equal-aspect panel is filled
    # and the current arrows cover all of it (a thin strip for a straight transit is not).
    w, h = x1 - x0, y1 - y0
    if h < PATH_PANEL_ASPECT * w:
        pad = 0.5 * (min(PATH_PANEL_ASPECT * w, 4.0 * h + w) - h)
        y0, y1 = y0 - pad, y1 + pad
    elif w < h / PATH_PANEL_ASPECT:
        pad = 0.5 * (min(h / PATH_PANEL_ASPECT, 4.0 * w + h) - w)
        x0, x1 = x0 - pad, x1 + pad
    return x0, x1, y0, y1


def _path_panel(ax: Axes, doc: dict[str, Any], track: Any, field: CurrentField | None) -> None:
    geo = mission_geometry(doc)
    x0, x1, y0, y1 = _bbox(track, geo)
    if field is not None:
        long_side = max(x1 - x0, y1 - y0)
        nx = max(3, round(QUIVER_POINTS_LONG_SIDE * (x1 - x0) / long_side))
        ny = max(3, round(QUIVER_POINTS_LONG_SIDE * (y1 - y0) / long_side))
        gx, gy = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny))
        t_mid_s = 0.5 * float(track.t_s[0] + track.t_s[-1])
        v = np.asarray(field.velocity(np.vstack([gx.ravel(), gy.ravel()]), t_mid_s))
        speed = np.hypot(v[0], v[1])
        vmax = float(speed.max()) if speed.size else 0.0
        if vmax < 1e-9:  # slack water at this instant: no arrows (their directions would be noise)
            ax.text(0.03, 0.03, f"slack water at t = {t_mid_s:.0f} s", transform=ax.transAxes, fontsize=8)
        else:
            # Colour by speed; the colour scale starts below 0 so the weakest arrows stay visible.
            q = ax.quiver(gx.ravel(), gy.ravel(), v[0], v[1], speed, cmap="Blues", alpha=0.8, angles="xy",
                          clim=(-0.3 * vmax, vmax), zorder=1)
            ref = _nice(vmax)
            at = f", {field.depth_m:.0f} m deep" if isinstance(field, AtDepth) else ""
            ax.quiverkey(q, 0.06, 0.03, ref, f"current {ref:g} m/s (t = {t_mid_s:.0f} s{at})",
                         labelpos="E", coordinates="axes", fontproperties={"size": 8})
    for (cx, cy), r in geo.keep_out_circles:
        ax.add_patch(Circle((cx, cy), r, facecolor="tab:red", alpha=0.25, edgecolor="tab:red", zorder=2))
    for poly in geo.keep_out_polygons:
        ax.add_patch(Polygon(poly, closed=True, facecolor="tab:red", alpha=0.25, edgecolor="tab:red", zorder=2))
    _land_lines(ax, doc.get("land"))
    if geo.operating_area is not None:
        ax.add_patch(Polygon(geo.operating_area, closed=True, fill=False, edgecolor="0.4", linestyle="--",
                             label="operating area", zorder=2))
    if geo.survey_area is not None:
        ax.add_patch(Polygon(geo.survey_area, closed=True, fill=False, edgecolor="tab:green", linestyle=":",
                             lw=1.5, label="survey area", zorder=2))
    ax.plot(track.x_east_m, track.y_north_m, color="tab:orange", lw=2.0, label="path", zorder=3)
    ax.plot(track.x_east_m[0], track.y_north_m[0], "o", color="tab:green", ms=9, label="start", zorder=4)
    ax.plot(track.x_east_m[-1], track.y_north_m[-1], "*", color="tab:red", ms=14, label="end (goal)", zorder=4)
    if geo.goal is not None:
        ax.plot(*geo.goal, "x", color="k", ms=10, mew=2, label="mission goal", zorder=4)
    if geo.waypoints:
        wx, wy = zip(*geo.waypoints, strict=True)
        ax.plot(wx, wy, "D", color="tab:purple", ms=7, label="waypoints", zorder=4)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("path in the local frame" + (" over the current" if field is not None else ""), fontsize=10)


INSTANTS = 4
"""Maps of a time-varying current: at the plan's start, end and evenly between."""
TIME_VARYING_M_S = 1e-3
"""A current whose arrows change by more than this over the plan is drawn at several instants."""


def _grid_points(x0: float, x1: float, y0: float, y1: float, n_long: int) -> tuple[np.ndarray, np.ndarray]:
    long_side = max(x1 - x0, y1 - y0, 1e-9)
    nx = max(3, round(n_long * (x1 - x0) / long_side))
    ny = max(3, round(n_long * (y1 - y0) / long_side))
    return np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny))


def _instants_s(field: CurrentField, track: Any, bbox: tuple[float, float, float, float]) -> list[float]:
    """The instants to draw a time-varying current at (none for a current steady over the plan)."""
    t = np.linspace(float(track.t_s[0]), float(track.t_s[-1]), INSTANTS)
    gx, gy = _grid_points(*bbox, 7)
    xy = np.vstack([gx.ravel(), gy.ravel()])
    vs = [np.asarray(field.velocity(xy, float(ti)), dtype=float) for ti in t]
    change = max(float(np.max(np.abs(v - vs[0]))) for v in vs)
    return [float(ti) for ti in t] if change > TIME_VARYING_M_S else []


def _instant_panel(ax: Axes, doc: dict[str, Any], track: Any, field: CurrentField, t_s: float,
                   max_speed_m_s: float) -> None:
    """The current at ``t_s`` with the path and where the vehicle is then; arrows on one scale
    for every instant (the longest of all is 0.9 of a grid cell), so their lengths compare."""
    x0, x1, y0, y1 = _bbox(track, mission_geometry(doc))
    gx, gy = _grid_points(x0, x1, y0, y1, 11)
    v = np.asarray(field.velocity(np.vstack([gx.ravel(), gy.ravel()]), t_s))
    cell = max(x1 - x0, y1 - y0) / 10.0
    if max_speed_m_s > 0:
        ax.quiver(gx.ravel(), gy.ravel(), v[0], v[1], color="tab:blue", angles="xy", scale_units="xy",
                  scale=max_speed_m_s / (0.9 * cell), width=0.006, zorder=1)
    ax.plot(track.x_east_m, track.y_north_m, color="0.5", lw=1.0, zorder=2)
    px = float(np.interp(t_s, track.t_s, track.x_east_m))
    py = float(np.interp(t_s, track.t_s, track.y_north_m))
    ax.plot([px], [py], "o", color="tab:orange", ms=6, zorder=3)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=7)
    speed = float(np.max(np.hypot(v[0], v[1]))) if v.size else 0.0
    ax.set_title(f"current at t = {t_s:.0f} s", fontsize=9)
    ax.text(0.02, 0.02, f"up to {speed:.3g} m/s", transform=ax.transAxes, fontsize=7)


def _max_speed_m_s(field: CurrentField, track: Any, bbox: tuple[float, float, float, float],
                   instants: list[float]) -> float:
    gx, gy = _grid_points(*bbox, 11)
    xy = np.vstack([gx.ravel(), gy.ravel()])
    return max(float(np.max(np.hypot(*np.asarray(field.velocity(xy, t), dtype=float)))) for t in instants)


def _nice(v: float) -> float:
    """A round reference value close to v (1, 2 or 5 times a power of ten)."""
    e = math.floor(math.log10(v))
    m = v / 10**e
    return (5.0 if m >= 5 else 2.0 if m >= 2 else 1.0) * 10**e


def plan_speeds(doc: dict[str, Any], *, current_field: CurrentField | None = None) -> dict[str, np.ndarray]:
    """Speeds (m/s) at the trajectory times: "over ground" and, when known, "through water".

    Over ground: the model's ``speed_over_ground_m_s`` output, else |(ground_velocity_east,
    ground_velocity_north)|, else the magnitude of the finite-difference velocity of the
    positions. Through the water: the ``speed_through_water_m_s`` output (ABE surge),
    |(u_r, v_r)| (ABE planar), |(v_e, v_n)| controls (point vehicle), |u| (mUV, Explorer100:
    surge through the water, their models have no sway), else |ground velocity - current|
    when a current field is given, else absent.
    """
    track = plan_track(doc)
    traj = doc["trajectory"]
    n = track.t_s.size
    states, controls, outputs = (traj.get(k) or {} for k in ("states", "controls", "outputs"))

    def arr(section: dict[str, Any], key: str) -> np.ndarray | None:
        v = section.get(key)
        return None if v is None else np.array([np.nan if a is None else a for a in v], dtype=float)

    out: dict[str, np.ndarray] = {}
    sog = arr(outputs, "speed_over_ground_m_s")
    if sog is None and "ground_velocity_east_m_s" in outputs and "ground_velocity_north_m_s" in outputs:
        sog = np.hypot(arr(outputs, "ground_velocity_east_m_s"), arr(outputs, "ground_velocity_north_m_s"))
    vx = np.gradient(track.x_east_m, track.t_s) if n > 1 else np.zeros(n)
    vy = np.gradient(track.y_north_m, track.t_s) if n > 1 else np.zeros(n)
    out["over ground"] = np.abs(sog) if sog is not None else np.hypot(vx, vy)
    stw = None
    if "speed_through_water_m_s" in outputs:
        stw = np.abs(arr(outputs, "speed_through_water_m_s"))
    elif "u_r_m_s" in states and "v_r_m_s" in states:
        stw = np.hypot(arr(states, "u_r_m_s"), arr(states, "v_r_m_s"))
    elif "v_e_m_s" in controls and "v_n_m_s" in controls:
        stw = np.hypot(arr(controls, "v_e_m_s"), arr(controls, "v_n_m_s"))
    elif "u_m_s" in states:
        stw = np.abs(arr(states, "u_m_s"))
    elif current_field is not None:
        vc = np.asarray(current_field.velocity(np.vstack([track.x_east_m, track.y_north_m]), track.t_s))
        stw = np.hypot(vx - vc[0], vy - vc[1])
    if stw is not None:
        out["through water"] = stw
    return out


def _speed_panel(ax: Axes, doc: dict[str, Any], track: Any, field: CurrentField | None) -> None:
    for (label, v), style in zip(plan_speeds(doc, current_field=field).items(), ("-", "--"), strict=False):
        ax.plot(track.t_s, v, style, label=label)
    ax.set_ylabel("speed (m/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("speed", fontsize=10)


def _unit_of(key: str, units: dict[str, str]) -> str:
    if key in units:
        return units[key]
    return key.rsplit("_", 1)[-1] if "_" in key else "-"


def _controls_panel(ax: Axes, traj: dict[str, Any], t_s: np.ndarray, units: dict[str, str]) -> None:
    """One y axis per unit (A and rad for the mUV; V for ABE's five thrusters)."""
    controls: dict[str, Any] = traj.get("controls") or {}
    groups: dict[str, list[str]] = {}
    for key in controls:
        groups.setdefault(_unit_of(key, units), []).append(key)
    colors = iter(f"C{i}" for i in range(100))
    lines, axes = [], [ax]
    for j, (unit, keys) in enumerate(groups.items()):
        a = ax if j == 0 else ax.twinx()
        if j >= 2:
            a.spines["right"].set_position(("axes", 1.0 + 0.12 * (j - 1)))
        for key in keys:
            v = np.array([np.nan if x is None else x for x in controls[key]], dtype=float)
            lines += a.plot(t_s, v, color=next(colors), label=key)
        names = "/".join(k.removesuffix("_" + unit) for k in keys)
        a.set_ylabel(f"{names} ({unit})" if len(keys) <= 3 else f"{len(keys)} commands ({unit})")
        axes.append(a)
    if lines:
        ax.legend(lines, [ln.get_label() for ln in lines], loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.set_title("controls", fontsize=10)


def _power_panel(ax: Axes, doc: dict[str, Any], traj: dict[str, Any], t_s: np.ndarray) -> None:
    def arr(v: Any) -> np.ndarray:
        return np.array([np.nan if x is None else x for x in v], dtype=float)

    lines = []
    if traj.get("power_W") is not None:
        lines += ax.plot(t_s, arr(traj["power_W"]), color="k", lw=1.8, label="total")
    breakdown = traj.get("power_breakdown_W") or {}
    for term in POWER_TERMS_PLOTTED:
        if breakdown.get(term) is not None:
            lines += ax.plot(t_s, arr(breakdown[term]), lw=1.0, label=term)
    ax.set_ylabel("electrical power (W)")
    ax.grid(True, alpha=0.3)
    twin = ax.twinx()
    lines += twin.plot(t_s, cumulative_energy_J(doc) / 3600.0, color="tab:gray", ls="--", label="energy (Wh)")
    twin.set_ylabel("cumulative energy (Wh)")
    ax.legend(lines, [ln.get_label() for ln in lines], loc="best", fontsize=8)
    ax.set_title("power and energy", fontsize=10)


def depth_profile(doc: dict[str, Any]) -> dict[str, Any]:
    """The depth profile of a plan with a depth state (docs/depth.md §1): ``depth_m`` per
    trajectory time (positive down), the mission's depth band (``limits.depth.band_m``) if any,
    and, when the document carries the seabed under the path (``altitude.seabed_depth_m``, one
    per trajectory time, with ``altitude.band_m``), the seabed depth and the altitude above it."""
    track = plan_track(doc)
    if track.z_points_m is None:
        raise ModelInputError("trajectory.states.depth_m", None, "is missing: the plan has no depth state")
    out: dict[str, Any] = {"t_s": track.t_s, "depth_m": -track.z_points_m}
    limits = ((doc.get("mission") or {}).get("limits") or {})
    band = (limits.get("depth") or {}).get("band_m")
    if isinstance(band, list | tuple) and len(band) == 2:
        out["depth_band_m"] = (float(band[0]), float(band[1]))
    alt = doc.get("altitude")
    if isinstance(alt, dict) and alt.get("seabed_depth_m") is not None:
        seabed = np.array([np.nan if v is None else v for v in alt["seabed_depth_m"]], dtype=float)
        if seabed.size == track.t_s.size:
            out["seabed_depth_m"] = seabed
            out["altitude_m"] = seabed - out["depth_m"]
            if isinstance(alt.get("band_m"), list | tuple) and len(alt["band_m"]) == 2:
                out["altitude_band_m"] = (float(alt["band_m"][0]), float(alt["band_m"][1]))
    return out


def _depth_panel(ax: Axes, doc: dict[str, Any], track: Any) -> None:
    """Depth (positive down, drawn downwards) over time, the depth band, and the seabed and the
    altitude band above it when the document carries them."""
    prof = depth_profile(doc)
    t = prof["t_s"]
    ax.plot(t, prof["depth_m"], color="tab:blue", lw=1.8, label="depth")
    if "depth_band_m" in prof:
        for d in prof["depth_band_m"]:
            ax.axhline(d, color="tab:blue", ls=":", lw=1.0)
    if "seabed_depth_m" in prof:
        ax.fill_between(t, prof["seabed_depth_m"], np.nanmax(prof["seabed_depth_m"]) + 5.0, color="tan", alpha=0.6,
                        label="seabed under the path")
        if "altitude_band_m" in prof:
            lo, hi = prof["altitude_band_m"]
            ax.fill_between(t, prof["seabed_depth_m"] - hi, prof["seabed_depth_m"] - lo, color="tab:green",
                            alpha=0.2, label=f"altitude band {lo:g}-{hi:g} m")
    ax.invert_yaxis()
    ax.set_ylabel("depth (m, down)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("depth profile" + (" over the seabed" if "seabed_depth_m" in prof else ""), fontsize=10)


def _no_trajectory_page(fig: Figure, doc: dict[str, Any]) -> None:
    """A page that says the plan has no trajectory, and why."""
    status = str(doc.get("status", "unknown"))
    headline = "INFEASIBLE: no trajectory" if status == "infeasible" else f"{status.upper()}: no trajectory"
    lines = [f"{doc.get('vehicle', '?')}: {headline}", "", textwrap.fill(str(doc.get("message", "")), 100)]
    for d in doc.get("diagnosis") or []:
        lines += ["", textwrap.fill(f"diagnosis: {d}", 100)]
    fig.text(0.05, 0.92, lines[0], fontsize=18, color="tab:red", va="top", weight="bold")
    fig.text(0.05, 0.84, "\n".join(lines[1:]), fontsize=11, va="top", family="monospace")
