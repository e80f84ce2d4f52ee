"""`cropwing monitor`: a live view of a vehicle's position, mode, mission progress and cross-track
error (rich), until Ctrl-C or ``--duration``.

:func:`snapshot` (pure) turns the latest messages into the shown figures; the loop only redraws.
:class:`LandingWatch` follows a link's messages and says when the vehicle has landed and disarmed,
where and why (the flight runner ends a flight on it, gcs/runner/hil.py).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass

from rich.console import Console
from rich.live import Live
from rich.table import Table

from gcs.client import BadUrl, VehicleError, connect
from gcs.client.modes import mode_name
from gcs.client.urls import parse_url
from gcs.commands import signing_key
from gcs.inputs import BadInput
from gcs.mavlink import mavlink

MISSION_STATES = {0: "unknown", 1: "no mission", 2: "not started", 3: "active", 4: "paused", 5: "complete"}
#: MAV_LANDED_STATE -> what the view shows
LANDED_STATES = {0: "unknown", 1: "on the ground", 2: "in the air", 3: "taking off", 4: "landing"}


def snapshot(latest: dict, autopilot: int) -> dict:
    """Figures from the latest message of each type (degrees, metres, m/s, seconds)."""
    out: dict = {}
    hb = latest.get("HEARTBEAT")
    if hb is not None:
        out["mode"] = mode_name(hb.custom_mode, autopilot)
        out["armed"] = bool(hb.base_mode & 128)
    pos = latest.get("GLOBAL_POSITION_INT")
    if pos is not None:
        out.update(
            time_s=pos.time_boot_ms / 1000,
            lat_deg=pos.lat * 1e-7,
            lon_deg=pos.lon * 1e-7,
            alt_m=pos.relative_alt / 1000,
        )
    hud = latest.get("VFR_HUD")
    if hud is not None:
        out.update(
            airspeed_mps=round(hud.airspeed, 2),
            groundspeed_mps=round(hud.groundspeed, 2),
            heading_deg=hud.heading,
            throttle_pct=hud.throttle,
        )
    att = latest.get("ATTITUDE")
    if att is not None:
        out.update(roll_deg=round(math.degrees(att.roll), 1), pitch_deg=round(math.degrees(att.pitch), 1))
    cur = latest.get("MISSION_CURRENT")
    if cur is not None:
        out.update(
            mission_item=cur.seq,
            mission_total=cur.total,
            mission_state=MISSION_STATES.get(getattr(cur, "mission_state", 0), "?"),
        )
    ext = latest.get("EXTENDED_SYS_STATE")
    if ext is not None:
        out["landed_state"] = LANDED_STATES.get(ext.landed_state, "?")
    nav = latest.get("NAV_CONTROLLER_OUTPUT")
    if nav is not None:
        out.update(
            xtrack_m=round(nav.xtrack_error, 2), alt_error_m=round(nav.alt_error, 2), wp_dist_m=nav.wp_dist
        )
    out.update(battery_figures(latest.get("BATTERY_STATUS"), latest.get("SYS_STATUS")))
    text = latest.get("STATUSTEXT")
    if text is not None:
        out["status"] = text.text if isinstance(text.text, str) else text.text.decode(errors="replace")
    return out


def battery_figures(status, sys_status=None) -> dict:
    """The battery as the vehicle reports it: BATTERY_STATUS (voltage V, current A, charge mAh and
    energy Wh used, remaining %), else what SYS_STATUS carries (voltage, current, remaining); a figure
    the vehicle marks unknown is left out."""
    out: dict = {}
    if status is not None:
        cells = [v for v in status.voltages if v != 0xFFFF]
        if cells:
            out["battery_v"] = round(sum(cells) / 1000, 2)
        if status.current_battery != -1:
            out["battery_a"] = round(status.current_battery / 100, 2)
        if status.current_consumed != -1:
            out["battery_used_mah"] = status.current_consumed
        if status.energy_consumed != -1:
            out["energy_used_wh"] = round(status.energy_consumed / 36, 2)  # hJ -> Wh
        if status.battery_remaining != -1:
            out["battery_remaining_pct"] = status.battery_remaining
    elif sys_status is not None:
        if sys_status.voltage_battery != 0xFFFF:
            out["battery_v"] = round(sys_status.voltage_battery / 1000, 2)
        if sys_status.current_battery != -1:
            out["battery_a"] = round(sys_status.current_battery / 100, 2)
        if sys_status.battery_remaining != -1:
            out["battery_remaining_pct"] = sys_status.battery_remaining
    return out


#: a vehicle at rest within this distance of home (m) landed at home
AT_HOME_M = 100.0
#: the mean Earth radius (m): a few km from home, distances on a sphere are good to well under 1 %
EARTH_RADIUS_M = 6_371_000.0
#: the landed states of a vehicle that is flying (or taking off, or landing)
FLYING_STATES = frozenset(
    {mavlink.MAV_LANDED_STATE_IN_AIR, mavlink.MAV_LANDED_STATE_TAKEOFF, mavlink.MAV_LANDED_STATE_LANDING}
)
#: the start of a status text that says why a vehicle lands -> how the landing message tells it
#: (the last one said before the landing began counts: ArduPilot's texts, autopilot/commander.py,
#: autopilot/vehicle.py, autopilot/fence_guard.py)
LANDING_CAUSES = (
    ("Battery 1 is", "after the battery failsafe"),
    ("battery failsafe", "after the battery failsafe"),
    ("failsafe: GCS heartbeat lost", "after the GCS-loss failsafe"),
    ("fence breached", "after a fence breach"),
)


@dataclass(frozen=True)
class Landing:
    """Where and when a vehicle came to rest on the ground, disarmed: sim time (s since boot), position
    (deg), distance from home (m; None without a HOME_POSITION) and why it landed (``cause``: "after the
    battery failsafe", ..., or the mode it landed in, "in RTL")."""

    time_s: float
    lat_deg: float
    lon_deg: float
    home_distance_m: float | None
    cause: str

    def describe(self) -> str:
        """``landed at home after the battery failsafe at t=312 s``."""
        d = self.home_distance_m
        if d is None:
            where = f"at {self.lat_deg:.6f}, {self.lon_deg:.6f}"
        elif d <= AT_HOME_M:
            where = "at home"
        else:
            where = f"{d:.0f} m from home"
        return f"landed {where} {self.cause} at t={self.time_s:.0f} s"

    def as_dict(self) -> dict:
        return asdict(self)


class LandingWatch:
    """Follows a vehicle's messages (feed it every one, in order); ``landing`` is set once the vehicle,
    after having flown (landed state IN_AIR, TAKEOFF or LANDING), reports ON_GROUND
    (EXTENDED_SYS_STATE) and a disarmed HEARTBEAT. A crash comes to rest the same way: tell them apart
    with :class:`gcs.runner.crash.CrashWatch` first."""

    def __init__(self, autopilot: int = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA) -> None:
        self.landing: Landing | None = None
        #: the vehicle's MAV_AUTOPILOT, for the name of the mode it lands in
        self.autopilot = autopilot
        self._flown = False
        self._landing_begun = False
        self._on_ground = False
        self._armed: bool | None = None
        self._mode: int | None = None
        self._position = None
        self._home = None
        self._cause: str | None = None

    def see(self, msg) -> None:
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            self._position = msg
        elif kind == "HOME_POSITION":
            self._home = msg
        elif kind == "EXTENDED_SYS_STATE":
            self._flown = self._flown or msg.landed_state in FLYING_STATES
            self._landing_begun |= msg.landed_state == mavlink.MAV_LANDED_STATE_LANDING
            self._on_ground = msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
        elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.type != mavlink.MAV_TYPE_GCS:
            self._armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self._mode = msg.custom_mode
        elif kind == "STATUSTEXT" and not self._landing_begun:
            text = msg.text.decode("ascii", "replace") if isinstance(msg.text, bytes) else str(msg.text)
            why = next((why for start, why in LANDING_CAUSES if text.startswith(start)), None)
            self._cause = why or self._cause
        if self.landing is None and self._flown and self._on_ground and self._armed is False:
            self.landing = self._landing()

    def _landing(self) -> Landing:
        p, h = self._position, self._home
        lat, lon = (p.lat * 1e-7, p.lon * 1e-7) if p else (0.0, 0.0)
        distance = None
        if p is not None and h is not None:
            north = math.radians(lat - h.latitude * 1e-7) * EARTH_RADIUS_M
            east = math.radians(lon - h.longitude * 1e-7) * EARTH_RADIUS_M * math.cos(math.radians(lat))
            distance = round(math.hypot(north, east), 1)
        mode = f"in {mode_name(self._mode, self.autopilot)}" if self._mode is not None else "on its own"
        return Landing(p.time_boot_ms / 1000 if p else 0.0, lat, lon, distance, self._cause or mode)


ROWS = [
    ("mode", "mode", ""),
    ("armed", "armed", ""),
    ("landed_state", "landed state", ""),
    ("time_s", "vehicle time", "s"),
    ("lat_deg", "latitude", "deg"),
    ("lon_deg", "longitude", "deg"),
    ("alt_m", "altitude above home", "m"),
    ("airspeed_mps", "airspeed", "m/s"),
    ("groundspeed_mps", "ground speed", "m/s"),
    ("heading_deg", "heading", "deg"),
    ("roll_deg", "roll", "deg"),
    ("pitch_deg", "pitch", "deg"),
    ("throttle_pct", "throttle", "%"),
    ("mission_item", "mission item", ""),
    ("mission_state", "mission state", ""),
    ("xtrack_m", "cross-track error", "m"),
    ("alt_error_m", "altitude error", "m"),
    ("wp_dist_m", "distance to waypoint", "m"),
    ("battery_v", "battery voltage", "V"),
    ("battery_a", "battery current", "A"),
    ("battery_used_mah", "battery used", "mAh"),
    ("energy_used_wh", "energy used", "Wh"),
    ("battery_remaining_pct", "battery remaining", "%"),
    ("status", "last status text", ""),
]


def render(snap: dict, url: str) -> Table:
    table = Table(title=f"cropwing monitor  {url}")
    table.add_column("")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for key, label, unit in ROWS:
        value = snap.get(key, "-")
        if key == "mission_item" and "mission_total" in snap:
            value = f"{value} / {snap['mission_total']}"
        elif isinstance(value, float) and key in ("lat_deg", "lon_deg"):
            value = f"{value:.7f}"
        table.add_row(label, str(value), unit)
    return table


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="cropwing monitor", description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--connect",
        metavar="URL",
        default="udpin:0.0.0.0:14550",
        help="vehicle link (default udpin:0.0.0.0:14550)",
    )
    p.add_argument("--timeout", type=float, default=30.0, metavar="S", help="seconds to wait for a heartbeat")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--rate", type=float, default=4.0, metavar="HZ", help="redraws per second (4)")
    p.add_argument("--json", action="store_true", help="no live view; print the last snapshot as JSON")
    p.add_argument("--signing-key", metavar="FILE", help="sign the link with this MAVLink 2 key")
    args = p.parse_args(argv)
    try:
        parse_url(args.connect)
        key = signing_key(args.signing_key)
    except (BadUrl, BadInput) as exc:
        print(f"cropwing monitor: {exc}", file=sys.stderr)
        return 2
    for name, value in (("--timeout", args.timeout), ("--duration", args.duration), ("--rate", args.rate)):
        if value is not None and not (math.isfinite(value) and value > 0):
            print(f"cropwing monitor: {name} {value!r} must be a positive number", file=sys.stderr)
            return 2
    try:
        vehicle = connect(args.connect, timeout=args.timeout, signing_key=key)
    except VehicleError as exc:
        print(f"cropwing monitor: {exc}", file=sys.stderr)
        return 1
    end = time.monotonic() + args.duration if args.duration else math.inf
    snap: dict = {}
    try:
        if args.json:
            while time.monotonic() < end:
                time.sleep(1.0 / args.rate)
        else:
            with Live(
                render({}, args.connect), console=Console(stderr=True), refresh_per_second=args.rate
            ) as live:
                while time.monotonic() < end:
                    live.update(render(snapshot(dict(vehicle.latest), vehicle.autopilot), args.connect))
                    time.sleep(1.0 / args.rate)
    except KeyboardInterrupt:
        pass
    finally:
        snap = snapshot(dict(vehicle.latest), vehicle.autopilot)
        vehicle.close()
    if args.json:
        print(json.dumps(snap))
    return 0
