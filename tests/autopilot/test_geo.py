"""LocalFrame: the home NED frame against pymap3d."""

from __future__ import annotations

import pymap3d
import pytest

from autopilot.geo import LocalFrame


def test_local_frame_matches_pymap3d():
    frame = LocalFrame(45.3721585, 8.2915845, 130.0)
    for lat, lon, alt in [(45.3734, 8.2941, 230.0), (45.36, 8.28, 100.0), (45.40, 8.33, 900.0)]:
        ours = frame.to_ned(lat, lon, alt)
        ref = pymap3d.geodetic2ned(lat, lon, alt, frame.lat_deg, frame.lon_deg, frame.alt_m)
        assert ours == pytest.approx(tuple(float(v) for v in ref), abs=1e-5)
    n, e, d = frame.to_ned(*frame.to_geodetic(120.0, -40.0, -100.0))
    assert (n, e, d) == pytest.approx((120.0, -40.0, -100.0), abs=1e-6)
