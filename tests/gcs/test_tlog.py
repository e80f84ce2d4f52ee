"""The tlog format: what TlogWriter writes, pymavlink and mavlogdump.py read back."""

import shutil
import struct
import subprocess
import sys
from pathlib import Path

from gcs.mavlink import mavlink, mavutil
from gcs.tlog import TlogWriter, read_tlog


def _packets():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msgs = [
        mavlink.MAVLink_heartbeat_message(1, 3, 129, 10, 4, 3),
        mavlink.MAVLink_global_position_int_message(1500, 453728330, 82928610, 230000, 100000, 1, 2, 3, 90),
        mavlink.MAVLink_nav_controller_output_message(0, 0, 90, 90, 50, 0.5, -0.25, 1.75),
    ]
    return [m.pack(mav) for m in msgs]


def test_record_layout_and_readers(tmp_path):
    path = tmp_path / "flight.tlog"
    packets = _packets()
    with TlogWriter(path) as log:
        for i, packet in enumerate(packets):
            log.write(1_700_000_000_000_000 + i * 1000, packet)
    raw = path.read_bytes()
    assert struct.unpack(">Q", raw[:8])[0] == 1_700_000_000_000_000
    assert raw[8 : 8 + len(packets[0])] == packets[0]

    msgs = list(read_tlog(path))
    assert [m.get_type() for m in msgs] == ["HEARTBEAT", "GLOBAL_POSITION_INT", "NAV_CONTROLLER_OUTPUT"]
    assert abs(msgs[1]._timestamp - 1_700_000_000.001) < 1e-6
    assert msgs[2].xtrack_error == 1.75

    conn = mavutil.mavlink_connection(str(path))
    assert conn.recv_match(type="GLOBAL_POSITION_INT").relative_alt == 100000


def test_mavlogdump_reads_it(tmp_path):
    path = tmp_path / "flight.tlog"
    with TlogWriter(path) as log:
        for i, packet in enumerate(_packets()):
            log.write(1_700_000_000_000_000 + i, packet)
    beside_python = Path(sys.executable).parent / "mavlogdump.py"
    tool = str(beside_python) if beside_python.exists() else shutil.which("mavlogdump.py")
    assert tool, "mavlogdump.py (pymavlink) is not installed"
    out = subprocess.run(
        [sys.executable, tool, "--types", "NAV_CONTROLLER_OUTPUT", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    ).stdout
    assert "NAV_CONTROLLER_OUTPUT" in out and "xtrack_error : 1.75" in out
