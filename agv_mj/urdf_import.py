"""Build a vehicle spec from a URDF joint tree (yourdfpy, no meshes loaded).

What is recognised (positions in the root frame at zero joint angles):

* wheel: a ``continuous`` joint (or ``revolute`` with a range of at least
  2 pi) with a horizontal axis whose child link has a cylinder collision along
  that axis or a sphere collision. A wheel whose collision is a mesh needs
  ``radius_m`` from the overlay file. Driven when a ``<transmission>`` names
  its joint (or the overlay says so); a robot without transmissions has all
  its fixed-axle wheels driven.
* steering joint: a revolute/continuous joint with a vertical axis with
  wheel(s) below it. With a transmission it is a steered unit (``steering`` or
  ``driving_steering``); without one a free swivel, i.e. a ``caster`` whose
  trail is the horizontal distance from the swivel axis to the wheel centre.
  Two wheels on one steering joint (PR2's powered caster modules) become one
  unit at the module: a Type A unit with the pair's summed mass, spin inertia
  and cornering stiffness (the pair's differential is lumped).
* fixed support: a link on a ``fixed`` joint with a sphere, box or cylinder
  collision touching the ground (ball and skid casters) becomes a zero-trail
  ``caster`` with Coulomb side friction: an isotropic sliding support.
* ground: wheel centre height minus radius; masses, mass centre and inertias
  from the links' inertials.

Refused, with a message naming the cause: unexpanded xacro (``$(...)`` or
``${...}`` in a name or attribute, with its line); omni wheels (passive roller
joints, non-parallel driven axes); robots whose Gazebo plugin moves the base
holonomically (mecanum/omni bases whose rollers are not in the joints, e.g.
Ridgeback; ``accept_holonomic_plugin = true`` in the overlay overrides).

What URDF cannot give (motor and tyre data) comes from the overlay TOML or
the documented defaults (:data:`DEFAULTS`); every assumption is returned and
printed.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agv_mj.errors import Problem, SpecError

# Used when the overlay gives nothing; printed as assumptions.
DEFAULTS = {
    "motor": {
        "torque_constant_Nm_per_A": 0.05,
        "gear_ratio": 20.0,
        "rotor_inertia_kgm2": 1e-5,
        "viscous_damping_Nms_per_rad": 1e-4,
        "static_friction_Nm": 0.0,
    },
    "cornering_coefficient_per_rad": 10.0,  # C_alpha = this x static wheel load
    "rolling_resistance": {"model": "constant", "f_r": 0.02},
    "support_friction": 0.05,  # k_cn of sliding / ball supports
    "caster_side_friction": 0.01,  # k_cn of free swivel casters (thesis's CONCIC-2)
    "column_length_m": 0.0,
}

HOLONOMIC_PLUGINS = ("force_based_move", "planar_move", "mecanum", "omni")
VERTICAL_TOL = 0.1  # |axis . z| below this is horizontal, above 1 - this vertical
PARALLEL_TOL = 0.01  # rad, for "parallel" wheel axes (TurtleBot3's rpy -1.57 tilts them ~8e-4)


@dataclass
class Imported:
    """The spec document (plain dict, ready for TOML) and the assumptions made."""

    doc: dict
    assumptions: list[str] = field(default_factory=list)


def _problem(file, where, msg, value=None, hint=None):
    return Problem(file, where, value, msg, hint=hint)


def check_xacro(path: Path) -> list[Problem]:
    """Unexpanded xacro in names or attributes: one problem per occurrence (line, attribute)."""
    from lxml import etree

    file = str(path)
    try:
        tree = etree.parse(str(path))
    except etree.XMLSyntaxError as e:
        return [_problem(file, f"line {e.lineno}", f"is not well-formed XML: {e.msg}")]
    out = []
    for el in tree.iter():
        if not isinstance(el.tag, str):
            continue
        if el.tag.startswith("{") and "xacro" in el.tag:
            out.append(_problem(file, f"line {el.sourceline}", f"<{etree.QName(el).localname}> is a xacro element: this file is xacro saved as .urdf", hint="expand it first: xacro robot.urdf.xacro > robot.urdf"))
            continue
        for k, v in el.attrib.items():
            if "$(" in v or "${" in v:
                out.append(
                    _problem(file, f"line {el.sourceline}, <{el.tag} {k}=...>", f"unexpanded xacro substitution in attribute {k!r}", value=v, hint="expand the xacro (xacro robot.urdf.xacro > robot.urdf) or replace the substitution by a value")
                )
    return out


def _xml_facts(path: Path) -> tuple[set[str], list[str]]:
    """Joint names named by transmissions, and Gazebo plugin filenames."""
    from lxml import etree

    tree = etree.parse(str(path))
    trans = set()
    for t in tree.iter("transmission"):
        for j in t.iter("joint"):
            if j.get("name"):
                trans.add(j.get("name"))
    plugins = [p.get("filename", "") for p in tree.iter("plugin")]
    return trans, plugins


def _collision_primitive(link, axis_link: np.ndarray | None):
    """(kind, radius, centre offset in link frame) of the first usable collision."""
    for c in link.collisions:
        g = c.geometry
        origin = c.origin if c.origin is not None else np.eye(4)
        if g.cylinder is not None:
            cyl_axis = origin[:3, 2]
            if axis_link is None or abs(abs(float(np.dot(cyl_axis, axis_link))) - 1.0) < 0.01:
                return "cylinder", float(g.cylinder.radius), origin[:3, 3], float(g.cylinder.length)
        if g.sphere is not None:
            return "sphere", float(g.sphere.radius), origin[:3, 3], 0.0
        if g.box is not None:
            return "box", None, origin[:3, 3], [float(x) for x in g.box.size]
        if g.mesh is not None:
            return "mesh", None, origin[:3, 3], 0.0
    return None


def _inertia_root(u, link_name: str, T_root) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre in root, inertia tensor about the centre in root axes) of one link."""
    link = u.link_map[link_name]
    if link.inertial is None or link.inertial.mass is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    To = T_root @ (link.inertial.origin if link.inertial.origin is not None else np.eye(4))
    R = To[:3, :3]
    I = np.asarray(link.inertial.inertia if link.inertial.inertia is not None else np.zeros((3, 3)), dtype=float)
    return float(link.inertial.mass), To[:3, 3], R @ I @ R.T


