"""Mission upload and download as pure state machines (no sockets, no clock reads).

Each transfer is driven by three calls from the I/O shell: :meth:`start` (first messages to send),
:meth:`on_message` (a message from the vehicle arrived) and :meth:`poll` (the time now, for
retries). Each returns the messages to send. Time is passed in (seconds, any monotonic origin).

Built for a bad radio (loss, duplicates, reordering, 0.1-0.6 s round trips):

- Retransmit timers follow the link's measured round trip (:class:`mavwire.retransmit.
  RetransmitTimer`, shared by every transfer of one link): conservative before the first answer,
  then ``srtt + 4 rttvar``, backed off by half per re-send of the same request.
- A transfer fails only after ``stall_s`` seconds without progress (a new item requested or
  received), never after a fixed count of lost packets; re-sends go on meanwhile.
- Duplicates are harmless: a repeated request is answered again, a repeated item or a stale ACCEPTED
  from an earlier transfer is ignored.
- An upload the vehicle abandons (MAV_MISSION_ERROR or OPERATION_CANCELLED: its own timer ran out)
  restarts with MISSION_COUNT, up to ``restarts`` times; so does one the vehicle has gone silent on
  for ``silence_s`` and three re-send waits (that answer may have been lost: a vehicle still in the
  transfer answers every item, even a duplicate, with a request). An ACCEPTED after a restart is
  ours when every item went out at least once. Other refusals end it with their name.
- An item the vehicle asks for again goes twice: one of the two legs of that exchange was lost.
- A download keeps ``window`` requests in flight and stores items by seq as they come (a vehicle
  answers MISSION_REQUEST_INT statelessly); a vehicle that answers INVALID_SEQUENCE to a request
  ahead of the one it expects gets one request at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs.mavlink import mavlink
from mavwire.retransmit import RetransmitTimer


def mission_result_name(code: int) -> str:
    """MAV_MISSION_RESULT ``code`` as its enum name without the prefix (ACCEPTED, NO_SPACE, ...)."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    return entry.name.removeprefix("MAV_MISSION_") if entry is not None else str(code)


@dataclass(frozen=True)
class Target:
    """Who the transfer talks to (the vehicle) and who we are (for filtering replies)."""

    system: int
    component: int
    own_system: int = 255
    own_component: int = 190


class TransferFailed(RuntimeError):
    """A mission transfer that ended without success; the message says why."""


def item_message(item, seq: int, target: Target, mission_type: int):
    """A MISSION_ITEM_INT for ``item`` (any object with the MISSION_ITEM_INT field names) at ``seq``."""
    return mavlink.MAVLink_mission_item_int_message(
        target.system,
        target.component,
        seq,
        int(item.frame),
        int(item.command),
        int(item.current),
        int(item.autocontinue),
        float(item.param1),
        float(item.param2),
        float(item.param3),
        float(item.param4),
        int(item.x),
        int(item.y),
        float(item.z),
        mission_type,
    )


def _from_float_item(msg) -> mavlink.MAVLink_mission_item_int_message:
    """A legacy MISSION_ITEM (degrees as floats) as MISSION_ITEM_INT (degE7), for downloads."""
    positional = msg.frame not in (mavlink.MAV_FRAME_MISSION,)
    x = int(round(msg.x * 1e7)) if positional and math.isfinite(msg.x) else 0
    y = int(round(msg.y * 1e7)) if positional and math.isfinite(msg.y) else 0
    return mavlink.MAVLink_mission_item_int_message(
        msg.target_system,
        msg.target_component,
        msg.seq,
        msg.frame,
        msg.command,
        msg.current,
        msg.autocontinue,
        msg.param1,
        msg.param2,
        msg.param3,
        msg.param4,
        x,
        y,
        msg.z,
        getattr(msg, "mission_type", 0),
    )


#: vehicle answers that mean "my side of the transfer timed out or was cancelled": worth a restart
_RESTARTABLE = (mavlink.MAV_MISSION_ERROR, mavlink.MAV_MISSION_OPERATION_CANCELLED)


class _Transfer:
    def __init__(self, target: Target, mission_type: int, timer: RetransmitTimer | None, stall_s: float):
        self.target = target
        self.mission_type = mission_type
        self.timer = timer if timer is not None else RetransmitTimer()
        self.stall_s = stall_s
        self.done = False
        self.error: str | None = None
        self._last_progress = 0.0
        self.retries_total = 0

    def _from_vehicle(self, msg) -> bool:
        if msg.get_srcSystem() != self.target.system:
            return False
        if getattr(msg, "mission_type", 0) != self.mission_type:
            return False
        tsys = getattr(msg, "target_system", self.target.own_system)
        return tsys in (0, self.target.own_system)

    def _fail(self, reason: str) -> list:
        self.done = True
        self.error = reason
        return []

    def _succeed(self, final: list) -> list:
        self.done = True
        return final

    def _stalled(self, now: float) -> bool:
        return now - self._last_progress > self.stall_s

    def _stall_reason(self) -> str:
        return f"no progress for {self.stall_s:g} s (no answer from the vehicle)"


