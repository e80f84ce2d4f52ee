"""Bad input on the command line is refused with exit 2 and one line naming it, before any wait for a
vehicle (each command here would wait 900 s for one), and never with a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest

NAN_WAYPOINTS = (
    "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45.0\t8.0\t130\t1\n1\t0\t3\t16\t0\t0\t0\t0\tnan\t8.0\t100\t1\n"
)


def _cropwing(*args, cwd):
    """Run cropwing; a command that waited for a vehicle (--timeout 900) would hit this 120 s limit."""
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True, timeout=120, cwd=cwd
    )


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("params", "set", "WP_RADIUS", "abc", "--timeout", "900"), "'abc'"),
        (("params", "set", "WP_RADIUS", "inf", "--timeout", "900"), "'inf'"),
        (("mode", "NOSUCHMODE", "--timeout", "900"), "'NOSUCHMODE'"),
        (("upload", "nan.waypoints", "--timeout", "900"), "latitude 'nan'"),
        (("fly", "nan.waypoints"), "latitude 'nan'"),
        (("plan", "nan.waypoints"), "nan.waypoints"),
        (("plan", "--wind", "nan"), "--wind nan"),
        (("plan", "--scenario", "binary.toml"), "binary.toml"),
        (("upload", "--signing-key", "binary.key", "--timeout", "900"), "binary.key"),
    ],
)
def test_bad_input_exits_2_at_once_naming_it(tmp_path, args, names):
    (tmp_path / "nan.waypoints").write_text(NAN_WAYPOINTS)
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00\x81 not toml")
    (tmp_path / "binary.key").write_bytes(b"\xff\xfe\x00\x81")
    run = _cropwing(*args, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and names in lines[0], run.stderr
