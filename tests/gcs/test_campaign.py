"""`cropwing campaign`: seeded runs, aggregate figures, a reproducible result; several controllers
on the same seeds, each with its own measured figures."""

import json
import time

import pytest
from distributed import LocalCluster

from gcs.campaign import controller_list
from gcs.inputs import BadInput
from gcs.report.campaign import aggregate, controller_figures
from gcs.runner.settings import parser, settings_from
from tests.gcs.gcs_testutil import run_cli


def test_aggregate_statistics():
    runs = [{"mission_complete": True, "cte_lane_rms_m": v, "coverage_pct": None} for v in (1.0, 2.0, 3.0)]
    agg = aggregate(runs)
    assert agg["runs"] == 3 and agg["completed"] == 3
    assert agg["cte_lane_rms_m"] == {"median": 2.0, "p95": 2.9, "min": 1.0, "max": 3.0}
    assert "coverage_pct" not in agg


def _settings(*argv: str):
    return settings_from(parser("t", "t").parse_args(list(argv)), time.localtime(), "campaign")


def test_controller_list_names_each_controller_once():
    s = _settings("--variant", "chisci")
    assert [(n, fs.controller, fs.variant) for n, fs in controller_list(None, s)] == [
        ("trmpc-chisci", "trmpc", "chisci")
    ]
    every = controller_list("all", s)
    assert [n for n, _ in every] == ["trmpc-mayne", "trmpc-chisci", "trmpc-paper", "pid", "lqr"]
    assert [fs.variant for _, fs in every[:3]] == ["mayne", "chisci", "paper"]
    assert all(fs.seed == s.seed and fs.spread == s.spread for _, fs in every)
    for bad in ("trmpc-nope", "pid-mayne", "lqr,lqr", " , "):
        with pytest.raises(BadInput, match="--controllers"):
            controller_list(bad, s)


def test_controller_figures_mark_what_was_not_measured(tmp_path):
    def run(pct, xv):
        return {
            "mission_complete": True,
            "tube_lon_pct": pct,
            "tube_lon_ticks": 0 if pct is None else 100,
            "tube_lon_contained": None if pct is None else int(pct),
            "x_violations_lon": xv,
            "u_violations_lon": 0,
        }

    aggregates = {"trmpc-paper": aggregate([run(90.0, 0)]), "pid": aggregate([run(None, 3), run(None, 1)])}
    assert aggregates["pid"]["controller"]["tube_lon_pct"] is None
    assert aggregates["pid"]["controller"]["x_violations_lon"] == 4
    assert aggregates["trmpc-paper"]["controller"]["tube_lon_pct"] == pytest.approx(90.0)
    path = controller_figures(aggregates, tmp_path / "controllers.png", "t")
    assert path.stat().st_size > 0


def test_campaign_flies_each_controller_on_the_same_seeds(tmp_path):
    done = run_cli(
        *("campaign", "--runs", "1", "--seed", "3", "--controllers", "trmpc-paper,pid"),
        *("--out", str(tmp_path), "--json"),
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout)
    assert [(r["controller"], r["seed"]) for r in result["runs"]] == [("trmpc-paper", 3), ("pid", 3)]
    mpc, pid = result["controllers"]["trmpc-paper"]["controller"], result["controllers"]["pid"]["controller"]
    for axis in ("lon", "lat"):
        # the TRMPC compared every MPC tick but the first; the PID has no tube: not measured
        assert mpc[f"tube_{axis}_ticks"] > 1000 and mpc[f"tube_{axis}_pct"] is not None
        assert 0 <= mpc[f"tube_{axis}_contained"] <= mpc[f"tube_{axis}_ticks"]
        assert pid[f"tube_{axis}_pct"] is None and pid[f"tube_{axis}_ticks"] == 0
        for fig in (mpc, pid):
            assert isinstance(fig[f"x_violations_{axis}"], int) and isinstance(
                fig[f"u_violations_{axis}"], int
            )
    assert mpc["qp_solves"] > 0 and pid["qp_solves"] == 0
    assert result["aggregate"] == result["controllers"]["trmpc-paper"]
    assert (tmp_path / "controllers.png").stat().st_size > 0 and (
        tmp_path / "campaign.png"
    ).stat().st_size > 0


def test_campaign_two_seeds_is_reproducible_locally_and_on_a_dask_cluster(tmp_path):
    def run(out, *where):
        done = run_cli(
            "campaign", "--runs", "2", "--seed", "7", "--out", str(out), "--json", *where, timeout=300
        )
        assert done.returncode == 0, done.stderr[-2000:]
        return json.loads(done.stdout)

    first = run(tmp_path / "a")
    assert [r["seed"] for r in first["runs"]] == [7, 8]
    assert first["runs"][0]["cte_lane_rms_m"] != first["runs"][1]["cte_lane_rms_m"], "seeds differ"
    assert (tmp_path / "a" / "campaign.png").stat().st_size > 0
    # the same seeds on a real dask scheduler (TCP on loopback, one worker process) give the same flights
    with LocalCluster(
        n_workers=1, threads_per_worker=1, host="127.0.0.1", scheduler_port=0, dashboard_address=None
    ) as cluster:
        again = run(tmp_path / "b", "--scheduler", cluster.scheduler_address)
    assert again["runs"] == first["runs"]


def test_campaign_bad_runs(tmp_path):
    done = run_cli("campaign", "--runs", "zero", "--out", str(tmp_path), timeout=60)
    assert done.returncode == 2 and "'zero'" in done.stderr
    done = run_cli("campaign", "--runs", "1", "--controllers", "pid,nope", timeout=60)
    assert done.returncode == 2 and "'nope'" in done.stderr


def test_campaign_unreachable_scheduler_is_a_clear_failure(tmp_path):
    done = run_cli("campaign", "--runs", "1", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path))
    assert done.returncode == 1 and "cannot reach scheduler 'tcp://127.0.0.1:9'" in done.stderr
