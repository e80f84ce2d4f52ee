"""Property-based fuzzing of the planner's file readers: mission files (QGC WPL 110 ``.waypoints`` /
``.txt``, QGC ``.plan``), field files (GeoJSON, KML, WKT, a ``.plan`` survey) and scenario TOML.

Any input gives either a result or a one-line :class:`PlanningError` (the CLI prints it and exits 2),
never another exception; and what the planner writes it reads back item for item, NaN params included.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcs.planning import items as it
from gcs.planning.errors import PlanningError
from gcs.planning.field_files import read_fields
from gcs.planning.formats import WPL_HEADER, plan_document, read_mission, waypoints_text
from gcs.planning.scenario import load_scenario
from mavwire.dialect import mav
from mavwire.mission import POSITIONAL
from tests.fuzz import fuzz_settings, json_values, one_line, wild_floats, wild_ints


def _write(tmp_path: Path, name: str, data: bytes | str) -> Path:
    path = tmp_path / name
    if isinstance(data, str):
        path.write_text(data, encoding="utf-8")
    else:
        path.write_bytes(data)
    return path


def _refused_or_read(reader, path: Path):
    """The reader's result, or None after checking that the refusal is a one-line PlanningError."""
    try:
        return reader(path)
    except PlanningError as exc:
        assert one_line(str(exc)), repr(str(exc))
        return None


# ---------------------------------------------------------------- mission files

#: tokens a hand-edited or corrupted .waypoints line may hold
wpl_token = st.one_of(
    st.sampled_from(["0", "1", "3", "16", "177", "-1", "nan", "inf", "-inf", "1e400", "1e30", "x", "0x10"]),
    wild_ints.map(str),
    wild_floats.map(repr),
    st.text(alphabet=st.characters(blacklist_categories=("Z", "C")), min_size=1, max_size=6),
)
#: a line of numbers only, so most lines parse and the values reach the items
wpl_number = st.one_of(
    st.integers(-2, 70000).map(str),
    wild_floats.map(repr),
    st.floats(-1e10, 1e10).map(repr),
    wild_ints.map(str),
)
wpl_int = st.one_of(st.integers(-2, 300), st.integers(-(2**33), 2**33)).map(str)
wpl_float = st.one_of(wild_floats.map(repr), st.floats(-400, 400).map(repr), st.sampled_from(["nan", "1e39"]))
wpl_line = st.one_of(
    st.tuples(*[wpl_int] * 4, *[wpl_float] * 7, wpl_int).map("\t".join),
    st.lists(wpl_number, min_size=12, max_size=12).map("\t".join),
    st.lists(wpl_token, min_size=12, max_size=12).map("\t".join),
    st.lists(wpl_token, min_size=0, max_size=14).map(" ".join),
)
wpl_text = st.builds(
    lambda header, lines: "\n".join([header, *lines]) + "\n",
    st.sampled_from([WPL_HEADER, "\ufeff" + WPL_HEADER, "QGC WPL 120", ""]),
    st.lists(wpl_line, max_size=6),
)


def _uploadable(mission) -> None:
    """Every item of a mission read packs as the MISSION_ITEM_INT an upload sends."""
    if mission is not None:
        codec = mav.MAVLink(None, 255, 190)
        for item in mission.items:
            item.to_message(1, 1).pack(codec)


@fuzz_settings(200)
@given(text=wpl_text, suffix=st.sampled_from([".waypoints", ".txt", ".mission"]))
def test_any_waypoints_text_is_read_or_refused_in_one_line(tmp_path, text, suffix):
    _uploadable(_refused_or_read(read_mission, _write(tmp_path, "m" + suffix, text)))


@fuzz_settings(150)
@given(data=st.binary(max_size=300), suffix=st.sampled_from([".waypoints", ".txt", ".plan", ".mission"]))
def test_any_bytes_as_a_mission_file_are_read_or_refused_in_one_line(tmp_path, data, suffix):
    _refused_or_read(read_mission, _write(tmp_path, "m" + suffix, data))


simple_item_json = st.fixed_dictionaries(
    {"type": st.just("SimpleItem")},
    optional={
        "command": st.one_of(st.sampled_from([16, 177, 178, 206]), st.integers(-5, 70000), json_values),
        "frame": st.one_of(st.sampled_from([0, 3]), st.integers(-1, 300), json_values),
        "doJumpId": st.one_of(wild_ints, json_values),
        "autoContinue": json_values,
        "params": st.one_of(
            st.lists(st.one_of(st.none(), wild_floats, st.floats(-400, 400)), min_size=7, max_size=7),
            st.lists(st.one_of(st.none(), wild_floats, json_values), max_size=8),
            json_values,
        ),
    },
)
complex_item_json = st.fixed_dictionaries(
    {"type": st.just("ComplexItem")},
    optional={
        "complexItemType": json_values,
        "TransectStyleComplexItem": st.one_of(
            st.fixed_dictionaries({"Items": st.lists(st.one_of(simple_item_json, json_values), max_size=3)}),
            json_values,
        ),
        "polygon": st.one_of(st.lists(st.lists(wild_floats, max_size=3), max_size=5), json_values),
    },
)
plan_json = st.fixed_dictionaries(
    {"fileType": st.sampled_from(["Plan", "plan"]), "version": st.sampled_from([1, 1, 2, "1"])},
    optional={
        "mission": st.one_of(
            st.fixed_dictionaries(
                {"version": st.sampled_from([2, 2, 1])},
                optional={
                    "items": st.one_of(
                        st.lists(st.one_of(simple_item_json, complex_item_json, json_values), max_size=5),
                        json_values,
                    ),
                    "plannedHomePosition": st.one_of(st.lists(wild_floats, max_size=4), json_values),
                },
            ),
            json_values,
        )
    },
)


