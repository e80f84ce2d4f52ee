"""Test helpers: turn locally built messages into ones that look received from a given system; run
a plant-less autopilot to talk to; run a `cropwing` command."""

import re
import subprocess
from contextlib import contextmanager
from pathlib import Path

from gcs.mavlink import mavlink
from gcs.processes import Children, cropwing_argv


def run_cli(*args: str, timeout: float = 120, **kwargs) -> subprocess.CompletedProcess:
    """`cropwing ARGS` run to its end with this interpreter, its stdout and stderr captured as text;
    ``timeout`` (s) fails a command that hangs; ``kwargs`` go to :func:`subprocess.run` (e.g. cwd)."""
    return subprocess.run(cropwing_argv(*args), capture_output=True, text=True, timeout=timeout, **kwargs)


def received(msg, src_system: int = 1, src_component: int = 1):
    """``msg`` packed by system ``src_system`` and parsed back, as the receive thread would see it."""
    sender = mavlink.MAVLink(None, srcSystem=src_system, srcComponent=src_component)
    sender.robust_parsing = True
    buf = msg.pack(sender)
    parser = mavlink.MAVLink(None)
    out = parser.parse_buffer(buf)
    assert out and len(out) == 1
    return out[0]


@contextmanager
def plantless_autopilot(tmp: Path, link: str = "gcs"):
    """A real `cropwing autopilot` without a plant (it answers mission and parameter transfers) with
    state in ``tmp``: its ``link`` ("gcs" or "api") listens on a free loopback port, the other link
    is off. Yields that port."""
    if link not in ("gcs", "api"):
        raise ValueError(f"link {link!r}: expected 'gcs' or 'api'")
    other = "api" if link == "gcs" else "gcs"
    argv = cropwing_argv(
        "autopilot", f"--{link}", "udpin:127.0.0.1:0", f"--{other}", "none", "--state-dir", str(tmp / "s")
    )
    with Children() as children:
        ready = children.start("autopilot", argv, tmp / "autopilot.log").wait_for_line(
            r"ready .*links=(\S+)", 60
        )
        yield int(re.search(r"udpin:[\d.]+:(\d+)", ready.group(1)).group(1))
