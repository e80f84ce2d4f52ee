"""Parameters: ranges, types and the file round trip."""

from __future__ import annotations

import pytest

from autopilot.params import ParamError, Params


def test_params_ranges_and_file_round_trip():
    p = Params()
    assert p.set("WP_RADIUS", 25) == 25.0
    with pytest.raises(ParamError, match="WP_RADIUS.*5000"):
        p.set("WP_RADIUS", 5000)
    with pytest.raises(ParamError, match="integer"):
        p.set("CTRL_TYPE", 1.5)
    with pytest.raises(ParamError, match="NOPE"):
        p.set("NOPE", 1)
    q = Params()
    problems = q.load(p.dump() + "GARBAGE\nFS_GCS_TIMEOUT 9999\n")
    assert q["WP_RADIUS"] == 25.0 and len(problems) == 2 and q["FS_GCS_TIMEOUT"] == 5.0
