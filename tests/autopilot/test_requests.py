"""The request router: each typed request has one handler in the stage that owns it, and a new
command is one request type plus one handler plus one table line."""

from __future__ import annotations

import dataclasses
import inspect

from autopilot.mavlink import requests as rq
from autopilot.modes import Mode
from autopilot.requests import ROUTES, route
from mavwire.dialect import mav
from tests.autopilot.core_flight import Flight


def test_every_request_type_has_one_route():
    types = {
        cls
        for _, cls in inspect.getmembers(rq, inspect.isclass)
        if dataclasses.is_dataclass(cls) and cls.__module__ == rq.__name__ and cls is not rq.Refused
    }
    assert set(ROUTES) == types


def test_a_new_request_is_one_type_and_one_table_line(monkeypatch):
    @dataclasses.dataclass(frozen=True)
    class PingRequest:
        pass

    seen = []

    def ping(vehicle, link, request):
        seen.append((vehicle, link, request))
        return mav.MAV_RESULT_ACCEPTED

    monkeypatch.setitem(ROUTES, PingRequest, ping)
    assert route("vehicle", 3, PingRequest()) == mav.MAV_RESULT_ACCEPTED
    assert seen == [("vehicle", 3, PingRequest())]


def _command(flight, command, *params):
    flight.sent.clear()
    flight.send(mav.MAVLink_command_long_message(1, 1, command, 0, *params, *[0] * (7 - len(params))))
    return [m.get_type() for m in flight.sent], flight.sent


def test_requests_answer_through_the_vehicle_core():
    flight = Flight()
    kinds, sent = _command(flight, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert kinds == ["COMMAND_ACK", "AUTOPILOT_VERSION"]  # the message follows its ack
    assert sent[0].result == mav.MAV_RESULT_ACCEPTED
    kinds, sent = _command(flight, mav.MAV_CMD_DO_CHANGE_SPEED, 0, 99.0)
    assert kinds == ["STATUSTEXT", "COMMAND_ACK"] and sent[1].result == mav.MAV_RESULT_DENIED
    kinds, sent = _command(flight, mav.MAV_CMD_MISSION_START)
    assert sent[-1].result == mav.MAV_RESULT_DENIED  # no mission
    kinds, sent = _command(flight, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert sent[-1].result == mav.MAV_RESULT_ACCEPTED and flight.vehicle.commander.mode == Mode.RTL
    flight.sent.clear()
    flight.send(mav.MAVLink_set_mode_message(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 77))
    assert [m.get_type() for m in flight.sent] == ["STATUSTEXT"] and flight.vehicle.commander.mode == Mode.RTL
