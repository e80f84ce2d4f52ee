"""Pure parts of radio-grade transfers: the radio model, the retransmit timer, and the client's
mission and parameter state machines run against the autopilot's own mission protocol in simulated
time, every message going through real MAVLink bytes and the seeded radio model (no sockets)."""

import math

import pytest

from autopilot.mavlink.mission import MissionProtocol
from autopilot.mission.store import MissionStore
from gcs.client.mission_transfer import MissionDownload, MissionUpload, Target
from gcs.client.params import ParamRequest
from gcs.mavlink import mavlink
from gcs.mission_source import load
from gcs.radio import DOWN, UP, DelayLine, RadioModel, RadioSettings
from mavwire.retransmit import RetransmitTimer


# ---------------------------------------------------------------- radio model
def test_radio_model_is_seeded_and_keeps_its_rates():
    settings = RadioSettings(loss=0.3, dup=0.05, jitter_s=(0.05, 0.3))
    a, b = RadioModel(settings, seed=7), RadioModel(settings, seed=7)
    fates_a = [a.delays(UP) for _ in range(20000)]
    # interleaving the other direction does not change this direction's fates
    fates_b = []
    for _ in range(20000):
        b.delays(DOWN)
        fates_b.append(b.delays(UP))
    assert fates_a == fates_b
    c = a.counters[UP]
    assert c.received == 20000
    assert 0.28 < c.dropped / c.received < 0.32
    assert 0.04 < c.duplicated / (c.received - c.dropped) < 0.06
    delays = [d for fate in fates_a for d in fate]
    assert min(delays) >= 0.05 and max(delays) <= 0.3
    assert [RadioModel(settings, seed=s).delays(UP) for s in range(5)] != [fates_a[0]] * 5


@pytest.mark.parametrize("bad", [dict(loss=1.5), dict(dup=-0.1), dict(jitter_s=(0.3, 0.1))])
def test_radio_settings_refuse_bad_values(bad):
    with pytest.raises(ValueError):
        RadioSettings(**bad)


def test_delay_line_releases_by_due_time_which_reorders():
    line = DelayLine()
    line.put(0.0, 0.30, UP, b"first")
    line.put(0.01, 0.05, UP, b"second")
    assert line.due(0.05) == []
    assert line.due(0.07) == [(UP, b"second")]
    assert line.next_due() == pytest.approx(0.30)
    assert line.due(1.0) == [(UP, b"first")]
    assert len(line) == 0


# ---------------------------------------------------------------- retransmit timer
def test_timer_starts_conservative_and_adapts_to_the_round_trip():
    timer = RetransmitTimer(initial_s=1.5, min_s=0.2, max_s=5.0)
    assert timer.timeout_s == 1.5
    for rtt in [0.3, 0.35, 0.32, 0.31, 0.34] * 10:
        timer.sample(rtt)
    assert 0.32 < timer.timeout_s < 0.6
    assert timer.backed_off(2) == pytest.approx(timer.timeout_s * 1.25**2)
    assert timer.backed_off(30) == pytest.approx(timer.timeout_s * 2.0)
    timer.sample(float("nan"))
    assert timer.samples == 50
    for _ in range(50):
        timer.sample(0.001)
    assert timer.timeout_s == 0.2
    assert RetransmitTimer(initial_s=4.0).backed_off(100) == 5.0


# ---------------------------------------------------------------- simulated link
GCS = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
VEHICLE = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)


class SimulatedLink:
    """The GCS exchange and the vehicle's MissionProtocol joined by the radio model, in simulated time."""

    def __init__(self, settings: RadioSettings, seed: int):
        self.model = RadioModel(settings, seed)
        self.line = DelayLine()
        self.store = MissionStore(None)
        self.vehicle = MissionProtocol(self.store, lambda seq: seq, lambda text: None)
        self.vehicle_parser = mavlink.MAVLink(None)
        self.gcs_parser = mavlink.MAVLink(None)
        self.now = 0.0

    def _transmit(self, direction, msg, encoder):
        data = msg.pack(encoder)
        encoder.seq = (encoder.seq + 1) % 256  # as MAVLink.send numbers the packets of a sender
        for delay in self.model.delays(direction):
            self.line.put(self.now, delay, direction, data)

    def run(self, exchange, limit_s: float = 600.0):
        for msg in exchange.start(self.now):
            self._transmit(UP, msg, GCS)
        vehicle_tick = 0.0
        while not exchange.done and self.now < limit_s:
            nxt = min(exchange.deadline, self.line.next_due() or math.inf, vehicle_tick)
            self.now = max(self.now, nxt)
            for direction, data in self.line.due(self.now):
                parser = self.vehicle_parser if direction == UP else self.gcs_parser
                for msg in parser.parse_buffer(data) or []:
                    if direction == UP:
                        for reply in self.vehicle.handle(msg, "gcs", 255, 190, self.now):
                            self._transmit(DOWN, reply.msg, VEHICLE)
                    else:
                        for out in exchange.on_message(msg, self.now):
                            self._transmit(UP, out, GCS)
            if self.now >= vehicle_tick:
                for reply in self.vehicle.poll(self.now):
                    self._transmit(DOWN, reply.msg, VEHICLE)
                vehicle_tick = self.now + 0.05
            for out in exchange.poll(self.now):
                self._transmit(UP, out, GCS)
        return exchange


