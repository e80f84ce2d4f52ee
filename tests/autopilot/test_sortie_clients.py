"""Mission item 0 and the sortie commands with real clients on real `cropwing sim` + `cropwing
autopilot` processes: MAVSDK's QGC import of cropwing's own `.plan` (home inserted at seq 0, never
flown under the ArduPilot identity) and its camera.take_photo, and pymavlink's COMMAND_LONGs."""

from __future__ import annotations

import asyncio
import json
import subprocess
import time

from gcs.planning import default_scenario, plan_survey
from gcs.planning.formats import for_autopilot, plan_document
from gcs.tlog import read_tlog
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.ap_helpers import CROPWING, free_port, gcs_connection, home_option, wait_msg

FIRST_ITEMS = 6  # DO_CHANGE_SPEED and the survey's first waypoints: enough to leave home behind


def _short_plan(tmp_path):
    plan = plan_survey(default_scenario())
    path = tmp_path / "mission.plan"
    path.write_text(json.dumps(plan_document(plan.items[:FIRST_ITEMS], plan.home, 13.5)))
    return plan, path


async def _mavsdk_import_upload_start(url: str, plan_path) -> tuple[list, float]:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.camera import CameraAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        mission, telemetry = MissionRawAsync(system), TelemetryAsync(system)

        async def healthy():
            async for health in telemetry.subscribe_health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    return

        await asyncio.wait_for(healthy(), 30)
        imported = await mission.import_qgroundcontrol_mission(str(plan_path))
        await mission.upload_mission(imported.mission_items)
        await ActionAsync(system).arm()
        await mission.start_mission()
        lowest = float("inf")

        async def until_third_waypoint():
            nonlocal lowest
            async for progress in mission.subscribe_mission_progress():
                position = await anext(aiter(telemetry.subscribe_position()))
                lowest = min(lowest, position.relative_altitude_m)
                if progress.current >= 4:
                    return

        await asyncio.wait_for(until_third_waypoint(), 90)
        camera = CameraAsync(system)

        async def listed():
            async for cameras in camera.subscribe_camera_list():
                if cameras.cameras:
                    return cameras.cameras

        async def captured():
            async for info in camera.subscribe_capture_info():
                return info

        cameras = await asyncio.wait_for(listed(), 20)
        capture = asyncio.ensure_future(captured())
        await camera.take_photo(cameras[0].component_id)
        photo = await asyncio.wait_for(capture, 20)
        return imported.mission_items, lowest, cameras, photo


def test_mavsdk_qgc_import_never_flies_the_home_item_and_take_photo_shoots(sim, autopilot, tmp_path):
    plan, plan_path = _short_plan(tmp_path)
    _, sim_port = sim(*home_option(plan.home), "--seed", "1")
    api_port, tlog = free_port(), tmp_path / "gcs.tlog"
    autopilot("--tlog", str(tlog), sim=f"tcp:127.0.0.1:{sim_port}", api=f"udpout:127.0.0.1:{api_port}")
    url = f"udpin://0.0.0.0:{api_port}"
    uploaded, lowest, cameras, photo = asyncio.run(_mavsdk_import_upload_start(url, plan_path))
    home = uploaded[0]  # MAVSDK's own insertion under ArduPilot: plannedHomePosition, AMSL
    assert (home.seq, home.command, home.frame) == (0, 16, 5) and len(uploaded) == FIRST_ITEMS + 1
    assert lowest > 80.0  # the survey's 100 m, never a dive to the home item at ground level
    # the running autopilot writes its tlog as it goes: wait until the shot's feedback is on disk
    deadline = time.monotonic() + 10.0
    messages = list(read_tlog(tlog))
    while time.monotonic() < deadline and not any(m.get_type() == "CAMERA_FEEDBACK" for m in messages):
        time.sleep(0.2)
        messages = list(read_tlog(tlog))
    reached = [m.seq for m in messages if m.get_type() == "MISSION_ITEM_REACHED"]
    assert reached[:3] == [1, 2, 3]
    active = [m.seq for m in messages if m.get_type() == "MISSION_CURRENT" and m.mission_state == 3]
    assert active and 0 not in active
    assert cameras[0].component_id == 1  # the camera attached to the autopilot
    assert photo.is_success and photo.position.relative_altitude_m > 80.0
    feedback = [m for m in messages if m.get_type() == "CAMERA_FEEDBACK"]
    assert feedback and feedback[-1].img_idx == photo.index


