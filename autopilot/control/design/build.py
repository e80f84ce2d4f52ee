"""The whole offline design of one airframe: trim and linear models from `sim`, PID gains, both
tube-MPC axes, and the artifact with a hash of its inputs.

The design condition is the one the default flight flies: 13.5 m/s (the paper's airspeed) at the
air density of the plant's default home altitude plus its default altitude above home (the survey
altitude), AMSL; the robust gain sees the 2^3 vertices of +-10 % airspeed, mass and inertia. The
tube is sized for the design W (weights.py ``design_w``): for the mh850 default design the one-step
model error measured on the plant flying that condition, which contains the paper's W as the sampled
model meets it; the paper's W otherwise. Both are reported in the summary.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import time

import numpy as np

from autopilot.control.artifact import Artifact, Limits, SideForce, Trim
from autopilot.control.design import terminal
from autopilot.control.design import weights as wts
from autopilot.control.design.axis import design_axis
from autopilot.control.design.pid_gains import LoopBandwidths, pid_gains
from autopilot.control.design.spread import certified_spread
from autopilot.control.registry import WEIGHTS
from autopilot.control.tracking import DISTURBANCE_LIMIT_FRACTION
from sim.plant import DEFAULT_HOME, PlantConfig

REFERENCE_AIRSPEED_MPS = 13.5
#: design (and cruise) airspeed of an airframe that cannot fly the paper's 13.5 m/s: the Aerosonde
#: trims nowhere below 17 m/s at 230 m, and 22 m/s is the slowest whole m/s at which every +-10 %
#: vertex trims within the elevon budget
DESIGN_AIRSPEED_MPS = {"aerosonde": 22.0}
#: AMSL altitude (m) of the design's trim and linearisation: where the default flight flies
REFERENCE_ALTITUDE_M = DEFAULT_HOME[2] + PlantConfig.altitude
TS_S = 0.1
HORIZON = 15
SPREAD = 0.10
#: elevon budget given to the lateral axis (rad); the rest of the 25 deg goes to the elevator
AILERON_BUDGET_RAD = math.radians(7.0)
#: roll reference limit (rad): 5 deg above the 30 deg bank the survey planner turns at, so the course
#: loop keeps authority on a planned turn (at 30 deg the feed-forward alone used it all up and the
#: aircraft ran wide of every tight turn); a level 35 deg turn trims at elevator -16.2 deg, inside
#: the elevator budget
ROLL_LIMIT_RAD = math.radians(35.0)
#: bump when the design code changes in a way that changes artifacts
DESIGN_VERSION = 4


def design_airspeed(airframe_name: str) -> float:
    """The airspeed (m/s) an airframe's design trims at and its flight cruises at."""
    return DESIGN_AIRSPEED_MPS.get(airframe_name, REFERENCE_AIRSPEED_MPS)


def _settings(
    weights: str, q_lat_phi: float = 1.0, airspeed: float = REFERENCE_AIRSPEED_MPS, airframe: str = "mh850"
) -> dict:
    w_long, w_lat, _ = wts.design_w(airframe, weights)
    settings = {
        "version": DESIGN_VERSION,
        "weights": weights,
        "airspeed": airspeed,
        "altitude": REFERENCE_ALTITUDE_M,
        "ts": TS_S,
        "horizon": HORIZON,
        "spread": SPREAD,
        "aileron_budget": AILERON_BUDGET_RAD,
        "roll_limit": ROLL_LIMIT_RAD,
        "lon_x_max": wts.LON_X_MAX.tolist(),
        "lat_x_max": wts.LAT_X_MAX.tolist(),
        "w_long": wts.W_LONG_PAPER.tolist(),
        "w_lat": wts.W_LAT_PAPER.tolist(),
        "w_long_design": w_long.tolist(),
        "w_lat_design": w_lat.tolist(),
        "bandwidths": dataclasses.asdict(LoopBandwidths()),
        "target_disturbance_limit": DISTURBANCE_LIMIT_FRACTION,
    }
    # only an override enters the hash: the weight sets' own designs keep the hashes they shipped with
    if q_lat_phi != 1.0:
        settings["q_lat_phi"] = q_lat_phi
    return settings


