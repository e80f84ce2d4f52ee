"""The pymavlink scripting client against the real autopilot process (and the real sim)."""

import asyncio
import math
import time

import pytest

from gcs.client import CommandRejected, UnknownMode, connect
from gcs.mission_source import load
from tests.gcs.sitl import sitl

ITEMS = load(None, None).items


@pytest.fixture(scope="module")
def vehicle(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sitl")
    with sitl(tmp) as (gcs_port, _api, _children):
        v = connect(f"udpout:127.0.0.1:{gcs_port}", tlog=str(tmp / "client.tlog"), timeout=30)
        v.wait_ready(60)
        yield v
        v.close()


def _same(a, b) -> bool:
    for name in ("frame", "command", "autocontinue", "param1", "param2", "param3", "param4", "x", "y", "z"):
        x, y = float(getattr(a, name)), float(getattr(b, name))
        if not (x == y or (math.isnan(x) and math.isnan(y)) or math.isclose(x, y, rel_tol=1e-6)):
            return False
    return True


def test_ready_state(vehicle):
    assert vehicle.target_system == 1 and vehicle.autopilot == 3
    assert vehicle.home is not None and abs(vehicle.home.latitude * 1e-7 - 45.3722) < 0.01
    assert vehicle.gps_ok()


def test_mission_round_trip_clear_and_set_current(vehicle):
    vehicle.upload_mission(ITEMS)
    back = vehicle.download_mission()
    assert len(back) == len(ITEMS)
    assert all(_same(a, b) for a, b in zip(ITEMS, back, strict=True))
    vehicle.set_current(5)
    assert vehicle.progress.current == 5
    vehicle.clear_mission()
    assert vehicle.download_mission() == []
    vehicle.upload_mission(ITEMS)


def test_params_list_get_set(vehicle):
    values = vehicle.list_params()
    assert "CTRL_TYPE" in values and len(values) > 10
    before = vehicle.get_param("FS_GCS_TIMEOUT")
    assert vehicle.set_param("FS_GCS_TIMEOUT", before + 1.0) == pytest.approx(before + 1.0)
    assert vehicle.get_param("FS_GCS_TIMEOUT") == pytest.approx(before + 1.0)
    vehicle.set_param("FS_GCS_TIMEOUT", before)
    assert isinstance(vehicle.get_param("CTRL_TYPE"), int)


def _wait_mode(vehicle, name, timeout=10.0):
    end = time.monotonic() + timeout
    while vehicle.mode != name and time.monotonic() < end:
        time.sleep(0.05)
    return vehicle.mode


def test_modes_and_rtl(vehicle):
    vehicle.set_mode("LOITER")
    assert _wait_mode(vehicle, "LOITER") == "LOITER"
    with pytest.raises(UnknownMode, match="HOVER"):
        vehicle.set_mode("HOVER")
    vehicle.return_to_launch()
    assert _wait_mode(vehicle, "RTL") == "RTL"
    with pytest.raises(CommandRejected, match="UNSUPPORTED"):
        vehicle.command(31999)


def test_subscriptions_callback_and_async_iterator(vehicle):
    seen = []
    remove = vehicle.subscribe("ATTITUDE", seen.append)
    time.sleep(1.0)
    remove()
    count = len(seen)
    assert count > 0 and all(m.get_type() == "ATTITUDE" for m in seen)
    time.sleep(0.5)
    assert len(seen) == count, "unsubscribed"

    async def first_two():
        out = []
        async for msg in vehicle.messages(["GLOBAL_POSITION_INT", "VFR_HUD"]):
            out.append(msg.get_type())
            if len(out) == 2:
                return out

    kinds = asyncio.run(asyncio.wait_for(first_two(), timeout=10))
    assert set(kinds) <= {"GLOBAL_POSITION_INT", "VFR_HUD"}
