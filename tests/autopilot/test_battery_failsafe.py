"""The battery monitor (autopilot/battery.py) and its failsafes: the levels as ArduPilot decides them
(voltage held below for BATT_LOW_TIMER, remaining mAh of BATT_CAPACITY), and, on real `cropwing sim
--battery-mah` + `cropwing autopilot` processes with a pymavlink ground station, a long mission on a
short battery: ArduPilot's low-battery text, RTL, a landing at home, disarmed. MAVSDK's
``telemetry.battery`` reads the power module's figures; a critical battery far from home lands where
it is (in-process SIL)."""

from __future__ import annotations

import asyncio
import math
import time

import pytest

from autopilot.battery import BatteryMonitor, Level, PowerReading, reading_from_fields
from autopilot.geo import LocalFrame
from autopilot.params import Params
from mavwire.dialect import mav
from tests.autopilot.ap_helpers import free_port, gcs_connection, home_option, wait_msg

HOME = (45.0, 8.0, 200.0)  # lat, lon deg, AMSL m: the sim's home
RTL_MODE = 11


def _reading(volts: float, used_mah: float = 0.0) -> PowerReading:
    return PowerReading(volts, 5.0, used_mah, None, None)


def test_voltage_must_stay_low_for_the_timer_so_a_sag_spike_does_not_trip_it():
    params = Params()
    params.set("BATT_LOW_MAH", 0)
    params.set("BATT_CRT_MAH", 0)
    monitor = BatteryMonitor()
    low = params["BATT_LOW_VOLT"]
    # a 5 s climb sags below the threshold, then the voltage recovers: nothing
    for t in range(5):
        assert monitor.update(_reading(low - 0.3), float(t), params) is None
    assert monitor.update(_reading(low + 0.2), 5.0, params) is None
    # below again: only after BATT_LOW_TIMER (10 s) without a break
    events = [(t, monitor.update(_reading(low - 0.1), float(t), params)) for t in range(6, 30)]
    fired = [(t, level) for t, level in events if level is not None]
    assert fired == [(6 + int(params["BATT_LOW_TIMER"]), Level.LOW)]
    assert monitor.level is Level.LOW
    # the level stays when the voltage recovers (low throttle), and rises to critical
    assert monitor.update(_reading(low + 1.0), 30.0, params) is None and monitor.level is Level.LOW
    crt = params["BATT_CRT_VOLT"]
    assert monitor.update(_reading(crt - 0.1), 31.0, params) is None
    assert monitor.update(_reading(crt - 0.1), 41.0, params) is Level.CRITICAL
    assert monitor.update(_reading(crt - 0.5), 60.0, params) is None  # once per level


def test_remaining_charge_thresholds_of_the_capacity():
    params = Params()
    for name, value in (("BATT_CAPACITY", 1000), ("BATT_LOW_MAH", 300), ("BATT_CRT_MAH", 100)):
        params.set(name, value)
    monitor = BatteryMonitor()
    assert monitor.remaining(params) is None  # no reading yet
    assert monitor.update(_reading(16.0, 600.0), 0.0, params) is None
    assert monitor.remaining(params) == pytest.approx(0.4)
    assert monitor.update(_reading(16.0, 701.0), 1.0, params) is Level.LOW
    assert monitor.text(Level.LOW) == "Battery 1 is low 16.00V used 701 mAh"
    # straight to critical from nothing when the charge is that low already
    other = BatteryMonitor()
    assert other.update(_reading(16.0, 950.0), 0.0, params) is Level.CRITICAL
    # BATT_CAPACITY 0: the mAh checks are off and the remaining share is the power module's
    params.set("BATT_CAPACITY", 0)
    third = BatteryMonitor()
    assert third.update(PowerReading(16.0, 5.0, 5000.0, 10.0, 0.37), 0.0, params) is None
    assert third.remaining(params) == pytest.approx(0.37)