def _subtree_links(u, link: str) -> list[str]:
    out, stack = [], [link]
    while stack:
        ln = stack.pop()
        out.append(ln)
        stack += [j.child for j in u.robot.joints if j.parent == ln]
    return out


def _load_overlay(path: str | None) -> dict:
    from agv_mj.spec import read_toml

    return read_toml(path) if path else {}


OVERLAY_KEYS = ("vehicle", "defaults", "units", "load", "inputs", "accept_holonomic_plugin")
UNIT_OVERRIDES = ("radius_m", "driven", "powered", "motor", "cornering_stiffness_N_per_rad", "rolling_resistance", "side_friction")
VEHICLE_KEYS = ("name", "description", "dof")


def _check_overlay(ov: dict, file: str) -> list[Problem]:
    """Unknown keys in the overlay's tables (the rest is checked when the spec is built)."""
    import difflib

    out = []

    def unknown(where, key, known):
        close = difflib.get_close_matches(key, known, n=1)
        out.append(Problem(file, f"{where}.{key}", None, "is not a known key here", choices=tuple(known), hint=f"did you mean '{close[0]}'?" if close else None))

    for k in ov.get("defaults", {}):
        if k not in DEFAULTS:
            unknown("defaults", k, list(DEFAULTS))
    for k in ov.get("vehicle", {}):
        if k not in VEHICLE_KEYS:
            unknown("vehicle", k, VEHICLE_KEYS)
    for name, t in ov.get("units", {}).items():
        if not isinstance(t, dict):
            out.append(Problem(file, f"units.{name}", t, "must be a table"))
            continue
        for k in t:
            if k not in UNIT_OVERRIDES:
                unknown(f"units.{name}", k, UNIT_OVERRIDES)
    return out


