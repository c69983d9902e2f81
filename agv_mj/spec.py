"""The vehicle spec: an immutable, typed description loaded from TOML.

Frame convention (the only one inside agv-mj, ISO 8855): the body frame has
its origin on the ground directly below the total-mass centre, x forward,
y left, z up; angles (yaw, steering delta, caster zeta, slip alpha) are
positive counter-clockwise seen from above. A file written in the thesis's
frame (x forward, y right, z down) declares ``frame = "thesis"`` and is
converted on load by a rotation of 180 degrees about x: y, steering and caster
angles, lateral quantities and I_xz change sign (``docs/spec.md``, *frame*).

Units are ordered as the thesis does: driving, steering, driving_steering,
caster; within a kind, in file order.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from agv_mj import schema
from agv_mj.errors import Problem, SpecError
from agv_mj.inputs import Schedule, signal_from_table

GRAVITY_MPS2 = 9.81  # same value as MuJoCo's default gravity

KINDS = ("driving", "steering", "driving_steering", "caster")


@dataclass(frozen=True)
class Motor:
    """DC motor and gear of a driven unit; all values at the motor shaft."""

    torque_constant_Nm_per_A: float
    gear_ratio: float
    rotor_inertia_kgm2: float
    viscous_damping_Nms_per_rad: float = 0.0
    static_friction_Nm: float = 0.0
    back_emf_Vs_per_rad: float | None = None
    resistance_ohm: float | None = None
    inductance_H: float | None = None

    @property
    def voltage_drive(self) -> bool:
        """True when back-EMF and resistance are given (voltage input possible)."""
        return self.back_emf_Vs_per_rad is not None and self.resistance_ohm is not None


@dataclass(frozen=True)
class RollingResistance:
    """f_r = k1 * (1 + k2 * v); a constant coefficient has k2 = 0."""

    model: str
    k1: float
    k2_s_per_m: float = 0.0


@dataclass(frozen=True)
class SideFriction:
    """Caster side force law: ``coulomb`` (k_cn * F_z) or ``cornering`` (-C_alpha * alpha)."""

    law: str
    k_cn: float | None = None
    cornering_stiffness_N_per_rad: float | None = None


@dataclass(frozen=True)
class Steering:
    """Steering column geometry, Type A or B (thesis eq. 2.12, 2.17-2.18)."""

    type: str
    offset_m: float = 0.0
    column_length_m: float = 0.0
    inclination_rad: float = 0.0

    @property
    def effective_offset_m(self) -> float:
        """d for Type A; Delta = d cos(lambda) + L sin(lambda) for Type B."""
        if self.type == "A":
            return self.offset_m
        lam = self.inclination_rad
        return self.offset_m * math.cos(lam) + self.column_length_m * math.sin(lam)

    @property
    def effective_column_m(self) -> float:
        """b: vertical distance from wheel centre B up to joint A."""
        if self.type == "A":
            return self.column_length_m
        lam = self.inclination_rad
        return self.column_length_m * math.cos(lam) - self.offset_m * math.sin(lam)


@dataclass(frozen=True)
class SteerMotor:
    """Steering motor data at the steering axis."""

    stall_torque_Nm: float
    no_load_speed_rad_per_s: float


@dataclass(frozen=True)
class CasterGeometry:
    """Caster swivel: contact point trails the swivel axis by ``trail_m``."""

    trail_m: float
    column_length_m: float = 0.0
    initial_angle_rad: float = 0.0


@dataclass(frozen=True)
class Unit:
    """One wheel unit in the body frame (ISO 8855)."""

    name: str
    kind: str
    position_m: tuple[float, float]
    radius_m: float
    mass_kg: float
    spin_inertia_kgm2: float
    rolling_resistance: RollingResistance
    cornering_stiffness_N_per_rad: float | None = None
    steer_inertia_kgm2: float | None = None
    steering: Steering | None = None
    steer_limits_rad: tuple[float, float] | None = None
    steer_motor: SteerMotor | None = None
    motor: Motor | None = None
    caster: CasterGeometry | None = None
    side_friction: SideFriction | None = None

    @property
    def driven(self) -> bool:
        return self.kind in ("driving", "driving_steering")

    @property
    def steered(self) -> bool:
        return self.kind in ("steering", "driving_steering")

    @property
    def offset_m(self) -> float:
        """Horizontal distance from joint A to the wheel centre (d, Delta or trail)."""
        if self.steering is not None:
            return self.steering.effective_offset_m
        if self.caster is not None:
            return self.caster.trail_m
        return 0.0

    @property
    def column_m(self) -> float:
        """Vertical distance from the wheel centre up to joint A."""
        if self.steering is not None:
            return self.steering.effective_column_m
        if self.caster is not None:
            return self.caster.column_length_m
        return 0.0

    @property
    def joint_a_height_m(self) -> float:
        return self.radius_m + self.column_m

    def wheel_centre_xy(self, angle_rad=0.0):
        """Joint B (wheel centre) in the body frame at steering/caster angle ``angle_rad``.

        Type A: offset d perpendicular to the wheel plane, outwards (thesis 2.12).
        Type B: effective offset Delta along the wheel heading (2.17).
        Caster: the wheel trails the swivel by d, behind its heading.
        ``angle_rad`` may be an array (the result broadcasts); the angle is the
        effective one for Type B.
        """
        x, y = self.position_m
        d = self.offset_m
        if d == 0.0:
            return (x, y)
        c, s = np.cos(angle_rad), np.sin(angle_rad)
        if self.kind == "caster":
            return (x - d * c, y - d * s)
        if self.steering.type == "A":
            side = math.copysign(1.0, y)
            return (x - side * d * s, y + side * d * c)
        return (x + d * c, y + d * s)


@dataclass(frozen=True)
class Body:
    """Main body and whole-vehicle mass properties (see ``docs/spec.md``)."""

    mass_kg: float
    cg_height_m: float
    yaw_inertia_kgm2: float
    sprung_mass_kg: float = 0.0
    sprung_cg_above_roll_axis_m: float = 0.0
    roll_axis_height_m: float = 0.0
    roll_inertia_kgm2: float = 0.0
    roll_yaw_product_kgm2: float = 0.0
    roll_stiffness_Nm_per_rad: float = 0.0
    roll_damping_Nms_per_rad: float = 0.0


@dataclass(frozen=True)
class LoadModel:
    """``equal``, ``static`` or ``dynamic``; ``shares`` per unit (spec order) or None."""

    model: str = "equal"
    shares: tuple[float, ...] | None = None


@dataclass(frozen=True)
class VehicleSpec:
    """A validated vehicle. ``units`` are in the thesis's order (see module doc)."""

    name: str
    body: Body
    units: tuple[Unit, ...]
    dof: int = 3
    load: LoadModel = LoadModel()
    inputs: Schedule | None = None
    description: str = ""
    source_frame: str = "iso8855"
    source: str = "<memory>"

    def count(self, kind: str) -> int:
        return sum(u.kind == kind for u in self.units)

    def unit(self, name: str) -> Unit:
        for u in self.units:
            if u.name == name:
                return u
        raise KeyError(f"no unit named {name!r}; units: {', '.join(u.name for u in self.units)}")

    @property
    def weight_N(self) -> float:
        return self.body.mass_kg * GRAVITY_MPS2

    def with_units(self, units) -> "VehicleSpec":
        return replace(self, units=tuple(sorted(units, key=lambda u: KINDS.index(u.kind))))


