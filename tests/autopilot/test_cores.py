"""Unit tests of the pure cores: geodesy, guidance, navigator, mission validation, params, the plant
link's frame reader, telemetry scheduling, modes."""

from __future__ import annotations

import math

import pymap3d
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from autopilot.camera import DistanceTrigger
from autopilot.geo import LocalFrame
from autopilot.guidance import (
    GuidanceGains,
    Line,
    Orbit,
    cross_track,
    follow_line,
    follow_orbit,
    path_profile,
)
from autopilot.link.hilcodec import FrameReader
from autopilot.mission import items as mi
from autopilot.mission.items import MissionItem, check_mission
from autopilot.modes import Identity, Mode, custom_mode, decode_custom_mode, decode_do_set_mode
from autopilot.navigator import Navigator, NavItem
from autopilot.params import ParamError, Params
from autopilot.telemetry import StreamSet

GAINS = GuidanceGains(math.radians(60), 0.04, 2.0, 1.0, 2.0)


def test_local_frame_matches_pymap3d():
    frame = LocalFrame(45.3721585, 8.2915845, 130.0)
    for lat, lon, alt in [(45.3734, 8.2941, 230.0), (45.36, 8.28, 100.0), (45.40, 8.33, 900.0)]:
        ours = frame.to_ned(lat, lon, alt)
        ref = pymap3d.geodetic2ned(lat, lon, alt, frame.lat_deg, frame.lon_deg, frame.alt_m)
        assert ours == pytest.approx(tuple(float(v) for v in ref), abs=1e-5)
    n, e, d = frame.to_ned(*frame.to_geodetic(120.0, -40.0, -100.0))
    assert (n, e, d) == pytest.approx((120.0, -40.0, -100.0), abs=1e-6)


@pytest.mark.parametrize(
    "a,b", [((0, 0), (0, 100)), ((0, 0), (100, 0)), ((5, 5), (-95, 5)), ((0, 0), (0, -100))]
)
def test_cross_track_sign_and_east_west_legs(a, b):
    # a point 3 m to the right of the leg, 40 m along it
    chi = math.atan2(b[1] - a[1], b[0] - a[0])
    p = (a[0] + 40 * math.cos(chi) - 3 * math.sin(chi), a[1] + 40 * math.sin(chi) + 3 * math.cos(chi))
    xt, along = cross_track(a, b, p)
    assert xt == pytest.approx(3.0) and along == pytest.approx(40.0)


def test_cross_track_equals_paper_form_where_defined():
    a, b, p = (10.0, 2.0), (60.0, 30.0), (35.0, 10.0)
    (na, ea), (nb, eb), (n, e) = a, b, p
    # the paper's eq. (cte): distance of P from the line, by the slope of the leg (N_{n+1} != N_n)
    m = (eb - ea) / (nb - na)
    paper = abs(e - ea - m * (n - na)) / math.sqrt(1 + m * m)
    assert abs(cross_track(a, b, p)[0]) == pytest.approx(paper)


def test_vector_field_points_back_to_the_line():
    line = Line((0.0, 0.0), (0.0, 1000.0))  # due east
    on = follow_line(line, (0.0, 100.0), GAINS)
    assert on.course_rad == pytest.approx(math.pi / 2) and on.xtrack_m == pytest.approx(0.0)
    south = follow_line(line, (-50.0, 100.0), GAINS)  # right of an eastbound path: turn left (north)
    assert south.xtrack_m == pytest.approx(50.0) and south.course_rad < math.pi / 2
    assert math.pi / 2 - south.course_rad <= math.radians(60) + 1e-9


def test_turn_feed_forward_from_the_waypoints_ahead():
    radius = 32.0
    arc = [(radius * math.sin(k * 0.3), radius * (1 - math.cos(k * 0.3))) for k in range(1, 10)]
    _, curvature = path_profile(((0.0, 0.0), *arc), 25.0)
    assert curvature == pytest.approx(1 / radius, rel=0.02)
    line = Line((-100.0, 0.0), (0.0, 0.0), tuple(arc))
    far = follow_line(line, (-80.0, 0.0), GAINS, 13.5)  # 80 m before the arc: nothing yet
    near = follow_line(line, (-10.0, 0.0), GAINS, 13.5)  # 10 m before, within the 2 s lead
    assert far.roll_ff_rad == 0.0
    assert near.roll_ff_rad == pytest.approx(math.atan(13.5**2 / (9.80665 * radius)), rel=0.05)


