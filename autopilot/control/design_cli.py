"""`cropwing design`: run the offline TRMPC design and write (or check) the design artifact."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from autopilot.control.artifact import ArtifactError, artifact_path, load, save
from autopilot.control.registry import WEIGHTS


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cropwing design",
        description=(
            "Offline TRMPC design: linear models from the plant at the airframe's design airspeed (13.5 m/s; "
            "Aerosonde 22 m/s) and the default flight's altitude (home 130 m + 100 m AMSL), and the 2^3 "
            "vertices of +-10 %% airspeed, mass and inertia; robust K (LMI), mRPI tube, tightened "
            "constraints, DARE terminal cost and terminal set. Reports the spread per parameter that the "
            "additive W tube certifies. Writes the design artifact the autopilot loads."
        ),
    )
    p.add_argument(
        "--airframe", default="mh850", help="airframe name (default mh850, the project's surrogate)"
    )
    p.add_argument(
        "--weights",
        default="default",
        choices=WEIGHTS.names,
        help="MPC weight set: 'default' (scaled, tuned for tracking) or 'paper' (Table I)",
    )
    p.add_argument(
        "--q-lat-phi",
        default="1",
        metavar="FACTOR",
        help="multiply the weight set's roll weight Q_lat(4,4) by FACTOR (the paper's HIL "
        "retune; default 1); needs --out, the shipped artifacts keep the sets' own weights",
    )
    p.add_argument("--out", help="write the artifact here instead of the shipped location")
    p.add_argument(
        "--check",
        action="store_true",
        help="do not write; verify the shipped artifact matches a fresh design within the accuracy of "
        "its solvers (exit 1 if not)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON summary object on stdout")
    return p


def _g(values) -> str:
    """A vector at two significant digits."""
    return "[" + ", ".join(f"{v:.2g}" for v in values) + "]"


#: targets sampled over Theta per axis by --check (seeded): enough to catch a set that does not hold
CHECK_TARGETS = 6


def _verify(art) -> dict:
    """The shipped design's properties per axis (design/verify.py), on its own airframe's vertices."""
    from autopilot.control.design.build import vertex_models
    from autopilot.control.design.verify import verify_axis

    models = vertex_models(art.airframe)
    return {axis: verify_axis(getattr(art, axis), models[axis], CHECK_TARGETS) for axis in ("lon", "lat")}


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    try:
        q_lat_phi = float(args.q_lat_phi)
    except ValueError:
        q_lat_phi = float("nan")
    if not (np.isfinite(q_lat_phi) and q_lat_phi > 0):
        print(f"cropwing design: --q-lat-phi {args.q_lat_phi!r} must be a positive number", file=sys.stderr)
        return 2
    if q_lat_phi != 1.0 and not args.out:
        print(
            f"cropwing design: --q-lat-phi {args.q_lat_phi} needs --out FILE (the shipped artifacts "
            "hold the weight sets' own designs)",
            file=sys.stderr,
        )
        return 2
    from autopilot.control.design.build import SPREAD, design
    from autopilot.control.design.check import first_difference
    from autopilot.control.design.sets import DesignError
    from autopilot.control.design.verify import PROPERTIES

    try:
        art = design(args.airframe, args.weights, q_lat_phi)
    except (DesignError, ValueError) as exc:
        print(f"cropwing design: {exc}", file=sys.stderr)
        return 2
    target = args.out or artifact_path(art.airframe, args.weights)
    result = {
        "airframe": art.airframe,
        "weights": args.weights,
        "q_lat_phi": q_lat_phi,
        "Q_lat_diag": np.diag(art.lat.q).tolist(),
        "artifact": str(target),
        "input_hash": art.input_hash,
        "K": {"lon": art.lon.k_tube.tolist(), "lat": art.lat.k_tube.tolist()},
        "K_lqr": {"lon": art.lon.k_lqr.tolist(), "lat": art.lat.k_lqr.tolist()},
        **{axis: {k: v for k, v in art.summary[axis].items() if k != "K_tube"} for axis in ("lon", "lat")},
        "seconds": art.summary["seconds"],
    }
    status = 0
    if args.check:
        try:
            shipped = load(target)
        except ArtifactError as exc:
            print(f"cropwing design: {exc}", file=sys.stderr)
            return 1
        bad = first_difference(art, shipped)
        properties = _verify(shipped)
        result["properties"] = properties
        failed = [f"{axis}.{p}" for axis in ("lon", "lat") for p in PROPERTIES if not properties[axis][p]]
        if bad is not None:
            result["check"] = f"differs at {bad}"
        elif failed:
            result["check"] = f"property fails: {', '.join(failed)}"
        else:
            result["check"] = "ok"
        status = 0 if result["check"] == "ok" else 1
    else:
        save(art, target)
    if args.json:
        print(json.dumps(result))
    else:
        for axis in ("lon", "lat"):
            s = result[axis]
            print(
                f"{axis}: max rho(A_j + B_j K) = {s['max_spectral_radius']:.4f}, mRPI s = {s['mrpi_s']}, "
                f"alpha = {s['mrpi_alpha']:.2e}",
                file=sys.stderr,
            )
            print(
                f"  tightening % of range: {s['tightening_state_pct']} {s['tightening_input_pct']}",
                file=sys.stderr,
            )
            print(
                f"  tube S: {s['tube_rows']} rows (RPI polytope); terminal set: {s['terminal_rows']} rows, "
                f"k* = {s['terminal_k_star']} (every target in Theta); chisci's: {s['chisci_terminal_rows']} "
                f"rows, k* = {s['chisci_terminal_k_star']}",
                file=sys.stderr,
            )
            print(
                f"  W the tube is sized for ({s['w_source']}) {_g(s['w_design'])}; "
                f"paper's W {_g(s['w_paper'])}, as the sampled model "
                f"meets it {_g(s['w_paper_sampled'])}",
                file=sys.stderr,
            )
            certified = s["certified_spread_pct"]
            spread = ", ".join(f"{k} +-{v:.2g} %" for k, v in certified.items())
            print(f"  spread the tube certifies (W covers the model error): {spread}", file=sys.stderr)
            short = [k for k, v in certified.items() if v < 100.0 * SPREAD]
            if short:
                print(
                    f"  not certified: +-{100.0 * SPREAD:.0f} % of {', '.join(short)} (the design's vertices"
                    " and the sim's default spread); flights with it measure containment instead",
                    file=sys.stderr,
                )
            if "properties" in result:
                props = result["properties"][axis]
                counts = props["terminal_targets"]
                print(
                    "  properties: "
                    + ", ".join(f"{p} {'ok' if props[p] else 'FAILS'}" for p in PROPERTIES)
                    + f"; sampled targets held by the terminal set {counts['new']}/{counts['targets']}, "
                    f"by the zero-target shifted set of version 2 {counts['old']}/{counts['targets']}, "
                    f"by chisci's {counts['chisci']}/{counts['chisci_targets']} where it is not empty",
                    file=sys.stderr,
                )
        print(
            f"{'checked' if args.check else 'wrote'} {target} ({result.get('check', 'written')}) in "
            f"{result['seconds']:.2f} s",
            file=sys.stderr,
        )
    return status
