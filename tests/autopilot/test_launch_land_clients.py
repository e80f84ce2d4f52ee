"""Take-off and landing with the real MAVSDK-Python client on real `cropwing sim --start ground` +
`cropwing autopilot` processes: ``action.arm`` + ``action.takeoff`` launches from the ground and
climbs out, ``action.land`` lands straight ahead (no DO_LAND_START in the mission), the landed state
MAVSDK reads goes ON_GROUND -> TAKEOFF -> IN_AIR -> LANDING -> ON_GROUND and the vehicle disarms;
`cropwing takeoff` and `cropwing land` do the same from the command line."""

from __future__ import annotations

import asyncio
import json
import subprocess

from mavwire.dialect import mav
from tests.autopilot.ap_helpers import CROPWING, free_port, gcs_connection, wait_msg

TAKEOFF_ALT_M = 30.0


async def _arm_takeoff_land(url: str) -> tuple[list[str], float, float]:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        action, telemetry = ActionAsync(system), TelemetryAsync(system)
        states: list[str] = []

        async def record_landed_state():
            async for state in telemetry.subscribe_landed_state():
                name = state.name
                if not states or states[-1] != name:
                    states.append(name)

        recorder = asyncio.ensure_future(record_landed_state())

        async def healthy():
            async for health in telemetry.subscribe_health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    return

        await asyncio.wait_for(healthy(), 30)
        start_alt = (await anext(aiter(telemetry.subscribe_position()))).relative_altitude_m
        await action.set_takeoff_altitude(TAKEOFF_ALT_M)
        await action.arm()
        await action.takeoff()

        async def climbed():
            async for position in telemetry.subscribe_position():
                if position.relative_altitude_m > TAKEOFF_ALT_M - 5.0:
                    return position.relative_altitude_m

        top = await asyncio.wait_for(climbed(), 120)

        async def in_air():  # the take-off complete: LOITER at its altitude
            while not states or states[-1] != "IN_AIR":
                await asyncio.sleep(0.1)

        await asyncio.wait_for(in_air(), 60)
        await action.land()

        async def disarmed():
            async for armed in telemetry.subscribe_armed():
                if not armed:
                    return

        await asyncio.wait_for(disarmed(), 180)
        await asyncio.sleep(1.0)  # the last landed state after the disarm
        recorder.cancel()
        return states, start_alt, top


def test_mavsdk_arm_takeoff_then_land_from_the_ground(sim, autopilot):
    _, sim_port = sim("--start", "ground", "--seed", "1")
    api_port = free_port()
    autopilot(sim=f"tcp:127.0.0.1:{sim_port}", api=f"udpout:127.0.0.1:{api_port}")
    states, start_alt, top = asyncio.run(_arm_takeoff_land(f"udpin://0.0.0.0:{api_port}"))
    assert abs(start_alt) < 0.5 and top > TAKEOFF_ALT_M - 5.0
    assert states[0] == "ON_GROUND" and states[-1] == "ON_GROUND"
    assert [s for s in states if s != "ON_GROUND"] == ["TAKING_OFF", "IN_AIR", "LANDING"]


def _cropwing(subcommand: str, port: int, *extra: str) -> subprocess.CompletedProcess:
    argv = [*CROPWING, subcommand, "--connect", f"udpin:127.0.0.1:{port}", "--json", *extra]
    return subprocess.run(argv, capture_output=True, text=True, timeout=120)


def test_cropwing_takeoff_and_land_commands_from_the_ground(sim, autopilot):
    _, sim_port = sim("--start", "ground", "--seed", "2")
    cli_port = free_port()  # a second ground station: the `cropwing` commands
    link = ("--link", f"udpout:127.0.0.1:{cli_port}", "--set", "FS_GCS_ENABL=0")
    _, gcs_port = autopilot(*link, sim=f"tcp:127.0.0.1:{sim_port}")
    conn = gcs_connection(gcs_port)
    landed = lambda state: lambda m: m.landed_state == state  # noqa: E731
    assert wait_msg(conn, "EXTENDED_SYS_STATE", 10, landed(mav.MAV_LANDED_STATE_ON_GROUND))
    denied = _cropwing("land", cli_port)  # nothing to land: on the ground
    assert denied.returncode == 1 and "DENIED" in denied.stderr.upper()
    bad = _cropwing("takeoff", cli_port, "--alt", "-5")
    assert bad.returncode == 2 and "--alt" in bad.stderr
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "HEARTBEAT", 10, lambda m: m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
    done = _cropwing("takeoff", cli_port, "--alt", "25")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"takeoff": True, "alt_m": 25.0}
    assert wait_msg(conn, "EXTENDED_SYS_STATE", 30, landed(mav.MAV_LANDED_STATE_TAKEOFF))
    assert wait_msg(conn, "EXTENDED_SYS_STATE", 120, landed(mav.MAV_LANDED_STATE_IN_AIR))
    high = wait_msg(conn, "GLOBAL_POSITION_INT", 10)
    assert high.relative_alt > 20_000
    done = _cropwing("land", cli_port)
    assert done.returncode == 0, done.stderr
    assert wait_msg(conn, "EXTENDED_SYS_STATE", 30, landed(mav.MAV_LANDED_STATE_LANDING))
    assert wait_msg(conn, "EXTENDED_SYS_STATE", 180, landed(mav.MAV_LANDED_STATE_ON_GROUND))
    assert wait_msg(conn, "HEARTBEAT", 30, lambda m: not m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
    crash = wait_msg(conn, "STATUSTEXT", 2, lambda m: m.text.startswith("CRASH"))
    assert crash is None