TARGET = Target(1, 1)
SURVEY = load(None, None).items


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("window", [1, 8])
def test_survey_round_trip_at_30_percent_loss_in_simulated_time(seed, window):
    link = SimulatedLink(RadioSettings(0.3, 0.05, (0.05, 0.3)), seed)
    timer = RetransmitTimer()
    up = link.run(MissionUpload(SURVEY, TARGET, timer=timer, window=window))
    assert up.error is None and up.result == mavlink.MAV_MISSION_ACCEPTED
    assert [(i.command, i.x, i.y) for i in link.store.items] == [(i.command, i.x, i.y) for i in SURVEY]
    if window == 1:  # pushed-ahead items are often sent twice, and Karn's rule samples none of those
        # the link's round trip is 0.1-0.6 s; a sample also holds the vehicle's 0.5 s re-request wait
        assert timer.samples > 10 and 0.1 < timer.srtt < 1.1, "the timer learnt the round trip"
    down = link.run(MissionDownload(TARGET, timer=timer))
    assert down.error is None
    assert [(m.seq, m.command, m.x, m.y) for m in down.items] == [
        (n, i.command, i.x, i.y) for n, i in enumerate(SURVEY)
    ]


def _vehicle_msg(msg):
    return mavlink.MAVLink(None).parse_buffer(msg.pack(VEHICLE))[0]


def test_a_late_accepted_ack_of_an_earlier_upload_is_not_taken_for_this_one():
    up = MissionUpload(SURVEY[:3], TARGET)
    up.start(0.0)
    stale = _vehicle_msg(mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_ACCEPTED, 0))
    assert up.on_message(stale, 0.1) == [] and not up.done


def test_an_upload_the_vehicle_abandoned_restarts_with_count():
    up = MissionUpload(SURVEY[:3], TARGET, restarts=1)
    up.start(0.0)
    up.on_message(_vehicle_msg(mavlink.MAVLink_mission_request_int_message(255, 190, 0, 0)), 0.2)
    out = up.on_message(
        _vehicle_msg(mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_ERROR, 0)), 0.3
    )
    assert [m.get_type() for m in out] == ["MISSION_COUNT"] and not up.done
    up.on_message(
        _vehicle_msg(mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_ERROR, 0)), 0.4
    )
    assert up.done and "ERROR" in up.error


def test_a_real_refusal_ends_the_upload_at_once():
    up = MissionUpload(SURVEY[:3], TARGET)
    up.start(0.0)
    nack = _vehicle_msg(mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_NO_SPACE, 0))
    up.on_message(nack, 0.2)
    assert up.done and up.error == "vehicle rejected the mission: NO_SPACE"


def test_an_upload_to_a_silent_vehicle_fails_after_the_stall_time():
    up = MissionUpload(SURVEY[:3], TARGET, stall_s=10.0)
    sent = len(up.start(0.0))
    now = 0.0
    while not up.done:
        now = up.deadline
        sent += len(up.poll(now))
    assert 10.0 < now < 16.0 and sent > 3
    assert "no progress for 10 s" in up.error


def _param_value(name: str, value: float):
    return _vehicle_msg(mavlink.MAVLink_param_value_message(name.encode(), value, 9, 40, 3))


def test_param_set_is_not_refused_by_a_late_echo_of_the_old_value():
    req = ParamRequest("FS_GCS_TIMEOUT", object(), RetransmitTimer(), timeout_s=5.0, expect=9.0)
    req.start(0.0)
    assert req.on_message(_param_value("FS_GCS_TIMEOUT", 5.0), 0.3) == [] and not req.done
    assert req.poll(1.6)  # re-sent on the timer
    req.on_message(_param_value("FS_GCS_TIMEOUT", 9.0), 2.0)
    assert req.done and req.answer.param_value == pytest.approx(9.0)


def test_param_set_refusal_is_concluded_at_the_timeout_only():
    req = ParamRequest("FS_GCS_TIMEOUT", object(), RetransmitTimer(), timeout_s=5.0, expect=500.0)
    req.start(0.0)
    now = 0.0
    while not req.done:
        req.on_message(_param_value("FS_GCS_TIMEOUT", 11.0), now + 0.3)
        now = req.deadline
        req.poll(now)
    assert now == pytest.approx(5.0)
    assert req.answer is None and req.other.param_value == pytest.approx(11.0)


