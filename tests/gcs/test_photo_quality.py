"""The photo table and the quality figures on synthetic shots whose answers are known: two level lanes
of 20 m x 20 m footprints, 10 m apart along track (50 % front overlap) and 15 m across (25 % side
overlap), over a 50 m x 45 m field whose north 15 m strip is unimaged."""

import csv
import json
import math
import random
import xml.etree.ElementTree as ET

import pymap3d
import pytest

from gcs.mavlink import mavlink
from gcs.planning.camera import Camera
from gcs.report.coverage import FieldOfView
from gcs.report.photo_files import write_photo_files
from gcs.report.photos import photos
from gcs.report.quality import assess, gaps_geojson
from gcs.report.telemetry import extract
from gcs.tlog import TlogWriter
from tests.gcs.gcs_testutil import received, run_cli

HOME = (45.372833, 8.292861, 130.0)
H = 100.0
FOV = FieldOfView(0.1, 0.1)  # 20 m x 20 m at 100 m
# the field: east -5..45, north -5..40 m, inside the shots' east -10..50 and north -10..25 but for
# the strip north of 25 m (no field edge on a footprint edge, where 1 cm rounding would decide)
FIELD_EN = [(-5.0, -5.0), (45.0, -5.0), (45.0, 40.0), (-5.0, 40.0)]


def _ll(e, n):
    lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, *HOME)
    return float(lat), float(lon)


def _shot_messages(roll_deg=0.0, with_home=True):
    msgs = [received(mavlink.MAVLink_heartbeat_message(1, 3, 129, 10, 4, 3))]
    if with_home:
        msgs.append(
            received(
                mavlink.MAVLink_home_position_message(
                    int(HOME[0] * 1e7),
                    int(HOME[1] * 1e7),
                    int(HOME[2] * 1000),
                    0,
                    0,
                    0,
                    [1, 0, 0, 0],
                    0,
                    0,
                    0,
                )
            )
        )
    shots = [(e, 0.0, 90.0) for e in range(0, 50, 10)] + [(e, 15.0, 270.0) for e in range(40, -10, -10)]
    for i, (e, n, yaw) in enumerate(shots):
        lat, lon = _ll(e, n)
        msgs.append(
            received(
                mavlink.MAVLink_camera_feedback_message(
                    (10 + i) * 1_000_000, 1, 0, i, int(round(lat * 1e7)), int(round(lon * 1e7)),
                    HOME[2] + H, H, roll_deg, 0.0, yaw, 0.0, 0, i + 1,
                )
            )
        )  # fmt: skip
    return msgs


def _field_latlon():
    return [_ll(e, n) for e, n in FIELD_EN]


def test_level_shots_give_the_camera_footprint_and_names():
    shots = photos(extract(_shot_messages()), FOV)
    assert [p.image for p in shots[:2]] == ["IMG_0001.JPG", "IMG_0002.JPG"] and len(shots) == 10
    first = shots[0]
    assert first.time_s == 10.0 and first.alt_amsl_m == HOME[2] + H and first.height_m == pytest.approx(H)
    e, n = first.footprint_en[:, 0], first.footprint_en[:, 1]
    assert (e.min(), e.max(), n.min(), n.max()) == pytest.approx((-10, 10, -10, 10), abs=1e-3)
    # corners are front-right, front-left, back-left, back-right: heading east, front is +east
    assert first.footprint_en[0] == pytest.approx((10.0, -10.0), abs=1e-3)
    corner = first.footprint_latlon[0]
    assert corner == pytest.approx(_ll(10.0, -10.0), abs=1e-9)


def test_quality_figures_match_the_geometry():
    shots = photos(extract(_shot_messages()), FOV)
    camera = Camera(6.4, 4.8, 3200, 2400, 8.0)
    q = assess(shots, HOME, _field_latlon(), FOV, camera)
    s = q.summary
    assert s["field_area_m2"] == pytest.approx(2250.0, abs=0.5)
    assert s["coverage_pct"] == pytest.approx(100 * 30 / 45, abs=0.02)
    assert s["gaps"] == 1 and s["gap_area_m2"] == pytest.approx(750.0, abs=0.5)
    # positions travel as 1e-7 degree integers (~1 cm), hence 0.1 % on a 10 m spacing of a 20 m footprint
    assert s["front_overlap_pct"]["min"] == pytest.approx(50.0, abs=0.1)
    assert s["front_overlap_pct"]["max"] == pytest.approx(50.0, abs=0.1)
    assert s["side_overlap_pct"]["median"] == pytest.approx(25.0, abs=0.1)
    assert s["front_overlap_low"] and s["side_overlap_low"]
    assert [lane["photos"] for lane in s["lanes"]] == [5, 5]
    assert s["gsd_cm"]["median"] == pytest.approx(H * 6.4 / (8.0 * 3200) * 100)
    assert s["tilted_photos"] == 0
    gaps = gaps_geojson(q, HOME)
    ring = gaps["features"][0]["geometry"]["coordinates"][0]
    north = [pymap3d.geodetic2enu(lat, lon, HOME[2], *HOME)[1] for lon, lat in ring]
    assert (min(north), max(north)) == pytest.approx((25.0, 40.0), abs=0.02)


