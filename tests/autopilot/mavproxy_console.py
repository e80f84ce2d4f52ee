"""MAVProxy as a user runs it, driven through its console: one class the MAVProxy tests share."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path


class MavProxy:
    """MAVProxy on ``udpin`` ``port``, its console read by a thread (a quiet console never blocks)."""

    def __init__(self, port: int, cwd: Path) -> None:
        mavproxy = Path(sys.executable).with_name("mavproxy.py")
        self.proc = subprocess.Popen(
            [sys.executable, str(mavproxy), f"--master=udpin:127.0.0.1:{port}", "--cmd", "set moddebug 0"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            cwd=cwd,
        )
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)

    @property
    def text(self) -> str:
        return "".join(self.lines)

    def say(self, line: str) -> None:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def wait_for(self, needle: str, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if needle in self.text:
                return True
            time.sleep(0.1)
        return False

    def stop(self) -> None:
        self.proc.kill()  # it keeps nothing worth a clean exit, and may sit on SIGTERM for seconds
        self.proc.wait()
