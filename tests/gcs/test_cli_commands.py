"""`cropwing upload/download/arm/mode/params` as a user runs them, against the real autopilot."""

import json

import pytest

from gcs.mission_source import load
from gcs.planning.formats import read_mission
from mavwire.mission import MissionItem
from tests.gcs.gcs_testutil import run_cli
from tests.gcs.sitl import sitl


@pytest.fixture(scope="module")
def link(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sitl-cli")
    with sitl(tmp) as (gcs_port, _api, _children):
        yield f"udpout:127.0.0.1:{gcs_port}", tmp


def test_upload_then_download_both_formats(link):
    url, tmp = link
    up = run_cli("upload", "--connect", url, "--json")
    assert up.returncode == 0, up.stderr
    assert json.loads(up.stdout)["uploaded"] == len(load(None, None).items)
    for name in ("back.plan", "back.waypoints"):
        out = tmp / name
        down = run_cli("download", str(out), "--connect", url, "--json")
        assert down.returncode == 0, down.stderr
        items = read_mission(out).items
        planned = load(None, None).items
        assert len(items) == len(planned)
        assert all(
            isinstance(i, MissionItem) and i.x == p.x and i.y == p.y and i.command == p.command
            for i, p in zip(items, planned, strict=True)
        )


def test_params_and_mode_and_arm(link):
    url, _ = link
    listed = run_cli("params", "list", "--connect", url, "--json")
    assert listed.returncode == 0, listed.stderr
    assert "CTRL_TYPE" in json.loads(listed.stdout)
    setp = run_cli("params", "set", "FS_GCS_TIMEOUT", "7.5", "--connect", url, "--json")
    assert setp.returncode == 0 and json.loads(setp.stdout) == {"FS_GCS_TIMEOUT": 7.5}
    got = run_cli("params", "get", "FS_GCS_TIMEOUT", "--connect", url)
    assert got.returncode == 0 and got.stdout.split() == ["FS_GCS_TIMEOUT", "7.5"]
    refused = run_cli("params", "set", "FS_GCS_TIMEOUT", "1e9", "--connect", url)
    assert refused.returncode == 1 and "FS_GCS_TIMEOUT" in refused.stderr
    assert run_cli("mode", "LOITER", "--connect", url).returncode == 0
    bad = run_cli("mode", "HOVER", "--connect", url)
    assert bad.returncode == 2 and "'HOVER'" in bad.stderr
    assert run_cli("arm", "--connect", url).returncode == 0
    in_flight = run_cli("arm", "--disarm", "--connect", url)  # airborne: refused unless forced
    assert in_flight.returncode == 1, in_flight.stderr
    assert run_cli("arm", "--disarm", "--force", "--connect", url).returncode == 0


@pytest.mark.parametrize(
    "argv, needle",
    [
        (("upload", "--connect", "carrier:1:2"), "carrier"),
        (("upload", "nowhere.plan"), "nowhere.plan"),
        (("download", "out.kml"), "out.kml"),
        (("params", "set", "X", "abc", "--connect", "udpin:127.0.0.1:0", "--timeout", "0.5"), "'abc'"),
        (("params", "get", "X", "--connect", "udpin:127.0.0.1:0", "--timeout", "0.5"), "heartbeat"),
    ],
)
def test_bad_input_exit_codes(argv, needle):
    run = run_cli(*argv, timeout=60)
    assert run.returncode in (1, 2) and needle in run.stderr
    assert run.returncode == (1 if needle == "heartbeat" else 2)


@pytest.mark.slow
@pytest.mark.parametrize("via", ["pymavlink", "mavsdk"])
def test_upload_start_and_fly_the_default_survey(tmp_path, via):
    with sitl(tmp_path) as (gcs_port, api_port, _children):
        url = f"udpout:127.0.0.1:{gcs_port}" if via == "pymavlink" else f"udpout://127.0.0.1:{api_port}"
        run = run_cli(
            "upload",
            "--via",
            via,
            "--connect",
            url,
            "--start",
            "--wait",
            "--json",
            "--mission-timeout",
            "240",
            timeout=300,
        )
        assert run.returncode == 0, run.stderr[-2000:]
        result = json.loads(run.stdout)
        assert result == {
            "uploaded": len(load(None, None).items),
            "started": True,
            "finished": True,
            "via": via,
        }
        # the vehicle holds the survey after its home line (ArduPilot's seq 0), whichever client uploaded
        out = tmp_path / "stored.waypoints"
        down = run_cli("download", "--connect", f"udpout:127.0.0.1:{gcs_port}", str(out), timeout=120)
        assert down.returncode == 0, down.stderr[-2000:]

        def key(items):
            return [(i.command, i.x, i.y) for i in items]

        assert key(read_mission(out).items) == key(load(None, None).items)


def test_monitor_shows_position_mode_and_mission(link):
    url, _ = link
    run = run_cli("monitor", "--connect", url, "--duration", "2", "--json")
    assert run.returncode == 0, run.stderr
    snap = json.loads(run.stdout)
    assert {"mode", "armed", "lat_deg", "alt_m", "airspeed_mps", "mission_item", "xtrack_m"} <= set(snap)
    assert abs(snap["lat_deg"] - 45.372) < 0.05
