"""Acceptance: the default survey flown in lockstep at max speed on real `cropwing sim` + `cropwing
autopilot` processes, driven by MAVSDK-Python, pymavlink and MAVProxy."""

from __future__ import annotations

import asyncio
import math
import time

import numpy as np
import pytest
from pymavlink import mavutil

from tests.autopilot.ap_helpers import (
    CROPWING,
    Proc,
    collect,
    default_survey,
    free_port,
    gcs_connection,
    lane_cte,
    lane_legs,
    read_truth,
    wait_msg,
)
from tests.autopilot.mavproxy_console import MavProxy

pytestmark = pytest.mark.slow

SURFACE_LIMIT = math.radians(25.0) + 1e-6


def start_pair(sim, autopilot, tmp_path, api=None, gcs_port=None, extra=()):
    truth = tmp_path / "truth.csv"
    sim_proc, sim_port = sim("--disturbance", "paper", "--spread", "0.1", "--seed", "1", "--log", str(truth))
    ap_proc, port = autopilot(
        "--seed", "1", *extra, sim=f"tcp:127.0.0.1:{sim_port}", api=api or "none", gcs_port=gcs_port
    )
    return sim_proc, ap_proc, port, truth


async def _mavsdk_flight(url: str, items, home):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.mission import MissionItem, MissionPlan

    plan_items, speed = [], float("nan")
    for it in items:
        if it.command == 178:
            speed = it.param2
        elif it.command == 16:
            plan_items.append([it.x * 1e-7, it.y * 1e-7, it.z, it.param2, None])
        elif it.command == 206 and plan_items:
            plan_items[-1][4] = it.param1
    # ArduPilot's seq 0 is home and never flown, and MAVSDK's Mission plugin puts its first item
    # there: an ArduPilot user starts the plan with a placeholder at home (MAVSDK issues #2023, #1893)
    placeholder = MissionItem(
        latitude_deg=home[0],
        longitude_deg=home[1],
        relative_altitude_m=100.0,
        speed_m_s=speed,
        is_fly_through=True,
        acceptance_radius_m=10.0,
    )
    mission_items = [placeholder]
    for lat, lon, alt, radius, cam in plan_items:
        kwargs = {}
        if cam is not None:
            kwargs = dict(
                camera_action=MissionItem.CameraAction.START_PHOTO_DISTANCE
                if cam > 0
                else MissionItem.CameraAction.STOP_PHOTO_DISTANCE,
                camera_photo_distance_m=cam,
            )
        mission_items.append(
            MissionItem(
                latitude_deg=lat,
                longitude_deg=lon,
                relative_altitude_m=alt,
                speed_m_s=speed,
                is_fly_through=True,
                acceptance_radius_m=radius,
                **kwargs,
            )
        )
    plan = MissionPlan(mission_items)
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        telemetry, mission, action = TelemetryAsync(system), MissionAsync(system), ActionAsync(system)

        async def healthy():
            async for health in telemetry.subscribe_health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    return

        await asyncio.wait_for(healthy(), 30)
        await mission.upload_mission(plan)
        await action.arm()
        await mission.start_mission()
        seen = []

        async def follow():
            async for progress in mission.subscribe_mission_progress():
                seen.append((progress.current, progress.total))
                if progress.total and progress.current == progress.total:
                    return

        await asyncio.wait_for(follow(), 120)
        finished = await mission.is_mission_finished()
        downloaded = await mission.download_mission()
        await action.return_to_launch()
        return plan, downloaded, seen, finished


