"""A vehicle core built by the composition root and fed a synthetic aircraft, in process (no sockets)."""

from __future__ import annotations

import math

from autopilot.build import VehicleConfig, build_vehicle
from autopilot.estimator import TruthSample
from autopilot.mavlink.plant import PlantTick
from mavwire.dialect import mav
from mavwire.mission import MissionItem

HOME = (45.0, 8.0, 200.0)  # the first fix: lat, lon deg, alt m AMSL (home is HOME_AGL below it)


class Wire:
    """Packs messages as a GCS (255/190) and parses them back, as the vehicle receives them."""

    def __init__(self) -> None:
        self._enc = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self._dec = mav.MAVLink(None)

    def __call__(self, msg):
        return self._dec.parse_buffer(bytes(msg.pack(self._enc)))[0]


class Flight:
    """A vehicle core fed a synthetic aircraft flying at 13.5 m/s on ``course_rad``."""

    def __init__(self, **config) -> None:
        self.vehicle = build_vehicle(VehicleConfig(controller="pid", **config))
        self.wire = Wire()
        self.sent: list = []
        self.t = 0.0
        self.north = self.east = 0.0
        self.tick()

    def tick(self, course_rad: float = 0.0) -> None:
        v = self.vehicle
        if v.frame is None:
            lat, lon, alt = HOME
        else:
            lat, lon, alt = v.frame.to_geodetic(self.north, self.east, -100.0)
        vel = (13.5 * math.cos(course_rad), 13.5 * math.sin(course_rad), 0.0)
        truth = TruthSample(self.t, (1.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, lat, lon, alt, vel, 13.5)
        self._out(v.plant_heard(1, self.t))
        self._out(v.observe(PlantTick(int(self.t * 1e6), truth, None)))
        if v.answer_due:
            v.guide()
            _, outs = v.actuate()
            self._out(outs)
        self.t += 0.05
        self.north += vel[0] * 0.05
        self.east += vel[1] * 0.05

    def send(self, msg) -> None:
        self._out(self.vehicle.handle(0, "gcs", self.wire(msg), self.t))

    def _out(self, outs) -> None:
        self.sent += [out.msg for out in outs]

    def arm(self) -> None:
        self.send(
            mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        )
        assert self.vehicle.commander.armed

    def upload(self, items: list[MissionItem]) -> int:
        """Upload ``items``; the MISSION_ACK result."""
        self.send(mav.MAVLink_mission_count_message(1, 1, len(items), 0))
        for it in items:
            self.send(it.to_message(1, 1))
        return [m for m in self.sent if m.get_type() == "MISSION_ACK"][-1].type
