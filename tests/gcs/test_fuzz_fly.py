"""A bounded end-to-end fuzz of `cropwing fly` (the acceptance's 100k-frame run is
benchmarks/fuzz_fly.py): a short signed flight takes a few thousand fuzzed and attacking frames into a
second autopilot link and garbage and unsigned fake autopilot frames into the sim's HIL port (which
the sim reads and drops while it serves the real autopilot), and an unsigned one takes valid commands
addressed to other systems. Both processes live to the end, the mission completes, and the autopilot's
own record shows no mode, arming, mission or parameter change the flight did not make itself."""

from __future__ import annotations

import pytest

from tests.gcs.fuzz_link import (
    SIGNED_KINDS,
    UNSIGNED_KINDS,
    AttackFrames,
    blast,
    link_counts,
    short_mission,
    sim_counts,
    start_fly,
    vehicle_changes,
)

SEED = 13
#: AUTO, armed, to the mission's closing RTL (the flight's own changes)
FLOWN_MODES = [(10, False), (10, True), (11, True)]


def _fuzzed_flight(tmp_path, kinds, frames, plant_share, signed):
    key = None
    if signed:
        key = tmp_path / "key.txt"
        key.write_text("cropwing fuzz key\n")
    fly = start_fly(tmp_path / "out", str(short_mission(tmp_path)), "--controller", "pid", signing_key=key)
    sent = blast(fly, AttackFrames(SEED, kinds), frames, plant_share, spread_s=4.0, seed=SEED + 1)
    status, summary, stderr = fly.finish()
    return fly, sent, status, summary, stderr


def _assert_untouched(fly, status, summary, stderr):
    assert status == 0, stderr[-2000:]
    assert fly.children_stopped_alive()
    assert summary["mission_complete"] is True and summary["lanes_flown"] == summary["lanes"]
    changes = vehicle_changes(fly.out / "vehicle.tlog")
    assert changes.complete
    assert changes.modes == FLOWN_MODES, changes.modes
    assert changes.mission_changes == 0, changes.mission_totals
    assert changes.param_values == 0


@pytest.mark.slow
def test_signed_flight_survives_fuzz_and_unsigned_commands_unchanged(tmp_path):
    fly, sent, status, summary, stderr = _fuzzed_flight(tmp_path, SIGNED_KINDS, 4000, 0.1, signed=True)
    _assert_untouched(fly, status, summary, stderr)
    # how many go out before the short flight ends depends on the machine's speed: enough to matter
    assert sent["gcs"] > 1000 and sent["plant_written"] > 20, sent
    plant = sim_counts(fly.out / "sim.log")
    assert plant["connections"] == 1, plant  # the fuzz connections never became the plant client
    assert plant["frames_read"] > 0 and plant["dropped"] > 0 and plant["bad_frames"] > 0, plant
    fuzz_link = [line for line in link_counts(fly.out / "autopilot.log") if "udpin" in line]
    assert len(fuzz_link) == 1 and " signed_accepted=0 " in fuzz_link[0], fuzz_link


@pytest.mark.slow
def test_unsigned_flight_ignores_valid_commands_for_other_systems(tmp_path):
    fly, sent, status, summary, stderr = _fuzzed_flight(tmp_path, UNSIGNED_KINDS, 2000, 0.0, signed=False)
    _assert_untouched(fly, status, summary, stderr)
    # as above, the count depends on the machine's speed (900 of 2000 seen on a loaded CI run)
    assert sent["gcs"] > 500, sent
