"""The plant link's frame reader."""

from __future__ import annotations

from autopilot.link.hilcodec import FrameReader
from mavwire.dialect import mav


def test_frame_reader_survives_garbage_and_split_frames():
    enc = mav.MAVLink(None, srcSystem=1, srcComponent=51)
    sensor = enc.hil_sensor_encode(50000, *[0.5] * 13, 0x1FFF, 0).pack(enc)
    state = enc.hil_state_quaternion_encode(
        50000, [1, 0, 0, 0], 0.1, 0, 0, 453721585, 82915845, 230000, 1350, 0, 0, 1350, 1351, 0, 0, -1000
    ).pack(enc)
    corrupt = bytearray(sensor)
    corrupt[20] ^= 0xFF
    stream = b"junk\xfd\x05" + bytes(corrupt) + state + sensor
    reader = FrameReader((107, 115))
    got = []
    for i in range(0, len(stream), 7):  # arbitrary TCP segmenting
        got += reader.feed(stream[i : i + 7])
    assert [m for m, _, _ in got] == [115, 107]
    assert got[0][1][8] == 453721585 and got[0][1][15] == 1351
    assert reader.bad >= 1
