"""Helpers for the autopilot tests (imported by path: the tests run in importlib mode)."""

from __future__ import annotations

import time


def gcs_connection(port: int, timeout: float = 15.0):
    """A pymavlink GCS (255/190) listening on ``port`` that has heard the vehicle's heartbeat."""
    from pymavlink import mavutil
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190,
                                      dialect="ardupilotmega")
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
