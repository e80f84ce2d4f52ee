"""`cropwing season`: the season file's checks, and a real two-flight season (in-process SIL flights)
with a camera scenario, compared in one table."""

import csv
import json
import math
from pathlib import Path

import pytest

from gcs.inputs import BadInput
from gcs.season import COLUMNS
from gcs.season_plan import read_season, wind_ned
from tests.gcs.gcs_testutil import run_cli

ROOT = Path(__file__).parents[2]
FIELD = ROOT / "missions" / "olcenengo.geojson"
CAMERA_SCENARIO = f"""
[field]
path = "{FIELD}"
ground_altitude_m = 130.0
[sensor]
kind = "camera"
sensor_width_mm = 4.8
sensor_height_mm = 3.6
image_width_px = 1280
image_height_px = 960
focal_length_mm = 5.4
side_overlap_pct = 60
front_overlap_pct = 60
[flight]
altitude_m = 80
"""


def cli(*args):
    return run_cli("season", *args, timeout=300)


def test_wind_forecast_direction_is_where_it_blows_from():
    north, east, down = wind_ned(270.0, 4.0)  # a westerly blows toward the east
    assert (north, east, down) == pytest.approx((0.0, 4.0, 0.0), abs=1e-12)
    assert wind_ned(0.0, 2.0)[0] == pytest.approx(-2.0)


def test_flights_expand_per_seed_with_checked_paths(tmp_path):
    (tmp_path / "f.geojson").write_text(FIELD.read_text())
    season = tmp_path / "s.toml"
    season.write_text(
        'controller = "pid"\n[[flight]]\nfield = "f.geojson"\ndate = 2026-05-04\n'
        "wind_from_deg = 90\nwind_speed_mps = 2\nseeds = [3, 4]\n[[flight]]\n"
    )
    flights = read_season(season)
    assert [(f.name, f.date, f.seed) for f in flights] == [
        ("f", "2026-05-04", 3),
        ("f", "2026-05-04", 4),
        ("default field", None, 1),
    ]
    assert flights[0].argv[0] == str(tmp_path / "f.geojson") and "--controller=pid" in flights[0].argv
    wind = next(a for a in flights[0].argv if a.startswith("--wind="))
    assert [float(v) for v in wind[7:].split(",")] == pytest.approx([0.0, -2.0, 0.0], abs=1e-9)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[[flight]]\nfield = 'nothere.geojson'\n", "nothere.geojson"),
        ("[[flight]]\nseeds = [1.5]\n", "seeds"),
        ("[[flight]]\nwind_speed_mps = -1\n", "wind_speed_mps"),
        ("[[flight]]\ndate = 'May'\n", "date"),
        ("[[flight]]\ncolour = 1\n", "colour"),
        ("speed = 3\n[[flight]]\n", "speed"),
        ("name = 'x'\n", "unknown key"),
        ("controller = 'pid'\n", "no [[flight]]"),
        ("[[flight\n", "not TOML"),
    ],
)
def test_bad_season_files(tmp_path, text, needle):
    season = tmp_path / "s.toml"
    season.write_text(text)
    with pytest.raises(BadInput) as err:
        read_season(season)
    assert needle in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize(
    "text, needle",
    [("[[flight]]\nturbulence = 'storm'\n", "storm"), ("controller = 'fuzzy'\n[[flight]]\n", "fuzzy")],
)
def test_season_command_rejects_bad_flights_before_flying(tmp_path, text, needle):
    season = tmp_path / "s.toml"
    season.write_text(text)
    run = cli(str(season), "--out", str(tmp_path / "o"))
    assert run.returncode == 2 and needle in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
    run = cli(str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o"))
    assert run.returncode == 2 and "missing.toml" in run.stderr


@pytest.mark.slow
def test_a_season_of_two_flights_in_one_table(tmp_path):
    (tmp_path / "camera.toml").write_text(CAMERA_SCENARIO)
    season = tmp_path / "season.toml"
    season.write_text(
        'scenario = "camera.toml"\n'
        '[[flight]]\nname = "calm"\ndate = 2026-05-04\nseeds = [1]\n'
        '[[flight]]\nname = "westerly"\ndate = 2026-06-12\nwind_from_deg = 270\nwind_speed_mps = 3\n'
        "seeds = [1]\n"
    )
    out = tmp_path / "out"
    run = cli(str(season), "--out", str(out), "--json", "--reports")
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(run.stdout)
    assert "season" in run.stderr, "progress goes to stderr"
    with open(out / "season.csv", newline="") as f:
        reader = csv.DictReader(f)
        table = list(reader)
    assert tuple(reader.fieldnames) == COLUMNS and len(table) == 2 == result["completed"]
    calm, westerly = table
    assert (calm["flight"], calm["date"], westerly["wind_from_deg"]) == ("calm", "2026-05-04", "270.0")
    assert calm["flight_time_s"] != westerly["flight_time_s"], "the wind changes the flight"
    for row in table:
        coverage, gap, area = (
            float(row[k]) for k in ("footprint_coverage_pct", "gap_area_m2", "field_area_m2")
        )
        assert coverage + 100 * gap / area == pytest.approx(100.0, abs=0.01)
        # GSD of the RedEdge-class camera at the flown ~80 m: H * 4.8 mm / (5.4 mm * 1280 px)
        assert float(row["gsd_median_cm"]) == pytest.approx(80 * 4.8 / (5.4 * 1280) * 100, rel=0.02)
        assert float(row["side_overlap_median_pct"]) == pytest.approx(60.0, abs=5.0)
        assert not math.isnan(float(row["front_overlap_median_pct"]))
    reports = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert reports == ["01-calm-2026-05-04-seed1", "02-westerly-2026-06-12-seed1"]
    for name in reports:
        assert (out / name / "report.html").stat().st_size > 0 and (out / name / "photos.csv").is_file()
