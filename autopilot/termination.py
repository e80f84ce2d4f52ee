"""Flight termination (DO_FLIGHTTERMINATION, as a command or a mission item): the end of a flight.

The throttle is cut and both elevons go neutral for the rest of the flight; the vehicle stays armed,
so the plant flies on unpowered (a glide) until it meets the ground, which is the crash path
(sim.plant.Crash, the commander's crash rule). Nothing undoes it but a restart of the autopilot, as on
ArduPilot's advanced failsafe.
"""

from __future__ import annotations

from autopilot.control.api import ActuatorCommand
from mavwire.dialect import mav

#: what the actuators hold once terminated: elevons neutral (rad), throttle off
TERMINATED_OUTPUT = ActuatorCommand(0.0, 0.0, 0.0)


def terminate(vehicle, link: int, r) -> int:
    """The DO_FLIGHTTERMINATION command's handler (routed by autopilot/requests.py)."""
    if not vehicle.commander.armed:
        vehicle.statustext("DO_FLIGHTTERMINATION: not armed, nothing to terminate")
        return mav.MAV_RESULT_FAILED
    vehicle.terminate_flight()
    return mav.MAV_RESULT_ACCEPTED
