"""Geofence and rally points with real clients on real `cropwing sim` + `cropwing autopilot` processes:
MAVSDK's geofence plugin, MAVProxy's `fence load` / `rally load` of its own file formats, pymavlink
downloads, and a breach flown by a GUIDED target outside the fence."""

from __future__ import annotations

import asyncio
import math
import time

import pymap3d
from pymavlink import mavutil

from autopilot.geo import LocalFrame
from mavwire.dialect import mav
from tests.autopilot.ap_helpers import (
    download_items,
    free_port,
    gcs_connection,
    home_option,
    upload_items,
    wait_msg,
)
from tests.autopilot.mavproxy_console import MavProxy

HOME = (45.0, 8.0, 200.0)  # lat, lon deg, AMSL m: the sim's first fix
FENCE, RALLY = mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY


def _geodetic(north: float, east: float) -> tuple[float, float]:
    lat, lon, _ = LocalFrame(HOME[0], HOME[1], 0.0).to_geodetic(north, east, 0.0)
    return lat, lon


def _start(sim, autopilot, *extra, api=None, gcs_port=None):
    _, sim_port = sim(*home_option(HOME), "--seed", "1")
    _, port = autopilot(*extra, sim=f"tcp:127.0.0.1:{sim_port}", api=api or "none", gcs_port=gcs_port)
    return port


def _rally_wpl(path, points):
    """``path`` written as MAVProxy's `rally save` writes rally points (QGC WPL 110, NAV_RALLY_POINT,
    altitude relative to home): ``points`` are ((lat, lon) deg, alt m)."""
    rows = (
        f"{i}\t0\t3\t5100\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t{alt}\t1\n"
        for i, ((lat, lon), alt) in enumerate(points)
    )
    path.write_text("QGC WPL 110\n" + "".join(rows))
    return path


# -- MAVSDK ------------------------------------------------------------------------------------------


async def _mavsdk_geofence(url: str, polygon, circle) -> None:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.geofence import GeofenceAsync
    from mavsdk.plugins.geofence import Circle, FenceType, GeofenceData, Point, Polygon

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        fence = GeofenceAsync(system)
        points = [Point(latitude_deg=lat, longitude_deg=lon) for lat, lon in polygon]
        lat, lon, radius = circle
        data = GeofenceData(
            polygons=[Polygon(points=points, fence_type=FenceType.INCLUSION)],
            circles=[
                Circle(
                    point=Point(latitude_deg=lat, longitude_deg=lon),
                    radius=radius,
                    fence_type=FenceType.EXCLUSION,
                )
            ],
        )
        await fence.upload_geofence(data)


def test_mavsdk_geofence_upload_polygon_and_circle_downloadable_with_pymavlink(sim, autopilot):
    api_port = free_port()
    gcs_port = _start(sim, autopilot, api=f"udpout:127.0.0.1:{api_port}")
    conn = gcs_connection(gcs_port)
    polygon = [_geodetic(n, e) for n, e in ((-400, -400), (400, -400), (400, 400), (-400, 400))]
    circle = (*_geodetic(100.0, 100.0), 50.0)
    asyncio.run(asyncio.wait_for(_mavsdk_geofence(f"udpin://0.0.0.0:{api_port}", polygon, circle), 60))
    items = download_items(conn, FENCE)
    vertices = [m for m in items if m.command == mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION]
    assert [(round(m.x * 1e-7, 6), round(m.y * 1e-7, 6)) for m in vertices] == [
        (round(lat, 6), round(lon, 6)) for lat, lon in polygon
    ]
    assert all(m.param1 == 4 for m in vertices)
    circles = [m for m in items if m.command == mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION]
    assert len(circles) == 1 and math.isclose(circles[0].param1, 50.0)
    assert len(items) == 5
    # a fence is now present (not yet enabled): SYS_STATUS says so
    status = wait_msg(conn, "SYS_STATUS", 5)
    assert status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_GEOFENCE
    assert not status.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE
    # the mission list is another list
    assert download_items(conn, 0) == []


# -- MAVProxy ----------------------------------------------------------------------------------------


