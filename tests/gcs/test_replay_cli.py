"""`cropwing replay` as a user runs it on the golden GCS tlog, and its bad input."""

import json
from pathlib import Path

import pytest

from tests.gcs.gcs_testutil import run_cli

DATA = Path(__file__).parents[1] / "data"


def replay(*args):
    return run_cli("replay", *args)


def test_replay_writes_the_report(tmp_path):
    run = replay(
        str(DATA / "fly_gcs.tlog"),
        "--survey",
        str(DATA / "fly_survey.json"),
        "--out",
        str(tmp_path),
        "--json",
    )
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["lanes"] == 8 and result["coverage_pct"] is not None
    for name in ("trajectory", "errors", "commands", "coverage", "summary"):
        assert Path(result["report"][name]).stat().st_size > 0


def test_replay_without_survey_has_no_coverage_but_the_rest(tmp_path):
    run = replay(str(DATA / "fly_gcs.tlog"), "--out", str(tmp_path), "--json")
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["coverage_pct"] is None and result["lanes"] == 8 and result["triggers"] > 0


@pytest.mark.parametrize(
    "args, needle",
    [
        (["nothere.tlog"], "nothere.tlog"),
        ([str(DATA / "mission.waypoints")], "GLOBAL_POSITION_INT"),
        ([str(DATA / "fly_gcs.tlog"), "--mission", "x.kml"], "x.kml"),
        ([str(DATA / "fly_gcs.tlog"), "--vref", "-3"], "-3"),
    ],
)
def test_replay_bad_input(tmp_path, args, needle):
    run = replay(*args, "--out", str(tmp_path / "o"))
    assert run.returncode == 2 and needle in run.stderr
    assert not (tmp_path / "o").exists()