# ---------------------------------------------------------------- exchanges step by step
def _request(seq):
    return _vehicle_msg(mavlink.MAVLink_mission_request_int_message(255, 190, seq, 0))


def test_upload_resends_the_lost_item_and_survives_repeated_requests():
    up = MissionUpload(SURVEY[:2], TARGET, timer=RetransmitTimer(initial_s=1.0), window=1)
    up.start(0.0)
    assert [m.seq for m in up.on_message(_request(0), 0.1)] == [0]
    resent = up.poll(1.2)  # item 0 lost on the way: the vehicle will ask again, we re-send too
    assert [m.seq for m in resent] == [0]
    assert [m.seq for m in up.on_message(_request(0), 1.3)] == [0, 0]  # asked again: it goes twice
    assert [m.seq for m in up.on_message(_request(1), 1.4)] == [1]
    up.on_message(_vehicle_msg(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 1.5)
    assert up.done and up.error is None


def test_a_silent_vehicle_gets_several_resends_before_a_restart_and_its_accepted_counts_after_one():
    up = MissionUpload(
        SURVEY[:2], TARGET, timer=RetransmitTimer(initial_s=4.0, min_s=4.0, max_s=5.0), window=2
    )
    up.start(0.0)
    assert [m.seq for m in up.on_message(_request(0), 0.1)] == [0, 1]
    now, kinds = 0.1, []
    while "MISSION_COUNT" not in kinds:
        now = up.deadline
        kinds = [m.get_type() for m in up.poll(now)]
    assert now > 0.1 + 3 * 4.0  # three of our re-send waits, not silence_s (5 s)
    # the vehicle had both items before the restart: its ACCEPTED is for this upload
    up.on_message(_vehicle_msg(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), now + 0.1)
    assert up.done and up.error is None


def test_upload_sends_a_window_ahead_and_falls_back_to_one_on_invalid_sequence():
    up = MissionUpload(SURVEY[:10], TARGET, window=4)
    up.start(0.0)
    assert [m.seq for m in up.on_message(_request(0), 0.1)] == [0, 1, 2, 3]
    nack = _vehicle_msg(
        mavlink.MAVLink_mission_ack_message(255, 190, mavlink.MAV_MISSION_INVALID_SEQUENCE, 0)
    )
    assert up.on_message(nack, 0.2) == [] and not up.done and up.window == 1
    assert [m.seq for m in up.on_message(_request(4), 0.3)] == [4]


def test_download_with_a_lost_item_and_a_float_item():
    down = MissionDownload(TARGET, timer=RetransmitTimer(initial_s=1.0), window=1)
    assert down.start(0.0)[0].get_type() == "MISSION_REQUEST_LIST"
    out = down.on_message(_vehicle_msg(mavlink.MAVLink_mission_count_message(255, 190, 2, 0)), 0.1)
    assert [(m.get_type(), m.seq) for m in out] == [("MISSION_REQUEST_INT", 0)]
    assert [m.seq for m in down.poll(1.2)] == [0]  # item 0 lost: ask again
    first = mavlink.MAVLink_mission_item_int_message(
        255, 190, 0, 3, 16, 0, 1, 0, 0, 0, 0, 453728330, 1, 50.0, 0
    )
    assert [m.seq for m in down.on_message(_vehicle_msg(first), 1.3)] == [1]
    assert down.on_message(_vehicle_msg(first), 1.35) == []  # a duplicate changes nothing
    legacy = mavlink.MAVLink_mission_item_message(255, 190, 1, 3, 16, 0, 1, 0, 0, 0, 0, 45.5, 8.25, 100.0, 0)
    out = down.on_message(_vehicle_msg(legacy), 1.4)
    assert out[0].get_type() == "MISSION_ACK" and down.done and down.error is None
    assert [m.x for m in down.items] == [453728330, 455000000] and down.items[1].y == 82500000


def test_download_keeps_a_window_of_requests_and_takes_items_in_any_order():
    down = MissionDownload(TARGET, window=3)
    down.start(0.0)
    out = down.on_message(_vehicle_msg(mavlink.MAVLink_mission_count_message(255, 190, 5, 0)), 0.1)
    assert [m.seq for m in out] == [0, 1, 2]

    def item(seq):
        msg = mavlink.MAVLink_mission_item_int_message(255, 190, seq, 3, 16, 0, 1, 0, 0, 0, 0, seq, 0, 5.0, 0)
        return _vehicle_msg(msg)

    assert [m.seq for m in down.on_message(item(2), 0.3)] == [3]
    assert [m.seq for m in down.on_message(item(0), 0.3)] == [4]
    for seq in (4, 3):
        assert down.on_message(item(seq), 0.4) == []
    assert down.on_message(item(1), 0.5)[0].get_type() == "MISSION_ACK"
    assert [m.seq for m in down.items] == [0, 1, 2, 3, 4]
