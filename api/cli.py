"""The tidepath command line: thin over api.service.

Exit codes: 0 success, 2 invalid input, 3 no feasible plan, 1 internal error. Errors are
one line on stderr (set TIDEPATH_DEBUG=1 for a traceback).
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import sys
import time
from collections.abc import Callable, Iterator
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from api.cli_compare import register as register_compare
from api.parsing import parse_current, parse_number, parse_pairs, parse_schedule, parse_value
from api.service import (
    MissionValidationError,
    PlanRequest,
    SimulationRequest,
    check_size,
    compare_thrusters,
    default_limits,
    load_mission,
    normalise,
    plan_document,
    plan_mission,
    run_plan,
    run_simulation,
    safe_yaml_load,
    simulation_document,
    track_plan,
    vehicle_catalog,
)
from models.errors import ModelInputError

EXIT_OK, EXIT_INTERNAL, EXIT_INVALID, EXIT_INFEASIBLE = 0, 1, 2, 3

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="tidepath: energy-optimal AUV trajectories through real vehicle dynamics.")

F = TypeVar("F", bound=Callable[..., Any])


def _fail(code: int, message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def guarded(fn: F) -> F:
    """Turn domain errors into one-line messages with meaningful exit codes."""
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except typer.Exit:
            raise
        except BrokenPipeError:  # e.g. `tidepath vehicles | head`: the reader left, not an error
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            raise typer.Exit(EXIT_OK) from None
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
    return wrapper  # type: ignore[return-value]


def _write_json(path: Path, doc: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    tmp.replace(path)


@app.command()
@guarded
def simulate(
    vehicle: Annotated[str | None, typer.Option(help="catalogue id (see `tidepath vehicles`)")] = None,
    thruster: Annotated[str | None, typer.Option(help="a thruster alone: M316, M88, M86, P88, P86, CP")] = None,
    vehicle_thruster: Annotated[str | None, typer.Option("--with-thruster", help="ABE thruster set")] = None,
    control: Annotated[list[str] | None, typer.Option(help="NAME=VALUE or NAME=T0:V0,T1:V1")] = None,
    x0: Annotated[list[str] | None, typer.Option("--x0", help="initial state NAME=VALUE (default 0)")] = None,
    duration: Annotated[float, typer.Option(help="duration (s)")] = 60.0,
    dt: Annotated[float, typer.Option(help="sample interval (s)")] = 0.1,
    method: Annotated[str, typer.Option(help="rk4 or cvodes")] = "rk4",
    substeps: Annotated[int, typer.Option(help="integrator steps per sample")] = 4,
    current: Annotated[str | None, typer.Option(help="'uniform:east_m_s=0.1', JSON, .yaml/.json or .nc")] = None,
    param: Annotated[list[str] | None, typer.Option(help="parameter override NAME=VALUE")] = None,
    option: Annotated[list[str] | None, typer.Option(help="model option NAME=VALUE, e.g. yaw_drive=slipstream")] = None,
    out: Annotated[Path | None, typer.Option(help="directory for simulation.json and trajectory.csv")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the JSON document to stdout")] = False,
) -> None:
    """Simulate a vehicle or a thruster under constant or piecewise-constant commands."""
    req = SimulationRequest(
        vehicle=vehicle, thruster=thruster, vehicle_thruster=vehicle_thruster,
        controls={k: parse_schedule(f"control.{k}", v) for k, v in parse_pairs("control", control).items()},
        initial_state={k: parse_number(f"x0.{k}", v) for k, v in parse_pairs("x0", x0).items()},
        duration_s=duration, dt_s=dt, method=method, substeps=substeps,
        current=parse_current(current),
        overrides={k: parse_value(v) for k, v in parse_pairs("param", param).items()},
        options={k: parse_value(v) for k, v in parse_pairs("option", option).items()},
    )
    traj = run_simulation(req)
    doc = simulation_document(traj)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / "simulation.json", doc)
        traj.write_csv(out / "trajectory.csv")
    if as_json:
        typer.echo(json.dumps(doc, allow_nan=False))
    else:
        x_end = ", ".join(f"{s.key}={v:.4g}" for s, v in zip(traj.states, traj.x[-1], strict=True))
        typer.echo(f"{traj.model_id}: {traj.t_s[-1]:.1f} s, energy {traj.total_energy_J:.2f} J "
                   f"({traj.total_energy_J / 3600:.4f} Wh); final {x_end}")
        if out is not None:
            typer.echo(f"wrote {out / 'simulation.json'} and {out / 'trajectory.csv'}")


@app.command()
@guarded
def vehicles(as_json: Annotated[bool, typer.Option("--json", help="full catalogue as JSON")] = False) -> None:
    """The vehicle catalogue with every parameter, its unit and its provenance."""
    cat = vehicle_catalog()
    if as_json:
        typer.echo(json.dumps(cat, allow_nan=False))
        return
    for v in cat:
        typer.echo(f"{v['id']:<12} {v['summary']}  [{v['source']}]")
        for p in v["parameters"]:
            flag = " (estimate)" if p["estimate"] else ""
            typer.echo(f"    {p['name']:<40} {p['value']!s:>12} {p['unit']:<10} {p['source']}{flag}")


def _write_outputs(doc: dict[str, Any], out: Path, result: Any, current: Any) -> list[str]:
    """plan.json and every export that applies to the plan (api.exports.formats())."""
    from api.exports import formats

    out.mkdir(parents=True, exist_ok=True)
    written = ["plan.json"]
    _write_json(out / "plan.json", doc)
    for fmt in formats().values():
        if fmt.applies(doc):
            (out / fmt.filename).write_bytes(fmt.content(doc, current_field=current))
            written.append(fmt.filename)
    return written


def _finish(doc: dict[str, Any], result: Any, out: Path | None, as_json: bool, current: Any) -> None:
    _end_progress_line()
    written = _write_outputs(doc, out, result, current) if out is not None else []
    if as_json:
        typer.echo(json.dumps(doc, allow_nan=False))
    else:
        typer.echo(_summary(doc))
        if written:
            typer.echo(f"wrote {', '.join(written)} to {out}")
    if not result.success:
        raise typer.Exit(EXIT_INFEASIBLE)


def _solver_line(st: dict[str, Any], method: str) -> str:
    """How the plan was found, in the method's own terms (the NLP solver's iterations for NLP methods)."""
    its = st.get("iterations")
    if method in ("collocation", "shooting"):
        solver = "FATROP" if (st.get("extra") or {}).get("solver") == "fatrop" else "IPOPT"
        what = f"{its} {solver} iterations in all (every attempt and refinement round)"
    elif method == "sweep":
        what = f"{its} sweep iterations"
    else:
        what = f"{its} solver iterations ({method})"
    return (f"  {what}; build {st.get('build_time_s', 0.0):.3f} s, solve {st.get('solve_time_s', 0.0):.3f} s, "
            f"{st.get('refinements', 0)} mesh refinements")


def _summary(doc: dict[str, Any]) -> str:
    diagnosis = [d for d in doc.get("diagnosis") or [] if d and d not in str(doc.get("message", ""))]
    lines = [f"{doc['problem']} ({doc['vehicle']}) by {doc['method']}: {doc['status']} - {doc['message']}"]
    lines += [f"  diagnosis: {d}" for d in diagnosis]
    if doc.get("success"):
        e, st = doc["energy_J"], doc["stats"]
        terms = doc.get("objective_terms") or {}
        traj = doc.get("trajectory") or {}
        t = traj.get("t_s") or []
        duration = terms.get("duration_s")
        if duration is None and len(t) > 1:
            duration = float(t[-1]) - float(t[0])
        unit = {"energy": "J", "time": "s"}.get(str(doc.get("objective_kind")), "")
        lines.append(f"  objective {doc['objective']:.6g}{(' ' + unit) if unit else ''} ({doc['objective_kind']})"
                     + (f"; duration {duration:.1f} s" if duration is not None else ""))
        lines.append(f"  electrical energy {e.get('total', 0):.1f} J = {doc['energy_Wh'].get('total', 0):.4f} Wh "
                     f"(propulsion {e.get('propulsion', 0):.1f}, actuators {e.get('actuators', 0):.2f}, "
                     f"hotel {e.get('hotel', 0):.1f} J)")
        lines.append(_solver_line(st, str(doc.get("method"))))
        acc = doc.get("accuracy") or {}
        if acc.get("resim_goal_position_error_m") is not None:
            lines.append(f"  re-simulated goal error {acc['resim_goal_position_error_m'] * 100:.2f} cm "
                         "(the planned controls integrated open loop, against the plan's end point)")
        c = doc.get("certificate")
        if c:
            lines.append(f"  PMP certificate: |dH/du + z| {c['stationarity_residual']:.1e}, costate residual "
                         f"{c['costate_residual']:.1e}, H variation {c['hamiltonian_variation']:.1e}")
    return "\n".join(lines)


def _progress() -> Any:
    """IPOPT progress on stderr: one updating line on a terminal, else a line every 10 iterations.

    A plan may run several solves (the convergence ladder, refinement rounds, survey transitions);
    each is counted ("solve k"), and the objective is in the mission's own units."""
    t0 = time.perf_counter()
    state = {"solve": 0, "last": 0}
    tty = sys.stderr.isatty()

    def show(it: int, f: float) -> None:
        if it <= state["last"]:
            state["solve"] += 1
        if state["solve"] == 0:
            state["solve"] = 1
        state["last"] = it
        text = f"  ... solve {state['solve']}, iteration {it}, objective {f:.6g}, {time.perf_counter() - t0:.1f} s"
        if tty:
            sys.stderr.write("\r" + text.ljust(78) + "\r")
            sys.stderr.flush()
        elif it % 10 == 0:
            typer.echo(text, err=True)
    return show


