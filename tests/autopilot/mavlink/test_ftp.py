"""The MAVFTP server core (pure): listing, open and reads, bursts, errors, retransmits."""

from __future__ import annotations

import struct
import zlib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autopilot.mavlink import ftp
from autopilot.mavlink.files import VehicleFiles
from autopilot.mavlink.ftp import Entry, Frame, FtpServer, MemoryFile, decode
from autopilot.onboard_logs import OnboardLogs
from autopilot.params import Params
from tests.fuzz import fuzz_settings

CLIENT = ("link", 1)


class Tree:
    def __init__(self, files: dict[str, bytes]) -> None:
        self.files = files

    def list_dir(self, path):
        if path != "":
            return None
        return [Entry("sub")] + [Entry(name, len(data)) for name, data in self.files.items()]

    def open(self, path, query):
        data = self.files.get(path)
        return None if data is None else MemoryFile(data)


def request(opcode, seq=0, session=0, offset=0, data=b"", size=None) -> bytes:
    return Frame(seq, session, opcode, len(data) if size is None else size, 0, 0, offset, data).pack()


def one(server, payload, partner=CLIENT) -> Frame:
    replies = server.handle(partner, payload)
    assert len(replies) == 1 and all(len(r) == ftp.PAYLOAD_LEN for r in replies)
    return decode(replies[0])


def test_list_directory_pages_by_entry_index_and_ends_with_eof():
    server = FtpServer(Tree({"a.bin": b"12345", "b.bin": b""}))
    first = one(server, request(ftp.LIST_DIRECTORY, seq=7, data=b"/\0"))
    assert (first.opcode, first.seq, first.req_opcode) == (ftp.ACK, 8, ftp.LIST_DIRECTORY)
    assert first.data.split(b"\0")[:-1] == [b"Dsub", b"Fa.bin\t5", b"Fb.bin\t0"]
    past = one(server, request(ftp.LIST_DIRECTORY, seq=8, offset=3, data=b"/"))
    assert (past.opcode, past.data) == (ftp.NAK, bytes([ftp.EOF]))
    missing = one(server, request(ftp.LIST_DIRECTORY, seq=9, data=b"nowhere"))
    assert missing.data == bytes([ftp.FILE_NOT_FOUND])


def test_open_reports_the_exact_length_and_reads_follow_it():
    data = bytes(range(256)) * 3
    server = FtpServer(Tree({"f": data}))
    opened = one(server, request(ftp.OPEN_FILE_RO, seq=1, session=3, data=b"/f\0"))
    assert opened.opcode == ftp.ACK and opened.session == 3
    assert struct.unpack("<I", opened.data) == (len(data),)
    got, offset, seq = b"", 0, 2
    while True:
        r = one(server, request(ftp.READ_FILE, seq=seq, session=3, offset=offset, size=239))
        seq += 1
        if r.opcode == ftp.NAK:
            assert r.data == bytes([ftp.EOF])
            break
        assert r.offset == offset
        got += r.data
        offset += len(r.data)
    assert got == data
    # another session of the same client was never opened
    assert one(server, request(ftp.READ_FILE, seq=seq, session=4)).data == bytes([ftp.INVALID_SESSION])


def test_burst_streams_at_rising_offsets_and_marks_its_end():
    data = b"x" * (80 * 3 + 17)
    server = FtpServer(Tree({"f": data}))
    one(server, request(ftp.OPEN_FILE_RO, seq=1, data=b"f"))
    replies = [decode(p) for p in server.handle(CLIENT, request(ftp.BURST_READ_FILE, seq=2, size=80))]
    assert [r.offset for r in replies] == [0, 80, 160, 240]
    assert [r.seq for r in replies] == [3, 4, 5, 6]
    assert [r.burst_complete for r in replies] == [0, 0, 0, 1] and replies[-1].size == 17
    assert b"".join(r.data for r in replies) == data
    # a file ending on a whole chunk: the full last chunk completes the burst, NAK EOF says it ended
    exact = FtpServer(Tree({"f": b"y" * 160}))
    one(exact, request(ftp.OPEN_FILE_RO, seq=1, data=b"f"))
    tail = [decode(p) for p in exact.handle(CLIENT, request(ftp.BURST_READ_FILE, seq=2, size=80))]
    assert [(r.opcode, r.burst_complete) for r in tail] == [(ftp.ACK, 0), (ftp.ACK, 1), (ftp.NAK, 0)]
    assert tail[-1].offset == 160 and tail[-1].data == bytes([ftp.EOF])


