"""Property-based fuzzing of the autopilot's MAVLink framing: :class:`MavConn` over an in-memory datagram
or byte-stream transport (with and without a signing key), and the plant link's :class:`FrameReader`
and :class:`TickAssembler`. Any bytes are parsed without an exception; what is dropped is counted; a
valid frame after garbage still gets through."""

from __future__ import annotations

import hashlib

from hypothesis import given
from hypothesis import strategies as st

from autopilot.link.hilcodec import FrameReader
from autopilot.link.mavconn import MavConn
from autopilot.link.signing import SigningKey
from autopilot.mavlink.plant import TickAssembler
from mavwire.dialect import mav
from tests.fuzz import fuzz_settings
from tests.fuzz_frames import frame, truncated, valid_frames

SECRET = hashlib.sha256(b"fuzz passphrase").digest()
KEY_T0 = 10**11  # signing timestamp (10 us units) at wall time 0


class MemoryTransport:
    """A transport holding datagrams (or stream chunks) in memory, for MavConn to read."""

    def __init__(self, datagrams: bool) -> None:
        self.datagrams = datagrams
        self.queue: list[tuple[object, bytes]] = []
        self.heard_peers: set = set()

    def push(self, data: bytes, peer=("127.0.0.1", 14550)) -> None:
        self.queue.append((peer, data))

    def recv(self, wall_s: float):
        out, self.queue = self.queue, []
        return out

    def heard(self, peer, wall_s: float) -> None:
        self.heard_peers.add(peer)


def _conn(datagrams: bool, signed: bool) -> tuple[MavConn, MemoryTransport]:
    transport = MemoryTransport(datagrams)
    key = SigningKey(SECRET, KEY_T0) if signed else None
    return MavConn(transport, "fuzz", key), transport


#: one datagram: ("valid", (msgid, payload)), ("truncated", ...), ("badcrc", ...) or ("random", bytes)
datagram = st.one_of(
    st.tuples(st.just("valid"), valid_frames()),
    st.tuples(st.just("truncated"), st.tuples(valid_frames(), st.integers(1, 300))),
    st.tuples(st.just("badcrc"), valid_frames()),
    st.tuples(st.just("random"), st.binary(max_size=300)),
    st.tuples(st.just("random"), st.binary(max_size=40).map(lambda b: b"\xfd" + b)),
)


def _encode(kind, value, seq: int, signature) -> bytes:
    if kind == "valid":
        return frame(*value, seq=seq, signature=signature)
    if kind == "badcrc":
        return frame(*value, seq=seq, crc_ok=False, signature=signature)
    if kind == "truncated":
        (msgid, payload), cut = value
        return truncated(frame(msgid, payload, seq=seq, signature=signature), cut)
    return value


@fuzz_settings(250)
@given(datagrams=st.lists(datagram, min_size=1, max_size=12), signed=st.booleans(), sign_frames=st.booleans())
def test_udp_link_parses_any_datagrams_and_counts_every_drop(datagrams, signed, sign_frames):
    conn, transport = _conn(datagrams=True, signed=signed)
    stamp = KEY_T0 + 1
    for seq, (kind, value) in enumerate(datagrams):
        stamp += 1
        transport.push(_encode(kind, value, seq, (SECRET, 0, stamp) if sign_frames else None))
    final = mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
    final_payload = final.pack(mav.MAVLink(None))[10:-2]
    transport.push(frame(0, final_payload, seq=99, signature=(SECRET, 0, stamp + 1) if sign_frames else None))

    got = conn.recv(1.0)  # never raises, whatever the bytes

    valid = sum(kind == "valid" for kind, _ in datagrams) + 1
    dropped = conn.bad_frames + (conn.signing.counts.dropped if signed else 0)
    delivered = len(got)
    # a truncated frame never swallows the next datagram: the last, valid HEARTBEAT gets through
    # unless signing refuses it (then it is counted)
    if signed and not sign_frames:
        assert delivered == 0 and conn.signing.counts.unsigned >= valid
    else:
        assert got and got[-1][1].get_type() == "HEARTBEAT" and got[-1][1].type == 6
        # every valid frame is delivered, whatever its field values, and nothing else is
        assert delivered == valid
    # every datagram that carried no valid frame is counted as dropped
    assert dropped >= sum(
        kind != "valid" and len(_encode(kind, value, 0, None)) > 0 for kind, value in datagrams
    )
    if signed:
        # with a key nothing unsigned or badly signed gets through
        assert all(raw[2] & 1 for _, _, raw in got)
    assert (transport.heard_peers != set()) == bool(got)