def _cropwing(subcommand: str, port: int, *extra: str) -> int:
    argv = [*CROPWING, subcommand, "--connect", f"udpin:127.0.0.1:{port}", "--json", *extra]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.returncode


def _command(conn, command, *params, result=mav.MAV_RESULT_ACCEPTED):
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, command, 0, *p)
    ack = wait_msg(conn, "COMMAND_ACK", 10, lambda m: m.command == command)
    assert ack is not None and ack.result == result, (command, ack)


def _upload(conn, items) -> None:
    conn.mav.mission_count_send(1, 1, len(items), 0)
    while (msg := wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 10)) is not None:
        if msg.get_type() == "MISSION_ACK":
            assert msg.type == mav.MAV_MISSION_ACCEPTED
            return
        conn.mav.send(items[msg.seq].to_message(1, 1))
    raise AssertionError("the upload stalled")


def test_pymavlink_sortie_commands_on_a_flying_vehicle(sim, autopilot):
    plan = plan_survey(default_scenario())
    _, sim_port = sim(*home_option(plan.home), "--seed", "1")
    cli_port = free_port()  # a second ground station: the `cropwing` commands
    # this pymavlink GCS sends no heartbeat: without FS_GCS_ENABL=0 a `cropwing` command's exit would
    # end the last GCS heartbeat and the GCS-loss failsafe would leave AUTO
    link = ("--link", f"udpout:127.0.0.1:{cli_port}", "--set", "FS_GCS_ENABL=0")
    _, gcs_port = autopilot(*link, sim=f"tcp:127.0.0.1:{sim_port}")
    conn = gcs_connection(gcs_port)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
    h = wait_msg(conn, "HOME_POSITION", 10)
    w = plan.items[5]
    marker = MissionItem(0, 2, mav.MAV_CMD_DO_LAND_START, 0, 1, 0, 0, 0, 0, 0, 0, 0.0)
    loiter = MissionItem(0, 3, mav.MAV_CMD_NAV_LOITER_UNLIM, 0, 1, 0, 0, 0, 0, w.x, w.y, 100.0)  # for ever
    home = (h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)
    items = for_autopilot([*plan.items[:4], marker, loiter], home, mav.MAV_AUTOPILOT_ARDUPILOTMEGA)
    _upload(conn, items)
    _command(conn, mav.MAV_CMD_DO_SET_MODE, 1, 10)
    _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert wait_msg(conn, "MISSION_CURRENT", 10, lambda m: m.seq >= 1 and m.mission_state == 3)
    assert _cropwing("pause", cli_port) == 0
    assert wait_msg(conn, "MISSION_CURRENT", 10, lambda m: m.mission_state == mav.MISSION_STATE_PAUSED)
    _command(conn, mav.MAV_CMD_DO_PAUSE_CONTINUE, 1)
    assert wait_msg(conn, "MISSION_CURRENT", 10, lambda m: m.mission_state == mav.MISSION_STATE_ACTIVE)
    assert _cropwing("photo", cli_port) == 0
    assert wait_msg(conn, "CAMERA_FEEDBACK", 10)
    _command(conn, mav.MAV_CMD_DO_LAND_START)
    assert wait_msg(conn, "MISSION_CURRENT", 10, lambda m: m.seq == len(items) - 1)  # past the marker
    _command(conn, mav.MAV_CMD_DO_SET_SERVO, 7, 1750)
    assert wait_msg(conn, "SERVO_OUTPUT_RAW", 10, lambda m: m.servo7_raw == 1750)
    _command(conn, mav.MAV_CMD_DO_DIGICAM_CONTROL, 0, 0, 0, 0, 1)
    assert wait_msg(conn, "CAMERA_FEEDBACK", 10)
    _command(conn, mav.MAV_CMD_DO_SET_ROI_LOCATION, result=mav.MAV_RESULT_UNSUPPORTED)
    _command(conn, mav.MAV_CMD_NAV_LOITER_UNLIM)
    assert wait_msg(conn, "HEARTBEAT", 10, lambda m: m.custom_mode == 12)  # LOITER
    _command(conn, mav.MAV_CMD_DO_FLIGHTTERMINATION, 1)
    assert wait_msg(conn, "SERVO_OUTPUT_RAW", 10, lambda m: m.servo4_raw == 1000)  # throttle off
    crash = wait_msg(conn, "STATUSTEXT", 120, lambda m: m.text.startswith("CRASH"))
    assert crash is not None  # unpowered, the plant glides into the ground: the crash path
