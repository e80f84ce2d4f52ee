"""Fuzz and attack a real `cropwing fly` (sim and autopilot child processes over MAVLink).

Three flights of the same mission and seed:
1. baseline: no fuzz;
2. signed: ``--signing-key``, while N fuzzed frames (tests/gcs/fuzz_link.py: noise, valid-CRC frames
   with wild values, truncated and flipped frames, unsigned valid commands - mode changes, arm/disarm,
   mission clear, parameter sets -, frames signed with a wrong key, commands for other systems) go into
   an extra GCS link of the autopilot (``fly --link udpin:...``), and some into the sim's HIL port
   over more TCP connections (the sim reads them all and drops what is not the signed autopilot's,
   closing a connection that sends only garbage, which the fuzzer then opens again);
3. unsigned: no key, only valid commands addressed to other system ids.

Prints, per fuzzed flight: processes alive, mission complete, mode/arming and mission changes against
the baseline (from the autopilot's own record, vehicle.tlog), whether the plant's actuator answers
equal the baseline's bit for bit, frames sent by kind, the autopilot's per-link drop counters, the
sim's plant-side counters (connections, frames read and dropped), and wall time against the baseline's.

    nice -n 10 .venv/bin/python benchmarks/fuzz_fly.py [--frames 100000] [--seed 13] [FIELD|PLAN]
"""

from __future__ import annotations

import argparse
import difflib
import json
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.gcs.fuzz_link import (  # noqa: E402
    SIGNED_KINDS,
    UNSIGNED_KINDS,
    AttackFrames,
    blast,
    link_counts,
    plant_answers,
    sim_counts,
    start_fly,
    vehicle_changes,
)

#: share of the frames that go to the sim's HIL port instead of the GCS link
PLANT_SHARE = 0.1


@dataclass
class Fuzz:
    """What to send: ``frames`` attack frames of ``kinds`` (PLANT_SHARE of them to the plant when
    ``plant``), paced over ``spread_s`` wall seconds."""

    frames: int
    kinds: tuple[str, ...]
    plant: bool
    spread_s: float
    seed: int


def fly(out: Path, target: list[str], seed: int, key: Path | None, fuzz: Fuzz | None) -> dict:
    """One `cropwing fly`; its summary, what the fuzz sent and what the records say."""
    started = time.monotonic()
    run = start_fly(out, *target, "--seed", str(seed), signing_key=key)
    ready_at = time.monotonic()
    attack = AttackFrames(fuzz.seed, fuzz.kinds) if fuzz else None
    sent = (
        blast(run, attack, fuzz.frames, PLANT_SHARE if fuzz.plant else 0.0, fuzz.spread_s, fuzz.seed + 1)
        if fuzz
        else {}
    )
    status, summary, stderr = run.finish(timeout_s=1200)
    alive_during = run.children_stopped_alive()
    wall_s = time.monotonic() - started
    return {
        "exit": status,
        "error": stderr.strip().splitlines()[-1] if status and stderr.strip() else "",
        "summary": summary,
        "wall_s": wall_s,
        "flight_s": time.monotonic() - ready_at,
        "sent": sent,
        "kinds": dict(attack.counts) if attack else {},
        "alive": alive_during,
        "changes": vehicle_changes(out / "vehicle.tlog"),
        "answers": plant_answers(out / "plant.tlog"),
        "counts": link_counts(out / "autopilot.log"),
        "plant": sim_counts(out / "sim.log"),
    }


def differences(a: list, b: list) -> int:
    """Elements of ``b`` not matched in ``a`` in order, plus those of ``a`` missing from ``b``."""
    matcher = difflib.SequenceMatcher(a=a, b=b, autojunk=False)
    return sum(max(i2 - i1, j2 - j1) for tag, i1, i2, j1, j2 in matcher.get_opcodes() if tag != "equal")


