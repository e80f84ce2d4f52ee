"""The stored design artifact: everything the flight loop needs, written by `cropwing design`.

The flight loop never imports `sim` (the autopilot and the plant are separate processes); it reads trim,
linear models, gains, tube sets and terminal sets from a JSON file under
``autopilot/control/artifacts/``. Arrays are stored as nested lists; this module turns them back into
numpy arrays. Units: SI, radians. Linear models are discrete (zero-order hold, sample time ``ts_s``) in
deviation coordinates about trim; longitudinal states (u, alpha, theta, q, h), inputs (throttle,
elevator); lateral states (v, p, r, phi), input (aileron).
"""

from __future__ import annotations

import json
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

ARTIFACT_DIR = Path(__file__).resolve().parent / "artifacts"
FORMAT_VERSION = 1


class ArtifactError(ValueError):
    """A design artifact is missing, unreadable or inconsistent."""


@dataclass(frozen=True)
class Trim:
    """Level-flight trim (SI, rad): body air velocity (u, w), attitude, surface and throttle settings."""

    airspeed_mps: float
    altitude_m: float
    u_mps: float
    w_mps: float
    alpha_rad: float
    theta_rad: float
    elevator_rad: float
    throttle: float
    aileron_rad: float = 0.0


@dataclass(frozen=True)
class Limits:
    """Absolute actuator budgets (rad, throttle 0..1) and the roll-reference limit.

    The elevon budget is split between the two axes so that |elevator| + |aileron| <= 25 deg holds
    for any pair the two (decoupled) controllers may choose: elevator in [elevator_min, elevator_max],
    |aileron| <= aileron_max, with max(|elevator_min|, |elevator_max|) + aileron_max <= 25 deg.
    """

    elevator_min_rad: float
    elevator_max_rad: float
    aileron_max_rad: float
    throttle_min: float
    throttle_max: float
    roll_limit_rad: float


@dataclass(frozen=True)
class PidGains:
    """Successive-loop-closure gains (Beard & McLain ch. 6); SI, rad.

    course: roll_rad = kp_course * course_err_rad + ki_course * integral: the course PI the LQR and
        TRMPC share, designed for a fast closed roll loop. The PID baseline flies its own,
        kp_course_pid / ki_course_pid, designed on its slower closed roll loop (pid_gains.py).
    roll: aileron_rad = aileron_per_roll * sin(phi_c) + kp_roll * roll_err - kd_roll * p
        + kv_slip * (v - v_lp): a Dutch-roll damper through the ailerons' adverse yaw on the
        air-relative sideslip velocity v (m/s) washed out with time constant slip_washout_s
        (v_lp' = (v - v_lp) / slip_washout_s).
    pitch: elevator_rad = trim + kp_pitch * pitch_err - kd_pitch * q.
    altitude: pitch_ref = trim + kp_alt * alt_err_m + ki_alt * integral (|deviation| <= pitch_dev_limit_rad).
    airspeed: throttle = trim + kp_speed * speed_err + ki_speed * integral.
    """

    kp_course: float
    ki_course: float
    kp_course_pid: float
    ki_course_pid: float
    kp_roll: float
    kd_roll: float
    kp_pitch: float
    kd_pitch: float
    kp_alt: float
    ki_alt: float
    kp_speed: float
    ki_speed: float
    kv_slip: float = 0.0
    slip_washout_s: float = 1.0
    aileron_per_roll: float = 0.0
    pitch_dev_limit_rad: float = 0.35


