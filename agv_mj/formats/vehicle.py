"""The vehicle file: one typed declaration of every field, which is also the runtime spec.

Frame convention (the only one inside agv-mj, ISO 8855): the body frame has
its origin on the ground directly below the total-mass centre, x forward,
y left, z up; angles (yaw, steering delta, caster zeta, slip alpha) are
positive counter-clockwise seen from above. A file written in the thesis's
frame (x forward, y right, z down) says ``frame = "thesis"`` and is converted
on load (:mod:`agv_mj.vehicle.load`). Values are SI, angles radians; every
field name carries its unit as a suffix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Annotated, ClassVar, Literal, Mapping

import numpy as np

from agv_mj.formats.declare import Tagged, Variants, decl, register_tagged
from agv_mj.formats.forces import Brake, CorneringSideFriction, CoulombSideFriction, Floor, SideFriction, Tyre  # noqa: F401
from agv_mj.formats.signals import Schedule

MAX_UNITS = 64  # AGV_MAX_UNITS of agv_mj/native/analytic.h
GRAVITY_MPS2 = 9.81  # same value as MuJoCo's default gravity

KINDS = ("driving", "steering", "driving_steering", "caster")

# Kinds of wheel that exist in the world but not in the thesis's model.
UNSUPPORTED_KINDS = {
    "omni": "omni wheels (passive rollers around the rim)",
    "omniwheel": "omni wheels (passive rollers around the rim)",
    "mecanum": "mecanum wheels (rollers at 45 degrees)",
    "swedish": "Swedish wheels (rim rollers)",
    "ball": "ball wheels",
    "spherical": "spherical wheels",
}


# A unit's name becomes part of MuJoCo names, trace columns (CSV headers), TOML keys and Rerun entity paths.
UNIT_NAME_PATTERN = r"[A-Za-z_][A-Za-z0-9_-]*"


@dataclass(frozen=True, kw_only=True)
class Body:
    """The main body and the vehicle as a whole. Inertias are about axes through the total-mass centre (the body frame origin)."""

    mass_kg: float = decl(doc="Total vehicle mass m, wheel units included.", gt=0)
    sprung_mass_kg: float = decl(0.0, doc="Sprung mass m_s that rolls on the roll axis (0: rigid vehicle).", ge=0)
    sprung_cg_above_roll_axis_m: float = decl(0.0, doc="h_s: height of the sprung-mass centre above the roll axis.", ge=0)
    roll_axis_height_m: float = decl(0.0, doc="Height of the roll axis above the ground.", ge=0)
    cg_height_m: float = decl(doc="h_g: height of the total-mass centre above the ground (load transfer).", ge=0)
    yaw_inertia_kgm2: float = decl(doc="I_z: yaw moment of inertia of the whole vehicle.", gt=0)
    roll_inertia_kgm2: float = decl(0.0, doc="I_x: roll moment of inertia of the sprung mass about the roll axis.", ge=0)
    roll_yaw_product_kgm2: float = decl(0.0, doc="I_xz: roll-yaw product of inertia of the sprung mass (ISO 8855 sign).")
    roll_stiffness_Nm_per_rad: float = decl(0.0, doc="C_phi: total roll stiffness.", ge=0)
    roll_damping_Nms_per_rad: float = decl(0.0, doc="L_p: total roll damping.", ge=0)


# ------------------------------------------------------------ force-law data


@dataclass(frozen=True, kw_only=True)
class ConstantRolling:
    """Constant coefficient."""

    TAG: ClassVar[str] = "constant"
    f_r: float = decl(doc="Rolling-resistance coefficient f_r.", ge=0, lt=1)
    model: ClassVar[str] = "constant"

    @property
    def k1(self) -> float:
        return self.f_r

    k2_s_per_m: ClassVar[float] = 0.0


@dataclass(frozen=True, kw_only=True)
class SpeedRolling:
    """Speed-dependent coefficient f_r = k1 * (1 + k2 * v)."""

    TAG: ClassVar[str] = "speed"
    model: ClassVar[str] = "speed"
    k1: float = decl(doc="Base coefficient k1.", ge=0, lt=1)
    k2_s_per_m: float = decl(doc="Speed coefficient k2.", ge=0)


RollingResistance = register_tagged(
    Annotated[ConstantRolling | SpeedRolling, Tagged("model", "Rolling resistance F_f = f_r * F_z opposing the rolling direction.")]
)


@dataclass(frozen=True, kw_only=True)
class Motor:
    """DC drive motor and gear of a driven unit (thesis app. B.5); all values at the motor shaft."""

    torque_constant_Nm_per_A: float = decl(doc="K_T: motor torque constant.", gt=0)
    gear_ratio: float = decl(doc="N: motor-shaft to wheel-axle gear ratio.", gt=0)
    rotor_inertia_kgm2: float = decl(doc="J: rotor inertia, referred to the motor shaft.", ge=0)
    viscous_damping_Nms_per_rad: float = decl(0.0, doc="D: viscous damping at the motor shaft.", ge=0)
    static_friction_Nm: float = decl(0.0, doc="T_f: static (Coulomb) friction at the motor shaft.", ge=0)
    back_emf_Vs_per_rad: float | None = decl(None, doc="k_e: back-EMF constant (voltage drive only).", ge=0)
    resistance_ohm: float | None = decl(None, doc="Armature resistance (voltage drive only).", gt=0)
    inductance_H: float | None = decl(None, doc="Armature inductance (voltage drive only).", ge=0)
    rated_current_A: float | None = decl(None, doc="Continuous (rated) current: the RMS current of a mission is judged against it.", gt=0)
    peak_current_A: float | None = decl(None, doc="Peak current the drive allows (bounds the Gymnasium action space).", gt=0)

    @property
    def voltage_drive(self) -> bool:
        """True when back-EMF and resistance are given (voltage input possible)."""
        return self.back_emf_Vs_per_rad is not None and self.resistance_ohm is not None


# ---------------------------------------------------------------- geometry


@dataclass(frozen=True, kw_only=True)
class SteeringA:
    """Vertical column; wheel centre offset d perpendicular to the wheel plane, positive towards the outside of the vehicle."""

    TAG: ClassVar[str] = "A"
    type: ClassVar[str] = "A"
    offset_m: float = decl(
        0.0,
        doc="d: horizontal offset from joint A to the wheel centre B, perpendicular to the wheel plane: positive "
        "outwards (away from the centre line y = 0), negative inboard.",
    )
    column_length_m: float = decl(0.0, doc="b (Type A) or L (Type B): length of the column from joint A down to the wheel centre B.", ge=0)
    inclination_rad: ClassVar[float] = 0.0

    @property
    def effective_offset_m(self) -> float:
        return self.offset_m

    @property
    def effective_column_m(self) -> float:
        return self.column_length_m


@dataclass(frozen=True, kw_only=True)
class SteeringB:
    """Column inclined by lambda in the wheel plane; offset d parallel to the wheel plane (thesis eq. 2.17-2.18)."""

    TAG: ClassVar[str] = "B"
    type: ClassVar[str] = "B"
    offset_m: float = decl(
        0.0,
        doc="d: horizontal offset from joint A to the wheel centre B, along the wheel plane: positive ahead of the "
        "column, negative behind it.",
    )
    column_length_m: float = decl(doc="b (Type A) or L (Type B): length of the column from joint A down to the wheel centre B.", ge=0)
    inclination_rad: float = decl(doc="lambda: inclination of the column from the vertical.", ge=0, lt=math.pi / 2)

    @property
    def effective_offset_m(self) -> float:
        """Delta = d cos(lambda) + L sin(lambda)."""
        lam = self.inclination_rad
        return self.offset_m * math.cos(lam) + self.column_length_m * math.sin(lam)

    @property
    def effective_column_m(self) -> float:
        """b = L cos(lambda) - d sin(lambda): vertical distance from B up to joint A."""
        lam = self.inclination_rad
        return self.column_length_m * math.cos(lam) - self.offset_m * math.sin(lam)

    def check(self):
        b = self.effective_column_m
        if b < 0:
            return [
                (
                    (),
                    None,
                    f"Type B column length L cos(lambda) - d sin(lambda) = {b:.4g} m is negative: joint A would be below the wheel centre",
                )
            ]
        return []


Steering = register_tagged(Annotated[SteeringA | SteeringB, Tagged("type", "Steering column geometry (thesis ch. 2.4.2).")])


@dataclass(frozen=True, kw_only=True)
class SteerMotor:
    """Steering motor data (optional); the MuJoCo model derives its steering servo from it."""

    stall_torque_Nm: float = decl(doc="Stall torque at the steering axis.", gt=0)
    no_load_speed_rad_per_s: float = decl(doc="No-load speed at the steering axis.", gt=0)


@dataclass(frozen=True, kw_only=True)
class CasterGeometry:
    """Free swivel geometry of a caster: the contact point trails the swivel axis by ``trail_m``."""

    trail_m: float = decl(doc="d: horizontal trail of the contact point behind the swivel axis.", ge=0)
    column_length_m: float = decl(0.0, doc="Vertical distance from the wheel centre up to the swivel joint A.", ge=0)
    initial_angle_rad: float = decl(0.0, doc="zeta_0: initial swivel angle (0: trailing straight back).")
    swivel: Literal["free", "held"] = decl(
        "free",
        doc="free: the caster turns about its swivel axis; held: it keeps its initial angle (the thesis's reading of "
        "CONCIC-3's casters, eq. 5.1.7: zeta = 0).",
    )


_DRIVEN = {"driving": True, "driving_steering": True}
_STEERED = {"steering": True, "driving_steering": True}
_STEERED_OPT = {"steering": False, "driving_steering": False}


@dataclass(frozen=True, kw_only=True)
class Unit:
    """One wheel unit in the body frame (ISO 8855). Units may appear in any order; the model orders them driving, steering,
    driving_steering, caster as the thesis does.
    """

    VARIANTS: ClassVar[Variants] = Variants(
        "kind",
        {
            "driving": "fixed heading, motorised",
            "steering": "motor-steered, not driven",
            "driving_steering": "motor-steered and motor-driven",
            "caster": "free swivel, free spin",
        },
        refused={
            k: f"{v} are not supported: the thesis's model has only fixed, steered and caster wheels" for k, v in UNSUPPORTED_KINDS.items()
        },
    )
    kind: Literal["driving", "steering", "driving_steering", "caster"] = decl(doc="What the unit is.")
    name: str = decl(
        doc="Unique unit name: letters, digits, _ and -, starting with a letter or _, at most 64 (it is used in inputs, traces, "
        "load shares, the MuJoCo model's names and Rerun's entity paths).",
        pattern=UNIT_NAME_PATTERN,
        pattern_text="a name of letters, digits, '_' and '-' that starts with a letter or '_'",
        max_length=64,
    )
    position_m: tuple[float, float] = decl(doc="(x, y) of joint A in the body frame (joint B, the wheel centre, for a driving unit).")
    radius_m: float = decl(doc="R: wheel radius (1 mm to 10 m).", ge=1e-3, le=10.0)
    mass_kg: float = decl(doc="Mass of the whole unit (wheel, fork, motor).", gt=0)
    spin_inertia_kgm2: float = decl(doc="I_B: wheel inertia about its spin axle.", gt=0)
    rolling_resistance: RollingResistance = decl(doc="Rolling resistance law.")
    cornering_stiffness_N_per_rad: float | None = decl(
        None, doc="C_alpha: cornering stiffness of the tyre.", gt=0, kinds={**_STEERED, "driving": True}
    )
    steer_inertia_kgm2: float | None = decl(
        None,
        doc="Inertia of the steered part about the steering axis.",
        gt=0,
        kinds={**_STEERED, "caster": True},
        kind_docs={"caster": "the polar inertia I_z of the caster about its swivel axis"},
    )
    steering: Steering | None = decl(None, doc="Steering column geometry.", kinds=_STEERED)
    steer_limits_rad: tuple[float, float] | None = decl(
        None,
        doc="Steering angle limits [min, max].",
        ge=-math.pi,
        le=math.pi,
        increasing=True,
        kinds=_STEERED_OPT,
        kind_defaults={"steering": (-math.pi / 2, math.pi / 2), "driving_steering": (-math.pi / 2, math.pi / 2)},
    )
    steer_motor: SteerMotor | None = decl(None, doc="Steering motor data.", kinds=_STEERED_OPT)
    motor: Motor | None = decl(None, doc="Drive motor.", kinds=_DRIVEN)
    caster: CasterGeometry | None = decl(None, doc="Swivel geometry.", kinds={"caster": True})
    side_friction: SideFriction | None = decl(None, doc="Side friction law of the caster.", kinds={"caster": True})
    tyre: Tyre | None = decl(
        None,
        doc="Side-force law of the cornering stiffness: linear (the thesis's, the default) or brush (friction-limited, docs/limits.md).",
    )
    brake: Brake = decl(Brake(), doc="The wheel's brake: anti-lock or not (its torque: inputs.brake_Nm; docs/limits.md).")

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


@dataclass(frozen=True, kw_only=True)
class LoadModel:
    """How the normal load F_z of each wheel is obtained (thesis app. C)."""

    model: Literal["equal", "static", "dynamic"] = decl(
        "equal",
        doc="equal: every unit carries W/n; static: statics of the rigid vehicle; dynamic: statics plus "
        "longitudinal/lateral load transfer and roll moment.",
    )
    shares: Mapping[str, float] = decl(
        {},
        doc="Explicit static share of the weight per unit name (sums to 1). Required for `static`/`dynamic` when the "
        "layout is statically indeterminate.",
        ge=0,
        le=1,
    )


@dataclass(frozen=True, kw_only=True)
class VehicleSpec:
    """A vehicle file. Once loaded, its numbers are in ISO 8855 and its units in the thesis's order."""

    format_version: int = decl(1, doc="File format version; only 1 exists.", ge=1, le=1)
    name: str = decl(doc="Vehicle name.")
    description: str = decl("", doc="Free text.")
    source_frame: Literal["iso8855", "thesis"] = decl(
        "iso8855",
        key="frame",
        doc="Frame the file's numbers are written in: iso8855 (x forward, y left, z up) or thesis (x forward, y "
        "right, z down); thesis files are converted on load.",
    )
    dof: int = decl(
        3,
        doc="Body degrees of freedom of the analytic model: 2 (u, r; v held at 0), 3 (u, v, r), 4 (u, v, p, r with sprung-mass roll).",
        ge=2,
        le=4,
    )
    body: Body = decl(doc="Mass properties.")
    units: tuple[Unit, ...] = decl(
        doc="The wheel units (`[[units]]`); at most 64, the compiled engine's limit.", min_items=1, max_items=MAX_UNITS
    )
    load: LoadModel = decl(LoadModel(), doc="Normal loads.")
    floor: Floor = decl(Floor(), doc="The floor's friction patches (friction-limited tyres; docs/limits.md).")
    inputs: Schedule | None = decl(None, doc="Input schedule: motor currents and steering angles as functions of time.")
    source: str = decl("<memory>", doc="The file the spec was read from.", internal=True)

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
