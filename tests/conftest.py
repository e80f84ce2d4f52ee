"""Suite-wide setup.

pymavlink fixes its wire version when `mavutil` is first imported, from the MAVLINK20 environment variable.
The project speaks MAVLink 2 throughout (docs/hil-link.md), so set it before any test module imports
pymavlink; otherwise whichever module happens to be collected first decides for the whole run.
"""

import os

os.environ["MAVLINK20"] = "1"