@pytest.fixture(scope="module")
def mavsdk_flight(tmp_path_factory):
    """The default survey flown once by MAVSDK (udpin on a free port), shared by the tests below."""

    import gcs.planning as planning

    tmp = tmp_path_factory.mktemp("mavsdk")
    truth = tmp / "truth.csv"
    api_port = free_port()
    items = default_survey()
    sim_args = [
        "sim",
        "--listen",
        "tcp:127.0.0.1:0",
        "--speed",
        "max",
        "--disturbance",
        "paper",
        "--spread",
        "0.1",
        "--seed",
        "1",
        "--log",
        str(truth),
    ]
    sim_proc = Proc(CROPWING + sim_args, r"127\.0\.0\.1:(\d+)")
    ap_proc = None
    try:
        ap_args = [
            "autopilot",
            "--sim",
            f"tcp:127.0.0.1:{sim_proc.match.group(1)}",
            "--gcs",
            "none",
            "--api",
            f"udpout:127.0.0.1:{api_port}",
            "--state-dir",
            str(tmp),
            "--seed",
            "1",
            "--tlog",
            str(tmp / "flight.tlog"),
            "--tlog-plant",
            str(tmp / "plant.tlog"),
        ]
        ap_proc = Proc(CROPWING + ap_args, r"ready")
        home = planning.plan_survey(planning.default_scenario()).home
        result = asyncio.run(_mavsdk_flight(f"udpin://0.0.0.0:{api_port}", items, home))
    finally:
        if ap_proc is not None:
            ap_proc.stop()
        sim_proc.stop()
    yield dict(
        zip(("plan", "downloaded", "seen", "finished"), result, strict=True),
        items=items,
        truth=truth,
        home=home,
        tlog=tmp / "flight.tlog",
        plant_tlog=tmp / "plant.tlog",
    )


def test_mavsdk_mission_to_the_end_and_download_equal(mavsdk_flight):
    plan, downloaded, seen = mavsdk_flight["plan"], mavsdk_flight["downloaded"], mavsdk_flight["seen"]
    assert mavsdk_flight["finished"]
    total = len(plan.mission_items)
    assert seen[-1] == (total, total) and len({c for c, _ in seen}) > total // 2
    assert len(downloaded.mission_items) == total
    for up, down in zip(plan.mission_items, downloaded.mission_items, strict=True):
        assert abs(up.latitude_deg - down.latitude_deg) < 1e-7
        assert abs(up.longitude_deg - down.longitude_deg) < 1e-7
        assert up.relative_altitude_m == pytest.approx(down.relative_altitude_m)
        assert up.acceptance_radius_m == pytest.approx(down.acceptance_radius_m)
        assert up.camera_action == down.camera_action


def test_every_lane_flown_surfaces_within_limits(mavsdk_flight):
    data = read_truth(mavsdk_flight["truth"])
    assert np.abs(data["elevon_right_rad"]).max() <= SURFACE_LIMIT
    assert np.abs(data["elevon_left_rad"]).max() <= SURFACE_LIMIT
    assert not data["crashed"].any()
    _, counts = lane_cte(mavsdk_flight["truth"], mavsdk_flight["items"], mavsdk_flight["home"], window_m=30.0)
    # a 200 m lane is ~296 board ticks at 13.5 m/s: at least half of each within 30 m of its line
    assert all(c > 148 for c in counts.values()), f"a lane was not flown: {counts}"


def test_lane_cross_track_goal(mavsdk_flight):
    errors, counts = lane_cte(mavsdk_flight["truth"], mavsdk_flight["items"], mavsdk_flight["home"])
    err = np.array(errors)
    rms, worst = float(np.sqrt(np.mean(err**2))), float(np.abs(err).max())
    print(f"lane CTE RMS {rms:.2f} m, max {worst:.2f} m, samples per lane {counts}")
    assert all(c > 250 for c in counts.values()), f"a lane left the 15 m window: {counts}"
    assert rms <= 1.0 and worst <= 3.0, f"lane CTE RMS {rms:.2f} m, max {worst:.2f} m"


