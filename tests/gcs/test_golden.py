"""Telemetry replay against the golden files in tests/data (regenerate: tests/data/make_golden.py)."""

import json
from pathlib import Path

from gcs.planning.formats import read_mission
from gcs.replay import replay
from gcs.sil import recorded_plant_link, replay_plant_link
from gcs.tlog import read_tlog

DATA = Path(__file__).parents[1] / "data"


def test_recorded_gcs_tlog_gives_the_recorded_summary():
    _, an, _ = replay(DATA / "fly_gcs.tlog", survey_path=DATA / "fly_survey.json")
    assert an.summary == json.loads((DATA / "fly_summary.json").read_text())


def test_recorded_plant_link_gives_the_same_actuator_outputs_bit_for_bit():
    ticks, answers = recorded_plant_link(read_tlog(DATA / "plant_link.tlog"))
    assert len(ticks) >= 500 and len(answers) >= 500
    check = replay_plant_link(DATA / "plant_link.tlog", read_mission(DATA / "mission.waypoints").items)
    assert check.first_mismatch_usec is None, (
        f"answer at t = {check.first_mismatch_usec * 1e-6:.2f} s differs: recorded {check.recorded}, "
        f"replayed {check.replayed} (if the controller changed on purpose, run tests/data/make_golden.py)"
    )
    assert check.ticks == len(answers)