def test_battery_status_fields_decode_the_whole_pack_in_cell_zero():
    msg = mav.MAVLink_battery_status_message(
        0, 1, 1, 0x7FFF, [16500] + [0xFFFF] * 9, 512, 1234, 2000, 71, 0, 0
    )
    enc = mav.MAVLink(None, srcSystem=1, srcComponent=51)
    payload = msg.pack(enc)[10:-2]
    fields = type(msg).unpacker.unpack(payload + bytes(type(msg).unpacker.size - len(payload)))
    r = reading_from_fields(fields)
    assert (r.voltage_v, r.current_a, r.consumed_mah) == (16.5, 5.12, 1234.0)
    assert r.consumed_wh == pytest.approx(2000 / 36) and r.remaining == pytest.approx(0.71)


# -- real processes ----------------------------------------------------------------------------------
def _ne(pos, home: LocalFrame) -> tuple[float, float]:
    n, e, _ = home.to_ned(pos.lat * 1e-7, pos.lon * 1e-7, home.alt_m)
    return n, e


def _upload(conn, items) -> int:
    conn.mav.mission_count_send(1, 1, len(items), 0)
    while (m := wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 10)) is not None:
        if m.get_type() == "MISSION_ACK":
            return m.type
        conn.mav.send(items[m.seq].to_message(1, 1, 0))
    raise AssertionError("upload stalled")


def _long_mission(home: LocalFrame):
    """Home at seq 0, then laps of a 1.5 km square at 100 m: far longer than the battery lasts."""
    from mavwire.mission import MissionItem

    def wp(seq, north, east):
        lat, lon, _ = home.to_geodetic(north, east, 0.0)
        frame = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        return MissionItem(seq, frame, 16, 0, 1, 0, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), 100.0)

    corners = [(1500.0, 0.0), (1500.0, 1500.0), (0.0, 1500.0), (0.0, 0.0)] * 3
    return [wp(0, 0.0, 0.0)] + [wp(i + 1, n, e) for i, (n, e) in enumerate(corners)]


def test_low_battery_on_a_long_mission_ends_in_rtl_and_a_landing_at_home(sim, autopilot):
    sim_proc, sim_port = sim(*home_option(HOME), "--seed", "1", "--battery-mah", "300")
    _, port = autopilot(
        *("--set", "FS_GCS_ENABL=0", "--set", "BATT_CAPACITY=300", "--set", "BATT_LOW_MAH=200"),
        *("--set", "BATT_CRT_MAH=0", "--set", "RTL_ALT=40"),
        sim=f"tcp:127.0.0.1:{sim_port}",
    )
    conn = gcs_connection(port)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
    got = wait_msg(conn, "HOME_POSITION", 10)
    assert got is not None
    home = LocalFrame(got.latitude * 1e-7, got.longitude * 1e-7, got.altitude * 1e-3)
    assert _upload(conn, _long_mission(home)) == mav.MAV_MISSION_ACCEPTED
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, 10, 0, 0, 0, 0, 0)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    texts, modes, statuses, positions, armed_seen = [], [], [], [], False
    disarmed_at = None
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        m = conn.recv_match(
            type=["STATUSTEXT", "HEARTBEAT", "BATTERY_STATUS", "SYS_STATUS", "GLOBAL_POSITION_INT"],
            blocking=True,
            timeout=1,
        )
        if m is None or m.get_srcSystem() != 1:
            continue
        kind = m.get_type()
        if kind == "STATUSTEXT":
            texts.append((m.severity, m.text))
        elif kind == "HEARTBEAT" and m.get_srcComponent() == 1:
            armed = bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            armed_seen |= armed
            if not modes or modes[-1] != (m.custom_mode, armed):
                modes.append((m.custom_mode, armed))
            if armed_seen and not armed and disarmed_at is None:
                disarmed_at = time.monotonic()
        elif kind in ("BATTERY_STATUS", "SYS_STATUS"):
            statuses.append(m)
        else:
            positions.append(m)
        if disarmed_at is not None and time.monotonic() - disarmed_at > 1.0:
            break
    words = [t for _, t in texts]
    low = [(s, t) for s, t in texts if t.startswith("Battery 1 is low")]
    assert len(low) == 1, words  # once
    severity, text = low[0]
    assert severity == mav.MAV_SEVERITY_WARNING
    volts, used = text.split()[-4], int(text.split()[-2])
    assert volts.endswith("V") and 13.0 < float(volts[:-1]) < 16.8 and 100 <= used <= 102, text
    after = words[words.index(text) :]
    assert "mode RTL" in after and "RTL: landing at home" in after and "landed: disarmed" in after, words
    assert not any("CRASH" in t for t in words), words
    # AUTO armed, then RTL armed until the landing's auto-disarm
    assert (10, True) in modes and modes.index((10, True)) < modes.index((RTL_MODE, True))
    assert modes[-1] == (RTL_MODE, False), modes
    last = positions[-1]
    n, e = _ne(last, home)
    assert math.hypot(n, e) < 60.0 and abs(last.relative_alt) < 2000, (n, e, last.relative_alt)
    # the reading is the plant's: the voltage falls with the charge used, the remaining share with it
    batteries = [m for m in statuses if m.get_type() == "BATTERY_STATUS"]
    first, final = batteries[0], batteries[-1]
    assert final.voltages[0] < first.voltages[0] and final.current_consumed > used
    assert final.battery_remaining == round(100 * (300 - final.current_consumed) / 300)
    assert final.charge_state == mav.MAV_BATTERY_CHARGE_STATE_LOW
    sys_status = [m for m in statuses if m.get_type() == "SYS_STATUS"][-1]
    assert abs(sys_status.voltage_battery - final.voltages[0]) < 100
    assert not sys_status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    assert "touchdown" in sim_proc.stderr and "CRASH" not in sim_proc.stderr


