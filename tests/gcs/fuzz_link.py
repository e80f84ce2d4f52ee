"""A fuzzer and attacker of a running `cropwing fly`, and what its records say changed.

:class:`AttackFrames` makes the bytes (seeded): random noise, valid-CRC frames of any message with wild
field values, truncated and bit-flipped frames, unsigned but otherwise valid state-changing commands
(mode changes, arm/disarm, mission clear, set current, parameter sets, uploads), frames signed with a
wrong key, and valid commands addressed to other system ids. ``plant_frames`` makes garbage for the
sim's HIL port (noise, HEARTBEATs that would start a lockstep, actuator answers with wild values).

:func:`vehicle_changes` reads the autopilot's own record (``vehicle.tlog``: every message it sent, at
full rate on the plant's clock) into the sequence of its mode and arming states and the mission sizes
it reported; :func:`plant_answers` reads the plant link's record (``plant.tlog``) into the actuator
answers, which equal a baseline flight's bit for bit when nothing changed the flight.
:func:`start_fly` runs `cropwing fly` with an extra udpin link for the attacker. Used by
tests/gcs/test_fuzz_fly.py, tests/gcs/test_fly_signed.py and benchmarks/fuzz_fly.py.
"""

from __future__ import annotations

import json
import random
import re
import socket
import struct
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from gcs.processes import cropwing_argv
from gcs.tlog import read_tlog
from mavwire.dialect import mav
from tests.fuzz_frames import MESSAGE_IDS, frame

#: ArduPlane custom modes an attacker asks for: MANUAL, CIRCLE, STABILIZE, FBWA, RTL, LOITER, TAKEOFF,
#: GUIDED (AUTO is what the flight flies already)
MODES = (0, 1, 2, 5, 11, 12, 13, 15)
#: the messages the vehicle acts on, fuzzed more often
HANDLED = (
    mav.MAVLINK_MSG_ID_HEARTBEAT,
    mav.MAVLINK_MSG_ID_COMMAND_LONG,
    mav.MAVLINK_MSG_ID_COMMAND_INT,
    mav.MAVLINK_MSG_ID_SET_MODE,
    mav.MAVLINK_MSG_ID_PARAM_SET,
    mav.MAVLINK_MSG_ID_PARAM_REQUEST_LIST,
    mav.MAVLINK_MSG_ID_MISSION_COUNT,
    mav.MAVLINK_MSG_ID_MISSION_ITEM_INT,
    mav.MAVLINK_MSG_ID_MISSION_CLEAR_ALL,
    mav.MAVLINK_MSG_ID_MISSION_SET_CURRENT,
    mav.MAVLINK_MSG_ID_REQUEST_DATA_STREAM,
)
#: commands that end the process on purpose: not a fuzz finding
SHUTDOWN = {mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN}
#: kinds of attack frame with a signing key on the link (all) and without one (only what is
#: addressed to another system)
SIGNED_KINDS = ("noise", "wild", "truncated", "flipped", "command", "wrong_key", "foreign")
UNSIGNED_KINDS = ("foreign",)


def _offsets(cls) -> dict[str, int]:
    """Byte offset of each field in the wire payload (fields in wire order, arrays as one)."""
    out, pos = {}, 0
    tokens = re.findall(r"(\d*)([a-zA-Z])", cls.unpacker.format.lstrip("<"))
    for name, (count, code) in zip(cls.ordered_fieldnames, tokens, strict=False):
        out[name] = pos
        pos += struct.calcsize("<" + code) * int(count or 1)
    return out


def commands(codec, target: int, rng: random.Random) -> list:
    """Valid state-changing messages addressed to system ``target`` (component 1)."""
    mode = rng.choice(MODES)
    return [
        codec.command_long_encode(target, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, mode, 0, 0, 0, 0, 0),
        codec.set_mode_encode(target, 1, mode),
        codec.command_long_encode(target, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0),
        codec.command_long_encode(target, 1, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0),
        codec.command_long_encode(target, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0),
        codec.command_int_encode(
            target, 1, 0, mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, 0, 450000000, 80000000, 100
        ),
        codec.mission_clear_all_encode(target, 1, 0),
        codec.mission_set_current_encode(target, 1, rng.randint(0, 50)),
        codec.mission_count_encode(target, 1, rng.randint(1, 20), 0),
        codec.param_set_encode(target, 1, b"AIRSPEED_CRUISE", rng.uniform(9, 25), 9),
        codec.param_set_encode(target, 1, b"FS_GCS_ENABL", 0, 2),
    ]


