"""The MAVLink mission protocol (upload, download, clear, set-current), one state per partner.

A partner is (link peer, sysid, compid): two ground stations uploading at once on different links
never mix their items. Pure: messages in, messages out; the caller passes the wall-clock time used
only for re-requesting a lost item.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.mission.checks import MAX_ITEMS, check_item, check_mission
from autopilot.mission.store import MissionStore
from mavwire.dialect import mav
from mavwire.mission import MissionItem

MISSION = mav.MAV_MISSION_TYPE_MISSION
RESEND_S = 0.5
#: an upload whose partner has sent no new item for this long is abandoned (s, wall clock)
UPLOAD_IDLE_S = 10.0
#: at most this many missing items are asked for again at once (the gaps below the highest received)
RESEND_GAPS = 8


@dataclass
class _Upload:
    count: int
    mission_type: int
    received: dict[int, MissionItem] = field(default_factory=dict)
    last_s: float = 0.0  # last request sent
    heard_s: float = 0.0  # last new item received

    def missing(self, limit: int) -> list[int]:
        """The lowest missing seq and the other gaps below the highest item received, at most ``limit``."""
        top = max(self.received, default=-1)
        gaps = [seq for seq in range(top) if seq not in self.received][:limit]
        return gaps or [self.lowest_missing()]

    def lowest_missing(self) -> int:
        seq = 0
        while seq in self.received:
            seq += 1
        return seq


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
        self._uploads: dict[object, _Upload] = {}
        #: partner -> (count, mission_type) of its last completed upload, to re-ack a retried last item
        self._done: dict[object, tuple[int, int]] = {}

    # -- inbound -------------------------------------------------------------------------------
    def handle(self, msg, partner, sysid: int, compid: int, wall_s: float) -> list[Reply]:
        kind = msg.get_type()
        handler = getattr(self, "_on_" + kind.lower(), None)
        if handler is None:
            return []
        return handler(msg, (partner, sysid, compid), wall_s)

    def _ack(self, key, result: int, mission_type: int) -> Reply:
        return Reply(key[0], mav.MAVLink_mission_ack_message(key[1], key[2], result, mission_type))

    def _request(self, key, seq: int, mission_type: int) -> Reply:
        return Reply(key[0], mav.MAVLink_mission_request_int_message(key[1], key[2], seq, mission_type))

    def _on_mission_count(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        self._done.pop(key, None)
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
        self._uploads[key] = _Upload(msg.count, mtype, last_s=wall_s, heard_s=wall_s)
        return [self._request(key, 0, mtype)]

    def _on_mission_item_int(self, msg, key, wall_s):
        return self._item(key, msg, msg.x, msg.y, wall_s)

    def _on_mission_item(self, msg, key, wall_s):
        return self._item(key, msg, _deg_to_e7(msg.x), _deg_to_e7(msg.y), wall_s)

    def _item(self, key, msg, x: int, y: int, wall_s: float) -> list[Reply]:
        mtype = getattr(msg, "mission_type", 0)
        up = self._uploads.get(key)
        if up is None:
            done = self._done.get(key)
            if done is not None and done[1] == mtype and 0 <= msg.seq < done[0]:
                # our ACK was lost: say it again (any item of it: items sent ahead arrive in any order)
                return [self._ack(key, mav.MAV_MISSION_ACCEPTED, mtype)]
            return []
        if not 0 <= msg.seq < up.count or msg.seq in up.received:
            # a duplicate: the partner may have missed our request, so ask again for the one we need
            up.last_s = wall_s
            return [self._request(key, up.lowest_missing(), up.mission_type)]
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
        if len(up.received) < up.count:
            lowest = up.lowest_missing()
            if lowest == before:
                return []  # an item ahead of the one we asked for; that request is still out
            up.last_s = wall_s
            return [self._request(key, lowest, up.mission_type)]
        del self._uploads[key]
        items = [up.received[seq] for seq in range(up.count)]
        result, reason = check_mission(items)
        if result != mav.MAV_MISSION_ACCEPTED:
            self._log(f"mission upload refused: {reason}; stored mission kept")
            return [self._ack(key, result, up.mission_type)]
        self.store.replace(items)
        self._done[key] = (up.count, up.mission_type)
        self._log(f"mission accepted: {up.count} items")
        return [self._ack(key, mav.MAV_MISSION_ACCEPTED, up.mission_type)]

    def _on_mission_request_list(self, msg, key, wall_s):
        mtype = getattr(msg, "mission_type", 0)
        count = len(self.store.items) if mtype == MISSION else 0
        return [Reply(key[0], mav.MAVLink_mission_count_message(key[1], key[2], count, mtype))]

    def _on_mission_request_int(self, msg, key, wall_s):
        return self._send_item(msg, key, as_int=True)

    def _on_mission_request(self, msg, key, wall_s):
        return self._send_item(msg, key, as_int=False)

    def _send_item(self, msg, key, as_int: bool) -> list[Reply]:
        mtype = getattr(msg, "mission_type", 0)
        stored = self.store.items if mtype == MISSION else ()
        if not 0 <= msg.seq < len(stored):
            return [self._ack(key, mav.MAV_MISSION_INVALID_SEQUENCE, mtype)]
        it = stored[msg.seq]
        if as_int:
            out = it.to_message(key[1], key[2], mtype)
        else:
            out = mav.MAVLink_mission_item_message(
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
        return [Reply(key[0], out)]

    def _on_mission_ack(self, msg, key, wall_s):
        # the end of a download (or a GCS cancelling our upload)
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
        """Re-request the lowest missing item every RESEND_S; abandon an upload (MAV_MISSION_ERROR)
        whose partner has sent no new item for UPLOAD_IDLE_S."""
        out = []
        for key, up in list(self._uploads.items()):
            if wall_s - up.heard_s >= UPLOAD_IDLE_S:
                del self._uploads[key]
                self._log(f"mission upload timed out at item {up.lowest_missing()}; stored mission kept")
                out.append(self._ack(key, mav.MAV_MISSION_ERROR, up.mission_type))
                continue
            if wall_s - up.last_s >= RESEND_S:
                up.last_s = wall_s
                for seq in up.missing(RESEND_GAPS):
                    out.append(self._request(key, seq, up.mission_type))
        return out


def _deg_to_e7(value: float) -> int:
    if not math.isfinite(value):
        return 2**31 - 1  # fails the range check with a clear reason
    return int(round(value * 1e7))