async def _mavsdk_battery(url: str):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        telemetry = TelemetryAsync(system)

        async def from_battery_status():  # MAVSDK also fills voltage and remaining from SYS_STATUS
            async for battery in telemetry.subscribe_battery():
                if math.isfinite(battery.current_battery_a):
                    return battery

        return await asyncio.wait_for(from_battery_status(), 20)


def test_mavsdk_telemetry_battery_reads_the_power_module(sim, autopilot):
    _, sim_port = sim("--seed", "1")
    api_port = free_port()
    autopilot(sim=f"tcp:127.0.0.1:{sim_port}", api=f"udpout:127.0.0.1:{api_port}")
    battery = asyncio.run(_mavsdk_battery(f"udpin://0.0.0.0:{api_port}"))
    # the full 4S pack at rest (the avionics' 4 W only): 16.8 V less a few mV of sag, 100 %
    assert 16.7 < battery.voltage_v < 16.8, battery.voltage_v
    assert 0.1 < battery.current_battery_a < 0.5 and battery.remaining_percent == pytest.approx(100.0)
    assert battery.capacity_consumed_ah == pytest.approx(0.0)


def test_critical_battery_far_from_home_lands_where_it_is():
    from gcs.sil import run_sil
    from sim.plant import DEFAULT_HOME

    home = LocalFrame(*DEFAULT_HOME)
    items = _long_mission(home)[1:]  # no home item: the SIL uploads as `cropwing fly` does
    # critical at 70 mAh used, about 680 m out: beyond one approach run (40 m / tan 5 deg) of home
    sets = {"BATT_CAPACITY": 300, "BATT_LOW_MAH": 0, "BATT_CRT_MAH": 230, "BATT_CRT_VOLT": 0, "RTL_ALT": 40}
    sil = run_sil(items, seed=1, controller="pid", sets=sets, battery_mah=300, max_sim_s=200.0)
    texts = [m.text for m in sil.messages if m.get_type() == "STATUSTEXT"]
    critical = [t for t in texts if t.startswith("Battery 1 is critical")]
    assert len(critical) == 1 and not any(t.startswith("Battery 1 is low") for t in texts), texts
    after = texts[texts.index(critical[0]) :]
    assert after[1:3] == ["battery failsafe: landing here", "mode LAND"], texts
    assert "landed: disarmed" in after and "mode RTL" not in after, texts
    assert sil.crash is None and len(sil.touchdowns) == 1
    down = sil.touchdowns[0]
    assert math.hypot(down.north_m, down.east_m) > 1000.0  # ahead of where it was, not at home


