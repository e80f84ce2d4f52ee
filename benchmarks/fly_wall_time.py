"""Wall time of `cropwing fly` on the default survey (target: under 2 minutes on 2 cores), against
the same flight in-process (SIL, no processes and no MAVLink transport) as the baseline measured in
the same run. Also the report's cost: `cropwing replay` of the flight's tlog.

    python benchmarks/fly_wall_time.py [--runs 3]

Prints median and p99 (s) of each and the ratios fly / SIL and replay / fly.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=3)
    runs = p.parse_args().runs
    from gcs.mission_source import load
    from gcs.sil import run_sil

    items = load(None, None).items
    sil = [_timed(lambda: run_sil(items)) for _ in range(runs)]
    fly, replay = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            out = Path(tmp) / f"fly{i}"
            fly.append(
                _timed(
                    lambda out=out: subprocess.run(
                        [sys.executable, "-m", "gcs.cli", "fly", "--out", str(out), "--json"],
                        check=True,
                        stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL,
                    )
                )
            )
            replay.append(
                _timed(
                    lambda out=out: subprocess.run(
                        [sys.executable, "-m", "gcs.cli", "replay", str(out / "flight.tlog"), "--json"],
                        check=True,
                        stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL,
                    )
                )
            )
    for name, values in (
        ("SIL in-process (baseline)", sil),
        ("cropwing fly", fly),
        ("cropwing replay", replay),
    ):
        v = np.array(values)
        print(f"{name:<28} median {np.median(v):7.2f} s   p99 {np.percentile(v, 99):7.2f} s   (n={len(v)})")
    print(f"ratio fly / SIL      {np.median(fly) / np.median(sil):6.2f}")
    print(f"ratio replay / fly   {np.median(replay) / np.median(fly):6.2f}")
    print(f"target: fly under 120 s -> {'met' if np.percentile(fly, 99) < 120 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