# --------------------------------------------------------------------------
# Loading.
# --------------------------------------------------------------------------


def _unit_from_table(t: dict) -> Unit:
    rr = t["rolling_resistance"]
    if rr["model"] == "constant":
        rolling = RollingResistance("constant", rr["f_r"], 0.0)
    else:
        rolling = RollingResistance("speed", rr["k1"], rr["k2_s_per_m"])
    steering = Steering(**t["steering"]) if "steering" in t else None
    motor = Motor(**t["motor"]) if "motor" in t else None
    caster = CasterGeometry(**t["caster"]) if "caster" in t else None
    side = SideFriction(**t["side_friction"]) if "side_friction" in t else None
    return Unit(
        name=t["name"],
        kind=t["kind"],
        position_m=tuple(t["position_m"]),
        radius_m=t["radius_m"],
        mass_kg=t["mass_kg"],
        spin_inertia_kgm2=t["spin_inertia_kgm2"],
        rolling_resistance=rolling,
        cornering_stiffness_N_per_rad=t.get("cornering_stiffness_N_per_rad"),
        steer_inertia_kgm2=t.get("steer_inertia_kgm2"),
        steering=steering,
        steer_limits_rad=tuple(t["steer_limits_rad"]) if "steer_limits_rad" in t else None,
        steer_motor=SteerMotor(**t["steer_motor"]) if "steer_motor" in t else None,
        motor=motor,
        caster=caster,
        side_friction=side,
    )


