"""Airframe parameter sets: loading and validating ``sim/airframes/*.toml``.

``load_airframe(name_or_path) -> Airframe`` accepts a bundled name (``"mh850"``, ``"zagi"``,
``"aerosonde"``) or a path to a TOML file. Every field is checked for presence, type and range, and an
unknown field is refused (a key carries its unit in its name, so ``mass_g`` where ``mass_kg`` is
expected is caught); the error names the field and the file.

Units: SI; aerodynamic derivatives are dimensionless and per radian (Beard & McLain convention);
``surface_limit_deg`` and ``surface_rate_dps`` are the only degree-valued fields and are converted to
radians on load (``Airframe.surface_limit_rad``, ``Airframe.surface_rate_radps``). The ``[battery]``
table is optional (sim/battery.py documents its fields); without it the plant has no energy model.

The physics kernels take the airframe as a flat float64 vector (``Airframe.vector()``); the ``P_*``
constants below are its indices.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.battery import BatterySpec

AIRFRAME_DIR = Path(__file__).resolve().parent / "airframes"

PROP_KMOTOR = 0.0  # Beard & McLain first-edition model: T = 1/2 rho S_prop C_prop ((k_motor dt)^2 - Va^2)
PROP_MOTOR = 1.0  # McLain addendum / second edition: DC motor + propeller with C_T(J), C_Q(J)
DRAG_POLAR = 0.0
DRAG_LINEAR = 1.0


class AirframeError(ValueError):
    """A bad airframe file: the message names the file and the offending field."""


_POS = (1e-12, math.inf)
_ANY = (-math.inf, math.inf)
_NONNEG = (0.0, math.inf)

#: section -> field -> (min, max) for numbers, or a tuple of allowed strings
_SCHEMA: dict[str, dict[str, tuple]] = {
    "airframe": {"name": ("str",), "description": ("str",)},
    "mass": {"mass_kg": _POS, "jx_kgm2": _POS, "jy_kgm2": _POS, "jz_kgm2": _POS, "jxz_kgm2": _ANY},
    "geometry": {"wing_area_m2": _POS, "span_m": _POS, "chord_m": _POS, "oswald": (0.1, 1.0)},
    "longitudinal": {
        "c_l0": _ANY,
        "c_l_alpha": _ANY,
        "c_l_q": _ANY,
        "c_l_de": _ANY,
        "c_d0": _NONNEG,
        "c_d_alpha": _ANY,
        "c_d_q": _ANY,
        "c_d_de": _NONNEG,
        "c_d_p": _NONNEG,
        "c_m0": _ANY,
        "c_m_alpha": _ANY,
        "c_m_q": _ANY,
        "c_m_de": _ANY,
        "drag_model": ("polar", "linear"),
    },
    "stall": {"blend_rate_per_rad": _POS, "alpha0_rad": (0.05, 1.5)},
    "lateral": {
        "c_y0": _ANY,
        "c_y_beta": _ANY,
        "c_y_p": _ANY,
        "c_y_r": _ANY,
        "c_y_da": _ANY,
        "c_l0": _ANY,
        "c_l_beta": _ANY,
        "c_l_p": _ANY,
        "c_l_r": _ANY,
        "c_l_da": _ANY,
        "c_n0": _ANY,
        "c_n_beta": _ANY,
        "c_n_p": _ANY,
        "c_n_r": _ANY,
        "c_n_da": _ANY,
    },
    "actuators": {"surface_limit_deg": (1.0, 60.0), "surface_rate_dps": (1.0, 5000.0)},
}
_PROPULSION: dict[str, dict[str, tuple]] = {
    "kmotor": {
        "s_prop_m2": _POS,
        "c_prop": _POS,
        "k_motor_mps": _POS,
        "k_tp_nm": _NONNEG,
        "k_omega_radps": _NONNEG,
    },
    "motor_prop": {
        "prop_diameter_m": _POS,
        "kv_vs_per_rad": _POS,
        "kq_nm_per_a": _POS,
        "resistance_ohm": _POS,
        "i0_a": _NONNEG,
        "v_max_v": _POS,
        "c_q2": _ANY,
        "c_q1": _ANY,
        "c_q0": _POS,
        "c_t2": _ANY,
        "c_t1": _ANY,
        "c_t0": _ANY,
    },
}

#: the optional ``[battery]`` table (sim/battery.py); without it the plant has no battery model
_BATTERY: dict[str, tuple] = {
    "cells": (1.0, 24.0),
    "capacity_mah": (1.0, 1.0e6),
    "resistance_ohm": (1e-4, 10.0),
    "cutoff_v_per_cell": (2.5, 4.0),
    "propulsive_efficiency": (0.05, 1.0),
    "avionics_w": (0.0, 1000.0),
}

# Indices into Airframe.vector() (the kernels' parameter layout).
(
    P_MASS,
    P_JX,
    P_JY,
    P_JZ,
    P_JXZ,
    P_S,
    P_B,
    P_C,
    P_E,
    P_CL0,
    P_CLA,
    P_CLQ,
    P_CLDE,
    P_CD0,
    P_CDA,
    P_CDQ,
    P_CDDE,
    P_CDP,
    P_CM0,
    P_CMA,
    P_CMQ,
    P_CMDE,
    P_DRAG,
    P_M_BLEND,
    P_ALPHA0,
    P_CY0,
    P_CYB,
    P_CYP,
    P_CYR,
    P_CYDA,
    P_CLL0,
    P_CLLB,
    P_CLLP,
    P_CLLR,
    P_CLLDA,
    P_CN0,
    P_CNB,
    P_CNP,
    P_CNR,
    P_CNDA,
    P_PROP,
    P_SPROP,
    P_CPROP,
    P_KMOTOR,
    P_KTP,
    P_KOMEGA,
    P_DPROP,
    P_KV,
    P_KQ,
    P_RMOT,
    P_I0,
    P_VMAX,
    P_CQ2,
    P_CQ1,
    P_CQ0,
    P_CT2,
    P_CT1,
    P_CT0,
    P_SURF_LIM,
    P_SURF_RATE,
    P_SIZE,
) = range(61)


@dataclass(frozen=True)
class Airframe:
    """One aircraft's parameters (SI, per-radian derivatives). ``source`` is the file it came from."""

    name: str
    description: str
    source: str
    mass_kg: float
    jx_kgm2: float
    jy_kgm2: float
    jz_kgm2: float
    jxz_kgm2: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    oswald: float
    longitudinal: dict
    lateral: dict
    blend_rate_per_rad: float
    alpha0_rad: float
    propulsion_model: str
    propulsion: dict
    surface_limit_rad: float
    surface_rate_radps: float
    #: the pack and electrical loads (None: the file has no [battery] table, no energy model)
    battery: BatterySpec | None = None

    @property
    def disk_area_m2(self) -> float:
        """The propeller's disk area (m^2): S_prop of the first-edition model, pi d^2 / 4 of the
        motor-and-propeller one."""
        if self.propulsion_model == "kmotor":
            return self.propulsion["s_prop_m2"]
        return math.pi * self.propulsion["prop_diameter_m"] ** 2 / 4.0

    @property
    def aspect_ratio(self) -> float:
        return self.span_m**2 / self.wing_area_m2

    def scaled(self, mass: float = 1.0, inertia: float = 1.0) -> Airframe:
        """A copy with the mass multiplied by ``mass`` and all of Jx, Jy, Jz, Jxz by ``inertia``."""
        if not (mass > 0 and inertia > 0 and math.isfinite(mass) and math.isfinite(inertia)):
            raise ValueError(f"scale factors must be positive and finite, got mass={mass} inertia={inertia}")
        return dataclasses.replace(
            self,
            mass_kg=self.mass_kg * mass,
            jx_kgm2=self.jx_kgm2 * inertia,
            jy_kgm2=self.jy_kgm2 * inertia,
            jz_kgm2=self.jz_kgm2 * inertia,
            jxz_kgm2=self.jxz_kgm2 * inertia,
        )

    def vector(self) -> np.ndarray:
        """The flat float64 parameter vector the physics kernels read (indices ``P_*``)."""
        v = np.zeros(P_SIZE)
        lo, la, pr = self.longitudinal, self.lateral, self.propulsion
        v[P_MASS], v[P_JX], v[P_JY], v[P_JZ], v[P_JXZ] = (
            self.mass_kg,
            self.jx_kgm2,
            self.jy_kgm2,
            self.jz_kgm2,
            self.jxz_kgm2,
        )
        v[P_S], v[P_B], v[P_C], v[P_E] = self.wing_area_m2, self.span_m, self.chord_m, self.oswald
        for idx, key in (
            (P_CL0, "c_l0"),
            (P_CLA, "c_l_alpha"),
            (P_CLQ, "c_l_q"),
            (P_CLDE, "c_l_de"),
            (P_CD0, "c_d0"),
            (P_CDA, "c_d_alpha"),
            (P_CDQ, "c_d_q"),
            (P_CDDE, "c_d_de"),
            (P_CDP, "c_d_p"),
            (P_CM0, "c_m0"),
            (P_CMA, "c_m_alpha"),
            (P_CMQ, "c_m_q"),
            (P_CMDE, "c_m_de"),
        ):
            v[idx] = lo[key]
        v[P_DRAG] = DRAG_POLAR if lo["drag_model"] == "polar" else DRAG_LINEAR
        v[P_M_BLEND], v[P_ALPHA0] = self.blend_rate_per_rad, self.alpha0_rad
        for idx, key in (
            (P_CY0, "c_y0"),
            (P_CYB, "c_y_beta"),
            (P_CYP, "c_y_p"),
            (P_CYR, "c_y_r"),
            (P_CYDA, "c_y_da"),
            (P_CLL0, "c_l0"),
            (P_CLLB, "c_l_beta"),
            (P_CLLP, "c_l_p"),
            (P_CLLR, "c_l_r"),
            (P_CLLDA, "c_l_da"),
            (P_CN0, "c_n0"),
            (P_CNB, "c_n_beta"),
            (P_CNP, "c_n_p"),
            (P_CNR, "c_n_r"),
            (P_CNDA, "c_n_da"),
        ):
            v[idx] = la[key]
        if self.propulsion_model == "kmotor":
            v[P_PROP] = PROP_KMOTOR
            v[P_SPROP], v[P_CPROP], v[P_KMOTOR] = pr["s_prop_m2"], pr["c_prop"], pr["k_motor_mps"]
            v[P_KTP], v[P_KOMEGA] = pr["k_tp_nm"], pr["k_omega_radps"]
        else:
            v[P_PROP] = PROP_MOTOR
            for idx, key in (
                (P_DPROP, "prop_diameter_m"),
                (P_KV, "kv_vs_per_rad"),
                (P_KQ, "kq_nm_per_a"),
                (P_RMOT, "resistance_ohm"),
                (P_I0, "i0_a"),
                (P_VMAX, "v_max_v"),
                (P_CQ2, "c_q2"),
                (P_CQ1, "c_q1"),
                (P_CQ0, "c_q0"),
                (P_CT2, "c_t2"),
                (P_CT1, "c_t1"),
                (P_CT0, "c_t0"),
            ):
                v[idx] = pr[key]
        v[P_SURF_LIM], v[P_SURF_RATE] = self.surface_limit_rad, self.surface_rate_radps
        return v