def test_mavproxy_fence_load_and_rally_load(sim, autopilot, tmp_path):
    watch_port, gcs_port = free_port(), free_port()
    watch = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{watch_port}", source_system=254, dialect="ardupilotmega"
    )
    _start(sim, autopilot, api=f"udpout:127.0.0.1:{watch_port}", gcs_port=gcs_port)
    assert watch.wait_heartbeat(timeout=15) is not None
    # MAVProxy's fence file: the return point, the vertices, the first vertex again to close it
    corners = [(-300, -300), (300, -300), (300, 300), (-300, 300)]
    points = [_geodetic(0, 0)] + [_geodetic(n, e) for n, e in corners] + [_geodetic(*corners[0])]
    fence_file = tmp_path / "field.fence"
    fence_file.write_text("".join(f"{lat:.7f} {lon:.7f}\n" for lat, lon in points))
    rally_points = [(_geodetic(200, 0), 80.0), (_geodetic(-200, 100), 90.0)]
    rally_file = _rally_wpl(tmp_path / "field.rally", rally_points)
    mavproxy = MavProxy(gcs_port, tmp_path)
    try:
        time.sleep(4)
        mavproxy.say(f"fence load {fence_file}")
        assert mavproxy.wait_for("Loaded 5 fence items", 20), mavproxy.text[-3000:]
        deadline = time.monotonic() + 30
        fence = []
        while time.monotonic() < deadline and len(fence) != 5:
            time.sleep(1)
            fence = download_items(watch, FENCE)
        assert [m.command for m in fence] == [5000] + [5001] * 4
        assert [(round(m.x * 1e-7, 6), round(m.y * 1e-7, 6)) for m in fence[1:]] == [
            (round(lat, 6), round(lon, 6)) for lat, lon in points[1:-1]
        ]
        mavproxy.say(f"rally load {rally_file}")
        assert mavproxy.wait_for("Loaded 2 rally", 20), mavproxy.text[-3000:]
        deadline = time.monotonic() + 30
        rally = []
        while time.monotonic() < deadline and len(rally) != 2:
            time.sleep(1)
            rally = download_items(watch, RALLY)
        assert [(m.command, m.z) for m in rally] == [(5100, 80.0), (5100, 90.0)]
        # the fence is present; MAVProxy reads SYS_STATUS and enables it with FENCE_ENABLE
        mavproxy.say("fence enable")
        got = wait_msg(
            watch, "SYS_STATUS", 20, lambda m: m.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE
        )
        assert got is not None, mavproxy.text[-3000:]
        assert mavproxy.wait_for("fence enabled", 10), mavproxy.text[-3000:]
    finally:
        mavproxy.stop()


# -- a breach ----------------------------------------------------------------------------------------


def _reposition(conn, north: float, east: float) -> None:
    lat, lon = _geodetic(north, east)
    conn.mav.command_int_send(
        1, 1, 6, mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 60, math.nan, int(lat * 1e7), int(lon * 1e7), 100.0
    )
    ack = wait_msg(conn, "COMMAND_ACK", 5, lambda a: a.command == mav.MAV_CMD_DO_REPOSITION)
    assert ack is not None and ack.result == 0


def _ne(pos, home) -> tuple[float, float]:
    n, e, _ = pymap3d.geodetic2ned(
        pos.lat * 1e-7, pos.lon * 1e-7, 0, home.latitude * 1e-7, home.longitude * 1e-7, 0
    )
    return n, e


