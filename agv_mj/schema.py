"""Declarative description of the vehicle file format, used three ways.

The same tree of :class:`Table`, :class:`Union` and :class:`Field` objects

* validates a parsed TOML document (:func:`validate`), collecting *every* problem
  with its field path instead of stopping at the first,
* is exported as a JSON Schema (:func:`json_schema`, ``agv-mj schema``),
* is checked against the reference page ``docs/spec.md`` by a test, so the
  documentation cannot silently miss a field.

Values are SI; angles are radians. Field names carry their unit as a suffix
(``_m``, ``_kg``, ``_kgm2``, ``_rad`` ...), so a file reads unambiguously.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from agv_mj.errors import Problem

_MISSING = object()

# Kinds of wheel that exist in the world but not in the thesis's model.
UNSUPPORTED_KINDS = {
    "omni": "omni wheels (passive rollers around the rim)",
    "omniwheel": "omni wheels (passive rollers around the rim)",
    "mecanum": "mecanum wheels (rollers at 45 degrees)",
    "swedish": "Swedish wheels (rim rollers)",
    "ball": "ball wheels",
    "spherical": "spherical wheels",
}


@dataclass(frozen=True)
class Field:
    """A scalar or small fixed-shape value.

    ``type`` is one of ``number``, ``integer``, ``string``, ``enum``, ``vec2``
    (two numbers), ``range`` (two increasing numbers), ``numbers`` / ``strings``
    (a non-empty list of numbers / strings).
    """

    type: str
    doc: str
    required: bool = False
    default: Any = _MISSING
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] = ()

    def bounds_text(self) -> str:
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        return " and ".join(parts)


@dataclass(frozen=True)
class Table:
    """A TOML table with a fixed set of keys."""

    doc: str
    fields: Mapping[str, "Field | Table | Union | ArrayOf | MapOf"]
    required: bool = False


@dataclass(frozen=True)
class Union:
    """A table whose ``key`` selects one of several layouts (``variants``)."""

    doc: str
    key: str
    variants: Mapping[str, Table]
    required: bool = False
    # Values of ``key`` that are refused with a dedicated explanation.
    refused: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class ArrayOf:
    """An array of tables (``[[name]]`` in TOML)."""

    doc: str
    item: "Table | Union"
    required: bool = False
    min_items: int = 0


@dataclass(frozen=True)
class MapOf:
    """A table whose keys are free names (e.g. unit names) mapping to ``value``."""

    doc: str
    value: "Field | Table | Union"
    required: bool = False


# --------------------------------------------------------------------------
# The vehicle format.
# --------------------------------------------------------------------------

_num = lambda doc, **kw: Field("number", doc, **kw)  # noqa: E731

BODY = Table(
    "The main body and the vehicle as a whole. Inertias are about axes through "
    "the total-mass centre (the body frame origin, see `frame`).",
    {
        "mass_kg": _num("Total vehicle mass m, wheel units included.", required=True, gt=0),
        "sprung_mass_kg": _num(
            "Sprung mass m_s that rolls on the roll axis (0: rigid vehicle).", default=0.0, ge=0
        ),
        "sprung_cg_above_roll_axis_m": _num(
            "h_s: height of the sprung-mass centre above the roll axis.", default=0.0, ge=0
        ),
        "roll_axis_height_m": _num("Height of the roll axis above the ground.", default=0.0, ge=0),
        "cg_height_m": _num(
            "h_g: height of the total-mass centre above the ground (load transfer).",
            required=True,
            ge=0,
        ),
        "yaw_inertia_kgm2": _num("I_z: yaw moment of inertia of the whole vehicle.", required=True, gt=0),
        "roll_inertia_kgm2": _num(
            "I_x: roll moment of inertia of the sprung mass about the roll axis.", default=0.0, ge=0
        ),
        "roll_yaw_product_kgm2": _num(
            "I_xz: roll-yaw product of inertia of the sprung mass (ISO 8855 sign).", default=0.0
        ),
        "roll_stiffness_Nm_per_rad": _num("C_phi: total roll stiffness.", default=0.0, ge=0),
        "roll_damping_Nms_per_rad": _num("L_p: total roll damping.", default=0.0, ge=0),
    },
    required=True,
)

ROLLING_RESISTANCE = Union(
    "Rolling resistance F_f = f_r * F_z opposing the rolling direction.",
    "model",
    {
        "constant": Table(
            "Constant coefficient.",
            {"f_r": _num("Rolling-resistance coefficient f_r.", required=True, ge=0, lt=1)},
        ),
        "speed": Table(
            "Speed-dependent coefficient f_r = k1 * (1 + k2 * v).",
            {
                "k1": _num("Base coefficient k1.", required=True, ge=0, lt=1),
                "k2_s_per_m": _num("Speed coefficient k2.", required=True, ge=0),
            },
        ),
    },
    required=True,
)

SIDE_FRICTION = Union(
    "How a caster resists side slip of its contact point.",
    "law",
    {
        "coulomb": Table(
            "Coulomb-like side force F_c = k_cn * F_z opposing the side slip.",
            {"k_cn": _num("Side-friction coefficient k_cn.", required=True, gt=0)},
        ),
        "cornering": Table(
            "Linear side force F_c = -C_alpha * alpha, like a tyre.",
            {
                "cornering_stiffness_N_per_rad": _num(
                    "Cornering stiffness C_alpha of the caster wheel.", required=True, gt=0
                )
            },
        ),
    },
    required=True,
)

MOTOR = Table(
    "DC drive motor and gear of a driven unit (thesis app. B.5).",
    {
        "torque_constant_Nm_per_A": _num("K_T: motor torque constant.", required=True, gt=0),
        "gear_ratio": _num("N: motor-shaft to wheel-axle gear ratio.", required=True, gt=0),
        "rotor_inertia_kgm2": _num("J: rotor inertia, referred to the motor shaft.", required=True, ge=0),
        "viscous_damping_Nms_per_rad": _num(
            "D: viscous damping at the motor shaft.", default=0.0, ge=0
        ),
        "static_friction_Nm": _num("T_f: static (Coulomb) friction at the motor shaft.", default=0.0, ge=0),
        "back_emf_Vs_per_rad": _num("k_e: back-EMF constant (voltage drive only).", ge=0),
        "resistance_ohm": _num("Armature resistance (voltage drive only).", gt=0),
        "inductance_H": _num("Armature inductance (voltage drive only).", ge=0),
    },
    required=True,
)

STEERING = Union(
    "Steering column geometry (thesis ch. 2.4.2).",
    "type",
    {
        "A": Table(
            "Vertical column; wheel centre offset d perpendicular to the wheel plane, "
            "towards the outside of the vehicle.",
            {
                "offset_m": _num("d: horizontal offset from joint A to the wheel centre B.", default=0.0, ge=0),
                "column_length_m": _num(
                    "b: vertical distance from the wheel centre B up to joint A.", default=0.0, ge=0
                ),
            },
        ),
        "B": Table(
            "Column inclined by lambda in the wheel plane; offset d parallel to the wheel plane.",
            {
                "offset_m": _num("d: offset of the wheel centre from the column axis.", default=0.0, ge=0),
                "column_length_m": _num("L: length of the inclined column.", required=True, ge=0),
                "inclination_rad": _num(
                    "lambda: inclination of the column from the vertical.", required=True, ge=0, lt=math.pi / 2
                ),
            },
        ),
    },
    required=True,
)

CASTER = Table(
    "Free swivel geometry of a caster.",
    {
        "trail_m": _num("d: horizontal trail of the contact point behind the swivel axis.", required=True, ge=0),
        "column_length_m": _num("Vertical distance from the wheel centre up to the swivel joint A.", default=0.0, ge=0),
        "initial_angle_rad": _num("zeta_0: initial swivel angle (0: trailing straight back).", default=0.0),
    },
    required=True,
)

_COMMON_UNIT = {
    "name": Field("string", "Unique unit name (used in inputs, traces and load shares).", required=True),
    "position_m": Field(
        "vec2",
        "(x, y) of joint A in the body frame (joint B, the wheel centre, for a driving unit).",
        required=True,
    ),
    "radius_m": _num("R: wheel radius.", required=True, gt=0),
    "mass_kg": _num("Mass of the whole unit (wheel, fork, motor).", required=True, gt=0),
    "spin_inertia_kgm2": _num("I_B: wheel inertia about its spin axle.", required=True, gt=0),
    "rolling_resistance": ROLLING_RESISTANCE,
}
_CORNERING = _num("C_alpha: cornering stiffness of the tyre.", required=True, gt=0)
_STEER_INERTIA = _num("Inertia of the steered part about the steering axis.", required=True, gt=0)
STEER_MOTOR = Table(
    "Steering motor data (optional); the MuJoCo model derives its steering servo from it.",
    {
        "stall_torque_Nm": _num("Stall torque at the steering axis.", required=True, gt=0),
        "no_load_speed_rad_per_s": _num("No-load speed at the steering axis.", required=True, gt=0),
    },
)
_STEER_LIMITS = Field(
    "range", "Steering angle limits [min, max].", default=(-math.pi / 2, math.pi / 2), ge=-math.pi, le=math.pi
)

UNIT = Union(
    "One wheel unit. Units may appear in any order; the model orders them "
    "driving, steering, driving_steering, caster as the thesis does.",
    "kind",
    {
        "driving": Table(
            "Fixed-heading motorised wheel.",
            {**_COMMON_UNIT, "cornering_stiffness_N_per_rad": _CORNERING, "motor": MOTOR},
        ),
        "steering": Table(
            "Motor-steered, not driven.",
            {
                **_COMMON_UNIT,
                "cornering_stiffness_N_per_rad": _CORNERING,
                "steer_inertia_kgm2": _STEER_INERTIA,
                "steering": STEERING,
                "steer_limits_rad": _STEER_LIMITS,
                "steer_motor": STEER_MOTOR,
            },
        ),
        "driving_steering": Table(
            "Motor-steered and motor-driven.",
            {
                **_COMMON_UNIT,
                "cornering_stiffness_N_per_rad": _CORNERING,
                "steer_inertia_kgm2": _STEER_INERTIA,
                "steering": STEERING,
                "steer_limits_rad": _STEER_LIMITS,
                "steer_motor": STEER_MOTOR,
                "motor": MOTOR,
            },
        ),
        "caster": Table(
            "Free swivel, free spin.",
            {
                **_COMMON_UNIT,
                "steer_inertia_kgm2": _num(
                    "I_z: polar inertia of the caster about its swivel axis.", required=True, gt=0
                ),
                "caster": CASTER,
                "side_friction": SIDE_FRICTION,
            },
        ),
    },
    refused={
        k: f"{v} are not supported: the thesis's model has only fixed, steered and caster wheels"
        for k, v in UNSUPPORTED_KINDS.items()
    },
)

LOAD = Table(
    "How the normal load F_z of each wheel is obtained (thesis app. C).",
    {
        "model": Field(
            "enum",
            "equal: every unit carries W/n; static: statics of the rigid vehicle; "
            "dynamic: statics plus longitudinal/lateral load transfer and roll moment.",
            default="equal",
            choices=("equal", "static", "dynamic"),
        ),
        "shares": MapOf(
            "Explicit static share of the weight per unit name (sums to 1). Required for "
            "`static`/`dynamic` when the layout is statically indeterminate.",
            _num("Share of the total weight.", ge=0, le=1),
        ),
    },
)

SIGNAL = Union(
    "A scalar input signal of time.",
    "type",
    {
        "constant": Table("u(t) = value.", {"value": _num("Value.", required=True)}),
        "step": Table(
            "u(t) = before for t < time_s, else after.",
            {
                "time_s": _num("Step time.", default=0.0, ge=0),
                "before": _num("Value before the step.", default=0.0),
                "after": _num("Value from the step on.", required=True),
            },
        ),
        "ramp": Table(
            "Linear from `from` at start_s to `to` at end_s, held outside.",
            {
                "start_s": _num("Ramp start.", default=0.0, ge=0),
                "end_s": _num("Ramp end (> start_s).", required=True, gt=0),
                "from": _num("Value up to start_s.", default=0.0),
                "to": _num("Value from end_s on.", required=True),
            },
        ),
        "table": Table(
            "Piecewise linear through (time_s[k], value[k]), held outside.",
            {
                "time_s": Field("numbers", "Increasing sample times.", required=True),
                "value": Field("numbers", "Values, one per time.", required=True),
            },
        ),
        "sine": Table(
            "u(t) = offset + amplitude * sin(2 pi frequency_hz t + phase_rad), from start_s on.",
            {
                "amplitude": _num("Amplitude.", required=True),
                "frequency_hz": _num("Frequency.", required=True, gt=0),
                "phase_rad": _num("Phase.", default=0.0),
                "offset": _num("Offset.", default=0.0),
                "start_s": _num("Time before which the signal is `offset`.", default=0.0, ge=0),
            },
        ),
    },
)

INPUTS = Table(
    "Input schedule: motor currents and steering angles as functions of time.",
    {
        "duration_s": _num("Default simulation length.", default=5.0, gt=0),
        "current_A": MapOf("Motor current per driven unit name.", SIGNAL),
        "voltage_V": MapOf("Motor voltage per driven unit name (needs back-EMF data).", SIGNAL),
        "steer_rad": MapOf("Steering angle per steered unit name.", SIGNAL),
    },
)

VEHICLE = Table(
    "A vehicle file.",
    {
        "format_version": Field("integer", "File format version; only 1 exists.", default=1, ge=1, le=1),
        "name": Field("string", "Vehicle name.", required=True),
        "description": Field("string", "Free text.", default=""),
        "frame": Field(
            "enum",
            "Frame the file's numbers are written in: iso8855 (x forward, y left, z up) "
            "or thesis (x forward, y right, z down); thesis files are converted on load.",
            default="iso8855",
            choices=("iso8855", "thesis"),
        ),
        "dof": Field(
            "integer",
            "Body degrees of freedom of the analytic model: 2 (u, r; v held at 0), "
            "3 (u, v, r), 4 (u, v, p, r with sprung-mass roll).",
            default=3,
            ge=2,
            le=4,
        ),
        "body": BODY,
        "units": ArrayOf("The wheel units (`[[units]]`).", UNIT, required=True, min_items=1),
        "load": LOAD,
        "inputs": INPUTS,
    },
)


# --------------------------------------------------------------------------
# Validation.
# --------------------------------------------------------------------------


def _fmt_path(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_bounds(f: Field, v: float, path, file, problems) -> bool:
    if not math.isfinite(v):
        problems.append(Problem(file, _fmt_path(path), v, "must be a finite number"))
        return False
    bad = (
        (f.gt is not None and not v > f.gt)
        or (f.ge is not None and not v >= f.ge)
        or (f.lt is not None and not v < f.lt)
        or (f.le is not None and not v <= f.le)
    )
    if bad:
        problems.append(Problem(file, _fmt_path(path), v, f"must be {f.bounds_text()}"))
        return False
    return True


def _validate_field(f: Field, v: Any, path, file, problems) -> Any:
    where = _fmt_path(path)
    if f.type == "number":
        if not _is_number(v):
            problems.append(Problem(file, where, v, "must be a number"))
            return None
        return float(v) if _check_bounds(f, float(v), path, file, problems) else None
    if f.type == "integer":
        if not isinstance(v, int) or isinstance(v, bool):
            problems.append(Problem(file, where, v, "must be an integer"))
            return None
        return v if _check_bounds(f, v, path, file, problems) else None
    if f.type == "string":
        if not isinstance(v, str) or not v.strip():
            problems.append(Problem(file, where, v, "must be a non-empty string"))
            return None
        return v
    if f.type == "enum":
        if v not in f.choices:
            problems.append(Problem(file, where, v, "is not a valid choice", choices=f.choices))
            return None
        return v
    if f.type in ("vec2", "range"):
        if not (isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v)):
            problems.append(Problem(file, where, v, "must be a list of two numbers"))
            return None
        ok = all(_check_bounds(f, float(x), path, file, problems) for x in v)
        if f.type == "range" and ok and not v[0] < v[1]:
            problems.append(Problem(file, where, v, "must be [min, max] with min < max"))
            return None
        return (float(v[0]), float(v[1])) if ok else None
    if f.type == "strings":
        if not (isinstance(v, list) and v and all(isinstance(x, str) and x for x in v)):
            problems.append(Problem(file, where, v, "must be a non-empty list of strings"))
            return None
        return tuple(v)
    if f.type == "numbers":
        if not (isinstance(v, list) and v and all(_is_number(x) for x in v)):
            problems.append(Problem(file, where, v, "must be a non-empty list of numbers"))
            return None
        if not all(math.isfinite(x) for x in v):
            problems.append(Problem(file, where, v, "must contain finite numbers only"))
            return None
        return tuple(float(x) for x in v)
    raise AssertionError(f.type)  # pragma: no cover - schema bug


def _unknown_key(key: str, known, path, file, problems) -> None:
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    hint = f"did you mean '{close[0]}'?" if close else None
    problems.append(
        Problem(file, _fmt_path(path + (key,)), None, "is not a known field here", choices=tuple(known), hint=hint)
    )


def validate(node, value: Any, path: tuple, file: str, problems: list) -> Any:
    """Check ``value`` against ``node``; return it with defaults filled.

    Problems are appended to ``problems``; the return value is only meaningful
    when no problem was added.
    """
    if isinstance(node, Field):
        return _validate_field(node, value, path, file, problems)
    where = _fmt_path(path) or "<file>"
    if isinstance(node, Table):
        if not isinstance(value, dict):
            problems.append(Problem(file, where, value, "must be a table"))
            return None
        out = {}
        for key in value:
            if key not in node.fields:
                _unknown_key(key, node.fields, path, file, problems)
        for key, child in node.fields.items():
            if key in value:
                out[key] = validate(child, value[key], path + (key,), file, problems)
            elif getattr(child, "required", False):
                problems.append(Problem(file, _fmt_path(path + (key,)), None, "is required but missing"))
            elif isinstance(child, Field) and child.default is not _MISSING:
                out[key] = child.default
            elif isinstance(child, (MapOf,)):
                out[key] = {}
            elif isinstance(child, ArrayOf):
                out[key] = []
        return out
    if isinstance(node, Union):
        if not isinstance(value, dict):
            problems.append(Problem(file, where, value, "must be a table"))
            return None
        tag = value.get(node.key)
        kpath = _fmt_path(path + (node.key,))
        if tag is None:
            problems.append(
                Problem(file, kpath, None, "is required but missing", choices=tuple(node.variants))
            )
            return None
        if isinstance(tag, str) and tag.lower() in node.refused:
            problems.append(Problem(file, kpath, tag, node.refused[tag.lower()], choices=tuple(node.variants)))
            return None
        if tag not in node.variants:
            problems.append(Problem(file, kpath, tag, "is not a valid choice", choices=tuple(node.variants)))
            return None
        rest = {k: v for k, v in value.items() if k != node.key}
        out = validate(node.variants[tag], rest, path, file, problems)
        if out is not None:
            out[node.key] = tag
        return out
    if isinstance(node, ArrayOf):
        if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
            problems.append(Problem(file, where, value, "must be an array of tables ([[...]])"))
            return None
        if len(value) < node.min_items:
            problems.append(Problem(file, where, value, f"needs at least {node.min_items} entries"))
        return [validate(node.item, x, path + (i,), file, problems) for i, x in enumerate(value)]
    if isinstance(node, MapOf):
        if not isinstance(value, dict):
            problems.append(Problem(file, where, value, "must be a table of name = value"))
            return None
        return {k: validate(node.value, v, path + (k,), file, problems) for k, v in value.items()}
    raise AssertionError(node)  # pragma: no cover


# --------------------------------------------------------------------------
# JSON Schema export and the list of documented paths.
# --------------------------------------------------------------------------


def _field_schema(f: Field) -> dict:
    s: dict = {"description": f.doc}
    num = {}
    for key, attr in (("exclusiveMinimum", "gt"), ("minimum", "ge"), ("exclusiveMaximum", "lt"), ("maximum", "le")):
        if getattr(f, attr) is not None:
            num[key] = getattr(f, attr)
    if f.type == "number":
        s.update(type="number", **num)
    elif f.type == "integer":
        s.update(type="integer", **num)
    elif f.type == "string":
        s.update(type="string", minLength=1)
    elif f.type == "enum":
        s.update(enum=list(f.choices))
    elif f.type in ("vec2", "range"):
        s.update(type="array", items={"type": "number", **num}, minItems=2, maxItems=2)
    elif f.type == "numbers":
        s.update(type="array", items={"type": "number"}, minItems=1)
    elif f.type == "strings":
        s.update(type="array", items={"type": "string", "minLength": 1}, minItems=1)
    if f.default is not _MISSING and f.default is not None:
        s["default"] = list(f.default) if isinstance(f.default, tuple) else f.default
    return s


def to_json_schema(node, extra: dict | None = None) -> dict:
    if isinstance(node, Field):
        return _field_schema(node)
    if isinstance(node, Table):
        props = {k: to_json_schema(v) for k, v in node.fields.items()}
        if extra:
            props.update(extra)
        req = [k for k, v in node.fields.items() if getattr(v, "required", False)]
        return {
            "type": "object",
            "description": node.doc,
            "properties": props,
            "required": req + list(extra or {}),
            "additionalProperties": False,
        }
    if isinstance(node, Union):
        return {
            "description": node.doc,
            "oneOf": [to_json_schema(t, {node.key: {"const": tag}}) for tag, t in node.variants.items()],
        }
    if isinstance(node, ArrayOf):
        return {"type": "array", "description": node.doc, "items": to_json_schema(node.item), "minItems": node.min_items}
    if isinstance(node, MapOf):
        return {"type": "object", "description": node.doc, "additionalProperties": to_json_schema(node.value)}
    raise AssertionError(node)  # pragma: no cover


def json_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a vehicle file."""
    s = to_json_schema(VEHICLE)
    s["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    s["title"] = "agv-mj vehicle file"
    return s


def documented_paths(node=VEHICLE, prefix: str = "") -> set[str]:
    """Every field path of the format, e.g. ``units.motor.gear_ratio``."""
    out: set[str] = set()
    if isinstance(node, Table):
        for k, v in node.fields.items():
            p = f"{prefix}.{k}" if prefix else k
            if isinstance(v, Field):
                out.add(p)
            else:
                out.add(p)
                out |= documented_paths(v, p)
    elif isinstance(node, Union):
        out.add(f"{prefix}.{node.key}" if prefix else node.key)
        for t in node.variants.values():
            out |= documented_paths(t, prefix)
    elif isinstance(node, ArrayOf):
        out |= documented_paths(node.item, prefix)
    elif isinstance(node, MapOf):
        # Map values are documented once under their own name (e.g. `signal.type`).
        if node.value is SIGNAL:
            out |= documented_paths(SIGNAL, "signal")
        elif not isinstance(node.value, Field):
            out |= documented_paths(node.value, prefix + ".<name>")
    return out