def available_airframes() -> list[str]:
    """Names of the bundled airframes."""
    return sorted(p.stem for p in AIRFRAME_DIR.glob("*.toml"))


def _check_section(data: dict, section: str, schema: dict[str, tuple], where: str) -> dict:
    table = data.get(section)
    if not isinstance(table, dict):
        raise AirframeError(f"{where}: missing section [{section}]")
    for key in table:
        if key not in schema:
            raise AirframeError(
                f"{where}: unknown field {section}.{key} (expected one of {', '.join(schema)})"
            )
    out = {}
    for key, rule in schema.items():
        name = f"{section}.{key}"
        if key not in table:
            raise AirframeError(f"{where}: missing field {name}")
        value = table[key]
        if rule == ("str",):
            if not isinstance(value, str) or not value:
                raise AirframeError(f"{where}: field {name} must be a non-empty string, got {value!r}")
        elif isinstance(rule[0], str):
            if value not in rule:
                raise AirframeError(f"{where}: field {name} = {value!r} is not one of {', '.join(rule)}")
        else:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise AirframeError(f"{where}: field {name} must be a number, got {value!r}")
            value = float(value)
            lo, hi = rule
            if not (math.isfinite(value) and lo <= value <= hi):
                raise AirframeError(f"{where}: field {name} = {value!r} is out of range [{lo}, {hi}]")
        out[key] = value
    return out


