"""Build a vehicle file from a URDF joint tree, in stages: read, find units, mass, units, document.

Recognised (positions in the root frame at zero joint angles): wheels, the
steering joints above them (with a ``<transmission>`` a steered unit, without
one a free caster whose trail is the distance from the swivel axis to the
wheel centre; two wheels on one steering joint become one unit at the
module), fixed supports touching the ground (zero-trail casters with Coulomb
friction), the ground (wheel centre height minus radius), and masses, mass
centre and inertias from the links' inertials. What URDF cannot give comes
from the overlay (:mod:`agv_mj.formats.overlay`) and every assumption is
returned. ``docs/urdf.md`` has the details and the refusals.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from agv_mj.errors import Problem, SpecError
from agv_mj.formats.declare import to_doc
from agv_mj.formats.files import read_toml, toml_text
from agv_mj.formats.overlay import Overlay
from agv_mj.formats.validate import did_you_mean, parse
from agv_mj.urdf import detect
from agv_mj.urdf.frame import vehicle_frame
from agv_mj.urdf.mass import MassProperties
from agv_mj.urdf.parse import read_robot
from agv_mj.urdf.selfcheck import self_check
from agv_mj.urdf.units import UnitBuilder


@dataclass
class Imported:
    """The spec document (plain dict, ready for TOML), the assumptions made, and the self-check's summary."""

    doc: dict
    assumptions: list[str] = field(default_factory=list)
    check: str = ""


def read_overlay(path: str | Path | None) -> Overlay:
    if path is None:
        return Overlay()
    return parse(Overlay, read_toml(path), str(path))


# What an overlay entry may set, by the role of its joint.
APPLIES = {
    "fixed-axle wheel": {"wheel", "radius_m", "driven", "motor", "cornering_stiffness_N_per_rad", "rolling_resistance"},
    "wheel under a steering joint": {"wheel", "radius_m"},
    "steering joint": {"powered", "motor", "cornering_stiffness_N_per_rad", "rolling_resistance", "side_friction"},
    "ground support": {"rolling_resistance", "side_friction"},
}


def check_overlay_applies(robot, ov: Overlay, overlay_file: str, fixed, groups, supports) -> None:
    """Every ``[units.<joint>]`` entry must name a joint that makes (part of) a unit and set only what applies there."""
    role = {w["name"]: ("fixed-axle wheel", None) for w in fixed}
    for sname, members in groups.items():
        role[sname] = ("steering joint", None)
        for _, w in members:
            role[w["name"]] = ("wheel under a steering joint", sname)
    role.update({s["name"]: ("ground support", None) for s in supports})
    joints = {j.name: j for j in robot.joints}
    problems = []
    for name, o in ov.units.items():
        if name not in joints:
            problems.append(
                Problem(overlay_file, f"units.{name}", None, "names no joint of this URDF", hint=did_you_mean(name, sorted(joints)))
            )
            continue
        if name not in role:
            problems.append(
                Problem(
                    overlay_file,
                    f"units.{name}",
                    None,
                    f"names a {joints[name].type} joint that makes no unit (no wheel, steering joint or ground support)",
                    hint="a wheel on a fixed joint: wheel = true",
                )
            )
            continue
        r, steer = role[name]
        for f in fields(o):
            v = getattr(o, f.name)
            if v is None or f.name in APPLIES[r]:
                continue
            hint = (
                f"the unit is made from the steering joint {steer!r}: set it there"
                if steer
                else "applies to " + ", ".join(k for k, keys in APPLIES.items() if f.name in keys)
            )
            problems.append(
                Problem(
                    overlay_file,
                    f"units.{name}.{f.name}",
                    to_doc(v) if hasattr(v, "__dataclass_fields__") else v,
                    f"does not apply to {name!r}, a {r}",
                    hint=hint,
                )
            )
    if problems:
        raise SpecError(problems)


