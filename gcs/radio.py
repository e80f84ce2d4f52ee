"""A lossy radio between a ground station and a vehicle: a UDP proxy that drops, duplicates and delays.

Pure core: :class:`RadioModel` decides, per datagram and direction, how many copies get through and
after what delay (seeded, one random stream per direction, so a run is reproducible whatever the
interleaving of the two directions); :class:`DelayLine` holds the copies in flight and releases
those that are due. Reordering is what independent per-datagram delays imply, nothing more.

Thin shell: :class:`RadioProxy` listens like a vehicle's ``udpin`` (the ground station sends to it;
the last address it heard from is where the vehicle's traffic goes) and forwards to the vehicle at a
``udpout`` address, from one thread. ``cropwing radio`` runs it from the command line.

Units: loss and duplicate rates are fractions 0..1 in the library, percent on the command line;
delays are seconds in the library, milliseconds on the command line.
"""

from __future__ import annotations

import argparse
import heapq
import random
import selectors
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field

from mavwire.links import BadLink, parse_link

#: the two directions a datagram can travel
UP, DOWN = "up", "down"  # up: ground station -> vehicle; down: vehicle -> ground station


@dataclass(frozen=True)
class RadioSettings:
    """Link impairments, the same each way: ``loss`` and ``dup`` are probabilities per datagram
    (a duplicate is an extra copy with its own delay), ``jitter_s`` the (min, max) one-way delay in
    seconds, drawn uniformly per copy."""

    loss: float = 0.0
    dup: float = 0.0
    jitter_s: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("loss", "dup"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} {value!r} is not a probability in 0..1")
        low, high = self.jitter_s
        if not 0.0 <= low <= high:
            raise ValueError(f"jitter {low!r}-{high!r} s: need 0 <= min <= max")


@dataclass
class LinkCounters:
    """What the radio did to the traffic of one direction (datagrams)."""

    received: int = 0
    dropped: int = 0
    duplicated: int = 0
    delivered: int = 0


class RadioModel:
    """Decides the fate of each datagram (pure; seeded)."""

    def __init__(self, settings: RadioSettings, seed: int = 0):
        self.settings = settings
        # one stream per direction: the fate of the n-th uplink datagram does not depend on how
        # many downlink datagrams came before it
        self._rng = {UP: random.Random(f"{seed}/{UP}"), DOWN: random.Random(f"{seed}/{DOWN}")}
        self.counters = {UP: LinkCounters(), DOWN: LinkCounters()}

    def delays(self, direction: str) -> list[float]:
        """One-way delays (s) of the copies of the next datagram in ``direction``; [] if it is lost."""
        rng, counters, s = self._rng[direction], self.counters[direction], self.settings
        counters.received += 1
        if rng.random() < s.loss:
            counters.dropped += 1
            return []
        copies = 1
        if rng.random() < s.dup:
            copies = 2
            counters.duplicated += 1
        return [rng.uniform(*s.jitter_s) for _ in range(copies)]


@dataclass(order=True)
class _InFlight:
    due: float
    order: int
    direction: str = field(compare=False)
    data: bytes = field(compare=False)


class DelayLine:
    """Datagrams in flight, released in order of their due time (pure: the caller gives the time)."""

    def __init__(self) -> None:
        self._heap: list[_InFlight] = []
        self._order = 0

    def put(self, now: float, delay_s: float, direction: str, data: bytes) -> None:
        self._order += 1
        heapq.heappush(self._heap, _InFlight(now + delay_s, self._order, direction, data))

    def due(self, now: float) -> list[tuple[str, bytes]]:
        """Pop every datagram due at ``now`` or earlier, earliest first."""
        out = []
        while self._heap and self._heap[0].due <= now:
            item = heapq.heappop(self._heap)
            out.append((item.direction, item.data))
        return out

    def next_due(self) -> float | None:
        return self._heap[0].due if self._heap else None

    def __len__(self) -> int:
        return len(self._heap)


