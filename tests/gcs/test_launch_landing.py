"""ArduPilot's autotest ap1.txt, in this project's own equivalent: `cropwing fly FILE` of a QGC WPL 110
mission with a NAV_TAKEOFF starts the sim on the ground at the file's home, launches, climbs out,
flies every waypoint (a DO_CHANGE_SPEED among them) and lands on the NAV_LAND point: disarmed,
mission complete, landed in the --json summary."""

from __future__ import annotations

import json
import math
import re

import pytest

from gcs.tlog import read_tlog
from mavwire.dialect import mav
from sim.geo import LocalFrame
from tests.gcs.gcs_testutil import run_cli

#: home (Canberra model aircraft club, as ArduPilot's autotest), then in metres north, east of it
HOME = (-35.363262, 149.165237, 584.0)
LAND_NE = (-50.0, 60.0)
#: seq, command, param1, param2, (north, east) or None for 'here', altitude above home (m)
ITEMS = [
    (1, mav.MAV_CMD_NAV_TAKEOFF, 15.0, 0.0, None, 30.0),
    (2, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, (350.0, 0.0), 60.0),
    (3, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, (350.0, 350.0), 80.0),
    (4, mav.MAV_CMD_DO_CHANGE_SPEED, 0.0, 15.0, None, 0.0),
    (5, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, (-350.0, 350.0), 60.0),
    (6, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, (-550.0, 200.0), 45.0),
    (7, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, (-500.0, 60.0), 40.0),
    (8, mav.MAV_CMD_NAV_LAND, 0.0, 0.0, LAND_NE, 0.0),
]


def ap1_text() -> str:
    """The mission as QGC WPL 110 text (what ArduPilot keeps in its autotest .txt files)."""
    frame = LocalFrame(*HOME)
    rows = [f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t{HOME[2]:.3f}\t1"]
    for seq, cmd, p1, p2, where, alt in ITEMS:
        lat, lon = (0.0, 0.0) if where is None else frame.to_geodetic(where[0], where[1], 0.0)[:2]
        rows.append(f"{seq}\t0\t3\t{cmd}\t{p1:g}\t{p2:g}\t0\t0\t{lat:.8f}\t{lon:.8f}\t{alt:.3f}\t1")
    return "QGC WPL 110\n" + "\n".join(rows) + "\n"


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    where = tmp_path_factory.mktemp("ap1")
    mission = where / "ap1.txt"
    mission.write_text(ap1_text())
    out = where / "report"
    run = run_cli("fly", str(mission), "--out", str(out), "--json", timeout=600)
    return run, out


@pytest.mark.slow
def test_ap1_takes_off_from_the_ground_flies_every_item_and_lands_on_the_point(flown):
    run, out = flown
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert result["mission_complete"] is True and result["crashed"] is None and result["landed"] is True
    messages = list(read_tlog(out / "vehicle.tlog"))
    reached = {m.seq for m in messages if m.get_type() == "MISSION_ITEM_REACHED"}
    assert reached >= {seq for seq, *_ in ITEMS}
    # every phase reported in order: on the ground before arming (what the ground station saw; the
    # onboard log starts at arming), then taking off, in the air, landing, on the ground
    gcs_states = [
        m.landed_state
        for m in read_tlog(out / "flight.tlog")
        if m.get_type() == "EXTENDED_SYS_STATE" and m.landed_state != mav.MAV_LANDED_STATE_UNDEFINED
    ]
    assert gcs_states[0] == mav.MAV_LANDED_STATE_ON_GROUND
    states = [m.landed_state for m in messages if m.get_type() == "EXTENDED_SYS_STATE"]
    changes = [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]
    assert changes == [
        mav.MAV_LANDED_STATE_TAKEOFF,
        mav.MAV_LANDED_STATE_IN_AIR,
        mav.MAV_LANDED_STATE_LANDING,
        mav.MAV_LANDED_STATE_ON_GROUND,
    ]
    # it started at rest at the file's home and came to rest within 30 m of the land point
    positions = [m for m in messages if m.get_type() == "GLOBAL_POSITION_INT"]
    frame = LocalFrame(*HOME)
    n0, e0, _ = frame.to_ned(positions[0].lat * 1e-7, positions[0].lon * 1e-7, HOME[2])
    assert math.hypot(n0, e0) < 1.0
    last = positions[-1]
    n, e, _ = frame.to_ned(last.lat * 1e-7, last.lon * 1e-7, HOME[2])
    assert math.hypot(n - LAND_NE[0], e - LAND_NE[1]) < 30.0
    assert (
        math.hypot(last.vx, last.vy, last.vz) < 10 and last.relative_alt < 500
    )  # at rest (cm/s), on the ground (mm)
    heartbeats = [m for m in messages if m.get_type() == "HEARTBEAT"]
    assert not heartbeats[-1].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    # the sim saw one launch and one touchdown within the plant's landing limits, and no crash
    sim_log = (out / "sim.log").read_text()
    assert "CRASH" not in sim_log
    touchdowns = re.findall(r"touchdown at t=[\d.]+ s.*?sinking ([\d.]+) m/s", sim_log)
    assert len(touchdowns) == 1 and 0.0 < float(touchdowns[0]) < 3.0