def _end_progress_line() -> None:
    if sys.stderr.isatty():
        sys.stderr.write("\r" + " " * 78 + "\r")
        sys.stderr.flush()


NoLimits = Annotated[bool, typer.Option("--no-limits", help="lift the service's size limits (duration, waypoints, "
                                        "survey legs, intervals, grid points), which the API also applies")]


def _limits(no_limits: bool) -> Any:
    """The API's size limits unless lifted explicitly: a CLI run and a server refuse the same missions."""
    return None if no_limits else default_limits()


@contextlib.contextmanager
def _bar(title: str, *, quiet: bool = False) -> Iterator[Callable[[str, int, int], None]]:
    """A progress bar on stderr (rich) fed by ``step(label, k, n)``; silent with --json or off a terminal."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    if quiet or not console.is_terminal:
        yield lambda _label, _k, _n: None
        return
    with Progress(TextColumn(f"{title} [dim]{{task.fields[label]}}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=True) as bar:
        task = bar.add_task(title, total=None, label="")

        def step(label: str, k: int, n: int) -> None:
            bar.update(task, completed=k, total=n or None, label=label)

        yield step


def default_mission_path() -> Path:
    """The embedded default: the source's mUV transit in the mission library."""
    return Path(str(resources.files("missions").joinpath("library", "muv_source_transit.yaml")))


