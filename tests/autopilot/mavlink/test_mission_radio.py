"""The vehicle's mission timers and its cooperation with a client that sends one requested item at a
time and keeps one position (MAVSDK's MissionRaw): re-requests follow the measured round trip and
always fire, a client moved back by a late request is walked forward, copies made by the radio cost
no extra request, ACCEPTED is repeated until the client starts something new, and a download is
answered with copies and the next item, pushed again when the next request does not come."""

from __future__ import annotations

import math

import pytest

from autopilot.mavlink.mission import (
    DOWNLOAD_PUSHES,
    FINAL_ACKS,
    UPLOAD_IDLE_S,
    MissionProtocol,
    partner_timer,
)
from autopilot.mission.store import MissionStore
from mavwire.dialect import mav
from tests.autopilot.mission_items import wp

GCS = ("gcs", 0)
SENDER = mav.MAVLink(None, srcSystem=245, srcComponent=190)


def _protocol():
    return MissionProtocol(MissionStore(None), lambda seq: seq, lambda text: None)


def _sent(msg):
    """``msg`` as the ground station's next packet: numbered as MAVLink.send numbers them."""
    parsed = mav.MAVLink(None).parse_buffer(msg.pack(SENDER))[0]
    SENDER.seq = (SENDER.seq + 1) % 256
    return parsed


def _item(seq):
    return _sent(wp(seq, 100.0 * (seq + 1), 0.0).to_message(1, 1))


def _requests(replies):
    return [r.msg.seq for r in replies if r.msg.get_type() == "MISSION_REQUEST_INT"]


def _acks(replies):
    return [r.msg.type for r in replies if r.msg.get_type() == "MISSION_ACK"]


def test_round_trip_timeout_adapts_with_a_floor_a_gentle_backoff_and_a_cap():
    rtt = partner_timer()
    assert rtt.backed_off(0) == partner_timer().initial_s
    for sample in [0.30, 0.40, 0.35, 0.32, 0.38] * 10:
        rtt.sample(sample)
    assert 0.6 < rtt.backed_off(0) < 1.0  # about twice the mean: the answer is not cut short
    assert rtt.backed_off(3) > rtt.backed_off(0)
    assert rtt.backed_off(1000) <= partner_timer().max_s  # backed off, never unbounded
    rtt.sample(math.nan)
    rtt.sample(-1.0)
    assert rtt.samples == 50
    fast = partner_timer()
    for _ in range(20):
        fast.sample(0.001)
    assert fast.backed_off(0) == partner_timer().min_s


def test_a_silent_partner_is_asked_again_at_bounded_intervals_until_the_upload_is_abandoned():
    proto = _protocol()
    assert _requests(proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 3, 0)), *GCS, 255, 0.0)) == [
        0
    ]
    times, now, acks = [], 0.0, []
    while now < UPLOAD_IDLE_S + 1.0:
        now += 0.01
        replies = proto.poll(now)
        if _requests(replies):
            times.append(now)
        acks += _acks(replies)
    gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
    assert len(times) > 5 and max(gaps) <= partner_timer().max_s + 0.02
    assert acks == [mav.MAV_MISSION_ERROR]


def test_a_client_moved_back_by_a_late_request_is_walked_forward():
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 4, 0)), *GCS, 255, 0.0)
    assert _requests(proto.handle(_item(0), *GCS, 255, 0.2)) == [1, 1]  # first requests go twice
    assert _requests(proto.handle(_item(1), *GCS, 255, 0.4)) == [2, 2]
    # a late copy of our request for 1 reached the client: it sent 1 again and now stands at 2,
    # ignoring a request for 3; ask for 2 (which we hold) to walk it to 3
    proto.handle(_item(2), *GCS, 255, 0.5)
    assert _requests(proto.handle(_item(1), *GCS, 255, 0.6)) == [2, 2]
    # our request for 3 before it stepped back may still arrive: the timer asks for 3 again
    proto.handle(_item(2), *GCS, 255, 0.7)
    assert 3 in _requests(proto.poll(0.5 + partner_timer().backed_off(1000)))
    replies = proto.handle(_item(3), *GCS, 255, 1.7)
    assert _acks(replies) == [mav.MAV_MISSION_ACCEPTED]
    assert [it.seq for it in proto.store.items] == [0, 1, 2, 3]


