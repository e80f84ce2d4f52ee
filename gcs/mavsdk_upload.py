"""Upload (and optionally start and follow) a mission through MAVSDK-Python, the `mavsdk` package.

Items go through the MissionRaw plugin as :func:`gcs.planning.formats.for_autopilot` lays them out for
the autopilot MAVSDK found (ArduPilot: home at seq 0, which it never flies); arming uses the Action
plugin; progress comes from MissionRaw's mission_progress, as a MAVSDK user's script would do it.
"""

from __future__ import annotations

import asyncio
import ctypes
import math
from collections.abc import Callable

from gcs.planning.formats import for_autopilot
from mavwire.dialect import mav


def raw_items(items: list):
    from mavsdk.plugins.mission_raw import MissionItem

    return [
        MissionItem(
            seq=i,
            frame=int(it.frame),
            command=int(it.command),
            current=int(i == 0),
            autocontinue=int(it.autocontinue),
            param1=float(it.param1),
            param2=float(it.param2),
            param3=float(it.param3),
            param4=float(it.param4),
            x=int(it.x),
            y=int(it.y),
            z=float(it.z),
            mission_type=0,
        )
        for i, it in enumerate(items)
    ]


def heartbeat_autopilot(kind) -> int:
    """The HEARTBEAT's MAV_AUTOPILOT for MAVSDK's autopilot type ``kind`` (``mavsdk.autopilot.Autopilot``)."""
    from mavsdk.autopilot import Autopilot

    known = {Autopilot.ARDUPILOT: mav.MAV_AUTOPILOT_ARDUPILOTMEGA, Autopilot.PX4: mav.MAV_AUTOPILOT_PX4}
    return known.get(kind, mav.MAV_AUTOPILOT_GENERIC)


def set_transfer_timeout(mavsdk, seconds: float) -> None:
    """Set MAVSDK's timeout for MAVLink transfers (mission, parameters), in seconds, on an asyncio
    ``Mavsdk``. MAVSDK's default (0.5 s) suits a local link; over a radio whose round trip reaches
    0.6 s it times out on answers still in flight, so MAVSDK documents raising it for such links
    (``Mavsdk::set_timeout_s``). The Python binding does not wrap that call, so this calls the C API's
    ``mavsdk_set_timeout_s`` of the loaded library."""
    if not math.isfinite(seconds) or seconds <= 0:
        raise ValueError(f"timeout {seconds!r} must be positive seconds")
    native = mavsdk._mavsdk
    setter = native._lib.mavsdk_set_timeout_s
    setter.argtypes = [ctypes.c_void_p, ctypes.c_double]
    setter.restype = None
    setter(native._handle, float(seconds))


async def _run(
    url: str,
    items: list,
    start: bool,
    wait: bool,
    timeout_s: float,
    on_progress: Callable[[int, int], None] | None,
) -> dict:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout_s=min(timeout_s, 30.0))
        if system is None:
            raise TimeoutError(f"no autopilot on {url} within 30 s")
        telemetry = TelemetryAsync(system)
        mission = MissionRawAsync(system)

        async def healthy():
            async for health in telemetry.subscribe_health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    return

        await asyncio.wait_for(healthy(), timeout=min(timeout_s, 60.0))
        home = await telemetry.home()
        autopilot = heartbeat_autopilot(await system.autopilot_type())
        home_lla = (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
        await mission.upload_mission(raw_items(for_autopilot(items, home_lla, autopilot)))
        result = {"uploaded": len(items), "started": False, "finished": False}
        if not start:
            return result
        await ActionAsync(system).arm()
        await mission.start_mission()
        result["started"] = True
        if not wait:
            return result

        async def follow() -> bool:
            """True once MAVSDK says the mission is finished, by its progress or by its own query."""
            async for progress in mission.subscribe_mission_progress():
                if on_progress:
                    on_progress(progress.current, progress.total)
                # MissionProgress: "current equal to total: the mission is finished"; is_mission_finished
                # also needs the last MISSION_ITEM_REACHED, a single datagram that a starved client can miss
                if progress.total and progress.current >= progress.total:
                    return True
                if await mission.is_mission_finished():
                    return True
            return False

        result["finished"] = await asyncio.wait_for(follow(), timeout=timeout_s)
        return result


def upload(
    url: str,
    items: list,
    start: bool = False,
    wait: bool = False,
    timeout_s: float = 600.0,
    on_progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Upload ``items`` (planner MissionItems or anything with MISSION_ITEM_INT fields) over ``url``
    (a MAVSDK connection URL); with ``start`` arm and start; with ``wait`` follow to the end.
    Returns {"uploaded": n, "started": bool, "finished": bool}."""
    if not math.isfinite(timeout_s) or timeout_s <= 0:
        raise ValueError(f"timeout {timeout_s!r} must be positive seconds")
    return asyncio.run(_run(url, items, start, wait, timeout_s, on_progress))
