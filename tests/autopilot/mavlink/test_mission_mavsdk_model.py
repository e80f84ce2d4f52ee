"""The vehicle's mission upload against a faithful model of MAVSDK's upload state machine, through the
seeded lossy radio of :mod:`gcs.radio` (pure: simulated time, no sockets).

MAVSDK's MissionRaw (``UploadWorkItem`` in src/mavsdk/core/mavlink_mission_transfer_client.cpp, the
code in MAVSDK-Python 4.x) keeps one position, ``next``, and one count of re-sends, ``retries`` (5 at
most): a MISSION_REQUEST_INT for ``next`` resets the count and sends that item; one below ``next``
(by any distance) fails the upload if the count is used up, else sends that item, moves ``next`` to
the one after it and counts one; one above is ignored (its timer is not refreshed); each of its
timeouts without a request counts one (its transfer timeout: 0.5 s by default, 3 s as
benchmarks/radio_transfer.py sets it for a radio); MISSION_ACK ACCEPTED is a success only if the
last item it sent was the last one. A sent item counts one too, so after a reset four re-sends are
answered and the fifth request below fails the upload. A radio's copy of a request is one more
request: below ``next`` by the time it arrives, so it counts one. The model here is that logic line
by line, so that the vehicle's request schedule can be checked against it over thousands of
simulated packets in a second; test_mavsdk_upload_client.py checks the model against the real
client on scripted requests, and the real client through the real proxy is
``tests/gcs/test_mavsdk_radio.py`` and ``benchmarks/radio_transfer.py``.

At 50 % loss each way no schedule found completes most long uploads (mavsdk_upload_bounds.py): the
vehicle cannot tell which of its requests MAVSDK answered (it sees a quarter of the answers), and
even a vehicle told MAVSDK's exact state half a second or one second late fails about one upload
in eight or in four.
"""

from __future__ import annotations

import heapq

import pytest

from autopilot.mavlink.mission import MissionProtocol
from autopilot.mission.store import MissionStore
from gcs.radio import DOWN, UP, RadioModel, RadioSettings
from mavwire.dialect import mav
from tests.autopilot.mission_items import wp

#: MAVSDK's ``retries`` constant of its mission transfers
RETRIES = 5


class MavsdkUpload:
    """MAVSDK's UploadWorkItem: messages in, messages out, the caller's clock (s)."""

    def __init__(self, items: list, timeout_s: float):
        self.items, self.timeout_s = items, timeout_s
        self.next = 0
        self.retries = 0
        self.step = "count"
        self.deadline = 0.0
        self.result: str | None = None
        self.packet = 0  # its MAVLink packet sequence
        self.processed: list[int] = []  # the requests it answered, in order

    def _numbered(self, msg):
        msg._header = mav.MAVLink_header(msg.id, seq=self.packet, srcSystem=245, srcComponent=190)
        self.packet = (self.packet + 1) % 256
        return msg

    def _count(self):
        self.retries += 1
        return self._numbered(mav.MAVLink_mission_count_message(1, 1, len(self.items), 0))

    def start(self, now: float) -> list:
        self.deadline = now + self.timeout_s
        return [self._count()]

    def on_request(self, seq: int, now: float) -> list:
        if self.result is not None:
            return []
        self.step = "items"
        if self.next < seq:
            return []  # "sequence incorrect": ignored, its timer not refreshed
        if self.next > seq:
            if self.retries >= RETRIES:
                self.result = "retries exceeded"
                return []
        else:
            self.retries = 0
        self.deadline = now + self.timeout_s
        self.next = seq
        self.processed.append(seq)
        item = self._numbered(self.items[seq].to_message(1, 1))
        self.next += 1
        self.retries += 1
        return [item]

    def on_ack(self, result: int) -> None:
        if self.result is None:
            ok = result == mav.MAV_MISSION_ACCEPTED and self.next == len(self.items)
            self.result = "ok" if ok else f"ack {result} at next {self.next}"

    def on_timer(self, now: float) -> list:
        if self.result is not None or now < self.deadline:
            return []
        if self.retries >= RETRIES:
            self.result = "timeout"
            return []
        self.deadline = now + self.timeout_s
        if self.step == "count":
            return [self._count()]
        self.retries += 1
        return []

    def heartbeat(self) -> None:
        self.packet = (self.packet + 1) % 256  # its 1 Hz HEARTBEAT takes a packet number too