@fuzz_settings(150)
@given(
    pieces=st.lists(st.one_of(valid_frames().map(lambda v: frame(*v)), st.binary(max_size=60)), max_size=10),
    cuts=st.lists(st.integers(1, 50), min_size=1, max_size=20),
)
def test_stream_link_parses_any_bytes_split_anywhere(pieces, cuts):
    conn, transport = _conn(datagrams=False, signed=False)
    stream = b"".join(pieces)
    pos = 0
    for cut in cuts * (1 + len(stream) // max(1, sum(cuts))):
        transport.push(stream[pos : pos + cut])
        pos += cut
        if pos >= len(stream):
            break
    got = conn.recv(0.0)
    assert all(msg.get_type() != "BAD_DATA" for _, msg, _ in got)


# ---------------------------------------------------------------- the plant link's reader

PLANT_IDS = [
    mav.MAVLINK_MSG_ID_HEARTBEAT,
    mav.MAVLINK_MSG_ID_HIL_SENSOR,
    mav.MAVLINK_MSG_ID_HIL_GPS,
    mav.MAVLINK_MSG_ID_HIL_STATE_QUATERNION,
    mav.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS,
]
plant_piece = st.one_of(
    valid_frames(PLANT_IDS).map(lambda v: frame(*v)),
    st.tuples(valid_frames(PLANT_IDS), st.integers(1, 80)).map(lambda v: truncated(frame(*v[0]), v[1])),
    valid_frames(PLANT_IDS).map(lambda v: frame(*v, crc_ok=False)),
    valid_frames().map(lambda v: frame(*v)),
    st.binary(max_size=80),
)


def _chunks(data: bytes, cuts: list[int]):
    pos, k = 0, 0
    while pos < len(data):
        step = cuts[k % len(cuts)]
        yield data[pos : pos + step]
        pos += step
        k += 1


@fuzz_settings(250)
@given(pieces=st.lists(plant_piece, max_size=12), cuts=st.lists(st.integers(1, 200), min_size=1, max_size=8))
def test_plant_frame_reader_reads_any_bytes_and_keeps_its_buffer_bounded(pieces, cuts):
    reader = FrameReader(tuple(PLANT_IDS[:4]))
    for chunk in _chunks(b"".join(pieces), cuts):
        for msgid, fields, raw in reader.feed(chunk):
            assert msgid in PLANT_IDS[:4] and raw[0] == 0xFD
            assert len(fields) == len(
                mav.mavlink_map[msgid].unpacker.unpack(bytes(mav.mavlink_map[msgid].unpacker.size))
            )
    assert len(reader._buf) <= 4096 + 300


@fuzz_settings(100)
@given(pieces=st.lists(plant_piece, max_size=8))
def test_plant_frame_reader_finds_a_valid_frame_after_any_garbage(pieces):
    reader = FrameReader((mav.MAVLINK_MSG_ID_HEARTBEAT,))
    heartbeat = bytes(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(mav.MAVLink(None)))
    garbage = b"".join(pieces)
    # a false STX in the garbage may claim up to 255 + 25 bytes; after that the stream resynchronises
    got = reader.feed(garbage + heartbeat * 4 + bytes(300) + heartbeat)
    assert any(raw == heartbeat for _, _, raw in got)


@fuzz_settings(200)
@given(pieces=st.lists(plant_piece, max_size=12), cuts=st.lists(st.integers(1, 200), min_size=1, max_size=8))
def test_tick_assembler_turns_any_bytes_into_ticks_or_nothing(pieces, cuts):
    ticks = TickAssembler()
    seen = []
    for chunk in _chunks(b"".join(pieces), cuts):
        for tick in ticks.feed(chunk, seen.append):
            assert tick.truth is not None
    assert all(raw[0] == 0xFD for raw in seen)
