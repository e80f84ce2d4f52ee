"""The vehicle's mission timers and its cooperation with a client that sends one requested item at a
time and keeps one position (MAVSDK's MissionRaw): re-requests follow the measured round trip and
always fire, a client moved back by a late request is walked forward, copies made by the radio cost
no extra request, ACCEPTED is repeated until the client starts something new, and a download is
answered with copies and the next item, pushed again when the next request does not come."""

from __future__ import annotations

import math

import pytest

from autopilot.mavlink.mission import (
    AHEAD_COPIES,
    DOWNLOAD_COPIES,
    DOWNLOAD_IDLE_S,
    FINAL_ACKS,
    FIRST_ARRIVALS,
    MAX_COPIES,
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


def _run_timer(proto, start: float, stop: float) -> list[tuple[float, int]]:
    """(time, seq) of every request the timer sends from ``start`` to ``stop`` (10 ms steps)."""
    sent, now = [], start
    while now < stop:
        now = round(now + 0.01, 6)
        sent += [(now, seq) for seq in _requests(proto.poll(now))]
    return sent


def test_a_client_moved_back_by_a_late_request_is_walked_forward_in_order():
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 4, 0)), *GCS, 255, 0.0)
    for seq, now in ((0, 0.2), (1, 0.4), (2, 0.8)):
        # first requests go in copies (more as the copies this client leaves unanswered count as lost)
        asked = _requests(proto.handle(_item(seq), *GCS, 255, now))
        assert len(asked) >= 2 and set(asked) == {seq + 1}
    # a late copy of our request for 1 reached the client: it sent 1 again and now stands at 2,
    # ignoring a request for 3; ask for 2 (which we hold) to walk it to 3, then for 3, spaced so
    # that they arrive in this order
    assert proto.handle(_item(1), *GCS, 255, 0.85) == []  # the last request is too recent
    walk = _run_timer(proto, 0.85, 1.6)
    assert [seq for _, seq in walk] == [2, 3]
    pace = proto._pace(GCS + (255,))
    assert walk[0][0] >= 0.8 + pace - 1e-9 and walk[1][0] - walk[0][0] >= pace - 1e-9
    proto.handle(_item(2), *GCS, 255, 1.7)
    replies = proto.handle(_item(3), *GCS, 255, 1.9)
    replies += [r for t in range(200, 400) for r in proto.poll(t / 100)]  # no late request left
    assert _acks(replies)[:1] == [mav.MAV_MISSION_ACCEPTED]
    assert [it.seq for it in proto.store.items] == [0, 1, 2, 3]


def test_a_timer_round_asks_for_the_position_and_the_one_after_it_in_order():
    """Our request for 1 or its answer was lost: the client stands at 1 or at 2. A request for 1
    then 2 arriving in this order ends at a request at its position either way."""
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 5, 0)), *GCS, 255, 0.0)
    proto.handle(_item(0), *GCS, 255, 0.2)
    rounds = _run_timer(proto, 0.2, 0.2 + 2 * partner_timer().max_s)
    assert [seq for _, seq in rounds[:2]] == [1, 2]
    assert rounds[1][0] - rounds[0][0] >= proto._pace(GCS + (255,)) - 1e-9


def test_first_requests_go_in_more_copies_the_more_the_partner_loses():
    """About FIRST_ARRIVALS copies reach the client whatever the loss: it counts those it answers."""
    key = GCS + (255,)
    copies = {}
    for loss in (0.0, 0.3, 0.5, 0.9):
        proto = _protocol()
        proto._count_traffic(key, requests=1000, items=round(1000 * (1 - loss) ** 2))
        copies[loss] = proto._first_copies(key)
    assert copies == {0.0: 2, 0.3: 3, 0.5: 4, 0.9: MAX_COPIES}
    assert copies[0.3] * 0.7 == pytest.approx(FIRST_ARRIVALS, abs=0.5)
    assert _protocol()._first_copies(key) == 2  # before any exchange: a 20 % loss is assumed


def test_the_radios_copy_of_an_item_asks_nothing_more():
    proto = _protocol()
    proto.handle(_sent(mav.MAVLink_mission_count_message(1, 1, 3, 0)), *GCS, 255, 0.0)
    first = _item(0)
    assert _requests(proto.handle(first, *GCS, 255, 0.2)) == [1] * 2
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


def test_a_download_request_gets_copies_and_the_next_items_and_a_repeat_is_harmless(stored):
    answer = [0] * DOWNLOAD_COPIES + [1] * AHEAD_COPIES + [2] * AHEAD_COPIES
    request = _sent(mav.MAVLink_mission_request_int_message(1, 1, 0, 0))
    assert _items(stored.handle(request, *GCS, 255, 0.0)) == answer
    assert _items(stored.handle(request, *GCS, 255, 0.1)) == answer
    last = _sent(mav.MAVLink_mission_request_int_message(1, 1, 2, 0))
    assert _items(stored.handle(last, *GCS, 255, 0.2)) == [2] * DOWNLOAD_COPIES


def test_the_count_goes_again_until_the_first_request_and_the_first_item_waits_for_it(stored):
    """MAVSDK asks the list a few times only; a COUNT reaching it after an item restarts its
    download on top of the items it kept, so no COUNT may follow the first item on the air."""
    listing = _sent(mav.MAVLink_mission_request_list_message(1, 1, 0))
    assert [r.msg.count for r in stored.handle(listing, *GCS, 255, 0.0)] == [3]
    counts = [
        t / 100 for t in range(1, 300) for r in stored.poll(t / 100) if r.msg.get_type() == "MISSION_COUNT"
    ]
    assert len(counts) >= 2 and counts[0] == pytest.approx(partner_timer().initial_s, abs=0.011)
    request = _sent(mav.MAVLink_mission_request_int_message(1, 1, 0, 0))
    assert stored.handle(request, *GCS, 255, counts[-1] + 0.1) == []  # our last COUNT may be on its way
    later = {t / 100: _items(stored.poll(t / 100)) for t in range(300, 600)}
    first = min(t for t, items in later.items() if items)
    assert first >= counts[-1] + partner_timer().initial_s - 0.011 and later[first][0] == 0
    assert not [
        r for t in range(300, 2000) for r in stored.poll(t / 100) if r.msg.get_type() == "MISSION_COUNT"
    ]


def test_a_download_pushes_from_the_highest_request_reaching_further_until_the_partner_is_silent(stored):
    stored.store.replace([wp(seq, 100.0 * (seq + 1), 0.0) for seq in range(12)])
    for seq in (1, 0):  # a late copy of the request for 0 does not move the pushes back
        stored.handle(_sent(mav.MAVLink_mission_request_int_message(1, 1, seq, 0)), *GCS, 255, 0.0)
    pushed = [_items(stored.poll(t / 100)) for t in range(1, 2000)]
    pushed = [p for p in pushed if p]
    assert len(pushed) >= 3
    assert all(p[0] == 1 for p in pushed)
    reach = [max(p) for p in pushed]
    assert reach == sorted(reach) and reach[-1] > reach[0]  # each push reaches one further
    assert not any(_items(stored.poll(t / 100)) for t in range(int(100 * DOWNLOAD_IDLE_S) + 1, 2500))
    # a new request or the final ACK ends them
    stored.handle(_sent(mav.MAVLink_mission_request_int_message(1, 1, 2, 0)), *GCS, 255, 30.0)
    stored.handle(_sent(mav.MAVLink_mission_ack_message(1, 1, 0, 0)), *GCS, 255, 30.1)
    assert not any(_items(stored.poll(30.0 + t / 10)) for t in range(2, 100))