#: a well-formed plan whose SimpleItems hold any numbers, so the values reach the items
numeric_plan_json = st.builds(
    lambda items: {"fileType": "Plan", "version": 1, "mission": {"version": 2, "items": items}},
    st.lists(
        st.fixed_dictionaries(
            {
                "type": st.just("SimpleItem"),
                "command": st.one_of(st.sampled_from([16, 21, 178]), st.integers(-5, 70000)),
                "frame": st.one_of(st.just(3), st.integers(-1, 300)),
                "params": st.lists(
                    st.one_of(st.none(), wild_floats, st.floats(-400, 400)), min_size=7, max_size=7
                ),
            }
        ),
        min_size=1,
        max_size=4,
    ),
)


@fuzz_settings(250)
@given(doc=st.one_of(plan_json, numeric_plan_json, json_values))
def test_any_plan_json_is_read_or_refused_in_one_line(tmp_path, doc):
    _uploadable(_refused_or_read(read_mission, _write(tmp_path, "m.plan", json.dumps(doc))))


# ---------------------------------------------------------------- round trip

finite = st.floats(-1e6, 1e6, allow_nan=False)
param = st.one_of(finite, st.just(math.nan))
e7 = st.integers(-1_800_000_000, 1_800_000_000)


@st.composite
def missions(draw):
    """Missions as the planner builds them: any command and frame, NaN-bearing params, DO_JUMPs to
    an item of the mission."""
    n = draw(st.integers(1, 8))
    out = []
    for seq in range(n):
        command = draw(st.sampled_from([16, 17, 19, 21, 22, 177, 178, 206, 183]))
        positional = command in POSITIONAL
        p1 = float(draw(st.integers(0, n - 1))) if command == mav.MAV_CMD_DO_JUMP else draw(param)
        out.append(
            it.MissionItem(
                seq,
                draw(st.sampled_from([0, 3, 10])) if positional else 2,
                command,
                1 if seq == 0 else 0,
                draw(st.integers(0, 1)),
                p1,
                draw(param),
                draw(param),
                draw(param),
                draw(e7) if positional else 0,
                draw(e7) if positional else 0,
                draw(param),
            )
        )
    return out


def _key(item: it.MissionItem) -> tuple:
    """The item's fields, NaN made comparable."""
    return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in dataclasses.astuple(item))


def _same(a: list[it.MissionItem], b: list[it.MissionItem]) -> bool:
    return [_key(m) for m in a] == [_key(m) for m in b]


home_st = st.tuples(st.floats(-89, 89), st.floats(-179, 179), st.floats(-400, 9000))


@fuzz_settings(150)
@given(mission=missions(), home=home_st)
def test_waypoints_round_trip_gives_the_same_items(tmp_path, mission, home):
    back = read_mission(_write(tmp_path, "m.waypoints", waypoints_text(mission, home)))
    assert _same(back.items, mission)
    assert back.home[0] == pytest.approx(home[0], abs=1e-7) and back.home[2] == home[2]


@fuzz_settings(150)
@given(mission=missions(), home=home_st)
def test_plan_round_trip_gives_the_same_items(tmp_path, mission, home):
    text = json.dumps(plan_document(mission, home, 13.5), indent=1)
    back = read_mission(_write(tmp_path, "m.plan", text))
    assert _same(back.items, mission)
    assert back.home == home


# ---------------------------------------------------------------- field files

coord = st.one_of(st.floats(-200, 200), wild_floats)
ring = st.lists(st.lists(coord, min_size=0, max_size=3), max_size=6)
geojson_geometry = st.fixed_dictionaries(
    {"type": st.sampled_from(["Polygon", "MultiPolygon", "Point", "LineString", "Bogus"])},
    optional={
        "coordinates": st.one_of(
            st.lists(ring, max_size=2), st.lists(st.lists(ring, max_size=2)), json_values
        )
    },
)
geojson_doc = st.one_of(
    st.fixed_dictionaries(
        {
            "type": st.just("FeatureCollection"),
            "features": st.lists(
                st.fixed_dictionaries(
                    {"type": st.just("Feature"), "geometry": st.one_of(geojson_geometry, st.none())},
                    optional={
                        "properties": st.dictionaries(st.sampled_from(["name", "id", "x"]), json_values)
                    },
                ),
                max_size=3,
            ),
        }
    ),
    geojson_geometry,
    json_values,
)


