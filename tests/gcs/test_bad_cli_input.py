"""Bad input on the command line is refused with exit 2 and one line naming it, before any wait for a
vehicle (each command here would wait 900 s for one), and never with a traceback."""

from __future__ import annotations

import pytest

from tests.gcs.gcs_testutil import run_cli

NAN_WAYPOINTS = (
    "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45.0\t8.0\t130\t1\n1\t0\t3\t16\t0\t0\t0\t0\tnan\t8.0\t100\t1\n"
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
    run = run_cli(*args, cwd=tmp_path)  # one that waited for a vehicle (--timeout 900) would time out
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and names in lines[0], run.stderr


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ("fence", "upload", "nowhere.fence"),
            "cropwing fence: cannot read 'nowhere.fence': "
            "[Errno 2] No such file or directory: 'nowhere.fence'",
        ),
        (
            ("fence", "upload", "bad.fence"),
            "cropwing fence: bad.fence: line 1: expected LAT LON, got 'garbage'",
        ),
        (
            ("fence", "upload", "bad.fence", "--rally"),
            "cropwing fence: bad.fence: line 1: expected RALLY LAT LON ALT BREAK_ALT LAND_DIR FLAGS",
        ),
        (
            ("fence", "upload", "binary.fence"),
            "cropwing fence: binary.fence: not a text file (not UTF-8)",
        ),
        (
            ("fence", "upload", "one.rally", "--rally", "--enable"),
            "cropwing fence: --enable is for a fence, not rally points",
        ),
    ],
)
def test_fence_file_refused_in_one_exact_line_before_the_link_is_looked_at(tmp_path, args, line):
    (tmp_path / "bad.fence").write_text("garbage\n")
    (tmp_path / "one.rally").write_text("RALLY 45.0 8.0 100 90 0 0\n")
    (tmp_path / "binary.fence").write_bytes(b"\xff\xfe\x00garbage")
    # an unusable --connect and --timeout: the file is what is named, so it is checked first
    run = run_cli(*args, "--connect", "carrier:1:2", "--timeout", "-1", cwd=tmp_path)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.splitlines() == [line]