def test_orbit_course_and_feed_forward():
    orbit = Orbit((0.0, 0.0), 60.0)
    g = follow_orbit(orbit, (60.0, 0.0), 13.5, GAINS)  # on the circle, due north of the centre
    assert g.course_rad == pytest.approx(math.pi / 2)  # clockwise: heading east
    assert g.roll_ff_rad == pytest.approx(math.atan(13.5**2 / (9.80665 * 60.0)))
    ccw = follow_orbit(Orbit((0.0, 0.0), 60.0, ccw=True), (60.0, 0.0), 13.5, GAINS)
    assert ccw.course_rad == pytest.approx(-math.pi / 2) and ccw.roll_ff_rad < 0


FRAME = LocalFrame(45.0, 8.0, 100.0)


def _wp(seq, north, east, alt=100.0, radius=10.0, cmd=16):
    lat, lon, _ = FRAME.to_geodetic(north, east, 0.0)
    return MissionItem(
        seq, 3, cmd, 0, 1, 0.0, radius, 0.0, math.nan, int(round(lat * 1e7)), int(round(lon * 1e7)), alt
    )


def _nav(items):
    out = []
    for it in items:
        n, e, _ = FRAME.to_ned(it.lat_deg, it.lon_deg, FRAME.alt_m) if it.x else (0.0, 0.0, 0.0)
        out.append(NavItem(it, n, e, it.z))
    return out


def test_navigator_waypoints_jump_speed_camera_and_completion():
    items = [
        _wp(0, 100, 0),
        MissionItem(1, 2, 178, 0, 1, 1, 15.0, -1, 0, 0, 0, 0),
        MissionItem(2, 2, 206, 0, 1, 20.0, 0, 1, 0, 0, 0, 0),
        _wp(3, 100, 100),
        MissionItem(4, 2, 177, 0, 1, 0, 1, 0, 0, 0, 0, 0),
        _wp(5, 0, 0),
    ]
    nav = Navigator()
    nav.load(_nav(items))
    ev = nav.start(0, 0.0, 0.0, 100.0)
    assert nav.seq == 0 and ev.current_changed
    reached, speeds, cams = [], [], []
    target, ev = nav.step(95.0, 0.0, 100.0, 0.0, 1.0, 10.0, 60.0)  # within 10 m of wp 0
    reached += ev.reached
    speeds.append(ev.speed_mps)
    cams.append(ev.camera_distance_m)
    assert nav.seq == 3 and reached == [0, 1, 2] and speeds == [15.0] and cams == [20.0]
    _, ev = nav.step(100.0, 101.0, 100.0, 0.0, 2.0, 10.0, 60.0)  # past wp 3: DO_JUMP back to 0 once
    assert ev.reached == [3, 4] and nav.seq == 0
    _, ev = nav.step(99.0, 0.0, 100.0, 0.0, 3.0, 10.0, 60.0)
    _, ev = nav.step(100.0, 100.0, 100.0, 0.0, 4.0, 10.0, 60.0)
    assert ev.reached == [3, 4] and nav.seq == 5  # the jump is used up
    _, ev = nav.step(0.0, 0.0, 100.0, 0.0, 5.0, 10.0, 60.0)
    assert ev.complete and nav.complete and ev.reached == [5]


