"""PREFLIGHT_REBOOT_SHUTDOWN on the vehicle core: ArduPilot's answers (GCS_MAVLINK::handle_preflight_reboot)
as COMMAND_LONG and COMMAND_INT, and the request the I/O shell carries out (the restart itself, over real
processes and clients, is tests/autopilot/test_reboot_clients.py)."""

from __future__ import annotations

import pytest

from mavwire.dialect import mav
from tests.autopilot.core_flight import Flight

REBOOT = mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
FORCE = 20190226


def _long(flight: Flight, param1: float, param6: float = 0.0) -> int:
    flight.sent.clear()
    flight.send(mav.MAVLink_command_long_message(1, 1, REBOOT, 0, param1, 0, 0, 0, 0, param6, 0))
    return [m for m in flight.sent if m.get_type() == "COMMAND_ACK" and m.command == REBOOT][-1].result


def _int(flight: Flight, param1: float, y: int = 0) -> int:
    flight.sent.clear()
    flight.send(mav.MAVLink_command_int_message(1, 1, 0, REBOOT, 0, 0, param1, 0, 0, 0, 0, y, 0))
    return [m for m in flight.sent if m.get_type() == "COMMAND_ACK" and m.command == REBOOT][-1].result


def _texts(flight: Flight) -> list[str]:
    return [m.text for m in flight.sent if m.get_type() == "STATUSTEXT"]


@pytest.mark.parametrize("send", [_long, _int])
def test_reboot_answers_as_ardupilot(send):
    flight = Flight()
    vehicle = flight.vehicle
    for param1 in (0, 2, 4, 1.5):  # no reboot asked: nothing happens
        assert send(flight, param1) == mav.MAV_RESULT_UNSUPPORTED
        assert not vehicle.reboot_requested
    for param1 in (1, 3):  # reboot, and reboot to the bootloader (there is none: a reboot)
        assert send(flight, param1) == mav.MAV_RESULT_ACCEPTED
        assert vehicle.reboot_requested and "Rebooting" in _texts(flight)
        vehicle.reboot_requested = False  # the shell's part (autopilot/loop.py)
    flight.arm()
    for param1 in (1, 0):  # armed: FAILED whatever param1 asks, and why
        assert send(flight, param1) == mav.MAV_RESULT_FAILED
        assert not vehicle.reboot_requested
        assert any(t.startswith("Reboot refused: armed") for t in _texts(flight))
    assert send(flight, 1, FORCE) == mav.MAV_RESULT_ACCEPTED  # the force magic in param6 (y)
    assert vehicle.reboot_requested
    vehicle.reboot_requested = False
    assert send(flight, 1, FORCE + 2) == mav.MAV_RESULT_FAILED  # nearly the magic is no magic
