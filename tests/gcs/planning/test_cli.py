"""`cropwing plan`: the default run, --json, --help, and every bad input (status 2, one line, no files)."""

import json
import subprocess
import sys

import pytest

from gcs.planning.cli import main

CAMERA_TOML = """
name = "camera"
[field]
path = "{field}"
ground_altitude_m = 130.0
[sensor]
kind = "camera"
sensor_width_mm = 4.8
sensor_height_mm = 3.6
image_width_px = 1280
image_height_px = 960
focal_length_mm = 5.4
side_overlap_pct = 70
front_overlap_pct = 80
min_trigger_interval_s = 1.0
[flight]
gsd_cm = 5.0
"""


def test_default_run_prints_one_json_object(tmp_path):
    out = tmp_path / "plan"
    proc = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "plan", "--json", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["lanes"] == 8 and summary["coverage_pct"] == 100.0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["olcenengo.geojson", "olcenengo.plan", "olcenengo.waypoints"]
    geo = json.loads((out / "olcenengo.geojson").read_text())
    kinds = {f["properties"]["kind"] for f in geo["features"]}
    assert kinds == {"field", "lane", "footprint", "path"}


def test_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "--gsd" in capsys.readouterr().out


def test_human_output_goes_to_stderr(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 0
    cap = capsys.readouterr()
    assert cap.out == "" and "8 lanes at 20 m" in cap.err


def test_camera_scenario_warns_about_the_trigger_interval(tmp_path, capsys, write_geojson, shapes):
    field = write_geojson(shapes.polygon([(0, 0), (400, 0), (400, 300), (0, 300)]))
    scen = tmp_path / "camera.toml"
    scen.write_text(CAMERA_TOML.format(field=field.name))
    assert main(["--scenario", str(scen), "--json", "--out", str(tmp_path / "o")]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert summary["altitude_m"] == pytest.approx(72.0)
    assert summary["lane_spacing_m"] == pytest.approx(19.2)
    assert not summary["trigger"]["ok"]
    assert summary["trigger"]["max_front_overlap_pct"] == pytest.approx(71.88, 0.01)
    assert "front overlap <= 71.9 % would work" in cap.err


def _bad(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists() or not any(out.iterdir())


def test_self_intersecting_field_is_refused_or_repaired(tmp_path, capsys, write_geojson, shapes):
    bowtie = write_geojson(shapes.polygon([(0, 0), (300, 200), (300, 0), (0, 200)]))
    _bad(tmp_path, capsys, [str(bowtie)], "invalid (Self-intersection at lat 45.37")
    assert main([str(bowtie), "--repair", "--out", str(tmp_path / "r")]) == 0
    assert "repaired into 2 part(s)" in capsys.readouterr().err


def test_output_never_overwrites_the_field(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 0
    capsys.readouterr()
    plan = tmp_path / "olcenengo.plan"
    before = plan.read_text()
    assert main([str(plan), "--out", str(tmp_path)]) == 2
    assert "would overwrite the field file" in capsys.readouterr().err
    assert plan.read_text() == before
    # the survey polygon of a .plan is a field: planned elsewhere it gives the same lanes
    assert main([str(plan), "--out", str(tmp_path / "again"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["lanes"] == 8


def test_empty_field(tmp_path, capsys):
    empty = tmp_path / "empty.geojson"
    empty.write_text(json.dumps({"type": "FeatureCollection", "features": []}))
    _bad(tmp_path, capsys, [str(empty)], "no Polygon or MultiPolygon")


def test_degenerate_field(tmp_path, capsys, write_geojson, shapes):
    tiny = write_geojson(shapes.polygon([(0, 0), (0.9, 0), (0, 0.9)]))
    _bad(tmp_path, capsys, [str(tiny)], "degenerate (area")


def test_field_narrower_than_one_lane(tmp_path, capsys, write_geojson, shapes):
    strip = write_geojson(shapes.polygon([(0, 0), (500, 0), (500, 15), (0, 15)]))
    _bad(tmp_path, capsys, [str(strip)], "15.0 m across at its narrowest, narrower than one lane (20.0 m)")


def test_unknown_crs(tmp_path, capsys, write_geojson, shapes):
    utm = write_geojson(shapes.polygon([(0, 0), (300, 0), (300, 200), (0, 200)]), crs="EPSG:32632")
    # degrees labelled as UTM metres: refused, not reprojected to the middle of nowhere
    _bad(tmp_path, capsys, [str(utm)], "coordinates look like degrees but the CRS 'WGS 84 / UTM zone 32N'")


def test_latitude_out_of_range_suggests_a_swap(tmp_path, capsys):
    swapped = tmp_path / "swapped.geojson"
    ring = [[45.0, 100.0], [45.001, 100.0], [45.001, 100.001], [45.0, 100.001], [45.0, 100.0]]
    swapped.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    _bad(tmp_path, capsys, [str(swapped)], "latitude 100.0 at vertex 0 is outside [-90, 90]")


def test_home_far_from_the_field_suggests_a_swap(tmp_path, capsys):
    _bad(tmp_path, capsys, ["--home", "8.2928,45.3728,130"], "km from the field (lat/lon swapped?)")


def test_gsd_above_the_maximum_altitude(tmp_path, capsys, write_geojson, shapes):
    field = write_geojson(shapes.polygon([(0, 0), (400, 0), (400, 300), (0, 300)]))
    scen = tmp_path / "camera.toml"
    scen.write_text(CAMERA_TOML.format(field=field.name))
    _bad(
        tmp_path,
        capsys,
        ["--scenario", str(scen), "--gsd", "10"],
        "GSD 10 cm/px needs 144.0 m altitude, above the maximum 120 m",
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--angle", "north"], "--angle 'north' is not 'auto', 'wind' or a number"),
        (["--alt", "-5"], "altitude_m must be a positive number, got -5.0"),
        (["--wind", "20"], "max_wind_mps 20.0 must be >= 0 and below the airspeed"),
        (["--scenario", "nope.toml"], "scenario file 'nope.toml' does not exist"),
        (["nope.geojson"], "field file 'nope.geojson' does not exist"),
        (["--alt", "100", "--gsd", "3"], "not allowed with argument"),
    ],
)
def test_bad_arguments(tmp_path, capsys, argv, message):
    if argv[0] == "--alt" and "--gsd" in argv:
        with pytest.raises(SystemExit) as exc:
            main([*argv, "--out", str(tmp_path / "out")])
        assert exc.value.code == 2 and message in capsys.readouterr().err
        return
    _bad(tmp_path, capsys, argv, message)