def _low_battery_rtl(rtl_alt: float, wind=(0.0, 0.0, 0.0), max_sim_s: float = 150.0):
    """The default mission on a 300 mAh pack, low at 30 mAh used (about 90 m from home): the
    failsafe's RTL lands at home (in-process SIL, seeded). The SIL result, its texts from the low
    battery's on, and the track (north, east m of home per board tick)."""
    from gcs import mission_source
    from gcs.sil import run_sil
    from sim.plant import DEFAULT_HOME

    source = mission_source.load(None, None, None, (0.0, 0.0, 0.0))
    sets = {"BATT_CAPACITY": 300, "BATT_LOW_MAH": 270, "BATT_CRT_MAH": 0, "RTL_ALT": rtl_alt}
    sil = run_sil(
        source.items, seed=1, controller="pid", sets=sets, battery_mah=300, wind=wind, max_sim_s=max_sim_s
    )
    texts = [m.text for m in sil.messages if m.get_type() == "STATUSTEXT"]
    low = next(t for t in texts if t.startswith("Battery 1 is low"))
    home = LocalFrame(*DEFAULT_HOME)
    track = [home.to_ned(la, lo, home.alt_m)[:2] for la, lo in zip(sil.lat, sil.lon, strict=True)]
    return sil, texts[texts.index(low) :], track


def test_low_battery_close_to_home_loiters_down_and_lands_at_home():
    """Low about 90 m from home in still air: the RTL flies to the loiter circle tangent to the final
    (the final from LAND_APPROACH_ALT 30 m at LAND_SLOPE 5 deg begins 343 m out, on the aircraft's
    side of home), loiters down from RTL_ALT to 30 m, leaves on the tangent and lands at home; the
    whole flight stays within the approach run plus two loiter radii of home (not out to a glide's
    start from RTL_ALT, 457 m, and a turn there)."""
    from autopilot.navigator.rtl import approach_run_m

    sil, after, track = _low_battery_rtl(rtl_alt=40.0)
    assert after[:4] == [
        after[0],
        "battery failsafe: RTL, landing at home",
        "mode RTL",
        "RTL: landing at home",
    ]
    assert after[4].startswith("RTL: final approach, course"), after
    assert "landed: disarmed" in after, after
    assert sil.crash is None and len(sil.touchdowns) == 1
    down = sil.touchdowns[0]
    assert math.hypot(down.north_m, down.east_m) < 60.0, down.describe()
    params = Params()
    params.set("RTL_ALT", 40.0)
    farthest = max(math.hypot(n, e) for n, e in track)
    assert approach_run_m(params) < farthest < approach_run_m(params) + 2 * params["WP_LOITER_RAD"], farthest


