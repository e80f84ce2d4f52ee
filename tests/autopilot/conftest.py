"""Fixtures: real `cropwing autopilot` / `cropwing sim` processes on free loopback ports."""

from __future__ import annotations

import socket

import pytest

from tests.autopilot.ap_helpers import CROPWING, Proc, free_port


@pytest.fixture
def procs():
    started: list[Proc] = []

    def start(args: list[str], ready: str, timeout: float = 60.0) -> Proc:
        proc = Proc(CROPWING + args, ready, timeout)
        started.append(proc)
        return proc

    yield start
    for proc in reversed(started):
        proc.stop()


@pytest.fixture
def autopilot(procs, tmp_path):
    """start(*extra_args, gcs_port=None, state_dir=tmp_path) -> (Proc, gcs_port)."""

    def start(
        *extra: str, gcs_port: int | None = None, api: str = "none", sim: str | None = None, state_dir=None
    ) -> tuple[Proc, int]:
        port = gcs_port or free_port()
        args = [
            "autopilot",
            "--gcs",
            f"udpout:127.0.0.1:{port}",
            "--api",
            api,
            "--sim",
            sim or f"tcp:127.0.0.1:{free_port(socket.SOCK_STREAM)}",
            "--state-dir",
            str(state_dir or tmp_path),
            *extra,
        ]
        if "--controller" not in extra:
            args += ["--controller", "pid"]
        return procs(args, r"ready"), port

    return start


@pytest.fixture
def sim(procs):
    """start(*extra) -> (Proc, port): `cropwing sim` listening on a free port."""

    def start(*extra: str) -> tuple[Proc, int]:
        proc = procs(["sim", "--listen", "tcp:127.0.0.1:0", "--speed", "max", *extra], r"127\.0\.0\.1:(\d+)")
        return proc, int(proc.match.group(1))

    return start