def _thesis_to_iso_unit(u: Unit) -> Unit:
    """Rotate a unit written in the thesis frame by 180 deg about x."""
    x, y = u.position_m
    changes = {"position_m": (x, 0.0 - y)}  # 0.0 - y: no negative zero
    if u.steer_limits_rad is not None:
        lo, hi = u.steer_limits_rad
        changes["steer_limits_rad"] = (0.0 - hi, 0.0 - lo)
    if u.caster is not None:
        changes["caster"] = replace(u.caster, initial_angle_rad=0.0 - u.caster.initial_angle_rad)
    return replace(u, **changes)


def _cross_checks(doc: dict, units_raw: list[dict], file: str, problems: list[Problem]) -> None:
    """Checks that need more than one field."""
    names: dict[str, int] = {}
    points: list[tuple[int, tuple[float, float]]] = []
    for i, u in enumerate(units_raw):
        if u is None:
            continue
        if u["name"] in names:
            problems.append(
                Problem(file, f"units[{i}].name", u["name"], f"duplicates the name of units[{names[u['name']]}]; names must be unique")
            )
        else:
            names[u["name"]] = i
        for j, p in points:
            if math.dist(p, u["position_m"]) < 1e-6:
                problems.append(
                    Problem(file, f"units[{i}].position_m", list(u["position_m"]), f"is the same point as units[{j}]; two units cannot share joint A")
                )
        points.append((i, u["position_m"]))
        st = u.get("steering")
        if st is not None and st["type"] == "A" and st["offset_m"] > 0 and u["position_m"][1] == 0.0:
            problems.append(
                Problem(
                    file,
                    f"units[{i}].steering.offset_m",
                    st["offset_m"],
                    "a Type A offset points outwards (sign of y), which is undefined for a unit on the centre line y = 0",
                    hint="move the unit off y = 0 or set offset_m = 0",
                )
            )
        if st is not None and st["type"] == "B":
            lam, L, d = st["inclination_rad"], st["column_length_m"], st["offset_m"]
            if L * math.cos(lam) - d * math.sin(lam) < 0:
                problems.append(
                    Problem(file, f"units[{i}].steering", None, f"Type B column length L cos(lambda) - d sin(lambda) = {L * math.cos(lam) - d * math.sin(lam):.4g} m is negative: joint A would be below the wheel centre")
                )
    body = doc.get("body")
    if body is not None and all(u is not None for u in units_raw):
        m_units = sum(u["mass_kg"] for u in units_raw)
        chassis = body["mass_kg"] - m_units - body["sprung_mass_kg"]
        if chassis <= 0:
            problems.append(
                Problem(
                    file,
                    "body.mass_kg",
                    body["mass_kg"],
                    f"must exceed the unit masses ({m_units:g} kg) plus the sprung mass ({body['sprung_mass_kg']:g} kg): it is the total vehicle mass",
                )
            )
    if body is not None and doc.get("dof") == 4 and body["sprung_mass_kg"] > 0:
        ms, hs = body["sprung_mass_kg"], body["sprung_cg_above_roll_axis_m"]
        if not body["roll_stiffness_Nm_per_rad"] > ms * GRAVITY_MPS2 * hs:
            problems.append(
                Problem(
                    file,
                    "body.roll_stiffness_Nm_per_rad",
                    body["roll_stiffness_Nm_per_rad"],
                    f"must exceed m_s g h_s = {ms * GRAVITY_MPS2 * hs:.4g} N m/rad, or the sprung mass falls over",
                )
            )
        if body["roll_inertia_kgm2"] < ms * hs * hs:
            problems.append(
                Problem(
                    file,
                    "body.roll_inertia_kgm2",
                    body["roll_inertia_kgm2"],
                    f"must be >= m_s h_s^2 = {ms * hs * hs:.4g} kg m^2 (it is taken about the roll axis)",
                )
            )


