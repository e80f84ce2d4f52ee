"""`cropwing design`: run the offline TRMPC design and write (or check) the design artifact."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from autopilot.control.artifact import ArtifactError, artifact_path, load, save, to_json


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cropwing design",
        description=(
            "Offline TRMPC design: linear models from the plant at 13.5 m/s, 100 m and the 2^3 vertices of "
            "+-10 %% airspeed, mass and inertia; robust K (LMI), mRPI tube, tightened constraints, DARE "
            "terminal cost and terminal set. Writes the design artifact the autopilot loads."
        ),
    )
    p.add_argument(
        "--airframe", default="mh850", help="airframe name (default mh850, the project's surrogate)"
    )
    p.add_argument(
        "--weights",
        default="default",
        choices=("default", "paper"),
        help="MPC weights: 'default' (scaled, tuned for tracking) or 'paper' (Table I)",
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
        help="do not write; verify the shipped artifact matches a fresh design (exit 1 if not)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON summary object on stdout")
    return p


def _close(a, b, path: str = "") -> str | None:
    """First path where two JSON-like trees differ beyond 1e-5 relative / 1e-9 absolute, else None."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return path or "<keys>"
        for k in a:
            bad = _close(a[k], b[k], f"{path}.{k}" if path else k)
            if bad:
                return bad
        return None
    if isinstance(a, list) and isinstance(b, list):
        try:
            x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        except (ValueError, TypeError):
            return None if a == b else path
        return None if x.shape == y.shape and np.allclose(x, y, rtol=1e-5, atol=1e-9) else path
    if isinstance(a, float) or isinstance(b, float):
        return None if np.isclose(a, b, rtol=1e-5, atol=1e-9) else path
    return None if a == b else path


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
    from autopilot.control.design.build import design
    from autopilot.control.design.sets import DesignError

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
        fresh, old = json.loads(to_json(art)), json.loads(to_json(shipped))
        for d in (fresh, old):
            d.pop("summary")
        bad = "input_hash" if shipped.input_hash != art.input_hash else _close(fresh, old)
        result["check"] = "ok" if bad is None else f"differs at {bad}"
        status = 0 if bad is None else 1
    else:
        save(art, target)
    if args.json:
        print(json.dumps(result))
    else:
        for axis in ("lon", "lat"):
            s = result[axis]
            print(
                f"{axis}: max rho(A_j + B_j K) = {s['max_spectral_radius']:.4f}, mRPI s = {s['mrpi_s']}, "
                f"alpha = {s['mrpi_alpha']:.2e}, terminal rows = {s['terminal_rows']}",
                file=sys.stderr,
            )
            print(
                f"  tightening % of range: {s['tightening_state_pct']} {s['tightening_input_pct']}",
                file=sys.stderr,
            )
        print(
            f"{'checked' if args.check else 'wrote'} {target} ({result.get('check', 'written')}) in "
            f"{result['seconds']:.2f} s",
            file=sys.stderr,
        )
    return status
