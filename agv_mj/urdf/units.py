"""Turning the wheels, steering groups and supports found in a URDF into the vehicle file's units.

Positions are in the vehicle frame (:mod:`agv_mj.urdf.frame`: x from the
wheels, origin below the mass centre); signs are kept: a Type A offset is
positive outwards and negative inboard, a caster's wheel ahead of its swivel
is a trailing caster turned by pi (``initial_angle_rad``). What URDF cannot
say comes from the overlay's ``[defaults]`` and ``[units.<joint>]``; every
such choice is returned as an assumption, and each unit leaves a
:class:`~agv_mj.urdf.selfcheck.Target` for the self-check.
"""

from __future__ import annotations

import math
import re

import numpy as np

from agv_mj.formats.declare import overridden, to_doc
from agv_mj.formats.overlay import Overlay
from agv_mj.urdf.frame import SNAP_RAD, VehicleFrame
from agv_mj.urdf.mass import MassProperties
from agv_mj.urdf.parse import Robot
from agv_mj.urdf.selfcheck import Target

PLACEHOLDER_MASS_KG = 1e-3  # a unit whose links weigh nothing (the spec needs a mass > 0; a thousandth of a kilogram leaves the dynamics)
NOISE_M = 5e-4  # offsets below this are taken as zero (and reported)


def _g6(x: float) -> float:
    return float(f"{x:.6g}")


def _r6(x: float) -> float:
    return round(float(x), 6) + 0.0  # no -0.0 in the file


def heading_of(axis_v) -> float:
    """Rolling direction of a wheel with spin axis ``axis_v`` (vehicle frame), the one nearer +x, in (-pi/2, pi/2]."""
    h = math.atan2(-axis_v[0], axis_v[1])  # axis = (-sin h, cos h)
    if h > math.pi / 2 + 1e-12:
        h -= math.pi
    elif h <= -math.pi / 2 + 1e-12:
        h += math.pi
    return h