def test_low_battery_rtl_in_a_north_wind_lands_at_home_into_the_wind():
    """5 m/s from the north, RTL_ALT 100 m: the final is flown northwards into the wind (from 343 m
    south of home), the touchdown is near home, slower over the ground than the air, and the roll-out
    short; the loiter down from 100 m keeps the flight near home (in-process SIL, seeded)."""
    sil, after, track = _low_battery_rtl(rtl_alt=100.0, wind=(-5.0, 0.0, 0.0), max_sim_s=140.0)
    final = next(t for t in after if t.startswith("RTL: final approach"))
    assert final == "RTL: final approach, course 0 deg", after
    assert "landed: disarmed" in after and not any("CRASH" in t for t in after), after
    assert sil.crash is None and len(sil.touchdowns) == 1
    down = sil.touchdowns[0]
    assert math.hypot(down.north_m, down.east_m) < 60.0, down.describe()
    params = Params()
    assert down.ground_speed_mps < params["LAND_ARSPD"] - 4.0, down.describe()  # into the wind
    assert down.sink_mps < 2.0, down.describe()
    rest = track[-1]
    assert math.hypot(rest[0] - down.north_m, rest[1] - down.east_m) < 5.0, (rest, down.describe())
    farthest = max(math.hypot(n, e) for n, e in track)
    assert farthest < 343.0 + 2 * params["WP_LOITER_RAD"], farthest
    south = [n for n, e in track if math.hypot(n, e) > 200.0]
    assert south and max(south) < 0.0  # out only on the downwind (south) side: the final's


@pytest.mark.parametrize(
    ("wind", "course_deg"),
    [((-5.0, 0.0), 0.0), ((0.0, -5.0), 90.0), ((5.0, 0.0), 180.0), ((0.0, 5.0), 270.0)],
)
def test_landing_pattern_finals_into_the_wind_with_the_circle_tangent_at_the_start(wind, course_deg):
    from autopilot.navigator.rtl import approach_run_m, landing_pattern

    params = Params()
    pattern = landing_pattern((300.0, 200.0), 1.0, wind, params)
    assert math.degrees(pattern.final_course_rad) % 360.0 == pytest.approx(course_deg)
    un, ue = math.cos(pattern.final_course_rad), math.sin(pattern.final_course_rad)
    sn, se = pattern.final_start
    # the final's start is the approach run downwind of home, on the line through home
    assert (sn, se) == pytest.approx((-approach_run_m(params) * un, -approach_run_m(params) * ue))
    cn, ce = pattern.loiter.center
    radius = params["WP_LOITER_RAD"]
    assert math.hypot(cn - sn, ce - se) == pytest.approx(radius)
    assert (cn - sn) * un + (ce - se) * ue == pytest.approx(0.0, abs=1e-9)  # tangent there
    # flown on the aircraft's side of the final, in the sense whose course at the start is the final's
    side = (cn - sn) * -ue + (ce - se) * un  # + : right of the final
    assert side * ((300.0 - sn) * -ue + (200.0 - se) * un) > 0.0
    assert pattern.loiter.ccw == (side < 0.0)


def test_landing_pattern_in_calm_air_comes_in_from_the_aircraft_or_along_its_course():
    from autopilot.navigator.rtl import landing_pattern

    params = Params()
    away = landing_pattern((0.0, -500.0), 0.0, (0.3, 0.2), params)  # 500 m west, calm
    assert math.degrees(away.final_course_rad) == pytest.approx(90.0)  # eastwards, towards home
    assert away.final_start[1] < 0.0
    over = landing_pattern((0.5, 0.0), math.radians(200.0), (0.0, 0.0), params)  # over home
    assert math.degrees(over.final_course_rad) % 360.0 == pytest.approx(200.0)
    # LAND_APPROACH_ALT no higher than RTL_ALT: a low RTL glides from its own height
    params.set("RTL_ALT", 20.0)
    low = landing_pattern((0.0, -500.0), 0.0, (0.0, 0.0), params)
    assert math.hypot(*low.final_start) == pytest.approx(20.0 / math.tan(math.radians(5.0)))


def test_ground_side_reads_the_battery_from_battery_status_else_sys_status():
    from gcs.monitor import battery_figures

    status = mav.MAVLink_battery_status_message(
        0, 1, 1, 0x7FFF, [15234] + [0xFFFF] * 9, 517, 298, 176, 93, 0, 1
    )
    assert battery_figures(status) == {
        "battery_v": 15.23,
        "battery_a": 5.17,
        "battery_used_mah": 298,
        "energy_used_wh": 4.89,
        "battery_remaining_pct": 93,
    }
    sys_status = mav.MAVLink_sys_status_message(0, 0, 0, 200, 15234, -1, 93, 0, 0, 0, 0, 0, 0)
    assert battery_figures(None, sys_status) == {"battery_v": 15.23, "battery_remaining_pct": 93}
    unknown = mav.MAVLink_sys_status_message(0, 0, 0, 200, 0xFFFF, -1, -1, 0, 0, 0, 0, 0, 0)
    assert battery_figures(None, unknown) == {} and battery_figures(None) == {}


