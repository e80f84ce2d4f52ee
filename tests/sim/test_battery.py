"""The plant's battery (sim/battery.py) and its power module on the HIL link: the pack's physics
(sag under load, monotone discharge, the MH850's endurance at cruise from its own trim), the flat
pack's consequence in the plant, the determinism of the discharge, BATTERY_STATUS in the tick bytes
and `cropwing sim --battery-mah`."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.plant import TickAssembler
from sim.airframe import AirframeError, available_airframes, load_airframe, parse_airframe
from sim.battery import OCV_CURVE, Battery, cell_ocv, endurance_s, ideal_power_w
from sim.hil import Lockstep
from sim.plant import Plant, PlantConfig


def _cruise_power_w(name: str = "mh850", airspeed: float = 13.5) -> float:
    """Electrical power (W) of level trim at ``airspeed`` (100 m over the default home, still air):
    the trim's thrust and density through the airframe's pack model."""
    return Plant(load_airframe(name), PlantConfig(airspeed=airspeed)).power_demand_w


def test_open_circuit_voltage_rises_with_charge_and_spans_a_lipo_cell():
    socs = [i / 100 for i in range(101)]
    volts = [cell_ocv(s) for s in socs]
    assert all(b > a for a, b in zip(volts, volts[1:], strict=False))
    assert volts[0] == pytest.approx(3.30) and volts[-1] == pytest.approx(4.20)
    assert cell_ocv(-1.0) == volts[0] and cell_ocv(2.0) == volts[-1]
    assert [cell_ocv(s) for s, _ in OCV_CURVE] == pytest.approx([v for _, v in OCV_CURVE])


def test_voltage_sags_under_load_by_the_internal_resistance():
    spec = load_airframe("mh850").battery
    pack = Battery(spec)
    ocv = spec.cells * cell_ocv(1.0)
    previous = ocv
    for power in (10.0, 100.0, 200.0, 400.0):
        current, volts = pack.load(power)
        assert current * volts == pytest.approx(power, rel=1e-9)  # the load delivered
        assert volts == pytest.approx(ocv - current * spec.resistance_ohm, rel=1e-12)
        assert volts < previous  # more load, more sag
        previous = volts
    # beyond the pack's maximum power it delivers that maximum, at half its open-circuit voltage
    current, volts = pack.load(1e6)
    assert volts == pytest.approx(ocv / 2) and current == pytest.approx(ocv / (2 * spec.resistance_ohm))


def test_discharge_is_monotone_and_ends_flat_at_the_capacity():
    spec = load_airframe("mh850").battery.with_capacity(100.0)
    pack = Battery(spec)
    readings = []
    while not pack.flat:
        pack.step(80.0, 1.0)
        readings.append(pack.reading())
    volts = [r.voltage_v for r in readings]
    used = [r.consumed_mah for r in readings]
    assert all(b < a for a, b in zip(volts, volts[1:], strict=False))
    assert all(b > a for a, b in zip(used, used[1:], strict=False))
    assert all(b.consumed_wh > a.consumed_wh for a, b in zip(readings, readings[1:], strict=False))
    last = readings[-1]
    assert last.flat and (last.consumed_mah >= 100.0 or last.voltage_v < spec.cutoff_v)
    # the charge drawn is the current integrated: 80 W at 13..17 V is 4.7..6.2 A
    assert 100.0 / (6.2 / 3.6) <= len(readings) <= 100.0 / (4.7 / 3.6) + 1


def test_power_follows_thrust_and_a_windmilling_propeller_draws_nothing():
    assert ideal_power_w(0.0, 13.5, 1.2, 0.025) == 0.0
    assert ideal_power_w(-1.0, 13.5, 1.2, 0.025) == 0.0
    # static thrust costs the momentum-theory power T^1.5 / sqrt(2 rho A)
    assert ideal_power_w(9.0, 0.0, 1.2, 0.025) == pytest.approx(9.0**1.5 / math.sqrt(2 * 1.2 * 0.025))
    # in flight at least the thrust power, and more thrust costs more
    assert ideal_power_w(3.0, 13.5, 1.2, 0.025) > 3.0 * 13.5
    assert ideal_power_w(4.0, 13.5, 1.2, 0.025) > ideal_power_w(3.0, 13.5, 1.2, 0.025)


def test_mh850_flies_about_45_minutes_at_cruise_in_still_air():
    power = _cruise_power_w("mh850")
    minutes = endurance_s(load_airframe("mh850").battery, power) / 60.0
    assert 60.0 < power < 120.0, power
    assert 42.0 <= minutes <= 48.0, minutes


@pytest.mark.parametrize("name", available_airframes())
def test_every_bundled_airframe_has_a_pack_lasting_plausibly_at_cruise(name):
    af = load_airframe(name)
    assert af.battery is not None
    speed = {"mh850": 13.5, "aerosonde": 25.0, "zagi": 13.5}[name]
    hours = endurance_s(af.battery, _cruise_power_w(name, speed), dt_s=10.0) / 3600.0
    assert 0.25 < hours < 12.0, (name, hours)


def test_battery_table_is_checked_like_every_other_field():
    from sim.airframe import AIRFRAME_DIR

    raw = (AIRFRAME_DIR / "mh850.toml").read_text()
    with pytest.raises(AirframeError, match="battery.cells"):
        parse_airframe(raw.replace("cells = 4", "cells = 4.5"), "x.toml")
    with pytest.raises(AirframeError, match="battery.capacity_mah"):
        parse_airframe(raw.replace("capacity_mah = 4300", "capacity_mah = -1"), "x.toml")
    with pytest.raises(AirframeError, match="unknown field battery.capacity_ah"):
        parse_airframe(raw.replace("capacity_mah", "capacity_ah"), "x.toml")
    without = raw.split("[battery]")[0]
    assert parse_airframe(without, "x.toml").battery is None
    assert load_airframe("mh850").battery.capacity_mah == 4300


def _fly(plant: Plant, seconds: float) -> None:
    tr = plant.trim
    for _ in range(round(seconds / 0.05)):
        plant.step(tr.elevon_right, tr.elevon_left, tr.throttle, 0.05, armed=True)


def test_plant_discharge_is_deterministic_and_follows_the_throttle():
    a = Plant(load_airframe("mh850"), PlantConfig(seed=3, disturbance="paper", spread=0.1))
    b = Plant(load_airframe("mh850"), PlantConfig(seed=3, disturbance="paper", spread=0.1))
    _fly(a, 20.0)
    _fly(b, 20.0)
    assert a.battery_reading == b.battery_reading
    r = a.battery_reading
    # 20 s at about 86 W
    assert 20.0 * 70.0 / 3600.0 < r.consumed_wh < 20.0 * 100.0 / 3600.0
    idle = Plant(load_airframe("mh850"), PlantConfig(seed=3))
    for _ in range(400):
        idle.step(0.0, 0.0, 0.0, 0.05)
    avionics = load_airframe("mh850").battery.avionics_w
    assert idle.battery_reading.consumed_wh == pytest.approx(20.0 * avionics / 3600.0, rel=0.02)


def test_a_flat_pack_gives_the_throttle_no_thrust():
    plant = Plant(load_airframe("mh850"), PlantConfig(seed=1, battery_mah=20.0))
    tr = plant.trim
    steps = 0
    while not plant.battery_reading.flat:
        plant.step(tr.elevon_right, tr.elevon_left, 1.0, 0.05, armed=True)
        steps += 1
        assert steps < 2000
    assert 4.5 < steps * 0.05 < 9.0  # 20 mAh = 72 A s at 8..16 A of full throttle
    truth = plant.step(tr.elevon_right, tr.elevon_left, 1.0, 0.05, armed=True)
    assert truth.throttle == 0.0 and plant.thrust_n < 0.0  # windmilling: drag, not thrust
    before = plant.battery_reading.consumed_mah
    plant.step(tr.elevon_right, tr.elevon_left, 1.0, 1.0, armed=True)
    used = plant.battery_reading.consumed_mah - before
    avionics_mah = 1.0 * plant.battery.spec.avionics_w / plant.battery_reading.voltage_v / 3.6
    assert used == pytest.approx(avionics_mah, rel=0.05)


def test_battery_status_rides_the_tick_and_the_autopilot_reads_it():
    plant = Plant(load_airframe("mh850"), PlantConfig(seed=1, battery_mah=2000.0))
    _fly(plant, 10.0)
    data = Lockstep(plant).make_tick()
    msgs = mavlink.MAVLink(None).parse_buffer(data)
    kinds = [m.get_type() for m in msgs]
    assert kinds == ["HIL_GPS", "BATTERY_STATUS", "HIL_STATE_QUATERNION", "HIL_SENSOR"]
    status = msgs[1]
    r = plant.battery_reading
    assert status.voltages[0] == round(r.voltage_v * 1000) and set(status.voltages[1:]) == {65535}
    assert status.current_battery == round(r.current_a * 100)
    assert status.current_consumed == round(r.consumed_mah)
    assert status.energy_consumed == round(r.consumed_wh * 36)
    assert status.battery_remaining == round(100 * (1 - r.consumed_mah / 2000.0))
    (tick,) = TickAssembler().feed(data)
    assert tick.battery.voltage_v == pytest.approx(r.voltage_v, abs=1e-3)
    assert tick.battery.current_a == pytest.approx(r.current_a, abs=0.01)
    assert tick.battery.consumed_mah == round(r.consumed_mah)
    # a tick without a fix carries none (the module reports at 10 Hz, with HIL_GPS)
    plant.step(0.0, 0.0, 0.5, 0.05, armed=True)
    (tick,) = TickAssembler().feed(Lockstep(plant).make_tick())
    assert tick.battery is None and tick.gps is None


def test_an_airframe_without_a_battery_sends_no_battery_status(tmp_path):
    from sim.airframe import AIRFRAME_DIR

    path = tmp_path / "plain.toml"
    path.write_text((AIRFRAME_DIR / "mh850.toml").read_text().split("[battery]")[0])
    plant = Plant(load_airframe(path), PlantConfig())
    assert plant.battery_reading is None
    kinds = [m.get_type() for m in mavlink.MAVLink(None).parse_buffer(Lockstep(plant).make_tick())]
    assert "BATTERY_STATUS" not in kinds
    from sim.cli import main

    assert main(["--listen", "tcp:127.0.0.1:0", "--airframe", str(path), "--battery-mah", "100"]) == 2


@pytest.mark.parametrize("value", ["0", "-5", "nan", "inf", "lots", "2000000"])
def test_sim_cli_refuses_a_bad_battery_capacity_in_one_line(capsys, value):
    from sim.cli import main

    assert main(["--listen", "tcp:127.0.0.1:0", f"--battery-mah={value}"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--battery-mah" in err and value in err


def test_plant_config_refuses_a_bad_capacity():
    with pytest.raises(ValueError, match="battery_mah"):
        PlantConfig(battery_mah=0.0).validate()


def test_the_planners_mh850_figures_are_the_sims():
    """`cropwing plan`'s energy estimate (gcs/planning/energy.py) uses the MH850's cruise power and
    pack: they must be what this model gives, or every estimate is off by the difference."""
    from gcs.planning.energy import MH850

    sim_w = _cruise_power_w("mh850", MH850.cruise_airspeed_mps)
    assert MH850.cruise_power_w == pytest.approx(sim_w, rel=0.02)
    pack = load_airframe("mh850").battery
    assert MH850.battery_wh == pytest.approx(pack.capacity_mah / 1000.0 * pack.cells * 3.7, rel=0.01)
