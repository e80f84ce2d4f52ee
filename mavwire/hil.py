"""HIL_ACTUATOR_CONTROLS channel layout of the plant link (docs/hil-link.md).

``controls[ELEVON_RIGHT]`` and ``controls[ELEVON_LEFT]`` carry each elevon's deflection divided by
:data:`SURFACE_FULL_SCALE_RAD` (so +-1 is +-25 deg, trailing edge down positive); ``controls[THROTTLE]``
carries throttle 0..1. Both ends of the link scale with these, so they cannot drift apart.
"""

from __future__ import annotations

import math

ELEVON_RIGHT, ELEVON_LEFT, THROTTLE = 0, 1, 3
SURFACE_FULL_SCALE_RAD = math.radians(25.0)
