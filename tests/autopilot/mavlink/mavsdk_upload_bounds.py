"""How far is the vehicle's MAVSDK upload at high loss from what better knowledge would give? An
estimate of the ceiling (not a proof: the informed vehicle's choice of request is a heuristic), in the
model of ``test_mission_mavsdk_model.py`` (MAVSDK's UploadWorkItem; checked against the real client
by ``test_mavsdk_upload_client.py``) through the seeded radio of :mod:`gcs.radio`, simulated time.

An *informed* vehicle keeps the items that reach it and is also told MAVSDK's exact state (its
position and its count of re-sends) ``delay`` seconds late, something no real vehicle is told: a
real one sees only the items that reach it and their MAVLink packet numbers, whose gaps mix lost
items with lost heartbeats, so what it learns of MAVSDK's state comes about one exchange late at
best (at 50 % loss each way a quarter of the requests bring an item back) and only in part. Each
``pace`` seconds the informed vehicle sends one request, scored against every way the requests it
sent since that state may have fared (arrived or lost, in order): the lowest item it lacks or one of
MAVSDK's possible positions (a re-send of the lacking item where that is safe, else a request at
MAVSDK's position, which resets its count); the last item once it holds every item, and MISSION_ACK
ACCEPTED once MAVSDK surely stands past it.

Run: ``.venv/bin/python -m tests.autopilot.mavlink.mavsdk_upload_bounds --loss 50 --seeds 100``;
it prints successes and the median upload time per delay, and the same for the vehicle's own
protocol (:class:`autopilot.mavlink.mission.MissionProtocol`).
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import statistics
import sys

from gcs.radio import DOWN, UP, RadioModel, RadioSettings
from mavwire.dialect import mav
from tests.autopilot.mavlink.test_mission_mavsdk_model import RETRIES, MavsdkUpload, _mission, upload

#: the radio's longest one-way delay (s): a request older than this has arrived or is lost
MAX_ONE_WAY_S = 0.3
#: the penalty of a re-send that leaves MAVSDK's count at 0..5
RESEND_PENALTY = (0.0, 0.0, 0.0, 0.0, 1.0, 3.0)


def _answer(position: int, resends: int, seq: int) -> tuple[int, int] | None:
    """MAVSDK's (position, re-sends) after a request for ``seq``; None: the upload failed."""
    if seq > position:
        return position, resends
    if seq == position:
        return seq + 1, 1
    if resends >= RETRIES:
        return None
    return seq + 1, resends + 1


class InformedVehicle:
    """A vehicle told MAVSDK's state ``delay`` s late (see the module docstring); one request per
    ``pace`` s. ``loss`` is the radio's loss each way (it weighs the outcomes)."""

    def __init__(self, client: MavsdkUpload, count: int, loss: float, delay: float, pace: float = 0.3):
        self.client, self.count, self.loss, self.delay, self.pace = client, count, loss, delay, pace
        self.received: set[int] = set()
        self.history: list[tuple[float, int, int]] = []  # (time, position, re-sends) as MAVSDK had them
        self.sent: list[tuple[float, int]] = []  # (time, seq) of our requests
        self.next_send = 0.0

    def on_item(self, seq: int) -> None:
        self.received.add(seq)

    def _outcomes(self, now: float) -> dict[tuple[int, int], float]:
        """MAVSDK's possible (position, re-sends) now, weighted; the failed outcomes left out."""
        known = [h for h in self.history if h[0] <= now - self.delay]
        position, resends = known[-1][1:] if known else (0, 1)
        unknown = [seq for t, seq in self.sent if t > now - self.delay - MAX_ONE_WAY_S]
        outcomes: dict[tuple[int, int], float] = {}
        for arrived in itertools.product((False, True), repeat=len(unknown)):
            state: tuple[int, int] | None = (position, resends)
            weight = 1.0
            for seq, got in zip(unknown, arrived, strict=True):
                weight *= (1.0 - self.loss) if got else self.loss
                if got and state is not None:
                    state = _answer(*state, seq)
            if state is not None:
                outcomes[state] = outcomes.get(state, 0.0) + weight
        return outcomes

    @staticmethod
    def _score(seq: int, lacking: int, outcomes: dict[tuple[int, int], float]) -> float:
        """The worth of a request for ``seq`` over the outcomes: a failed upload weighs -100; a
        request at MAVSDK's position is worth more the higher the count it resets, and more still
        if it brings the lacking item or walks MAVSDK towards it; a re-send of the lacking item is
        worth 1, less a penalty once MAVSDK's count nears its limit; any other re-send costs."""
        worth = 0.0
        for (position, resends), weight in outcomes.items():
            if seq > position:
                value = -0.05  # ignored: no progress, and MAVSDK's timer runs on
            elif seq == position:
                value = 0.5 * (resends - 1) + (0.3 if position <= lacking else 0.0) + (seq == lacking)
            elif resends >= RETRIES:
                value = -100.0
            else:
                value = (1.0 if seq == lacking else -0.2) - RESEND_PENALTY[resends + 1]
            worth += weight * value
        return worth

    def poll(self, now: float) -> list[tuple[str, int]]:
        """("request", seq) or ("ack", 0) to send now, if any."""
        self.history.append((now, self.client.next, self.client.retries))
        if now < self.next_send:
            return []
        self.next_send = now + self.pace
        outcomes = self._outcomes(now)
        total = sum(outcomes.values()) or 1.0
        lacking = next(seq for seq in range(self.count + 1) if seq not in self.received)
        if lacking == self.count:
            done = sum(w for (position, _), w in outcomes.items() if position == self.count)
            if done / total > 0.99:
                return [("ack", 0)]
            seq = self.count - 1  # any request for the last item that arrives leaves it past the end
        else:
            candidates = {lacking} | {position for position, _ in outcomes if position < self.count}
            seq = max(sorted(candidates), key=lambda c: self._score(c, lacking, outcomes))
        self.sent = [*self.sent[-30:], (now, seq)]
        return [("request", seq)]


