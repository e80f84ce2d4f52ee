"""Geofence and rally points on the vehicle core: upload checks, breach, action, telemetry, RTL target."""

from __future__ import annotations

import math

import pytest

from autopilot.fence import Limits, breaches, parse_fence, place
from autopilot.modes import Mode
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.core_flight import Flight
from tests.autopilot.mission_items import FRAME

FENCE, RALLY = mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY
GEOFENCE = mav.MAV_SYS_STATUS_GEOFENCE


def at(north: float, east: float) -> tuple[int, int]:
    lat, lon, _ = FRAME.to_geodetic(north, east, 0.0)
    return int(round(lat * 1e7)), int(round(lon * 1e7))


def item(seq, command, north, east, p1=0.0, z=0.0, frame=mav.MAV_FRAME_GLOBAL):
    x, y = at(north, east)
    return MissionItem(seq, frame, command, 0, 0, p1, 0.0, 0.0, 0.0, x, y, z)


def polygon(corners, command=mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, first=0):
    return [item(first + i, command, n, e, p1=len(corners)) for i, (n, e) in enumerate(corners)]


def square(half_m: float, first: int = 0, command=mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION):
    h = half_m
    return polygon([(-h, -h), (h, -h), (h, h), (-h, h)], command, first)


def upload(flight: Flight, items, mission_type: int) -> int:
    """Upload ``items`` of ``mission_type`` as a pymavlink script would; the MISSION_ACK result."""
    flight.sent.clear()
    flight.send(mav.MAVLink_mission_count_message(1, 1, len(items), mission_type))
    for it in items:
        flight.send(it.to_message(1, 1, mission_type))
        acks = [m for m in flight.sent if m.get_type() == "MISSION_ACK"]
        if acks:
            return acks[-1].type
    return [m for m in flight.sent if m.get_type() == "MISSION_ACK"][-1].type


def download(flight: Flight, mission_type: int) -> list:
    """Download as a client slow to answer (the vehicle holds item 0 until its COUNT is past)."""
    vehicle = flight.vehicle

    def ask(msg) -> list:
        flight.wall = max(getattr(flight, "wall", 0.0), flight.t) + 3.0  # past any re-request timer
        return [out.msg for out in vehicle.handle(0, "gcs", flight.wire(msg), flight.wall)]

    replies = ask(mav.MAVLink_mission_request_list_message(1, 1, mission_type))
    count = [m for m in replies if m.get_type() == "MISSION_COUNT"][-1].count
    out = []
    for seq in range(count):
        replies = ask(mav.MAVLink_mission_request_int_message(1, 1, seq, mission_type))
        out.append([m for m in replies if m.get_type() == "MISSION_ITEM_INT" and m.seq == seq][0])
    ask(mav.MAVLink_mission_ack_message(1, 1, 0, mission_type))
    return out


def texts(flight: Flight) -> list[str]:
    """The status texts sent, chunks (same id) joined."""
    out, chunks = [], {}
    for m in flight.sent:
        if m.get_type() != "STATUSTEXT":
            continue
        if m.id == 0:
            out.append(m.text)
        elif m.id in chunks:
            out[chunks[m.id]] += m.text
        else:
            chunks[m.id] = len(out)
            out.append(m.text)
    return out


def built(flight: Flight, msg_id):
    from autopilot.mavlink import telemetry as tm

    return tm.build(msg_id, flight.vehicle.snapshot())


def set_param(flight: Flight, name: str, value: float) -> None:
    flight.vehicle.params.set(name, value)


# -- geometry ---------------------------------------------------------------------------------------