class AttackFrames:
    """Seeded attack bytes for a GCS link, one frame per :meth:`next` (``kinds``: which to draw)."""

    def __init__(self, seed: int, kinds: tuple[str, ...] = SIGNED_KINDS) -> None:
        self.rng = random.Random(seed)
        self.kinds = kinds
        self._plain = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self._forged = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self._forged.signing.secret_key = bytes(self.rng.randbytes(32))
        self._forged.signing.sign_outgoing = True
        self._forged.signing.link_id = 0
        self._forged.signing.timestamp = 10**12  # far in the future, as a forger would try
        self.counts: dict[str, int] = dict.fromkeys(kinds, 0)
        self.seq = 0

    def next(self) -> bytes:
        rng = self.rng
        kind = rng.choice(self.kinds)
        self.counts[kind] += 1
        self.seq += 1
        if kind == "noise":
            return rng.randbytes(rng.randint(1, 280))
        if kind == "command":
            return bytes(rng.choice(commands(self._plain, rng.choice((0, 1)), rng)).pack(self._plain))
        if kind == "wrong_key":
            return bytes(rng.choice(commands(self._forged, 1, rng)).pack(self._forged))
        if kind == "foreign":
            target = rng.randint(2, 255)
            return bytes(rng.choice(commands(self._plain, target, rng)).pack(self._plain))
        data = self._wild()
        if kind == "truncated":
            return data[: rng.randint(1, len(data) - 1)]
        if kind == "flipped":
            flipped = bytearray(data)
            flipped[rng.randrange(len(flipped))] ^= 1 << rng.randrange(8)
            return bytes(flipped)
        return data

    def _wild(self) -> bytes:
        """A valid-CRC frame of a known message, random payload, mostly addressed to the vehicle."""
        rng = self.rng
        msgid = rng.choice(HANDLED) if rng.random() < 0.6 else rng.choice(MESSAGE_IDS)
        cls = mav.mavlink_map[msgid]
        payload = bytearray(rng.randbytes(cls.unpacker.size))
        offsets = _offsets(cls)
        if rng.random() < 0.8:
            for name in ("target_system", "target_component"):
                if name in offsets:
                    payload[offsets[name]] = 1
        if "command" in offsets:
            if struct.unpack_from("<H", payload, offsets["command"])[0] in SHUTDOWN:
                struct.pack_into("<H", payload, offsets["command"], mav.MAV_CMD_REQUEST_MESSAGE)
        return frame(msgid, bytes(payload), seq=self.seq, sysid=rng.choice((255, 254, 0)), compid=190)


def plant_frames(rng: random.Random) -> bytes:
    """Garbage for the sim's HIL port: noise, a HEARTBEAT, or an actuator answer with wild values."""
    pick = rng.random()
    if pick < 0.3:
        return rng.randbytes(rng.randint(1, 200))
    if pick < 0.4:
        msgid = mav.MAVLINK_MSG_ID_HEARTBEAT
    else:
        msgid = mav.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS
    size = mav.mavlink_map[msgid].unpacker.size
    data = frame(msgid, rng.randbytes(size), sysid=1, compid=1)
    return data[: rng.randint(1, len(data) - 1)] if rng.random() < 0.2 else data


@dataclass
class VehicleChanges:
    """From the autopilot's record: its (custom mode, armed) states in order, each change once; the
    mission sizes it reported, in order, each change once; PARAM_VALUEs it sent; status texts."""

    modes: list[tuple[int, bool]] = field(default_factory=list)
    mission_totals: list[int] = field(default_factory=list)
    param_values: int = 0
    texts: list[str] = field(default_factory=list)
    complete: bool = False

    @property
    def mode_changes(self) -> int:
        return max(0, len(self.modes) - 1)

    @property
    def mission_changes(self) -> int:
        """Mission replaced or cleared after the upload: reported sizes after the first real one
        (0 and 65535 mean no mission)."""
        first = next((i for i, t in enumerate(self.mission_totals) if t not in (0, 65535)), None)
        return 0 if first is None else len(self.mission_totals) - 1 - first


