"""The x - z figure (gcs/report/tube_plot.py) from a real in-process flight: the vehicle core logs
DEBUG_FLOAT_ARRAY XZ_LON / XZ_LAT at every compared MPC tick (autopilot/control/figures.py), the
report reads them back from the MAVLink bytes and draws one panel per state against +-h_F."""

import numpy as np
import pytest

from autopilot.control.factory import make_controller
from autopilot.control.registry import VARIANTS
from gcs import mission_source
from gcs.report.plots import plt
from gcs.report.telemetry import extract, named_value_name
from gcs.report.tube_plot import STATE_LABELS, tube_errors, tube_figure
from gcs.sil import run_sil

SIM_S = 20.0


@pytest.fixture(scope="module")
def source():
    return mission_source.load(None, None, None, (0.0, 0.0, 0.0))


def test_the_trmpc_flight_writes_one_panel_per_state_against_the_tube(source, tmp_path):
    paper = VARIANTS.code("paper")
    sil = run_sil(source.items, seed=1, controller="trmpc", sets={"CTRL_VARIANT": paper}, max_sim_s=SIM_S)
    flight = extract(sil.messages)
    assert set(flight.tube_errors) == {"lon", "lat"}
    # the bounds on the wire are the variant's own tube (paper: the mRPI F's support)
    art = make_controller("trmpc", variant="paper").artifact
    assert flight.tube_errors["lon"]["bound"] == pytest.approx(art.lon.f_support, rel=1e-6)
    assert flight.tube_errors["lat"]["bound"] == pytest.approx(art.lat.f_support, rel=1e-6)
    lon = flight.tube_errors["lon"]
    # one sample per compared MPC tick (10 Hz), none twice
    assert len(lon["t"]) >= 0.9 * SIM_S / 0.1 and np.all(np.diff(lon["t"]) > 0)
    assert lon["error"].shape == (len(lon["t"]), 5)
    # the samples are the ticks the autopilot compared: the first N of them (N = TUBE_NLON of its
    # last figures report) hold as many inside on every state as it counted contained
    last = {}
    for m in sil.messages:
        if m.get_type() == "NAMED_VALUE_FLOAT":
            last[named_value_name(m)] = m.value
    n = int(last["TUBE_NLON"])
    assert 0 < n <= len(lon["t"])
    inside = np.all(np.abs(lon["error"][:n]) <= lon["bound"], axis=1)
    assert abs(int(inside.sum()) - round(last["TUBE_LON"] * n)) <= 2  # float32 on the wire
    path = tube_errors(flight, tmp_path / "tube.png", "test")
    assert path == tmp_path / "tube.png" and path.stat().st_size > 10_000
    fig = tube_figure(flight, "test")
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == len(STATE_LABELS["lon"]) + len(STATE_LABELS["lat"]) == 9
    titles = [ax.get_title() for ax in visible]
    assert titles[0].startswith("lon u [m/s]: inside") and titles[-1].startswith("lat phi [rad]: inside")
    plt.close(fig)


def test_a_pid_flight_has_no_tube_figure(source, tmp_path):
    sil = run_sil(source.items, seed=1, controller="pid", max_sim_s=5.0)
    flight = extract(sil.messages)
    assert flight.tube_errors == {}
    assert tube_errors(flight, tmp_path / "tube.png", "test") is None
    assert not (tmp_path / "tube.png").exists()
