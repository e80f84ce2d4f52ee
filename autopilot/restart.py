"""What a flight needs to survive a kill of the autopilot: home, the current mission item, whether it
was armed and what the mission's DO items set on the way (airspeed, camera trigger distance), as one
small record (the flight file beside the parameter and mission files), and the rule
by which a restarted autopilot takes it up again.

Pure: the vehicle builds a :class:`FlightRecord` after each event and hands it to its persist callback
only when it differs from the last one written (home moved, the current item changed, armed or
disarmed); it never changes on a plain tick, so a flight writes the file a handful of times per
mission leg, not per tick.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from autopilot.modes import Mode
from mavwire.dialect import mav

FORMAT = "cropwing-flight-1"

#: RESTART_MODE -> the mode an aircraft that was flying when the autopilot died comes back in
RESTART_MODES = {0: Mode.RTL, 1: Mode.LOITER, 2: Mode.AUTO}


@dataclass(frozen=True, slots=True)
class FlightRecord:
    """home: (lat deg, lon deg, alt m AMSL) or None before the first fix; seq: the current mission
    item; armed: the vehicle was armed; time_s: the plant's time (s) when this was recorded (a lower
    bound of the time at a kill, so a plant whose clock is earlier is another flight); speed_mps: the
    airspeed a DO_CHANGE_SPEED asked (m/s, None: AIRSPEED_CRUISE); camera_m: the camera trigger
    distance (m, 0: off)."""

    home: tuple[float, float, float] | None
    seq: int
    armed: bool
    time_s: float = 0.0
    speed_mps: float | None = None
    camera_m: float = 0.0

    def _state(self) -> tuple:
        return (self.home, self.seq, self.armed, self.speed_mps, self.camera_m)

    def same_flight_state(self, other: FlightRecord | None) -> bool:
        """Equal but for the time stamp (a new time alone is no reason to write)."""
        return other is not None and self._state() == other._state()

    def to_text(self) -> str:
        return json.dumps(
            {
                "format": FORMAT,
                "home": list(self.home) if self.home is not None else None,
                "seq": self.seq,
                "armed": self.armed,
                "time_s": self.time_s,
                "speed_mps": self.speed_mps,
                "camera_m": self.camera_m,
            }
        )


def parse(text: str, path: Path) -> tuple[FlightRecord | None, str]:
    """(record, '') of a flight file's text, or (None, one-line reason naming ``path``)."""
    try:
        data = json.loads(text)
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT} record")
        home = data["home"]
        if home is not None:
            lat, lon, alt = (float(v) for v in home)
            if not (all(math.isfinite(v) for v in (lat, lon, alt)) and abs(lat) <= 90 and abs(lon) <= 180):
                raise ValueError(f"home {home!r} is no place")
            home = (lat, lon, alt)
        seq, armed, time_s = data["seq"], data["armed"], float(data["time_s"])
        if not isinstance(seq, int) or isinstance(seq, bool) or seq < 0:
            raise ValueError(f"seq {seq!r} is not an item number")
        if not isinstance(armed, bool):
            raise ValueError(f"armed {armed!r} is not true/false")
        if not math.isfinite(time_s) or time_s < 0:
            raise ValueError(f"time_s {time_s!r} is not a plant time")
        speed = data.get("speed_mps")
        speed = None if speed is None else float(speed)
        camera_m = float(data.get("camera_m", 0.0))
        for name, value in (("speed_mps", speed), ("camera_m", camera_m)):
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} {value!r} is not a distance or speed")
    except (ValueError, KeyError, TypeError, OverflowError, RecursionError) as exc:
        return None, f"flight file {path}: unreadable ({exc})"
    return FlightRecord(home, seq, armed, time_s, speed, camera_m), ""


@dataclass(frozen=True, slots=True)
class Resume:
    """What a restarted vehicle takes up at the plant's first tick: home, the current item, the DO
    items' airspeed and camera distance (as in :class:`FlightRecord`), and the mode to fly armed in
    (None: stay disarmed in its start mode)."""

    home: tuple[float, float, float]
    seq: int
    fly_in: Mode | None
    speed_mps: float | None = None
    camera_m: float = 0.0


def resume(
    record: FlightRecord | None,
    plant_time_s: float,
    plant_alt_amsl_m: float,
    plant_speed_mps: float,
    crash_agl_m: float,
    rest_speed_mps: float,
    restart_mode: int,
) -> Resume | None:
    """The record taken up at the plant's first tick, or None to start afresh: no record, a vehicle
    that was disarmed (the plant is held while disarmed, so home is set again where it was), or a
    plant whose clock is earlier than the record (a new plant: another flight).

    The aircraft flies on only if it was armed and the plant says it is airborne: above home by more
    than ``crash_agl_m`` (m) or moving at ``rest_speed_mps`` (m/s) or faster (the commander's crash
    rule, turned round)."""
    if record is None or record.home is None or not record.armed or plant_time_s < record.time_s:
        return None
    airborne = plant_alt_amsl_m - record.home[2] > crash_agl_m or plant_speed_mps >= rest_speed_mps
    fly_in = RESTART_MODES.get(int(restart_mode), Mode.RTL) if airborne else None
    return Resume(record.home, record.seq, fly_in, record.speed_mps, record.camera_m)


# -- PREFLIGHT_REBOOT_SHUTDOWN (routed by autopilot/requests.py) ---------------------------------
#: param1 values that reboot the autopilot: 1, and 3 (to the bootloader; like ArduPilot's SITL, which
#: has none to stay in, it restarts)
REBOOT_ACTIONS = (1.0, 3.0)


def reboot(vehicle, link: int, r) -> int:
    """ArduPilot's rule (GCS_MAVLINK::handle_preflight_reboot): refused while armed unless forced
    (FAILED, whatever param1 asks), then UNSUPPORTED unless param1 asks a reboot. Accepted, the core
    raises ``reboot_requested``: the I/O shell sends the COMMAND_ACK first, then builds the vehicle core
    afresh from its state files (parameters, mission, fence, rally, this flight file) over the same
    links, as a restart after a kill would (autopilot/loop.py)."""
    if vehicle.commander.armed and not r.force:
        vehicle.statustext("Reboot refused: armed (force: param6 20190226)", mav.MAV_SEVERITY_WARNING)
        return mav.MAV_RESULT_FAILED
    if r.action not in REBOOT_ACTIONS:
        return mav.MAV_RESULT_UNSUPPORTED
    vehicle.statustext("Rebooting", mav.MAV_SEVERITY_NOTICE)
    vehicle.reboot_requested = True
    return mav.MAV_RESULT_ACCEPTED
