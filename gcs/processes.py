"""Child processes that end with their parent: the one process helper of the flight commands, the
tests and the benchmarks.

Three layers make sure no child outlives the ground tool, whatever way it ends:
- on Linux each child asks the kernel for SIGTERM when its parent dies (``PR_SET_PDEATHSIG``), which
  covers even a SIGKILL of the parent;
- :class:`Children` is a context manager that terminates (then kills) every child on exit, normal or
  by exception, including KeyboardInterrupt;
- :func:`terminate_on_sigterm` turns SIGTERM/SIGHUP of the parent into SystemExit so that exit runs.
Each child's stdout and stderr go to a log file; :meth:`Child.wait_for_line` reads stderr lines (for
a sim that prints the port it listens on) while copying them to the log.
"""

from __future__ import annotations

import ctypes
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass  # not Linux: the context manager and signal handlers still clean up


def cropwing_argv(*args: str) -> list[str]:
    """argv that runs `cropwing ARGS` with this interpreter (no dependence on PATH)."""
    return [sys.executable, "-m", "gcs.cli", *args]


class ChildFailed(RuntimeError):
    """A child that exited early or did not say what we waited for; the message quotes its log."""


class Child:
    """One child process; stderr is copied line by line to ``log_path``."""

    def __init__(self, name: str, argv: list[str], log_path: Path, env: dict | None = None):
        self.name = name
        self.argv = argv
        self.log_path = Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "w", buffering=1)  # noqa: SIM115 (closed in stop())
        self._log.write(" ".join(argv) + "\n")
        self._lines: list[str] = []
        self._cond = threading.Condition()
        full_env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.proc = subprocess.Popen(
            argv,
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=subprocess.PIPE,
            text=True,
            env=full_env,
            preexec_fn=_die_with_parent,
        )
        self._pump = threading.Thread(target=self._copy_stderr, name=f"{name}-stderr", daemon=True)
        self._pump.start()

    def _copy_stderr(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self._log.write(line)
            with self._cond:
                self._lines.append(line)
                self._cond.notify_all()
        with self._cond:
            self._cond.notify_all()

    def wait_for_line(self, pattern: str, timeout: float) -> re.Match:
        """The first stderr line matching ``pattern``; raises ChildFailed on exit or timeout."""
        regex = re.compile(pattern)
        end = time.monotonic() + timeout
        seen = 0
        with self._cond:
            while True:
                for line in self._lines[seen:]:
                    match = regex.search(line)
                    if match:
                        return match
                seen = len(self._lines)
                if self.proc.poll() is not None and not self._pump.is_alive():
                    raise ChildFailed(
                        f"{self.name} exited with status {self.proc.returncode} "
                        f"before printing /{pattern}/: {self.tail()}"
                    )
                left = end - time.monotonic()
                if left <= 0:
                    raise ChildFailed(
                        f"{self.name} did not print /{pattern}/ within {timeout:g} s: {self.tail()}"
                    )
                self._cond.wait(min(left, 0.2))

    def tail(self, lines: int = 5) -> str:
        """The last ``lines`` stderr lines joined on one line (for error messages)."""
        return " | ".join(line.strip() for line in self._lines[-lines:]) or "(no output)"

    def stderr_text(self) -> str:
        """Everything the child wrote to stderr so far (all of it once :meth:`stop` returned)."""
        with self._cond:
            return "".join(self._lines)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, grace_s: float = 5.0) -> int | None:
        """SIGTERM, then SIGKILL after ``grace_s``; returns the exit status."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5.0)
        self._pump.join(timeout=2.0)
        if self.proc.stderr:
            self.proc.stderr.close()
        self._log.close()
        return self.proc.returncode


class Children:
    """Starts children and stops them all, last started first, when the block ends."""

    def __init__(self):
        self.children: list[Child] = []

    def start(self, name: str, argv: list[str], log_path: Path, env: dict | None = None) -> Child:
        child = Child(name, argv, log_path, env)
        self.children.append(child)
        return child

    def check_alive(self) -> None:
        for child in self.children:
            if not child.alive():
                raise ChildFailed(f"{child.name} exited with status {child.proc.returncode}: {child.tail()}")

    def stop_all(self) -> None:
        while self.children:
            self.children.pop().stop()

    def __enter__(self) -> Children:
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


def terminate_on_sigterm() -> None:
    """Make SIGTERM and SIGHUP raise SystemExit in the main thread, so cleanup code runs."""

    def handler(signum, _frame):
        raise SystemExit(128 + signum)

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, handler)