def vehicle_changes(tlog: Path) -> VehicleChanges:
    out = VehicleChanges()
    for msg in read_tlog(tlog):
        if msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
            continue
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            state = (msg.custom_mode, bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED))
            if not out.modes or out.modes[-1] != state:
                out.modes.append(state)
        elif kind == "MISSION_CURRENT":
            if not out.mission_totals or out.mission_totals[-1] != msg.total:
                out.mission_totals.append(msg.total)
            out.complete = out.complete or msg.mission_state == mav.MISSION_STATE_COMPLETE
        elif kind == "PARAM_VALUE":
            out.param_values += 1
        elif kind == "STATUSTEXT":
            out.texts.append(msg.text)
    return out


def plant_answers(tlog: Path) -> list[tuple]:
    """Every HIL_ACTUATOR_CONTROLS the autopilot answered the plant with: (time_usec, controls)."""
    return [
        (m.time_usec, tuple(m.controls)) for m in read_tlog(tlog) if m.get_type() == "HIL_ACTUATOR_CONTROLS"
    ]


def sim_counts(sim_log: Path) -> dict[str, int]:
    """The plant side's counters from the sim's closing line (sim/cli.py): ticks, answers, peers,
    frames read, dropped, closed for garbage, bad frames; {} if it printed none."""
    text = sim_log.read_text(errors="replace") if sim_log.is_file() else ""
    line = next((x for x in reversed(text.splitlines()) if x.startswith("sim: stopped at")), "")
    names = ("ticks", "answers", "bad frames", "stale", "connections", "peers", "frames read", "dropped")
    names += ("closed for garbage",)
    found = {name: re.search(rf"{name} (\d+)", line) for name in names}
    return {name.replace(" ", "_"): int(m.group(1)) for name, m in found.items() if m}


def link_counts(autopilot_log: Path) -> list[str]:
    """The autopilot's per-link counters from its exit lines (cropwing autopilot prints them)."""
    text = autopilot_log.read_text(errors="replace") if autopilot_log.is_file() else ""
    marker = "cropwing autopilot: "
    return [line.split(marker, 1)[1] for line in text.splitlines() if line.startswith(marker + "link ")]


def short_mission(folder: Path) -> Path:
    """The paper's field mission (tests/data/mission.waypoints) up to the end of its first lane, and an
    RTL: a flight of about a minute of sim time."""
    lines = (Path(__file__).parents[1] / "data" / "mission.waypoints").read_text().splitlines()
    # up to the waypoint after the camera goes off at the first lane's end (the second trigger item)
    triggers = [i for i, line in enumerate(lines) if line.split("\t")[3:4] == ["206"]]
    lines = lines[: triggers[1] + 2]
    lines.append(f"{len(lines) - 1}\t0\t2\t20\t0.0\t0.0\t0.0\t0.0\t0.0000000\t0.0000000\t0.0\t1")
    path = folder / "short.waypoints"
    path.write_text("\n".join(lines) + "\n")
    return path


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(path: Path, pattern: str, proc, timeout_s: float) -> re.Match | None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        if path.is_file():
            match = re.search(pattern, path.read_text(errors="replace"))
            if match:
                return match
        time.sleep(0.05)
    return None


@dataclass
class FlyProcess:
    """A running `cropwing fly --json` writing its report to ``out``; ``link_port``: the autopilot's
    extra udpin link; ``sim_port``: the sim's HIL port."""

    proc: subprocess.Popen
    out: Path
    link_port: int
    sim_port: int

    @property
    def running(self) -> bool:
        return self.proc.poll() is None

    def finish(self, timeout_s: float = 600.0) -> tuple[int, dict, str]:
        """(exit status, the --json summary or {}, its stderr) once it has ended."""
        stdout, _ = self.proc.communicate(timeout=timeout_s)
        stderr = (self.out.parent / f"{self.out.name}-fly.err").read_text(errors="replace")
        try:
            summary = json.loads(stdout.strip().splitlines()[-1])
        except (ValueError, IndexError):
            summary = {}
        return self.proc.returncode, summary, stderr

    def children_stopped_alive(self) -> bool:
        """Both children lived until fly stopped them: each prints its exit line only then (and fly
        fails a flight whose child dies)."""
        ap = self.out / "autopilot.log"
        sim = self.out / "sim.log"
        ap_text = ap.read_text(errors="replace") if ap.is_file() else ""
        sim_text = sim.read_text(errors="replace") if sim.is_file() else ""
        return "autopilot: timing ticks=" in ap_text and "sim: stopped at" in sim_text