def _certified_spread_pct(af, airspeed: float, name: str, axis) -> dict[str, float]:
    """Per parameter (V, m, J), the spread in % that the axis's additive W covers (design/spread.py),
    from the models at +-SPREAD of that parameter alone."""
    from sim.linearize import linearize

    def model(sv=1.0, sm=1.0, sj=1.0):
        lin = getattr(
            linearize(
                af.scaled(mass=sm, inertia=sj), airspeed=airspeed * sv, altitude=REFERENCE_ALTITUDE_M, ts=TS_S
            ),
            name,
        )
        return lin.Ad, lin.Bd

    z_half = 0.5 * (axis.z_max - axis.z_min)
    v_half = 0.5 * (axis.v_max - axis.v_min)
    out = {}
    for label, key in (("V", "sv"), ("m", "sm"), ("J", "sj")):
        models = {s: model(**{key: 1.0 + s}) for s in (-SPREAD, SPREAD)}
        out[label] = 100.0 * certified_spread((axis.ad, axis.bd), models, z_half, v_half, axis.w_max)
    return out


def _models(af, airspeed: float):
    """The nominal linear models and those at the 2^3 vertices of +-SPREAD airspeed, mass, inertia."""
    from sim.linearize import linearize

    nominal = linearize(af, airspeed=airspeed, altitude=REFERENCE_ALTITUDE_M, ts=TS_S)
    vertices = []
    for sv, sm, sj in itertools.product((1 - SPREAD, 1 + SPREAD), repeat=3):
        vertices.append(
            linearize(
                af.scaled(mass=sm, inertia=sj), airspeed=airspeed * sv, altitude=REFERENCE_ALTITUDE_M, ts=TS_S
            )
        )
    return nominal, vertices


def vertex_models(airframe_name: str) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """Per axis ("lon", "lat"), the discrete (A_d, B_d) at the design's parameter vertices."""
    from sim.airframe import load_airframe

    af = load_airframe(airframe_name)
    _, vertices = _models(af, design_airspeed(af.name))
    return {name: [(getattr(v, name).Ad, getattr(v, name).Bd) for v in vertices] for name in ("lon", "lat")}


def side_force(af) -> SideForce:
    """The airframe's side-force coefficients per unit sideslip velocity, roll rate and yaw rate
    (artifact.SideForce)."""
    lat = af.lateral
    return SideForce(
        per_v_m2pkg=af.wing_area_m2 * lat["c_y_beta"] / af.mass_kg,
        per_p_m3pkg=af.wing_area_m2 * af.span_m * lat["c_y_p"] / (2.0 * af.mass_kg),
        per_r_m3pkg=af.wing_area_m2 * af.span_m * lat["c_y_r"] / (2.0 * af.mass_kg),
    )


