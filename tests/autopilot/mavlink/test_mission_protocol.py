"""The vehicle's side of the mission upload over a bad radio: items kept in any order, gaps asked for
again, duplicates harmless, a second ground station refused while one uploads, and a stalled upload
abandoned without touching the stored mission."""

from __future__ import annotations

from autopilot.mavlink.mission import UPLOAD_IDLE_S, MissionProtocol
from autopilot.mission.store import MissionStore
from mavwire.dialect import mav
from tests.autopilot.mission_items import wp

GCS_A, GCS_B = ("a", 0), ("b", 0)


def _protocol():
    texts: list[str] = []
    return MissionProtocol(MissionStore(None), lambda seq: seq, texts.append), texts


def _item(seq):
    return wp(seq, 100.0 * (seq + 1), 0.0).to_message(1, 1)


def _kinds(replies):
    return [(r.msg.get_type(), getattr(r.msg, "seq", getattr(r.msg, "type", None))) for r in replies]


def _count(n):
    return mav.MAVLink_mission_count_message(1, 1, n, 0)


def test_items_arriving_out_of_order_and_twice_make_the_mission():
    proto, _ = _protocol()
    assert _kinds(proto.handle(_count(4), GCS_A, 255, 190, 0.0)) == [("MISSION_REQUEST_INT", 0)]
    # 0 lost; 1 and 2 sent ahead: kept, no new request while 0 is still asked for
    assert proto.handle(_item(1), GCS_A, 255, 190, 0.1) == []
    assert proto.handle(_item(2), GCS_A, 255, 190, 0.1) == []
    proto.handle(_item(2), GCS_A, 255, 190, 0.15)  # a duplicate is harmless
    # the timer asks for the gap below the highest item received
    assert ("MISSION_REQUEST_INT", 0) in _kinds(proto.poll(0.7))
    assert _kinds(proto.handle(_item(0), GCS_A, 255, 190, 0.8)) == [("MISSION_REQUEST_INT", 3)]
    replies = proto.handle(_item(3), GCS_A, 255, 190, 0.9)
    assert replies[0].msg.get_type() == "MISSION_ACK" and replies[0].msg.type == mav.MAV_MISSION_ACCEPTED
    assert [it.seq for it in proto.store.items] == [0, 1, 2, 3]
    # our ACK lost: any item of the finished upload gets it again
    again = proto.handle(_item(1), GCS_A, 255, 190, 1.0)
    assert again[0].msg.get_type() == "MISSION_ACK" and again[0].msg.type == mav.MAV_MISSION_ACCEPTED


def test_a_second_ground_station_is_refused_while_one_uploads():
    proto, texts = _protocol()
    proto.handle(_count(3), GCS_A, 255, 190, 0.0)
    proto.handle(_item(0), GCS_A, 255, 190, 0.1)
    refused = proto.handle(_count(2), GCS_B, 254, 190, 0.2)
    assert refused[0].msg.get_type() == "MISSION_ACK" and refused[0].msg.type == mav.MAV_MISSION_DENIED
    assert any("another ground station" in t for t in texts)
    proto.handle(_item(1), GCS_A, 255, 190, 0.3)
    proto.handle(_item(2), GCS_A, 255, 190, 0.4)
    assert len(proto.store.items) == 3  # the first upload finished undisturbed


def test_a_stalled_upload_is_abandoned_and_the_stored_mission_kept():
    proto, _ = _protocol()
    proto.handle(_count(2), GCS_A, 255, 190, 0.0)
    proto.handle(_item(0), GCS_A, 255, 190, 0.1)
    proto.handle(_item(1), GCS_A, 255, 190, 0.2)
    stored = proto.store.items
    proto.handle(_count(3), GCS_A, 255, 190, 1.0)
    proto.handle(_item(0), GCS_A, 255, 190, 1.1)
    assert not any(r.msg.get_type() == "MISSION_ACK" for r in proto.poll(1.1 + UPLOAD_IDLE_S / 2))
    gave_up = proto.poll(1.1 + UPLOAD_IDLE_S + 0.1)
    assert gave_up[0].msg.get_type() == "MISSION_ACK" and gave_up[0].msg.type == mav.MAV_MISSION_ERROR
    assert proto.store.items == stored
