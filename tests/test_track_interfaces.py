"""Tracking through the CLI and the HTTP API (the closed loop itself: tests/test_closed_loop.py)."""

import json

import pytest
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from api.cli import app as cli_app
from api.http.app import create_app
from api.http.settings import Settings
from missions import LIBRARY_DIR

runner = CliRunner()
TRUTH = {"current_scale": 1.3, "noise": {"position_sigma_m": 0.05, "seed": 1}}


def test_track_cli_reaches_the_goal_with_a_30_percent_forecast_error(tmp_path):
    plan_dir = tmp_path / "plan"
    r = runner.invoke(cli_app, ["plan", str(LIBRARY_DIR / "muv_seafloor_current.yaml"), "--out", str(plan_dir)])
    assert r.exit_code == 0, r.output
    r = runner.invoke(cli_app, ["track", str(plan_dir / "plan.json"), "--truth", json.dumps(TRUTH),
                                "--out", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    rep = json.loads((tmp_path / "track.json").read_text())
    assert rep["goal"]["error_at_plan_end_m"] < 0.5
    assert rep["hindsight"]["ratio_total"] == pytest.approx(1.0, abs=0.10)
    assert rep["constraints"]["control_bound_exceed_count"] == 0
    assert rep["mpc"]["osqp_setup_calls"] == 1


def test_track_cli_refuses_unknown_truth_keys(tmp_path):
    r = runner.invoke(cli_app, ["track", str(LIBRARY_DIR / "muv_source_transit.yaml"), "--truth", '{"tide": 3}'])
    assert r.exit_code == 2
    assert "truth" in r.output and "tide" in r.output


def test_track_route(tmp_path):
    # a first job spawns its worker process: wait for it (the default 5 s sync wait is not a limit on load)
    settings = Settings(database_url=f"sqlite:///{tmp_path / 't.db'}", state_dir=tmp_path, data_dir=LIBRARY_DIR,
                        sync_timeout_s=120.0)
    import yaml
    mission = yaml.safe_load((LIBRARY_DIR / "muv_seafloor_current.yaml").read_text())
    with TestClient(create_app(settings)) as c:
        r = c.post("/v1/plans", json=mission)
        assert r.status_code == 201, r.text
        pid = r.json()["plan_id"]
        t = c.post(f"/v1/plans/{pid}/track", json={"truth": TRUTH, "settings": {"hold_s": 0}})
        assert t.status_code == 200, t.text
        rep = t.json()["report"]
        assert rep["goal"]["error_at_plan_end_m"] < 0.5
        bad = c.post(f"/v1/plans/{pid}/track", json={"truth": {"tide": 3}})
        assert bad.status_code == 422 and bad.json()["error"]["field"]
        assert c.post("/v1/plans/nope/track", json={}).status_code == 404
