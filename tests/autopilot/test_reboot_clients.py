"""MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN on real `cropwing sim` + `cropwing autopilot` processes, sent by
pymavlink and by MAVSDK's ``action.reboot()``: ArduPilot's rules (refused while armed unless forced
with param6 20190226, UNSUPPORTED unless param1 asks a reboot, the ACK before the restart), and a
restarted core that keeps parameters, mission and rally points, heartbeats again on the same link and
flies the same plant connection on."""

from __future__ import annotations

import asyncio
import math

from autopilot.geo import LocalFrame
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.ap_helpers import (
    download_items,
    free_port,
    gcs_connection,
    home_option,
    upload_items,
    wait_msg,
)

HOME = (45.0, 8.0, 200.0)  # lat, lon deg, AMSL m: the sim's first fix
REBOOT = mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
FORCE = 20190226
ARMED = mav.MAV_MODE_FLAG_SAFETY_ARMED
RTL = 11  # ArduPlane custom_mode


def _start(sim, autopilot, api: str = "none") -> int:
    _, sim_port = sim(*home_option(HOME), "--seed", "1")
    _, port = autopilot("--set", "FS_GCS_ENABL=0", sim=f"tcp:127.0.0.1:{sim_port}", api=api)
    return port


def _item(
    seq: int, command: int, north: float, east: float, z: float, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
):
    lat, lon, _ = LocalFrame(*HOME).to_geodetic(north, east, 0.0)
    return MissionItem(seq, frame, command, 0, 1, 0, 0, 0, math.nan, int(lat * 1e7), int(lon * 1e7), z)


def _command(conn, command: int, *params: float) -> int:
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, command, 0, *p)
    ack = wait_msg(conn, "COMMAND_ACK", 10, lambda a: a.command == command)
    assert ack is not None, f"no COMMAND_ACK for {command}"
    return ack.result


def _param(conn, name: str) -> float | None:
    conn.mav.param_request_read_send(1, 1, name.encode(), -1)
    got = wait_msg(conn, "PARAM_VALUE", 10, lambda p: p.param_id == name)
    return None if got is None else got.param_value


def _reboot_texts(conn, force: float = 0.0) -> tuple[int, list[str]]:
    """Send a reboot (param6 ``force``); its result and the status texts up to 'Initialising'."""
    conn.mav.command_long_send(1, 1, REBOOT, 0, 1, 0, 0, 0, 0, force, 0)
    seen, result = [], None
    for _ in range(200):
        m = conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.1)
        if m is None:
            continue
        if m.get_type() == "COMMAND_ACK" and m.command == REBOOT:
            result = m.result
            seen.append("<ack>")
            if result != mav.MAV_RESULT_ACCEPTED:
                break
        elif m.get_type() == "STATUSTEXT":
            seen.append(m.text)
            if m.text.startswith("Initialising"):
                break
    return result, seen


def test_reboot_keeps_parameters_mission_and_rally_and_flies_the_same_plant_on(sim, autopilot):
    conn = gcs_connection(_start(sim, autopilot))
    conn.mav.param_set_send(1, 1, b"RTL_ALT", 123.0, mav.MAV_PARAM_TYPE_REAL32)
    assert wait_msg(conn, "PARAM_VALUE", 10, lambda p: p.param_id == "RTL_ALT" and p.param_value == 123)
    wps = [_item(0, 16, 0, 0, 0, mav.MAV_FRAME_GLOBAL)] + [
        _item(i, 16, n, e, 100.0) for i, (n, e) in enumerate([(400, 0), (400, 400), (0, 400)], 1)
    ]
    assert upload_items(conn, wps, mav.MAV_MISSION_TYPE_MISSION) == mav.MAV_MISSION_ACCEPTED
    rally = [_item(0, mav.MAV_CMD_NAV_RALLY_POINT, -300, 0, 90.0)]
    assert upload_items(conn, rally, mav.MAV_MISSION_TYPE_RALLY) == mav.MAV_MISSION_ACCEPTED

    # param1 0 (do nothing) and 2 (shutdown) are no reboot: UNSUPPORTED, as ArduPilot answers
    assert _command(conn, REBOOT, 0) == mav.MAV_RESULT_UNSUPPORTED
    assert _command(conn, REBOOT, 2) == mav.MAV_RESULT_UNSUPPORTED

    # disarmed: accepted, the ACK before the restart, then the new core says so
    result, texts = _reboot_texts(conn)
    assert result == mav.MAV_RESULT_ACCEPTED, texts
    assert texts.index("<ack>") < next(i for i, t in enumerate(texts) if t.startswith("Initialising")), texts
    assert "Rebooting" in texts
    assert wait_msg(conn, "HEARTBEAT", 5) is not None
    assert _param(conn, "RTL_ALT") == 123.0
    got = download_items(conn, mav.MAV_MISSION_TYPE_MISSION)
    assert [(m.seq, m.x, m.y) for m in got[1:]] == [(w.seq, w.x, w.y) for w in wps[1:]]
    got = download_items(conn, mav.MAV_MISSION_TYPE_RALLY)
    assert [(m.x, m.y, m.z) for m in got] == [(r.x, r.y, r.z) for r in rally]

    # the same plant connection flies on: armed, plant time advances
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "HEARTBEAT", 10, lambda m: m.base_mode & ARMED) is not None
    first = wait_msg(conn, "GLOBAL_POSITION_INT", 5)
    assert first is not None
    later = wait_msg(conn, "GLOBAL_POSITION_INT", 30, lambda p: p.time_boot_ms > first.time_boot_ms + 20_000)
    assert later is not None, "the plant did not advance after the reboot"

    # armed: refused (FAILED, whatever param1 asks) with a status text, and nothing restarts
    result, texts = _reboot_texts(conn)
    assert result == mav.MAV_RESULT_FAILED
    assert any(t.startswith("Reboot refused: armed") for t in texts), texts
    assert _command(conn, REBOOT, 0) == mav.MAV_RESULT_FAILED
    # forced: the core restarts in flight as after a kill (RESTART_MODE 0: RTL), armed, and flies on
    result, texts = _reboot_texts(conn, FORCE)
    assert result == mav.MAV_RESULT_ACCEPTED, texts
    back = wait_msg(conn, "HEARTBEAT", 10, lambda m: m.base_mode & ARMED and m.custom_mode == RTL)
    assert back is not None, "not flying RTL after a forced reboot"
    before = wait_msg(conn, "GLOBAL_POSITION_INT", 5)
    after = wait_msg(conn, "GLOBAL_POSITION_INT", 30, lambda p: p.time_boot_ms > before.time_boot_ms + 20_000)
    assert after is not None and after.relative_alt > 30_000, "not flying after the forced reboot"
    assert _param(conn, "RTL_ALT") == 123.0