def test_pymavlink_flies_default_survey_then_rtl(sim, autopilot, tmp_path):
    from pymavlink.dialects.v20 import ardupilotmega as mav

    import gcs.planning as planning
    from gcs.planning.formats import for_autopilot

    home = planning.plan_survey(planning.default_scenario()).home
    items = for_autopilot(default_survey(), home, mav.MAV_AUTOPILOT_ARDUPILOTMEGA)  # seq 0: home
    sim_proc, ap_proc, port, truth = start_pair(sim, autopilot, tmp_path, extra=("--controller", "trmpc"))
    conn = gcs_connection(port)
    conn.mav.mission_count_send(1, 1, len(items), 0)
    while True:
        m = wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_ACK"], 5)
        assert m is not None
        if m.get_type() == "MISSION_ACK":
            assert m.type == 0
            break
        conn.mav.send(items[m.seq].to_message(1, 1))
    reached, shots, last = set(), 0, None

    def note_reached(m):
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.add(m.seq)
        return m.get_type() == "HEARTBEAT"

    conn.set_mode("AUTO")
    assert (
        wait_msg(
            conn, ["HEARTBEAT", "MISSION_ITEM_REACHED"], 5, lambda m: note_reached(m) and m.custom_mode == 10
        )
        is not None
    )
    conn.arducopter_arm()
    assert (
        wait_msg(
            conn, ["HEARTBEAT", "MISSION_ITEM_REACHED"], 5, lambda m: note_reached(m) and m.base_mode & 128
        )
        is not None
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        m = conn.recv_match(
            type=["MISSION_ITEM_REACHED", "MISSION_CURRENT", "CAMERA_TRIGGER"], blocking=True, timeout=1
        )
        if m is None:
            continue
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.add(m.seq)
        elif m.get_type() == "CAMERA_TRIGGER":
            shots += 1
        else:
            last = m
            if m.mission_state == 5:
                break
    assert last is not None and last.mission_state == 5 and last.seq == len(items) - 1
    done = wait_msg(conn, "GLOBAL_POSITION_INT", 5)  # its time_boot_ms is HIL time: the mission's end
    assert done is not None
    assert reached == set(range(1, len(items)))  # every item but home
    assert shots >= 8 * 8  # 8 lanes, every 20 m over 200 m
    # after the mission it loiters; RTL from mavutil returns home
    conn.set_mode_rtl()
    ack = wait_msg(conn, "COMMAND_ACK", 5, lambda a: a.command == 20)
    assert ack is not None and ack.result == 0
    assert wait_msg(conn, "HEARTBEAT", 5, lambda h: h.custom_mode == 11) is not None
    home = wait_msg(conn, "HOME_POSITION", 10)
    assert home is not None
    close = None
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        pos = wait_msg(conn, "GLOBAL_POSITION_INT", 2)
        if pos is None:
            continue
        import pymap3d

        n, e, _ = pymap3d.geodetic2ned(
            pos.lat * 1e-7, pos.lon * 1e-7, 0, home.latitude * 1e-7, home.longitude * 1e-7, 0
        )
        if math.hypot(n, e) < 100 and abs(pos.relative_alt * 1e-3 - 100) < 10:
            close = (n, e)
            break
    assert close is not None, "RTL never came back within 100 m of home"
    # GUIDED by DO_REPOSITION (COMMAND_INT, frame 6)
    target = lane_legs(items)[0][0]
    conn.mav.command_int_send(
        1,
        1,
        6,
        mav.MAV_CMD_DO_REPOSITION,
        0,
        0,
        -1,
        1,
        60,
        math.nan,
        int(target[0] * 1e7),
        int(target[1] * 1e7),
        100.0,
    )
    ack = wait_msg(conn, "COMMAND_ACK", 5, lambda a: a.command == mav.MAV_CMD_DO_REPOSITION)
    assert ack is not None and ack.result == 0
    assert wait_msg(conn, "HEARTBEAT", 5, lambda h: h.custom_mode == 15) is not None
    ap_proc.stop()
    sim_proc.stop()
    import gcs.planning as planning

    errors, counts = lane_cte(
        truth,
        items,
        planning.plan_survey(planning.default_scenario()).home,
        until_s=done.time_boot_ms / 1000.0,
    )
    err = np.array(errors)
    assert all(c > 250 for c in counts.values()), counts
    assert np.sqrt(np.mean(err**2)) <= 1.0 and np.abs(err).max() <= 3.0


def test_mavproxy_wp_load_mode_auto_arm(sim, autopilot, tmp_path):
    import gcs.planning as planning

    plan = planning.plan_survey(planning.default_scenario())
    wp = tmp_path / "survey.waypoints"
    home = plan.home
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{home[0]:.7f}\t{home[1]:.7f}\t{home[2]:.1f}\t1"]
    for i, it in enumerate(plan.items, 1):
        lines.append(
            "\t".join(
                str(v)
                for v in (
                    i,
                    0,
                    it.frame,
                    it.command,
                    it.param1,
                    it.param2,
                    it.param3,
                    it.param4,
                    f"{it.x * 1e-7:.7f}",
                    f"{it.y * 1e-7:.7f}",
                    it.z,
                    it.autocontinue,
                )
            )
        )
    wp.write_text("\n".join(lines) + "\n")
    gcs_port, watch_port = free_port(), free_port()
    watch = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{watch_port}", source_system=254, dialect="ardupilotmega"
    )
    sim_proc, ap_proc, _, _ = start_pair(
        sim, autopilot, tmp_path, api=f"udpout:127.0.0.1:{watch_port}", gcs_port=gcs_port
    )
    assert watch.wait_heartbeat(timeout=10) is not None
    mavproxy = MavProxy(gcs_port, tmp_path)
    try:
        time.sleep(4)
        mavproxy.say(f"wp load {wp}")
        # the watcher sees the new mission by MISSION_CURRENT's total
        total = len(plan.items) + 1
        got = wait_msg(watch, "MISSION_CURRENT", 30, lambda m: m.total == total)
        assert got is not None, "mission never loaded"
        mavproxy.say("mode AUTO")
        assert wait_msg(watch, "HEARTBEAT", 10, lambda h: h.custom_mode == 10) is not None
        mavproxy.say("arm throttle")
        assert wait_msg(watch, "HEARTBEAT", 10, lambda h: h.base_mode & 128) is not None
        seqs = {m.seq for m in collect(watch, ["MISSION_CURRENT"], 3.0)}
        assert max(seqs) >= 10, f"MISSION_CURRENT did not advance: {sorted(seqs)}"
        assert mavproxy.wait_for("TYPE_MISSION: ACCEPTED", 5) or "Loaded" in mavproxy.text, mavproxy.text[
            -3000:
        ]
    finally:
        mavproxy.stop()
    ap_proc.stop()
    sim_proc.stop()


