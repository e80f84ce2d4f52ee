"""SIL in-process vs HIL over MAVLink: identical without a board delay, apart with one."""

import json
import subprocess
import sys

import pytest

from gcs.delay import DelayLine, ticks_for


def test_delay_line():
    line = DelayLine(2)
    assert [line.push(x) for x in "abcde"] == ["a", "a", "a", "b", "c"]
    assert [DelayLine(0).push(x) for x in "ab"] == ["a", "b"]
    assert ticks_for(0.1) == 2 and ticks_for(0.0) == 0
    with pytest.raises(ValueError, match="0.07"):
        ticks_for(0.07)


def _compare(tmp_path, delay):
    run = subprocess.run([sys.executable, "-m", "gcs.cli", "compare", "--hil-delay", delay, "--out",
                          str(tmp_path), "--json"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout)


@pytest.mark.slow
def test_sil_and_hil_without_delay_are_the_same_flight(tmp_path):
    result = _compare(tmp_path, "0")
    d = result["discrepancy"]
    assert d["ticks"] > 1000 and d["max_m"] == 0.0
    # camera shots as the vehicle logged them on board (the GCS link is UDP and may drop some)
    from gcs.replay import replay

    _, onboard, _ = replay(tmp_path / "hil" / "vehicle.tlog", survey_path=tmp_path / "survey.json")
    assert onboard.summary["triggers"] == result["sil"]["triggers"]
    assert onboard.summary["coverage_pct"] == result["sil"]["coverage_pct"]
    assert (tmp_path / "compare_trajectories.png").stat().st_size > 0


@pytest.mark.slow
def test_a_board_delay_moves_the_hil_trajectory(tmp_path):
    result = _compare(tmp_path, "0.15")
    assert result["discrepancy"]["max_m"] > 0.5
    assert result["hil_delay_s"] == 0.15


def test_compare_bad_delay(tmp_path):
    run = subprocess.run([sys.executable, "-m", "gcs.cli", "compare", "--hil-delay", "0.07", "--out",
                          str(tmp_path / "o")], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "0.07" in run.stderr