@app.command()
@guarded
def plan(
    mission: Annotated[Path | None, typer.Argument(help="mission file (.yaml/.json); default: source transit")] = None,
    out: Annotated[Path | None, typer.Option(help="directory for plan.json, trajectory.csv, track.geojson, plan.png")]
    = None,
    method: Annotated[str | None, typer.Option(help="collocation, shooting, sweep or bvp")] = None,
    solver: Annotated[str | None, typer.Option(help="the collocation NLP's solver: ipopt (default) or fatrop "
                                                    "(overrides the mission's planner.solver)")] = None,
    objective: Annotated[str | None, typer.Option(help="effort, energy or time (overrides the mission)")] = None,
    problem: Annotated[str | None, typer.Option(help="a reference problem instead of a mission: source-muv, "
                                                     "source-muv-penalty")] = None,
    current: Annotated[str | None, typer.Option(help="with --problem: 'uniform:east_m_s=0.1', JSON or .nc")] = None,
    data_dir: Annotated[Path | None, typer.Option(help="directory current files may be read from "
                                                      "(default: the mission file's)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print plan.json to stdout")] = False,
    no_limits: NoLimits = False,
) -> None:
    """Plan an energy-optimal trajectory (exit 3 when no feasible plan exists)."""
    if problem is not None:
        if mission is not None:
            raise ModelInputError("problem", problem, "give a mission file or --problem, not both")
        req = PlanRequest(problem=problem, method=method or "collocation", objective=objective,
                          current=parse_current(current), solver=solver or "ipopt")
        result, ocp = run_plan(req)
        doc = plan_document(result, ocp, problem=req.problem, method=req.method)
        _finish(doc, result, out, as_json, ocp.current)
        return
    if current is not None:
        raise ModelInputError("current", current, "is only for --problem; a mission names its own current")
    path = mission or default_mission_path()
    if not path.is_file():
        raise ModelInputError("mission", str(path), "does not exist")
    ddir = data_dir or path.parent
    outcome = plan_mission(load_mission_file(path), data_dir=ddir, mission_dir=path.parent, method=method,
                           objective=objective, progress=None if as_json else _progress(),
                           limits=_limits(no_limits), solver=solver)
    _finish(outcome.document, outcome.result, out, as_json, outcome.ocp.current)


