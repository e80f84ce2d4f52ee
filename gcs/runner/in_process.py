"""A flight in one process (:func:`gcs.sil.run_sil`: the plant and the autopilot's core, the HIL
frames passed in memory), configured from the same :class:`~gcs.runner.settings.Settings` as a flight
over MAVLink, so the two fly the same thing; and, as over MAVLink, it ends when the vehicle has landed
and disarmed short of its mission's end (:class:`gcs.monitor.LandingWatch`), not after ``max_sim_s``."""

from __future__ import annotations

from gcs.runner.settings import Settings


def fly_in_process(s: Settings, items: list, max_sim_s: float, seed: int | None = None):
    """Fly ``items`` in-process with ``s`` (``seed`` overrides ``s.seed``) until the mission completes,
    the vehicle crashes or lands and disarms, or ``max_sim_s`` sim seconds pass (from the ground when
    the mission has a NAV_TAKEOFF); returns the :class:`gcs.sil.SilResult`."""
    from gcs.monitor import LandingWatch
    from gcs.runner.hil import start_of
    from gcs.sil import run_sil

    watch = LandingWatch()
    seen = 0

    def landed(messages: list) -> bool:
        nonlocal seen
        for msg in messages[seen:]:
            watch.see(msg)
        seen = len(messages)
        return watch.landing is not None

    return run_sil(
        items,
        seed=s.seed if seed is None else seed,
        controller=s.controller,
        sets={**s.choice_params(), **s.params},
        airframe=s.airframe,
        disturbance=s.disturbance,
        spread=s.spread,
        wind=s.wind,
        turbulence=s.turbulence,
        artifact=s.artifact,
        max_sim_s=max_sim_s,
        home=s.home,
        battery_mah=s.battery_mah,
        start=start_of(items),  # on the ground for a mission that takes off, as over MAVLink
        until=landed,
    )
