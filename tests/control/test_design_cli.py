"""`cropwing design`: --help, --json (one object), --check against the shipped artifacts, bad input."""

import json
import subprocess
import sys

import pytest

from autopilot.control.design_cli import main


def _run(*args):
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", "design", *args], capture_output=True, text=True, timeout=120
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
    assert out["lon"]["max_spectral_radius"] < 1 and out["lat"]["max_spectral_radius"] < 1
    assert set(out["lon"]["tightening_state_pct"]) == {"u", "alpha", "theta", "q", "h"}
    assert out["lon"]["terminal_rows"] > 0 and out["lon"]["mrpi_s"] > 0
    assert out["seconds"] < 5.0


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
