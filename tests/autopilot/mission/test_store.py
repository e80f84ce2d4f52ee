"""The mission store: a state file of any content loads or gives a reason, never raises; a replace is
atomic (the old file or the new one, nothing in between)."""

from __future__ import annotations

import json

import pytest

from autopilot.mission.store import MissionStore
from tests.autopilot.mission_items import wp


@pytest.mark.parametrize(
    "content",
    [
        b"\xff\xfe\x00garbage\x80\x81",  # binary
        b'{"format": "cropwing-mission-1", "items": [{"seq": 0',  # truncated by a kill
        b"[1, 2, 3]",  # JSON of the wrong shape
        b'{"items": [{"seq": "x"}]}',  # wrong field types
        b"",
    ],
)
def test_a_broken_mission_file_gives_a_reason_and_an_empty_mission(tmp_path, content):
    path = tmp_path / "mission.json"
    path.write_bytes(content)
    store = MissionStore(path)
    reason = store.load()
    assert reason.startswith("mission file") and str(path) in reason
    assert store.items == ()


def test_a_directory_in_place_of_the_file_gives_a_reason(tmp_path):
    (tmp_path / "mission.json").mkdir()
    assert "unreadable" in MissionStore(tmp_path / "mission.json").load()


def test_replace_persists_and_leaves_no_temporary_file(tmp_path):
    path = tmp_path / "state" / "mission.json"
    items = [wp(0, 100.0, 0.0), wp(1, 200.0, 50.0)]
    MissionStore(path).replace(items)
    assert sorted(p.name for p in path.parent.iterdir()) == ["mission.json"]
    assert json.loads(path.read_text())["format"] == "cropwing-mission-1"
    again = MissionStore(path)
    assert again.load() == "" and all(a.same_as(b) for a, b in zip(again.items, items, strict=True))
