"""Fixtures: real `cropwing autopilot` / `cropwing sim` processes on free loopback ports."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import threading

import pytest


def free_port(kind=socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Proc:
    """A child process whose stderr is collected by a thread (so it never blocks on a full pipe)."""

    def __init__(self, args: list[str], ready: str, timeout: float = 30.0) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.lines: list[str] = []
        self._ready = threading.Event()
        self._pattern = re.compile(ready)
        self.match = None
        threading.Thread(target=self._read, daemon=True).start()
        threading.Thread(target=self.p.stdout.read, daemon=True).start()
        if not self._ready.wait(timeout):
            self.stop()
            raise RuntimeError(f"{args[:3]} not ready: {''.join(self.lines)[-2000:]}")

    def _read(self) -> None:
        for line in self.p.stderr:
            self.lines.append(line)
            if self.match is None:
                m = self._pattern.search(line)
                if m:
                    self.match = m
                    self._ready.set()
        if self.match is None:
            self._ready.set()

    @property
    def stderr(self) -> str:
        return "".join(self.lines)

    def stop(self) -> int:
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait(5)
        return self.p.returncode


CROPWING = [sys.executable, "-m", "gcs.cli"]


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

    def start(*extra: str, gcs_port: int | None = None, api: str = "none", sim: str | None = None,
              state_dir=None) -> tuple[Proc, int]:
        port = gcs_port or free_port()
        args = ["autopilot", "--gcs", f"udpout:127.0.0.1:{port}", "--api", api,
                "--sim", sim or f"tcp:127.0.0.1:{free_port(socket.SOCK_STREAM)}",
                "--state-dir", str(state_dir or tmp_path), *extra]
        if "--controller" not in extra:
            args += ["--controller", "pid"]
        return procs(args, r"ready"), port

    return start


@pytest.fixture
def sim(procs):
    """start(*extra) -> (Proc, port): `cropwing sim` listening on a free port."""

    def start(*extra: str) -> tuple[Proc, int]:
        proc = procs(["sim", "--listen", "tcp:127.0.0.1:0", "--speed", "max", *extra],
                     r"127\.0\.0\.1:(\d+)")
        return proc, int(proc.match.group(1))

    return start