def _check_inputs(doc: dict, units_raw: list[dict], file: str, problems: list[Problem]) -> None:
    ins = doc.get("inputs")
    if not ins:
        return
    by_name = {u["name"]: u for u in units_raw if u is not None}
    driven = [n for n, u in by_name.items() if u["kind"] in ("driving", "driving_steering")]
    steered = [n for n, u in by_name.items() if u["kind"] in ("steering", "driving_steering")]
    for group, allowed, what in (
        ("current_A", driven, "driven"),
        ("voltage_V", driven, "driven"),
        ("steer_rad", steered, "steered"),
    ):
        for name, sig in (ins.get(group) or {}).items():
            path = f"inputs.{group}.{name}"
            if name not in allowed:
                problems.append(Problem(file, path, None, f"names no {what} unit", choices=tuple(allowed) or ("(none)",)))
                continue
            if sig is not None:
                for msg in signal_from_table(sig).problems():
                    problems.append(Problem(file, path, None, msg))
            if group == "voltage_V":
                motor = by_name[name].get("motor") or {}
                if motor.get("back_emf_Vs_per_rad") is None or motor.get("resistance_ohm") is None:
                    problems.append(
                        Problem(file, path, None, "voltage drive needs motor.back_emf_Vs_per_rad and motor.resistance_ohm of that unit")
                    )
    both = set(ins.get("current_A") or {}) & set(ins.get("voltage_V") or {})
    for name in sorted(both):
        problems.append(Problem(file, f"inputs.voltage_V.{name}", None, "unit is also in inputs.current_A; drive each motor by current or by voltage, not both"))


def check_inputs_for(spec: "VehicleSpec", inputs_table: dict, file: str) -> list[Problem]:
    """Problems of a validated ``[inputs]`` table against an already loaded vehicle."""
    units_raw = [
        {"name": u.name, "kind": u.kind, "motor": {"back_emf_Vs_per_rad": u.motor.back_emf_Vs_per_rad, "resistance_ohm": u.motor.resistance_ohm} if u.motor else None}
        for u in spec.units
    ]
    problems: list[Problem] = []
    _check_inputs({"inputs": inputs_table}, units_raw, file, problems)
    return problems


def _schedule(ins: dict | None, frame: str) -> Schedule | None:
    if not ins:
        return None
    k = -1.0 if frame == "thesis" else 1.0
    return Schedule(
        duration_s=ins["duration_s"],
        current_A={n: signal_from_table(s) for n, s in ins["current_A"].items()},
        voltage_V={n: signal_from_table(s) for n, s in ins["voltage_V"].items()},
        steer_rad={n: signal_from_table(s).scaled(k) for n, s in ins["steer_rad"].items()},
    )


def parse_spec(doc: dict, *, file: str = "<memory>") -> VehicleSpec:
    """Validate a parsed TOML document and build the :class:`VehicleSpec`.

    Raises :class:`SpecError` listing every problem found.
    """
    problems: list[Problem] = []
    clean = schema.validate(schema.VEHICLE, doc, (), file, problems)
    if problems or clean is None:
        # Cross-field checks need every field valid; report these first.
        raise SpecError(problems)
    units_raw = clean.get("units") or []
    _cross_checks(clean, units_raw, file, problems)
    _check_inputs(clean, units_raw, file, problems)
    if problems:
        raise SpecError(problems)

    frame = clean["frame"]
    units = [_unit_from_table(u) for u in units_raw]
    if frame == "thesis":
        units = [_thesis_to_iso_unit(u) for u in units]
    body = Body(**clean["body"])
    if frame == "thesis":
        body = replace(body, roll_yaw_product_kgm2=0.0 - body.roll_yaw_product_kgm2)
    spec = VehicleSpec(
        name=clean["name"],
        description=clean["description"],
        dof=clean["dof"],
        body=body,
        units=(),
        inputs=_schedule(clean.get("inputs"), frame),
        source_frame=frame,
        source=file,
    ).with_units(units)

    # The load model depends on the ordered units; checked last.
    from agv_mj import loads  # local import: loads needs VehicleSpec

    load_raw = clean.get("load") or {"model": "equal", "shares": {}}
    load, load_problems = loads.load_model_from_table(spec, load_raw, file)
    if load_problems:
        raise SpecError(load_problems)
    spec = replace(spec, load=load)
    load_problems = loads.check_supported(spec, file)
    if load_problems:
        raise SpecError(load_problems)
    return spec


def read_toml(path: str | Path) -> dict:
    """Parse a TOML file; a missing, unreadable or malformed file raises :class:`SpecError`."""
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError([Problem(file, "", None, "file not found")]) from None
    except (OSError, UnicodeDecodeError) as e:
        raise SpecError([Problem(file, "", None, f"cannot be read: {e}")]) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError([Problem(file, "", None, f"is not valid TOML: {e}")]) from None


def load_spec(path: str | Path) -> VehicleSpec:
    """Read and validate a vehicle TOML file. Raises :class:`SpecError`."""
    return parse_spec(read_toml(path), file=str(path))