def upload(items, settings: RadioSettings, seed: int, timeout_s: float = 3.0, limit_s: float = 300.0):
    """One MAVSDK upload of ``items`` to a fresh vehicle through the radio; returns (client, vehicle
    protocol, simulated seconds). The vehicle is polled every 5 ms as autopilot/loop.py does."""
    vehicle = MissionProtocol(MissionStore(None), lambda seq: seq, lambda text: None)
    client = MavsdkUpload(items, timeout_s)
    radio = RadioModel(settings, seed)
    flight: list = []
    order = 0

    def send(direction, msgs, now):
        nonlocal order
        for msg in msgs:
            for delay in radio.delays(direction):
                order += 1
                heapq.heappush(flight, (now + delay, order, direction, msg))

    now, next_heartbeat = 0.0, 1.0
    send(UP, client.start(now), now)
    while client.result is None and now < limit_s:
        now = round(now + 0.005, 6)
        while flight and flight[0][0] <= now:
            _, _, direction, msg = heapq.heappop(flight)
            if direction == UP:
                send(DOWN, [r.msg for r in vehicle.handle(msg, "gcs", 245, 190, now)], now)
            elif msg.get_type() == "MISSION_REQUEST_INT":
                send(UP, client.on_request(msg.seq, now), now)
            elif msg.get_type() == "MISSION_ACK":
                client.on_ack(msg.type)
        send(UP, client.on_timer(now), now)
        if now >= next_heartbeat:
            next_heartbeat += 1.0
            client.heartbeat()
        send(DOWN, [r.msg for r in vehicle.poll(now)], now)
    return client, vehicle, now


def _mission(n):
    return [wp(seq, 100.0 * (seq + 1), 0.0) for seq in range(n)]


def _key(items):
    return [(it.seq, it.command, it.x, it.y) for it in items]


def test_the_model_counts_re_sends_and_timeouts_as_mavsdk_does():
    items = _mission(3)
    client = MavsdkUpload(items, timeout_s=1.0)
    client.start(0.0)
    assert [m.seq for m in client.on_request(0, 0.1)] == [0]  # the next one: count reset, then one
    assert client.on_request(2, 0.2) == []  # above its position: ignored
    for n in range(RETRIES - 1):
        assert [m.seq for m in client.on_request(0, 0.3 + n / 10)] == [0]  # re-sends, counted
    assert client.on_request(0, 1.0) == [] and client.result == "retries exceeded"
    client = MavsdkUpload(items, timeout_s=1.0)
    client.start(0.0)
    client.on_request(0, 0.1)
    for n in range(RETRIES - 1):
        client.on_timer(1.1 + n)  # each timeout counts one
    assert client.result is None
    client.on_timer(10.0)
    assert client.result == "timeout"
    client = MavsdkUpload(items, timeout_s=1.0)
    client.start(0.0)
    for seq in (0, 1, 0):  # ACCEPTED when the last item it sent is not the last one
        client.on_request(seq, 0.1)
    client.on_ack(mav.MAV_MISSION_ACCEPTED)
    assert client.result.startswith("ack")


@pytest.mark.parametrize("loss, seeds", [(0.0, range(2)), (0.1, range(6)), (0.3, range(6))])
def test_a_mavsdk_upload_through_a_lossy_radio_completes_with_the_mission_intact(loss, seeds):
    items = _mission(60)
    for seed in seeds:
        client, vehicle, seconds = upload(items, RadioSettings(loss, 0.05, (0.05, 0.3)), seed)
        assert client.result == "ok", f"loss {loss:.0%} seed {seed}: {client.result} after {seconds:.0f} s"
        assert _key(vehicle.store.items) == _key(items)
        assert client.processed[-1] == len(items) - 1  # it was walked to the last item before ACCEPTED


def test_whatever_the_loss_a_wrong_mission_is_never_stored():
    """Items lost, duplicated and reordered, uploads failing midway: the store holds the whole
    upload or nothing of it, never a mix or a gap."""
    items = _mission(40)
    for seed in range(8):
        _, vehicle, _ = upload(items, RadioSettings(0.5, 0.2, (0.05, 0.3)), seed, limit_s=60.0)
        assert _key(vehicle.store.items) in ([], _key(items))
