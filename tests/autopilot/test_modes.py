"""Flight modes' wire encodings under both identities."""

from __future__ import annotations

from autopilot.modes import Identity, Mode, custom_mode, decode_custom_mode, decode_do_set_mode


def test_mode_encodings_round_trip():
    for mode in Mode:
        assert decode_custom_mode(custom_mode(mode, Identity.ARDUPILOT), Identity.ARDUPILOT) is mode
    assert custom_mode(Mode.AUTO, Identity.PX4) == 0x04040000
    assert decode_do_set_mode(1, 4, 4, Identity.PX4) is Mode.AUTO
    assert decode_do_set_mode(1, 10, 0, Identity.ARDUPILOT) is Mode.AUTO
    assert decode_do_set_mode(1, 99, 0, Identity.ARDUPILOT) is None
