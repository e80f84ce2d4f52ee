"""SIL in-process vs HIL over MAVLink: identical without a board delay, apart with one; the paper's
Q_lat(4,4) retune brings the delayed HIL flight back toward SIL."""

import json

import pytest

from gcs.delay import DelayLine, ticks_for
from tests.gcs.gcs_testutil import run_cli


def test_delay_line():
    line = DelayLine(2)
    assert [line.push(x) for x in "abcde"] == ["a", "a", "a", "b", "c"]
    assert [DelayLine(0).push(x) for x in "ab"] == ["a", "b"]
    assert ticks_for(0.1) == 2 and ticks_for(0.0) == 0
    with pytest.raises(ValueError, match="0.07"):
        ticks_for(0.07)


def _compare(tmp_path, delay, *extra):
    run = run_cli("compare", "--hil-delay", delay, "--out", str(tmp_path), "--json", *extra, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout)


@pytest.mark.slow
def test_sil_and_hil_without_delay_are_the_same_flight(tmp_path):
    result = _compare(tmp_path, "0", "--retune-phi", "none")
    assert "hil_retuned" not in result
    d = result["discrepancy"]
    assert d["ticks"] > 1000 and d["max_m"] == 0.0
    # camera shots as the vehicle logged them on board (the GCS link is UDP and may drop some)
    from gcs.replay import replay

    _, onboard, _ = replay(tmp_path / "hil" / "vehicle.tlog", survey_path=tmp_path / "survey.json")
    assert onboard.summary["triggers"] == result["sil"]["triggers"]
    assert onboard.summary["coverage_pct"] == result["sil"]["coverage_pct"]
    assert (tmp_path / "compare_trajectories.png").stat().st_size > 0


@pytest.mark.slow
def test_a_board_delay_moves_the_hil_trajectory_and_the_roll_retune_brings_it_back(tmp_path):
    result = _compare(tmp_path, "0.1")
    assert result["hil_delay_s"] == 0.1
    sil, hil, retuned = result["sil"], result["hil"], result["hil_retuned"]
    assert result["discrepancy"]["max_m"] > 0.5
    assert retuned["mission_complete"] and result["discrepancy_retuned"]["ticks"] > 1000

    # the delay makes the roll loop ring on the lanes and the tilted footprints lose coverage; the
    # retuned roll weight damps it: both figures end closer to SIL than without the retune
    def off_sil(run, key):
        return abs(run[key] - sil[key])

    assert hil["lane_roll_rms_deg"] > 2 * sil["lane_roll_rms_deg"]
    for key in ("lane_roll_rms_deg", "coverage_pct"):
        assert off_sil(retuned, key) < 0.5 * off_sil(hil, key), key
    # the path itself stays within a couple of metres of SIL's either way
    assert result["discrepancy_retuned"]["path_max_m"] < 3.0
    flown = json.loads((tmp_path / "retuned-artifact.json").read_text())
    assert flown["q_lat_phi"] == result["retune_phi"] == result["retune"]["q_lat_phi"]
    assert (
        "artifact=" + str(tmp_path / "retuned-artifact.json")
        in (tmp_path / "hil-retuned" / "autopilot.log").read_text()
    )
    assert len(result["plots"]) == 3 and all((tmp_path / p).stat().st_size > 0 for p in result["plots"])


def test_the_roll_weight_override_changes_the_lateral_design_and_its_hash():
    import numpy as np

    from autopilot.control.artifact import from_json, to_json
    from autopilot.control.design.build import design

    base, retuned = design("mh850", "default"), design("mh850", "default", q_lat_phi=4.0)
    assert retuned.lat.q[3, 3] == pytest.approx(4.0 * base.lat.q[3, 3])
    np.testing.assert_array_equal(np.delete(np.diag(retuned.lat.q), 3), np.delete(np.diag(base.lat.q), 3))
    np.testing.assert_array_equal(retuned.lon.q, base.lon.q)
    assert not np.allclose(retuned.lat.k_lqr, base.lat.k_lqr)
    assert retuned.input_hash != base.input_hash
    assert from_json(to_json(retuned)).q_lat_phi == 4.0 and from_json(to_json(base)).q_lat_phi == 1.0


@pytest.mark.parametrize(
    "args",
    [
        ["design", "--q-lat-phi", "-2", "--out", "x.json"],
        ["design", "--q-lat-phi", "2"],
        ["compare", "--retune-phi", "abc"],
        ["compare", "--retune-phi", "0.5", "--controller", "pid"],
    ],
)
def test_bad_retune_factor_is_exit_2_naming_it(tmp_path, args):
    run = run_cli(*args, timeout=60, cwd=tmp_path)
    assert run.returncode == 2 and args[2] in run.stderr and run.stdout == ""
    assert not (tmp_path / "x.json").exists()


def test_compare_bad_delay(tmp_path):
    run = run_cli("compare", "--hil-delay", "0.07", "--out", str(tmp_path / "o"), timeout=60)
    assert run.returncode == 2 and "0.07" in run.stderr