class MissionUpload(_Transfer):
    """Upload ``items`` (objects with MISSION_ITEM_INT fields; their ``seq`` is replaced by position).

    The vehicle drives the upload: every MISSION_REQUEST(_INT) is answered with its item, and a
    request for a seq not asked for before is progress. From the highest seq k asked for, with
    ``window`` > 1 the items k .. k+window-1 are sent ahead of their requests, for a vehicle that
    keeps items arriving out of order; one that answers them with INVALID_SEQUENCE gets one item
    at a time from then on, as the protocol's strict form has it (``window`` = 1). When the timer
    runs out, the item last asked for (MISSION_COUNT before the first request) is sent again, which
    also covers a lost request: a vehicle answers a duplicate with its next request.
    """

    def __init__(
        self,
        items: list,
        target: Target,
        mission_type: int = 0,
        timer: RetransmitTimer | None = None,
        stall_s: float = 30.0,
        restarts: int = 3,
        silence_s: float = 5.0,
        window: int = 32,
    ):
        super().__init__(target, mission_type, timer, stall_s)
        if window < 1:
            raise ValueError(f"window {window} must be at least 1")
        self.items = list(items)
        self.window = window
        self.silence_s = silence_s
        self.restarts_left = restarts
        self.result: int | None = None
        self.base = -1  # the highest seq the vehicle asked for (-1: none yet, the COUNT is out)
        self._sent: set[int] = set()
        self._ever_sent: set[int] = set()  # every item sent since the first start, across restarts
        self._asked_before: set[int] = set()  # every seq the vehicle asked for, across restarts
        self._asked: set[int] = set()
        self._first_send: dict[int, float] = {}  # seq (-1: the COUNT) -> first send, if sent only once
        self._last_heard = 0.0
        self._attempt = 0
        self._deadline = math.inf

    @property
    def deadline(self) -> float:
        """When :meth:`poll` next has something to do (inf when finished)."""
        return math.inf if self.done else self._deadline

    def _message(self, seq: int):
        if seq < 0:
            return mavlink.MAVLink_mission_count_message(
                self.target.system, self.target.component, len(self.items), self.mission_type
            )
        return item_message(self.items[seq], seq, self.target, self.mission_type)

    def _emit(self, seq: int, now: float) -> list:
        if seq in self._sent:
            self._first_send.pop(seq, None)  # Karn: an answer to a re-sent message is not a sample
        else:
            self._sent.add(seq)
            self._first_send[seq] = now
        self._ever_sent.add(seq)
        return [self._message(seq)]

    def _arm_timer(self, now: float) -> None:
        self._attempt = 0
        self._deadline = now + self.timer.backed_off(0)

    def start(self, now: float) -> list:
        self.base = -1
        self._sent = set()
        self._asked = set()
        self._first_send = {}
        self._last_progress = self._last_heard = now
        self._arm_timer(now)
        return self._emit(-1, now)

    def _restart(self, now: float) -> list:
        self.restarts_left -= 1
        self.retries_total += 1
        return self.start(now)

    def on_message(self, msg, now: float) -> list:
        if self.done or not self._from_vehicle(msg):
            return []
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return self._on_request(msg.seq, now)
        if kind == "MISSION_ACK":
            return self._on_ack(msg.type, now)
        return []

    def _on_request(self, seq: int, now: float) -> list:
        if not 0 <= seq < len(self.items):
            return self._fail(f"vehicle requested item {seq} of a {len(self.items)}-item mission")
        self._last_heard = now
        if seq not in self._asked:  # progress: a vehicle asks again only for what it lacks
            self._asked.add(seq)
            self._last_progress = now
            self._arm_timer(now)
        if seq > self.base:
            sent = self._first_send.pop(seq - 1, None)
            if sent is not None:
                self.timer.sample(now - sent)
            self.base = seq
        # answered even when sent ahead already: a reordering radio makes a vehicle that keeps only
        # in-order items drop it, and a duplicate costs less than waiting for the re-request. An
        # item asked for again was lost (or our answer was): it goes twice, so that one lossy leg
        # does not cost another of the vehicle's waits
        repeat = seq in self._asked_before
        self._asked_before.add(seq)
        out = self._emit(seq, now) * (2 if repeat else 1)
        for ahead in range(self.base + 1, min(len(self.items), self.base + self.window)):
            if ahead not in self._sent:
                out += self._emit(ahead, now)
        return out

    def _on_ack(self, result: int, now: float) -> list:
        if result == mavlink.MAV_MISSION_ACCEPTED:
            if len(self._ever_sent) <= len(self.items):  # the COUNT is in it too
                return []  # a late duplicate of an earlier transfer's ACK: not ours
            # ours even if it answers items sent before a restart: the vehicle holds these items
            self.result = result
            return self._succeed([])
        if result == mavlink.MAV_MISSION_INVALID_SEQUENCE and self.window > 1:
            self.window = 1  # the vehicle takes items only in the order it asks for them
            return []
        if result in _RESTARTABLE and self.restarts_left > 0:
            return self._restart(now)
        self.result = result
        return self._fail(f"vehicle rejected the mission: {mission_result_name(result)}")

    def _silence_limit(self) -> float:
        """How long the vehicle may be silent before we take the upload for abandoned (s): at least
        ``silence_s`` and three of our current re-send waits, since on a link that loses half the
        packets each way a live vehicle's re-requests go unheard for several waits, and a restart
        throws away every item the vehicle holds."""
        return max(self.silence_s, 3.0 * self.timer.backed_off(self._attempt))

    def poll(self, now: float) -> list:
        if self.done or now < self._deadline:
            return []
        if self._stalled(now):
            return self._fail(self._stall_reason())
        if self.base >= 0 and now - self._last_heard > self._silence_limit() and self.restarts_left > 0:
            return self._restart(now)
        self._attempt += 1
        self.retries_total += 1
        self._deadline = now + self.timer.backed_off(self._attempt)
        return self._emit(self.base, now)