def informed_upload(count: int, settings: RadioSettings, seed: int, delay: float, limit_s: float = 300.0):
    """One upload of ``count`` items by the model client to an :class:`InformedVehicle`; returns
    (client result, simulated seconds)."""
    client = MavsdkUpload(_mission(count), timeout_s=3.0)
    vehicle = InformedVehicle(client, count, settings.loss, delay)
    radio = RadioModel(settings, seed)
    flight: list = []
    order = itertools.count()

    def send(direction, what, now):
        for thing in what:
            for delay_s in radio.delays(direction):
                heapq.heappush(flight, (now + delay_s, next(order), direction, thing))

    now, next_heartbeat, started = 0.0, 1.0, False
    send(UP, [("count", m) for m in client.start(now)], now)
    while client.result is None and now < limit_s:
        now = round(now + 0.005, 6)
        while flight and flight[0][0] <= now:
            _, _, direction, (kind, value) = heapq.heappop(flight)
            if direction == UP and kind == "count":
                started = True
            elif direction == UP:
                vehicle.on_item(value.seq)
            elif kind == "request":
                send(UP, [("item", m) for m in client.on_request(value, now)], now)
            else:
                client.on_ack(mav.MAV_MISSION_ACCEPTED)
        send(UP, [("count", m) for m in client.on_timer(now) if m.get_type() == "MISSION_COUNT"], now)
        if now >= next_heartbeat:
            next_heartbeat += 1.0
            client.heartbeat()
        if started:
            send(DOWN, vehicle.poll(now), now)
    return client.result, now


def _row(name: str, runs: list[tuple[str | None, float]]) -> str:
    times = [t for result, t in runs if result == "ok"]
    median = f"{statistics.median(times):6.0f} s" if times else "     -  "
    return f"{name:<34} {len(times):>4}/{len(runs):<4} median {median}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--loss", type=float, default=50.0, help="loss each way, percent (50)")
    p.add_argument("--items", type=int, default=107, help="mission items (107)")
    p.add_argument("--seeds", type=int, default=100, help="uploads per row (100)")
    p.add_argument(
        "--delays", default="0,0.5,1", help="how late the informed vehicle learns MAVSDK's state (s)"
    )
    args = p.parse_args(argv)
    settings = RadioSettings(args.loss / 100.0, 0.05, (0.05, 0.3))
    print(f"{args.items} items, loss {args.loss:g} % each way, 5 % duplicates, 50-300 ms, MAVSDK timeout 3 s")
    for delay in (float(d) for d in args.delays.split(",")):
        runs = [informed_upload(args.items, settings, seed, delay) for seed in range(args.seeds)]
        print(_row(f"informed vehicle, {delay:g} s late", runs), flush=True)
    items = _mission(args.items)
    runs = []
    for seed in range(args.seeds):
        client, _, seconds = upload(items, settings, seed)
        runs.append((client.result, seconds))
    print(_row("autopilot.mavlink.mission", runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
