"""Pure parts of the scripting GCS: URLs, mode tables, parameter encoding, mission transfer logic."""

import math

import pytest

from gcs.client.mission_transfer import MissionUpload, Target
from gcs.client.modes import UnknownMode, mode_name, mode_number
from gcs.client.params import ParamListCollector, decode, encode
from gcs.client.urls import BadUrl, parse_url
from gcs.mavlink import mavlink
from tests.gcs.gcs_testutil import received

TARGET = Target(1, 1, 255, 190)


@pytest.mark.parametrize(
    "url, device",
    [
        ("udpin://0.0.0.0:14550", "udpin:0.0.0.0:14550"),
        ("udpin:127.0.0.1:0", "udpin:127.0.0.1:0"),
        ("udpout://127.0.0.1:14580", "udpout:127.0.0.1:14580"),
        ("tcp://localhost:5760", "tcp:localhost:5760"),
        ("tcpin://:5760", "tcpin:127.0.0.1:5760"),
        ("udp://:14540", "udpin:127.0.0.1:14540"),
    ],
)
def test_urls(url, device):
    assert parse_url(url).device == device


def test_serial_url():
    dev = parse_url("serial:///dev/ttyUSB0:57600")
    assert (dev.device, dev.baud) == ("/dev/ttyUSB0", 57600)


@pytest.mark.parametrize(
    "bad", ["14550", "carrier:1.2.3.4:5", "udpin:host:port", "udpin:1.2.3.4:99999", "serial:/dev/ttyS0"]
)
def test_bad_urls_name_the_value(bad):
    with pytest.raises(BadUrl, match=bad.replace("/", ".")[:5]):
        parse_url(bad)


def test_modes_both_identities():
    assert mode_number("auto", 3) == 10 and mode_number("RTL", 3) == 11
    assert mode_number("AUTO", 12) == 0x04040000 and mode_number("MISSION", 12) == 0x04040000
    assert mode_name(12, 3) == "LOITER" and mode_name(0x05040000, 12) == "RTL"
    assert mode_name(99, 3) == "MODE(99)"
    with pytest.raises(UnknownMode, match="HOVER"):
        mode_number("HOVER", 3)


def test_param_encodings():
    int32 = mavlink.MAV_PARAM_TYPE_INT32
    real = mavlink.MAV_PARAM_TYPE_REAL32
    assert encode(7, int32, 3) == 7.0 and decode(7.0, int32, 3) == 7
    wire = encode(7, int32, 12)
    assert wire != 7.0 and decode(wire, int32, 12) == 7
    assert decode(0.25, real, 3) == 0.25
    with pytest.raises(ValueError, match="2.5"):
        encode(2.5, int32, 3)


def test_param_collector_tracks_missing():
    col = ParamListCollector(3)
    for index in (0, 2):
        col.add(received(mavlink.MAVLink_param_value_message(f"P{index}".encode(), index, 9, 3, index)))
    assert col.missing() == [1] and not col.complete
    col.add(received(mavlink.MAVLink_param_value_message(b"P1", 1.5, 9, 3, 1)))
    assert col.complete and col.values() == {"P0": 0.0, "P1": 1.5, "P2": 2.0}


def _items(n):
    return [
        mavlink.MAVLink_mission_item_int_message(
            0, 0, i, 3, 16, int(i == 0), 1, 0, 0, 0, math.nan, 453728330 + i, 82928610, 100.0, 0
        )
        for i in range(n)
    ]


def _request(seq):
    return received(mavlink.MAVLink_mission_request_int_message(255, 190, seq, 0))


def test_upload_follows_requests_and_needs_the_ack():
    up = MissionUpload(_items(3), TARGET)
    first = up.start(0.0)
    assert first[0].get_type() == "MISSION_COUNT" and first[0].count == 3
    for seq in range(3):
        out = up.on_message(_request(seq), 0.1)
        assert out[0].get_type() == "MISSION_ITEM_INT" and out[0].seq == seq and out[0].x == 453728330 + seq
    assert not up.done
    up.on_message(received(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 0.2)
    assert up.done and up.error is None


def test_upload_reports_the_vehicle_refusal_by_name():
    up = MissionUpload(_items(1), TARGET)
    up.start(0.0)
    up.on_message(_request(0), 0.1)
    up.on_message(received(mavlink.MAVLink_mission_ack_message(255, 190, 2, 0)), 0.2)
    assert up.done and "UNSUPPORTED_FRAME" in up.error


def test_upload_ignores_other_systems_and_other_mission_types():
    up = MissionUpload(_items(1), TARGET)
    up.start(0.0)
    assert up.on_message(received(mavlink.MAVLink_mission_request_int_message(255, 190, 0, 0), 7), 0.1) == []
    assert up.on_message(received(mavlink.MAVLink_mission_request_int_message(255, 190, 0, 1)), 0.1) == []
    assert up.on_message(received(mavlink.MAVLink_mission_request_int_message(9, 9, 0, 0)), 0.1) == []
