"""What `fly`, `compare` and `campaign` fly: ArduPilot .txt missions as missions, one field of a file of
several planned."""

import numpy as np
import pyogrio.raw
import pytest
import shapely

from gcs.mission_source import load
from gcs.planning import PlanningError

WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t-33.8688000\t151.2093000\t20.0\t1
1\t0\t3\t16\t0\t0\t0\t0\t-33.8680000\t151.2090000\t100.0\t1
2\t0\t3\t16\t0\t0\t0\t0\t-33.8670000\t151.2100000\t100.0\t1
3\t0\t0\t177\t1\t2\t0\t0\t0\t0\t0\t1
"""


def test_a_txt_waypoints_file_is_flown_as_a_mission_with_its_home(tmp_path):
    path = tmp_path / "sydney.txt"
    path.write_text(WPL)
    source = load(str(path), None)
    assert source.home == pytest.approx((-33.8688, 151.2093, 20.0))
    assert [m.command for m in source.items] == [16, 16, 177]
    assert source.items[2].param1 == 0.0  # the file's item 1 is the mission's first


def test_one_field_of_several_is_planned_by_name(tmp_path, shapes):
    rings = {
        "East": [(0, 0), (300, 0), (300, 200), (0, 200)],
        "West": [(-700, 0), (-400, 0), (-400, 150), (-700, 150)],
    }
    path = tmp_path / "farm.gpkg"
    pyogrio.raw.write(
        path,
        shapely.to_wkb(np.array([shapes.polygon(r) for r in rings.values()], dtype=object)),
        field_data=[np.array(list(rings), dtype=object)],
        fields=["name"],
        crs="EPSG:4326",
        geometry_type="Polygon",
    )
    with pytest.raises(PlanningError, match="holds 2 fields.*'East', 'West'"):
        load(str(path), None)
    west = load(str(path), None, field_name="West")
    assert west.summary["field"]["area_m2"] == pytest.approx(300 * 150, rel=1e-4)
    assert west.files and all(name.startswith("mission.") for name in west.files)
