"""Mission files: QGC .plan structure and round trip, .waypoints through pymavlink's mavwp, MAVSDK import."""

import json
import math
import time

import numpy as np
import pytest
from pymavlink import mavwp

from gcs.planning import default_scenario, formats, items, output_files, plan_survey, read_mission
from gcs.planning.formats import write_files


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    plan = plan_survey(default_scenario())
    out = tmp_path_factory.mktemp("plan")
    files = output_files(plan, out, "olcenengo")
    write_files(files)
    return plan, out


def test_plan_has_qgc_structure(written):
    plan, out = written
    doc = json.loads((out / "olcenengo.plan").read_text())
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    m = doc["mission"]
    assert m["version"] == 2 and m["firmwareType"] == 3 and m["vehicleType"] == 1
    assert m["plannedHomePosition"] == pytest.approx(list(plan.home))
    complex_items = [i for i in m["items"] if i["type"] == "ComplexItem"]
    assert len(complex_items) == 1
    survey = complex_items[0]
    assert survey["complexItemType"] == "survey" and survey["version"] == 5
    assert len(survey["polygon"]) == 4 and all(
        45 < lat < 46 and 8 < lon < 9 for lat, lon in survey["polygon"]
    )
    tsci = survey["TransectStyleComplexItem"]
    assert tsci["version"] == 2 and tsci["CameraCalc"]["version"] == 2
    assert tsci["CameraCalc"]["AdjustedFootprintSide"] == pytest.approx(20.0)
    inner = tsci["Items"]
    assert all(i["type"] == "SimpleItem" for i in inner)
    assert sum(i["command"] == 206 for i in inner) == 16
    # every item, inside and outside the survey, is numbered in one sequence
    flat = [
        i
        for e in m["items"]
        for i in (e["TransectStyleComplexItem"]["Items"] if e["type"] == "ComplexItem" else [e])
    ]
    assert [i["doJumpId"] for i in flat] == list(range(1, len(plan.items) + 1))
    wp = next(i for i in inner if i["command"] == 16)
    assert wp["frame"] == 3 and wp["params"][3] is None
    # the survey starts at the first lead-in and ends at the last run-out; QGC draws those points
    inner_wps = [i["params"][4:6] for i in inner if i["command"] == 16]
    assert np.allclose(tsci["VisualTransectPoints"], inner_wps, atol=1e-9)
    assert inner[0]["command"] == 16 and inner[-1]["command"] == 16


def test_plan_round_trips(written):
    plan, out = written
    back = read_mission(out / "olcenengo.plan")
    assert len(back.items) == len(plan.items)
    assert all(a.same_as(b) for a, b in zip(plan.items, back.items, strict=True))
    assert back.home == pytest.approx(plan.home)
    assert len(back.polygons) == 1


def test_waypoints_round_trip_ourselves_and_through_mavwp(written, tmp_path):
    plan, out = written
    path = out / "olcenengo.waypoints"
    assert path.read_text().splitlines()[0] == "QGC WPL 110"
    back = read_mission(path)
    assert all(a.same_as(b) for a, b in zip(plan.items, back.items, strict=True))
    assert len(back.items) == len(plan.items) and back.home == pytest.approx(plan.home)

    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(plan.items) + 1
    home = loader.wp(0)
    assert (home.frame, home.command, home.current) == (0, 16, 1)
    assert home.x == pytest.approx(plan.home[0], abs=1e-7) and home.z == pytest.approx(130.0)
    for i, ours in enumerate(plan.items, start=1):
        w = loader.wp(i)
        assert (w.seq, w.frame, w.command, w.autocontinue) == (i, ours.frame, ours.command, ours.autocontinue)
        assert w.x == pytest.approx(ours.lat_deg, abs=1e-9) and w.y == pytest.approx(ours.lon_deg, abs=1e-9)
        assert w.z == pytest.approx(ours.z)
        for name in ("param1", "param2", "param3", "param4"):
            a, b = getattr(w, name), getattr(ours, name)
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b)
    # mavwp writes 6 decimals; what it saves reads back within that precision
    saved = tmp_path / "mavwp.waypoints"
    loader.save(str(saved))
    again = read_mission(saved)
    assert [(m.frame, m.command) for m in again.items] == [(m.frame, m.command) for m in plan.items]
    assert max(abs(a.x - b.x) for a, b in zip(again.items, plan.items, strict=True)) <= 5


