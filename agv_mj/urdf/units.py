"""Turning the wheels, steering groups and supports found in a URDF into the vehicle file's units.

Positions are relative to the robot's mass centre (the body frame origin);
what URDF cannot say comes from the overlay's ``[defaults]`` and
``[units.<joint>]``, and every such choice is returned as an assumption.
"""

from __future__ import annotations

import math

import numpy as np

from agv_mj.formats.declare import overridden, to_doc
from agv_mj.formats.overlay import Overlay
from agv_mj.urdf.mass import MassProperties
from agv_mj.urdf.parse import Robot


def _g6(x: float) -> float:
    return float(f"{x:.6g}")


class UnitBuilder:
    """Unit documents of one import; ``assumptions`` collects what was assumed on the way."""

    def __init__(self, robot: Robot, mass: MassProperties, overlay: Overlay, n_units: int):
        self.robot, self.mass, self.ov = robot, mass, overlay
        self.defaults = overlay.defaults
        self.assumptions: list[str] = []
        share = mass.total_kg * 9.81 / n_units
        self.C_default = self.defaults.cornering_coefficient_per_rad * share
        self.assumptions.append(
            f"cornering stiffness {self.C_default:.4g} N/rad per wheel = {self.defaults.cornering_coefficient_per_rad} /rad x the equal static load {share:.4g} N (URDF has no tyre data)"
        )
        self.rr = to_doc(self.defaults.rolling_resistance)
        self.assumptions.append(f"rolling resistance {self.rr} for every unit")
        self.any_trans = bool(robot.transmissions)
        if not self.any_trans:
            self.assumptions.append("no <transmission> in the file: every fixed-axle wheel is taken as driven, steering joints as motor-steered")
        self.motor = to_doc(self.defaults.motor)

    def pos(self, p) -> list[float]:
        cg = self.mass.cg
        return [round(float(p[0] - cg[0]), 6), round(float(p[1] - cg[1]), 6)]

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

    def fixed_wheel(self, w) -> dict:
        r = self.robot
        driven = self._get(w["name"], "driven", (w["joint"].name in r.transmissions) if self.any_trans else True)
        names = set(r.subtree_links(w["link"]))
        m = max(self.mass.mass_of(names), 1e-3)
        ib = max(self.mass.inertia_about(names, w["centre"], w["axis"]), 1e-6)
        if not driven:
            self.assumptions.append(f"{w['name']}: a fixed wheel without transmission: taken as driven anyway (the spec has no undriven fixed wheel)")
        return {
            "name": w["name"],
            "kind": "driving",
            "position_m": self.pos(w["centre"]),
            "radius_m": round(w["radius"], 6),
            "mass_kg": round(m, 6),
            "spin_inertia_kgm2": _g6(ib),
            "cornering_stiffness_N_per_rad": _g6(self._get(w["name"], "cornering_stiffness_N_per_rad", self.C_default)),
            "rolling_resistance": self._rolling(w["name"]),
            "motor": self._motor(w["name"]),
        }

    def steering_group(self, sname: str, members) -> dict:
        """One unit per steering joint: a free caster, or a (driving-)steering Type A unit."""
        r, mp = self.robot, self.mass
        sj = members[0][0]
        A = r.T(sj.child)[:3, 3]
        ws = [w for _, w in members]
        centre = np.mean([w["centre"] for w in ws], axis=0)
        radius = float(np.mean([w["radius"] for w in ws]))
        names = set(r.subtree_links(sj.child))
        m = max(mp.mass_of(names), 1e-3)
        ib = sum(max(mp.inertia_about(set(r.subtree_links(w["link"])), w["centre"], w["axis"]), 1e-6) for w in ws)
        ist = max(mp.inertia_about(names, A, [0, 0, 1]), 1e-6)
        heading = np.array([ws[0]["axis"][1], -ws[0]["axis"][0]])  # spin axis x up
        d_vec = centre[:2] - A[:2]
        along = float(np.dot(d_vec, heading))
        across = float(heading[0] * d_vec[1] - heading[1] * d_vec[0])
        column = max(float(A[2] - centre[2]), 0.0) if A[2] > centre[2] else self.defaults.column_length_m
        powered = self._get(sname, "powered", (sj.name in r.transmissions) if self.any_trans else True)
        wheels_driven = any(w["joint"].name in r.transmissions for w in ws) if self.any_trans else True
        if len(ws) > 1:
            self.assumptions.append(f"{sname}: {len(ws)} wheels on one steering joint (a powered caster module) lumped into one unit at the module centre")
        if not powered:
            trail = abs(along)
            side = self._ovr(sname).side_friction if self._ovr(sname) is not None else None
            self.assumptions.append(f"{sname}: a swivel without transmission: a free caster with trail {trail:.4g} m, Coulomb side friction")
            return {
                "name": sname,
                "kind": "caster",
                "position_m": self.pos(A),
                "radius_m": round(radius, 6),
                "mass_kg": round(m, 6),
                "spin_inertia_kgm2": _g6(ib),
                "steer_inertia_kgm2": _g6(ist),
                "caster": {"trail_m": round(trail, 6), "column_length_m": round(column, 6)},
                "side_friction": to_doc(side) if side is not None else {"law": "coulomb", "k_cn": self.defaults.caster_side_friction},
                "rolling_resistance": self._rolling(sname),
            }
        offset = abs(across) if len(ws) == 1 else 0.0
        if abs(along) > 1e-4 and len(ws) == 1:
            self.assumptions.append(f"{sname}: the wheel centre is {along:.4g} m along the heading from the steering axis; Type A keeps only the lateral offset {offset:.4g} m")
        if offset > 0 and abs(self.pos(A)[1]) < 1e-9:
            offset = 0.0
            self.assumptions.append(f"{sname}: on the centre line, so its Type A offset is taken as 0")
        lim = sj.limit
        unit = {
            "name": sname,
            "kind": "driving_steering" if wheels_driven else "steering",
            "position_m": self.pos(A),
            "radius_m": round(radius, 6),
            "mass_kg": round(m, 6),
            "spin_inertia_kgm2": _g6(ib),
            "steer_inertia_kgm2": _g6(ist),
            "cornering_stiffness_N_per_rad": _g6(self._get(sname, "cornering_stiffness_N_per_rad", self.C_default * len(ws))),
            "rolling_resistance": self._rolling(sname),
            "steering": {"type": "A", "offset_m": round(offset, 6), "column_length_m": round(column, 6)},
        }
        has_range = lim is not None and lim.lower is not None and lim.upper is not None and lim.upper - lim.lower < 2 * math.pi
        # A continuous hinge that still carries limits (the racecar's right one) keeps them.
        unit["steer_limits_rad"] = [float(lim.lower), float(lim.upper)] if has_range else [-math.pi, math.pi]
        if wheels_driven:
            unit["motor"] = self._motor(sname)
        return unit

    def support(self, s) -> dict:
        k = self.defaults.support_friction
        m = self.mass.mass_of({s["link"]})
        inertia = _g6(max(0.5 * max(m, 1e-3) * s["radius"] ** 2, 1e-7))
        self.assumptions.append(f"{s['name']}: a fixed {s['kind']} support without swivel, taken as a zero-trail caster with Coulomb friction {k} sideways and along (an isotropic sliding support)")
        return {
            "name": s["name"],
            "kind": "caster",
            "position_m": self.pos(s["centre"]),
            "radius_m": round(s["radius"], 6),
            "mass_kg": max(round(m, 6), 1e-3),
            "spin_inertia_kgm2": inertia,
            "steer_inertia_kgm2": inertia,
            "caster": {"trail_m": 0.0, "column_length_m": 0.0},
            "side_friction": {"law": "coulomb", "k_cn": k},
            "rolling_resistance": {"model": "constant", "f_r": k},
        }