def test_guided_target_outside_the_fence_ends_in_rtl_to_the_rally_point(sim, autopilot):
    from mavwire.mission import MissionItem

    port = _start(sim, autopilot, "--set", "FS_GCS_ENABL=0")
    conn = gcs_connection(port)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
    home = wait_msg(conn, "HOME_POSITION", 10)
    assert home is not None
    h = LocalFrame(home.latitude * 1e-7, home.longitude * 1e-7, home.altitude * 1e-3)

    def at(seq, command, north, east, p1=0.0, z=0.0, frame=mav.MAV_FRAME_GLOBAL):
        lat, lon, _ = h.to_geodetic(north, east, 0.0)
        return MissionItem(seq, frame, command, 0, 0, p1, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), z)

    square = [(-500, -500), (500, -500), (500, 500), (-500, 500)]
    fence = [at(i, 5001, n, e, p1=4) for i, (n, e) in enumerate(square)]
    assert upload_items(conn, fence, FENCE) == mav.MAV_MISSION_ACCEPTED
    rally = [at(0, 5100, -250.0, 0.0, z=90.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT)]
    assert upload_items(conn, rally, RALLY) == mav.MAV_MISSION_ACCEPTED
    conn.mav.param_set_send(1, 1, b"FENCE_ENABLE", 1, mav.MAV_PARAM_TYPE_INT8)
    assert wait_msg(conn, "PARAM_VALUE", 5, lambda p: p.param_id == "FENCE_ENABLE" and p.param_value == 1)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "HEARTBEAT", 10, lambda m: m.base_mode & 128) is not None
    # inside the fence: GUIDED to 300 m north, circled there; nothing breached
    _reposition(conn, 300.0, 0.0)
    assert wait_msg(conn, "HEARTBEAT", 5, lambda m: m.custom_mode == 15) is not None
    reached = wait_msg(conn, "GLOBAL_POSITION_INT", 60, lambda p: _ne(p, home)[0] > 250.0)
    assert reached is not None
    t_inside = reached.time_boot_ms
    far = wait_msg(conn, "GLOBAL_POSITION_INT", 60, lambda p: p.time_boot_ms > t_inside + 60_000)
    assert far is not None
    status = wait_msg(conn, "FENCE_STATUS", 5)
    assert status is not None and (status.breach_status, status.breach_count) == (0, 0)
    heartbeat = wait_msg(conn, "HEARTBEAT", 5)
    assert heartbeat.custom_mode == 15  # still GUIDED
    # outside: GUIDED to 1.5 km north; the breach at 500 m ends in RTL to the rally point
    _reposition(conn, 1500.0, 0.0)
    breach = wait_msg(conn, "STATUSTEXT", 120, lambda m: "fence breached" in m.text)
    assert breach is not None and breach.severity == mav.MAV_SEVERITY_CRITICAL
    # until back inside: RTL, FENCE_STATUS breached, SYS_STATUS's geofence unhealthy
    modes, statuses, healthy, cleared = set(), [], [], False
    deadline = time.monotonic() + 120
    while not cleared and time.monotonic() < deadline:
        m = conn.recv_match(
            type=["HEARTBEAT", "FENCE_STATUS", "SYS_STATUS", "STATUSTEXT"], blocking=True, timeout=1
        )
        if m is None:
            continue
        kind = m.get_type()
        if kind == "HEARTBEAT":
            modes.add(m.custom_mode)
        elif kind == "FENCE_STATUS":
            statuses.append(m)
        elif kind == "SYS_STATUS":
            healthy.append(bool(m.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE))
        else:
            cleared = m.text == "fence breach cleared"
    assert cleared, "never back inside the fence"
    assert modes == {11}  # RTL throughout
    assert statuses and all(
        (m.breach_status, m.breach_count, m.breach_type) == (1, 1, mav.FENCE_BREACH_BOUNDARY)
        for m in statuses
    )
    assert statuses[0].breach_time > t_inside
    assert healthy and not any(healthy)
    seen = []

    def at_rally(p) -> bool:
        seen.append((p.time_boot_ms, *_ne(p, home)))
        return math.hypot(seen[-1][1] + 250.0, seen[-1][2]) < 120.0

    near = wait_msg(conn, "GLOBAL_POSITION_INT", 120, at_rally)
    assert near is not None, f"RTL never reached the rally point; last positions {seen[-3:]}"
    assert abs(near.relative_alt * 1e-3 - 90.0) < 30.0


# -- cropwing plan --fence, cropwing fence -----------------------------------------------------------


def _cropwing(*argv: str):
    import subprocess

    from tests.autopilot.ap_helpers import CROPWING

    return subprocess.run([*CROPWING, *argv], capture_output=True, text=True, timeout=120)


def test_cropwing_plan_fence_then_fence_upload_download_clear(sim, autopilot, tmp_path):
    import json

    from gcs.fence_files import read_fence

    planned = _cropwing("plan", "--fence", "--out", str(tmp_path), "--json")
    assert planned.returncode == 0, planned.stderr
    fence_path = tmp_path / "olcenengo.fence"
    assert str(fence_path) in json.loads(planned.stdout)["files"]
    written = read_fence(fence_path.read_text())
    port = _start(sim, autopilot)
    url = f"udpin:127.0.0.1:{port}"
    up = _cropwing("fence", "upload", str(fence_path), "--enable", "--connect", url, "--json")
    assert up.returncode == 0, up.stderr
    assert json.loads(up.stdout) == {"uploaded": len(written), "mission_type": 1, "enabled": True}
    out = tmp_path / "back.fence"
    down = _cropwing("fence", "download", str(out), "--connect", url, "--json")
    assert down.returncode == 0, down.stderr
    back = read_fence(out.read_text())
    assert [(i.command, i.x, i.y, i.param1) for i in back] == [
        (i.command, i.x, i.y, i.param1) for i in written
    ]
    cleared = _cropwing("fence", "clear", "--connect", url, "--json")
    assert cleared.returncode == 0, cleared.stderr
    empty = _cropwing("fence", "download", "--connect", url, "--json")
    assert empty.returncode == 0 and json.loads(empty.stdout)["downloaded"] == 0
    # a self-intersecting fence is refused by the vehicle (exit 1, the reason printed)
    bowtie = tmp_path / "bowtie.fence"
    corners = [_geodetic(0, 0), _geodetic(100, 100), _geodetic(100, 0), _geodetic(0, 100)]
    bowtie.write_text(
        "".join(f"{lat:.7f} {lon:.7f}\n" for lat, lon in [_geodetic(0, 0), *corners, corners[0]])
    )
    refused = _cropwing("fence", "upload", str(bowtie), "--connect", url)
    assert refused.returncode == 1 and "rejected the mission: INVALID" in refused.stderr, refused.stderr


