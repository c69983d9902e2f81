"""Finding the wheel units in a URDF joint tree: wheels, steering joints above them, fixed supports.

* wheel: a spin joint (continuous, or revolute over >= 2 pi) with a
  horizontal axis whose child link has a cylinder collision along that axis
  or a sphere collision; a mesh-only wheel needs ``radius_m`` from the overlay;
* steering joint: a revolute/continuous joint with a vertical axis above
  wheel(s) (through fixed joints only);
* fixed support: a link on a ``fixed`` joint with a sphere, box or cylinder
  collision touching the ground (ball and skid casters).

Refused with the cause: omni wheels (roller joints, non-parallel fixed axes)
and bases whose Gazebo plugin moves them holonomically (mecanum rollers not
in the joints), unless the overlay accepts the plugin.
"""

from __future__ import annotations

import math
import re

import numpy as np

from agv_mj.errors import Problem, SpecError
from agv_mj.urdf.parse import VERTICAL_TOL, Robot, collision_primitive

HOLONOMIC_PLUGINS = ("force_based_move", "planar_move", "mecanum", "omni")


def refuse_holonomic(robot: Robot, accept_plugin: bool) -> None:
    """Omni bases (roller joints) and holonomic Gazebo plugins are refused."""
    file = robot.file
    rollers = [j.name for j in robot.joints if re.search(r"roller", j.name, re.I)]
    if len(rollers) >= 3:
        raise SpecError(
            [
                Problem(
                    file,
                    "joints",
                    None,
                    f"has {len(rollers)} roller joints (e.g. {rollers[0]!r}): omni/mecanum wheels are not supported "
                    f"by the thesis's model (only fixed, steered and caster wheels)",
                )
            ]
        )
    holo = [p for p in robot.plugins if any(h in p.lower() for h in HOLONOMIC_PLUGINS)]
    if holo and not accept_plugin:
        raise SpecError(
            [
                Problem(
                    file,
                    "gazebo plugin",
                    holo[0],
                    "moves the base holonomically (x, y and yaw freely), which wheels without rollers cannot: this "
                    "looks like a mecanum/omni base "
                    "whose rollers are not in the URDF joints; such wheels are not supported",
                    hint="if the wheels really are conventional, set accept_holonomic_plugin = true in the overlay",
                )
            ]
        )


def _fixed_wheel_axis(robot: Robot, j):
    """Spin axis (child-link frame) of a wheel declared on a fixed joint: its cylinder collision's axis."""
    for c in robot.link(j.child).collisions:
        if c.geometry.cylinder is not None:
            origin = c.origin if c.origin is not None else np.eye(4)
            return origin[:3, 2]
    return None


def find_wheels(robot: Robot, overrides, overlay_file: str) -> list[dict]:
    """Every wheel: joint, name, centre and axis in the root frame, radius, child link."""
    problems, wheels = [], []
    for j in robot.joints:
        ovr = overrides.get(j.name)
        declared = ovr is not None and ovr.wheel
        if j.type == "fixed" and declared:
            a_link = _fixed_wheel_axis(robot, j)
            if a_link is None:
                problems.append(
                    Problem(
                        overlay_file,
                        f"units.{j.name}.wheel",
                        True,
                        f"declares a wheel, but the link {j.child!r} has no cylinder collision to give its axis",
                    )
                )
                continue
        elif declared:
            problems.append(
                Problem(
                    overlay_file,
                    f"units.{j.name}.wheel",
                    True,
                    f"does not apply: wheel = true declares a wheel on a fixed joint; {j.name!r} is a {j.type} joint",
                )
            )
            continue
        elif not robot.is_spin(j):
            continue
        else:
            a_link = np.asarray(j.axis if j.axis is not None else [1.0, 0, 0], dtype=float)
        Tc = robot.T(j.child)
        a = Tc[:3, :3] @ a_link
        if abs(a[2]) > VERTICAL_TOL:
            if declared:
                problems.append(
                    Problem(overlay_file, f"units.{j.name}.wheel", True, f"the cylinder of {j.child!r} has a vertical axis: not a wheel")
                )
            continue
        link = robot.link(j.child)
        prim = collision_primitive(link, a_link)
        radius_ovr = ovr.radius_m if ovr is not None else None
        if prim is None or prim[0] in ("mesh", "box"):
            if "wheel" not in (j.name + j.child).lower() and not declared:
                continue  # a roll joint of an arm, not a wheel
            if radius_ovr is None:
                problems.append(
                    Problem(
                        robot.file,
                        f"joint {j.name!r}",
                        None,
                        f"looks like a wheel but its link {j.child!r} has no cylinder or sphere collision (mesh "
                        f"only): its radius is unknown",
                        hint=f"give it in the overlay: [units.{j.name}] radius_m = ...",
                    )
                )
                continue
            centre, radius, note = Tc[:3, 3], float(radius_ovr), f"{j.name}: radius {radius_ovr} m from the overlay (mesh-only wheel)"
        else:
            centre = (Tc @ np.r_[prim[2], 1.0])[:3]
            radius, note = float(radius_ovr if radius_ovr is not None else prim[1]), None
            if radius_ovr is not None:
                note = f"{j.name}: radius {radius_ovr} m from the overlay (the URDF's collision says {prim[1]:.4g} m)"
        if declared:
            note = (
                note + "; " if note else ""
            ) + f"{j.name}: a wheel on a fixed joint (declared in the overlay), spinning about its cylinder's axis"
        wheels.append(
            dict(
                joint=j,
                name=j.name,
                centre=centre,
                radius=radius,
                axis=a / np.linalg.norm(a),
                link=j.child,
                note=note,
                radius_from_overlay=radius_ovr is not None,
            )
        )
    if problems:
        raise SpecError(problems)
    if not wheels:
        named = [f"{j.name!r} ({j.type})" for j in robot.joints if "wheel" in (j.name + j.child).lower()]
        hint = (
            f"joints named like wheels: {', '.join(named[:6])}{' ...' if len(named) > 6 else ''}; a wheel on a fixed "
            f"joint is declared in the overlay: [units.<joint>] wheel = true"
            if named
            else "a wheel on a fixed joint is declared in the overlay: [units.<joint>] wheel = true"
        )
        raise SpecError(
            [
                Problem(
                    robot.file,
                    "joints",
                    None,
                    "has no wheel: no continuous joint with a horizontal axis carries a cylinder or sphere collision",
                    hint=hint,
                )
            ]
        )
    return wheels


