"""Test helpers: turn locally built messages into ones that look received from a given system."""

from gcs.mavlink import mavlink


def received(msg, src_system: int = 1, src_component: int = 1):
    """``msg`` packed by system ``src_system`` and parsed back, as the receive thread would see it."""
    sender = mavlink.MAVLink(None, srcSystem=src_system, srcComponent=src_component)
    sender.robust_parsing = True
    buf = msg.pack(sender)
    parser = mavlink.MAVLink(None)
    out = parser.parse_buffer(buf)
    assert out and len(out) == 1
    return out[0]