def test_banked_shots_are_flagged_and_their_footprints_shift():
    level = photos(extract(_shot_messages()), FOV)[0]
    banked = photos(extract(_shot_messages(roll_deg=15.0)), FOV)[0]
    shift = banked.footprint_en.mean(axis=0) - level.footprint_en.mean(axis=0)
    # right wing down looks left of an eastbound track (north), by about H tan(roll)
    assert shift[1] == pytest.approx(H * math.tan(math.radians(15.0)), rel=0.05)
    q = assess(photos(extract(_shot_messages(roll_deg=15.0)), FOV), HOME, None, FOV)
    assert q.summary["tilted_photos"] == 10 and "coverage_pct" not in q.summary


def test_without_home_the_ground_is_the_first_shot_minus_its_height():
    shots = photos(extract(_shot_messages(with_home=False)), FOV)
    assert shots[0].height_m == pytest.approx(H) and shots[0].east_m == pytest.approx(0.0, abs=1e-6)


def test_files_parse_as_their_readers_expect(tmp_path):
    shots = photos(extract(_shot_messages()), FOV)
    files = write_photo_files(shots, tmp_path, "synthetic & <test>")
    with open(files["photos_csv"], newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 10 and float(table[0]["fp1_lat_deg"]) == pytest.approx(_ll(10, -10)[0], abs=1e-8)
    geo = files["geo_txt"].read_text().splitlines()
    assert geo[0] == "EPSG:4326" and geo[1].split()[0] == "IMG_0001.JPG" and len(geo[1].split()) == 7
    assert float(geo[6].split()[4]) == 270.0
    collection = json.loads(files["photos_geojson"].read_text())
    kinds = [f["properties"]["kind"] for f in collection["features"]]
    assert kinds.count("centre") == kinds.count("footprint") == 10
    root = ET.parse(files["photos_kml"]).getroot()
    ns = "{http://www.opengis.net/kml/2.2}"
    assert root.find(f"{ns}Document/{ns}name").text == "synthetic & <test>"
    assert len(root.findall(f".//{ns}Placemark")) == 20


def test_photos_without_a_sensor_keep_the_centres(tmp_path):
    shots = photos(extract(_shot_messages()), None)
    assert all(p.footprint_en is None for p in shots)
    files = write_photo_files(shots, tmp_path, "t")
    row = next(csv.DictReader(open(files["photos_csv"], newline="")))
    assert row["fp1_lat_deg"] == "" and row["lat_deg"] != ""


def _cli(*args):
    return run_cli("photos", *args, timeout=60)


def test_photos_command_on_a_tlog(tmp_path):
    tlog = tmp_path / "shots.tlog"
    with TlogWriter(tlog) as w:
        for i, msg in enumerate(_shot_messages()):
            w.write(1_700_000_000_000_000 + i, msg.get_msgbuf())
    (tmp_path / "survey.json").write_text(json.dumps({"tan_half_along": 0.1, "tan_half_across": 0.1}))
    run = _cli(str(tlog), "--out", str(tmp_path / "out"), "--json")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout) == {
        "photos": 10,
        "footprints": True,
        "files": {k: str(tmp_path / "out" / v) for k, v in [
            ("photos_csv", "photos.csv"), ("geo_txt", "geo.txt"),
            ("photos_geojson", "photos.geojson"), ("photos_kml", "photos.kml"),
        ]},
    }  # fmt: skip


@pytest.mark.parametrize(
    "content, needle",
    [
        (None, "no such tlog"),
        # bytes on which pymavlink's tlog reader itself fails (seed picked so it does)
        (random.Random(5).randbytes(3000), "not a readable tlog"),
        (b"", "no CAMERA_FEEDBACK"),
    ],
)
def test_photos_command_bad_tlog(tmp_path, content, needle):
    tlog = tmp_path / "x.tlog"
    if content is not None:
        tlog.write_bytes(content)
    run = _cli(str(tlog), "--out", str(tmp_path / "o"))
    assert run.returncode == 2 and needle in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_photos_command_help():
    run = _cli("--help")
    assert run.returncode == 0 and "--survey" in run.stdout and "--out" in run.stdout
