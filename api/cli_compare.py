"""``tidepath compare MISSION.yaml [--out DIR]``: what the optimum saves against today's planners.

Prints the table (energy of the optimum and of each baseline, the saving %, and why it is
small), and with ``--out`` writes ``compare.json`` (schema ``tidepath.compare/1``) and
``compare.png`` (the paths over the current field). Thin over :func:`api.service.compare.compare_mission`.
Exit codes as ``tidepath plan``: 0 the optimum is verified, 2 invalid input (one line naming the
field, the value and the bound), 3 no verified optimum, 1 internal error. Wired into the main
app by ``register(app)`` (api/cli.py).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from api.service import default_limits, load_mission
from api.service.compare import compare_mission, compare_table, render_compare_png
from models.errors import ModelInputError

EXIT_OK, EXIT_INTERNAL, EXIT_INVALID, EXIT_INFEASIBLE = 0, 1, 2, 3


def _fail(code: int, message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def compare(
    mission: Annotated[Path, typer.Argument(help="a transit mission file (.yaml/.json)")],
    out: Annotated[Path | None, typer.Option(help="directory for compare.json and compare.png")] = None,
    data_dir: Annotated[Path | None, typer.Option(help="directory current files may be read from "
                                                      "(default: the mission file's)")] = None,
    quick: Annotated[bool, typer.Option(help="shorter 1-D searches for vehicles with dynamics")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print compare.json to stdout")] = False,
    no_limits: Annotated[bool, typer.Option("--no-limits", help="lift the service's size limits")] = False,
) -> None:
    """Compare the energy-optimal plan with the crabbed constant-speed, ruckig-legs and time-optimal baselines."""
    try:
        if not mission.is_file():
            raise ModelInputError("mission", str(mission), "does not exist")
        result = compare_mission(load_mission(mission), data_dir=data_dir or mission.parent,
                                 mission_dir=mission.parent, quick=quick,
                                 limits=None if no_limits else default_limits())
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "compare.json").write_text(json.dumps(result, indent=1, allow_nan=False) + "\n", encoding="utf-8")
            (out / "compare.png").write_bytes(render_compare_png(result))
    except typer.Exit:
        raise
    except ModelInputError as exc:
        _fail(EXIT_INVALID, str(exc))
    except (OSError, ValueError) as exc:
        if os.environ.get("TIDEPATH_DEBUG"):
            raise
        _fail(EXIT_INVALID, str(exc))
    except Exception as exc:  # last resort: no traceback for users
        if os.environ.get("TIDEPATH_DEBUG"):
            raise
        _fail(EXIT_INTERNAL, f"internal error ({type(exc).__name__}): {exc}")
    if as_json:
        typer.echo(json.dumps(result, allow_nan=False))
    else:
        typer.echo(compare_table(result), nl=False)
        dep = result.get("departure")
        if dep and dep.get("best_departure_s") is not None:
            s = dep.get("energy_saving_rel")
            typer.echo(f"free departure: best at {dep['best_departure_s']:.0f} s in [{dep['window_s'][0]:g}, "
                       f"{dep['window_s'][1]:g}] s" + (f", {100 * s:.1f} % less energy than leaving at the window's "
                                                        "start" if s is not None else ""))
        if out is not None:
            typer.echo(f"wrote compare.json, compare.png to {out}")
    sys.stdout.flush()
    if result["optimum_status"] not in ("optimal", "acceptable"):
        raise typer.Exit(EXIT_INFEASIBLE)


def register(app: typer.Typer) -> None:
    """Add the ``compare`` command to the tidepath CLI."""
    app.command("compare")(compare)