async def _mavsdk_reboot(url: str) -> None:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        await ActionAsync(system).reboot()  # raises unless ACCEPTED


def test_mavsdk_action_reboot(sim, autopilot):
    api_port = free_port()
    conn = gcs_connection(_start(sim, autopilot, api=f"udpout:127.0.0.1:{api_port}"))
    conn.mav.param_set_send(1, 1, b"WP_LOITER_RAD", 77.0, mav.MAV_PARAM_TYPE_REAL32)
    assert wait_msg(conn, "PARAM_VALUE", 10, lambda p: p.param_id == "WP_LOITER_RAD" and p.param_value == 77)
    asyncio.run(asyncio.wait_for(_mavsdk_reboot(f"udpin://0.0.0.0:{api_port}"), 60))
    assert wait_msg(conn, "STATUSTEXT", 10, lambda m: m.text.startswith("Initialising")) is not None
    assert wait_msg(conn, "HEARTBEAT", 5) is not None
    assert _param(conn, "WP_LOITER_RAD") == 77.0
    # the new core has the plant: a fix, home set again where it was
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
    home = wait_msg(conn, "HOME_POSITION", 10)
    assert home is not None
    assert (round(home.latitude * 1e-7, 5), round(home.longitude * 1e-7, 5)) == HOME[:2]


def test_cropwing_reboot_waits_until_the_vehicle_is_back_and_is_refused_armed_without_force(sim, autopilot):
    import json
    import subprocess

    from tests.autopilot.ap_helpers import CROPWING

    port = _start(sim, autopilot)

    def reboot(*extra: str) -> subprocess.CompletedProcess:
        args = ["reboot", "--connect", f"udpin:127.0.0.1:{port}", "--timeout", "20", "--json", *extra]
        return subprocess.run(CROPWING + args, capture_output=True, text=True, timeout=60)

    done = reboot()
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"rebooted": True}
    conn = gcs_connection(port)
    assert _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
    conn.close()
    refused = reboot()
    assert refused.returncode == 1 and "cropwing reboot:" in refused.stderr, refused.stderr
    done = reboot("--force")
    assert done.returncode == 0, done.stderr


def test_mavproxy_reboot_and_reboot_force(sim, autopilot, tmp_path):
    from pymavlink import mavutil

    from tests.autopilot.mavproxy_console import MavProxy

    watch_port, gcs_port = free_port(), free_port()
    watch = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{watch_port}", source_system=254, dialect="ardupilotmega"
    )
    _, sim_port = sim(*home_option(HOME), "--seed", "1")
    autopilot(
        "--set",
        "FS_GCS_ENABL=0",
        sim=f"tcp:127.0.0.1:{sim_port}",
        api=f"udpout:127.0.0.1:{watch_port}",
        gcs_port=gcs_port,
    )
    assert watch.wait_heartbeat(timeout=15) is not None
    mavproxy = MavProxy(gcs_port, tmp_path)
    try:
        assert mavproxy.wait_for("online system 1", 20), mavproxy.text[-3000:]
        mavproxy.say("reboot")
        assert mavproxy.wait_for("AP: Initialising", 20), mavproxy.text[-3000:]
        assert wait_msg(watch, "HEARTBEAT", 10) is not None
        mavproxy.say("arm throttle")
        assert wait_msg(watch, "HEARTBEAT", 20, lambda m: m.base_mode & ARMED) is not None, mavproxy.text[
            -3000:
        ]
        mavproxy.say("reboot")
        assert mavproxy.wait_for("Reboot refused: armed", 20), mavproxy.text[-3000:]
        mavproxy.say("reboot force")
        assert mavproxy.wait_for("restart in flight: armed", 20), mavproxy.text[-3000:]
        assert mavproxy.text.count("AP: Initialising") == 2
        assert (
            wait_msg(watch, "HEARTBEAT", 10, lambda m: m.base_mode & ARMED and m.custom_mode == RTL)
            is not None
        )
    finally:
        mavproxy.stop()