def test_navigator_acceptance_radius_scales_with_the_turn():
    # ArduPilot's L1 turn distance: a waypoint the path runs straight through (a lane's start, where
    # the camera switches on) is reached at its perpendicular, a 45 deg turn at half the radius
    items = [
        _wp(0, 100, 0),
        MissionItem(1, 2, 206, 0, 1, 20.0, 0, 1, 0, 0, 0, 0),
        _wp(2, 200, 0),
        _wp(3, 300, 100),
    ]
    nav = Navigator()
    nav.load(_nav(items))
    nav.start(0, 0.0, 0.0, 100.0)
    _, ev = nav.step(95.0, 0.0, 100.0, 0.0, 1.0, 10.0, 60.0)
    assert ev.reached == [] and nav.seq == 0
    _, ev = nav.step(100.1, 0.0, 100.0, 0.0, 2.0, 10.0, 60.0)
    assert ev.reached == [0, 1] and ev.camera_distance_m == 20.0 and nav.seq == 2
    _, ev = nav.step(193.0, 0.0, 100.0, 0.0, 3.0, 10.0, 60.0)  # 7 m before a 45 deg turn: not yet
    assert ev.reached == []
    _, ev = nav.step(196.0, 0.0, 100.0, 0.0, 4.0, 10.0, 60.0)  # 4 m: within half the radius
    assert ev.reached == [2] and nav.seq == 3


def test_navigator_takeoff_and_loiter_turns():
    items = [MissionItem(0, 3, 22, 0, 1, 0, 0, 0, math.nan, 0, 0, 120.0), _wp(1, 0, 0, cmd=18, radius=0)]
    items[1] = MissionItem(1, 3, 18, 0, 1, 1.0, 0, 50.0, 0, items[1].x, items[1].y, 120.0)
    nav = Navigator()
    nav.load(_nav(items))
    nav.start(0, 0.0, -200.0, 100.0)
    target, ev = nav.step(0.0, -200.0, 100.0, 0.0, 0.0, 10.0, 60.0)
    assert nav.seq == 0 and target.alt_m == 120.0
    _, ev = nav.step(0.0, -190.0, 118.0, 0.0, 1.0, 10.0, 60.0)
    assert ev.reached == [0] and nav.seq == 1
    # one full clockwise turn on the 50 m circle
    done = False
    for k in range(0, 75):
        a = math.radians(5 * k)
        target, ev = nav.step(50 * math.cos(a), 50 * math.sin(a), 120.0, 0.0, 2.0 + k, 10.0, 60.0)
        if ev.complete:
            done = k
            break
        assert isinstance(target.path, Orbit) and target.path.radius == 50.0
    assert done in (72, 73)


