"""The autopilot's I/O shell: one selector over the GCS links and the plant link.

Everything with a decision in it lives in the vehicle core, :class:`autopilot.vehicle.Vehicle` and
the stages it composes (when a tick is answered: armed, so an airborne start is parked in time until
armed; when the plant counts as lost); this loop only moves bytes and reads the clocks.

A reboot (PREFLIGHT_REBOOT_SHUTDOWN accepted by the core, autopilot/restart.py) is the one thing the
loop does besides: once the COMMAND_ACK is out it builds a new core with ``rebuild`` (the composition
root, autopilot/build.py, from the same configuration and state files, as a restart after a kill
reads them) and runs it over the same GCS links and plant connection, which stay open. The plant's
last tick, if still unanswered (the plant is held while disarmed), goes to the new core at once, so it
has its first fix without waiting for the plant to send the tick again.
"""

from __future__ import annotations

import selectors
import time
from collections import deque
from collections.abc import Callable

from autopilot.build import BuildError
from autopilot.commander import PlantVerdict
from autopilot.link.mavconn import MavConn, TlogFile, new_codec
from autopilot.mavlink.plant import PlantLink, PlantTick
from autopilot.vehicle import RECORD_LINK, Out, Vehicle

POLL_S = 0.005  # wall time between telemetry/failsafe polls
IDLE_SELECT_S = 0.02
PLANT_HEARTBEAT_S = 1.0
TLOG_FLUSH_S = 1.0  # the tlog is an onboard log ground stations download while it grows


