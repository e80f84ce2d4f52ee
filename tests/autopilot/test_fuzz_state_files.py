"""Property-based fuzzing of the autopilot's state files: the parameter file (``Params.load`` and the
start-up path that reads it) and the mission file (``MissionStore.load``). Any content gives values or
defaults plus one-line reasons, never an exception; what the autopilot writes it reads back."""

from __future__ import annotations

import json
import math

from hypothesis import given
from hypothesis import strategies as st

from autopilot.build import VehicleConfig, build_params
from autopilot.mission.store import MissionStore
from autopilot.params import SPECS, Params
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.fuzz import fuzz_settings, json_values, one_line, wild_floats, wild_ints

NAMES = [s.name for s in SPECS]
value_token = st.one_of(
    wild_floats.map(repr), wild_ints.map(str), st.sampled_from(["nan", "inf", "1e400", "0x1", "", "1_0", "١"])
)
param_line = st.one_of(
    st.builds(lambda n, v, sep: f"{n}{sep}{v}", st.sampled_from([*NAMES, "FOO", ""]), value_token,
              st.sampled_from([" ", ",", "\t", " = ", "  "])),
    st.text(max_size=30),
)  # fmt: skip
param_text = st.lists(param_line, max_size=12).map("\n".join)


def _in_range(params: Params) -> bool:
    return all(s.low <= params[s.name] <= s.high and math.isfinite(params[s.name]) for s in params.specs)


@fuzz_settings(300)
@given(text=st.one_of(param_text, st.text(max_size=200)))
def test_any_parameter_text_loads_values_in_range_and_one_line_problems(text):
    params = Params()
    problems = params.load(text)
    assert all(one_line(p) for p in problems)
    assert _in_range(params)


@fuzz_settings(100)
@given(data=st.data())
def test_parameter_file_round_trip_keeps_every_value(data):
    params = Params()
    for spec in data.draw(st.lists(st.sampled_from(SPECS), unique_by=lambda s: s.name, max_size=10)):
        if spec.is_int:
            value = data.draw(st.integers(int(spec.low), int(spec.high)))
        else:
            value = data.draw(st.floats(spec.low, spec.high))
        params.set(spec.name, value)
    back = Params()
    assert back.load(params.dump()) == []
    assert [back[n] for n in NAMES] == [params[n] for n in NAMES]


def _params_from_file(tmp_path, data: bytes) -> tuple[Params, list[str]]:
    path = tmp_path / "params.parm"
    path.write_bytes(data)
    warnings: list[str] = []
    params = build_params(VehicleConfig(param_path=path), None, warnings.append)
    return params, warnings


@fuzz_settings(40)
@given(text=param_text)
def test_any_text_parameter_file_starts_the_vehicle_with_warnings(tmp_path, text):
    params, warnings = _params_from_file(tmp_path, text.encode())
    assert _in_range(params) and all(one_line(w) for w in warnings)


@fuzz_settings(40)
@given(data=st.binary(min_size=1, max_size=200))
def test_any_bytes_parameter_file_starts_the_vehicle_with_warnings(tmp_path, data):
    params, warnings = _params_from_file(tmp_path, data)
    assert _in_range(params) and all(one_line(w) for w in warnings)


# ---------------------------------------------------------------- mission file

FIELDS = ["seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z"]  # fmt: skip
item_dict = st.fixed_dictionaries(
    {},
    optional={
        k: st.one_of(st.none(), wild_floats, wild_ints, st.sampled_from([16, 3, 0, 1]), json_values)
        for k in FIELDS
    },
)
mission_doc = st.one_of(
    st.fixed_dictionaries(
        {
            "format": st.just("cropwing-mission-1"),
            "items": st.one_of(st.lists(item_dict, max_size=5), json_values),
        }
    ),
    json_values,
)


def _json_text(doc) -> str:
    return json.dumps(doc)  # Infinity / NaN as Python's json writes and reads them


def _store_from(tmp_path, data: bytes) -> tuple[MissionStore, str]:
    path = tmp_path / "mission.json"
    path.write_bytes(data)
    store = MissionStore(path)
    return store, store.load()


@fuzz_settings(200)
@given(data=st.one_of(mission_doc.map(lambda d: _json_text(d).encode()), st.binary(max_size=200)))
def test_any_mission_file_loads_a_checked_mission_or_gives_one_reason(tmp_path, data):
    store, problem = _store_from(tmp_path, data)
    if problem:
        assert one_line(problem) and store.items == () and store.version == 0
    else:
        assert store.version == 1  # the file exists, so a silent load is a loaded (checked) mission


@st.composite
def missions(draw):
    n = draw(st.integers(1, 6))
    out = []
    for seq in range(n):
        out.append(
            MissionItem(
                seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_CMD_NAV_WAYPOINT, 1 if seq == 0 else 0, 1,
                draw(st.floats(0, 60)), draw(st.floats(0, 100)), 0.0, math.nan,
                draw(st.integers(1, 900_000_000)), draw(st.integers(-1_800_000_000, -1)),
                draw(st.floats(10, 500)),
            )
        )  # fmt: skip
    return out


@fuzz_settings(60)
@given(items=missions())
def test_mission_file_round_trip_keeps_every_item(tmp_path, items):
    path = tmp_path / "mission.json"
    MissionStore(path).replace(items)
    back = MissionStore(path)
    assert back.load() == ""
    assert [m.to_dict() for m in back.items] == [m.to_dict() for m in items]
