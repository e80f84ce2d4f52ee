"""A real `cropwing sim` + `cropwing autopilot` pair whose autopilot is killed (SIGKILL) mid-mission and
started again on the same state folder, watched by cropwing's own client: the kill-and-restart rig of
tests/autopilot/test_kill_restart.py and benchmarks/kill_restart.py.

The autopilot pushes its GCS link (udpout) to the client's listening port, as `cropwing fly` runs it, so
the client hears a restarted process from its first message on (its status text and the mission item it
resumed at its first plant tick included).
"""

from __future__ import annotations

import math
import signal
import time
from dataclasses import dataclass
from pathlib import Path

from autopilot.geo import LocalFrame
from autopilot.mission.store import MissionStore
from autopilot.params import Params
from autopilot.restart import FlightRecord, parse
from autopilot.state_files import read_state
from gcs.client import Vehicle
from gcs.planning.formats import for_autopilot
from gcs.processes import Children, cropwing_argv
from mavwire.dialect import mav
from mavwire.mission import MissionItem

#: RESTART_MODE value -> the mode name the client reads in the heartbeat
MODE_NAMES = {0: "RTL", 1: "LOITER", 2: "AUTO"}
#: the square the mission flies around home: corners this far out (m), at this height (m)
SIDE_M, ALT_M = 300.0, 100.0


def square_mission(home_lat: float, home_lon: float, home_alt: float, laps: int = 2) -> list[MissionItem]:
    """``laps`` times round a SIDE_M square north-east of home (frame 3: relative altitude)."""
    frame = LocalFrame(home_lat, home_lon, home_alt)
    corners = [(SIDE_M, 0.0), (SIDE_M, SIDE_M), (0.0, SIDE_M), (0.0, 0.0)] * laps
    items = []
    for seq, (north, east) in enumerate(corners):
        lat, lon, _ = frame.to_geodetic(north, east, 0.0)
        items.append(
            MissionItem(
                seq,
                3,
                mav.MAV_CMD_NAV_WAYPOINT,
                0,
                1,
                0.0,
                20.0,
                0.0,
                math.nan,
                round(lat * 1e7),
                round(lon * 1e7),
                ALT_M,
            )  # fmt: skip
        )
    return items


@dataclass
class Restart:
    """One kill and restart: the state files could all be read back, home and the item were kept,
    the mode and arming it came up in, and the wall time from the new process's start to the client
    seeing it armed in that mode (s; None if it never did)."""

    files_readable: bool
    home_kept: bool
    item_kept: bool
    item: int
    wanted: str
    mode: str
    armed: bool
    restart_s: float | None
    problems: list[str]


def read_state_files(state: Path) -> tuple[FlightRecord | None, list[str]]:
    """The flight record and every problem reading the three state files back."""
    problems = []
    text, reason = read_state(state / "params.parm")
    if reason:  # no file is no problem: nothing was set, the defaults hold
        problems.append(reason)
    elif text is not None:
        problems += Params().load(text)
    store = MissionStore(state / "mission.json")
    reason = store.load()
    if reason or not store.items:
        problems.append(reason or "mission.json holds no mission")
    record = None
    text, reason = read_state(state / "flight.json")
    if text is None:
        problems.append(reason or "no flight.json")
    else:
        record, reason = parse(text, state / "flight.json")
        if reason:
            problems.append(reason)
    return record, problems


