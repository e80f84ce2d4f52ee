"""The scripting client through the lossy radio (:mod:`gcs.radio`) against a real autopilot: mission
upload and download of the default survey and parameter sets at 30 % loss each way, 5 % duplicates
and 50-300 ms jitter (seeded) must succeed with the content intact and report the true outcome."""

import math

import pytest

from gcs.client import VehicleError, connect
from gcs.mission_source import load
from gcs.radio import RadioProxy, RadioSettings
from tests.gcs.gcs_testutil import plantless_autopilot

BAD_RADIO = RadioSettings(loss=0.30, dup=0.05, jitter_s=(0.05, 0.30))


@pytest.fixture
def vehicle_port(tmp_path):
    """A real `cropwing autopilot` without a plant, its GCS link on a free port."""
    with plantless_autopilot(tmp_path, "gcs") as port:
        yield port


def _through_radio(port: int, seed: int):
    return RadioProxy(("127.0.0.1", 0), ("127.0.0.1", port), BAD_RADIO, seed)


@pytest.mark.parametrize("seed", [3, 11])
def test_survey_upload_and_download_at_30_percent_loss(vehicle_port, seed):
    items = load(None, None).items
    assert len(items) > 100  # the default survey (107 items, more with take-off and landing)
    with _through_radio(vehicle_port, seed) as radio:
        with connect(f"udpout:127.0.0.1:{radio.address[1]}", timeout=30) as vehicle:
            vehicle.upload_mission(items)
            back = vehicle.download_mission()
        up, down = radio.model.counters["up"], radio.model.counters["down"]
    assert [m.seq for m in back] == list(range(len(items)))
    fields = ("frame", "command", "autocontinue", "x", "y")
    assert [tuple(getattr(m, f) for f in fields) for m in back] == [
        tuple(int(getattr(i, f)) for f in fields) for i in items
    ]
    for m, i in zip(back, items, strict=True):
        for name in ("param1", "param2", "param3", "param4", "z"):
            a, b = float(getattr(m, name)), float(getattr(i, name))
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-6), (m.seq, name)
    assert up.dropped > 20 and down.dropped > 20, "the radio really lost packets both ways"
    assert up.duplicated + down.duplicated > 0, "and duplicated some"


def test_param_set_at_30_percent_loss_reports_the_true_outcome(vehicle_port):
    with _through_radio(vehicle_port, 5) as radio:
        with connect(f"udpout:127.0.0.1:{radio.address[1]}", timeout=30) as vehicle:
            for value in (9.0, 17.5, 42.0, 6.0, 11.0):
                assert vehicle.set_param("FS_GCS_TIMEOUT", value) == pytest.approx(value)
                assert vehicle.get_param("FS_GCS_TIMEOUT") == pytest.approx(value)
            # out of the parameter's range (1..120 s): the vehicle keeps 11 and says so by echoing it
            with pytest.raises(VehicleError, match=r"kept FS_GCS_TIMEOUT at 11"):
                vehicle.set_param("FS_GCS_TIMEOUT", 500.0, timeout=4.0)
            assert vehicle.get_param("FS_GCS_TIMEOUT") == pytest.approx(11.0)
            values = vehicle.list_params()
        assert values["FS_GCS_TIMEOUT"] == pytest.approx(11.0)
        assert radio.model.counters["down"].dropped > 10