@fuzz_settings(120)
@given(doc=geojson_doc)
def test_any_geojson_is_read_or_refused_in_one_line(tmp_path, doc):
    _refused_or_read(read_fields, _write(tmp_path, "f.geojson", json.dumps(doc)))


def _kml(coords: list[list[float]], name: str) -> str:
    text = " ".join(",".join(repr(v) for v in c) for c in coords)
    return (
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
        f"<Placemark><name>{name}</name><Polygon><outerBoundaryIs><LinearRing><coordinates>{text}"
        "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></Document></kml>"
    )


@fuzz_settings(60)
@given(
    doc=st.one_of(
        st.builds(_kml, ring, st.text(alphabet="abc <&>", max_size=5)),
        st.text(max_size=200),
        st.binary(max_size=200).map(lambda b: b.decode("latin-1")),
    )
)
def test_any_kml_is_read_or_refused_in_one_line(tmp_path, doc):
    _refused_or_read(read_fields, _write(tmp_path, "f.kml", doc))


wkt_number = st.one_of(st.sampled_from(["nan", "inf", "1e400", "-0", "x"]), coord.map(repr))
wkt_text = st.one_of(
    st.builds(
        lambda srid, kind, pts: f"{srid}{kind}(({', '.join(' '.join(p) for p in pts)}))",
        st.sampled_from(["", "SRID=4326;", "SRID=3857;", "SRID=;", "srid=abc;"]),
        st.sampled_from(["POLYGON", "MULTIPOLYGON", "POINT", "LINESTRING", "GEOMETRYCOLLECTION"]),
        st.lists(st.lists(wkt_number, min_size=1, max_size=3), max_size=6),
    ),
    st.text(max_size=80),
)


@fuzz_settings(200)
@given(text=wkt_text)
def test_any_wkt_is_read_or_refused_in_one_line(tmp_path, text):
    _refused_or_read(read_fields, _write(tmp_path, "f.wkt", text))


@fuzz_settings(200)
@given(doc=st.one_of(plan_json, json_values))
def test_any_plan_as_a_field_file_is_read_or_refused_in_one_line(tmp_path, doc):
    _refused_or_read(read_fields, _write(tmp_path, "f.plan", json.dumps(doc)))


@fuzz_settings(60)
@given(data=st.binary(max_size=200), suffix=st.sampled_from([".geojson", ".kml", ".wkt", ".plan", ".json"]))
def test_any_bytes_as_a_field_file_are_read_or_refused_in_one_line(tmp_path, data, suffix):
    _refused_or_read(read_fields, _write(tmp_path, "f" + suffix, data))


# ---------------------------------------------------------------- scenario TOML


def _toml_value(v) -> str:
    """A TOML literal of a JSON-like value (None has no TOML form: an empty table stands in)."""
    if v is None:
        return "{}"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"


FLIGHT_KEYS = [
    "altitude_m", "gsd_cm", "max_altitude_m", "airspeed_mps", "max_bank_deg", "max_wind_mps", "band_m",
    "angle_deg", "entry", "home", "takeoff", "takeoff_pitch_deg", "end", "speed_type", "repair",
    "no_fly_margin_m",
]  # fmt: skip
TABLE_KEYS = {
    "field": ["path", "ground_altitude_m", "name"],
    "sensor": ["kind", "footprint_side_m", "footprint_front_m", "side_overlap_pct", "front_overlap_pct",
               "min_trigger_interval_s", "sensor_width_mm", "focal_length_mm", "image_width_px"],
    "flight": FLIGHT_KEYS,
}  # fmt: skip
scalar = st.one_of(
    wild_floats, wild_ints, st.booleans(), st.text(max_size=6), st.sampled_from(["auto", "camera"])
)


@st.composite
def scenario_toml(draw):
    lines = []
    if draw(st.booleans()):
        lines.append(f"name = {_toml_value(draw(st.one_of(scalar, json_values)))}")
    for table, keys in TABLE_KEYS.items():
        if draw(st.booleans()):
            continue
        lines.append(f"[{table}]")
        for key in draw(st.lists(st.sampled_from(keys), unique=True, max_size=4)):
            lines.append(f"{key} = {_toml_value(draw(st.one_of(scalar, json_values)))}")
    for _ in range(draw(st.integers(0, 2))):
        lines.append("[[no_fly]]")
        points = draw(st.one_of(st.lists(st.lists(coord, max_size=3), max_size=5), json_values))
        lines.append(f"points = {_toml_value(points)}")
    return "\n".join(lines) + "\n"


@fuzz_settings(250)
@given(text=st.one_of(scenario_toml(), st.text(max_size=100)))
def test_any_scenario_toml_is_read_or_refused_in_one_line(tmp_path, text):
    _refused_or_read(load_scenario, _write(tmp_path, "s.toml", text))


@fuzz_settings(60)
@given(data=st.binary(max_size=200))
def test_any_bytes_as_a_scenario_are_read_or_refused_in_one_line(tmp_path, data):
    _refused_or_read(load_scenario, _write(tmp_path, "s.toml", data))
