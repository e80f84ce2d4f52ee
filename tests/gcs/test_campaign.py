"""`cropwing campaign`: seeded runs, aggregate figures, a reproducible result."""

import json
import subprocess
import sys

from distributed import LocalCluster

from gcs.report.campaign import aggregate


def test_aggregate_statistics():
    runs = [{"mission_complete": True, "cte_lane_rms_m": v, "coverage_pct": None} for v in (1.0, 2.0, 3.0)]
    agg = aggregate(runs)
    assert agg["runs"] == 3 and agg["completed"] == 3
    assert agg["cte_lane_rms_m"] == {"median": 2.0, "p95": 2.9, "min": 1.0, "max": 3.0}
    assert "coverage_pct" not in agg


def test_campaign_two_seeds_is_reproducible_locally_and_on_a_dask_cluster(tmp_path):
    def run(out, *where):
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "gcs.cli",
                "campaign",
                "--runs",
                "2",
                "--seed",
                "7",
                "--out",
                str(out),
                "--json",
                *where,
            ],
            capture_output=True,
            text=True,
            timeout=300,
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
    done = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "campaign", "--runs", "zero", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "'zero'" in done.stderr


def test_campaign_unreachable_scheduler_is_a_clear_failure(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "gcs.cli",
            "campaign",
            "--runs",
            "1",
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 1 and "cannot reach scheduler 'tcp://127.0.0.1:9'" in done.stderr