def report(name: str, run: dict, base: dict) -> dict:
    c, b = run["changes"], base["changes"]
    # each run stops some ticks after the mission completed (when the ground side noticed): compare
    # what both flew, which includes the completion
    common = min(len(run["answers"]), len(base["answers"]))
    same_answers = common > 0 and run["answers"][:common] == base["answers"][:common]
    figures = {
        "processes_alive": run["alive"] and run["exit"] == 0,
        "fly_exit": run["exit"],
        "mission_complete": bool(run["summary"].get("mission_complete")) and c.complete,
        "mode_changes_by_fuzz": differences(b.modes, c.modes),
        "mission_changes_by_fuzz": differences(b.mission_totals, c.mission_totals),
        "param_values_sent": c.param_values - b.param_values,
        "plant_answers_identical": same_answers,
        "plant_answers_compared": common,
        "frames_gcs": run["sent"]["gcs"],
        "frames_plant_written": run["sent"]["plant_written"],
        "frames_plant_not_taken": run["sent"]["plant_refused"],
        "frames_by_kind": run["kinds"],
        "autopilot_link_counts": run["counts"],
        "plant_counts": run["plant"],
        "plant_connections_opened": run["sent"].get("plant_connections", 0),
        "wall_s": round(run["wall_s"], 1),
        "wall_vs_baseline": round(run["wall_s"] / base["wall_s"], 2),
    }
    print(f"== {name}")
    alive = "yes" if figures["processes_alive"] else "NO"
    print(f"processes alive          {alive} (fly exit {run['exit']}) {run['error']}")
    print(f"mission complete         {'yes' if figures['mission_complete'] else 'NO'}")
    print(f"mode/arming changes by fuzz {figures['mode_changes_by_fuzz']} (baseline sequence {b.modes})")
    print(f"mission changes by fuzz  {figures['mission_changes_by_fuzz']} (sizes {c.mission_totals})")
    print(f"parameter values sent    {figures['param_values_sent']} more than the baseline")
    print(
        f"plant answers identical  {'yes' if same_answers else 'NO'} "
        f"(the first {common}, as far as both flew)"
    )
    print(
        f"frames sent              {figures['frames_gcs']} to the GCS link"
        + (
            f", {figures['frames_plant_written']} written to the sim's HIL port over "
            f"{figures['plant_connections_opened']} connections ({figures['frames_plant_not_taken']} not "
            "taken: the buffer full or the connection closed by the sim)"
            if figures["frames_plant_written"] or figures["frames_plant_not_taken"]
            else ""
        )
    )
    total = run["sent"]["total"]
    ended = " (the flight ended first)" if total < run["sent"]["planned"] else ""
    print(f"frames sent in flight    {total} of {run['sent']['planned']}{ended}")
    print(f"frames by kind           {run['kinds']}")
    for line in run["counts"]:
        print(f"autopilot                {line}")
    print(f"sim (plant side)         {run['plant']}")
    print(f"wall time                {figures['wall_s']} s ({figures['wall_vs_baseline']} x the baseline)")
    return figures


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("target", nargs="*", help="FIELD|PLAN for `cropwing fly` (default: the paper's field)")
    p.add_argument("--frames", type=int, default=100_000, help="frames into the signed flight (100000)")
    p.add_argument("--foreign-frames", type=int, help="frames into the unsigned flight (default --frames)")
    p.add_argument("--seed", type=int, default=13)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory(prefix="cropwing-fuzz-") as tmp:
        root = Path(tmp)
        key = root / "key.txt"
        key.write_text("cropwing fuzz benchmark key\n")
        base = fly(root / "baseline", args.target, args.seed, None, None)
        answers = len(base["answers"])
        print(f"== baseline: exit {base['exit']}, wall {base['wall_s']:.1f} s, {answers} plant answers")
        # the frames go out while it flies, not after (a fuzzed flight may run twice as fast as the baseline
        # on a machine whose load changes)
        spread = 0.3 * base["flight_s"]
        signed = fly(
            root / "signed",
            args.target,
            args.seed,
            key,
            Fuzz(args.frames, SIGNED_KINDS, True, spread, args.seed),
        )
        results["signed"] = report("signed, all kinds of fuzz", signed, base)
        foreign = fly(
            root / "unsigned",
            args.target,
            args.seed,
            None,
            Fuzz(args.foreign_frames or args.frames, UNSIGNED_KINDS, False, spread, args.seed + 7),
        )
        results["unsigned"] = report("unsigned, valid commands for other systems", foreign, base)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