@dataclass(frozen=True)
class AxisDesign:
    """One axis of the tube MPC design, in deviation coordinates about trim (SI, rad).

    ad, bd: discrete model (ts_s). x_max: symmetric state box half-widths of X. u_min, u_max: input box U
    (deviations). q, r: stage weights (physical units); p: DARE terminal weight; k_lqr: the LQR gain
    for (q, r) (u = k_lqr x); k_tube: the robust tube gain (u = v + k_tube (x - z)). w_max: box W
    half-widths. mrpi_s, mrpi_alpha: Rakovic's s and alpha of the mRPI outer approximation (the
    stage-wise supports below). z_max / z_min, v_min / v_max: tightened boxes Z = X - S, V = U - K S
    (S the tube below).
    stage_f_support (N+1 x n), stage_kf_support (N+1 x m): supports of F_i = sum_{l<i} A_K^l W for
    Chisci's stage-wise tightening. horizon: N.

    The tube S (Mayne, Seron & Rakovic 2005's x - z0 in S): f_rows e <= f_rhs, an RPI polytope of
    e+ = A_K e + w, w in W (design/sets.py rpi_polytope); f_support = h_S(e_j), kf_support = h_{KS}(e_l).

    Terminal sets, valid for every target [x_s; u_s] in Theta = {target_rows [x_s; u_s] <= target_rhs}
    (design/terminal.py; Limon et al. 2008): {dz = z_N - x_s : hf dz + hf_target [x_s; u_s] <= hf_rhs},
    the maximal positively invariant set of A + B k_lqr with z in Z, k_lqr dz + u_s in V; hf_source[r]
    indexes the row of [I; -I; k_lqr; -k_lqr] that row r descends from. hf_chisci, hf_chisci_target,
    hf_chisci_rhs: the same form for Chisci et al. 2001's robust terminal condition
    A_t Z_f + A_K^N W subset of Z_f inside X - F_N, K_lqr Z_f + u_s in U - K F_N.

    Artifacts of design version < 3 lack everything but hf, hf_rhs, hf_source (a set at the zero target
    whose rows the controller shifted): hf_target is derived from hf_source on loading, the other
    fields are None.
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    ts_s: float
    ad: np.ndarray
    bd: np.ndarray
    x_max: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    q: np.ndarray
    r: np.ndarray
    p: np.ndarray
    k_lqr: np.ndarray
    k_tube: np.ndarray
    w_max: np.ndarray
    mrpi_s: int
    mrpi_alpha: float
    f_support: np.ndarray
    kf_support: np.ndarray
    z_max: np.ndarray
    z_min: np.ndarray
    v_min: np.ndarray
    v_max: np.ndarray
    stage_f_support: np.ndarray
    stage_kf_support: np.ndarray
    hf: np.ndarray
    hf_rhs: np.ndarray
    hf_source: np.ndarray
    horizon: int = 15
    hf_target: np.ndarray | None = None
    target_rows: np.ndarray | None = None
    target_rhs: np.ndarray | None = None
    hf_chisci: np.ndarray | None = None
    hf_chisci_target: np.ndarray | None = None
    hf_chisci_rhs: np.ndarray | None = None
    f_rows: np.ndarray | None = None
    f_rhs: np.ndarray | None = None


@dataclass(frozen=True)
class SideForce:
    """The airframe's aerodynamic side force, for the sideslip the estimator reads off the lateral
    accelerometer: a_y = (qbar / V) (per_v_m2pkg v + per_p_m3pkg p + per_r_m3pkg r), a_y the body-y
    specific force (m/s^2), qbar the dynamic pressure (Pa), V the true airspeed and v the air-relative
    body-y velocity (m/s), p and r the body rates (rad/s): per_v_m2pkg = S C_Y_beta / m,
    per_p_m3pkg = S b C_Y_p / (2 m), per_r_m3pkg = S b C_Y_r / (2 m), with beta ~ v / V. The
    aileron's own side force (C_Y_delta_a) is left out: the estimator does not see the surfaces."""

    per_v_m2pkg: float
    per_p_m3pkg: float
    per_r_m3pkg: float


@dataclass(frozen=True)
class Artifact:
    """A complete design: trim, limits, PID gains, and (once designed) both MPC axes.

    q_lat_phi: the factor on the weight set's roll weight Q_lat(4,4) the design used (1: the set's
    own; stored in the file only when it is not 1, so the shipped designs' files stay as they were).
    """

    airframe: str
    weights: str
    input_hash: str
    trim: Trim
    limits: Limits
    pid: PidGains
    lon: AxisDesign | None = None
    lat: AxisDesign | None = None
    summary: dict = field(default_factory=dict)
    q_lat_phi: float = 1.0
    #: None in an artifact written before it was designed (the estimator falls back on its wind lag)
    side_force: SideForce | None = None


def mpc_axes(artifact: Artifact) -> tuple[AxisDesign, AxisDesign]:
    """(lon, lat) of a design that has them; ArtifactError (a ValueError) for a PID-only artifact."""
    if artifact.lon is None or artifact.lat is None:
        raise ArtifactError(
            f"design artifact for {artifact.airframe!r} has no MPC/LQR design; run `cropwing design`"
        )
    return artifact.lon, artifact.lat


def _axis_to_json(axis: AxisDesign) -> dict:
    out = {}
    for f in fields(axis):
        value = getattr(axis, f.name)
        out[f.name] = (
            value.tolist()
            if isinstance(value, np.ndarray)
            else (list(value) if isinstance(value, tuple) else value)
        )
    return out


