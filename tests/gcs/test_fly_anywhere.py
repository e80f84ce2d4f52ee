"""`cropwing fly FIELD` anywhere on Earth: the flight starts at the home of what is flown (the planned
field's home, a mission file's home row), ``--home`` overrides, and negative numbers reach the sim."""

from __future__ import annotations

import json

import pymap3d
import pytest

from tests.gcs.gcs_testutil import run_cli

#: a small field (m east, m north of its south-west corner): two lanes' worth, so each flight is short
FIELD_EN = ((0.0, 0.0), (120.0, 0.0), (120.0, 45.0), (0.0, 45.0))


def _corners(lat0: float, lon0: float) -> list[tuple[float, float]]:
    """(lon, lat) of FIELD_EN placed with its south-west corner at lat0, lon0."""
    out = []
    for e, n in FIELD_EN:
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, lat0, lon0, 0.0)
        out.append((float(lon), float(lat)))
    return out


def _geojson(path, lat0, lon0):
    ring = _corners(lat0, lon0)
    feature = {
        "type": "Feature",
        "properties": {},
        "geometry": {"type": "Polygon", "coordinates": [[list(p) for p in ring + ring[:1]]]},
    }
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}))
    return path


def _kml(path, lat0, lon0):
    ring = _corners(lat0, lon0)
    coords = " ".join(f"{lon:.9f},{lat:.9f},0" for lon, lat in ring + ring[:1])
    path.write_text(
        '<?xml version="1.0"?><kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon>'
        f"<outerBoundaryIs><LinearRing><coordinates>{coords}</coordinates></LinearRing>"
        "</outerBoundaryIs></Polygon></Placemark></kml>"
    )
    return path


def _fly(target, out, *extra):
    return run_cli("fly", str(target), "--out", str(out), "--json", *extra, timeout=400)


def _first_fix(out):
    """Latitude and longitude (deg) of the first position the autopilot logged."""
    from gcs.tlog import read_tlog

    for msg in read_tlog(out / "vehicle.tlog"):
        if msg.get_type() == "GLOBAL_POSITION_INT":
            return msg.lat * 1e-7, msg.lon * 1e-7
    raise AssertionError("no position in the onboard log")


@pytest.mark.slow
@pytest.mark.parametrize(
    "where, lat0, lon0, writer, extra",
    [
        ("south and west (Chile), GeoJSON", -33.45, -70.66, _geojson, ()),
        ("north and west (Seattle), KML", 47.61, -122.33, _kml, ()),
        (
            "south and east (New South Wales), a negative wind",
            -34.50,
            146.90,
            _geojson,
            ("--wind=-1.5,0.5,0",),
        ),
    ],
)
def test_fly_a_field_far_from_olcenengo_starts_there_and_completes(
    tmp_path, where, lat0, lon0, writer, extra
):
    field = writer(tmp_path / ("field.kml" if writer is _kml else "field.geojson"), lat0, lon0)
    out = tmp_path / "out"
    run = _fly(field, out, *extra)
    assert run.returncode == 0, f"{where}: {run.stderr[-2000:]}"
    result = json.loads(run.stdout)
    assert result["mission_complete"] and result["crashed"] is None
    assert result["lanes_flown"] == result["lanes"] >= 1
    lat, lon = _first_fix(out)
    # the sim starts over the field's home (its corner region), not 100 m over Olcenengo
    assert abs(lat - lat0) < 0.01 and abs(lon - lon0) < 0.01, (lat, lon)
    if extra:
        assert result["settings"]["wind_ned_mps"] == [-1.5, 0.5, 0.0]


@pytest.mark.slow
def test_home_option_overrides_the_plans_home_south_and_west(tmp_path):
    field = _geojson(tmp_path / "field.geojson", -12.05, -77.04)
    out = tmp_path / "out"
    # the field is in Peru; --home a few hundred metres south-west of it, ground 150 m AMSL
    run = _fly(field, out, "--home=-12.052,-77.042,150")
    assert run.returncode == 0, run.stderr[-2000:]
    lat, lon = _first_fix(out)
    assert lat == pytest.approx(-12.052, abs=2e-4) and lon == pytest.approx(-77.042, abs=2e-4)


@pytest.mark.parametrize(
    "value, needle",
    [("1,2", "--home"), ("x,1,2", "--home"), ("95,0,0", "--home")],
)
def test_fly_bad_home(value, needle, tmp_path):
    run = run_cli("fly", "--out", str(tmp_path / "o"), f"--home={value}", timeout=60)
    assert run.returncode == 2 and needle in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_fly_picks_one_field_of_a_file_holding_several(tmp_path):
    features = []
    for name, (lat0, lon0) in (
        ("north paddock", (-34.6000, -58.4000)),
        ("south paddock", (-34.6100, -58.4000)),
    ):
        ring = _corners(lat0, lon0)
        features.append(
            {
                "type": "Feature",
                "properties": {"name": name},
                "geometry": {"type": "Polygon", "coordinates": [[list(p) for p in ring + ring[:1]]]},
            }
        )
    farm = tmp_path / "farm.geojson"
    farm.write_text(json.dumps({"type": "FeatureCollection", "features": features}))

    unnamed = _fly(farm, tmp_path / "none")
    assert unnamed.returncode == 2 and "north paddock" in unnamed.stderr and "south paddock" in unnamed.stderr

    run = _fly(farm, tmp_path / "south", "--field", "south paddock")
    assert run.returncode == 0, run.stderr[-2000:]
    assert json.loads(run.stdout)["mission_complete"] is True
    lat, lon = _first_fix(tmp_path / "south")
    assert abs(lat - (-34.6100)) < 0.002 and abs(lon - (-58.4000)) < 0.002  # started at that field's home
