"""`tidepath compare` and `POST /v1/compare` (issue 15) end to end on a small point-vehicle transit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
import yaml
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from api.cli_compare import register
from api.http import Settings, create_app

MISSION = {
    "schema_version": "1", "name": "point_cross_current", "description": "a point vehicle in a cross current",
    "vehicle": {"id": "point"},
    "current": {"kind": "uniform", "east_m_s": 0.05, "north_m_s": 0.1},
    "start": {"x_m": 0.0, "y_m": 0.0},
    "timing": {"mode": "deadline", "deadline_s": 900.0, "duration_s": 500.0},
    "objective": {"kind": "energy"},
    "geometry": {"type": "transit", "goal": {"x_m": 120.0, "y_m": 0.0}},
}


def _app() -> typer.Typer:
    app = typer.Typer()
    register(app)

    @app.command()
    def other() -> None:  # a second command, so typer keeps `compare` as a subcommand
        """unused"""

    return app


def test_cli_compare_prints_the_table_and_writes_json_and_plot(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(MISSION), encoding="utf-8")
    r = CliRunner().invoke(_app(), ["compare", str(path), "--quick", "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    assert "(a) crabbed, best constant speed" in r.output and "saving %" in r.output
    doc = json.loads((tmp_path / "out" / "compare.json").read_text())
    assert doc["schema"] == "tidepath.compare/1"
    rows = {row["name"]: row for row in doc["rows"]}
    assert rows["optimum"]["status"] == "optimal"
    for name in ("crabbed_constant_speed", "ruckig_legs", "time_optimal"):
        assert rows[name]["status"] in ("reached", "optimal")
        assert rows["optimum"]["energy_J"] <= rows[name]["energy_J"] * (1 + 1e-4)
        assert rows[name]["saving_rel"] == pytest.approx(1 - rows["optimum"]["energy_J"] / rows[name]["energy_J"])
    png = (tmp_path / "out" / "compare.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_cli_compare_refuses_invalid_input_with_exit_2_naming_the_field(tmp_path: Path) -> None:
    bad = {**MISSION, "timing": {"mode": "deadline", "deadline_s": -5.0}}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad), encoding="utf-8")
    r = CliRunner().invoke(_app(), ["compare", str(path)])
    assert r.exit_code == 2
    assert "deadline_s" in r.output


def test_http_compare_answers_the_table_and_422_naming_the_field(tmp_path: Path) -> None:
    """The real service: the comparison runs as a job in a worker process (a first job spawns it)."""
    app = create_app(Settings(state_dir=tmp_path, data_dir=tmp_path, sync_timeout_s=120.0))
    with TestClient(app) as client:
        _check_http(client)


def _check_http(client: TestClient) -> None:
    r = client.post("/v1/compare?quick=true", json=MISSION)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["optimum_status"] == "optimal" and len(body["rows"]) == 4
    assert all(row["energy_J"] > 0 for row in body["rows"])
    bad = client.post("/v1/compare", json={**MISSION, "vehicle": {"id": "submarine"}})
    assert bad.status_code == 422
    err = bad.json()["error"]
    assert err["code"] == "invalid_mission" and "vehicle" in err["field"]
