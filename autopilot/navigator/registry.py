"""The navigator's modes, one module each, registered by name. A new mode is one new module (a
:class:`~autopilot.navigator.base.NavMode` with its mode ``number``) plus one line below."""

from __future__ import annotations

from autopilot.navigator.auto import AutoMode
from autopilot.navigator.course_hold import FbwaMode, ManualMode
from autopilot.navigator.guided import GuidedMode
from autopilot.navigator.land import LandMode
from autopilot.navigator.loiter import LoiterMode
from autopilot.navigator.rtl import RtlMode
from autopilot.navigator.takeoff import TakeoffMode
from autopilot.registry import Registry

MODES: Registry = Registry("navigator mode")
MODES.register("manual", ManualMode)
MODES.register("fbwa", FbwaMode)
MODES.register("auto", AutoMode)
MODES.register("rtl", RtlMode)
MODES.register("loiter", LoiterMode)
MODES.register("takeoff", TakeoffMode)
MODES.register("guided", GuidedMode)
MODES.register("land", LandMode)
