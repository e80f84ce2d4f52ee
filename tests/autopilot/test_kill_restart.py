"""kill -9 of a real `cropwing autopilot` mid-mission, at seeded random moments, restarted on the same
state folder against the same `cropwing sim`: the state files read back, home and the current item are
kept, it comes back armed and flying in the mode RESTART_MODE names, and the mission then completes."""

from __future__ import annotations

import random

import pytest

from tests.autopilot.kill_restart import MODE_NAMES, KillRestartRig

SEED = 13


@pytest.mark.slow
def test_killed_mid_mission_it_resumes_in_restart_mode_and_completes(tmp_path):
    rng = random.Random(SEED)
    with KillRestartRig(tmp_path, seed=SEED) as rig:
        rig.start(restart_mode=0, laps=3)
        last_item = rig.client.progress.current
        for restart_mode in (2, 0, 1):  # AUTO, RTL, LOITER
            rig.wait_sim_time(rig.sim_time_s + rng.uniform(5.0, 40.0))
            result = rig.kill_and_restart(restart_mode)
            assert result.files_readable, result.problems
            assert result.home_kept
            assert result.item_kept and result.item >= last_item, result
            assert result.armed and result.mode == MODE_NAMES[restart_mode], result
            assert result.restart_s is not None
            last_item = result.item
            assert rig.fly_on_to_item(last_item + 1, timeout_s=30.0), "no progress after the restart"
        assert rig.fly_on(timeout_s=60.0), "the mission did not complete after the restarts"