# -- the RTL landing's core: what enters RTL, and the loiter down's bound ----------------------------
class _Nav:
    """What RtlMode reads of the navigator: its parameters, rally points and the target flown."""

    def __init__(self, params) -> None:
        self.params, self.rally_points, self.target = params, (), None


def _enter(rtl, nav, position=(300.0, 200.0), alt_m=100.0, course_rad=1.0):
    from autopilot.navigator.base import Here

    step = rtl.enter(nav, Here(position, alt_m, course_rad, (0.0, 0.0)))
    nav.target = step.target
    return step


def _circle(rtl, nav, course_offset_rad: float, turns: float, alt_m: float = 30.0, wide_m: float = 0.0):
    """Fly the loiter circle at ``alt_m`` (16 m/s, 0.05 s steps), ``wide_m`` outside it (blown off it),
    with the course ``course_offset_rad`` off its tangent, from the bearing opposite the final's start,
    for at most ``turns`` turns or until the final begins: (texts, turns flown when the final began or
    None, where it began)."""
    from autopilot.navigator.commands.base import StepInput

    loiter = rtl.pattern.loiter
    (cn, ce), r = loiter.center, loiter.radius
    sense = -1.0 if loiter.ccw else 1.0  # bearing from north (east positive) grows clockwise
    sn, se = rtl.pattern.final_start
    theta = math.atan2(se - ce, sn - cn) + math.pi
    dtheta = 16.0 * 0.05 / (r + wide_m)
    texts = []
    for i in range(int(turns * 2 * math.pi / dtheta)):
        position = (cn + (r + wide_m) * math.cos(theta), ce + (r + wide_m) * math.sin(theta))
        course = theta + sense * math.pi / 2 + course_offset_rad
        answer = rtl.step(nav, StepInput(position, alt_m, course, i * 0.05, 10.0, r, 16.0, nav.params))
        if answer.target is not None:
            nav.target = answer.target
        texts += [t.text for t in answer.reports]
        if rtl.landing is not None:
            return texts, i * dtheta / (2 * math.pi), position
        theta += sense * dtheta
    return texts, None, None


@pytest.mark.parametrize(
    ("offset_deg", "wide_m", "first_turn", "last_turn", "warned"),
    [
        (0.0, 0.0, 0.0, 1.0, False),
        (0.0, 35.0, 2.0, 3.0, True),
        (30.0, 35.0, 2.0, 3.0, True),
        (90.0, 35.0, 4.0, 5.0, True),
    ],
)
def test_rtl_loiter_down_that_never_lines_up_leaves_on_a_pass_of_the_final_start(
    offset_deg, wide_m, first_turn, last_turn, warned
):
    """On the tangent at once on the circle with the final's course; blown 35 m wide of the circle (a
    strong wind) it is never near the final's start: after 2 turns at the approach height the final
    begins at the next pass of the start's bearing with the course within 45 deg of the final's, and
    90 deg off after 4 turns whatever the course."""
    from autopilot.navigator.rtl import START_TOLERANCE, RtlMode

    rtl, nav = RtlMode(), _Nav(Params())
    rtl.battery_low = True
    _enter(rtl, nav)
    texts, turns, where = _circle(rtl, nav, math.radians(offset_deg), turns=8.0, wide_m=wide_m)
    assert turns is not None, texts  # it left the circle: a bound, not forever
    assert first_turn < turns < last_turn, (turns, texts)
    assert texts[-1].startswith("RTL: final approach, course"), texts
    overdue = [t for t in texts if t.startswith("RTL: not lined up after 2 turns")]
    assert len(overdue) == (1 if warned else 0), texts
    # out where the final begins: near it on the tangent, on its bearing from the centre when overdue
    sn, se = rtl.pattern.final_start
    near = wide_m + 2.0 if warned else START_TOLERANCE * rtl.pattern.loiter.radius
    assert math.hypot(where[0] - sn, where[1] - se) < near, where
    assert rtl.landing_begun and rtl.landing.start == where