class RadioProxy:
    """The UDP shell: ``listen`` (host, port; port 0 picks one) faces the ground station, datagrams
    go on to the vehicle at ``to`` (host, port). Runs in a daemon thread from :meth:`start` until
    :meth:`close`; usable as a context manager."""

    def __init__(self, listen: tuple[str, int], to: tuple[str, int], settings: RadioSettings, seed: int = 0):
        self.model = RadioModel(settings, seed)
        self._line = DelayLine()
        self._front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._front.bind(listen)
        self._back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._back.bind((listen[0], 0))
        self._vehicle = to
        self._ground: tuple[str, int] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="radio-proxy", daemon=True)

    @property
    def address(self) -> tuple[str, int]:
        """Where a ground station sends (the bound listening address)."""
        return self._front.getsockname()

    def start(self) -> RadioProxy:
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        self._front.close()
        self._back.close()

    def __enter__(self) -> RadioProxy:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _run(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self._front, selectors.EVENT_READ, UP)
        sel.register(self._back, selectors.EVENT_READ, DOWN)
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                due = self._line.next_due()
                wait = 0.1 if due is None else min(0.1, max(0.0, due - now))
                for key, _ in sel.select(wait):
                    try:
                        data, addr = key.fileobj.recvfrom(65536)
                    except OSError:
                        continue  # e.g. ICMP port unreachable from a peer not up yet
                    if key.data == UP:
                        self._ground = addr
                    for delay in self.model.delays(key.data):
                        self._line.put(time.monotonic(), delay, key.data, data)
                for direction, data in self._line.due(time.monotonic()):
                    self._deliver(direction, data)
        finally:
            sel.close()

    def _deliver(self, direction: str, data: bytes) -> None:
        if direction == DOWN and self._ground is None:
            return
        try:
            if direction == UP:
                self._back.sendto(data, self._vehicle)
            else:
                self._front.sendto(data, self._ground)
        except OSError:
            return  # the peer went away; a radio does not care
        self.model.counters[direction].delivered += 1


# ---------------------------------------------------------------- command line
def _percent(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= value <= 100.0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a percentage in 0..100")
    return value / 100.0


def _jitter(text: str) -> tuple[float, float]:
    low, sep, high = text.partition("-")
    try:
        lo_ms, hi_ms = float(low), float(high if sep else low)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected MIN-MAX milliseconds, e.g. 50-300") from None
    if not 0.0 <= lo_ms <= hi_ms <= 60_000.0:
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 <= MIN <= MAX <= 60000 ms")
    return lo_ms / 1000.0, hi_ms / 1000.0


def _link(kind: str):
    def parse(text: str) -> tuple[str, int]:
        try:
            link = parse_link(text, (kind,))
        except BadLink as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return link.host, link.port

    return parse


def _duration(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r}: need a positive finite number of seconds")
    return value


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cropwing radio",
        description="A lossy radio: a UDP proxy between a ground station and a vehicle that drops, "
        "duplicates and delays datagrams (seeded). The ground station connects to --listen; "
        "traffic goes on to the vehicle at --to. Runs until Ctrl-C or --duration.",
    )
    p.add_argument("--listen", type=_link("udpin"), required=True, help="udpin:HOST:PORT facing the GCS")
    p.add_argument("--to", type=_link("udpout"), required=True, help="udpout:HOST:PORT of the vehicle")
    p.add_argument("--loss", type=_percent, default=0.0, help="percent of datagrams dropped, each way")
    p.add_argument("--dup", type=_percent, default=0.0, help="percent of datagrams duplicated, each way")
    p.add_argument("--jitter", type=_jitter, default=(0.0, 0.0), help="one-way delay MIN-MAX ms (uniform)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--duration", type=_duration, default=None, help="stop after this many seconds")
    return p


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)  # exits 2 with a one-line reason on bad values
    settings = RadioSettings(args.loss, args.dup, args.jitter)
    try:
        proxy = RadioProxy(args.listen, args.to, settings, args.seed)
    except OSError as exc:
        print(f"cropwing radio: cannot listen on {args.listen[0]}:{args.listen[1]}: {exc}", file=sys.stderr)
        return 2
    host, port = proxy.address
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with proxy:
        print(
            f"cropwing radio: listening on udpin:{host}:{port} -> udpout:{args.to[0]}:{args.to[1]} "
            f"loss={settings.loss:.0%} dup={settings.dup:.0%} "
            f"jitter={settings.jitter_s[0] * 1e3:g}-{settings.jitter_s[1] * 1e3:g}ms seed={args.seed}",
            file=sys.stderr,
            flush=True,
        )
        try:
            stop.wait(args.duration)
        except KeyboardInterrupt:
            pass
    for direction, c in proxy.model.counters.items():
        print(
            f"cropwing radio: {direction}: received={c.received} dropped={c.dropped} "
            f"duplicated={c.duplicated} delivered={c.delivered}",
            file=sys.stderr,
        )
    return 0
