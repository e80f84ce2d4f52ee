"""Property-based fuzzing of the simulator's side of the plant link: :meth:`Lockstep.feed` takes any
bytes (valid frames with any field values, truncated and corrupted frames, noise, split anywhere) without
an exception, advances the plant at most once per tick and only on an answer to it, and keeps its state
finite."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from mavwire.dialect import mav
from sim.airframe import load_airframe
from sim.hil import Lockstep
from sim.plant import Plant, PlantConfig
from tests.fuzz import fuzz_settings, wild_floats
from tests.fuzz_frames import frame, truncated, valid_frames

MH850 = load_airframe("mh850")
ACT = mav.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS
HEARTBEAT = frame(0, bytes(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(mav.MAVLink(None)))[10:-2])


def _answer(time_usec: int, controls: list[float], trim: bool) -> bytes:
    payload = bytes(
        mav.MAVLink_hil_actuator_controls_message(time_usec, controls, 0, 1).pack(mav.MAVLink(None))
    )
    payload = payload[10:-2]
    return frame(ACT, payload.rstrip(b"\0") or b"\0" if trim else payload)


piece = st.one_of(
    valid_frames([0, ACT, mav.MAVLINK_MSG_ID_HIL_SENSOR]).map(lambda v: frame(*v)),
    st.tuples(valid_frames([0, ACT]), st.integers(1, 60)).map(lambda v: truncated(frame(*v[0]), v[1])),
    valid_frames([ACT]).map(lambda v: frame(*v, crc_ok=False)),
    st.builds(
        _answer,
        st.one_of(st.just(0), st.integers(0, 2**64 - 1)),
        st.lists(
            wild_floats.filter(lambda v: abs(v) < 3e38 or not math.isfinite(v)), min_size=16, max_size=16
        ),
        st.booleans(),
    ),
    st.just(HEARTBEAT),
    st.binary(max_size=80),
)


@fuzz_settings(200)
@given(pieces=st.lists(piece, max_size=12), cuts=st.lists(st.integers(1, 120), min_size=1, max_size=6))
def test_lockstep_takes_any_bytes_and_steps_at_most_once_per_tick(pieces, cuts):
    core = Lockstep(Plant(MH850, PlantConfig()))
    core.make_tick()
    stream = b"".join(pieces)
    pos, k = 0, 0
    while pos < len(stream):
        step = cuts[k % len(cuts)]
        before = core.stats.answers
        advanced = core.feed(stream[pos : pos + step])
        assert core.stats.answers - before == (1 if advanced else 0)
        if advanced:
            core.make_tick()
        pos += step
        k += 1
    core.on_timeout()
    truth = core.plant.truth
    assert all(math.isfinite(v) for v in (truth.elevon_left_rad, truth.elevon_right_rad, truth.throttle))
    assert core.bad_frames >= 0 and core.stats.answers <= core.stats.ticks


@fuzz_settings(60)
@given(garbage=st.lists(piece, max_size=6))
def test_lockstep_answers_a_valid_frame_after_any_garbage(garbage):
    core = Lockstep(Plant(MH850, PlantConfig()))
    core.make_tick()
    core.feed(HEARTBEAT + b"".join(garbage))
    core.on_timeout()
    # a false frame start in the garbage may claim up to 280 bytes: the answer is sent again after it
    answer = _answer(core.tick_usec, [0.0] * 16, False)
    assert core.feed(HEARTBEAT + bytes(300) + answer) or core.on_timeout() or core.feed(answer)


def test_a_trimmed_answer_is_read_like_a_full_one():
    core = Lockstep(Plant(MH850, PlantConfig()))
    core.make_tick()
    assert core.feed(HEARTBEAT + _answer(core.tick_usec, [0.0] * 16, True))