def test_a_long_file_is_burst_in_parts_the_client_asks_on():
    data = bytes(i % 251 for i in range(239 * ftp.BURST_PACKETS * 2 + 5))
    server = FtpServer(Tree({"f": data}))
    one(server, request(ftp.OPEN_FILE_RO, seq=1, data=b"f"))
    got, offset, seq = b"", 0, 2
    while offset < len(data):
        replies = [
            decode(p) for p in server.handle(CLIENT, request(ftp.BURST_READ_FILE, seq=seq, offset=offset))
        ]
        assert len(replies) <= ftp.BURST_PACKETS and replies[-1].burst_complete == 1
        got += b"".join(r.data for r in replies)
        offset = replies[-1].offset + replies[-1].size
        seq = replies[-1].seq + 1
    assert got == data


def test_retransmitted_request_gets_the_same_reply_and_unknown_opcodes_a_nak():
    server = FtpServer(Tree({"f": b"abc"}))
    first = server.handle(CLIENT, request(ftp.OPEN_FILE_RO, seq=5, data=b"f"))
    assert server.handle(CLIENT, request(ftp.OPEN_FILE_RO, seq=5, data=b"f")) == first
    for opcode in (6, 7, 8, 9, 10, 11, 12, 13, 16):  # write, remove, create... and the timed listing
        r = one(server, request(opcode, seq=10 + opcode))
        assert (r.opcode, r.data, r.req_opcode) == (ftp.NAK, bytes([ftp.UNKNOWN_COMMAND]), opcode)
    assert server.handle(CLIENT, b"\x01\x02") == []  # too short to be a request


def test_crc32_is_ardupilots_and_sessions_close():
    data = b"cropwing" * 100
    server = FtpServer(Tree({"f": data}))
    r = one(server, request(ftp.CALC_FILE_CRC32, seq=1, data=b"f"))
    assert struct.unpack("<I", r.data) == (zlib.crc32(data, 0xFFFFFFFF) ^ 0xFFFFFFFF,)
    one(server, request(ftp.OPEN_FILE_RO, seq=2, session=1, data=b"f"))
    assert one(server, request(ftp.TERMINATE_SESSION, seq=3, session=1)).opcode == ftp.ACK
    assert one(server, request(ftp.READ_FILE, seq=4, session=1)).data == bytes([ftp.INVALID_SESSION])
    one(server, request(ftp.OPEN_FILE_RO, seq=5, session=2, data=b"f"))
    assert one(server, request(ftp.RESET_SESSIONS, seq=6)).opcode == ftp.ACK
    assert one(server, request(ftp.READ_FILE, seq=7, session=2)).data == bytes([ftp.INVALID_SESSION])


@pytest.mark.parametrize(
    "path", ["@PARAM/param.pck", "/@PARAM/param.pck?withdefaults=1", "@PARAM//param.pck"]
)
def test_vehicle_tree_serves_the_parameter_file(path):
    server = FtpServer(VehicleFiles(Params(), OnboardLogs()))
    r = one(server, request(ftp.OPEN_FILE_RO, seq=1, data=path.encode()))
    assert r.opcode == ftp.ACK and struct.unpack("<I", r.data)[0] > 6
    bad = one(server, request(ftp.OPEN_FILE_RO, seq=2, data=b"@PARAM/param.pck?count=x"))
    assert bad.data == bytes([ftp.FILE_NOT_FOUND])


@fuzz_settings(300)
@given(
    st.lists(
        st.one_of(
            st.binary(max_size=260),
            st.builds(
                lambda op, seq, session, size, offset, data: Frame(
                    seq, session, op, size, 0, 0, offset, data
                ).pack(),
                st.sampled_from(list(range(0, 20)) + [128, 129, 255]),
                st.integers(0, 0xFFFF),
                st.integers(0, 3),
                st.integers(0, 255),
                st.integers(0, 2**32 - 1),
                st.sampled_from(
                    [b"", b"/", b"@PARAM", b"@PARAM/param.pck?withdefaults=1", b"logs", b"\xff\0x"]
                ),
            ),
        ),
        max_size=12,
    )
)
def test_fuzz_any_request_sequence_gets_whole_frames_never_an_exception(payloads):
    server = FtpServer(VehicleFiles(Params(), OnboardLogs()))
    for payload in payloads:
        for reply in server.handle(CLIENT, payload):
            assert len(reply) == ftp.PAYLOAD_LEN
            frame = decode(reply)
            assert frame.opcode in (ftp.ACK, ftp.NAK) and frame.size <= ftp.MAX_DATA


def test_a_log_gone_under_its_snapshot_fails_reads_instead_of_looping(tmp_path):
    log = tmp_path / "flight.tlog"
    log.write_bytes(b"t" * 1000)
    server = FtpServer(VehicleFiles(Params(), OnboardLogs([log])))
    opened = one(server, request(ftp.OPEN_FILE_RO, seq=1, data=b"/logs/flight.tlog"))
    assert struct.unpack("<I", opened.data) == (1000,)
    log.unlink()
    assert one(server, request(ftp.READ_FILE, seq=2, offset=300)).data == bytes([ftp.FAIL])
    assert one(server, request(ftp.BURST_READ_FILE, seq=3, offset=300)).data == bytes([ftp.FAIL])
