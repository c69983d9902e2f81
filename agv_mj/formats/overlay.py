"""The URDF importer's overlay file: what URDF cannot say (motor and tyre data), and overrides.

``[defaults]`` are used for every unit the importer makes; ``[units.<joint>]``
overrides them for the unit made from that joint (a wheel joint, a steering
joint, or a fixed support joint). Every value is declared here once, with the
default the importer uses when the overlay (or the whole file) is absent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from agv_mj.formats.declare import decl, partial_of
from agv_mj.formats.signals import Schedule
from agv_mj.formats.vehicle import ConstantRolling, LoadModel, Motor, RollingResistance, SideFriction

DEFAULT_MOTOR = Motor(
    torque_constant_Nm_per_A=0.05, gear_ratio=20.0, rotor_inertia_kgm2=1e-5, viscous_damping_Nms_per_rad=1e-4, static_friction_Nm=0.0
)

PartialMotor = partial_of(Motor)


@dataclass(frozen=True, kw_only=True)
class ImportDefaults:
    """Values for every unit (URDF has no motor or tyre data)."""

    motor: Motor = decl(DEFAULT_MOTOR, doc="Motor data of every driven unit.")
    cornering_coefficient_per_rad: float = decl(10.0, gt=0, doc="Cornering stiffness C_alpha as a multiple of the equal static wheel load.")
    rolling_resistance: RollingResistance = decl(ConstantRolling(f_r=0.02), doc="Rolling resistance of every unit.")
    support_friction: float = decl(0.05, gt=0, doc="Coulomb coefficient of fixed sliding or ball supports, sideways and along.")
    caster_side_friction: float = decl(
        0.01, gt=0, doc="Coulomb side-friction coefficient k_cn of free swivel casters (the thesis's CONCIC-2)."
    )
    column_length_m: float = decl(0.0, ge=0, doc="Steering column length where the URDF puts the steering joint below the wheel centre.")


@dataclass(frozen=True, kw_only=True)
class UnitOverride:
    """Overrides for the unit made from one joint."""

    wheel: bool | None = decl(
        None,
        doc="true: the link on this fixed joint is a wheel (URDFs for display often fix their wheels); its cylinder "
        "collision gives axis and radius.",
    )
    radius_m: float | None = decl(None, ge=1e-3, le=10.0, doc="Wheel radius (needed for mesh-only wheels); wheel joints only.")
    driven: bool | None = decl(None, doc="Whether a fixed-axle wheel is driven.")
    powered: bool | None = decl(None, doc="Whether a steering joint is motor-steered (else a free caster).")
    motor: PartialMotor | None = decl(None, doc="Motor fields that differ from [defaults].motor.")
    cornering_stiffness_N_per_rad: float | None = decl(None, gt=0, doc="Cornering stiffness of this unit.")
    rolling_resistance: RollingResistance | None = decl(None, doc="Rolling resistance of this unit.")
    side_friction: SideFriction | None = decl(None, doc="Side friction law of this caster.")


@dataclass(frozen=True, kw_only=True)
class OverlayVehicle:
    """The vehicle file's top-level fields."""

    name: str | None = decl(None, doc="Vehicle name (default: the URDF robot's).")
    description: str | None = decl(None, doc="Free text.")
    dof: int | None = decl(None, ge=2, le=4, doc="Body DOF of the analytic model (default 3).")


@dataclass(frozen=True, kw_only=True)
class Overlay:
    """An overlay file for ``agv-mj import-urdf``."""

    vehicle: OverlayVehicle = decl(OverlayVehicle(), doc="Top-level fields of the vehicle file.")
    defaults: ImportDefaults = decl(ImportDefaults(), doc="Values for every unit.")
    units: Mapping[str, UnitOverride] = decl({}, doc="Overrides per URDF joint name.")
    load: LoadModel | None = decl(None, doc="The load model, as in a vehicle file (default: equal loads).")
    inputs: Schedule | None = decl(None, doc="Default inputs, as in a vehicle file.")
    accept_holonomic_plugin: bool = decl(
        False, doc="Import a base whose Gazebo plugin moves it holonomically (the wheels really are conventional)."
    )