class UnitBuilder:
    """Unit documents of one import; ``assumptions`` collects what was assumed, ``targets`` what the self-check compares."""

    def __init__(self, robot: Robot, mass: MassProperties, overlay: Overlay, frame: VehicleFrame, n_units: int):
        self.robot, self.mass, self.ov, self.frame = robot, mass, overlay, frame
        self.defaults = overlay.defaults
        self.assumptions: list[str] = []
        self._unit_names: dict[str, str] = {}  # URDF joint -> unit name
        self.targets: list[Target] = []
        share = mass.total_kg * 9.81 / n_units
        self.C_default = self.defaults.cornering_coefficient_per_rad * share
        self.assumptions.append(
            f"cornering stiffness {self.C_default:.4g} N/rad per wheel = "
            f"{self.defaults.cornering_coefficient_per_rad} /rad x the equal static load {share:.4g} N (URDF has no tyre data)"
        )
        self.rr = to_doc(self.defaults.rolling_resistance)
        self.assumptions.append(f"rolling resistance {self.rr} for every unit")
        self.any_trans = bool(robot.transmissions)
        if not self.any_trans:
            self.assumptions.append(
                "no <transmission> in the file: every fixed-axle wheel is taken as driven, steering joints as motor-steered"
            )
        self.motor = to_doc(self.defaults.motor)

    def pos(self, p_root) -> list[float]:
        v = self.frame.point(p_root)
        return [_r6(v[0]), _r6(v[1])]

    def _ovr(self, name):
        return self.ov.units.get(name)

    def _get(self, name, key, default):
        o = self._ovr(name)
        v = getattr(o, key) if o is not None else None
        return default if v is None else v

    def _motor(self, name) -> dict:
        o = self._ovr(name)
        return overridden(self.motor, o.motor) if o is not None and o.motor is not None else dict(self.motor)

    def _rolling(self, name) -> dict:
        o = self._ovr(name)
        return to_doc(o.rolling_resistance) if o is not None and o.rolling_resistance is not None else self.rr

    def _unit_mass(self, name: str, m: float) -> float:
        """A unit's mass from its links; none (0 or no inertial) gets the placeholder :data:`PLACEHOLDER_MASS_KG`, said."""
        if m > 0:
            return m
        self.assumptions.append(
            f"{name}: its links have no mass (0 or no <inertial>): the unit gets a placeholder of {PLACEHOLDER_MASS_KG:g} kg"
        )
        return PLACEHOLDER_MASS_KG

    def unit_name(self, joint: str) -> str:
        """The unit name for a URDF joint: the joint's name where it is a valid unit name, else its letters, digits, '_' and '-'
        (other characters as '_', a leading '_' before a digit), said once among the assumptions."""
        names = self._unit_names
        if joint not in names:
            name = re.sub(r"[^A-Za-z0-9_-]", "_", joint)[:64] or "_"
            if not re.match(r"[A-Za-z_]", name):
                name = ("_" + name)[:64]
            while name in names.values():
                name = (name[:60] + "_" + str(len(names)))[:64]
            if name != joint:
                self.assumptions.append(f"{joint}: named {name!r} as a unit (unit names are letters, digits, '_' and '-')")
            names[joint] = name
        return names[joint]

    def _target(self, unit: str, ws, angle=0.0) -> None:
        centre = self.frame.point(np.mean([w["centre"] for w in ws], axis=0))
        radius = None if any(w["radius_from_overlay"] for w in ws) else float(np.mean([w["radius"] for w in ws]))
        self.targets.append(
            Target(self.unit_name(unit), tuple(w["name"] for w in ws), centre, self.frame.direction(ws[0]["axis"]), radius, angle)
        )

    def fixed_wheel(self, w) -> dict:
        r = self.robot
        driven = self._get(w["name"], "driven", (w["joint"].name in r.transmissions) if self.any_trans else True)
        names = set(r.subtree_links(w["link"]))
        m = self._unit_mass(w["name"], self.mass.mass_of(names))
        ib = max(self.mass.inertia_about(names, w["centre"], w["axis"]), 1e-6)
        if not driven:
            self.assumptions.append(
                f"{w['name']}: a fixed wheel without transmission: taken as driven anyway (the spec has no undriven fixed wheel)"
            )
        self._target(w["name"], [w])
        return {
            "name": self.unit_name(w["name"]),
            "kind": "driving",
            "position_m": self.pos(w["centre"]),
            "radius_m": _r6(w["radius"]),
            "mass_kg": _r6(m),
            "spin_inertia_kgm2": _g6(ib),
            "cornering_stiffness_N_per_rad": _g6(self._get(w["name"], "cornering_stiffness_N_per_rad", self.C_default)),
            "rolling_resistance": self._rolling(w["name"]),
            "motor": self._motor(w["name"]),
        }

    def steering_group(self, sname: str, members) -> dict:
        """One unit per steering joint: a free caster, or a (driving-)steering unit with its signed offset."""
        r, mp, fr = self.robot, self.mass, self.frame
        sj = members[0][0]
        A_root = r.T(sj.child)[:3, 3]
        A = fr.point(A_root)
        ws = [w for _, w in members]
        centre = fr.point(np.mean([w["centre"] for w in ws], axis=0))
        radius = float(np.mean([w["radius"] for w in ws]))
        names = set(r.subtree_links(sj.child))
        m = self._unit_mass(sname, mp.mass_of(names))
        ib = sum(max(mp.inertia_about(set(r.subtree_links(w["link"])), w["centre"], w["axis"]), 1e-6) for w in ws)
        ist = max(mp.inertia_about(names, A_root, [0, 0, 1]), 1e-6)
        h0 = heading_of(fr.direction(ws[0]["axis"]))
        hx, hy = math.cos(h0), math.sin(h0)
        dx, dy = centre[0] - A[0], centre[1] - A[1]
        along = hx * dx + hy * dy  # wheel centre ahead of the steering axis
        across = hx * dy - hy * dx  # ... and to the left of the heading
        column = float(A[2] - centre[2]) if A[2] > centre[2] else self.defaults.column_length_m
        powered = self._get(sname, "powered", (sj.name in r.transmissions) if self.any_trans else True)
        wheels_driven = any(w["joint"].name in r.transmissions for w in ws) if self.any_trans else True
        if len(ws) > 1:
            self.assumptions.append(
                f"{sname}: {len(ws)} wheels on one steering joint (a powered caster module) lumped into one unit at the module centre"
            )
        base = {
            "name": self.unit_name(sname),
            "position_m": [_r6(A[0]), _r6(A[1])],
            "radius_m": _r6(radius),
            "mass_kg": _r6(m),
            "spin_inertia_kgm2": _g6(ib),
            "steer_inertia_kgm2": _g6(ist),
        }
        if not powered:
            why = "the overlay says powered = false" if self._get(sname, "powered", None) is False else "no <transmission> names it"
            trail = math.hypot(dx, dy)
            # The wheel trails the swivel by d in direction zeta + pi: zeta = 0 trailing straight back, pi leading.
            zeta = math.atan2(-dy, -dx) if trail > 1e-9 else h0
            zeta = math.pi if zeta <= -math.pi + 1e-9 else zeta
            zeta = _r6(zeta)
            role = "trailing" if abs(zeta) < math.pi / 2 else "leading (initial angle pi: it swings round to trail once it rolls)"
            self.assumptions.append(
                f"{sname}: a swivel ({why}): a free caster, trail {trail:.4g} m, {role}, initial angle {zeta:.4g} "
                f"rad, Coulomb side friction"
            )
            if trail > 1e-9 and abs(across) > NOISE_M:
                self.assumptions.append(
                    f"{sname}: the wheel sits {across:.4g} m beside the line from its swivel along its rolling "
                    f"direction, which a caster of the spec cannot hold"
                )
            self._target(sname, ws, zeta)
            side = self._ovr(sname).side_friction if self._ovr(sname) is not None else None
            return {
                **base,
                "kind": "caster",
                "caster": {"trail_m": _r6(trail), "column_length_m": _r6(max(column, 0.0)), "initial_angle_rad": zeta},
                "side_friction": to_doc(side) if side is not None else {"law": "coulomb", "k_cn": self.defaults.caster_side_friction},
                "rolling_resistance": self._rolling(sname),
            }
        side = math.copysign(1.0, A[1]) if A[1] != 0 else 0.0
        if abs(along) > NOISE_M and abs(along) > abs(across):
            steering = {"type": "B", "offset_m": _r6(along), "column_length_m": _r6(max(column, 0.0)), "inclination_rad": 0.0}
            self.assumptions.append(
                f"{sname}: the wheel centre is {along:.4g} m {'ahead of' if along > 0 else 'behind'} the steering "
                f"axis along its rolling direction: a Type B column with no inclination"
            )
            if abs(across) > NOISE_M:
                self.assumptions.append(f"{sname}: its lateral offset {across:.4g} m cannot be held with the longitudinal one")
        else:
            offset = side * across if side else 0.0
            if abs(offset) > NOISE_M:
                self.assumptions.append(
                    f"{sname}: Type A offset {offset:.4g} m ({'outboard' if offset > 0 else 'inboard'} of the steering axis)"
                )
            elif abs(across) > 1e-9:
                self.assumptions.append(f"{sname}: offset {across:.3g} m below {NOISE_M * 1e3:g} mm taken as 0")
                offset = 0.0
            if not side and abs(across) > NOISE_M:
                self.assumptions.append(
                    f"{sname}: on the centre line, where a Type A offset has no outward side: its offset {across:.4g} m is lost"
                )
            if abs(along) > 1e-9:
                self.assumptions.append(f"{sname}: the wheel centre's {along:.3g} m along the rolling direction is dropped")
            steering = {"type": "A", "offset_m": _r6(offset), "column_length_m": _r6(max(column, 0.0))}
        lim = sj.limit
        has_range = lim is not None and lim.lower is not None and lim.upper is not None and lim.upper - lim.lower < 2 * math.pi
        limits = [float(lim.lower), float(lim.upper)] if has_range else [-math.pi, math.pi]
        if abs(h0) > SNAP_RAD:
            # The file's steering angle is measured from x; the joint's zero points the wheel along h0.
            limits = [max(-math.pi, limits[0] + h0), min(math.pi, limits[1] + h0)]
            self.assumptions.append(
                f"{sname}: at the joint's zero the wheel rolls at {h0:.4g} rad from x: the file's steering angle is "
                f"the joint angle + {h0:.4g} rad"
            )
        else:
            h0 = 0.0
        self._target(sname, ws, h0)
        unit = {
            **base,
            "kind": "driving_steering" if wheels_driven else "steering",
            "cornering_stiffness_N_per_rad": _g6(self._get(sname, "cornering_stiffness_N_per_rad", self.C_default * len(ws))),
            "rolling_resistance": self._rolling(sname),
            "steering": steering,
            # A continuous hinge that still carries limits (the racecar's right one) keeps them.
            "steer_limits_rad": limits,
        }
        if wheels_driven:
            unit["motor"] = self._motor(sname)
        return unit

    def support(self, s) -> dict:
        o = self._ovr(s["name"])
        k = self.defaults.support_friction
        m = self._unit_mass(s["name"], self.mass.mass_of({s["link"]}))
        inertia = _g6(max(0.5 * max(m, 1e-3) * s["radius"] ** 2, 1e-7))
        side = to_doc(o.side_friction) if o is not None and o.side_friction is not None else {"law": "coulomb", "k_cn": k}
        rolling = to_doc(o.rolling_resistance) if o is not None and o.rolling_resistance is not None else {"model": "constant", "f_r": k}
        self.assumptions.append(
            f"{s['name']}: a fixed {s['kind']} support without swivel, taken as a zero-trail caster with side "
            f"friction {side} and rolling resistance {rolling}"
        )
        self.targets.append(
            Target(self.unit_name(s["name"]), (s["name"],), self.frame.point(s["centre"]), None, s["radius"], 0.0, height=False)
        )
        gap = float(self.frame.point(s["centre"])[2]) - s["radius"]
        if abs(gap) > 1e-4:
            self.assumptions.append(
                f"{s['name']}: its bottom is {gap * 1e3:.3g} mm {'above' if gap > 0 else 'below'} the wheels' ground: taken as touching it"
            )
        return {
            "name": self.unit_name(s["name"]),
            "kind": "caster",
            "position_m": self.pos(s["centre"]),
            "radius_m": _r6(s["radius"]),
            "mass_kg": max(_r6(m), 1e-3),
            "spin_inertia_kgm2": inertia,
            "steer_inertia_kgm2": inertia,
            "caster": {"trail_m": 0.0, "column_length_m": 0.0},
            "side_friction": side,
            "rolling_resistance": rolling,
        }
