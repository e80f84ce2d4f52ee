"""`cropwing radio`: bad values exit 2 with one line; a bounded run relays datagrams both ways."""

import re
import socket
import subprocess

import pytest

from gcs.processes import cropwing_argv
from tests.gcs.gcs_testutil import run_cli

BASE = ["radio", "--listen", "udpin:127.0.0.1:0", "--to", "udpout:127.0.0.1:9"]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--loss", "130"], "not a percentage"),
        (["--dup", "x"], "not a number"),
        (["--jitter", "300-50"], "MIN <= MAX"),
        (["--duration", "nan"], "positive finite"),
        (["--duration", "0"], "positive finite"),
    ],
)
def test_bad_values_exit_2_with_one_line(extra, message):
    run = run_cli(*BASE, *extra, timeout=60)
    assert run.returncode == 2
    assert message in run.stderr.strip().splitlines()[-1]


def test_bad_link_exits_2():
    run = run_cli("radio", "--listen", "udpout:127.0.0.1:5", "--to", "udpout:127.0.0.1:9", timeout=60)
    assert run.returncode == 2 and "expected one of udpin:HOST:PORT" in run.stderr


def test_a_bounded_run_relays_both_ways_with_delay():
    vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    vehicle.bind(("127.0.0.1", 0))
    vehicle.settimeout(10)
    argv = cropwing_argv(
        "radio", "--listen", "udpin:127.0.0.1:0", "--to", f"udpout:127.0.0.1:{vehicle.getsockname()[1]}",
        "--jitter", "20-40", "--dup", "0", "--loss", "0", "--seed", "4", "--duration", "3",
    )  # fmt: skip
    proc = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True)
    try:
        port = int(re.search(r"listening on udpin:[\d.]+:(\d+)", proc.stderr.readline()).group(1))
        ground = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        ground.settimeout(10)
        ground.sendto(b"up", ("127.0.0.1", port))
        data, radio_addr = vehicle.recvfrom(100)
        assert data == b"up"
        vehicle.sendto(b"down", radio_addr)
        assert ground.recvfrom(100)[0] == b"down"
        rest = proc.communicate(timeout=30)[1]
    finally:
        proc.kill()
        vehicle.close()
    assert proc.returncode == 0
    assert "up: received=1 dropped=0 duplicated=0 delivered=1" in rest
    assert "down: received=1 dropped=0 duplicated=0 delivered=1" in rest
