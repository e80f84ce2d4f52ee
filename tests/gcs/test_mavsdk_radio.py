"""MAVSDK-Python's MissionRaw against the real autopilot through the lossy radio (:mod:`gcs.radio`):
the default survey (over a hundred items) uploaded and downloaded intact at 15 % loss each way,
5 % duplicates and 10-50 ms one-way jitter (seeded), as a MAVSDK user on a radio link runs it
(MAVSDK's transfer timeout raised from its local-link default). MAVSDK asks for one item at a time
and gives up after a few re-sends of one item, so this holds only if the vehicle's re-requests fit
its state machine."""

import asyncio

import pytest

from gcs.mission_source import load
from gcs.radio import RadioProxy, RadioSettings
from tests.gcs.gcs_testutil import plantless_autopilot

mavsdk = pytest.importorskip("mavsdk")

RADIO = RadioSettings(loss=0.15, dup=0.05, jitter_s=(0.01, 0.05))
#: MAVSDK's transfer timeout for this link (s): its 0.5 s default is meant for a local link
MAVSDK_TIMEOUT_S = 1.0


@pytest.fixture(scope="module")
def api_port(tmp_path_factory):
    """A real `cropwing autopilot` without a plant, its API link (MAVSDK's side) on a free port."""
    with plantless_autopilot(tmp_path_factory.mktemp("mavsdk_radio"), "api") as port:
        yield port


async def _upload_and_download(port: int, items: list):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    from gcs.mavsdk_upload import raw_items, set_transfer_timeout

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        set_transfer_timeout(sdk, MAVSDK_TIMEOUT_S)
        await sdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=30.0)
        assert system is not None, "MAVSDK found no autopilot through the radio"
        mission = MissionRawAsync(system)
        await asyncio.wait_for(mission.upload_mission(raw_items(items)), 120)
        return await asyncio.wait_for(mission.download_mission(), 120)


@pytest.mark.parametrize("seed", [2, 7])
def test_mavsdk_mission_raw_upload_and_download_through_a_bad_radio(api_port, seed):
    items = load(None, None).items
    assert len(items) > 100  # the default survey (107 items, more with take-off and landing)
    with RadioProxy(("127.0.0.1", 0), ("127.0.0.1", api_port), RADIO, seed) as radio:
        back = asyncio.run(_upload_and_download(radio.address[1], items))
        up, down = radio.model.counters["up"], radio.model.counters["down"]
    fields = ("frame", "command", "autocontinue", "x", "y")
    assert [m.seq for m in back] == list(range(len(items)))
    assert [tuple(int(getattr(m, f)) for f in fields) for m in back] == [
        tuple(int(getattr(i, f)) for f in fields) for i in items
    ]
    assert [m.z for m in back] == pytest.approx([float(i.z) for i in items], rel=1e-6)
    assert up.dropped > 20 and down.dropped > 20, "the radio really lost packets both ways"
    assert up.duplicated + down.duplicated > 0, "and duplicated some"
