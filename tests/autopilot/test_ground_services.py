"""What ground stations ask of the vehicle at every connect, answered for the real clients: MAVFTP
(MAVProxy's parameter download, MAVSDK's directory listing and download), the onboard logs (MAVSDK
log_files), the wind (MAVSDK telemetry.wind) - on real `cropwing sim` + `cropwing autopilot`
processes."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest
from MAVProxy.modules.lib import param_ftp
from pymavlink.dialects.v20 import ardupilotmega as mav

from tests.autopilot.ap_helpers import free_port, gcs_connection, wait_msg
from tests.autopilot.mavproxy_console import MavProxy

WIND_NED = (3.0, -4.0, 0.0)


def _start(sim, autopilot, tmp_path, api_port: int, gcs_port: int | None = None):
    _, sim_port = sim("--wind", ",".join(f"{w:g}" for w in WIND_NED), "--seed", "1")
    tlog = tmp_path / "flight.tlog"
    autopilot(
        "--tlog",
        str(tlog),
        sim=f"tcp:127.0.0.1:{sim_port}",
        api=f"udpout:127.0.0.1:{api_port}",
        gcs_port=gcs_port,
    )
    return tlog


async def _mavsdk_session(url: str, download_dir: Path):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.ftp import FtpAsync
    from mavsdk.asyncio.plugins.log_files import LogFilesAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        ftp, logs, telemetry = FtpAsync(system), LogFilesAsync(system), TelemetryAsync(system)

        async def first_wind():
            async for wind in telemetry.subscribe_wind():
                return wind

        wind = await asyncio.wait_for(first_wind(), 20)
        root = await asyncio.wait_for(ftp.list_directory("/"), 20)
        params_dir = await asyncio.wait_for(ftp.list_directory("/@PARAM"), 20)
        for use_burst in (False, True):  # ReadFile, then BurstReadFile
            async for _result, _progress in ftp.download(
                "/@PARAM/param.pck", str(download_dir / f"burst{use_burst}"), use_burst
            ):
                pass
        entries = await asyncio.wait_for(logs.get_entries(), 20)
        log_path = download_dir / "log.tlog"
        async for _result, _progress in logs.download_log_file(entries[0], str(log_path)):
            pass
        listed = await asyncio.wait_for(ParamAsync(system).get_all_params(), 30)
        by_list = {p.name: float(p.value) for p in listed.int_params + listed.float_params}
        return wind, root, params_dir, entries, log_path, by_list


def test_mavsdk_ftp_logs_and_wind(sim, autopilot, tmp_path):
    api_port = free_port()
    tlog = _start(sim, autopilot, tmp_path, api_port)
    got = tmp_path / "got"
    for sub in ("burstFalse", "burstTrue"):
        (got / sub).mkdir(parents=True)
    wind, root, params_dir, entries, log_path, by_list = asyncio.run(
        asyncio.wait_for(_mavsdk_session(f"udpin://0.0.0.0:{api_port}", got), 90)
    )
    # the estimator's wind, as WIND_COV (the plant is held until armed: the first tick's estimate)
    assert wind.wind_x_ned_m_s == pytest.approx(WIND_NED[0], abs=0.5)
    assert wind.wind_y_ned_m_s == pytest.approx(WIND_NED[1], abs=0.5)
    assert {e.name for e in root.entries} == {"@PARAM", "logs"}
    assert [e.name for e in params_dir.entries] == ["param.pck"]
    # the downloaded parameter file decodes (with MAVProxy's own decoder) to every parameter and
    # value the PARAM protocol lists
    read, burst = ((got / f"burst{b}" / "param.pck").read_bytes() for b in (False, True))
    assert read == burst
    decoded = param_ftp.ftp_param_decode(read)
    assert decoded is not None
    by_file = {name.decode(): value for name, value, _ in decoded.params}
    assert by_file.keys() == by_list.keys() and len(by_list) > 40
    for name, value in by_list.items():
        assert by_file[name] == pytest.approx(value, rel=1e-6), name
    # the onboard log is the autopilot's tlog; the download is the exact prefix the listing sized
    assert len(entries) == 1 and entries[0].size_bytes > 0
    data = log_path.read_bytes()
    assert len(data) == entries[0].size_bytes
    assert tlog.read_bytes()[: len(data)] == data


def test_mavproxy_loads_parameters_over_ftp_at_connect_and_downloads_the_log(sim, autopilot, tmp_path):
    gcs_port, api_port = free_port(), free_port()
    tlog = _start(sim, autopilot, tmp_path, api_port=api_port, gcs_port=gcs_port)
    api = gcs_connection(api_port)
    api.mav.param_request_list_send(1, 1)
    count = api.recv_match(type="PARAM_VALUE", blocking=True, timeout=10).param_count
    mavproxy = MavProxy(gcs_port, tmp_path)
    try:
        assert mavproxy.wait_for(f"Received {count} parameters (ftp)", 40), mavproxy.text
        assert "fence" not in mavproxy.text.lower(), mavproxy.text  # no fence claimed, none breached
        mavproxy.say("log list")
        assert mavproxy.wait_for("numLogs 1", 15), mavproxy.text
        got = tmp_path / "downloaded.tlog"
        mavproxy.say(f"log download 1 {got}")
        assert mavproxy.wait_for("Finished downloading", 30), mavproxy.text
    finally:
        mavproxy.stop()
    data = got.read_bytes()
    assert data and tlog.read_bytes()[: len(data)] == data


def _command(conn, cmd, *params, texts=None):
    """The COMMAND_ACK result; STATUSTEXTs heard until the ack (sent before it) go to ``texts``."""
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.5)
        if m is None:
            continue
        if m.get_type() == "STATUSTEXT":
            if texts is not None:
                texts.append(m)
        elif m.command == cmd:
            return m.result
    raise AssertionError(f"no COMMAND_ACK for {cmd}")


def test_disarm_in_flight_needs_force_and_flight_information_and_wind(sim, autopilot, tmp_path):
    gcs_port = free_port()
    _start(sim, autopilot, tmp_path, api_port=free_port(), gcs_port=gcs_port)
    conn = gcs_connection(gcs_port)
    assert wait_msg(conn, "HOME_POSITION", 15) is not None
    wind = wait_msg(conn, "WIND", 10)
    # the air moves north 3, east -4 m/s: it comes from 126.9 deg at 5 m/s
    assert wind.direction == pytest.approx(126.87, abs=5) and wind.speed == pytest.approx(5.0, abs=0.5)
    assert _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
    assert _command(conn, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_FLIGHT_INFORMATION) == 0
    info = wait_msg(conn, "FLIGHT_INFORMATION", 5, lambda m: m.arming_time_utc > 0)
    assert info is not None and info.takeoff_time_utc == info.arming_time_utc
    texts = []
    assert _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, texts=texts) == mav.MAV_RESULT_FAILED
    assert any("Disarm refused" in m.text and "21196" in m.text for m in texts), texts
    assert wait_msg(conn, "HEARTBEAT", 3, lambda h: h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED) is not None
    assert _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196) == mav.MAV_RESULT_ACCEPTED
    assert wait_msg(conn, "HEARTBEAT", 3, lambda h: not h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
    assert wait_msg(conn, "FLIGHT_INFORMATION", 5, lambda m: m.arming_time_utc == 0) is not None


def test_prearm_refusal_names_each_failed_check_in_one_chunked_text_and_ftp_is_announced(autopilot):
    _, port = autopilot()  # no plant: no link, no estimate, no home
    conn = gcs_connection(port)
    texts = []
    assert _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, texts=texts) == mav.MAV_RESULT_DENIED
    chunks = []
    for m in texts:
        if m.id != 0 and (not chunks or m.id == chunks[0].id):
            chunks.append(m)
    assert chunks and [m.chunk_seq for m in chunks] == list(range(len(chunks)))
    text = "".join(m.text for m in chunks)
    assert text == "PreArm: plant link not connected, no position estimate, home not set"
    # the FTP server is announced
    assert _command(conn, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == 0
    version = wait_msg(conn, "AUTOPILOT_VERSION", 5)
    assert version is not None and version.capabilities & mav.MAV_PROTOCOL_CAPABILITY_FTP
