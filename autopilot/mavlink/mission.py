"""The MAVLink mission protocol (upload, download, clear, set-current), one state per partner.

A partner is (link peer, sysid, compid): two ground stations uploading at once on different links
never mix their items. Pure: messages in, messages out; the caller passes the wall-clock time used
only for timers.

Built for a bad radio (loss, duplicates, reordering, 0.1-0.6 s round trips) and for both kinds of
uploading clients (:mod:`autopilot.mavlink.mission_upload`): re-requests wait for the partner's
measured round trip (:mod:`mavwire.retransmit`), back off gently and always fire;
duplicates are harmless; a client that counts its re-sends (MAVSDK) is asked in the order it keeps,
its requests spaced so that they arrive in the order sent, and gets the final ACCEPTED again until it
starts something new. Downloads are answered statelessly with copies of the item and of the next
few; the COUNT goes again until the first request, the latest items again until the next one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.mavlink.mission_upload import UploadState
from autopilot.mission.checks import MAX_ITEMS, check_item, check_mission
from autopilot.mission.store import MissionStore
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from mavwire.retransmit import RetransmitTimer

MISSION = mav.MAV_MISSION_TYPE_MISSION
#: an upload whose partner has sent no new item for this long is abandoned (s, wall clock)
UPLOAD_IDLE_S = 30.0
#: at most this many missing items are asked for again at once (the gaps below the highest received)
RESEND_GAPS = 8
#: a sequential client gets each first request of an item in copies, as many as make this many
#: reach it on the partner's measured loss (at most MAX_COPIES): it sends one item per request, so a
#: copy that gets through where the others are lost saves a timer's wait; the copies it answers
#: count against its few re-sends of that item (the request for the next item resets that count),
#: so more than a few would leave too few for the re-requests. Re-requests go once: they are what
#: that count is for
FIRST_ARRIVALS = 2.0
MAX_COPIES = 4
#: a download request is answered with this many copies of the item, then with AHEAD_COPIES copies
#: of each of the DOWNLOAD_AHEAD items after it: a client that asks one item at a time takes the
#: next one it waits for at once if it arrives after its predecessor, saving that request's round
#: trip; one that keeps items by seq takes everything
DOWNLOAD_COPIES = 3
DOWNLOAD_AHEAD = 3
AHEAD_COPIES = 2
#: a download's latest items are sent again unasked after this many of the partner's re-request
#: timeouts without another request, and again on that timer (each time one item further), until
#: it has asked nothing new for DOWNLOAD_IDLE_S (s, wall clock)
DOWNLOAD_PUSH_AFTER = 1.5
DOWNLOAD_IDLE_S = 15.0
#: ACCEPTED is sent this many times at most to a sequential client (once, then on a timer)
FINAL_ACKS = 8


def partner_timer() -> RetransmitTimer:
    """A partner's re-request timer: at least twice its mean round trip (a round trip of two uniform
    one-way delays reaches about twice its mean, and a re-request sent while the answer is still on
    its way costs a client that counts re-sends one of them), 0.3-2.5 s, 0.6 s before any sample."""
    return RetransmitTimer(initial_s=0.6, min_s=0.3, max_s=2.5, srtt_multiple=2.0, backoff_max=1.6)


_UNMEASURED = partner_timer()


@dataclass
class _Finished:
    """A partner's completed upload. A sequential client that misses our ACCEPTED never sends again
    (it waits for the ACK, then fails), so it gets the ACK again on a timer, FINAL_ACKS times in all,
    until it starts something new; any client gets it again for an item of the upload."""

    count: int
    mission_type: int
    sequential: bool
    next_ack_s: float
    acks_sent: int = 1


@dataclass
class _Download:
    """A partner's download: the highest item it asked for (-1: only its REQUEST_LIST so far), and
    what we sent it unasked.

    While no request for an item comes, the COUNT goes again on the partner's timer: a client that
    asks for the list a few times only (MAVSDK) would otherwise give up on a lossy link. A COUNT
    reaching such a client after an item restarts its download on top of the items it kept, so the
    first item waits until every COUNT sent is past (``count_s`` plus one re-request wait). Past the
    COUNT, if no new request follows in a while, the request for the next item or our answer was
    lost: the item asked for and the ones after it go again, unasked, on the timer, each time one
    item further (the client may have taken pushed items and lost its request for the one after
    them), until the partner asks further, ends the download, or asks nothing new for
    DOWNLOAD_IDLE_S. Each item reaching a client that asks one at a time restarts its own timeout,
    taken or not, so it does not spend its few re-requests while our pushes get through; and the
    push starts from the highest request, never from a late copy of an earlier one."""

    seq: int
    mission_type: int
    as_int: bool
    next_push_s: float
    asked_s: float  # when the partner last asked something new (s, wall clock)
    count: int = 0
    count_s: float = -math.inf  # our last MISSION_COUNT (s, wall clock)
    held_until: float | None = None  # the first item, held until the COUNTs are past
    pushes: int = 0  # unasked sends of the latest items since the partner last asked


@dataclass
class Reply:
    """A message for one partner (``partner`` is the opaque sender key the caller gave)."""

    partner: object
    msg: object


class MissionProtocol:
    """Answers the mission sub-protocol for every partner against one :class:`MissionStore`.

    ``on_set_current(seq) -> int`` is the navigator's hook: it jumps and returns the seq now current.
    ``log(text)`` receives one-line reasons for refusals (sent as STATUSTEXT by the vehicle).
    ``others``: the stores of the other mission types (FENCE, RALLY: autopilot/mission/fence_store.py),
    each with ``items``, ``replace``, ``check_item``, ``check_list`` and ``kind``; a type without one
    accepts only count 0.
    """

    def __init__(self, store: MissionStore, on_set_current, log, others=None) -> None:
        self.store = store
        self._others = dict(others or {})
        self._on_set_current = on_set_current
        self._log = log
        self._uploads: dict[object, UploadState] = {}
        #: partner -> its last completed upload, to say ACCEPTED again
        self._done: dict[object, _Finished] = {}
        #: partner -> the last item it asked for in a download, to send again unasked
        self._downloads: dict[object, _Download] = {}
        #: partner -> its measured round trip, kept from one upload to the next
        self._rtt: dict[object, RetransmitTimer] = {}
        #: partner -> [requests sent, items received] to a sequential client, for its loss
        self._traffic: dict[object, list[float]] = {}

    def _store(self, mtype: int):
        """The store of ``mtype``, or None for a type this vehicle does not keep."""
        return self.store if mtype == MISSION else self._others.get(mtype)

    def _check_item(self, mtype: int, item: MissionItem) -> tuple[int, str]:
        return check_item(item) if mtype == MISSION else self._others[mtype].check_item(item)

    def _check_list(self, mtype: int, items: list[MissionItem]) -> tuple[int, str]:
        return check_mission(items) if mtype == MISSION else self._others[mtype].check_list(items)

    def _kind(self, mtype: int) -> str:
        return "mission" if mtype == MISSION else self._others[mtype].kind

    # -- inbound -------------------------------------------------------------------------------
    def handle(self, msg, partner, sysid: int, compid: int, wall_s: float) -> list[Reply]:
        kind = msg.get_type()
        handler = getattr(self, "_on_" + kind.lower(), None)
        if handler is None:
            return []
        return handler(msg, (partner, sysid, compid), wall_s)

    def _ack(self, key, result: int, mission_type: int) -> Reply:
        return Reply(key[0], mav.MAVLink_mission_ack_message(key[1], key[2], result, mission_type))

    def _round_trip(self, key) -> RetransmitTimer:
        """The partner's round trip; one never measured (not stored: any sender may ask)."""
        return self._rtt.get(key) or _UNMEASURED

    def _pace(self, key) -> float:
        """The least time between two requests for different items to a sequential client (s): its
        mean round trip, which on a link alike both ways exceeds the spread of one-way delays, so
        each request reaches it after every copy of the one before (a late copy of a request below
        its position moves it back, and costs it one of its few re-sends)."""
        rtt = self._round_trip(key)
        return rtt.srtt if rtt.srtt is not None else rtt.initial_s / 2.0

    def _ask_in_turn(self, key, up: UploadState, seqs: list[int], wall_s: float, copies: int) -> list[Reply]:
        """Request ``seqs`` in this order: a sequential client gets them PACE apart (the first now if
        the last request is a pace old), the rest from :meth:`poll`; any other client at once."""
        if not up.sequential:
            return [r for seq in seqs for r in self._ask(key, up, seq, wall_s, copies)]
        up.queue = [(seq, copies) for seq in seqs]
        return self._next_in_turn(key, up, wall_s)

    def _next_in_turn(self, key, up: UploadState, wall_s: float) -> list[Reply]:
        if not up.queue or wall_s < up.last_request_s + self._pace(key):
            return []
        seq, copies = up.queue.pop(0)
        up.last_request_s = wall_s
        return self._ask(key, up, seq, wall_s, copies)

    def _first_copies(self, key) -> int:
        """How many copies of a first request reach a sequential client FIRST_ARRIVALS times on
        average. It answers every request at or below its position with one item, so items over
        requests estimates the delivery both ways, (1 - loss)^2, loss being alike each way (requests
        above its position go unanswered too, which makes the estimate err on the lossy side); a
        prior of 20 % loss stands in for the first few exchanges."""
        sent, answered = self._traffic.get(key, (0.0, 0.0))
        one_way = math.sqrt(min(1.0, (answered + 6.4) / (sent + 10.0)))
        return max(1, min(MAX_COPIES, round(FIRST_ARRIVALS / one_way)))

    def _count_traffic(self, key, requests: int = 0, items: int = 0) -> None:
        counts = self._traffic.setdefault(key, [0.0, 0.0])
        counts[0] += requests
        counts[1] += items
        if counts[0] > 400.0:  # forget slowly: the link may change
            counts[0], counts[1] = counts[0] / 2.0, counts[1] / 2.0

    def _ask(self, key, up: UploadState, seq: int, wall_s: float, copies: int = 1) -> list[Reply]:
        """Request ``seq`` (``copies`` times) and arm the timer for the current attempt."""
        up.note_request(seq, wall_s)
        up.deadline = wall_s + self._round_trip(key).backed_off(up.attempt)
        if up.sequential:
            self._count_traffic(key, requests=copies)
        msg = mav.MAVLink_mission_request_int_message(key[1], key[2], seq, up.mission_type)
        return [Reply(key[0], msg)] * copies

    def _ask_unless_just_asked(self, key, up: UploadState, seq: int, wall_s: float) -> list[Reply]:
        """Request ``seq`` unless we did within a round trip and it has not come since: its answer
        may still be on the way, and answering every copy of an item with a request would keep each
        copy circulating (the client answers the request with the item again)."""
        if wall_s - up.unanswered.get(seq, -math.inf) < self._round_trip(key).backed_off(0):
            return []
        first = seq not in up.asked_s  # a re-request goes once: each copy it answers costs a re-send
        copies = self._first_copies(key) if up.sequential and first else 1
        return self._ask_in_turn(key, up, [seq], wall_s, copies)

    def _on_mission_count(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        self._done.pop(key, None)
        self._downloads.pop(key, None)
        if msg.count == 0:
            self._uploads.pop(key, None)
            if self._store(mtype) is not None:
                self._store(mtype).replace([])
            return [self._ack(key, mav.MAV_MISSION_ACCEPTED, mtype)]
        if self._store(mtype) is None:
            self._log(f"mission type {mtype}: only count 0 accepted, got {msg.count}")
            return [self._ack(key, mav.MAV_MISSION_UNSUPPORTED, mtype)]
        if msg.count > MAX_ITEMS:
            self._log(f"mission count {msg.count} exceeds {MAX_ITEMS}")
            return [self._ack(key, mav.MAV_MISSION_NO_SPACE, mtype)]
        if any(k != key and wall_s - up.heard_s < UPLOAD_IDLE_S for k, up in self._uploads.items()):
            self._log("mission upload refused: another ground station's upload is in progress")
            return [self._ack(key, mav.MAV_MISSION_DENIED, mtype)]
        # a repeated COUNT (the client's retry) restarts the transfer
        up = self._uploads[key] = UploadState(msg.count, mtype, heard_s=wall_s)
        return self._ask(key, up, 0, wall_s)  # one copy: which kind of client it is is not known yet

    def _on_mission_item_int(self, msg, key, wall_s):
        return self._item(key, msg, msg.x, msg.y, wall_s)

    def _on_mission_item(self, msg, key, wall_s):
        return self._item(key, msg, _deg_to_e7(msg.x), _deg_to_e7(msg.y), wall_s)

    def _item(self, key, msg, x: int, y: int, wall_s: float) -> list[Reply]:
        mtype = getattr(msg, "mission_type", 0)
        up = self._uploads.get(key)
        if up is None:
            done = self._done.get(key)
            if done is not None and done.mission_type == mtype and 0 <= msg.seq < done.count:
                # our ACK was lost: say it again (any item of it: items sent ahead arrive in any order)
                return [self._ack(key, mav.MAV_MISSION_ACCEPTED, mtype)]
            return []
        if not 0 <= msg.seq < up.count:
            return self._ask_unless_just_asked(key, up, up.lowest_missing(), wall_s)
        news, rtt = up.note_item(msg.seq, msg.get_seq(), wall_s)
        if news and up.sequential:
            self._count_traffic(key, items=1)
        if rtt is not None:
            self._rtt.setdefault(key, partner_timer()).sample(rtt)
        if msg.seq in up.received:
            return self._progress(key, up, wall_s, advanced=False)
        before = up.lowest_missing()
        item = MissionItem(
            msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
            msg.param1, msg.param2, msg.param3, msg.param4, x, y, msg.z,
        )  # fmt: skip
        result, reason = self._check_item(up.mission_type, item)
        if result != mav.MAV_MISSION_ACCEPTED:
            del self._uploads[key]
            kind = self._kind(up.mission_type)
            self._log(f"{kind} upload refused: {reason}; stored {kind} kept")
            return [self._ack(key, result, up.mission_type)]
        up.received[msg.seq] = item  # kept even out of order: a radio reorders
        up.heard_s = wall_s
        up.attempt = 0
        if not up.sequential and len(up.received) < up.count and up.lowest_missing() == before:
            return []  # an item ahead of the one we asked for; that request is still out
        return self._progress(key, up, wall_s, advanced=True)

    def _progress(self, key, up: UploadState, wall_s: float, advanced: bool) -> list[Reply]:
        """After an item (``advanced``: one we lacked): finish, or ask for the next item.

        A client that sends ahead may have missed our last request: ask for the lowest missing
        again. A sequential one gets the round of requests that takes it from its position to the
        item we lack (:meth:`UploadState.round`) after a new item; after a copy of an item we hold,
        only when it stands below the lowest missing (a late request of ours, or the radio's copy of
        one, moved it back: the walk forward costs it nothing); from above, a round costs it a
        re-send, and the round under way or the timer's round follows soon enough. A
        sequential client is walked to the last item before it is told ACCEPTED, and only once no
        request of ours for an earlier item may still reach it."""
        if not up.complete:
            if not up.sequential:
                return self._ask_unless_just_asked(key, up, up.lowest_missing(), wall_s)
            if not advanced and up.latest_item + 1 >= up.lowest_missing():
                return []
            seqs = up.round(timer=False)
            if len(seqs) == 1:
                return self._ask_unless_just_asked(key, up, seqs[0], wall_s)
            return self._ask_in_turn(key, up, seqs, wall_s, 1)
        wait = self._round_trip(key).backed_off(0)
        late = [t for seq, t in up.unanswered.items() if seq < up.count - 1 and wall_s - t < wait]
        if up.sequential and late:
            up.deadline = max(late) + wait  # the timer finishes it
            return []
        del self._uploads[key]
        items = [up.received[seq] for seq in range(up.count)]
        result, reason = self._check_list(up.mission_type, items)
        kind = self._kind(up.mission_type)
        if result != mav.MAV_MISSION_ACCEPTED:
            self._log(f"{kind} upload refused: {reason}; stored {kind} kept")
            return [self._ack(key, result, up.mission_type)]
        self._store(up.mission_type).replace(items)
        self._done[key] = _Finished(up.count, up.mission_type, up.sequential, wall_s + wait)
        self._log(f"{kind} accepted: {up.count} items")
        return [self._ack(key, mav.MAV_MISSION_ACCEPTED, up.mission_type)]

    def _on_mission_request_list(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        self._done.pop(key, None)  # it heard our ACCEPTED, or gave up on it
        count = len(self._store(mtype).items) if self._store(mtype) is not None else 0
        if count:
            down = _Download(-1, mtype, True, math.inf, wall_s, count)
            self._downloads[key] = down
            return self._count_again(key, down, wall_s)
        self._downloads.pop(key, None)
        return [Reply(key[0], mav.MAVLink_mission_count_message(key[1], key[2], count, mtype))]

    def _count_again(self, key, down: _Download, wall_s: float) -> list[Reply]:
        down.count_s = wall_s
        down.next_push_s = wall_s + self._round_trip(key).backed_off(0)
        msg = mav.MAVLink_mission_count_message(key[1], key[2], down.count, down.mission_type)
        return [Reply(key[0], msg)]

    def _on_mission_request_int(self, msg, key, wall_s):
        return self._send_item(msg, key, as_int=True, wall_s=wall_s)

    def _on_mission_request(self, msg, key, wall_s):
        return self._send_item(msg, key, as_int=False, wall_s=wall_s)

    def _send_item(self, msg, key, as_int: bool, wall_s: float) -> list[Reply]:
        """Answer a download request with copies of the item and of the few after it (see
        DOWNLOAD_COPIES). Requests are answered statelessly, so a repeated one is answered again,
        harmlessly; only the first item waits while a COUNT of ours may still be on its way."""
        mtype = getattr(msg, "mission_type", 0)
        stored = self._store(mtype).items if self._store(mtype) is not None else ()
        if not 0 <= msg.seq < len(stored):
            return [self._ack(key, mav.MAV_MISSION_INVALID_SEQUENCE, mtype)]
        down = self._downloads.get(key)
        wait = self._round_trip(key).backed_off(0)
        if down is None or down.mission_type != mtype:
            first_push = wall_s + DOWNLOAD_PUSH_AFTER * wait
            down = self._downloads[key] = _Download(msg.seq, mtype, as_int, first_push, wall_s, len(stored))
        if msg.seq > down.seq:  # a late copy of an earlier request says nothing new
            down.seq, down.as_int, down.asked_s = msg.seq, as_int, wall_s
            down.pushes = 0
            down.next_push_s = wall_s + DOWNLOAD_PUSH_AFTER * wait
        if msg.seq == 0 and wall_s < down.count_s + wait:
            down.held_until = down.count_s + wait  # a COUNT of ours may still be on its way
            return []
        return self._items_from(key, msg.seq, mtype, as_int)

    def _items_from(self, key, seq: int, mtype: int, as_int: bool, further: int = 0) -> list[Reply]:
        stored = self._store(mtype).items if self._store(mtype) is not None else ()
        if not 0 <= seq < len(stored):
            return []
        out = [self._item_message(stored[seq], key, mtype, as_int)] * DOWNLOAD_COPIES
        for ahead in range(seq + 1, min(len(stored), seq + 1 + DOWNLOAD_AHEAD + further)):
            out += [self._item_message(stored[ahead], key, mtype, as_int)] * AHEAD_COPIES
        return [Reply(key[0], m) for m in out]

    @staticmethod
    def _item_message(it: MissionItem, key, mtype: int, as_int: bool):
        if as_int:
            return it.to_message(key[1], key[2], mtype)
        return mav.MAVLink_mission_item_message(
            key[1],
            key[2],
            it.seq,
            it.frame,
            it.command,
            it.current,
            it.autocontinue,
            it.param1,
            it.param2,
            it.param3,
            it.param4,
            it.x * 1e-7,
            it.y * 1e-7,
            it.z,
            mtype,
        )

    def _on_mission_ack(self, msg, key, wall_s):
        # the end of a download (or a GCS cancelling our upload)
        self._downloads.pop(key, None)
        up = self._uploads.get(key)
        if up is not None and msg.type != mav.MAV_MISSION_ACCEPTED:
            del self._uploads[key]
        return []

    def _on_mission_clear_all(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        self._uploads.pop(key, None)
        if self._store(mtype) is not None:
            self._store(mtype).replace([])
        return [self._ack(key, mav.MAV_MISSION_ACCEPTED, mtype)]

    def _on_mission_set_current(self, msg, key, wall_s):
        if not 0 <= msg.seq < len(self.store.items):
            self._log(f"set current: seq {msg.seq} is not an item (mission has {len(self.store.items)})")
        self._on_set_current(msg.seq)
        return []  # the vehicle answers with MISSION_CURRENT at once

    # -- timers -------------------------------------------------------------------------------
    def poll(self, wall_s: float) -> list[Reply]:
        """Re-request what is missing when a partner's timer runs out; say ACCEPTED again to a
        sequential client; abandon an upload (MAV_MISSION_ERROR) whose partner has sent no new item
        for UPLOAD_IDLE_S."""
        out = []
        for key, done in self._done.items():
            if done.sequential and done.acks_sent < FINAL_ACKS and wall_s >= done.next_ack_s:
                done.acks_sent += 1
                done.next_ack_s = wall_s + self._round_trip(key).backed_off(done.acks_sent)
                out.append(self._ack(key, mav.MAV_MISSION_ACCEPTED, done.mission_type))
        for key, down in list(self._downloads.items()):
            out += self._download_timer(key, down, wall_s)
        for key, up in list(self._uploads.items()):
            if wall_s - up.heard_s >= UPLOAD_IDLE_S:
                del self._uploads[key]
                self._log(f"mission upload timed out at item {up.lowest_missing()}; stored mission kept")
                out.append(self._ack(key, mav.MAV_MISSION_ERROR, up.mission_type))
                continue
            if up.queue:
                out += self._next_in_turn(key, up, wall_s)
                continue
            if wall_s < up.deadline:
                continue
            if up.complete:
                out += self._progress(key, up, wall_s, advanced=False)  # no more late requests
                continue
            up.attempt += 1
            out += self._ask_in_turn(key, up, up.timer_requests(RESEND_GAPS), wall_s, 1)
        return out

    def _download_timer(self, key, down: _Download, wall_s: float) -> list[Reply]:
        """A held first item once the COUNTs are past; the COUNT or the latest items again."""
        if down.held_until is not None and wall_s >= down.held_until:
            down.held_until = None
            return self._items_from(key, 0, down.mission_type, down.as_int)
        if wall_s < down.next_push_s:
            return []
        if wall_s - down.asked_s >= DOWNLOAD_IDLE_S:
            del self._downloads[key]
            return []
        if down.seq < 0:
            return self._count_again(key, down, wall_s)
        down.pushes += 1
        down.next_push_s = wall_s + DOWNLOAD_PUSH_AFTER * self._round_trip(key).backed_off(down.pushes)
        return self._items_from(key, down.seq, down.mission_type, down.as_int, down.pushes)


def _deg_to_e7(value: float) -> int:
    if not math.isfinite(value):
        return 2**31 - 1  # fails the range check with a clear reason
    return int(round(value * 1e7))