class KillRestartRig:
    """The pair in ``folder``: ``start()`` flies ``square_mission`` in AUTO; ``kill_and_restart()``;
    ``close()`` (or ``with``) ends every child."""

    def __init__(self, folder: Path, seed: int = 1, controller: str = "pid") -> None:
        self.folder = folder
        self.seed = seed
        self.controller = controller
        self.state = folder / "state"
        self.children = Children()
        self.autopilot = None
        self.client: Vehicle | None = None
        self.items: list[MissionItem] = []
        self.starts = 0

    def __enter__(self) -> KillRestartRig:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        self.children.stop_all()

    def _start_autopilot(self, restart_mode: int) -> None:
        self.starts += 1
        argv = cropwing_argv(
            "autopilot",
            "--sim",
            f"tcp:127.0.0.1:{self.sim_port}",
            "--gcs",
            f"udpout:127.0.0.1:{self.client.local_port}",
            "--api",
            "none",
            "--controller",
            self.controller,
            "--seed",
            str(self.seed),
            "--state-dir",
            str(self.state),
            "--set",
            f"RESTART_MODE={restart_mode}",
        )
        self._spawned = time.monotonic()
        self.autopilot = self.children.start("autopilot", argv, self.folder / f"autopilot-{self.starts}.log")
        self.autopilot.wait_for_line(r"ready ", 60)

    def start(self, restart_mode: int = 0, laps: int = 2) -> None:
        sim = self.children.start(
            "sim",
            cropwing_argv("sim", "--listen", "tcp:127.0.0.1:0", "--speed", "max", "--seed", str(self.seed)),
            self.folder / "sim.log",
        )
        self.sim_port = int(sim.wait_for_line(r"listening on tcp:[\d.]+:(\d+)", 60).group(1))
        self.client = Vehicle("udpin:127.0.0.1:0")
        self._start_autopilot(restart_mode)
        self.client.wait_heartbeat(timeout=60)
        #: wall time from the first autopilot process's start to the client hearing it (s)
        self.cold_start_s = time.monotonic() - self._spawned
        self.client.wait_ready(timeout=60)
        home = self.client.home
        square = square_mission(home.latitude * 1e-7, home.longitude * 1e-7, home.altitude * 1e-3, laps)
        # as cropwing uploads it: under ArduPilot seq 0 is home (never flown), the square from seq 1
        self.items = for_autopilot(square, self.client.home_lla, self.client.autopilot)
        self.client.upload_mission(self.items)
        self.client.set_current(0)
        self.client.set_mode("AUTO")
        self.client.arm()

    @property
    def sim_time_s(self) -> float:
        pos = self.client.latest.get("GLOBAL_POSITION_INT")
        return pos.time_boot_ms / 1000 if pos is not None else 0.0

    def kill_and_restart(self, restart_mode: int, timeout_s: float = 60.0) -> Restart:
        """SIGKILL the autopilot, read its state files, start it again with RESTART_MODE=``restart_mode``
        and wait until the client sees it flying (armed) again."""
        home_before = self.client.home
        seen_seq = self.client.progress.current
        self.autopilot.proc.send_signal(signal.SIGKILL)
        self.autopilot.proc.wait(10)
        self.children.children.remove(self.autopilot)
        self.autopilot.stop()
        record, problems = read_state_files(self.state)
        with self.client._state_lock:
            self.client.heartbeat = None
            self.client.home = None
        # the new process's first report of the mission under way (in AUTO it flies on at once, so by
        # the time the client asked it may be an item further); before its first plant tick it
        # reports the mission not started
        under_way = (mav.MISSION_STATE_ACTIVE, mav.MISSION_STATE_PAUSED)
        currents = []
        remove_current = self.client.subscribe(
            "MISSION_CURRENT", lambda m: currents.append(m.seq) if m.mission_state in under_way else None
        )
        self._start_autopilot(restart_mode)
        started = self._spawned
        want = MODE_NAMES[restart_mode]
        restart_s = None
        deadline = started + timeout_s
        while time.monotonic() < deadline:
            if self.client.armed and self.client.mode == want:
                restart_s = time.monotonic() - started
                break
            time.sleep(0.01)
        self.client.wait_ready(timeout=max(1.0, deadline - time.monotonic()), need_gps=False)
        while not currents and time.monotonic() < deadline:
            time.sleep(0.02)
        remove_current()
        home = self.client.home
        home_kept = (
            home_before is not None
            and home is not None
            and (home.latitude, home.longitude, home.altitude)
            == (home_before.latitude, home_before.longitude, home_before.altitude)
        )
        item = currents[0] if currents else -1
        # the file is written before the tick that changed the item is answered, so the plant, held
        # since the kill, is still on that item (the client's telemetry before the kill may lag
        # behind it)
        item_kept = record is not None and record.seq >= seen_seq and item == record.seq
        return Restart(
            not problems,
            home_kept,
            item_kept,
            item,
            want,
            self.client.mode,
            self.client.armed,
            restart_s,
            problems,
        )

    def wait_sim_time(self, time_s: float, timeout_s: float = 60.0) -> None:
        """Until the plant's clock (as the client hears it) reaches ``time_s``."""
        deadline = time.monotonic() + timeout_s
        while self.sim_time_s < time_s and time.monotonic() < deadline:
            self.children.check_alive()
            time.sleep(0.005)

    def fly_on_to_item(self, seq: int, timeout_s: float) -> bool:
        """AUTO again (from the kept item) unless already; True once item ``seq`` is current (or the
        mission complete)."""
        if self.client.mode != "AUTO":
            self.client.set_mode("AUTO")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.children.check_alive()
            if self.client.progress.current >= seq or self.client.progress.finished:
                return True
            time.sleep(0.02)
        return False

    def fly_on(self, timeout_s: float) -> bool:
        """AUTO again (from the kept item) unless already, then wait for the mission to complete."""
        if self.client.mode != "AUTO":
            self.client.set_mode("AUTO")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.children.check_alive()
            if self.client.progress.finished:
                return True
            time.sleep(0.05)
        return False