def rigid_joints(robot: Robot, wheels, groups) -> list[str]:
    """Movable joints between the root and a wheel that are neither its spin nor its steering joint.

    Suspension, rockers: taken as rigid.
    """
    by_child = robot.joint_of_child()
    steering = {sj.name for members in groups.values() for sj, _ in members}
    out = {}
    for w in wheels:
        ln = w["joint"].parent
        while ln in by_child:
            jj = by_child[ln]
            if jj.type != "fixed" and jj.name not in steering:
                out.setdefault(jj.name, (jj.type, []))[1].append(w["name"])
            ln = jj.parent
    return [
        f"joint {name!r} ({t}) above {', '.join(ws)}: taken as rigid at its zero position (suspension or rocker; the model has none)"
        for name, (t, ws) in out.items()
    ]


def ground_height(robot: Robot, wheels) -> float:
    """Wheel centre minus radius, the same for every wheel (else refused)."""
    grounds = np.array([w["centre"][2] - w["radius"] for w in wheels])
    if np.ptp(grounds) > 0.01:
        raise SpecError(
            [
                Problem(
                    robot.file,
                    "wheels",
                    [round(float(g), 4) for g in grounds],
                    "do not stand on one ground plane (centre height minus radius differs by more than 1 cm)",
                )
            ]
        )
    return float(grounds.mean())


def steering_joint_of(robot: Robot, w: dict, by_child: dict):
    """The vertical revolute/continuous joint above wheel ``w`` (through fixed joints), or None."""
    ln = w["joint"].parent
    while ln in by_child:
        jj = by_child[ln]
        if jj.type in ("revolute", "continuous") and robot.is_vertical(jj):
            return jj
        if jj.type != "fixed":
            return None
        ln = jj.parent
    return None


def group_by_steering(robot: Robot, wheels) -> tuple[list[dict], dict[str, list]]:
    """Fixed-axle wheels, and the wheels of each steering joint; non-parallel fixed axes are refused (omni)."""
    by_child = robot.joint_of_child()
    groups: dict[str, list] = {}
    fixed = []
    for w in wheels:
        sj = steering_joint_of(robot, w, by_child)
        if sj is None:
            fixed.append(w)
        else:
            groups.setdefault(sj.name, []).append((sj, w))
    if len(fixed) >= 2:
        a0 = fixed[0]["axis"]
        for w in fixed[1:]:
            ang = math.acos(min(1.0, abs(float(np.dot(a0, w["axis"])))))
            if ang > 0.2:
                raise SpecError(
                    [
                        Problem(
                            robot.file,
                            f"joint {w['name']!r}",
                            round(ang, 3),
                            "wheel axes are not parallel (an omni layout): omni wheels are not supported",
                        )
                    ]
                )
    return fixed, groups


def find_supports(robot: Robot, wheels, ground: float) -> list[dict]:
    """Fixed links touching the ground that carry no wheel: ball and skid casters."""
    wheel_links = {ln for w in wheels for ln in robot.subtree_links(w["link"])}
    carriers = {ln for w in wheels for ln in robot.ancestors(w["joint"].parent)}
    supports = []
    for j in robot.joints:
        if j.type != "fixed" or j.child in wheel_links or j.child in carriers:
            continue
        prim = collision_primitive(robot.link(j.child), None)
        if prim is None or prim[0] == "mesh":
            continue
        Tc = robot.T(j.child)
        c = (Tc @ np.r_[prim[2], 1.0])[:3]
        if prim[0] in ("sphere", "cylinder"):
            # A fixed cylinder with a horizontal axis rolls on its rim (kobuki).
            bottom, radius = c[2] - prim[1], prim[1]
        else:
            half_z = 0.5 * abs((Tc[:3, :3] @ np.asarray(prim[3]))[2])
            bottom, radius = c[2] - half_z, max(half_z, 1e-3)
        if abs(bottom - ground) < 0.01 and not any(np.hypot(*(c[:2] - w["centre"][:2])) < 1e-3 for w in wheels):
            supports.append(dict(name=j.name, centre=c, radius=float(radius), kind=prim[0], link=j.child))
    return supports