class Loop:
    """Runs ``vehicle`` over ``links`` (MavConn per GCS link, index = link id) and ``plant``.
    ``rebuild() -> Vehicle``: a new core for a reboot (None: a reboot the core accepts is not carried
    out; the core goes on)."""

    def __init__(
        self,
        vehicle: Vehicle,
        links: list[MavConn],
        plant: PlantLink,
        tlog: TlogFile | None = None,
        clock=time.monotonic,
        unix_clock=time.time,
        rebuild: Callable[[], Vehicle] | None = None,
    ) -> None:
        self.vehicle = vehicle
        self._rebuild = rebuild
        self._unanswered: PlantTick | None = None  # the plant's last tick, until it is answered
        self.links = links
        self.plant = plant
        self.tlog = tlog
        self._clock = clock
        self._t0 = clock()
        self._unix0 = unix_clock()
        self._sel = selectors.DefaultSelector()
        self._registered: dict[int, object] = {}
        self._last_poll = -1.0
        self._last_plant_hb = -1.0
        self._last_tlog_flush = 0.0
        self._tlog_codec = new_codec() if tlog is not None else None
        self.stopping = False
        #: per answered tick: (link s, navigation/guidance s, control s) on the wall clock
        self.tick_times: deque[tuple[float, float, float]] = deque(maxlen=200_000)
        self._rx_s = 0.0

    def wall(self) -> float:
        return self._clock() - self._t0

    def _tlog_us(self) -> int:
        # stamped on the autopilot's clock (HIL time) from the start's unix time: a fast run's tlog
        # reads like the real-time flight it simulates
        return int((self._unix0 + self.vehicle.time_s) * 1e6)

    # -- sending ------------------------------------------------------------------------------
    def dispatch(self, outs: list[Out], wall_s: float) -> None:
        for out in outs:
            if out.msg is None:
                continue
            if out.link == RECORD_LINK:
                self._record(out.msg)
                continue
            if out.link is None:
                for conn in self.links:
                    conn.broadcast(conn.encode(out.msg), wall_s)
                self._record(out.msg)
                continue
            conn = self.links[out.link]
            data = conn.encode(out.msg)
            if out.addr is None:
                conn.broadcast(data, wall_s)
            else:
                conn.send(out.addr, data)
                self._record(out.msg)

    def _record(self, msg, raw: bytes | None = None) -> None:
        if self.tlog is None:
            return
        self.tlog.write(self._tlog_us(), raw if raw is not None else bytes(msg.pack(self._tlog_codec)))

    # -- the loop -----------------------------------------------------------------------------
    def _sync_selector(self) -> None:
        want: dict[int, object] = {}
        for index, conn in enumerate(self.links):
            socks = conn.transport.sockets() if hasattr(conn.transport, "sockets") else [conn.transport]
            for s in socks:
                want[s.fileno()] = ("gcs", index)
        fd = self.plant.fileno()
        if self.plant.connected and fd >= 0:
            want[fd] = ("plant", None)
        for fd in list(self._registered):
            if fd not in want or self._registered[fd] != want[fd]:
                try:
                    self._sel.unregister(fd)
                except (KeyError, ValueError, OSError):
                    pass
                del self._registered[fd]
        for fd, data in want.items():
            if fd not in self._registered and fd >= 0:
                self._sel.register(fd, selectors.EVENT_READ, data)
                self._registered[fd] = data

    def run_once(self) -> None:
        wall = self.wall()
        if self.plant.maintain(wall):
            self.vehicle.plant_connected(wall)
            self._last_plant_hb = -1.0
            self._plant_heartbeat(wall)
        self._sync_selector()
        timeout = 0.0 if self.vehicle.answer_due else IDLE_SELECT_S
        events = self._sel.select(min(timeout, POLL_S))
        wall = self.wall()
        for key, _ in events:
            kind, index = key.data
            if kind == "plant":
                self._plant_rx(wall)
            else:
                conn = self.links[index]
                for peer, msg, raw in conn.recv(wall):
                    self._record(msg, raw)
                    self.dispatch(self.vehicle.handle(index, peer, msg, wall), wall)
                    if self.vehicle.reboot_requested:
                        self._reboot(wall)  # its COMMAND_ACK went out just above
        self._answer_pending(wall)
        if wall - self._last_poll >= POLL_S:
            self._last_poll = wall
            self.dispatch(self.vehicle.poll(wall), wall)
            if self.tlog is not None and wall - self._last_tlog_flush >= TLOG_FLUSH_S:
                self._last_tlog_flush = wall
                self.tlog.flush()
            if self.plant.connected:
                self._plant_heartbeat(wall)
                verdict, outs = self.vehicle.check_plant(wall)
                self.dispatch(outs, wall)
                if verdict is PlantVerdict.NOT_A_PLANT:
                    self.plant.close()

    def _plant_rx(self, wall: float) -> None:
        t0 = self._clock()
        data, ticks, lost = self.plant.recv(wall, self._tlog_us())
        self._rx_s = self._clock() - t0
        if lost:
            self.dispatch(self.vehicle.plant_lost(), wall)
            return
        if data:
            self.dispatch(self.vehicle.plant_heard(len(ticks), wall), wall)
        for tick in ticks:
            self._unanswered = tick
            self.dispatch(self.vehicle.observe(tick), wall)
            self._answer_pending(wall)

    def _answer_pending(self, wall: float) -> None:
        if not self.vehicle.answer_due:
            return
        t0 = self._clock()
        self.vehicle.guide()
        t1 = self._clock()
        answer, outs = self.vehicle.actuate()
        t2 = self._clock()
        self.plant.send(answer, self._tlog_us())
        self._unanswered = None
        t3 = self._clock()
        self.tick_times.append((self._rx_s + t3 - t2, t1 - t0, t2 - t1))
        self._rx_s = 0.0
        if outs:
            self.dispatch(outs, wall)
        if self.tlog is not None:
            # the recording follows HIL time tick by tick, however fast the run
            self.dispatch(self.vehicle.poll_streams([RECORD_LINK], wall), wall)

    def _reboot(self, wall: float) -> None:
        """Replace the core by a new one from ``rebuild`` over the open links and plant connection."""
        old = self.vehicle
        old.reboot_requested = False
        if self._rebuild is None:
            return
        try:
            fresh = self._rebuild()
        except BuildError as exc:  # the old core flies on, and says why
            old.statustext(f"Reboot failed: {exc}")
            self.dispatch(old.poll_streams([], wall), wall)
            return
        self.vehicle = fresh
        if self.plant.connected:
            fresh.plant_connected(wall)
            self._last_plant_hb = -1.0
        self.dispatch(fresh.booted("Initialising: parameters, mission, fence and rally kept"), wall)
        tick, self._unanswered = self._unanswered, None
        if tick is not None and self.plant.connected:
            self.dispatch(fresh.plant_heard(1, wall), wall)
            self._unanswered = tick
            self.dispatch(fresh.observe(tick), wall)
            self._answer_pending(wall)

    def _plant_heartbeat(self, wall: float) -> None:
        if wall - self._last_plant_hb < PLANT_HEARTBEAT_S:
            return
        self._last_plant_hb = wall
        self.plant.send(self.vehicle.heartbeat(), self._tlog_us())

    def run(self) -> None:
        while not self.stopping:
            self.run_once()

    def timing_summary(self) -> str:
        """One line: ticks and the median / p99 wall time per tick of link, guidance and control (us)."""
        import numpy as np

        if not self.tick_times:
            return "timing ticks=0"
        t = np.array(self.tick_times) * 1e6
        parts = [f"timing ticks={len(t)}"]
        for index, name in enumerate(("link", "guidance", "control")):
            parts.append(
                f"{name}_us_median={np.median(t[:, index]):.1f} {name}_us_p99="
                f"{np.percentile(t[:, index], 99):.1f}"
            )
        return " ".join(parts)

    def close(self) -> None:
        for conn in self.links:
            conn.close()
        self.plant.close()
        if self.tlog is not None:
            self.tlog.close()
