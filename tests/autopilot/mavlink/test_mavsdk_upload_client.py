"""The model of MAVSDK's mission upload client (``MavsdkUpload`` in test_mission_mavsdk_model.py)
against the real client: MAVSDK-Python's MissionRaw (its bundled library) uploads to a scripted
vehicle over a real UDP socket on a clean link; the vehicle answers each MISSION_COUNT with a fixed
list of MISSION_REQUEST_INTs, and the items MAVSDK sends back, and how the upload ends, must be what
the model predicts for the same list.

The scripts pin the rules the vehicle's schedule relies on: a request below MAVSDK's position moves
it back by any distance and counts one re-send, one above it is ignored, one at it resets the count;
after a reset four re-sends are answered and the fifth fails the upload; an ACCEPTED while its
position is not past the last item is an error to it.
"""

from __future__ import annotations

import asyncio
import socket
import threading
import time

import pytest

from mavwire.dialect import mav
from tests.autopilot.mavlink.test_mission_mavsdk_model import MavsdkUpload
from tests.autopilot.mission_items import wp

mavsdk = pytest.importorskip("mavsdk")

ITEMS = 10
#: seconds between two scripted requests: far more than a local round trip, so MAVSDK handles each
#: before the next arrives
STEP_S = 0.15
ACK = "ack"
SCRIPTS = {
    # moved back from 5 to 1 (four below), then to 3 and 1 again; above its position ignored; the
    # ACCEPTED finds it at 2 of 10
    "back by any distance, above ignored": [0, 1, 2, 3, 4, 1, 2, 0, 5, 6, 7, ACK],
    # after the request at its position (2), four re-sends of 0; the fifth request below fails it
    "four re-sends after a reset": [0, 1, 2, 0, 0, 0, 0, 0, 0],
    # 0 then 1 alternating: each 1 is at its position and resets the count, so every request is
    # answered; then four re-sends of 0, a walk to the end and ACCEPTED
    "a request at its position resets": [0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0, *range(1, ITEMS), ACK],
}


class ScriptedVehicle:
    """A vehicle on a UDP socket: heartbeats once a second, the n-th MISSION_COUNT answered with the
    n-th script, every MISSION_ITEM_INT it receives recorded by seq."""

    def __init__(self, scripts: list[list]):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self._scripts = list(scripts)
        self._encoder = mav.MAVLink(None, srcSystem=1, srcComponent=1)
        self._decoder = mav.MAVLink(None)
        self._peer = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.items: list[list[int]] = []  # per upload, the items received in order

    def _send(self, msg) -> None:
        with self._lock:
            if self._peer is not None:
                self.sock.sendto(msg.pack(self._encoder), self._peer)
                self._encoder.seq = (self._encoder.seq + 1) % 256

    def _play(self, script: list) -> None:
        for step in script:
            time.sleep(STEP_S)
            if step == ACK:
                self._send(mav.MAVLink_mission_ack_message(245, 190, mav.MAV_MISSION_ACCEPTED, 0))
            else:
                self._send(mav.MAVLink_mission_request_int_message(245, 190, step, 0))

    def _receive(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self.sock.recvfrom(4096)
            except TimeoutError:
                continue
            except OSError:  # closed at the end of the test
                return
            self._peer = addr
            for msg in self._decoder.parse_buffer(data) or []:
                if msg.get_type() == "MISSION_COUNT" and self._scripts:
                    self.items.append([])
                    threading.Thread(target=self._play, args=(self._scripts.pop(0),), daemon=True).start()
                elif msg.get_type() == "MISSION_ITEM_INT" and self.items:
                    self.items[-1].append(msg.seq)

    def _heartbeats(self) -> None:
        while not self._stop.is_set():
            self._send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_FIXED_WING, 12, 0x81, 0, 4, 3))
            self._stop.wait(1.0)

    def __enter__(self) -> ScriptedVehicle:
        for target in (self._receive, self._heartbeats):
            threading.Thread(target=target, daemon=True).start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        time.sleep(0.1)
        self.sock.close()


async def _uploads(port: int, count: int) -> list[str]:
    """``count`` MissionRaw uploads of ITEMS items; each one's result: "success" or MAVSDK's error."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    from gcs.mavsdk_upload import raw_items, set_transfer_timeout

    results = []
    items = raw_items([wp(seq, 100.0 * (seq + 1), 0.0) for seq in range(ITEMS)])
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        set_transfer_timeout(sdk, 3.0)  # as benchmarks/radio_transfer.py sets it
        await sdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=20.0)
        assert system is not None, "MAVSDK found no autopilot"
        mission = MissionRawAsync(system)
        for _ in range(count):
            try:
                await asyncio.wait_for(mission.upload_mission(items), 30.0)
                results.append("success")
            except Exception as exc:  # noqa: BLE001 - the error is what the test compares
                results.append(str(exc))
            await asyncio.sleep(0.5)
    return results


def _model(script: list) -> tuple[list[int], str]:
    """The items the model sends for ``script`` and how its upload ends, in MAVSDK's words."""
    client = MavsdkUpload([wp(seq, 100.0 * (seq + 1), 0.0) for seq in range(ITEMS)], timeout_s=3.0)
    client.start(0.0)
    sent = []
    for n, step in enumerate(script):
        now = (n + 1) * STEP_S
        if step == ACK:
            client.on_ack(mav.MAV_MISSION_ACCEPTED)
        else:
            sent += [m.seq for m in client.on_request(step, now)]
    ends = {"ok": "success", "retries exceeded": "TIMEOUT"}
    return sent, ends.get(client.result, "PROTOCOL_ERROR" if str(client.result).startswith("ack") else "?")


def test_the_model_answers_scripted_requests_as_the_real_mavsdk_client_does():
    scripts = list(SCRIPTS.values())
    with ScriptedVehicle(scripts) as vehicle:
        results = asyncio.run(_uploads(vehicle.port, len(scripts)))
        items = vehicle.items
    assert len(items) == len(scripts), f"MAVSDK started {len(items)} uploads, not {len(scripts)}"
    for name, script, sent, result in zip(SCRIPTS, scripts, items, results, strict=True):
        expected_sent, expected_result = _model(script)
        assert sent == expected_sent, f"{name}: MAVSDK sent {sent}, the model {expected_sent}"
        assert expected_result in result, f"{name}: MAVSDK ended {result!r}, the model {expected_result}"
