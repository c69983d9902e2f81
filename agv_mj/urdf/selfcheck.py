"""The import's self-check: every wheel rebuilt from the written vehicle file against the URDF's forward kinematics.

The vehicle file's text is parsed back (as a user's run would read it); each
unit's wheel centre, spin axis and radius at the URDF's zero joint angles are
rebuilt with :meth:`Unit.wheel_centre_xy` and compared with the URDF wheels
(yourdfpy forward kinematics) mapped into the vehicle frame. A unit that
lumps several wheels (a powered caster module) is compared with their mean.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

import numpy as np

from agv_mj.errors import Problem, SpecError

TOL_M = 1e-3
TOL_RAD = 1e-3


@dataclass(frozen=True)
class Target:
    """What the URDF says one unit's wheel must be: vehicle-frame centre (z above ground), axis, radius (None: not in the URDF)."""

    unit: str
    wheels: tuple[str, ...]
    centre: np.ndarray
    axis: np.ndarray | None
    radius: float | None
    angle_rad: float = 0.0  # the unit's steering angle at the URDF's zero (steered units)
    height: bool = True  # False for ground supports: a URDF often lifts them a little; the import reports the gap


def rebuilt(u, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Wheel centre (x, y, height) and spin axis of unit ``u`` at steering or swivel angle ``angle``."""
    if u.kind == "caster":
        angle = u.caster.initial_angle_rad
    elif not u.steered:
        angle = 0.0
    x, y = u.wheel_centre_xy(angle)
    return np.array([float(x), float(y), u.radius_m]), np.array([-math.sin(angle), math.cos(angle), 0.0])


def self_check(text: str, targets: list[Target], file: str) -> str:
    """One summary line; raises :class:`SpecError` naming each wheel beyond 1 mm or 1 mrad."""
    from agv_mj.vehicle.load import parse_spec

    spec = parse_spec(tomllib.loads(text), file=file)
    by_name = {u.name: u for u in spec.units}
    problems, worst = [], {"centre": (0.0, ""), "axis": (0.0, ""), "radius": (0.0, "")}

    def record(kind, value, who):
        if value > worst[kind][0]:
            worst[kind] = (value, who)

    for t in targets:
        u = by_name[t.unit]
        c, a = rebuilt(u, t.angle_rad)
        who = t.unit if t.wheels == (t.unit,) else f"{t.unit} ({', '.join(t.wheels)})"
        if not t.height:
            c[2] = t.centre[2]
        dc = float(np.linalg.norm(c - t.centre))
        record("centre", dc, who)
        if dc > TOL_M:
            problems.append(
                Problem(
                    file,
                    f"wheel {who}",
                    None,
                    f"self-check: the vehicle file puts the wheel centre at {np.round(c, 4).tolist()} m, the URDF at "
                    f"{np.round(t.centre, 4).tolist()} m ({dc * 1e3:.3g} mm apart, allowed 1 mm)",
                )
            )
        if t.axis is not None:
            da = math.acos(min(1.0, abs(float(np.dot(a, t.axis / np.linalg.norm(t.axis))))))
            record("axis", da, who)
            if da > TOL_RAD:
                problems.append(
                    Problem(
                        file,
                        f"wheel {who}",
                        None,
                        f"self-check: the spin axis differs from the URDF's by {da * 1e3:.3g} mrad (allowed 1 mrad)",
                    )
                )
        if t.radius is not None:
            dr = abs(u.radius_m - t.radius)
            record("radius", dr, who)
            if dr > TOL_M:
                problems.append(Problem(file, f"wheel {who}", None, f"self-check: radius {u.radius_m} m against the URDF's {t.radius} m"))
    if problems:
        raise SpecError(problems)
    (c, cw), (a, aw), (r, rw) = worst["centre"], worst["axis"], worst["radius"]
    return (
        f"self-check: {len(targets)} units rebuilt from the vehicle file against the URDF's forward kinematics: "
        f"worst centre {c * 1e3:.3g} mm{f' ({cw})' if cw else ''}, axis {a * 1e3:.3g} mrad{f' ({aw})' if aw else ''}, "
        f"radius {r * 1e3:.3g} mm{f' ({rw})' if rw else ''} (limits 1 mm, 1 mrad)"
    )
