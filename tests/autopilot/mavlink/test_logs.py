"""The onboard-log protocol core (pure) over logs on disk."""

from __future__ import annotations

from autopilot.mavlink.logs import BATCH, PACKET, LogProtocol
from autopilot.onboard_logs import OnboardLogs
from mavwire.dialect import mav

GCS = ("link", "addr")


def _drain(proto: LogProtocol, first: list) -> list:
    out = list(first)
    while batch := proto.poll():
        out += batch
    return [m for _, m in out]


def test_no_logs_is_one_empty_entry_at_once(tmp_path):
    proto = LogProtocol(OnboardLogs([tmp_path / "not-written.tlog"]), first_id=1)
    replies = proto.handle(mav.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF), GCS)
    assert [(m.id, m.num_logs, m.size) for _, m in replies] == [(0, 0, 0)]


def test_list_then_download_gives_exactly_the_listed_bytes(tmp_path):
    log = tmp_path / "flight.tlog"
    log.write_bytes(bytes(i % 256 for i in range(PACKET * 40 + 33)))
    logs = OnboardLogs([log])
    proto = LogProtocol(logs, first_id=1)
    ((partner, entry),) = proto.handle(mav.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF), GCS)
    assert partner == GCS and (entry.id, entry.num_logs, entry.last_log_num) == (1, 1, 1)
    size = entry.size
    with open(log, "ab") as f:  # the log grows after the listing: the download keeps to the listed size
        f.write(b"more")
    first = proto.handle(mav.MAVLink_log_request_data_message(1, 1, 1, 0, 0xFFFFFFFF), GCS)
    assert len(first) == BATCH  # streamed, not flooded
    packets = _drain(proto, first)
    assert [p.ofs for p in packets] == list(range(0, size, PACKET))
    assert packets[-1].count == 33 and all(p.count == PACKET for p in packets[:-1])
    assert b"".join(bytes(p.data[: p.count]) for p in packets) == log.read_bytes()[:size]


def test_a_log_ending_on_a_whole_packet_ends_with_an_empty_one_and_end_stops(tmp_path):
    log = tmp_path / "a.tlog"
    log.write_bytes(b"z" * PACKET * 2)
    proto = LogProtocol(OnboardLogs([log]), first_id=0)  # PX4 numbering
    proto.handle(mav.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF), GCS)
    packets = _drain(proto, proto.handle(mav.MAVLink_log_request_data_message(1, 1, 0, 0, 1000), GCS))
    assert [(p.ofs, p.count) for p in packets] == [(0, PACKET), (PACKET, PACKET), (2 * PACKET, 0)]
    # a chunk inside the log: just its packets
    packets = _drain(proto, proto.handle(mav.MAVLink_log_request_data_message(1, 1, 0, 0, PACKET), GCS))
    assert [(p.ofs, p.count) for p in packets] == [(0, PACKET)]
    # an unknown log id: one empty packet at once; LOG_REQUEST_END stops a transfer
    ((_, bad),) = proto.handle(mav.MAVLink_log_request_data_message(1, 1, 7, 0, 90), GCS)
    assert (bad.id, bad.count) == (7, 0)
    big = tmp_path / "b.tlog"
    big.write_bytes(b"q" * PACKET * BATCH * 3)
    proto = LogProtocol(OnboardLogs([big]), first_id=1)
    proto.handle(mav.MAVLink_log_request_data_message(1, 1, 1, 0, 0xFFFFFFFF), GCS)
    proto.handle(mav.MAVLink_log_request_end_message(1, 1), GCS)
    assert proto.poll() == []