def input_hash(airframe, weights: str, q_lat_phi: float = 1.0) -> str:
    """sha256 over the airframe parameters (not its file path) and every design setting."""
    # the battery (sim/battery.py) plays no part in the control design
    params = {k: v for k, v in dataclasses.asdict(airframe).items() if k not in ("source", "battery")}
    blob = json.dumps(
        {
            "airframe": params,
            "settings": _settings(weights, q_lat_phi, design_airspeed(airframe.name), airframe.name),
        },
        sort_keys=True,
        default=repr,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


def design(airframe_name: str = "mh850", weights: str = "default", q_lat_phi: float = 1.0) -> Artifact:
    """Run the full design; raises DesignError / TrimError / ValueError with a one-line reason.

    ``weights`` names a set in ``registry.WEIGHTS``; ``q_lat_phi`` multiplies its roll weight
    Q_lat(4,4) (see ``WeightSet.physical``); it changes the lateral Q, hence P, K_lqr and the terminal
    set (K_tube and the tube do not depend on Q), and is recorded in the artifact and its input hash.
    """
    from sim.airframe import load_airframe

    weight_set = WEIGHTS[weights]
    t0 = time.perf_counter()
    af = load_airframe(airframe_name)
    airspeed = design_airspeed(af.name)
    nominal, vertices = _models(af, airspeed)
    t_models = time.perf_counter() - t0
    tr = nominal.trim
    trim = Trim(
        airspeed_mps=tr.airspeed,
        altitude_m=tr.altitude,
        u_mps=float(tr.state[3]),
        w_mps=float(tr.state[5]),
        alpha_rad=tr.alpha,
        theta_rad=tr.theta,
        elevator_rad=tr.elevator,
        throttle=tr.throttle,
        aileron_rad=tr.aileron,
    )
    elev_lim = af.surface_limit_rad - AILERON_BUDGET_RAD
    limits = Limits(
        elevator_min_rad=-elev_lim,
        elevator_max_rad=elev_lim,
        aileron_max_rad=AILERON_BUDGET_RAD,
        throttle_min=0.0,
        throttle_max=1.0,
        roll_limit_rad=ROLL_LIMIT_RAD,
    )
    if not -elev_lim < tr.elevator < elev_lim:
        raise ValueError(
            f"trim elevator {math.degrees(tr.elevator):.1f} deg outside the elevator budget "
            f"+-{math.degrees(elev_lim):.1f} deg"
        )
    gains = pid_gains(nominal.lon.A, nominal.lon.B, nominal.lat.A, nominal.lat.B, tr.airspeed)

    u_boxes = {
        "lon": (
            np.array([limits.throttle_min - tr.throttle, -elev_lim - tr.elevator]),
            np.array([limits.throttle_max - tr.throttle, elev_lim - tr.elevator]),
        ),
        "lat": (np.array([-AILERON_BUDGET_RAD - tr.aileron]), np.array([AILERON_BUDGET_RAD - tr.aileron])),
    }

    def targets(name, model, x_max):
        """Theta of the axis: the targets the tracking can ask (design/terminal.py), under the
        disturbance estimate's bound (tracking.py)."""
        d_limit = DISTURBANCE_LIMIT_FRACTION * x_max
        if name == "lon":
            return lambda z, lo, hi: terminal.lon_targets(model.Ad, model.Bd, z, lo, hi, d_limit)
        roll = ROLL_LIMIT_RAD
        return lambda z, lo, hi: terminal.lat_targets(model.Ad, model.Bd, z, lo, hi, d_limit, roll)[:2]

    axes, summary = {}, {}
    # the tube is sized for the design W (weights.design_w): the measured one-step model error where
    # it has been measured, the paper's W otherwise
    w_long, w_lat, w_source = wts.design_w(af.name, weights)
    for name, states, inputs, x_max, w_max, w_paper in (
        ("lon", wts.LON_STATES, wts.LON_INPUTS, wts.LON_X_MAX, w_long, wts.W_LONG_PAPER),
        ("lat", wts.LAT_STATES, wts.LAT_INPUTS, wts.LAT_X_MAX, w_lat, wts.W_LAT_PAPER),
    ):
        u_min, u_max = u_boxes[name]
        q, r = weight_set.physical(name, x_max, 0.5 * (u_max - u_min), q_lat_phi)
        model = getattr(nominal, name)
        axes[name], summary[name] = design_axis(
            states,
            inputs,
            TS_S,
            (model.Ad, model.Bd),
            [(getattr(v, name).Ad, getattr(v, name).Bd) for v in vertices],
            x_max,
            u_min,
            u_max,
            q,
            r,
            w_max,
            HORIZON,
            targets(name, model, x_max),
        )
        summary[name]["w_design"] = w_max.tolist()
        summary[name]["w_source"] = w_source
        summary[name]["w_paper"] = w_paper.tolist()
        # the paper's W as the sampled error dynamics meet it (it lands at the start of the period)
        summary[name]["w_paper_sampled"] = (np.abs(model.Ad) @ w_paper).tolist()
    for name in ("lon", "lat"):
        summary[name]["certified_spread_pct"] = _certified_spread_pct(af, airspeed, name, axes[name])
    summary.update(models_seconds=t_models, seconds=time.perf_counter() - t0)
    return Artifact(
        airframe=af.name,
        weights=weights,
        input_hash=input_hash(af, weights, q_lat_phi),
        trim=trim,
        limits=limits,
        pid=gains,
        lon=axes["lon"],
        lat=axes["lat"],
        summary=summary,
        q_lat_phi=q_lat_phi,
        side_force=side_force(af),
    )