def import_urdf(path: str | Path, overlay: str | Path | None = None) -> Imported:
    """Read ``path`` and build the vehicle document. Raises :class:`SpecError`."""
    import yourdfpy

    path = Path(path)
    file = str(path)
    if not path.exists():
        raise SpecError([Problem(file, "", None, "file not found")])
    problems = check_xacro(path)
    if problems:
        raise SpecError(problems)
    ov = _load_overlay(str(overlay) if overlay else None)
    bad = [k for k in ov if k not in OVERLAY_KEYS]
    if bad:
        import difflib

        raise SpecError([Problem(str(overlay), k, None, "is not a known overlay table", choices=OVERLAY_KEYS, hint=(f"did you mean '{difflib.get_close_matches(k, OVERLAY_KEYS, n=1)[0]}'?" if difflib.get_close_matches(k, OVERLAY_KEYS, n=1) else None)) for k in bad])
    problems += _check_overlay(ov, str(overlay))
    if problems:
        raise SpecError(problems)
    try:
        u = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True, load_collision_meshes=False, build_collision_scene_graph=False)
    except Exception as e:  # yourdfpy raises plain ValueError/KeyError on bad files
        raise SpecError([Problem(file, "", None, f"cannot be parsed as URDF: {e}")]) from None
    root = u.base_link
    assumptions: list[str] = []
    trans, plugins = _xml_facts(path)
    defaults = {**DEFAULTS, **ov.get("defaults", {})}
    unit_ov = ov.get("units", {})

    # Refuse bases that URDF shows as holonomic.
    rollers = [j.name for j in u.robot.joints if re.search(r"roller", j.name, re.I)]
    if len(rollers) >= 3:
        raise SpecError([Problem(file, "joints", None, f"has {len(rollers)} roller joints (e.g. {rollers[0]!r}): omni/mecanum wheels are not supported by the thesis's model (only fixed, steered and caster wheels)")])
    holo = [p for p in plugins if any(h in p.lower() for h in HOLONOMIC_PLUGINS)]
    if holo and not ov.get("accept_holonomic_plugin", False):
        raise SpecError(
            [
                Problem(
                    file,
                    "gazebo plugin",
                    holo[0],
                    "moves the base holonomically (x, y and yaw freely), which wheels without rollers cannot: this looks like a mecanum/omni base "
                    "whose rollers are not in the URDF joints; such wheels are not supported",
                    hint="if the wheels really are conventional, set accept_holonomic_plugin = true in the overlay",
                )
            ]
        )

    def T(link):
        return u.get_transform(link, root)

    def axis_root(j):
        return T(j.child)[:3, :3] @ np.asarray(j.axis if j.axis is not None else [1.0, 0, 0], dtype=float)

    def is_spin(j):
        if j.type == "continuous":
            return True
        if j.type == "revolute" and j.limit is not None and j.limit.lower is not None and j.limit.upper is not None:
            return j.limit.upper - j.limit.lower >= 2 * math.pi - 1e-6
        return False

    # 1. Wheels.
    wheels = []
    for j in u.robot.joints:
        if not is_spin(j):
            continue
        a = axis_root(j)
        if abs(a[2]) > VERTICAL_TOL:
            continue
        link = u.link_map[j.child]
        a_link = np.asarray(j.axis if j.axis is not None else [1.0, 0, 0], dtype=float)
        prim = _collision_primitive(link, a_link)
        Tc = T(j.child)
        name = j.name
        ovr = unit_ov.get(name, {})
        if prim is None or prim[0] in ("mesh", "box"):
            if "wheel" not in (j.name + j.child).lower():
                continue  # a roll joint of an arm, not a wheel
            if "radius_m" not in ovr:
                problems.append(
                    Problem(file, f"joint {j.name!r}", None, f"looks like a wheel but its link {j.child!r} has no cylinder or sphere collision (mesh only): its radius is unknown", hint=f"give it in the overlay: [units.{j.name}] radius_m = ...")
                )
                continue
            centre = Tc[:3, 3]
            radius = float(ovr["radius_m"])
            assumptions.append(f"{name}: radius {radius} m from the overlay (mesh-only wheel)")
        else:
            if prim[0] == "cylinder" or prim[0] == "sphere":
                centre = (Tc @ np.r_[prim[2], 1.0])[:3]
                radius = float(ovr.get("radius_m", prim[1]))
            else:
                continue
        wheels.append(dict(joint=j, name=name, centre=centre, radius=radius, axis=a / np.linalg.norm(a), link=j.child))
    if problems:
        raise SpecError(problems)
    if not wheels:
        raise SpecError([Problem(file, "joints", None, "has no wheel: no continuous joint with a horizontal axis carries a cylinder or sphere collision")])

    # Ground: wheel centre minus radius, the same for every wheel.
    grounds = np.array([w["centre"][2] - w["radius"] for w in wheels])
    if np.ptp(grounds) > 0.01:
        raise SpecError([Problem(file, "wheels", [round(float(g), 4) for g in grounds], "do not stand on one ground plane (centre height minus radius differs by more than 1 cm)")])
    ground = float(grounds.mean())

    # 2. Steering joints above wheels.
    joints_by_child = {j.child: j for j in u.robot.joints}

    def steering_joint_of(w):
        ln = w["joint"].parent
        while ln in joints_by_child:
            jj = joints_by_child[ln]
            if jj.type in ("revolute", "continuous") and abs(axis_root(jj)[2]) > 1 - VERTICAL_TOL:
                return jj
            if jj.type != "fixed":
                return None
            ln = jj.parent
        return None

    known_units = {w["name"] for w in wheels} | {j.name for j in u.robot.joints}
    for name in unit_ov:
        if name not in known_units:
            import difflib

            close = difflib.get_close_matches(name, sorted(known_units), n=1)
            problems.append(Problem(str(overlay), f"units.{name}", None, "names no joint of this URDF", hint=f"did you mean '{close[0]}'?" if close else None))
    if problems:
        raise SpecError(problems)

    groups: dict[str, list] = {}
    fixed_wheels = []
    for w in wheels:
        sj = steering_joint_of(w)
        if sj is None:
            fixed_wheels.append(w)
        else:
            groups.setdefault(sj.name, []).append((sj, w))

    # Omni check: driven fixed wheels must have parallel axes (or be coaxial).
    if len(fixed_wheels) >= 2:
        a0 = fixed_wheels[0]["axis"]
        for w in fixed_wheels[1:]:
            ang = math.acos(min(1.0, abs(float(np.dot(a0, w["axis"])))))
            if ang > 0.2:
                raise SpecError([Problem(file, f"joint {w['name']!r}", round(ang, 3), "wheel axes are not parallel (an omni layout): omni wheels are not supported")])

    # 3. Fixed supports (ball / skid casters): fixed links touching the ground.
    supports = []
    wheel_links = {ln for w in wheels for ln in _subtree_links(u, w["link"])}
    # Links that carry wheels (the base and its frames) are not supports.
    carriers = set()
    for w in wheels:
        ln = w["joint"].parent
        while True:
            carriers.add(ln)
            if ln not in joints_by_child:
                break
            ln = joints_by_child[ln].parent
    for j in u.robot.joints:
        if j.type != "fixed" or j.child in wheel_links or j.child in carriers:
            continue
        link = u.link_map[j.child]
        prim = _collision_primitive(link, None)
        if prim is None or prim[0] == "mesh":
            continue
        Tc = T(j.child)
        c = (Tc @ np.r_[prim[2], 1.0])[:3]
        if prim[0] == "sphere":
            bottom, radius = c[2] - prim[1], prim[1]
        elif prim[0] == "cylinder":
            # A fixed cylinder with a horizontal axis rolls on its rim (kobuki).
            bottom, radius = c[2] - prim[1], prim[1]
        else:
            half_z = 0.5 * abs((Tc[:3, :3] @ np.asarray(prim[3]))[2])
            bottom, radius = c[2] - half_z, max(half_z, 1e-3)
        if abs(bottom - ground) < 0.01 and not any(np.hypot(*(c[:2] - w["centre"][:2])) < 1e-3 for w in wheels):
            supports.append(dict(name=j.name, centre=c, radius=float(radius), kind=prim[0], link=j.child))

    # Mass properties of the whole robot.
    total_m, first, links = 0.0, np.zeros(3), []
    for ln in u.link_map:
        m, c, I = _inertia_root(u, ln, T(ln))
        if m > 0:
            links.append((ln, m, c, I))
            total_m += m
            first += m * c
    if total_m <= 0:
        raise SpecError([Problem(file, "inertial", None, "no link has a mass: the vehicle's mass is unknown")])
    cg = first / total_m
    Izz = sum(I[2, 2] + m * ((c[0] - cg[0]) ** 2 + (c[1] - cg[1]) ** 2) for _, m, c, I in links)

    def link_mass(names):
        return sum(m for ln, m, _, _ in links if ln in names)

    def inertia_about(names, point, axis):
        axis = np.asarray(axis) / np.linalg.norm(axis)
        tot = 0.0
        for ln, m, c, I in links:
            if ln in names:
                r = c - point
                r_perp = r - np.dot(r, axis) * axis
                tot += float(axis @ I @ axis) + m * float(r_perp @ r_perp)
        return tot

    n_units = len(fixed_wheels) + len(groups) + len(supports)
    Fz_share = total_m * 9.81 / n_units
    C_default = defaults["cornering_coefficient_per_rad"] * Fz_share
    assumptions.append(
        f"cornering stiffness {C_default:.4g} N/rad per wheel = {defaults['cornering_coefficient_per_rad']} /rad x the equal static load {Fz_share:.4g} N (URDF has no tyre data)"
    )
    rr = dict(defaults["rolling_resistance"])
    assumptions.append(f"rolling resistance {rr} for every unit")
    any_trans = bool(trans)
    if not any_trans:
        assumptions.append("no <transmission> in the file: every fixed-axle wheel is taken as driven, steering joints as motor-steered")
    motor = dict(defaults["motor"])

    def pos(p):
        return [round(float(p[0] - cg[0]), 6), round(float(p[1] - cg[1]), 6)]

    units = []
    driven_names = []
    # Fixed wheels: driving (if driven) or free-rolling supports.
    for w in fixed_wheels:
        ovr = unit_ov.get(w["name"], {})
        driven = ovr.get("driven", (w["joint"].name in trans) if any_trans else True)
        names = set(_subtree_links(u, w["link"]))
        m = max(link_mass(names), 1e-3)
        ib = max(inertia_about(names, w["centre"], w["axis"]), 1e-6)
        if not driven:
            assumptions.append(f"{w['name']}: a fixed wheel without transmission: taken as driven anyway (the spec has no undriven fixed wheel)")
        unit = {
            "name": w["name"],
            "kind": "driving",
            "position_m": pos(w["centre"]),
            "radius_m": round(w["radius"], 6),
            "mass_kg": round(m, 6),
            "spin_inertia_kgm2": float(f"{ib:.6g}"),
            "cornering_stiffness_N_per_rad": float(f"{ovr.get('cornering_stiffness_N_per_rad', C_default):.6g}"),
            "rolling_resistance": ovr.get("rolling_resistance", rr),
            "motor": {**motor, **ovr.get("motor", {})},
        }
        units.append(unit)
        driven_names.append(w["name"])
    # Steering joints.
    for sname, members in groups.items():
        sj = members[0][0]
        ovr = unit_ov.get(sname, {})
        A = T(sj.child)[:3, 3]
        ws = [w for _, w in members]
        centre = np.mean([w["centre"] for w in ws], axis=0)
        radius = float(np.mean([w["radius"] for w in ws]))
        names = set(_subtree_links(u, sj.child))
        m = max(link_mass(names), 1e-3)
        ib = sum(max(inertia_about(set(_subtree_links(u, w["link"])), w["centre"], w["axis"]), 1e-6) for w in ws)
        ist = max(inertia_about(names, A, [0, 0, 1]), 1e-6)
        heading = np.array([ws[0]["axis"][1], -ws[0]["axis"][0]])  # spin axis x up
        d_vec = centre[:2] - A[:2]
        along = float(np.dot(d_vec, heading))
        across = float(heading[0] * d_vec[1] - heading[1] * d_vec[0])
        column = max(float(A[2] - centre[2]), 0.0) if A[2] > centre[2] else defaults["column_length_m"]
        powered = ovr.get("powered", (sj.name in trans) if any_trans else True)
        wheels_driven = any(w["joint"].name in trans for w in ws) if any_trans else True
        if len(ws) > 1:
            assumptions.append(f"{sname}: {len(ws)} wheels on one steering joint (a powered caster module) lumped into one unit at the module centre")
        if not powered:
            # Free swivel caster: trail behind the swivel axis.
            trail = abs(along)
            units.append(
                {
                    "name": sname,
                    "kind": "caster",
                    "position_m": pos(A),
                    "radius_m": round(radius, 6),
                    "mass_kg": round(m, 6),
                    "spin_inertia_kgm2": float(f"{ib:.6g}"),
                    "steer_inertia_kgm2": float(f"{ist:.6g}"),
                    "caster": {"trail_m": round(trail, 6), "column_length_m": round(column, 6)},
                    "side_friction": ovr.get("side_friction", {"law": "coulomb", "k_cn": defaults["caster_side_friction"]}),
                    "rolling_resistance": ovr.get("rolling_resistance", rr),
                }
            )
            assumptions.append(f"{sname}: a swivel without transmission: a free caster with trail {trail:.4g} m, Coulomb side friction")
            continue
        offset = abs(across) if len(ws) == 1 else 0.0
        if abs(along) > 1e-4 and len(ws) == 1:
            assumptions.append(f"{sname}: the wheel centre is {along:.4g} m along the heading from the steering axis; Type A keeps only the lateral offset {offset:.4g} m")
        y_out = pos(A)[1]
        if offset > 0 and abs(y_out) < 1e-9:
            offset = 0.0
            assumptions.append(f"{sname}: on the centre line, so its Type A offset is taken as 0")
        lim = sj.limit
        unit = {
            "name": sname,
            "kind": "driving_steering" if wheels_driven else "steering",
            "position_m": pos(A),
            "radius_m": round(radius, 6),
            "mass_kg": round(m, 6),
            "spin_inertia_kgm2": float(f"{ib:.6g}"),
            "steer_inertia_kgm2": float(f"{ist:.6g}"),
            "cornering_stiffness_N_per_rad": float(f"{ovr.get('cornering_stiffness_N_per_rad', C_default * len(ws)):.6g}"),
            "rolling_resistance": ovr.get("rolling_resistance", rr),
            "steering": {"type": "A", "offset_m": round(offset, 6), "column_length_m": round(column, 6)},
        }
        has_range = lim is not None and lim.lower is not None and lim.upper is not None and lim.upper - lim.lower < 2 * math.pi
        # A continuous hinge that still carries limits (the racecar's right one) keeps them.
        unit["steer_limits_rad"] = [float(lim.lower), float(lim.upper)] if has_range else [-math.pi, math.pi]
        if wheels_driven:
            unit["motor"] = {**motor, **ovr.get("motor", {})}
            driven_names.append(sname)
        units.append(unit)
    for s in supports:
        k = defaults["support_friction"]
        units.append(
            {
                "name": s["name"],
                "kind": "caster",
                "position_m": pos(s["centre"]),
                "radius_m": round(s["radius"], 6),
                "mass_kg": max(round(link_mass({s["link"]}), 6), 1e-3),
                "spin_inertia_kgm2": float(f"{max(0.5 * max(link_mass({s['link']}), 1e-3) * s['radius'] ** 2, 1e-7):.6g}"),
                "steer_inertia_kgm2": float(f"{max(0.5 * max(link_mass({s['link']}), 1e-3) * s['radius'] ** 2, 1e-7):.6g}"),
                "caster": {"trail_m": 0.0, "column_length_m": 0.0},
                "side_friction": {"law": "coulomb", "k_cn": k},
                "rolling_resistance": {"model": "constant", "f_r": k},
            }
        )
        assumptions.append(f"{s['name']}: a fixed {s['kind']} support without swivel, taken as a zero-trail caster with Coulomb friction {k} sideways and along (an isotropic sliding support)")
    assumptions.append(f"motor data {motor} for every driven unit (URDF has none)")
    assumptions.append(
        f"mass {total_m:.4g} kg, mass centre ({cg[0]:.4g}, {cg[1]:.4g}) m in the root frame at height {cg[2] - ground:.4g} m, yaw inertia {Izz:.4g} kg m^2, "
        f"all from the links' inertials; ground at z = {ground:.4g} m of the root frame (wheel centre minus radius); unit positions are relative to the mass centre"
    )

    vehicle_ov = ov.get("vehicle", {})
    unit_mass = sum(x["mass_kg"] for x in units)
    mass = total_m if total_m > unit_mass else unit_mass * 1.1
    if mass != total_m:
        assumptions.append(f"the units' masses exceed the total: total raised to {mass:.4g} kg")
    doc = {
        "format_version": 1,
        "name": vehicle_ov.get("name", u.robot.name),
        "description": vehicle_ov.get("description", f"imported from {path.name} by agv-mj import-urdf"),
        "frame": "iso8855",
        "dof": vehicle_ov.get("dof", 3),
        "body": {
            "mass_kg": round(mass, 6),
            "cg_height_m": round(max(float(cg[2] - ground), 0.0), 6),
            "yaw_inertia_kgm2": float(f"{Izz:.6g}"),
        },
        "load": ov.get("load", {"model": "equal"}),
        "units": units,
    }
    if "inputs" in ov:
        doc["inputs"] = ov["inputs"]
    return Imported(doc, assumptions)


# ------------------------------------------------------------------ TOML out


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"cannot write {v} to TOML")
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def to_toml(doc: dict, header: str = "") -> str:
    """TOML text of a vehicle document (scalars, inline tables, [body], [[units]], ...)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()] + ([""] if header else [])
    tables = {k: v for k, v in doc.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in doc.items() if isinstance(v, list) and v and isinstance(v[0], dict)}
    for k, v in doc.items():
        if k not in tables and k not in arrays:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in tables.items():
        lines += ["", f"[{k}]"]
        sub = {kk: vv for kk, vv in v.items() if isinstance(vv, dict) and vv and all(isinstance(x, dict) for x in vv.values())}
        for kk, vv in v.items():
            if kk not in sub:
                lines.append(f"{kk} = {_toml_value(vv)}")
        for kk, vv in sub.items():
            lines += ["", f"[{k}.{kk}]"] + [f"{n} = {_toml_value(x)}" for n, x in vv.items()]
    for k, items in arrays.items():
        for it in items:
            lines += ["", f"[[{k}]]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in it.items()]
    return "\n".join(lines) + "\n"
