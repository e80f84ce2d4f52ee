"""Start the real sim and autopilot processes on free loopback ports for a test, and stop them.

The autopilot listens (``udpin`` on port 0) for the GCS link and prints the port it got on its ready
line; a client then connects with ``udpout`` and its heartbeats make the vehicle answer it.
"""

from __future__ import annotations

import re
from contextlib import contextmanager
from pathlib import Path

from gcs.processes import Children, cropwing_argv


@contextmanager
def sitl(
    tmp: Path,
    *extra_autopilot: str,
    sim_args: tuple[str, ...] = ("--disturbance", "paper", "--spread", "0.1"),
):
    """Yields (gcs_port, api_port, children). Both links are udpin on the autopilot's side."""
    with Children() as children:
        sim = children.start(
            "sim",
            cropwing_argv("sim", "--listen", "tcp:127.0.0.1:0", "--speed", "max", *sim_args),
            tmp / "sim.log",
        )
        port = int(sim.wait_for_line(r"listening on tcp:[\d.]+:(\d+)", 60).group(1))
        ap = children.start(
            "autopilot",
            cropwing_argv(
                "autopilot",
                "--sim",
                f"tcp:127.0.0.1:{port}",
                "--gcs",
                "udpin:127.0.0.1:0",
                "--api",
                "udpin:127.0.0.1:0",
                "--state-dir",
                str(tmp / "state"),
                *extra_autopilot,
            ),
            tmp / "autopilot.log",
        )
        ready = ap.wait_for_line(r"ready .*links=(\S+)", 60).group(1)
        ports = [int(m) for m in re.findall(r"udpin:[\d.]+:(\d+)", ready)]
        assert len(ports) == 2, ready
        yield ports[0], ports[1], children
