"""The scripting client over a lossy link: a UDP relay that drops packets both ways (seeded), as a
poor radio would; mission upload, download and parameters must still succeed through retries."""

import math
import random
import selectors
import socket
import threading

import pytest

from gcs.client import connect
from gcs.mission_source import load
from tests.gcs.sitl import sitl


class LossyRelay:
    """client <-> relay (UDP) <-> vehicle's udpin port, dropping each datagram with ``loss``."""

    def __init__(self, vehicle_port: int, loss: float, seed: int):
        self.rng = random.Random(seed)
        self.loss = loss
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.client = None
        self.dropped = self.passed = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    @property
    def port(self) -> int:
        return self.front.getsockname()[1]

    def _maybe(self, sock, data, addr):
        if self.rng.random() < self.loss:
            self.dropped += 1
        else:
            self.passed += 1
            sock.sendto(data, addr)

    def run(self):
        sel = selectors.DefaultSelector()
        sel.register(self.front, selectors.EVENT_READ, "front")
        sel.register(self.back, selectors.EVENT_READ, "back")
        while not self.stop.is_set():
            for key, _ in sel.select(0.1):
                data, addr = key.fileobj.recvfrom(65536)
                if key.data == "front":
                    self.client = addr
                    self._maybe(self.back, data, self.vehicle)
                elif self.client is not None:
                    self._maybe(self.front, data, self.client)
        sel.close()

    def close(self):
        self.stop.set()
        self.thread.join(2)
        self.front.close()
        self.back.close()


@pytest.mark.parametrize("loss", [0.15])
def test_upload_download_and_params_through_a_lossy_link(tmp_path, loss):
    items = load(None, None).items[:40]
    with sitl(tmp_path) as (gcs_port, _api, _children):
        relay = LossyRelay(gcs_port, loss, seed=3)
        try:
            vehicle = connect(f"udpout:127.0.0.1:{relay.port}", timeout=30)
            try:
                vehicle.wait_ready(60)
                vehicle.upload_mission(items, timeout=0.3, retries=10)
                back = vehicle.download_mission(timeout=0.3, retries=10)
                assert [(m.command, m.x, m.y) for m in back] == [(i.command, i.x, i.y) for i in items]
                assert all(
                    math.isnan(m.param4) == math.isnan(i.param4) for m, i in zip(back, items, strict=True)
                )
                assert vehicle.set_param("FS_GCS_TIMEOUT", 9.0, timeout=0.3, retries=10) == pytest.approx(9.0)
            finally:
                vehicle.close()
            assert relay.dropped > 10, "the link really lost packets"
        finally:
            relay.close()