def test_mavsdk_imports_the_plan(written):
    """MAVSDK-Python's MissionRaw.import_qgroundcontrol_mission, with a system known from one HEARTBEAT.

    MissionRaw needs a System; a ``raw://`` connection fed one ArduPilot Plane heartbeat gives one
    without sockets or a vehicle process.
    """
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionRaw
    from pymavlink.dialects.v20 import common

    plan, out = written
    drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        drone.add_any_connection("raw://")
        mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
        hb = mav.heartbeat_encode(
            common.MAV_TYPE_FIXED_WING, common.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0
        ).pack(mav)
        system = None
        deadline = time.monotonic() + 10.0
        while system is None and time.monotonic() < deadline:
            drone.pass_received_raw_bytes(hb)
            system = drone.first_autopilot(0.2)
        assert system is not None
        imported = MissionRaw(system).import_qgroundcontrol_mission(str(out / "olcenengo.plan")).mission_items
    finally:
        drone.destroy()
    # ArduPilot: MAVSDK puts plannedHomePosition in as seq 0
    assert len(imported) == len(plan.items) + 1
    home = imported[0]
    assert home.x == items.deg_to_e7(plan.home[0]) and home.y == items.deg_to_e7(plan.home[1])
    for got, ours in zip(imported[1:], plan.items, strict=True):
        assert (got.command, got.frame, got.x, got.y) == (ours.command, ours.frame, ours.x, ours.y)
        assert got.z == pytest.approx(ours.z)
        assert got.param1 == pytest.approx(ours.param1) and got.param2 == pytest.approx(ours.param2, abs=1e-5)


def test_readers_refuse_bad_files(tmp_path):
    bad = tmp_path / "x.waypoints"
    bad.write_text("QGC WPL 100\n")
    with pytest.raises(formats.PlanningError, match="QGC WPL 100"):
        read_mission(bad)
    plan = tmp_path / "x.plan"
    plan.write_text(json.dumps({"fileType": "Plan", "version": 1, "mission": {"version": 1, "items": []}}))
    with pytest.raises(formats.PlanningError, match="mission version 1"):
        read_mission(plan)


ARDUPILOT_TXT = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t45.3721585\t8.2915846\t130.0\t1
1\t0\t3\t16\t0\t0\t0\t0\t45.3722713\t8.2915521\t100.0\t1
2\t0\t3\t16\t0\t0\t0\t0\t45.3730607\t8.2910784\t100.0\t1
3\t0\t3\t16\t0\t0\t0\t0\t45.3735000\t8.2920000\t100.0\t1
4\t0\t0\t177\t2\t3\t0\t0\t0\t0\t0\t1
5\t0\t0\t20\t0\t0\t0\t0\t0\t0\t0\t1
"""


def test_ardupilot_txt_missions_read_like_waypoints_with_jumps_renumbered(tmp_path):
    """ArduPilot's own mission files: QGC WPL 110 in a .txt, home at seq 0, DO_JUMP to file seq 2."""
    path = tmp_path / "mission.txt"
    path.write_text(ARDUPILOT_TXT)
    mission = read_mission(path)
    assert mission.home == pytest.approx((45.3721585, 8.2915846, 130.0))
    assert [m.seq for m in mission.items] == [0, 1, 2, 3, 4]
    jump = mission.items[3]
    assert jump.command == 177 and jump.param2 == 3.0
    # the file's item 2 is the mission's item 1 once home is taken off
    assert jump.param1 == 1.0 and mission.items[1].lat_deg == pytest.approx(45.3730607)
    # written back, the jump names the file's numbering again, and pymavlink's reader agrees
    again = tmp_path / "again.waypoints"
    again.write_text(formats.waypoints_text(mission.items, mission.home))
    assert again.read_text().splitlines()[5].split("\t")[4] == "2.0"
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(again)) == 6 and loader.wp(4).command == 177 and loader.wp(4).param1 == 2.0
    assert read_mission(again).items == mission.items


def test_jump_targets_survive_a_plan_round_trip(tmp_path):
    mission = read_mission(_write(tmp_path / "m.txt", ARDUPILOT_TXT))
    doc = formats.plan_document(mission.items, mission.home, 13.5)
    jump = doc["mission"]["items"][3]
    target = doc["mission"]["items"][1]
    assert jump["params"][0] == target["doJumpId"]  # QGC names the target by doJumpId
    path = tmp_path / "m.plan"
    path.write_text(json.dumps(doc))
    assert read_mission(path).items == mission.items


def _write(path, text):
    path.write_text(text)
    return path


def test_txt_files_that_are_not_waypoints_and_jumps_to_nowhere_are_refused(tmp_path):
    with pytest.raises(formats.PlanningError, match="does not start with 'QGC WPL 110'"):
        read_mission(_write(tmp_path / "notes.txt", "hello\n"))
    with pytest.raises(formats.PlanningError, match="DO_JUMP target 9 is not an item"):
        read_mission(_write(tmp_path / "bad.txt", ARDUPILOT_TXT.replace("177\t2\t3", "177\t9\t3")))
