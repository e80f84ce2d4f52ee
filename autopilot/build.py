"""The composition root: one :class:`VehicleConfig` in, one wired :class:`~autopilot.vehicle.Vehicle`
out. `cropwing autopilot` (autopilot/cli.py) and the ground side's in-process SIL (gcs/sil.py) both
build their vehicle here, so they cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from autopilot.control.registry import BACKENDS, CONTROLLERS, VARIANTS, WEIGHTS
from autopilot.estimator import TruthEstimator
from autopilot.mission.store import MissionStore
from autopilot.modes import Identity
from autopilot.params import PID_GAIN_PARAMS, Params, pid_specs
from autopilot.restart import FlightRecord, parse
from autopilot.state_files import read_state, write_atomic
from autopilot.vehicle import Vehicle


class BuildError(Exception):
    """The vehicle cannot be built; ``status`` is the exit status the CLI returns (2: a bad value
    given, 1: a file or library that cannot be used)."""

    def __init__(self, message: str, status: int = 2) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class VehicleConfig:
    """Everything a vehicle is built from.

    identity: which autopilot it speaks as. controller, variant, backend, weights: names from
    autopilot.control.registry that set CTRL_TYPE, CTRL_VARIANT, CTRL_BACKEND, CTRL_WEIGHTS for this
    run (None: the parameter's value). artifact: a design artifact file flown instead of the shipped
    one (None: shipped). guidance: the law's name in autopilot.guidance.LAWS. seed: the estimator's
    noise seed. sets: parameter overrides (name -> value), applied after the parameter file.
    param_path, mission_path: where parameters and mission persist (None: in memory only);
    flight_path: where home, the current item and arming persist for a restart (autopilot/restart.py;
    None: not kept). links:
    the GCS link ids (autopilot.vehicle.RECORD_LINK for a tlog). wall_unix_start_s: the unix time of
    wall time 0 (SYSTEM_TIME).
    """

    identity: Identity = Identity.ARDUPILOT
    controller: str | None = None
    variant: str | None = None
    backend: str | None = None
    weights: str | None = None
    artifact: Path | None = None
    airframe: str = "mh850"
    guidance: str = "vector_field"
    seed: int = 0
    sets: dict[str, float] = field(default_factory=dict)
    param_path: Path | None = None
    mission_path: Path | None = None
    flight_path: Path | None = None
    links: tuple[int, ...] = (0,)
    wall_unix_start_s: float = 0.0


def parse_set(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` (a --set option) as (name, value); ValueError naming the text if malformed."""
    name, sep, value = text.partition("=")
    if not sep:
        raise ValueError(f"--set {text!r}: expected NAME=VALUE")
    try:
        return name, float(value)
    except ValueError:
        raise ValueError(f"--set {text!r}: value {value!r} is not a number") from None


def parse_sets(texts: Iterable[str]) -> dict[str, float]:
    """Several --set options, later ones winning."""
    return dict(parse_set(text) for text in texts)


def load_artifact(path: Path):
    """The design artifact at ``path``; ValueError with a one-line reason naming it."""
    from autopilot.control.artifact import load

    art = load(path)
    if art.lon is None or art.lat is None:
        raise ValueError(f"design artifact {str(path)!r} has no MPC/LQR design")
    return art


def design_of(artifact=None, airframe: str = "mh850"):
    """``artifact``, else the shipped default design of ``airframe`` (ArtifactError if none ships)."""
    from autopilot.control.artifact import load

    return artifact or load(None, airframe=airframe, weights="default")


def controller_factory(airframe: str = "mh850", artifact=None) -> Callable[[Params], object]:
    """``make(params) -> Controller`` as the vehicle calls it whenever a CTRL_* parameter changes:
    kind, variant, backend, weights and PID gains from the parameters; the design from ``artifact``
    when given, else the shipped one for ``airframe`` and CTRL_WEIGHTS."""
    from autopilot.control.factory import make_controller

    def make(params: Params):
        return make_controller(
            CONTROLLERS.name_of(params["CTRL_TYPE"]),
            variant=VARIANTS.name_of(params["CTRL_VARIANT"]),
            backend=BACKENDS.name_of(params["CTRL_BACKEND"]),
            weights=WEIGHTS.name_of(params["CTRL_WEIGHTS"]),
            artifact=artifact,
            gains={attr: params[name] for name, attr in PID_GAIN_PARAMS.items()},
            airframe=airframe,
        )

    return make


def build_params(config: VehicleConfig, artifact, warn: Callable[[str], None]) -> Params:
    """The parameter store: defaults (the cruise airspeed is the design's trim airspeed), the persisted
    file, ``config.sets``, the control names."""
    try:
        design = design_of(artifact, config.airframe)
        params = Params(pid_specs(asdict(design.pid)))
        params.set("AIRSPEED_CRUISE", design.trim.airspeed_mps)
    except (OSError, ValueError) as exc:
        if artifact is None:
            raise BuildError(f"airframe {config.airframe!r}: no usable design ({exc})") from exc
        raise BuildError(f"cannot load the control design artifact: {exc}", 1) from exc
    path = config.param_path
    text, unreadable = read_state(path) if path is not None else (None, "")
    if unreadable:
        warn(f"parameter file {unreadable}; defaults kept")
    for problem in params.load(text) if text is not None else ():
        warn(f"{path}: {problem} (default kept)")
    try:
        for name, value in config.sets.items():
            params.set(name, value)
        for param, registry, name in (
            ("CTRL_TYPE", CONTROLLERS, config.controller),
            ("CTRL_VARIANT", VARIANTS, config.variant),
            ("CTRL_BACKEND", BACKENDS, config.backend),
            ("CTRL_WEIGHTS", WEIGHTS, config.weights),
        ):
            if name is not None:
                params.set(param, registry.code(name))
    except ValueError as exc:
        raise BuildError(str(exc)) from exc
    return params


def load_flight(path: Path | None, warn: Callable[[str], None]) -> FlightRecord | None:
    """The flight record a previous run left at ``path`` (None: none, or unreadable, which ``warn``
    hears)."""
    if path is None:
        return None
    text, problem = read_state(path)
    if text is None:
        if problem:
            warn(f"flight file {problem}; starting afresh")
        return None
    record, problem = parse(text, path)
    if problem:
        warn(f"{problem}; starting afresh")
    return record


def flight_saver(path: Path | None, warn: Callable[[str], None]) -> Callable[[FlightRecord], None]:
    """``save(record)`` writing the flight file atomically; a failed write is told once and the
    flight goes on (keeping it is a convenience for a restart, not a reason to stop flying)."""
    told = False

    def save(record: FlightRecord) -> None:
        nonlocal told
        if path is None:
            return
        try:
            write_atomic(path, record.to_text())
        except OSError as exc:
            if not told:
                told = True
                warn(f"flight file {path}: cannot write ({exc.strerror or exc}); a restart will not resume")

    return save


def build_vehicle(config: VehicleConfig, warn: Callable[[str], None] = lambda text: None) -> Vehicle:
    """The vehicle ``config`` describes; ``warn(text)`` hears what was not loaded (the vehicle still
    starts). Raises :class:`BuildError`."""
    try:
        artifact = load_artifact(config.artifact) if config.artifact else None
    except ValueError as exc:
        raise BuildError(f"--artifact: {exc}") from exc
    params = build_params(config, artifact, warn)  # a design that does not load stops here
    side_force = design_of(artifact, config.airframe).side_force
    store = MissionStore(config.mission_path)
    problem = store.load()
    if problem:
        warn(f"{problem}; starting with no mission")

    restored = load_flight(config.flight_path, warn)

    def save_params() -> None:
        path = config.param_path
        if path is None:
            return
        write_atomic(path, params.dump())

    try:
        return Vehicle(
            params,
            store,
            config.identity,
            controller_factory(config.airframe, artifact),
            TruthEstimator.from_params(config.seed, params, side_force),
            list(config.links),
            save_params,
            config.wall_unix_start_s,
            config.guidance,
            flight_saver(config.flight_path, warn),
            restored,
        )
    except (ValueError, ImportError, OSError) as exc:
        kind = CONTROLLERS.name_of(params["CTRL_TYPE"])
        raise BuildError(f"controller {kind}: {exc}", 2 if isinstance(exc, ValueError) else 1) from exc
