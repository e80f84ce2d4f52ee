"""The HIL port serves the plant to one client chosen by valid traffic (docs/hil-link.md): garbage and
fake autopilots, connected before or during a flight, never step the plant; a real client that comes
after the first one dropped takes over where the physics waited."""

from __future__ import annotations

import random
import re
import socket
import time

from mavwire.signing import LinkSigning, SigningKey, read_key_file, timestamp_at
from sim import mavframe as mf
from sim.plant_clients import GARBAGE_LIMIT_BYTES, PeerCounts, PeerFilter
from tests.sim.conftest import HilClient

FAST = ("--listen", "tcp:127.0.0.1:0", "--speed", "max")
TICK_US = 50_000


def _signed(client: HilClient, secret: bytes) -> HilClient:
    """Make ``client`` sign what it sends, as the autopilot's plant link does with a key."""
    client.mav.signing.secret_key = secret
    client.mav.signing.link_id = 0
    client.mav.signing.timestamp = timestamp_at(time.time())
    client.mav.signing.sign_outgoing = True
    client.mav.signing.allow_unsigned_callback = lambda _mav, _msgid: True  # the sim's ticks are unsigned
    return client


def _fake_answers(fake: HilClient, t: int) -> None:
    """What a fake autopilot sends to take the plant: a HEARTBEAT and a full-throttle dive answer.
    The sim may close a connection that never qualifies (it is allowed to; the fake is done then)."""
    try:
        fake.heartbeat()
        fake.actuators(t, right=1.0, left=1.0, throttle=1.0)
    except OSError:
        pass


def _fly(client: HilClient, ticks: int, first: int, during=lambda t: None) -> int:
    """Answer ``ticks`` ticks, checking that each follows the last by one board period; the last time."""
    t = first
    for n in range(ticks):
        got = client.next_tick(timeout=20)[-1].time_usec
        assert got == t + (TICK_US if n else 0), (n, got, t)
        t = got
        during(t)
        client.actuators(t)
    return t


def _counter(err: str, name: str) -> int:
    """A counter of the sim's closing line."""
    return int(re.search(rf"{name} (\d+)", err.split("sim: stopped at")[-1]).group(1))


def _closed_by_sim(sock: socket.socket) -> bool:
    sock.settimeout(20)
    try:
        return sock.recv(1) == b""
    except ConnectionResetError:
        return True


def test_with_a_key_only_the_signed_autopilot_steps_the_plant_and_a_second_one_takes_over(
    sim_process, hil_client, tmp_path
):
    key = tmp_path / "key.txt"
    key.write_text("hil port key\n")
    secret = read_key_file(key)
    sim = sim_process(*FAST, "--signing-key", str(key))
    port = sim.wait_ready()
    rng = random.Random(4)
    garbage = socket.create_connection(("127.0.0.1", port))
    garbage.sendall(rng.randbytes(300))
    early_fake = hil_client(port)  # queued before the autopilot: unsigned, right system id
    _fake_answers(early_fake, 0)
    real = _signed(hil_client(port), secret)
    real.heartbeat()
    late_fakes = []

    def attack(t):
        if t == 10 * TICK_US:  # during the flight: a new fake, a wrongly signed one, more garbage
            late_fakes.extend([hil_client(port), _signed(hil_client(port), b"\x07" * 32)])
            try:
                garbage.sendall(rng.randbytes(300))
            except OSError:
                pass  # closed already: it sent nothing valid for too long
        for fake in [early_fake, *late_fakes]:
            _fake_answers(fake, t)

    last = _fly(real, 20, 0, attack)
    real.next_tick()  # the 21st tick goes unanswered
    real.close()
    for fake in [early_fake, *late_fakes]:
        _fake_answers(fake, last + TICK_US)  # the plant has no client now: still no takeover
    second = _signed(hil_client(port), secret)
    second.heartbeat()
    _fly(second, 5, last + TICK_US)  # the physics waited for a real answer
    flood = socket.create_connection(("127.0.0.1", port))
    flood.sendall(rng.randbytes(GARBAGE_LIMIT_BYTES + 100))
    assert _closed_by_sim(flood)
    rc, err = sim.stop()
    assert rc == 0, err
    assert _counter(err, "answers") == 25 and _counter(err, "stale") == 0, err
    assert _counter(err, "connections") == 2, err
    assert _counter(err, "closed for garbage") >= 1, err
    # the fakes' frames were read and dropped, not left queued: at least the two late fakes' 2 a tick
    assert _counter(err, "unsigned") >= 2 * 2 * 10, err


def test_without_a_key_garbage_and_other_systems_queued_first_do_not_hold_the_plant(sim_process, hil_client):
    sim = sim_process(*FAST)
    port = sim.wait_ready()
    garbage = socket.create_connection(("127.0.0.1", port))
    garbage.sendall(random.Random(5).randbytes(500))
    ground_station = hil_client(port)  # another system (a GCS's 255) speaking the HIL frames
    ground_station.mav.srcSystem = 255
    _fake_answers(ground_station, 0)
    real = hil_client(port)
    real.heartbeat()
    _fly(real, 10, 0, lambda t: _fake_answers(ground_station, t))
    real.next_tick()  # the 11th tick proves the sim read the 10th answer before it is stopped
    rc, err = sim.stop()
    assert rc == 0, err
    assert _counter(err, "answers") == 10 and _counter(err, "stale") == 0, err
    assert _counter(err, "dropped") >= 22, err


def _frame(codec, msg) -> tuple[mf.Frame, bytes]:
    raw = bytes(msg.pack(codec))
    return mf.check_frame(raw), raw


def test_a_signed_frame_replayed_on_another_connection_is_dropped():
    from pymavlink.dialects.v20 import common as mavlink

    codec = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    codec.signing.secret_key = b"\x01" * 32
    codec.signing.timestamp = timestamp_at(time.time())
    codec.signing.sign_outgoing = True
    raw = bytes(codec.heartbeat_encode(1, 0, 0, 0, 0).pack(codec))
    signing = LinkSigning(SigningKey(b"\x01" * 32, timestamp_at(time.time())), 0)
    counts = PeerCounts()
    first, other = PeerFilter(0.0, counts, signing), PeerFilter(0.0, counts, signing)
    assert [f.msgid for f in first.feed(raw)] == [mf.MSG_HEARTBEAT] and first.qualified
    assert other.feed(raw) == [] and not other.qualified
    assert counts.unsigned == 1 and signing.counts.replayed == 1
    assert other.hopeless(now_s=60.0) and not first.hopeless(now_s=60.0)