def test_zones_inside_outside_exclusion_and_circles():
    items = (
        square(300.0)
        + square(50.0, first=4, command=mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        + [item(8, mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 0.0, 0.0, p1=400.0)]
        + [item(9, mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 200.0, 200.0, p1=30.0)]
    )
    result, reason, zones = parse_fence(items)
    assert result == mav.MAV_MISSION_ACCEPTED, reason
    placed = place(zones, FRAME)
    limits = Limits(types=4, alt_max_m=100.0, alt_min_m=-10.0, radius_m=300.0)
    assert breaches(placed, limits, 100.0, 100.0, 50.0) == 0  # inside the square, outside the hole
    assert breaches(placed, limits, 320.0, 0.0, 50.0) == 4  # north of the square
    assert breaches(placed, limits, 10.0, -10.0, 50.0) == 4  # in the exclusion square
    assert breaches(placed, limits, 205.0, 195.0, 50.0) == 4  # in the exclusion circle
    # the limits only when their bits are set
    assert breaches(placed, limits, 100.0, 100.0, 150.0) == 0
    both = Limits(types=4 | 1 | 8, alt_max_m=100.0, alt_min_m=20.0, radius_m=300.0)
    assert breaches(placed, both, 100.0, 100.0, 150.0) == 1
    assert breaches(placed, both, 100.0, 100.0, 10.0) == 8
    circle = Limits(types=2, alt_max_m=100.0, alt_min_m=-10.0, radius_m=300.0)
    assert breaches(None, circle, 250.0, 250.0, 50.0) == 2


@pytest.mark.parametrize(
    "items, result, names",
    [
        (square(300.0)[:2], mav.MAV_MISSION_INVALID_PARAM1, "fence item 0"),  # 4 said, 2 sent
        (polygon([(0, 0), (100, 0)]), mav.MAV_MISSION_INVALID_PARAM1, "fence item 0"),  # 2 vertices
        (polygon([(0, 0), (100, 100), (100, 0), (0, 100)]), mav.MAV_MISSION_INVALID, "intersects"),
        (
            [item(0, mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 0, 0, p1=math.nan)],
            mav.MAV_MISSION_INVALID_PARAM1,
            "radius",
        ),
        ([item(0, mav.MAV_CMD_NAV_WAYPOINT, 0, 0)], mav.MAV_MISSION_UNSUPPORTED, "not a fence command"),
    ],
)
def test_bad_fences_refused_naming_the_item(items, result, names):
    got, reason, zones = parse_fence(items)
    assert (got, zones) == (result, None)
    assert names in reason


# -- the protocol on the vehicle ----------------------------------------------------------------------


def test_fence_and_rally_upload_download_and_a_bad_upload_keeps_the_stored_fence():
    flight = Flight()
    fence = square(300.0) + [item(4, mav.MAV_CMD_NAV_FENCE_RETURN_POINT, 0.0, 0.0)]
    assert upload(flight, fence, FENCE) == mav.MAV_MISSION_ACCEPTED
    got = download(flight, FENCE)
    assert [(m.command, m.x, m.y, m.param1, m.mission_type) for m in got] == [
        (it.command, it.x, it.y, it.param1, FENCE) for it in fence
    ]
    # the mission list is untouched by a fence upload
    assert download(flight, 0) == []
    bowtie = polygon([(0, 0), (100, 100), (100, 0), (0, 100)])
    assert upload(flight, bowtie, FENCE) == mav.MAV_MISSION_INVALID
    assert any("fence upload refused: fence item 0" in t and "intersects" in t for t in texts(flight))
    assert len(download(flight, FENCE)) == len(fence)
    # a non-finite vertex (MISSION_ITEM, float degrees) names its item
    flight.sent.clear()
    flight.send(mav.MAVLink_mission_count_message(1, 1, 3, FENCE))
    for seq in range(3):
        lat = math.nan if seq == 1 else 45.0 + 0.001 * seq
        flight.send(
            mav.MAVLink_mission_item_message(
                1, 1, seq, 0, 5001, 0, 0, 3, 0, 0, 0, lat, 8.0 + 0.001 * (seq % 2), 0, FENCE
            )
        )
    acks = [m for m in flight.sent if m.get_type() == "MISSION_ACK"]
    assert acks[-1].type == mav.MAV_MISSION_INVALID_PARAM5_X
    assert any("fence item 1: latitude" in t for t in texts(flight))
    assert len(download(flight, FENCE)) == len(fence)
    rally = [
        item(0, mav.MAV_CMD_NAV_RALLY_POINT, 400.0, 0.0, z=80.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT)
    ]
    assert upload(flight, rally, RALLY) == mav.MAV_MISSION_ACCEPTED
    assert [(m.command, m.z) for m in download(flight, RALLY)] == [(mav.MAV_CMD_NAV_RALLY_POINT, 80.0)]
    # clearing one type leaves the others
    flight.send(mav.MAVLink_mission_clear_all_message(1, 1, FENCE))
    assert download(flight, FENCE) == [] and len(download(flight, RALLY)) == 1


def test_sys_status_claims_a_fence_only_when_there_is_one():
    flight = Flight()
    sys_status = built(flight, mav.MAVLINK_MSG_ID_SYS_STATUS)
    assert not sys_status.onboard_control_sensors_present & GEOFENCE
    assert not sys_status.onboard_control_sensors_enabled & GEOFENCE
    assert built(flight, mav.MAVLINK_MSG_ID_FENCE_STATUS) is None
    assert upload(flight, square(300.0), FENCE) == mav.MAV_MISSION_ACCEPTED
    sys_status = built(flight, mav.MAVLINK_MSG_ID_SYS_STATUS)
    assert sys_status.onboard_control_sensors_present & GEOFENCE
    assert not sys_status.onboard_control_sensors_enabled & GEOFENCE
    set_param(flight, "FENCE_ENABLE", 1)
    sys_status = built(flight, mav.MAVLINK_MSG_ID_SYS_STATUS)
    assert sys_status.onboard_control_sensors_enabled & GEOFENCE
    assert sys_status.onboard_control_sensors_health & GEOFENCE
    status = built(flight, mav.MAVLINK_MSG_ID_FENCE_STATUS)
    assert (status.breach_status, status.breach_count) == (0, 0)


def _fly_north(flight: Flight, seconds: float) -> None:
    for _ in range(int(seconds / 0.05)):
        flight.tick(0.0)


def test_breach_switches_to_rtl_and_fence_status_shows_it():
    flight = Flight()
    assert upload(flight, square(300.0), FENCE) == mav.MAV_MISSION_ACCEPTED
    set_param(flight, "FENCE_ENABLE", 1)
    flight.arm()
    flight.vehicle.switch(Mode.LOITER)
    flight.sent.clear()
    _fly_north(flight, 20.0)  # 270 m: inside
    assert flight.vehicle.commander.mode == Mode.LOITER
    assert not any("fence" in t for t in texts(flight))
    _fly_north(flight, 5.0)  # 337 m: out
    assert flight.vehicle.commander.mode == Mode.RTL
    assert any(t.startswith("fence breached: boundary") for t in texts(flight))
    critical = [m for m in flight.sent if m.get_type() == "STATUSTEXT" and "fence breached" in m.text]
    assert critical[0].severity == mav.MAV_SEVERITY_CRITICAL
    status = built(flight, mav.MAVLINK_MSG_ID_FENCE_STATUS)
    assert (status.breach_status, status.breach_count, status.breach_type) == (
        1,
        1,
        mav.FENCE_BREACH_BOUNDARY,
    )
    assert 22_000 <= status.breach_time <= 23_000  # 300 m at 13.5 m/s
    sys_status = built(flight, mav.MAVLINK_MSG_ID_SYS_STATUS)
    assert not sys_status.onboard_control_sensors_health & GEOFENCE
    # back inside: cleared, counted once
    flight.north = 0.0
    flight.sent.clear()
    flight.tick()
    flight.tick()
    assert "fence breach cleared" in texts(flight)
    status = built(flight, mav.MAVLINK_MSG_ID_FENCE_STATUS)
    assert (status.breach_status, status.breach_count) == (0, 1)


def test_fence_disabled_or_report_only_takes_no_action():
    for enable, action in ((0, 1), (1, 0)):
        flight = Flight()
        assert upload(flight, square(100.0), FENCE) == mav.MAV_MISSION_ACCEPTED
        set_param(flight, "FENCE_ENABLE", enable)
        set_param(flight, "FENCE_ACTION", action)
        flight.arm()
        flight.vehicle.switch(Mode.LOITER)
        _fly_north(flight, 15.0)
        assert flight.vehicle.commander.mode == Mode.LOITER
        assert any("fence breached" in t for t in texts(flight)) == bool(enable)


def test_guided_action_flies_to_the_return_point():
    flight = Flight()
    fence = square(300.0) + [item(4, mav.MAV_CMD_NAV_FENCE_RETURN_POINT, 100.0, -50.0)]
    assert upload(flight, fence, FENCE) == mav.MAV_MISSION_ACCEPTED
    set_param(flight, "FENCE_ENABLE", 1)
    set_param(flight, "FENCE_ACTION", 6)
    flight.arm()
    flight.vehicle.switch(Mode.LOITER)
    _fly_north(flight, 25.0)
    assert flight.vehicle.commander.mode == Mode.GUIDED
    centre = flight.vehicle.navigator.target.path.center
    assert centre == pytest.approx((100.0, -50.0), abs=0.5)


def test_rtl_goes_to_the_nearest_rally_point_and_home_without_one():
    flight = Flight()
    flight.arm()
    flight.vehicle.switch(Mode.RTL)
    assert flight.vehicle.navigator.target.path.center == (0.0, 0.0)
    rally = [
        item(0, mav.MAV_CMD_NAV_RALLY_POINT, 500.0, 0.0, z=80.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT),
        item(1, mav.MAV_CMD_NAV_RALLY_POINT, -500.0, 0.0, z=90.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT),
    ]
    assert upload(flight, rally, RALLY) == mav.MAV_MISSION_ACCEPTED
    flight.vehicle.switch(Mode.LOITER)
    _fly_north(flight, 5.0)
    flight.vehicle.switch(Mode.RTL)
    target = flight.vehicle.navigator.target
    assert target.path.center == pytest.approx((500.0, 0.0), abs=0.5)
    assert target.alt_m == pytest.approx(80.0)
    # an absurd altitude (MAVProxy's legacy RALLY loader sends metres * 1000) is refused, naming the item
    bad = [item(0, mav.MAV_CMD_NAV_RALLY_POINT, 0.0, 0.0, z=80000.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT)]
    assert upload(flight, bad, RALLY) == mav.MAV_MISSION_INVALID_PARAM7
    assert any("rally item 0: altitude 80000" in t for t in texts(flight))
    assert len(download(flight, RALLY)) == 2


def test_do_fence_enable_sets_fence_enable_and_tells_every_link():
    flight = Flight()
    for param1, result, value in (
        (1, mav.MAV_RESULT_ACCEPTED, 1.0),
        (0, mav.MAV_RESULT_ACCEPTED, 0.0),
        (2, mav.MAV_RESULT_DENIED, 0.0),
    ):
        flight.sent.clear()
        flight.send(
            mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_DO_FENCE_ENABLE, 0, param1, 0, 0, 0, 0, 0, 0)
        )
        ack = [m for m in flight.sent if m.get_type() == "COMMAND_ACK"][-1]
        assert ack.result == result
        assert flight.vehicle.params["FENCE_ENABLE"] == value
        echoed = [m for m in flight.sent if m.get_type() == "PARAM_VALUE" and m.param_id == "FENCE_ENABLE"]
        assert [m.param_value for m in echoed] == ([value] if result == mav.MAV_RESULT_ACCEPTED else [])


