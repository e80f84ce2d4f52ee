"""`cropwing design`: --help, --json (one object), --check against the shipped artifacts within the
solvers' accuracy (and not beyond it) and of the shipped design's properties, bad input."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.design.check import first_difference
from autopilot.control.design.verify import PROPERTIES
from autopilot.control.design_cli import main


def _run(*args):
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", "design", *args], capture_output=True, text=True, timeout=900
    )


def test_help():
    res = _run("--help")
    assert res.returncode == 0 and "--weights" in res.stdout and "--check" in res.stdout


@pytest.mark.parametrize("weights", ["default", "paper"])
def test_check_matches_shipped_artifact_and_prints_one_json_object(weights):
    res = _run("--check", "--json", "--weights", weights)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["check"] == "ok"
    for axis in ("lon", "lat"):
        props = out["properties"][axis]
        assert all(props[p] is True for p in PROPERTIES), props
        counts = props["terminal_targets"]
        assert counts["new"] == counts["targets"] > 0
        assert counts["chisci"] == counts["chisci_targets"] > 0
    assert out["lon"]["max_spectral_radius"] < 1 and out["lat"]["max_spectral_radius"] < 1
    assert set(out["lon"]["tightening_state_pct"]) == {"u", "alpha", "theta", "q", "h"}
    assert out["lon"]["terminal_rows"] > 0 and out["lon"]["mrpi_s"] > 0
    assert out["seconds"] > 0  # how long it takes is benchmarks/trmpc_solve.py's business, not a test's


def test_the_report_says_the_spread_certified_and_that_ten_percent_is_not(tmp_path, capsys):
    """The default design's W certifies about +-1 % of V and J (design/spread.py): the report says
    so per axis and says the +-10 % flown is outside the certificate."""
    assert main(["--out", str(tmp_path / "a.json")]) == 0
    err = capsys.readouterr().err
    art = json.loads((tmp_path / "a.json").read_text())
    for axis in ("lon", "lat"):
        certified = art["summary"][axis]["certified_spread_pct"]
        assert set(certified) == {"V", "m", "J"} and 0 < min(certified.values()) < 10
    assert err.count("W the tube is sized for (measured)") == 2
    assert err.count("spread the tube certifies") == 2
    assert err.count("not certified: +-10 % of V") == 2


def test_check_detects_a_stale_artifact(tmp_path, capsys):
    assert main(["--out", str(tmp_path / "a.json"), "--json"]) == 0
    capsys.readouterr()
    art = json.loads((tmp_path / "a.json").read_text())
    art["lon"]["k_tube"][0][0] += 0.01
    (tmp_path / "a.json").write_text(json.dumps(art))
    assert main(["--out", str(tmp_path / "a.json"), "--check", "--json"]) == 1
    assert "lon.k_tube" in json.loads(capsys.readouterr().out)["check"]


def test_bad_airframe_is_exit_2_with_the_name():
    res = _run("--airframe", "nosuchplane")
    assert res.returncode == 2 and "nosuchplane" in res.stderr and res.stdout == ""


def _perturbed(art, axis: str, field: str, index: tuple, by: float):
    """``art`` with one entry of ``art.<axis>.<field>`` moved by ``by`` times that array's scale."""
    value = np.array(getattr(getattr(art, axis), field), dtype=float)
    value[index] += by * np.max(np.abs(value))
    return replace(art, **{axis: replace(getattr(art, axis), **{field: value})})


@pytest.mark.parametrize("weights", ["default", "paper"])
def test_check_tolerates_solver_accuracy_and_reports_a_real_difference(weights):
    art = load(weights=weights)
    assert first_difference(art, art) is None
    # within the LMI's accuracy: K_tube and the tube it sets
    assert first_difference(art, _perturbed(art, "lon", "k_tube", (1, 1), 2e-4)) is None
    assert first_difference(art, _perturbed(art, "lat", "f_support", (0,), 2e-4)) is None
    # beyond it, or in a number only rounding may change
    assert first_difference(art, _perturbed(art, "lon", "k_tube", (1, 1), 5e-3)) == "lon.k_tube"
    assert first_difference(art, _perturbed(art, "lat", "ad", (0, 0), 1e-6)) == "lat.ad"
    assert first_difference(art, replace(art, pid=replace(art.pid, kp_roll=art.pid.kp_roll * 1.001))) == (
        "pid.kp_roll"
    )
    assert first_difference(art, replace(art, input_hash="0" * 64)) == "input_hash"
    # the mRPI's s moves with K_tube's last digits (a step); ten percent is a different design
    assert first_difference(art, replace(art, lat=replace(art.lat, mrpi_s=art.lat.mrpi_s + 1))) is None
    assert (
        first_difference(
            art, replace(art, lat=replace(art.lat, mrpi_s=art.lat.mrpi_s + art.lat.mrpi_s // 10))
        )
        == "lat.mrpi_s"
    )


def test_check_compares_polytopes_as_sets():
    art = load()
    lon = art.lon
    # the same set with its rows in another order (as another machine's pruning may leave them)
    order = np.arange(len(lon.hf_rhs))[::-1]
    same = replace(lon, hf=lon.hf[order], hf_target=lon.hf_target[order], hf_rhs=lon.hf_rhs[order])
    assert first_difference(art, replace(art, lon=same)) is None
    # a redundant row added: still the same set
    extra = replace(
        lon, f_rows=np.vstack([lon.f_rows, lon.f_rows[:1]]), f_rhs=np.r_[lon.f_rhs, 2 * lon.f_rhs[:1]]
    )
    assert first_difference(art, replace(art, lon=extra)) is None
    # a row moved in by 1 % of the box: a different terminal set; the tube moved out by 1 %
    tighter = lon.hf_rhs.copy()
    tighter[0] -= 0.01 * np.sum(np.abs(lon.hf[0]) * lon.x_max)
    assert first_difference(art, replace(art, lon=replace(lon, hf_rhs=tighter))) == "lon.hf"
    assert first_difference(art, replace(art, lon=replace(lon, f_rhs=1.01 * lon.f_rhs))) == "lon.f_rows"