def test_rtl_loiter_down_turns_count_only_at_the_approach_height():
    """Circling 10 m above the approach height (still loitering down) never starts the bound."""
    from autopilot.navigator.rtl import RtlMode

    rtl, nav = RtlMode(), _Nav(Params())
    rtl.battery_low = True
    _enter(rtl, nav)
    texts, turns, _ = _circle(rtl, nav, 0.0, turns=5.0, alt_m=40.0, wide_m=35.0)
    assert turns is None and not any("not lined up" in t for t in texts), texts


def test_every_rtl_lands_at_home_once_the_battery_is_low_whatever_enters_it():
    """A battery failsafe's RTL, then a fence breach's GUIDED recovery and back to RTL (or an operator's
    RTL): it still lands at home; without the battery level (and RTL_AUTOLAND 0) an RTL circles home."""
    from autopilot.guidance import Orbit
    from autopilot.navigator.rtl import RtlMode

    params = Params()
    rtl, nav = RtlMode(), _Nav(params)
    step = _enter(rtl, nav)
    assert not rtl.autoland and step.target.path == Orbit((0.0, 0.0), params["WP_LOITER_RAD"])
    rtl.battery_low = True  # what autopilot.commander.battery_failsafe sets at LOW
    _enter(rtl, nav)
    assert rtl.autoland
    nav.target = object()  # another mode flown in between (the fence's GUIDED return)
    step = _enter(rtl, nav, position=(-400.0, 100.0), course_rad=2.0)
    assert rtl.autoland and step.target.path == rtl.pattern.loiter and not rtl.landing_begun
    # RTL_AUTOLAND 1 lands every RTL without a failsafe
    params.set("RTL_AUTOLAND", 1)
    other = RtlMode()
    _enter(other, _Nav(params))
    assert other.autoland


def test_rtl_entered_again_while_landing_goes_on_with_that_landing():
    """The GCS-loss failsafe switches to RTL even in RTL: a landing begun (the loiter down, the
    final) goes on from where it is, it does not climb back to a new pattern at RTL_ALT."""
    from autopilot.navigator.rtl import RtlMode

    rtl, nav = RtlMode(), _Nav(Params())
    rtl.battery_low = True
    _enter(rtl, nav)
    _, turns, _ = _circle(rtl, nav, 0.0, turns=2.0)
    assert turns is not None and rtl.landing is not None
    landing, pattern, flown = rtl.landing, rtl.pattern, nav.target
    step = _enter(rtl, nav, position=(-200.0, 0.0), alt_m=20.0, course_rad=0.0)  # RTL again
    assert step.target is flown and rtl.landing is landing and rtl.pattern is pattern
    # from another mode, RTL plans afresh (and still lands: the battery is low)
    nav.target = object()
    _enter(rtl, nav, position=(-200.0, 0.0), alt_m=20.0, course_rad=0.0)
    assert rtl.landing is None and rtl.autoland and rtl.pattern is not pattern