def load_mission_file(path: Path) -> Any:
    return load_mission(path)


@app.command()
@guarded
def validate(mission: Annotated[Path, typer.Argument(help="mission file (.yaml/.json)")],
             as_json: Annotated[bool, typer.Option("--json")] = False, no_limits: NoLimits = False) -> None:
    """Check a mission file against the schema and the size limits; exit 2 with every bad field named."""
    try:
        m = load_mission_file(mission)
        limits = _limits(no_limits)
        if limits is not None:
            check_size(m, limits, mission.parent)
    except MissionValidationError as exc:
        if as_json:
            typer.echo(json.dumps({"valid": False, "errors": exc.errors}, default=str))
        else:
            for e in exc.errors:
                typer.echo(f"error: {e['field']}: {e['message']}", err=True)
        raise typer.Exit(EXIT_INVALID) from None
    if as_json:
        typer.echo(json.dumps({"valid": True, "mission": normalise(m)}))
    else:
        typer.echo(f"{mission}: valid ({m.name})")


@app.command()
@guarded
def serve(host: Annotated[str, typer.Option(help="bind address")] = "127.0.0.1",
          port: Annotated[int, typer.Option(help="TCP port")] = 8000) -> None:
    """Serve the JSON API (FastAPI + uvicorn); settings from TIDEPATH_* / DATABASE_URL."""
    from api.http.app import serve as http_serve
    http_serve(host, port)


@app.command()
@guarded
def run(out: Annotated[Path, typer.Option(help="output directory")] = Path("out/default")) -> None:
    """The main job on its embedded default: plan the source's mUV transit and write its outputs."""
    path = default_mission_path()
    outcome = plan_mission(load_mission_file(path), data_dir=path.parent, mission_dir=path.parent,
                           progress=_progress())
    _finish(outcome.document, outcome.result, out, False, outcome.ocp.current)


