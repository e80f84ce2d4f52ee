"""Metrics on a synthetic flight whose answers are known: lanes flown with a chosen offset and
altitude error, shots every trigger distance with a known attitude."""

import math

import numpy as np
import pymap3d
import pytest

from gcs.mavlink import mavlink
from gcs.report.coverage import FieldOfView, footprint, required_multiplicity
from gcs.report.metrics import Survey, analyse
from gcs.report.telemetry import extract
from tests.gcs.gcs_testutil import received

HOME = (45.372833, 8.292861, 130.0)
ALT = 100.0
SPEED = 13.5


def _ll(e, n):
    lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, *HOME)
    return float(lat), float(lon)


def _wp(seq, e, n, alt=ALT):
    lat, lon = _ll(e, n)
    return mavlink.MAVLink_mission_item_int_message(
        1,
        1,
        seq,
        3,
        16,
        int(seq == 0),
        1,
        0,
        0,
        0,
        math.nan,
        int(round(lat * 1e7)),
        int(round(lon * 1e7)),
        alt,
        0,
    )


def _do(seq, command, p1, p2=0.0):
    return mavlink.MAVLink_mission_item_int_message(1, 1, seq, 2, command, 0, 1, p1, p2, -1, 0, 0, 0, 0.0, 0)


def _mission():
    """Three east-west lanes at north 10, 30, 50 m from east 0 to 100, joined by plain legs."""
    items, seq = [], 0
    for lane, n in enumerate((10.0, 30.0, 50.0)):
        e0, e1 = (0.0, 100.0) if lane % 2 == 0 else (100.0, 0.0)
        items += [_wp(seq, e0, n), _do(seq + 1, 206, 10.0), _wp(seq + 2, e1, n), _do(seq + 3, 206, 0.0)]
        seq += 4
    return [_do(0, 178, 0, SPEED)] + [
        type(m)(*[getattr(m, f) if f != "seq" else m.seq + 1 for f in m.fieldnames]) for m in items
    ]


