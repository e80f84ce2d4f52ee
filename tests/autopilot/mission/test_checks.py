"""Mission validation: the MAV_MISSION_RESULT of an upload."""

from __future__ import annotations

import math

from autopilot.mission.checks import check_mission
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.mission_items import wp


def test_mission_validation_results():
    good = [wp(0, 10, 0), wp(1, 20, 0)]
    assert check_mission(good) == (mav.MAV_MISSION_ACCEPTED, "")
    bad_lat = MissionItem(0, 3, 16, 0, 1, 0, 0, 0, 0, 950_000_000, 80_000_000, 100.0)
    assert check_mission([bad_lat])[0] == mav.MAV_MISSION_INVALID_PARAM5_X
    bad_alt = MissionItem(0, 3, 16, 0, 1, 0, 0, 0, 0, 450_000_000, 80_000_000, math.nan)
    assert check_mission([bad_alt])[0] == mav.MAV_MISSION_INVALID_PARAM7
    assert (
        check_mission([MissionItem(0, 3, 84, 0, 1, 0, 0, 0, 0, 1, 1, 10)])[0] == mav.MAV_MISSION_UNSUPPORTED
    )
    assert check_mission([wp(1, 10, 0)])[0] == mav.MAV_MISSION_INVALID_SEQUENCE
    unknown_do = MissionItem(2, 2, 195, 0, 1, 0, 0, 0, 0, 0, 0, 0)  # DO_SET_ROI_LOCATION: no gimbal
    assert check_mission(good + [unknown_do])[0] == mav.MAV_MISSION_UNSUPPORTED  # never skipped silently
