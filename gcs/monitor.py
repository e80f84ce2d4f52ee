"""`cropwing monitor`: a live view of a vehicle's position, mode, mission progress and cross-track
error (rich), until Ctrl-C or ``--duration``.

:func:`snapshot` (pure) turns the latest messages into the shown figures; the loop only redraws.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

from rich.console import Console
from rich.live import Live
from rich.table import Table

from gcs.client import BadUrl, VehicleError, connect
from gcs.client.modes import mode_name
from gcs.client.urls import parse_url
from gcs.commands import signing_key
from gcs.inputs import BadInput

MISSION_STATES = {0: "unknown", 1: "no mission", 2: "not started", 3: "active", 4: "paused", 5: "complete"}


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


ROWS = [
    ("mode", "mode", ""),
    ("armed", "armed", ""),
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
