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

from dataclasses import dataclass, field
from pathlib import Path

from agv_mj.errors import Problem, SpecError
from agv_mj.formats.declare import to_doc
from agv_mj.formats.validate import parse
from agv_mj.formats.files import read_toml, toml_text
from agv_mj.formats.overlay import Overlay
from agv_mj.urdf import detect
from agv_mj.urdf.mass import MassProperties
from agv_mj.urdf.parse import read_robot
from agv_mj.urdf.units import UnitBuilder


@dataclass
class Imported:
    """The spec document (plain dict, ready for TOML) and the assumptions made."""

    doc: dict
    assumptions: list[str] = field(default_factory=list)


def read_overlay(path: str | Path | None) -> Overlay:
    if path is None:
        return Overlay()
    return parse(Overlay, read_toml(path), str(path))


def import_urdf(path: str | Path, overlay: str | Path | None = None) -> Imported:
    """Read ``path`` and build the vehicle document. Raises :class:`SpecError`."""
    path = Path(path)
    file = str(path)
    if not path.exists():
        raise SpecError([Problem(file, "", None, "file not found")])
    if path.is_dir():
        raise SpecError([Problem(file, "", None, "is a folder, not a URDF file")])
    ov = read_overlay(overlay)
    robot = read_robot(path)
    detect.refuse_holonomic(robot, ov.accept_holonomic_plugin)
    wheels = detect.find_wheels(robot, ov.units)
    ground = detect.ground_height(robot, wheels)
    detect.check_override_names(robot, wheels, ov.units, str(overlay))
    fixed, groups = detect.group_by_steering(robot, wheels)
    supports = detect.find_supports(robot, wheels, ground)
    mass = MassProperties(robot)

    b = UnitBuilder(robot, mass, ov, len(fixed) + len(groups) + len(supports))
    assumptions = [w["note"] for w in wheels if w["note"]] + b.assumptions
    b.assumptions = assumptions
    units = [b.fixed_wheel(w) for w in fixed]
    units += [b.steering_group(sname, members) for sname, members in groups.items()]
    units += [b.support(s) for s in supports]
    cg = mass.cg
    assumptions.append(f"motor data {b.motor} for every driven unit (URDF has none)")
    assumptions.append(
        f"mass {mass.total_kg:.4g} kg, mass centre ({cg[0]:.4g}, {cg[1]:.4g}) m in the root frame at height {cg[2] - ground:.4g} m, yaw inertia {mass.yaw_inertia_kgm2:.4g} kg m^2, "
        f"all from the links' inertials; ground at z = {ground:.4g} m of the root frame (wheel centre minus radius); unit positions are relative to the mass centre"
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
            "cg_height_m": round(max(float(cg[2] - ground), 0.0), 6),
            "yaw_inertia_kgm2": float(f"{mass.yaw_inertia_kgm2:.6g}"),
        },
        "load": to_doc(ov.load, skip_defaults=True) if ov.load is not None else {"model": "equal"},
        "units": units,
    }
    if ov.inputs is not None:
        doc["inputs"] = to_doc(ov.inputs, skip_defaults=True)
    return Imported(doc, assumptions)


def to_toml(doc: dict, header: str = "") -> str:
    """TOML text of a vehicle document with ``header`` as its leading comment."""
    return toml_text(doc, header)
