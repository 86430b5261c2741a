"""Every mission in the library plans through the CLI and writes its four outputs."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from api.cli import app
from missions import library_paths

runner = CliRunner()
PATHS = {p.stem: p for p in library_paths()}


@pytest.mark.parametrize("name", sorted(PATHS))
def test_library_mission_plans_through_the_cli(name, tmp_path):
    r = runner.invoke(app, ["plan", str(PATHS[name]), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["status"] in ("optimal", "acceptable"), doc["message"]
    for f in ("trajectory.csv", "plan.png"):
        assert (tmp_path / f).stat().st_size > 0
    assert (tmp_path / "track.geojson").is_file() == bool(doc.get("origin"))  # GeoJSON is lon/lat only
    tr = doc["trajectory"]
    # energy conservation in the document: cumulative energy ends at the reported total
    assert tr["energy_cumulative_J"][-1] == pytest.approx(doc["energy_J"]["total"], rel=1e-9)
    assert doc["energy_Wh"]["total"] == pytest.approx(doc["energy_J"]["total"] / 3600.0, rel=1e-12)
    if doc.get("origin"):
        assert (tmp_path / "mission.plan").is_file()
    if name == "abe_photo_survey":
        terms = doc["objective_terms"]
        assert terms["legs_energy_J"] + terms["transitions_energy_J"] == pytest.approx(
            doc["energy_J"]["total"], rel=1e-9)
        # Independent check of the legs: the full planar model at steady state against the
        # convex leg timing's point-vehicle law k v^3 + P_hotel (fitted to the model): 4 % apart.
        assert terms["legs_energy_J"] == pytest.approx(doc["survey_legs"]["energy_J"], rel=0.06)
        # The heading is continuous over the whole survey (no whole-turn jumps between a turn
        # and its line), and every U-turn turns toward the next line: about half a turn,
        # alternately left and right along the boustrophedon (a turn forced the other way
        # round by a heading written a whole turn off broke the alternation).
        psi = np.asarray(tr["states"][next(k for k in tr["states"] if k.startswith("psi"))])
        assert np.max(np.abs(np.diff(psi))) < 0.5
        extra = doc["stats"]["extra"]
        turns = [a for n, a in zip(extra["transition_names"], extra["transition_turns_rad"], strict=True)
                 if n.startswith("turn")]
        assert len(turns) == 15
        assert all(abs(abs(a) - np.pi) < 0.5 for a in turns), turns
        assert all(a * b < 0 for a, b in zip(turns, turns[1:], strict=False)), turns


def test_default_mission_is_the_source_transit():
    from api.cli import default_mission_path
    assert default_mission_path().name == "muv_source_transit.yaml"