def _axis_from_json(data: dict) -> AxisDesign:
    kwargs = {}
    for f in fields(AxisDesign):
        if f.name not in data:
            if f.default is not MISSING:
                continue
            raise ArtifactError(f"artifact axis lacks field {f.name!r}")
        value = data[f.name]
        if value is None:
            kwargs[f.name] = None
        elif f.name in ("states", "inputs"):
            kwargs[f.name] = tuple(value)
        elif f.name == "hf_source":
            kwargs[f.name] = np.asarray(value, dtype=int)
        elif isinstance(value, list):
            kwargs[f.name] = np.asarray(value, dtype=float)
        else:
            kwargs[f.name] = value
    if kwargs.get("hf_target") is None:
        kwargs["hf_target"] = shift_rows(kwargs["hf_source"], len(kwargs["states"]), len(kwargs["inputs"]))
    return AxisDesign(**kwargs)


def shift_rows(source: np.ndarray, n: int, m: int) -> np.ndarray:
    """hf_target of a terminal set made at the zero target (design version < 3): a row descending
    from row source[r] of [I; -I; K; -K] reads a target [x_s; u_s] as x_s, -x_s, u_s or -u_s."""
    eye = np.eye(n + m)
    return np.vstack([eye[:n], -eye[:n], eye[n:], -eye[n:]])[np.asarray(source, dtype=int)]


def to_json(artifact: Artifact) -> str:
    """Serialise an artifact to JSON text (stable key order, so equal designs give equal files)."""
    data = {
        "format": FORMAT_VERSION,
        "airframe": artifact.airframe,
        "weights": artifact.weights,
        "input_hash": artifact.input_hash,
        "trim": asdict(artifact.trim),
        "limits": asdict(artifact.limits),
        "pid": asdict(artifact.pid),
        "lon": None if artifact.lon is None else _axis_to_json(artifact.lon),
        "lat": None if artifact.lat is None else _axis_to_json(artifact.lat),
        "summary": artifact.summary,
        "side_force": None if artifact.side_force is None else asdict(artifact.side_force),
    }
    if artifact.q_lat_phi != 1.0:
        data["q_lat_phi"] = artifact.q_lat_phi
    return json.dumps(data, indent=1, sort_keys=True) + "\n"


def from_json(text: str, source: str = "<artifact>") -> Artifact:
    """Parse artifact JSON text; raises ArtifactError naming the source on anything malformed."""
    try:
        data = json.loads(text)
        if data.get("format") != FORMAT_VERSION:
            raise ArtifactError(
                f"{source}: artifact format {data.get('format')!r}, expected {FORMAT_VERSION}"
            )
        return Artifact(
            airframe=str(data["airframe"]),
            weights=str(data["weights"]),
            input_hash=str(data["input_hash"]),
            trim=Trim(**data["trim"]),
            limits=Limits(**data["limits"]),
            pid=PidGains(**data["pid"]),
            lon=None if data.get("lon") is None else _axis_from_json(data["lon"]),
            lat=None if data.get("lat") is None else _axis_from_json(data["lat"]),
            summary=dict(data.get("summary") or {}),
            q_lat_phi=float(data.get("q_lat_phi", 1.0)),
            side_force=None if data.get("side_force") is None else SideForce(**data["side_force"]),
        )
    except ArtifactError:
        raise
    except (ValueError, KeyError, TypeError) as exc:
        raise ArtifactError(f"{source}: malformed design artifact ({exc})") from exc


def artifact_path(airframe: str = "mh850", weights: str = "default") -> Path:
    """Where the shipped artifact for (airframe, weights) lives: mh850.json, mh850-paper.json, ..."""
    suffix = "" if weights == "default" else f"-{weights}"
    return ARTIFACT_DIR / f"{airframe}{suffix}.json"


def load(path: str | Path | None = None, *, airframe: str = "mh850", weights: str = "default") -> Artifact:
    """Load an artifact from ``path`` or from the shipped one for (airframe, weights)."""
    p = Path(path) if path is not None else artifact_path(airframe, weights)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ArtifactError(f"cannot read design artifact {str(p)!r}: {exc.strerror}") from exc
    return from_json(text, source=str(p))


def save(artifact: Artifact, path: str | Path) -> None:
    """Write an artifact as JSON."""
    Path(path).write_text(to_json(artifact))