def _flight_messages(offset=0.5, alt_error=2.0, roll=0.0, speed_error=0.3):
    """Messages of a vehicle flying the lanes with ``offset`` m right of track, ``alt_error`` m high."""
    mission = _mission()
    msgs = [received(mavlink.MAVLink_heartbeat_message(1, 3, 129, 10, 4, 3))]
    gcs = [mavlink.MAVLink_mission_count_message(1, 1, len(mission), 0)] + mission
    msgs += [received(m, 255, 190) for m in gcs]
    msgs.append(received(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)))
    msgs.append(
        received(
            mavlink.MAVLink_home_position_message(
                int(HOME[0] * 1e7), int(HOME[1] * 1e7), int(HOME[2] * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0, 0
            )
        )
    )
    t = 0.0
    lanes = [(0.0, 100.0, 10.0, 3), (100.0, 0.0, 30.0, 7), (0.0, 100.0, 50.0, 11)]
    img = 0
    for k, (e0, e1, n, end_seq) in enumerate(lanes):
        direction = 1.0 if e1 > e0 else -1.0
        yaw = math.pi / 2 if direction > 0 else -math.pi / 2
        state = 3
        msgs.append(received(mavlink.MAVLink_mission_current_message(end_seq, 13, state, 1)))
        next_shot = e0
        for e in np.arange(e0, e1 + direction * 1e-9, direction * SPEED * 0.1):
            right = -direction  # right of an eastbound track is south
            lat, lon = _ll(float(e), n + right * offset)
            ms = int(round(t * 1000))
            msgs.append(
                received(
                    mavlink.MAVLink_global_position_int_message(
                        ms,
                        int(round(lat * 1e7)),
                        int(round(lon * 1e7)),
                        int((HOME[2] + ALT + alt_error) * 1000),
                        int((ALT + alt_error) * 1000),
                        0,
                        int(direction * SPEED * 100),
                        0,
                        9000,
                    )
                )
            )
            msgs.append(received(mavlink.MAVLink_attitude_message(ms, roll, 0.0, yaw, 0, 0, 0)))
            msgs.append(
                received(
                    mavlink.MAVLink_vfr_hud_message(SPEED + speed_error, SPEED, 90, 50, ALT + alt_error, 0)
                )
            )
            if (e - next_shot) * direction >= -1e-6:
                msgs.append(
                    received(
                        mavlink.MAVLink_camera_feedback_message(
                            int(t * 1e6),
                            1,
                            0,
                            img,
                            int(round(lat * 1e7)),
                            int(round(lon * 1e7)),
                            0,
                            ALT + alt_error,
                            math.degrees(roll),
                            0.0,
                            math.degrees(yaw),
                            0,
                            0,
                        )
                    )
                )
                img += 1
                next_shot += direction * 10.0
            t += 0.1
        del k
    msgs.append(received(mavlink.MAVLink_mission_current_message(12, 13, 5, 1)))
    return msgs


FIELD = [_ll(0, 0), _ll(95, 0), _ll(95, 60), _ll(0, 60)]  # eastbound shots image -8..98, westbound 2..108
FOV = FieldOfView.from_footprint(side_m=22.2, front_m=16.0, altitude_m=ALT)


def test_extract_finds_vehicle_mission_and_shots():
    flight = extract(_flight_messages())
    assert flight.vehicle == (1, 1)
    assert len(flight.mission) == 13 and flight.mission[0].command == 178
    assert len(flight.triggers) == 30
    assert flight.start_t == 0.0 and flight.end_t is not None


def test_lane_cte_alt_and_speed_errors_are_the_flown_offsets():
    an = analyse(
        extract(_flight_messages(offset=0.5, alt_error=2.0, speed_error=0.3)), Survey(FIELD, FOV, 0.1, 0.1)
    )
    s = an.summary
    assert s["lanes"] == 3 and s["lanes_flown"] == 3
    assert s["cte_lane_rms_m"] == pytest.approx(0.5, abs=0.02)
    assert s["cte_lane_max_m"] == pytest.approx(0.5, abs=0.02)
    assert s["err_h_rms_m"] == pytest.approx(2.0, abs=0.01)
    assert s["err_v_rms_mps"] == pytest.approx(0.3, abs=1e-4)
    signs = {np.sign(np.nanmean(an.cte[an.on_lane]))}
    assert signs == {1.0}, "right of track is positive whatever the lane direction"


def test_coverage_full_when_on_track_and_holes_when_banked():
    level = analyse(extract(_flight_messages(offset=0.0, alt_error=0.0)), Survey(FIELD, FOV, 0.1, 0.1))
    assert level.summary["coverage_pct"] > 99.0
    # 10 deg of bank shifts every footprint ~17.6 m sideways: the southern edge goes unseen
    banked = analyse(
        extract(_flight_messages(offset=0.0, alt_error=0.0, roll=math.radians(10))),
        Survey(FIELD, FOV, 0.1, 0.1),
    )
    assert banked.summary["coverage_pct"] < level.summary["coverage_pct"] - 10


def test_footprint_geometry():
    level = footprint(0.0, 0.0, 100.0, 0.0, 0.0, 0.0, FOV)
    assert np.ptp(level[:, 0]) == pytest.approx(22.2) and np.ptp(level[:, 1]) == pytest.approx(16.0)
    rolled = footprint(0.0, 0.0, 100.0, math.radians(10), 0.0, 0.0, FOV)
    # rolling right (positive) points the camera to the left of a northbound aircraft: west
    assert rolled[:, 0].mean() == pytest.approx(-100 * math.tan(math.radians(10)), rel=0.05)
    assert footprint(0.0, 0.0, 100.0, math.radians(85), 0.0, 0.0, FOV) is None


@pytest.mark.parametrize("f, s, k", [(0.1, 0.1, 1), (0.5, 0.5, 4), (0.7, 0.7, 9), (0.0, 0.0, 1)])
def test_required_multiplicity(f, s, k):
    assert required_multiplicity(f, s) == k
