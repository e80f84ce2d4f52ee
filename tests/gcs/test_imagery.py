"""Imagery out of a real `cropwing fly`: the photo table against the plant's truth and the vehicle
log, geo.txt in OpenDroneMap's layout, footprints against the camera model, gaps against the
coverage figure, KML and the HTML page as their readers parse them, and `cropwing photos` /
`cropwing replay` writing the same table from the tlog alone."""

import base64
import csv
import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import matplotlib.pyplot as plt
import numpy as np
import pytest
from pyproj import Geod
from scipy.spatial.transform import Rotation
from shapely.geometry import shape

from gcs.report.discrepancy import plant_truth
from gcs.tlog import read_tlog
from tests.gcs.gcs_testutil import run_cli

GEOD = Geod(ellps="WGS84")
KML = "{http://www.opengis.net/kml/2.2}"


def cli(*args):
    return run_cli(*args, timeout=300)


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("imagery") / "report"
    run = cli("fly", "--out", str(out), "--json")
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout), out


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def geodesic_area_m2(geometry) -> float:
    return abs(GEOD.geometry_area_perimeter(geometry)[0])


@pytest.mark.slow
def test_one_photo_row_per_camera_feedback_at_the_plant_truth(flown):
    _, out = flown
    feedback = [m for m in read_tlog(out / "vehicle.tlog") if m.get_type() == "CAMERA_FEEDBACK"]
    photos = rows(out / "photos.csv")
    assert len(feedback) > 50 and len(photos) == len(feedback)
    assert [int(p["index"]) for p in photos] == [m.img_idx for m in feedback]
    assert [p["image"] for p in photos] == [f"IMG_{m.img_idx + 1:04d}.JPG" for m in feedback]
    truth = plant_truth(read_tlog(out / "plant.tlog"))
    ticks = np.array(sorted(truth))
    errors = []
    for p in photos:
        usec = int(p["time_usec"])
        tick = ticks[np.argmin(np.abs(ticks - usec))]
        assert abs(tick - usec) <= 25_000, "a shot is stamped with a plant tick's time"
        lat, lon, _ = truth[int(tick)]
        errors.append(GEOD.inv(float(p["lon_deg"]), float(p["lat_deg"]), lon, lat)[2])
    assert max(errors) < 1.0, f"largest photo position error {max(errors):.3f} m"


@pytest.mark.slow
def test_geo_txt_has_odm_layout(flown):
    _, out = flown
    lines = (out / "geo.txt").read_text().splitlines()
    assert lines[0] == "EPSG:4326"
    photos = rows(out / "photos.csv")
    assert len(lines) - 1 == len(photos)
    for line, p in zip(lines[1:], photos, strict=True):
        name, *values = line.split()
        assert re.fullmatch(r"IMG_\d{4}\.JPG", name) and name == p["image"]
        lon, lat, alt, yaw, pitch, roll = (float(v) for v in values)
        assert (lon, lat) == (float(p["lon_deg"]), float(p["lat_deg"]))
        assert alt == pytest.approx(float(p["alt_amsl_m"]), abs=1e-3)
        assert 0 <= yaw < 360 and abs(pitch) < 45 and abs(roll) < 60