@app.command()
@guarded
def track(
    plan_file: Annotated[Path, typer.Argument(help="a plan.json (its mission is re-planned) or a mission file")],
    truth: Annotated[str | None, typer.Option(help="truth spec: JSON or a .json/.yaml file, e.g. "
                                                   "'{\"current_scale\": 1.3}'")] = None,
    settings: Annotated[str | None, typer.Option(help="settings JSON or file (mpc, replan_threshold_m, hold_s, ...)")]
    = None,
    data_dir: Annotated[Path | None, typer.Option(help="directory current files may be read from")] = None,
    out: Annotated[Path | None, typer.Option(help="write track.json here")] = None,
    as_json: Annotated[bool, typer.Option("--json")] = False,
) -> None:
    """Simulate the MPC tracking a plan on a "true" vehicle (forecast errors, model mismatch, noise)."""

    if not plan_file.is_file():
        raise ModelInputError("plan", str(plan_file), "does not exist")
    text = plan_file.read_text(encoding="utf-8")
    doc = json.loads(text) if plan_file.suffix == ".json" else None
    if doc is not None and doc.get("schema", "").startswith("tidepath.plan/"):
        if not doc.get("mission"):
            raise ModelInputError("plan.mission", None, "is missing: only plans of missions can be tracked")
        outcome = plan_mission(doc["mission"], data_dir=data_dir or plan_file.parent)
        if doc.get("objective") is not None and abs(outcome.result.objective - doc["objective"]) > \
                1e-6 * max(1.0, abs(doc["objective"])):
            typer.echo(f"note: re-planned objective {outcome.result.objective:.6g} differs from the file's "
                       f"{doc['objective']:.6g}", err=True)
    else:
        outcome = plan_mission(load_mission_file(plan_file), data_dir=data_dir or plan_file.parent,
                               mission_dir=plan_file.parent)
    if not outcome.result.success:
        raise typer.Exit(EXIT_INFEASIBLE)
    with _bar("closed loop", quiet=as_json) as step:
        report = track_plan(outcome, None, _spec(truth, "truth"), _spec(settings, "settings"), progress=step)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / "track.json", report)
    if as_json:
        typer.echo(json.dumps(report, allow_nan=False, default=float))
        return
    typer.echo(_track_summary(report))


def _spec(text: str | None, field: str) -> dict[str, Any]:
    if text is None:
        return {}
    t = text.strip()
    if t.startswith("{"):
        try:
            return json.loads(t)
        except json.JSONDecodeError as exc:
            raise ModelInputError(field, t, f"is not valid JSON ({exc.msg})") from None
    p = Path(t)
    if not p.is_file():
        raise ModelInputError(field, t, "must be JSON or an existing .json/.yaml file")
    return safe_yaml_load(p.read_text(encoding="utf-8"), source=p.name) or {}


def _track_summary(r: dict[str, Any]) -> str:
    def g(*keys: str) -> Any:
        v: Any = r
        for k in keys:
            v = v.get(k) if isinstance(v, dict) else None
        return v
    lines = ["closed-loop tracking (MPC on OSQP):"]
    ms = 1e3
    rows = (
        ("RMS / max tracking error", f"{g('tracking', 'rms_error_m'):.3f} / {g('tracking', 'max_error_m'):.3f} m"),
        ("goal error at plan end", f"{g('goal', 'error_at_plan_end_m'):.3f} m"),
        ("goal error after the hold", f"{g('goal', 'error_after_hold_m'):.3f} m (after {g('goal', 'hold_s'):.0f} s "
                                      "of station keeping at the goal once the plan has ended)"),
        ("energy closed loop / plan",
         f"{g('energy', 'closed_loop_J', 'total'):.1f} / {g('energy', 'plan_J', 'total'):.1f} J"),
        ("control-bound violations", f"{g('constraints', 'control_bound_exceed_count')}"),
        ("re-plans", f"{g('replans', 'count')}"),
        ("MPC step median / p99", f"{g('mpc', 'step_latency_median_s') * ms:.2f} / "
                                  f"{g('mpc', 'step_latency_p99_s') * ms:.2f} ms"),
    )
    for label, text in rows:
        lines.append(f"  {label}: {text}")
    ratio = g("hindsight", "ratio_total")
    if isinstance(ratio, float):
        lines.append(f"  energy against the plan re-solved with the true current (hindsight): {ratio - 1:+.1%} "
                     f"(propulsion {g('hindsight', 'ratio_propulsion') - 1:+.1%})")
    return "\n".join(lines)


thrusters_app = typer.Typer(help="The source's thruster study (docs/models.md §2.4).", no_args_is_help=True)
app.add_typer(thrusters_app, name="thrusters")