def test_the_radios_copy_of_an_item_asks_nothing_more():
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 3, 0)), *GCS, 255, 0.0)
    first = _item(0)
    assert _requests(proto.handle(first, *GCS, 255, 0.2)) == [1, 1]
    assert proto.handle(first, *GCS, 255, 0.25) == []  # the same packet again: the radio's copy


def test_accepted_is_said_again_to_a_sequential_client_until_it_starts_something_new():
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 2, 0)), *GCS, 255, 0.0)
    proto.handle(_item(0), *GCS, 255, 0.1)
    assert _acks(proto.handle(_item(1), *GCS, 255, 0.2)) == [mav.MAV_MISSION_ACCEPTED]
    acks, now = 1, 0.2
    while now < 20.0:
        now += 0.05
        acks += len(_acks(proto.poll(now)))
    assert acks == FINAL_ACKS
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 2, 0)), *GCS, 255, 0.0)
    proto.handle(_item(0), *GCS, 255, 0.1)
    proto.handle(_item(1), *GCS, 255, 0.2)
    proto.handle(_sent(mav.MAVLink_mission_request_list_message(1, 1, 0)), *GCS, 255, 0.3)
    assert not any(_acks(proto.poll(t / 10)) for t in range(4, 200))


def test_a_window_client_gets_no_repeated_accepted():
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 3, 0)), *GCS, 255, 0.0)
    proto.handle(_item(1), *GCS, 255, 0.1)  # sent ahead of our request: a window client
    proto.handle(_item(2), *GCS, 255, 0.1)
    assert _acks(proto.handle(_item(0), *GCS, 255, 0.2)) == [mav.MAV_MISSION_ACCEPTED]
    assert not any(_acks(proto.poll(t / 10)) for t in range(3, 200))


@pytest.fixture
def stored():
    proto = _protocol()
    proto.store.replace([wp(seq, 100.0 * (seq + 1), 0.0) for seq in range(3)])
    return proto


def _items(replies):
    return [r.msg.seq for r in replies if r.msg.get_type() == "MISSION_ITEM_INT"]


def test_a_download_request_gets_copies_and_the_next_item_and_a_repeat_is_harmless(stored):
    request = _sent(mav.MAVLink_mission_request_int_message(1, 1, 0, 0))
    assert _items(stored.handle(request, *GCS, 255, 0.0)) == [0, 0, 1]
    assert _items(stored.handle(request, *GCS, 255, 0.1)) == [0, 0, 1]
    last = _sent(mav.MAVLink_mission_request_int_message(1, 1, 2, 0))
    assert _items(stored.handle(last, *GCS, 255, 0.2)) == [2, 2]
    assert [
        r.msg.count
        for r in stored.handle(_sent(mav.MAVLink_mission_request_list_message(1, 1, 0)), *GCS, 255, 0.3)
    ] == [3]  # once: MAVSDK restarts its download on every count


def test_a_download_pushes_the_latest_items_again_a_few_times_when_no_request_follows(stored):
    stored.handle(_sent(mav.MAVLink_mission_request_int_message(1, 1, 1, 0)), *GCS, 255, 0.0)
    pushed = [_items(stored.poll(t / 100)) for t in range(1, 2000)]
    pushed = [p for p in pushed if p]
    assert pushed == [[1, 1, 2]] * DOWNLOAD_PUSHES
    # a new request or the final ACK ends it
    stored.handle(_sent(mav.MAVLink_mission_request_int_message(1, 1, 2, 0)), *GCS, 255, 20.0)
    stored.handle(_sent(mav.MAVLink_mission_ack_message(1, 1, 0, 0)), *GCS, 255, 20.1)
    assert not any(_items(stored.poll(20.0 + t / 10)) for t in range(2, 100))
