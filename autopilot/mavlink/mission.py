"""The MAVLink mission protocol (upload, download, clear, set-current), one state per partner.

A partner is (link peer, sysid, compid): two ground stations uploading at once on different links
never mix their items. Pure: messages in, messages out; the caller passes the wall-clock time used
only for timers.

Built for a bad radio (loss, duplicates, reordering, 0.1-0.6 s round trips) and for both kinds of
uploading clients (:mod:`autopilot.mavlink.mission_upload`): re-requests wait for the partner's
measured round trip (:mod:`mavwire.retransmit`), back off gently and always fire;
duplicates are harmless; a client that counts its re-sends (MAVSDK) is asked in the order it keeps
and gets the final ACCEPTED again until it starts something new. Downloads are answered statelessly,
with copies and the next item pushed after the requested one.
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
UPLOAD_IDLE_S = 15.0
#: at most this many missing items are asked for again at once (the gaps below the highest received)
RESEND_GAPS = 8
#: a sequential client gets each first request of an item this many times: it sends one item per
#: request, so a copy that gets through where the other is lost saves a timer's wait. Re-requests
#: go once: each copy it receives counts against its few re-sends of one item
SEQUENTIAL_COPIES = 2
#: a download request is answered with this many copies of the item
DOWNLOAD_COPIES = 2
#: a download's latest item is sent again unasked this many times at most, first after this many
#: re-request timeouts of the partner without another request
DOWNLOAD_PUSHES = 2
DOWNLOAD_PUSH_AFTER = 1.5
#: ACCEPTED is sent this many times at most to a sequential client (once, then on a timer)
FINAL_ACKS = 4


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
    """A partner's latest download request. If no other request follows in a while, the request for
    the next item or our answer was lost: the item and the next one go again, unasked, a few times
    (DOWNLOAD_PUSHES). A client that asks one item at a time takes whichever it waits for; a few and
    no more, since each unasked item it ignores also puts off its own re-request."""

    seq: int
    mission_type: int
    as_int: bool
    next_push_s: float
    pushes: int = 0


@dataclass
class Reply:
    """A message for one partner (``partner`` is the opaque sender key the caller gave)."""

    partner: object
    msg: object


class MissionProtocol:
    """Answers the mission sub-protocol for every partner against one :class:`MissionStore`.

    ``on_set_current(seq) -> int`` is the navigator's hook: it jumps and returns the seq now current.
    ``log(text)`` receives one-line reasons for refusals (sent as STATUSTEXT by the vehicle).
    """

    def __init__(self, store: MissionStore, on_set_current, log) -> None:
        self.store = store
        self._on_set_current = on_set_current
        self._log = log
        self._uploads: dict[object, UploadState] = {}
        #: partner -> its last completed upload, to say ACCEPTED again
        self._done: dict[object, _Finished] = {}
        #: partner -> the last item it asked for in a download, to send again unasked
        self._downloads: dict[object, _Download] = {}
        #: partner -> its measured round trip, kept from one upload to the next
        self._rtt: dict[object, RetransmitTimer] = {}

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

    def _ask(self, key, up: UploadState, seq: int, wall_s: float, copies: int = 1) -> list[Reply]:
        """Request ``seq`` (``copies`` times) and arm the timer for the current attempt."""
        up.note_request(seq, wall_s)
        up.deadline = wall_s + self._round_trip(key).backed_off(up.attempt)
        msg = mav.MAVLink_mission_request_int_message(key[1], key[2], seq, up.mission_type)
        return [Reply(key[0], msg)] * copies

    def _ask_unless_just_asked(self, key, up: UploadState, seq: int, wall_s: float) -> list[Reply]:
        """Request ``seq`` unless we did within a round trip and it has not come since: its answer
        may still be on the way, and answering every copy of an item with a request would keep each
        copy circulating (the client answers the request with the item again)."""
        if wall_s - up.unanswered.get(seq, -math.inf) < self._round_trip(key).backed_off(0):
            return []
        return self._ask(key, up, seq, wall_s, SEQUENTIAL_COPIES if up.sequential else 1)

    def _on_mission_count(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        self._done.pop(key, None)
        self._downloads.pop(key, None)
        if msg.count == 0:
            self._uploads.pop(key, None)
            if mtype == MISSION:
                self.store.replace([])
            return [self._ack(key, mav.MAV_MISSION_ACCEPTED, mtype)]
        if mtype != MISSION:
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
        if rtt is not None:
            self._rtt.setdefault(key, partner_timer()).sample(rtt)
        if msg.seq in up.received:
            return self._progress(key, up, wall_s)
        before = up.lowest_missing()
        item = MissionItem(
            msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
            msg.param1, msg.param2, msg.param3, msg.param4, x, y, msg.z,
        )  # fmt: skip
        result, reason = check_item(item)
        if result != mav.MAV_MISSION_ACCEPTED:
            del self._uploads[key]
            self._log(f"mission upload refused: {reason}; stored mission kept")
            return [self._ack(key, result, up.mission_type)]
        up.received[msg.seq] = item  # kept even out of order: a radio reorders
        up.heard_s = wall_s
        up.attempt = 0
        if not up.sequential and len(up.received) < up.count and up.lowest_missing() == before:
            return []  # an item ahead of the one we asked for; that request is still out
        return self._progress(key, up, wall_s)

    def _progress(self, key, up: UploadState, wall_s: float) -> list[Reply]:
        """After an item (new or again): finish, or ask for the next item.

        A copy of an item we hold was sent because a request of ours for it (late, or duplicated by
        the radio) moved a sequential client back: asking for the item after it walks the client
        forward to the one we lack; any other client may have missed our last request, so ask for
        the lowest missing again. A sequential client is walked to the last item before it is told
        ACCEPTED, and only once no request of ours for an earlier item may still reach it."""
        if not up.complete:
            return self._ask_unless_just_asked(key, up, up.next_to_ask(), wall_s)
        wait = self._round_trip(key).backed_off(0)
        late = [t for seq, t in up.unanswered.items() if seq < up.count - 1 and wall_s - t < wait]
        if up.sequential and late:
            up.deadline = max(late) + wait  # the timer finishes it
            return []
        del self._uploads[key]
        items = [up.received[seq] for seq in range(up.count)]
        result, reason = check_mission(items)
        if result != mav.MAV_MISSION_ACCEPTED:
            self._log(f"mission upload refused: {reason}; stored mission kept")
            return [self._ack(key, result, up.mission_type)]
        self.store.replace(items)
        self._done[key] = _Finished(up.count, up.mission_type, up.sequential, wall_s + wait)
        self._log(f"mission accepted: {up.count} items")
        return [self._ack(key, mav.MAV_MISSION_ACCEPTED, up.mission_type)]

    def _on_mission_request_list(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        self._done.pop(key, None)  # it heard our ACCEPTED, or gave up on it
        count = len(self.store.items) if mtype == MISSION else 0
        # once: MAVSDK restarts its download on every MISSION_COUNT, keeping the items it has, so a
        # copy arriving after the first item would duplicate items in its list
        return [Reply(key[0], mav.MAVLink_mission_count_message(key[1], key[2], count, mtype))]

    def _on_mission_request_int(self, msg, key, wall_s):
        return self._send_item(msg, key, as_int=True, wall_s=wall_s)

    def _on_mission_request(self, msg, key, wall_s):
        return self._send_item(msg, key, as_int=False, wall_s=wall_s)

    def _send_item(self, msg, key, as_int: bool, wall_s: float) -> list[Reply]:
        """Answer a download request: the item, DOWNLOAD_COPIES times, then the next item once.

        Requests are answered statelessly, so a repeated one is answered again, harmlessly. A client
        that asks one item at a time (MAVSDK) asks each at most a few times and takes only the item it
        waits for, in order: copies make the answer get through, and the next item sent after it is
        taken at once if it arrives after its predecessor, saving that request's round trip. A client
        that keeps items by seq (cropwing's) takes everything."""
        mtype = getattr(msg, "mission_type", 0)
        stored = self.store.items if mtype == MISSION else ()
        if not 0 <= msg.seq < len(stored):
            return [self._ack(key, mav.MAV_MISSION_INVALID_SEQUENCE, mtype)]
        last = self._downloads.get(key)
        if last is None or msg.seq != last.seq:
            wait = self._round_trip(key).backed_off(0)
            self._downloads[key] = _Download(msg.seq, mtype, as_int, wall_s + DOWNLOAD_PUSH_AFTER * wait)
        return self._items_from(key, msg.seq, mtype, as_int)

    def _items_from(self, key, seq: int, mtype: int, as_int: bool) -> list[Reply]:
        stored = self.store.items if mtype == MISSION else ()
        if not 0 <= seq < len(stored):
            return []
        out = [self._item_message(stored[seq], key, mtype, as_int)] * DOWNLOAD_COPIES
        if seq + 1 < len(stored):
            out.append(self._item_message(stored[seq + 1], key, mtype, as_int))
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
        if mtype == MISSION:
            self.store.replace([])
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
            if wall_s < down.next_push_s:
                continue
            if down.pushes >= DOWNLOAD_PUSHES:
                del self._downloads[key]
                continue
            down.pushes += 1
            down.next_push_s = wall_s + DOWNLOAD_PUSH_AFTER * self._round_trip(key).backed_off(down.pushes)
            out += self._items_from(key, down.seq, down.mission_type, down.as_int)
        for key, up in list(self._uploads.items()):
            if wall_s - up.heard_s >= UPLOAD_IDLE_S:
                del self._uploads[key]
                self._log(f"mission upload timed out at item {up.lowest_missing()}; stored mission kept")
                out.append(self._ack(key, mav.MAV_MISSION_ERROR, up.mission_type))
                continue
            if wall_s < up.deadline:
                continue
            if up.complete:
                out += self._progress(key, up, wall_s)  # the wait for late requests is over
                continue
            up.attempt += 1
            for seq in up.timer_requests(RESEND_GAPS):
                out += self._ask(key, up, seq, wall_s)
        return out


def _deg_to_e7(value: float) -> int:
    if not math.isfinite(value):
        return 2**31 - 1  # fails the range check with a clear reason
    return int(round(value * 1e7))
