"""Regenerate the golden telemetry files of tests/gcs/test_golden.py from one `cropwing fly` run.

    python tests/data/make_golden.py

Run it after an intended change of the autopilot's or the report's behaviour, look at the diff of
fly_summary.json, and commit the files. It writes, beside this script:
- fly_gcs.tlog, fly_survey.json, fly_summary.json: the GCS telemetry of the flight (the autopilot's
  vehicle.tlog, which the live summary is computed from), its survey and the live summary that
  `cropwing replay` must reproduce;
- plant_link.tlog (the first PLANT_SECONDS of the plant link) and mission.waypoints: the sensor
  stream and mission that, fed back into the autopilot's core, must give the recorded actuator
  answers bit for bit.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent
PLANT_SECONDS = 30.0


def main() -> int:
    from gcs.tlog import TlogWriter, read_tlog

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "fly"
        subprocess.run(
            [sys.executable, "-m", "gcs.cli", "fly", "--out", str(out), "--json"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        # the summary `fly` prints is computed from the autopilot's own record of its GCS telemetry
        # (lockstep, lossless); the ground side's flight.tlog may miss datagrams on a loaded machine
        onboard = out / "vehicle.tlog"
        shutil.copy(onboard if onboard.is_file() else out / "flight.tlog", HERE / "fly_gcs.tlog")
        shutil.copy(out / "survey.json", HERE / "fly_survey.json")
        shutil.copy(out / "summary.json", HERE / "fly_summary.json")
        shutil.copy(out / "mission.waypoints", HERE / "mission.waypoints")
        with TlogWriter(HERE / "plant_link.tlog") as log:
            for msg in read_tlog(out / "plant.tlog"):
                if getattr(msg, "time_usec", 0) >= PLANT_SECONDS * 1e6:
                    break
                log.write(int(msg._timestamp * 1e6), msg.get_msgbuf())
    return 0


if __name__ == "__main__":
    sys.exit(main())