def parse_airframe(text: str, where: str) -> Airframe:
    """Validate TOML text and build an :class:`Airframe`; ``where`` names the file in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise AirframeError(f"{where}: not valid TOML: {exc}") from None
    known = set(_SCHEMA) | {"propulsion", "battery"}
    for section in data:
        if section not in known:
            raise AirframeError(f"{where}: unknown section [{section}]")
    s = {name: _check_section(data, name, schema, where) for name, schema in _SCHEMA.items()}
    prop = data.get("propulsion")
    if not isinstance(prop, dict):
        raise AirframeError(f"{where}: missing section [propulsion]")
    model = prop.get("model")
    if model not in _PROPULSION:
        raise AirframeError(
            f"{where}: field propulsion.model = {model!r} is not one of {', '.join(_PROPULSION)}"
        )
    prop_fields = _check_section(
        {"propulsion": {k: v for k, v in prop.items() if k != "model"}},
        "propulsion",
        _PROPULSION[model],
        where,
    )
    m = s["mass"]
    if m["jx_kgm2"] * m["jz_kgm2"] <= m["jxz_kgm2"] ** 2:
        raise AirframeError(
            f"{where}: field mass.jxz_kgm2 = {m['jxz_kgm2']!r} makes the inertia tensor singular"
        )
    g = s["geometry"]
    battery = None
    if "battery" in data:
        b = _check_section(data, "battery", _BATTERY, where)
        if b["cells"] != round(b["cells"]):
            raise AirframeError(f"{where}: field battery.cells = {b['cells']!r} must be a whole number")
        battery = BatterySpec(
            int(b["cells"]),
            b["capacity_mah"],
            b["resistance_ohm"],
            b["cutoff_v_per_cell"],
            b["propulsive_efficiency"],
            b["avionics_w"],
        )
    return Airframe(
        name=s["airframe"]["name"],
        description=s["airframe"]["description"],
        source=where,
        mass_kg=m["mass_kg"],
        jx_kgm2=m["jx_kgm2"],
        jy_kgm2=m["jy_kgm2"],
        jz_kgm2=m["jz_kgm2"],
        jxz_kgm2=m["jxz_kgm2"],
        wing_area_m2=g["wing_area_m2"],
        span_m=g["span_m"],
        chord_m=g["chord_m"],
        oswald=g["oswald"],
        longitudinal=s["longitudinal"],
        lateral=s["lateral"],
        blend_rate_per_rad=s["stall"]["blend_rate_per_rad"],
        alpha0_rad=s["stall"]["alpha0_rad"],
        propulsion_model=model,
        propulsion=prop_fields,
        surface_limit_rad=math.radians(s["actuators"]["surface_limit_deg"]),
        surface_rate_radps=math.radians(s["actuators"]["surface_rate_dps"]),
        battery=battery,
    )


def load_airframe(name_or_path: str | Path) -> Airframe:
    """``load_airframe("mh850" | "zagi" | "aerosonde" | "path/to/file.toml") -> Airframe``.

    Raises :class:`AirframeError` (a ``ValueError``) naming the file and field on bad content, or the
    name when it is neither a bundled airframe nor an existing file.
    """
    text_name = str(name_or_path)
    path = Path(text_name)
    if not text_name.endswith(".toml") and (AIRFRAME_DIR / f"{text_name}.toml").is_file():
        path = AIRFRAME_DIR / f"{text_name}.toml"
    elif not path.is_file():
        raise AirframeError(
            f"unknown airframe {text_name!r} (bundled: {', '.join(available_airframes())}; "
            "or give a path to a .toml file)"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise AirframeError(f"{path}: cannot read: {exc}") from None
    where = path.name if path.parent == AIRFRAME_DIR else str(path)
    return parse_airframe(text, where)