async def _mavsdk_import_plan_geofence(url: str, plan_path) -> list:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        mission = MissionRawAsync(system)
        imported = await mission.import_qgroundcontrol_mission(str(plan_path))
        await mission.upload_geofence(imported.geofence_items)
        return imported.geofence_items


def test_mavsdk_uploads_the_geofence_of_a_cropwing_plan(sim, autopilot, tmp_path):
    from gcs.fence_files import read_fence

    planned = _cropwing("plan", "--fence", "--out", str(tmp_path))
    assert planned.returncode == 0, planned.stderr
    api_port = free_port()
    gcs_port = _start(sim, autopilot, api=f"udpout:127.0.0.1:{api_port}")
    conn = gcs_connection(gcs_port)
    url = f"udpin://0.0.0.0:{api_port}"
    imported = asyncio.run(
        asyncio.wait_for(_mavsdk_import_plan_geofence(url, tmp_path / "olcenengo.plan"), 60)
    )
    assert imported, "MAVSDK found no geoFence in the .plan"
    stored = download_items(conn, FENCE)
    # the .plan's polygon is the .fence file's (both written by `cropwing plan --fence`)
    written = [i for i in read_fence((tmp_path / "olcenengo.fence").read_text()) if i.command == 5001]
    assert [(m.command, m.param1) for m in stored] == [(5001, len(written))] * len(written)
    # the .plan holds degrees to 1e-7 and MAVSDK converts them back: a unit of the last digit apart at most
    assert max(max(abs(m.x - i.x), abs(m.y - i.y)) for m, i in zip(stored, written, strict=True)) <= 1


def test_mavproxy_legacy_rally_file_refused_with_the_reason_and_rally_list_and_save_of_the_stored_points(
    sim, autopilot, tmp_path
):
    """MAVProxy 1.8.75 sends a legacy RALLY file as MISSION_ITEM_INT of mission type RALLY, frame
    relative, the altitude x1000: refused as ArduPilot refuses it (INVALID_PARAM7), the stored points
    kept; its `rally list` downloads them and `rally save` writes them back, altitudes in metres."""
    gcs_port = free_port()
    _start(sim, autopilot, gcs_port=gcs_port)
    stored = [(_geodetic(200, 0), 80.0), (_geodetic(-200, 100), 90.0)]
    wpl = _rally_wpl(tmp_path / "field.rally", stored)
    legacy = tmp_path / "old.rally"
    legacy.write_text("".join(f"RALLY {lat:.7f} {lon:.7f} 70 40 0 0\n" for (lat, lon), _ in stored))
    saved = tmp_path / "saved.rally"
    mavproxy = MavProxy(gcs_port, tmp_path)
    try:
        assert mavproxy.wait_for("online system 1", 20), mavproxy.text[-3000:]
        mavproxy.say(f"rally load {wpl}")
        assert mavproxy.wait_for("rally accepted: 2 items", 20), mavproxy.text[-3000:]
        mavproxy.say(f"rally load {legacy}")
        assert mavproxy.wait_for("INVALID_PARAM7", 20), mavproxy.text[-3000:]
        assert "altitude 70000 m is not a rally altitude" in mavproxy.text.replace("\n", "")
        mavproxy.say("rally list")
        assert mavproxy.wait_for("Requesting 2 rally items", 20), mavproxy.text[-3000:]
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not saved.exists():
            time.sleep(2)
            mavproxy.say(f"rally save {saved}")
            mavproxy.wait_for("Saved 2 rally items", 3)
        assert saved.exists(), mavproxy.text[-3000:]
    finally:
        mavproxy.stop()
    rows = [line.split("\t") for line in saved.read_text().splitlines()[1:]]
    assert [(int(r[3]), round(float(r[8]), 6), round(float(r[9]), 6), float(r[10])) for r in rows] == [
        (5100, round(lat, 6), round(lon, 6), alt) for (lat, lon), alt in stored
    ]