def import_urdf(
    path: str | Path, overlay: str | Path | None = None, xacro_args: dict | None = None, package_paths: dict | None = None
) -> Imported:
    """Read ``path`` (xacro expanded) and build the vehicle document; the self-check runs on its TOML text. Raises :class:`SpecError`."""
    path = Path(path)
    file = str(path)
    if not path.exists():
        raise SpecError([Problem(file, "", None, "file not found")])
    if path.is_dir():
        raise SpecError([Problem(file, "", None, "is a folder, not a URDF file")])
    ov = read_overlay(overlay)
    robot = read_robot(path, xacro_args, package_paths)
    detect.refuse_holonomic(robot, ov.accept_holonomic_plugin)
    wheels = detect.find_wheels(robot, ov.units, str(overlay))
    ground = detect.ground_height(robot, wheels)
    fixed, groups = detect.group_by_steering(robot, wheels)
    supports = detect.find_supports(robot, wheels, ground)
    check_overlay_applies(robot, ov, str(overlay), fixed, groups, supports)
    mass = MassProperties(robot)
    frame, frame_notes = vehicle_frame([w["axis"] for w in fixed], mass.cg, ground)

    b = UnitBuilder(robot, mass, ov, frame, len(fixed) + len(groups) + len(supports))
    assumptions = (
        ["expanded with xacro" + (f" ({', '.join(f'{k}:={v}' for k, v in xacro_args.items())})" if xacro_args else "")]
        if robot.expanded
        else []
    )
    assumptions += frame_notes + [w["note"] for w in wheels if w["note"]] + b.assumptions
    b.assumptions = assumptions
    units = [b.fixed_wheel(w) for w in fixed]
    units += [b.steering_group(sname, members) for sname, members in groups.items()]
    units += [b.support(s) for s in supports]
    assumptions += detect.rigid_joints(robot, wheels, groups)
    cg = mass.cg
    assumptions.append(f"motor data {b.motor} for every driven unit (URDF has none)")
    height = float(cg[2] - ground)
    assumptions.append(
        f"mass {mass.total_kg:.4g} kg, mass centre ({cg[0]:.4g}, {cg[1]:.4g}) m in the root frame at height "
        f"{height:.4g} m, yaw inertia {mass.yaw_inertia_kgm2:.4g} kg m^2, "
        f"all from the links' inertials; ground at z = {ground:.4g} m of the root frame (wheel centre minus radius); "
        f"unit positions are relative to the mass centre"
    )
    if height < 0:
        assumptions.append(
            f"the links' mass centre is {-height:.4g} m below the ground (placeholder or misplaced inertials): cg height taken as 0"
        )
    assumptions += mass.placeholders(max(float(np.hypot(*frame.point(w["centre"])[:2])) for w in wheels))
    if ov.load is None:
        assumptions.append(
            'load model "equal": every unit carries W/n (URDF has no load data; [load] model = "static" in the '
            "overlay for the rigid-body statics)"
        )
    unit_mass = sum(x["mass_kg"] for x in units)
    total = mass.total_kg if mass.total_kg > unit_mass else unit_mass * 1.1
    if total != mass.total_kg:
        assumptions.append(f"the units' masses exceed the total: total raised to {total:.4g} kg")
    v = ov.vehicle
    doc = {
        "format_version": 1,
        "name": v.name or robot.urdf.robot.name,
        "description": v.description or f"imported from {path.name} by agv-mj import-urdf",
        "frame": "iso8855",
        "dof": v.dof or 3,
        "body": {
            "mass_kg": round(total, 6),
            "cg_height_m": round(max(height, 0.0), 6),
            "yaw_inertia_kgm2": float(f"{mass.yaw_inertia_kgm2:.6g}"),
        },
        "load": to_doc(ov.load, skip_defaults=True) if ov.load is not None else {"model": "equal"},
        "units": units,
    }
    if ov.inputs is not None:
        doc["inputs"] = to_doc(ov.inputs, skip_defaults=True)
    check = self_check(to_toml(doc), b.targets, f"{file} (self-check of the imported vehicle)")
    return Imported(doc, assumptions, check)


def to_toml(doc: dict, header: str = "") -> str:
    """TOML text of a vehicle document with ``header`` as its leading comment."""
    return toml_text(doc, header)