def test_an_in_process_flight_ends_when_the_battery_landing_has_disarmed(tmp_path):
    """`compare` and `campaign` fly in process (gcs/runner/in_process.py): a battery landing at home
    ends the flight there, not after the sim-time budget (3 x the planned time + 120 s)."""
    import time as clock

    from gcs import mission_source
    from gcs.runner.hil import budget_s
    from gcs.runner.in_process import fly_in_process
    from gcs.runner.landing import landed
    from gcs.runner.settings import parser, settings_from

    options = ["--out", str(tmp_path / "o"), "--battery-mah=300", "--controller", "pid"]
    options += ["--set", "BATT_CAPACITY=300", "--set", "BATT_LOW_MAH=270", "--set", "BATT_CRT_MAH=0"]
    s = settings_from(parser("cropwing compare", "").parse_args(options), clock.localtime())
    source = mission_source.load(None, None, None, (0.0, 0.0, 0.0))
    sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
    assert not sil.complete and sil.crash is None and len(sil.touchdowns) == 1
    assert landed(sil.messages)
    assert any(m.get_type() == "STATUSTEXT" and m.text == "landed: disarmed" for m in sil.messages)
    touchdown_s, end_s = sil.touchdowns[0].time_s, sil.t_usec[-1] * 1e-6
    assert touchdown_s < end_s < touchdown_s + 15.0 < budget_s(source.estimated_time_s)


def test_ground_side_landing_watch_says_where_when_and_why_a_vehicle_came_to_rest():
    """gcs.monitor.LandingWatch: on the ground and disarmed after having flown; the cause is the last
    said before the landing began (a fence breach during the loiter down does not replace the
    battery's); on the ground and disarmed before any flight is no landing."""
    from gcs.monitor import LandingWatch

    enc = mav.MAVLink(None, srcSystem=1, srcComponent=1)

    def msg(m):
        return enc.parse_char(m.pack(enc))

    def state(landed):
        return msg(mav.MAVLink_extended_sys_state_message(0, landed))

    def heartbeat(armed):
        flags = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        return msg(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_FIXED_WING, 3, flags, RTL_MODE, 4, 3))

    def text(words):
        return msg(mav.MAVLink_statustext_message(mav.MAV_SEVERITY_WARNING, words.encode()))

    def position(t_s, north_m):
        lat = int((HOME[0] + math.degrees(north_m / 6_371_000.0)) * 1e7)
        return msg(
            mav.MAVLink_global_position_int_message(
                int(t_s * 1000), lat, int(HOME[1] * 1e7), 0, 0, 0, 0, 0, 0
            )
        )

    home = msg(
        mav.MAVLink_home_position_message(
            int(HOME[0] * 1e7), int(HOME[1] * 1e7), 0, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0
        )
    )
    watch = LandingWatch()
    for m in (home, state(mav.MAV_LANDED_STATE_ON_GROUND), heartbeat(False)):
        watch.see(m)
    assert watch.landing is None  # at rest before the flight
    flight = [
        heartbeat(True),
        state(mav.MAV_LANDED_STATE_IN_AIR),
        text("fence breached: polygon at N10 E0 alt 50 m"),
        text("Battery 1 is low 15.70V used 31 mAh"),
        state(mav.MAV_LANDED_STATE_LANDING),
        text("fence breached: minimum altitude at N-300 E0 alt 28 m"),
        position(311.6, 40.0),
        state(mav.MAV_LANDED_STATE_ON_GROUND),
    ]
    for m in flight:
        watch.see(m)
    assert watch.landing is None  # still armed
    watch.see(heartbeat(False))
    landing = watch.landing
    assert landing is not None and landing.cause == "after the battery failsafe"
    assert landing.time_s == pytest.approx(311.6) and landing.home_distance_m == pytest.approx(40.0, abs=0.5)
    assert landing.describe() == "landed at home after the battery failsafe at t=312 s"
    far = LandingWatch()
    for m in (home, heartbeat(True), state(mav.MAV_LANDED_STATE_IN_AIR), position(500.0, 2500.0)):
        far.see(m)
    for m in (state(mav.MAV_LANDED_STATE_LANDING), state(mav.MAV_LANDED_STATE_ON_GROUND), heartbeat(False)):
        far.see(m)
    assert far.landing.describe() == "landed 2500 m from home in RTL at t=500 s"