@thrusters_app.command("compare")
@guarded
def thrusters_compare(
    controller: Annotated[str, typer.Option(help="pd (the source's), mpc, or both")] = "both",
    track: Annotated[list[str] | None, typer.Option(help="hover, track1 ... track5 (default all)")] = None,
    thruster: Annotated[list[str] | None, typer.Option(help="M316, M88, M86, P88, P86, CP (default all)")] = None,
    cp_rpm: Annotated[float | None, typer.Option("--cp-rpm", help="CP thruster's constant shaft speed "
                                                                  "(default 900 rpm, docs/models.md §3)")] = None,
    out: Annotated[Path | None, typer.Option(help="write thrusters.json and thrusters.md here")] = None,
    as_json: Annotated[bool, typer.Option("--json")] = False,
) -> None:
    """Mean electrical power per thruster and track, simulated on the ABE surge model (PD and MPC)."""
    with _bar("thruster study", quiet=as_json) as step:
        doc = compare_thrusters(controller, track, thruster, cp_shaft_rpm=cp_rpm,  # type: ignore[arg-type]
                                progress=step)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / "thrusters.json", doc)
        (out / "thrusters.md").write_text(doc["markdown"], encoding="utf-8")
    typer.echo(json.dumps(doc, allow_nan=False, default=float) if as_json else doc["markdown"])


def _batch_store_url(store: str | None) -> str:
    """``--store``: a SQLAlchemy URL, or a SQLite file path; default the server's database
    (``$DATABASE_URL`` or ``$TIDEPATH_STATE_DIR/tidepath.db``), so the API sees CLI batches."""
    if store:
        return store if "://" in store else f"sqlite:///{Path(store).resolve()}"
    from api.http.settings import Settings

    return Settings.from_env().resolved_database_url


def _batch_lines(doc: dict[str, Any]) -> str:
    run = doc.get("last_run") or {}
    cache = doc.get("cache") or {}
    rate = cache.get("hit_rate")
    lines = [f"batch {doc['batch_id']} ({doc['kind']}{', ' + doc['name'] if doc.get('name') else ''}): "
             f"{doc['state']} - {doc['done']}/{doc['tasks']} plans stored, {doc['succeeded']} verified, "
             f"{doc['failed']} failed",
             f"  this run: {run.get('submitted', 0)} submitted, {run.get('stored', 0)} stored, "
             f"{run.get('already_stored', 0)} already stored (kept), {run.get('duplicates', 0)} duplicate results "
             f"ignored, {run.get('wall_s', 0.0):.1f} s",
             f"  NLP cache: {cache.get('hits', 0)}/{cache.get('lookups', 0)} lookups hit"
             + (f" ({rate:.0%})" if rate is not None else "")
             + f"; {cache.get('plans_reusing_a_built_nlp', 0)}/{cache.get('plans', 0)} plans reused a built NLP, "
               f"on {len(cache.get('workers') or [])} worker{'' if len(cache.get('workers') or []) == 1 else 's'}"]
    if doc.get("total_energy_J") is not None:
        lines.append(f"  total energy of the verified plans {doc['total_energy_J']:.1f} J")
    for r in doc["results"]:
        if r["state"] != "done" or not r["success"]:
            lines.append(f"  {r['label']}: {r['state']} {r.get('status') or ''} {r.get('error') or ''}".rstrip())
    return "\n".join(lines)


