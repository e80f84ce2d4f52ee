"""The state of one partner's mission upload on the vehicle: what came, what was asked, and what
the partner will answer next (pure; seconds, wall clock).

Two kinds of clients upload. A *sequential* one sends only items we asked for (MAVSDK,
QGroundControl, a window-1 client). MAVSDK keeps one position, the item it sent last plus one: it
answers a request at or below it (one below moves it back and counts as a re-send of one item, of
which it allows a few; one at it resets that count) and ignores a request above it. Its position
is read off the MAVLink packet numbers of its items: the radio reorders and duplicates packets, the
numbers do not lie. A client that sends items ahead of our requests (cropwing's) takes any request.

What limits a sequential client on a very bad radio: MAVSDK sends an item at most five times between
two requests for its position, and a request it answers below its position costs one of those sends
(so does each of its timeouts). An item lost on the way to us can only be asked for below its
position, and at 50 % loss each way we see the answer to a quarter of our requests, so we cannot tell
which of them cost it a send. Against a model of MAVSDK's state machine in simulated time
(tests/autopilot/mavlink/test_mission_mavsdk_model.py) this schedule completes most long uploads at
30 % loss and few at 50 %. Knowing how many requests it answered would lift that: its MAVLink packet
numbers count every message it sends (items and its heartbeats), which this module does not yet use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mavwire.mission import MissionItem

#: the longest round of requests to a sequential client
ROUND_MAX = 8


@dataclass
class UploadState:
    count: int
    mission_type: int
    received: dict[int, MissionItem] = field(default_factory=dict)
    heard_s: float = 0.0  # last new item received
    sequential: bool = True
    max_asked: int = 0  # the highest seq requested so far
    asked_s: dict[int, float] = field(default_factory=dict)  # seq -> when we last requested it
    asked_once: dict[int, float] = field(default_factory=dict)  # seq -> send time, if requested once
    unanswered: dict[int, float] = field(default_factory=dict)  # seq -> when asked, until it comes
    latest_item: int = -1  # the item in the partner's latest packet
    latest_packet: int | None = None  # that packet's number
    attempt: int = 0  # re-requests by the timer since the last new item
    deadline: float = 0.0  # when the timer next re-requests
    queue: list[tuple[int, int]] = field(default_factory=list)  # (seq, copies) to request in turn
    last_request_s: float = -math.inf  # our latest request

    def note_request(self, seq: int, wall_s: float) -> None:
        """We request ``seq`` now. Karn's rule: only a seq requested once gives a round trip."""
        if seq in self.asked_s:
            self.asked_once.pop(seq, None)
        else:
            self.asked_once[seq] = wall_s
        self.asked_s[seq] = wall_s
        self.unanswered[seq] = wall_s
        self.max_asked = max(self.max_asked, seq)

    def note_item(self, seq: int, packet_seq: int, wall_s: float) -> tuple[bool, float | None]:
        """Item ``seq`` came in the packet numbered ``packet_seq`` (MAVLink's 8-bit sequence of the
        sender). Returns (news, round trip or None). It is news if the packet is numbered after the
        latest one so far; the same number again is the radio's copy, unless it carries another item
        (messages built without a real number fall back to arrival order)."""
        if seq > self.max_asked:
            self.sequential = False  # it sends ahead of our requests: it takes any request
        self.unanswered.pop(seq, None)
        sent = self.asked_once.pop(seq, None)
        ahead = None if self.latest_packet is None else (packet_seq - self.latest_packet) % 256
        news = ahead is None or 0 < ahead < 128 or (ahead == 0 and seq != self.latest_item)
        if news:
            self.latest_packet, self.latest_item = packet_seq, seq
        return news, (None if sent is None else wall_s - sent)

    @property
    def complete(self) -> bool:
        """Every item is here, and a sequential client sent the last one last: it counts the upload
        done only then (an ACCEPTED at another position is an error to it)."""
        if len(self.received) < self.count:
            return False
        return not self.sequential or self.latest_item == self.count - 1

    def timer_requests(self, gaps: int) -> list[int]:
        """What to ask for when the timer runs out, in this order: a client that sends ahead the
        lowest missing item and the other gaps below the highest received, at most ``gaps``; a
        sequential one :meth:`round` (its position may be one further than we know)."""
        lowest = self.lowest_missing()
        if not self.sequential:
            top = max(self.received, default=-1)
            return [seq for seq in range(top) if seq not in self.received][:gaps] or [lowest]
        return self.round(timer=True)

    def round(self, timer: bool) -> list[int]:
        """The requests, in order, that take a sequential client from its position to the lowest
        item we lack, and ask for that item.

        Its position p is the item of its latest packet plus one, the lowest missing item m. A
        request at its position resets its count of re-sends and moves it one on; one below moves it
        there and costs one re-send. So ask for min(p, m) .. max(p, m): from p up to m, every request
        resets (the walk forward after a late request of ours moved it back); from m up to p, the
        first costs one and the rest reset. After a timeout it may stand one further than we know
        (our request got through, its answer did not): the round then goes one further too, so a
        request at its position ends the round either way. The caller spaces the requests so that
        they arrive in this order."""
        position, lowest = self.latest_item + 1, self.lowest_missing()
        low, high = min(position, lowest), max(position, lowest)
        if timer and high == low:
            high += 1
        return [seq for seq in range(low, high + 1) if seq < self.count][:ROUND_MAX]

    def lowest_missing(self) -> int:
        seq = 0
        while seq in self.received:
            seq += 1
        return seq