def test_mission_validation_results():
    good = [_wp(0, 10, 0), _wp(1, 20, 0)]
    assert check_mission(good) == (mi.ACCEPTED, "")
    bad_lat = MissionItem(0, 3, 16, 0, 1, 0, 0, 0, 0, 950_000_000, 80_000_000, 100.0)
    assert check_mission([bad_lat])[0] == mi.INVALID_PARAM5_X
    bad_alt = MissionItem(0, 3, 16, 0, 1, 0, 0, 0, 0, 450_000_000, 80_000_000, math.nan)
    assert check_mission([bad_alt])[0] == mi.INVALID_PARAM7
    assert check_mission([MissionItem(0, 3, 84, 0, 1, 0, 0, 0, 0, 1, 1, 10)])[0] == mi.UNSUPPORTED
    assert check_mission([_wp(1, 10, 0)])[0] == mi.INVALID_SEQUENCE
    unknown_do = MissionItem(2, 2, 203, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    assert check_mission(good + [unknown_do]) == (mi.ACCEPTED, "")


def test_params_ranges_and_file_round_trip():
    p = Params()
    assert p.set("WP_RADIUS", 25) == 25.0
    with pytest.raises(ParamError, match="WP_RADIUS.*5000"):
        p.set("WP_RADIUS", 5000)
    with pytest.raises(ParamError, match="integer"):
        p.set("CTRL_TYPE", 1.5)
    with pytest.raises(ParamError, match="NOPE"):
        p.set("NOPE", 1)
    q = Params()
    problems = q.load(p.dump() + "GARBAGE\nFS_GCS_TIMEOUT 9999\n")
    assert q["WP_RADIUS"] == 25.0 and len(problems) == 2 and q["FS_GCS_TIMEOUT"] == 5.0


def test_frame_reader_survives_garbage_and_split_frames():
    enc = mav.MAVLink(None, srcSystem=1, srcComponent=51)
    sensor = enc.hil_sensor_encode(50000, *[0.5] * 13, 0x1FFF, 0).pack(enc)
    state = enc.hil_state_quaternion_encode(
        50000, [1, 0, 0, 0], 0.1, 0, 0, 453721585, 82915845, 230000, 1350, 0, 0, 1350, 1351, 0, 0, -1000
    ).pack(enc)
    corrupt = bytearray(sensor)
    corrupt[20] ^= 0xFF
    stream = b"junk\xfd\x05" + bytes(corrupt) + state + sensor
    reader = FrameReader((107, 115))
    got = []
    for i in range(0, len(stream), 7):  # arbitrary TCP segmenting
        got += reader.feed(stream[i : i + 7])
    assert [m for m, _, _ in got] == [115, 107]
    assert got[0][1][8] == 453721585 and got[0][1][15] == 1351
    assert reader.bad >= 1


def test_stream_rates_follow_sim_time_with_a_wall_cap():
    s = StreamSet()
    s.intervals = {33: 0.1}
    assert s.due(0.0, 0.0, 50.0) == [33]
    assert s.due(0.05, 0.001, 50.0) == []  # too soon on both clocks
    assert s.due(0.2, 0.005, 50.0) == []  # due on sim time, but the wall cap (20 ms) holds it
    assert s.due(0.3, 0.03, 50.0) == [33]
    assert s.due(0.3, 0.2, 50.0) == [33]  # sim time frozen: the wall clock keeps it going
    assert s.set_interval(33, -1) and s.due(10.0, 10.0, 50.0) == []


def test_mode_encodings_round_trip():
    for mode in Mode:
        assert decode_custom_mode(custom_mode(mode, Identity.ARDUPILOT), Identity.ARDUPILOT) is mode
    assert custom_mode(Mode.AUTO, Identity.PX4) == 0x04040000
    assert decode_do_set_mode(1, 4, 4, Identity.PX4) is Mode.AUTO
    assert decode_do_set_mode(1, 10, 0, Identity.ARDUPILOT) is Mode.AUTO
    assert decode_do_set_mode(1, 99, 0, Identity.ARDUPILOT) is None


def test_camera_distance_trigger():
    cam = DistanceTrigger()
    cam.set_distance(20.0)
    shots = [cam.step(0.0, float(x)) for x in range(0, 101)]
    assert sum(shots) == 6 and shots[0]  # at once, then every 20 m
    cam.set_distance(0.0)
    assert not any(cam.step(0.0, float(x)) for x in range(100, 200))


def test_estimator_recovers_alpha_and_a_steady_wind():
    from autopilot.estimator import TruthEstimator, TruthSample

    frame = LocalFrame(45.0, 8.0, 100.0)
    alpha, yaw, tas = math.radians(5.0), math.radians(30.0), 13.5
    wind = (1.0, -2.0)  # m/s north, east
    # level flight, pitch = alpha (no climb), no sideslip: air velocity along the body x-z plane
    q = (
        math.cos(yaw / 2) * math.cos(alpha / 2),
        -math.sin(yaw / 2) * math.sin(alpha / 2),
        math.cos(yaw / 2) * math.sin(alpha / 2),
        math.sin(yaw / 2) * math.cos(alpha / 2),
    )
    vel = (tas * math.cos(yaw) + wind[0], tas * math.sin(yaw) + wind[1], 0.0)
    est = TruthEstimator(seed=3)
    for k in range(200):
        sample = TruthSample(0.05 * k, q, 0.0, 0.0, 0.0, 45.0, 8.0, 200.0, vel, tas)
        out = est.update(sample, frame)
    s = out.state
    assert s.pitch_rad == pytest.approx(alpha, abs=1e-9) and s.yaw_rad == pytest.approx(yaw, abs=1e-9)
    assert out.wind_ned[:2] == pytest.approx(wind, abs=1e-6)
    assert s.alpha_rad == pytest.approx(alpha, abs=1e-6) and s.beta_rad == pytest.approx(0.0, abs=1e-6)
    assert s.airspeed_mps == pytest.approx(tas) and s.altitude_m == pytest.approx(100.0, abs=1e-6)
    noisy = TruthEstimator(seed=3, pos_sigma_m=2.0).update(sample, frame)
    again = TruthEstimator(seed=3, pos_sigma_m=2.0).update(sample, frame)
    assert noisy.state.north_m != s.north_m and noisy.state.north_m == again.state.north_m  # seeded
