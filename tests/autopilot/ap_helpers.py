"""Helpers for the autopilot tests: child processes, a GCS connection, flight-log readers."""

from __future__ import annotations

import socket
import sys
import tempfile
import time
from pathlib import Path

from gcs.processes import Child, ChildFailed
from mavwire.dialect import mav


def free_port(kind=socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def home_option(home) -> tuple[str, str]:
    """``cropwing sim``'s ``--home LAT,LON,ALT`` for ``home`` (deg, deg, m AMSL)."""
    return "--home", ",".join(f"{v:.7f}" for v in home)


class Proc:
    """A `cropwing` child (a :class:`gcs.processes.Child`) that has printed a line matching ``ready``
    (``match``); its stderr also goes to a log file in ``log_dir``."""

    def __init__(self, args: list[str], ready: str, timeout: float = 30.0, log_dir=None) -> None:
        name = args[3] if len(args) > 3 else "child"
        folder = Path(log_dir) if log_dir is not None else Path(tempfile.mkdtemp(prefix="cropwing-test-"))
        self.child = Child(name, args, folder / f"{name}-{id(self)}.log")
        self.p = self.child.proc
        try:
            self.match = self.child.wait_for_line(ready, timeout)
        except ChildFailed as exc:
            self.stop()
            raise RuntimeError(str(exc)) from None

    @property
    def stderr(self) -> str:
        """What it wrote to stderr so far."""
        return self.child.stderr_text()

    def stop(self) -> int:
        return self.child.stop(grace_s=10.0)


CROPWING = [sys.executable, "-m", "gcs.cli"]


def gcs_connection(port: int, timeout: float = 15.0):
    """A pymavlink GCS (255/190) listening on ``port`` that has heard the vehicle's heartbeat."""
    import socket

    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="ardupilotmega"
    )
    # a 100x run streams fast: a test that pauses reading must not lose datagrams to a full buffer
    conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    hb = conn.wait_heartbeat(timeout=timeout)
    assert hb is not None, "no heartbeat from the vehicle"
    return conn


def wait_msg(conn, kind, timeout: float = 5.0, cond=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = conn.recv_match(type=kind, blocking=True, timeout=max(0.01, deadline - time.monotonic()))
        if m is not None and (cond is None or cond(m)):
            return m
    return None


def collect(conn, kinds, duration: float) -> list:
    """Every message of ``kinds`` heard within ``duration`` seconds, in order."""
    out = []
    deadline = time.monotonic() + duration
    while time.monotonic() < deadline:
        m = conn.recv_match(type=kinds, blocking=True, timeout=max(0.01, deadline - time.monotonic()))
        if m is not None:
            out.append(m)
    return out


def default_survey():
    """The planner's default survey (the paper's field) as MISSION_ITEM_INT-like items (no home)."""
    import gcs.planning as planning

    return planning.plan_survey(planning.default_scenario()).items


def lane_legs(items) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """(start, end) lat/lon (deg) of every leg flown with the camera on: the survey's lanes."""
    legs, last_wp, start, camera_on = [], None, None, False
    for it in items:
        if it.command == 16:
            point = (it.x * 1e-7, it.y * 1e-7)
            if camera_on and start is not None:
                legs.append((start, point))
            start = point
            last_wp = point
        elif it.command == 206:
            camera_on = it.param1 > 0
            start = last_wp
    return legs


def lane_cte(
    truth_csv, items, home, window_m: float = 15.0, until_s: float = float("inf")
) -> tuple[list[float], dict]:
    """Cross-track errors (m) on the lanes from the sim's ground-truth log, plus per-lane counts.

    A truth row counts for a lane when its along-track position lies within the lane; its error is
    the cross-product form of the paper's CTE on that lane's line. Rows after ``until_s`` (sim time, s)
    are left out: what the aircraft does after the mission (RTL across the lanes) is not lane flying.
    """
    import numpy as np
    import pymap3d

    data = read_truth(truth_csv)
    n, e = data["north_m"], data["east_m"]
    errors, counts = [], {}
    for index, (a, b) in enumerate(lane_legs(items)):
        an, ae, _ = pymap3d.geodetic2ned(a[0], a[1], home[2], *home)
        bn, be, _ = pymap3d.geodetic2ned(b[0], b[1], home[2], *home)
        dn, de = bn - an, be - ae
        length = float(np.hypot(dn, de))
        along = ((n - an) * dn + (e - ae) * de) / length
        cross = (dn * (e - ae) - de * (n - an)) / length
        # the pass along this lane: near its line and between its ends, in its direction
        heading_ok = (data["vn_mps"] * dn + data["ve_mps"] * de) > 0
        mask = (along >= 0) & (along <= length) & (np.abs(cross) < window_m) & heading_ok
        mask &= data["time_s"] <= until_s
        counts[index] = int(mask.sum())
        errors.extend(cross[mask].tolist())
    return errors, counts


def read_truth(path):
    """The sim's ground-truth CSV (``#`` header lines, then a column row) as a structured array."""
    import io

    import numpy as np

    lines = [ln for ln in open(path).read().splitlines() if not ln.startswith("#")]
    return np.genfromtxt(io.StringIO("\n".join(lines)), delimiter=",", names=True)


def download_items(conn, mission_type: int, timeout: float = 60.0) -> list:
    """The vehicle's items of ``mission_type`` with pymavlink: the lowest missing item asked for, every
    item that comes kept (the vehicle sends copies and the next item unasked)."""
    conn.mav.mission_request_list_send(1, 1, mission_type)
    count = wait_msg(conn, "MISSION_COUNT", 10, lambda m: m.mission_type == mission_type)
    assert count is not None, "no MISSION_COUNT"
    items: dict[int, object] = {}
    deadline = time.monotonic() + timeout
    while len(items) < count.count and time.monotonic() < deadline:
        conn.mav.mission_request_int_send(1, 1, min(set(range(count.count)) - set(items)), mission_type)
        answered = time.monotonic() + 0.5
        while time.monotonic() < answered:
            m = conn.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=0.1)
            if m is not None and m.mission_type == mission_type:
                items[m.seq] = m
    conn.mav.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, mission_type)
    assert len(items) == count.count, f"downloaded {len(items)} of {count.count}"
    return [items[s] for s in range(count.count)]


def upload_items(conn, items, mission_type: int) -> int:
    """Upload MissionItem-like ``items`` with pymavlink; the MISSION_ACK result."""
    conn.mav.mission_count_send(1, 1, len(items), mission_type)
    kinds = ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"]
    # of this type only: the vehicle says ACCEPTED again for an earlier upload a few times
    while (m := wait_msg(conn, kinds, 10, lambda m: m.mission_type == mission_type)) is not None:
        if m.get_type() == "MISSION_ACK":
            return m.type
        conn.mav.send(items[m.seq].to_message(1, 1, mission_type))
    raise AssertionError("upload stalled")
