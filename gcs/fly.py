"""`cropwing fly`: the main job.

Plans the field (or takes a .plan / .waypoints), starts `cropwing sim` and `cropwing autopilot` as
child processes on free loopback ports, uploads the mission over MAVLink with the scripting client,
arms, starts it, shows the mission progress, records the GCS link to ``flight.tlog`` (the autopilot
records the plant link to ``plant.tlog`` and its full-rate telemetry to ``vehicle.tlog``), and ends
with a summary table and a report folder. The children end with
this process, also on Ctrl-C or an error.

The summary is computed from the autopilot's onboard log ``vehicle.tlog`` (standard messages at full
rate, stamped with HIL time), so it is the same for the same seed however loaded the machine is, and
``cropwing replay OUT/vehicle.tlog`` reproduces it exactly. The GCS link's ``flight.tlog`` is what a
ground station saw: at high speed factors the vehicle paces its GCS streams by the wall clock, so its
position samples are sparser (``cropwing replay OUT/flight.tlog`` gives the same mission, shots and
coverage, and tracking figures from fewer samples). Without an onboard log (a vehicle that writes none)
the summary falls back to the GCS link's messages.
"""

from __future__ import annotations

import json
import sys
import time

from rich.console import Console

from gcs.monitor import battery_figures
from gcs.report.table import print_summary
from gcs.runner import session
from gcs.runner.crash import find_crash
from gcs.runner.hil import run_flight
from gcs.runner.landing import landed
from gcs.runner.settings import parser, settings_from
from gcs.tlog import read_tlog

PROG = "cropwing fly"


def main(argv: list[str]) -> int:
    args = parser(PROG, __doc__.split("\n\n")[1].replace("\n", " ")).parse_args(argv)
    console = Console(stderr=True)
    started = session.start(PROG, lambda: settings_from(args, time.localtime()))
    if started is None:
        return 2
    s, source = started
    out = s.out
    try:
        session.write_mission_files(source, out)
    except OSError as exc:
        print(f"{PROG}: cannot write the report folder --out {str(out)!r}: {exc.strerror}", file=sys.stderr)
        return 2
    try:
        run = run_flight(s, source.items, out, console, source.estimated_time_s)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; sim and autopilot stopped", file=sys.stderr)
        return 1
    if run.error:
        print(f"{PROG}: {run.error} (logs in {out})", file=sys.stderr)
    onboard = out / "vehicle.tlog"
    use_onboard = onboard.is_file() and onboard.stat().st_size > 0
    messages = list(read_tlog(onboard)) if use_onboard else run.messages
    crash = find_crash(messages) or find_crash(run.messages)
    flown = session.summarise(messages, source, out, f"{PROG} ({s.controller}, seed {s.seed})")
    if flown is None:
        return 1
    summary = flown.analysis.summary
    sim_time = summary["flight_time_s"] or 0.0
    battery = battery_figures(
        next((m for m in reversed(messages) if m.get_type() == "BATTERY_STATUS"), None),
        next((m for m in reversed(messages) if m.get_type() == "SYS_STATUS"), None),
    )
    extra = {
        # the autopilot's last battery report (its power module on the plant link)
        "energy_used_wh": battery.get("energy_used_wh"),
        "battery_remaining_pct": battery.get("battery_remaining_pct"),
        "wall_time_s": round(run.wall_s, 2),
        "real_time_factor": round(sim_time / run.wall_s, 1) if run.wall_s else None,
    }
    result = {
        **summary,
        "crashed": crash.as_dict() if crash else None,
        "landed": crash is None and landed(messages),
        # where, when and why it came to rest disarmed, as the ground saw it live (None: it did not)
        "landing": run.landing.as_dict() if run.landing and crash is None else None,
        **extra,
        "out": str(out),
        "tlog": str(onboard if use_onboard else run.tlog),
        "gcs_tlog": str(run.tlog),
        "report": flown.files,
        "plan": {
            k: source.summary[k]
            for k in ("lanes", "photos", "estimated_time_s", "path_length_m", "wind")
            if k in source.summary
        },
        "settings": {
            "controller": s.controller,
            "airframe": s.airframe,
            "seed": s.seed,
            "wind_ned_mps": list(s.wind),
            "turbulence": s.turbulence,
            "disturbance": s.disturbance,
            "spread": s.spread,
            "battery_mah": s.battery_mah,
            "speed": "max" if s.speed is None else s.speed,
        },
    }
    (out / "fly.json").write_text(json.dumps(result, indent=1))
    if s.json:
        print(json.dumps(result))
    else:
        print_summary(
            summary,
            f"{PROG}: summary",
            {
                "energy used [Wh]": extra["energy_used_wh"],
                "battery remaining [%]": extra["battery_remaining_pct"],
                "wall time [s]": extra["wall_time_s"],
                "real-time factor": extra["real_time_factor"],
            },
            console,
        )
        console.print(f"report written to {out}  (replay: cropwing replay {run.tlog})")
    return 0 if summary["mission_complete"] and not run.error and crash is None else 1