def projected_area_m2(tan_along, tan_across, height, roll, pitch, yaw) -> float:
    """Area of the camera's footprint on flat ground ``height`` m below, the corner rays rotated by
    the 3-2-1 attitude (deg) with scipy: an independent statement of the camera model."""
    rays = np.array([[s * tan_along, t * tan_across, 1.0] for s, t in ((1, 1), (1, -1), (-1, -1), (-1, 1))])
    ned = Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True).apply(rays)
    ground = ned[:, :2] * (height / ned[:, 2:3])
    x, y = ground[:, 0], ground[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@pytest.mark.slow
def test_footprint_area_matches_the_camera_model(flown):
    _, out = flown
    survey = json.loads((out / "survey.json").read_text())
    features = json.loads((out / "photos.geojson").read_text())["features"]
    photos = {p["image"]: p for p in rows(out / "photos.csv")}
    prints = [f for f in features if f["properties"]["kind"] == "footprint"]
    assert len(prints) == len(photos)
    assert sum(f["properties"]["kind"] == "centre" for f in features) == len(photos)
    for f in prints:
        p = photos[f["properties"]["image"]]
        h = float(p["height_agl_m"])
        attitude = (float(p["roll_deg"]), float(p["pitch_deg"]), float(p["yaw_deg"]))
        model = projected_area_m2(survey["tan_half_along"], survey["tan_half_across"], h, *attitude)
        assert geodesic_area_m2(shape(f["geometry"])) == pytest.approx(model, rel=0.01), p["image"]
        level = (2 * survey["tan_half_along"] * h) * (2 * survey["tan_half_across"] * h)
        # tilting a pinhole's footprint only enlarges it; on lanes the aircraft flies nose up ~5 deg
        assert level <= model < 1.06 * level


@pytest.mark.slow
def test_gap_polygons_are_the_field_minus_the_coverage(flown):
    _, out = flown
    quality = json.loads((out / "quality.json").read_text())
    gaps = json.loads((out / "gaps.geojson").read_text())
    survey = json.loads((out / "survey.json").read_text())
    field_area = geodesic_area_m2(
        shape({"type": "Polygon", "coordinates": [[(b, a) for a, b in survey["field"]]]})
    )
    gap_area = sum(geodesic_area_m2(shape(f["geometry"])) for f in gaps["features"])
    expected = (100.0 - quality["coverage_pct"]) / 100.0 * field_area
    assert abs(gap_area - expected) < 0.001 * field_area
    assert len(gaps["features"]) == quality["gaps"]
    summary = json.loads((out / "summary.json").read_text())
    # the exact polygon coverage and the 0.5 m raster of coverage_any_pct measure the same thing
    assert quality["coverage_pct"] == pytest.approx(summary["coverage_any_pct"], abs=0.3)


@pytest.mark.slow
def test_kml_and_html_parse(flown):
    _, out = flown
    root = ET.parse(out / "photos.kml").getroot()
    assert root.tag == f"{KML}kml"
    folders = root.findall(f"{KML}Document/{KML}Folder")
    n = len(rows(out / "photos.csv"))
    assert [len(f.findall(f"{KML}Placemark")) for f in folders] == [n, n]
    ring = folders[1].find(f".//{KML}LinearRing/{KML}coordinates").text.split()
    assert len(ring) == 5 and ring[0] == ring[-1]

    class Page(HTMLParser):
        images, cells = [], []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.images.append(dict(attrs)["src"])

        def handle_data(self, data):
            self.cells.append(data)

    page = Page()
    page.feed((out / "report.html").read_text())
    assert len(page.images) >= 2
    for src in page.images:
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    quality = json.loads((out / "quality.json").read_text())
    assert f"{quality['coverage_pct']} %" in page.cells


@pytest.mark.slow
def test_photos_and_replay_write_the_same_table_from_the_tlog(flown, tmp_path):
    _, out = flown
    run = cli("photos", str(out / "vehicle.tlog"), "--out", str(tmp_path / "p"), "--json")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["photos"] == len(rows(out / "photos.csv"))
    for name in ("photos.csv", "geo.txt", "photos.geojson"):
        assert (tmp_path / "p" / name).read_text() == (out / name).read_text(), name
    run = cli("replay", str(out / "vehicle.tlog"), "--out", str(tmp_path / "r"), "--json")
    assert run.returncode == 0, run.stderr
    for name in ("photos.csv", "quality.json", "gaps.geojson"):
        assert (tmp_path / "r" / name).read_text() == (out / name).read_text(), name


@pytest.mark.slow
def test_fly_report_lists_the_new_files(flown):
    result, out = flown
    for name in ("photos_csv", "geo_txt", "photos_geojson", "photos_kml", "quality", "gaps", "html"):
        assert result["report"][name].startswith(str(out)), name


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs a headless chromium to render the page")
def test_report_page_renders_in_a_browser(flown, tmp_path):
    _, out = flown
    shot = tmp_path / "page.png"
    run = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", f"--screenshot={shot}",
         "--window-size=1200,1600", (out / "report.html").as_uri()],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    pixels = plt.imread(shot)
    assert pixels.shape[:2] == (1600, 1200)
    # the embedded map draws the field green and the gaps red: both colours are on the page
    rgb = pixels[..., :3]
    green = (rgb[..., 1] > 0.8) & (rgb[..., 0] < 0.9) & (rgb[..., 2] < 0.85)
    red = (rgb[..., 0] > 0.8) & (rgb[..., 1] < 0.5) & (rgb[..., 2] < 0.5)
    assert green.sum() > 10_000 and red.sum() > 50