def start_fly(out: Path, *args: str, signing_key: Path | None = None, timeout_s: float = 120.0) -> FlyProcess:
    """`cropwing fly ARGS --json --out OUT --link udpin:127.0.0.1:PORT [--signing-key KEY]`, returned
    once its autopilot is ready. Its stderr (the progress bar) goes to a file beside ``out``: a pipe
    nobody reads while fuzzing would fill and stall it."""
    link_port = free_udp_port()
    argv = cropwing_argv("fly", *args, "--out", str(out), "--json", "--link", f"udpin:127.0.0.1:{link_port}")
    if signing_key is not None:
        argv += ["--signing-key", str(signing_key)]
    out.mkdir(parents=True, exist_ok=True)
    with open(out.parent / f"{out.name}-fly.err", "w") as err:
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=err, text=True)
    sim = _wait_for(out / "sim.log", r"listening on tcp:[\d.]+:(\d+)", proc, timeout_s)
    ready = _wait_for(out / "autopilot.log", r"ready ", proc, timeout_s)
    if sim is None or ready is None:
        proc.kill()
        proc.wait()
        text = (out.parent / f"{out.name}-fly.err").read_text(errors="replace")
        raise RuntimeError(f"cropwing fly did not start: {text[-2000:]}")
    return FlyProcess(proc, out, link_port, int(sim.group(1)))


#: frames sent per burst, and the shortest pause between bursts (s), which lets the autopilot's loop read
BURST, PAUSE_S = 50, 0.002


def blast(
    run: FlyProcess, attack: AttackFrames, frames: int, plant_share: float, spread_s: float, seed: int
) -> dict[str, int]:
    """Send ``frames`` while ``run`` flies, paced over ``spread_s`` wall seconds: a ``plant_share`` of
    them (:func:`plant_frames`) into a second TCP connection to the sim's HIL port, the rest
    (``attack``) as datagrams to the autopilot's extra link. The sim reads every connection and closes
    one that sends no valid autopilot frame, so the plant garbage goes out on a new connection each
    time the sim closes the last. Returns counts: planned, total (sent before the flight ended), gcs,
    plant_written, plant_refused (its buffer full, or the connection closed), plant_connections."""
    rng = random.Random(seed)
    sent = {
        "planned": frames,
        "total": 0,
        "gcs": 0,
        "plant_written": 0,
        "plant_refused": 0,
        "plant_connections": 0,
    }
    plant = None

    def connect_plant():
        try:
            sock = socket.create_connection(("127.0.0.1", run.sim_port), timeout=5.0)
        except OSError:
            return None  # the flight is over and the sim gone
        sock.setblocking(False)
        sent["plant_connections"] += 1
        return sock

    if plant_share > 0:
        plant = connect_plant()
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pace = spread_s / max(1.0, frames / BURST)
    next_burst = time.monotonic()
    try:
        while sent["total"] < frames and run.running:
            for _ in range(min(BURST, frames - sent["total"])):
                sent["total"] += 1
                if plant is not None and rng.random() < plant_share:
                    try:
                        plant.send(plant_frames(rng))
                        sent["plant_written"] += 1
                    except BlockingIOError:
                        sent["plant_refused"] += 1
                    except OSError:
                        sent["plant_refused"] += 1
                        plant.close()
                        plant = connect_plant()  # the sim closed it (garbage only): come back
                else:
                    udp.sendto(attack.next(), ("127.0.0.1", run.link_port))
                    sent["gcs"] += 1
            next_burst += max(pace, PAUSE_S)
            time.sleep(max(PAUSE_S, next_burst - time.monotonic()))
    finally:
        udp.close()
        if plant is not None:
            plant.close()
    return sent
