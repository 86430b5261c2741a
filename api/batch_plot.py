"""ensemble.png and fleet.png: the figures of a batch's ensemble and fleet summaries.

Rendered on a bare matplotlib Figure with the Agg canvas (no pyplot, no global backend state),
so it is safe in the HTTP server's threads. Input: the summary dicts of api.service.ensemble /
api.service.fleet (plain data), so a stored batch can be drawn again without a solver.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from models.errors import ModelInputError


def ensemble_png(summary: dict[str, Any]) -> bytes:
    """Three panels: the robust controls re-simulated on every member (x-y tracks, with each member's
    own plan dashed); energy per member (own plan vs robust controls); goal error per member."""
    if not summary.get("robust"):
        raise ModelInputError("ensemble.robust", None, "is missing: no member plan succeeded, nothing to draw")
    fig = Figure(figsize=(15.0, 5.0), dpi=100, layout="constrained")
    ax_xy, ax_e, ax_g = fig.subplots(1, 3)
    members = summary["members"]
    n = len(members)
    colours = [f"C{k % 10}" for k in range(n)]
    for tr in summary.get("robust_tracks", []):
        k = int(tr["member"])
        ax_xy.plot(tr["x_m"], tr["y_m"], color=colours[k], lw=1.5, label=f"member {k}" if n <= 10 else None)
    for k_text, tr in (summary.get("member_plan_tracks") or {}).items():
        k = int(k_text)
        ax_xy.plot(tr["x_m"], tr["y_m"], color=colours[k], lw=0.8, ls="--", alpha=0.6)
    kb = summary["robust"]["candidate_member"]
    ax_xy.set_title(f"robust controls (member {kb}'s plan) on every member\n(dashed: each member's own plan)")
    ax_xy.set_xlabel("x east (m)")
    ax_xy.set_ylabel("y north (m)")
    ax_xy.set_aspect("equal", adjustable="datalim")
    if n <= 10:
        ax_xy.legend(fontsize=7)
    idx = np.arange(n)
    own = [np.nan if r["plan_energy_J"] is None else r["plan_energy_J"] for r in members]
    rob = [np.nan if r.get("robust_energy_J") is None else r["robust_energy_J"] for r in members]
    ax_e.bar(idx - 0.2, own, 0.4, label="own plan (planned)")
    ax_e.bar(idx + 0.2, rob, 0.4, label="robust controls (re-simulated)")
    ax_e.set_xlabel("member")
    ax_e.set_ylabel("electrical energy (J)")
    rb = summary["robust"]
    ax_e.set_title(f"energy: expected {rb['expected_energy_J']:.1f} J, spread {rb['energy_spread_J']:.1f} J")
    ax_e.legend(fontsize=8)
    ax_g.bar(idx, [r.get("robust_goal_error_m") or 0.0 for r in members], color="C3")
    ax_g.set_xlabel("member")
    for ax in (ax_e, ax_g):
        ax.set_xticks(idx if n <= 25 else idx[:: max(1, n // 10)])
    ax_g.set_ylabel("goal error of the robust controls (m)")
    ax_g.set_title(f"worst-case goal error {rb['worst_goal_error_m']:.2f} m")
    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)
    return buf.getvalue()