def test_tlog_records_full_rate_telemetry_and_camera_shots(mavsdk_flight):
    log = mavutil.mavlink_connection(str(mavsdk_flight["tlog"]), dialect="ardupilotmega")
    kinds: dict[str, list] = {}
    stamps = []
    while (m := log.recv_match()) is not None:
        kinds.setdefault(m.get_type(), []).append(m)
        stamps.append(m._timestamp)
    assert np.all(np.diff(stamps) >= 0), "tlog timestamps must not go back"
    nav = kinds["NAV_CONTROLLER_OUTPUT"]
    pos = kinds["GLOBAL_POSITION_INT"]
    sim_span = (pos[-1].time_boot_ms - pos[0].time_boot_ms) / 1e3
    # streamed on HIL time at 10 Hz (no wall-clock cap on the recording), whatever the run's speed
    assert len(nav) >= 8 * sim_span
    assert stamps[-1] - stamps[0] == pytest.approx(sim_span, rel=0.05)
    triggers, feedback = kinds["CAMERA_TRIGGER"], kinds["CAMERA_FEEDBACK"]
    assert len(triggers) == len(feedback) >= 64
    home = mavsdk_flight["home"]
    for f in feedback:
        assert abs(f.lat * 1e-7 - home[0]) < 0.01 and abs(f.lng * 1e-7 - home[1]) < 0.01
        assert abs(f.alt_rel - 100.0) < 15.0 and abs(f.roll) < 45.0
    assert {"SERVO_OUTPUT_RAW", "VFR_HUD", "ATTITUDE", "MISSION_ITEM_REACHED", "COMMAND_ACK"} <= set(kinds)


def test_plant_tlog_one_lockstep_answer_per_tick(mavsdk_flight):
    log = mavutil.mavlink_connection(str(mavsdk_flight["plant_tlog"]), dialect="ardupilotmega")
    sensors, answers = [], []
    while (m := log.recv_match(type=["HIL_SENSOR", "HIL_ACTUATOR_CONTROLS"])) is not None:
        (sensors if m.get_type() == "HIL_SENSOR" else answers).append(m)
    assert len(answers) > 1000
    assert all(a.flags & 1 and a.mode & 128 for a in answers)
    answered = [a.time_usec for a in answers]
    assert answered == sorted(set(answered))  # exactly one answer per tick, in order
    assert set(answered) <= {s.time_usec for s in sensors}
    assert np.all(np.diff(answered) == 50000)  # the board period, exactly
    assert max(max(abs(a.controls[0]), abs(a.controls[1])) for a in answers) <= 1.0