@app.command()
@guarded
def batch(
    spec: Annotated[Path | None, typer.Argument(help="batch spec (.yaml/.json): kind batch (missions or a mission "
                                                     "with sweep axes), ensemble or fleet; see docs/batch.md")] = None,
    scheduler: Annotated[str | None, typer.Option(help="an existing Dask scheduler, tcp://host:8786 (default "
                                                       "$TIDEPATH_DASK_SCHEDULER, else an embedded LocalCluster)")]
    = None,
    workers: Annotated[int | None, typer.Option(help="worker processes of the embedded cluster (default: "
                                                     "one per core)")] = None,
    store: Annotated[str | None, typer.Option(help="plan store: SQLAlchemy URL or SQLite file (default: the "
                                                   "server's database)")] = None,
    resume_id: Annotated[str | None, typer.Option("--resume", help="resume a stored batch by its id "
                                                                  "(instead of SPEC)")] = None,
    data_dir: Annotated[Path | None, typer.Option(help="directory current files may be read from "
                                                      "(default: the spec's)")] = None,
    out: Annotated[Path | None, typer.Option(help="write batch.json, plans/, and ensemble.md/png or fleet.md here")]
    = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the batch summary as JSON")] = False,
    no_limits: NoLimits = False,
) -> None:
    """Plan many missions on Dask: a list, a sweep, an ensemble of currents or a fleet (exit 3 if any
    plan is not verified). Plans are stored as they finish; run the same spec again to resume."""
    from api.service.batch import dask_client, write_plans
    from api.service.batch_jobs import execute, load_prepared, prepare_spec
    from api.service.batch_spec import file_loader
    from api.service.batch_store import BatchStore

    if (spec is None) == (resume_id is None):
        raise ModelInputError("spec", str(spec) if spec else None, "give a spec file or --resume BATCH_ID (one)")
    if workers is not None and workers < 1:
        raise ModelInputError("workers", workers, "must be an integer >= 1")
    bstore = BatchStore(_batch_store_url(store))
    try:
        if spec is not None:
            if not spec.is_file():
                raise ModelInputError("spec", str(spec), "does not exist")
            raw = safe_yaml_load(spec.read_text(encoding="utf-8"), source=spec.name)
            prepared = prepare_spec(raw, data_dir=(data_dir or spec.parent).resolve(),
                                    loader=file_loader(spec.parent.resolve()), limits=_limits(no_limits))
        else:
            prepared = load_prepared(bstore, str(resume_id))
        with dask_client(scheduler, workers) as client, _bar(f"batch {prepared.id[:8]}", quiet=as_json) as step:
            has_dash = "dashboard" in (client.scheduler_info().get("services") or {})
            dash = getattr(client, "dashboard_link", None) if has_dash else None
            if dash and not as_json:
                typer.echo(f"Dask dashboard: {dash}", err=True)
            doc = execute(prepared, client, bstore, progress=step)
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            _write_json(out / "batch.json", doc)
            write_plans(prepared.tasks, bstore, out)
            _write_kind_outputs(doc, out)
    finally:
        bstore.close()
    if as_json:
        typer.echo(json.dumps(doc, allow_nan=False, default=float))
    else:
        typer.echo(_batch_lines(doc))
        _echo_kind_tables(doc)
        if out is not None:
            typer.echo(f"wrote batch.json, plans/ to {out}")
    if doc["state"] != "done" or doc["succeeded"] != doc["tasks"]:
        raise typer.Exit(EXIT_INFEASIBLE)


def _write_kind_outputs(doc: dict[str, Any], out: Path) -> None:
    from api.service.ensemble import ensemble_markdown
    from api.service.fleet import fleet_markdown

    if doc.get("ensemble"):
        (out / "ensemble.md").write_text(ensemble_markdown(doc["ensemble"]), encoding="utf-8")
        if doc["ensemble"].get("robust"):
            from api.batch_plot import ensemble_png

            (out / "ensemble.png").write_bytes(ensemble_png(doc["ensemble"]))
    if doc.get("fleet"):
        (out / "fleet.md").write_text(fleet_markdown(doc["fleet"]), encoding="utf-8")


def _echo_kind_tables(doc: dict[str, Any]) -> None:
    from api.service.ensemble import ensemble_markdown
    from api.service.fleet import fleet_markdown

    if doc.get("ensemble"):
        typer.echo(ensemble_markdown(doc["ensemble"]))
    if doc.get("fleet"):
        typer.echo(fleet_markdown(doc["fleet"]))


@app.command()
@guarded
def bench(quick: Annotated[bool, typer.Option("--quick", help="reduced set, under two minutes")] = False) -> None:
    """Run the benchmark suite (writes benchmarks/results/<date>-<host>.json and .md)."""
    from benchmarks.run import main as run_bench
    run_bench(["--quick"] if quick else [])


register_compare(app)  # tidepath compare (api/cli_compare.py)


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