def test_altitude_limit_alone_is_a_fence_and_its_breach_is_maxalt():
    flight = Flight()  # flying 100 m above home
    set_param(flight, "FENCE_TYPE", 1)  # the ceiling only, no uploaded zone
    set_param(flight, "FENCE_ALT_MAX", 80.0)
    assert built(flight, mav.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_present & GEOFENCE
    set_param(flight, "FENCE_ENABLE", 1)
    flight.arm()
    flight.vehicle.switch(Mode.LOITER)
    flight.tick()
    flight.tick()
    assert flight.vehicle.commander.mode == Mode.RTL
    assert any(t.startswith("fence breached: maximum altitude") for t in texts(flight))
    assert built(flight, mav.MAVLINK_MSG_ID_FENCE_STATUS).breach_type == mav.FENCE_BREACH_MAXALT


def test_fence_and_rally_survive_a_restart_and_a_bad_file_is_not_loaded(tmp_path):
    mission_file = tmp_path / "mission.json"
    flight = Flight(mission_path=mission_file)
    fence = square(300.0)
    rally = [
        item(0, mav.MAV_CMD_NAV_RALLY_POINT, 400.0, 0.0, z=80.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT)
    ]
    assert upload(flight, fence, FENCE) == mav.MAV_MISSION_ACCEPTED
    assert upload(flight, rally, RALLY) == mav.MAV_MISSION_ACCEPTED
    saved = (tmp_path / "mission.fence.json").read_text()
    # a refused upload leaves the file as it was
    assert upload(flight, polygon([(0, 0), (100, 100), (100, 0), (0, 100)]), FENCE) == mav.MAV_MISSION_INVALID
    assert (tmp_path / "mission.fence.json").read_text() == saved
    again = Flight(mission_path=mission_file)
    assert [i.same_as(j) for i, j in zip(again.vehicle.fence.fence.items, fence, strict=True)] == [True] * 4
    assert len(again.vehicle.fence.rally.items) == 1
    assert again.vehicle.fence.fence.zones.inclusion_polygons  # the zones, not only the items
    (tmp_path / "mission.fence.json").write_text(saved.replace('"param1": 4.0', '"param1": 2.0', 1))
    from autopilot.build import VehicleConfig, build_vehicle

    broken = build_vehicle(VehicleConfig(controller="pid", mission_path=mission_file))
    assert broken.fence.fence.items == () and len(broken.fence.rally.items) == 1
    said = "".join(out.msg.text for out in broken.poll(0.0) if out.msg.get_type() == "STATUSTEXT")
    assert "fence item 0: polygon vertex count 2" in said and "not loaded" in said


# -- any fence or rally file: a checked list or one reason -----------------------------------------------


def _fence_file_cases():
    from hypothesis import strategies as st

    from tests.fuzz import json_values, wild_floats, wild_ints

    fields = ["seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4"]
    fields += ["x", "y", "z"]
    values = st.one_of(
        st.none(), wild_floats, wild_ints, st.sampled_from([5000, 5001, 5003, 5100, 0, 4]), json_values
    )
    item = st.fixed_dictionaries({}, optional={k: values for k in fields})
    doc = st.fixed_dictionaries(
        {"format": st.just("cropwing-fence-1"), "items": st.one_of(st.lists(item, max_size=6), json_values)}
    )
    import json

    return st.one_of(
        st.one_of(doc, json_values).map(lambda d: json.dumps(d).encode()), st.binary(max_size=200)
    )


def test_any_fence_or_rally_file_loads_a_checked_list_or_gives_one_reason(tmp_path):
    from hypothesis import given

    from autopilot.mission.fence_store import FenceStore, RallyStore
    from tests.fuzz import fuzz_settings, one_line

    @fuzz_settings(200)
    @given(data=_fence_file_cases())
    def check(data):
        for store_type in (FenceStore, RallyStore):
            path = tmp_path / "mission.fence.json"
            path.write_bytes(data)
            store = store_type(path)
            problem = store.load()
            if problem:
                assert one_line(problem) and store.items == () and store.version == 0
            else:
                assert (
                    store.version == 1 and store.check_list(list(store.items))[0] == mav.MAV_MISSION_ACCEPTED
                )

    check()


# -- FENCE_ACTION: the pure decision, and each value flown on the core ------------------------------


def _situation(**changes):
    from autopilot.fence_guard import Situation

    base = dict(
        enabled=True,
        armed=True,
        recovering=False,
        final_landing=False,
        north_m=310.0,
        east_m=0.0,
        alt_m=100.0,
    )
    return Situation(**{**base, **changes})


RESPONSES = {0: "none", 1: "rtl", 2: "none", 3: "none", 4: "none", 5: "none", 6: "guided", 7: "guided"}


@pytest.mark.parametrize("action", sorted(RESPONSES))
def test_respond_gives_arduplanes_response_to_each_fence_action(action):
    from autopilot.fence_guard import Response, respond

    target = (50.0, -20.0, 45.0)
    step = respond(4, False, action, _situation(), target)
    assert step.response is Response(RESPONSES[action])
    assert step.target == (target if RESPONSES[action] == "guided" else None)
    assert [s for _, s in step.texts] == [mav.MAV_SEVERITY_CRITICAL]
    assert step.texts[0][0] == "fence breached: boundary at N310 E0 alt 100 m"
    # no new breach, disarmed, flaring or rolling out, or flying a breach's recovery: no response
    for new, at in (
        (0, _situation()),
        (4, _situation(armed=False)),
        (4, _situation(final_landing=True)),
        (4, _situation(recovering=True)),
    ):
        quiet = respond(new, False, action, at, target)
        assert quiet.response is Response.NONE and quiet.texts == ()
    # on a low battery's RTL to a landing at home: the breach is told, its response not flown
    homing = respond(4, False, action, _situation(battery_homing=True), target)
    assert homing.response is Response.NONE and homing.texts == step.texts


def test_respond_clears_and_gives_the_mode_back_when_the_fence_is_disabled_in_a_guided_recovery():
    from autopilot.fence_guard import Response, respond

    cleared = respond(0, True, 6, _situation(recovering=True))
    assert cleared.texts == (("fence breach cleared", mav.MAV_SEVERITY_INFO),)
    assert cleared.response is Response.NONE
    off = _situation(enabled=False, recovering=True, mode_before=Mode.AUTO, recovery_mode=Mode.GUIDED)
    back = respond(0, False, 6, off)
    assert (back.response, back.mode) == (Response.PREVIOUS_MODE, Mode.AUTO)
    # an RTL recovery stays in RTL when the fence is disabled (ArduPlane: only GUIDED returns)
    rtl = _situation(enabled=False, recovering=True, mode_before=Mode.AUTO, recovery_mode=Mode.RTL)
    assert respond(0, False, 1, rtl).response is Response.NONE


def test_guided_return_altitude_and_point_follow_arduplane():
    from autopilot.fence import Placed
    from autopilot.fence_guard import return_altitude, return_point

    flight = Flight()
    params = flight.vehicle.params
    assert return_altitude(params) == pytest.approx(45.0)  # half way between -10 and 100 m
    params.set("FENCE_ALT_MIN", 50.0)
    params.set("FENCE_ALT_MAX", 52.0)
    assert return_altitude(params) == params["RTL_ALT"]  # no room inside the margins
    params.set("FENCE_RET_ALT", 70.0)
    assert return_altitude(params) == 70.0
    polygon = ((0.0, 0.0), (100.0, 0.0), (100.0, 300.0), (10.0, 10.0))
    assert return_point(Placed(inclusion_polygons=(polygon,))) == (50.0, 150.0)  # its bounding box's middle
    assert return_point(Placed(inclusion_polygons=(polygon,), return_point=(5.0, 6.0))) == (5.0, 6.0)
    assert return_point(Placed()) is None


def _breach_with(action: int, fence=None, **params):
    flight = Flight()
    assert upload(flight, fence or square(300.0), FENCE) == mav.MAV_MISSION_ACCEPTED
    set_param(flight, "FENCE_ENABLE", 1)
    set_param(flight, "FENCE_ACTION", action)
    for name, value in params.items():
        set_param(flight, name, value)
    flight.arm()
    flight.vehicle.switch(Mode.LOITER)
    flight.sent.clear()
    _fly_north(flight, 25.0)  # 337 m: out
    return flight


@pytest.mark.parametrize("action", sorted(RESPONSES))
def test_each_fence_action_flown_on_the_core(action):
    flight = _breach_with(action)
    vehicle = flight.vehicle
    assert any(t.startswith("fence breached: boundary") for t in texts(flight))
    expected = {"none": Mode.LOITER, "rtl": Mode.RTL, "guided": Mode.GUIDED}[RESPONSES[action]]
    assert vehicle.commander.mode == expected
    if expected == Mode.GUIDED:
        # no return point uploaded: the middle of the inclusion polygon (home here), at 45 m
        target = vehicle.navigator.target
        assert target.path.center == pytest.approx((0.0, 0.0), abs=0.5)
        assert target.alt_m == pytest.approx(45.0)
    # flying on outside: one breach, one response (the recovery is not entered again)
    flight.sent.clear()
    _fly_north(flight, 5.0)
    assert vehicle.commander.mode == expected
    assert not any("fence breached" in t for t in texts(flight))


def test_a_guided_breach_on_a_low_battery_rtl_is_told_and_the_landing_at_home_kept():
    flight = Flight()
    assert upload(flight, square(300.0), FENCE) == mav.MAV_MISSION_ACCEPTED
    set_param(flight, "FENCE_ENABLE", 1)
    set_param(flight, "FENCE_ACTION", 6)
    flight.arm()
    flight.vehicle.navigator.modes[Mode.RTL].battery_low = True  # as the battery failsafe sets it
    flight.vehicle.switch(Mode.RTL)
    flight.sent.clear()
    _fly_north(flight, 25.0)  # 337 m: out
    assert any(t.startswith("fence breached: boundary") for t in texts(flight))
    assert flight.vehicle.commander.mode == Mode.RTL


def test_guided_fence_return_to_the_rally_point_and_back_to_the_mode_before_when_disabled():
    rally = [
        item(0, mav.MAV_CMD_NAV_RALLY_POINT, -200.0, 100.0, z=80.0, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT)
    ]
    flight = Flight()
    assert upload(flight, rally, RALLY) == mav.MAV_MISSION_ACCEPTED
    assert upload(flight, square(300.0), FENCE) == mav.MAV_MISSION_ACCEPTED
    for name, value in (("FENCE_ENABLE", 1), ("FENCE_ACTION", 7), ("FENCE_RET_RALLY", 1)):
        set_param(flight, name, value)
    flight.arm()
    flight.vehicle.switch(Mode.LOITER)
    _fly_north(flight, 25.0)
    target = flight.vehicle.navigator.target
    assert flight.vehicle.commander.mode == Mode.GUIDED
    assert target.path.center == pytest.approx((-200.0, 100.0), abs=0.5)
    assert target.alt_m == pytest.approx(80.0)
    # DO_FENCE_ENABLE 0 during the GUIDED recovery: back to LOITER, the mode before the breach
    flight.send(mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_DO_FENCE_ENABLE, 0, 0, 0, 0, 0, 0, 0, 0))
    flight.tick()
    assert flight.vehicle.commander.mode == Mode.LOITER