class MissionDownload(_Transfer):
    """Download the vehicle's list; :attr:`items` holds MISSION_ITEM_INT messages in seq order when done."""

    def __init__(
        self,
        target: Target,
        mission_type: int = 0,
        timer: RetransmitTimer | None = None,
        stall_s: float = 30.0,
        window: int = 32,
    ):
        super().__init__(target, mission_type, timer, stall_s)
        if window < 1:
            raise ValueError(f"window {window} must be at least 1")
        self.window = window
        self.count: int | None = None
        self._got: dict[int, object] = {}
        #: seq (-1: the REQUEST_LIST) -> [next re-send time, attempts so far, first send time or None]
        self._out: dict[int, list] = {}

    @property
    def items(self) -> list:
        return [self._got[seq] for seq in sorted(self._got)]

    @property
    def deadline(self) -> float:
        if self.done or not self._out:
            return math.inf
        return min(entry[0] for entry in self._out.values())

    def _request_msg(self, seq: int):
        if seq < 0:
            return mavlink.MAVLink_mission_request_list_message(
                self.target.system, self.target.component, self.mission_type
            )
        return mavlink.MAVLink_mission_request_int_message(
            self.target.system, self.target.component, seq, self.mission_type
        )

    def _ask(self, seq: int, now: float) -> list:
        self._out[seq] = [now + self.timer.backed_off(0), 0, now]
        return [self._request_msg(seq)]

    def _top_up(self, now: float) -> list:
        out = []
        seq = 0
        while len(self._out) < self.window and seq < self.count:
            if seq not in self._got and seq not in self._out:
                out += self._ask(seq, now)
            seq += 1
        return out

    def _answered(self, seq: int, now: float) -> None:
        entry = self._out.pop(seq, None)
        if entry is not None and entry[2] is not None:
            self.timer.sample(now - entry[2])
        self._last_progress = now

    def _ack(self) -> list:
        return [
            mavlink.MAVLink_mission_ack_message(
                self.target.system, self.target.component, mavlink.MAV_MISSION_ACCEPTED, self.mission_type
            )
        ]

    def start(self, now: float) -> list:
        self._last_progress = now
        return self._ask(-1, now)

    def on_message(self, msg, now: float) -> list:
        if self.done or not self._from_vehicle(msg):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            if self.count is not None:
                return []  # a duplicate
            self.count = msg.count
            self._answered(-1, now)
            if self.count == 0:
                return self._succeed(self._ack())
            return self._top_up(now)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and self.count is not None:
            seq = msg.seq
            if not 0 <= seq < self.count or seq in self._got:
                return []  # a duplicate, or an answer to nothing we asked
            self._got[seq] = msg if kind == "MISSION_ITEM_INT" else _from_float_item(msg)
            self._answered(seq, now)
            if len(self._got) == self.count:
                return self._succeed(self._ack())
            return self._top_up(now)
        if kind == "MISSION_ACK" and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE and self.window > 1 and self.count:
                self.window = 1  # the vehicle answers only the request it expects: one at a time
                lowest = min(s for s in range(self.count) if s not in self._got)
                self._out = {s: e for s, e in self._out.items() if s == lowest}
                return self._top_up(now)
            return self._fail(f"vehicle refused the download: {mission_result_name(msg.type)}")
        return []

    def poll(self, now: float) -> list:
        if self.done or now < self.deadline:
            return []
        if self._stalled(now):
            return self._fail(self._stall_reason())
        out = []
        for seq, entry in self._out.items():
            if entry[0] <= now:
                entry[1] += 1
                entry[2] = None  # Karn: no sample from a re-sent request
                entry[0] = now + self.timer.backed_off(entry[1])
                self.retries_total += 1
                out.append(self._request_msg(seq))
        return out
