"""Mass properties of a URDF robot from its links' inertials (root frame)."""

from __future__ import annotations

import numpy as np

from agv_mj.errors import Problem, SpecError
from agv_mj.urdf.parse import Robot


class MassProperties:
    """Every link with a mass: ``(name, mass, centre, inertia tensor about the centre)`` in root axes; totals."""

    def __init__(self, robot: Robot):
        self.links = []
        total, first = 0.0, np.zeros(3)
        for ln in robot.urdf.link_map:
            link = robot.link(ln)
            if link.inertial is None or link.inertial.mass is None:
                continue
            To = robot.T(ln) @ (link.inertial.origin if link.inertial.origin is not None else np.eye(4))
            R = To[:3, :3]
            I = np.asarray(link.inertial.inertia if link.inertial.inertia is not None else np.zeros((3, 3)), dtype=float)
            m = float(link.inertial.mass)
            if m > 0:
                self.links.append((ln, m, To[:3, 3], R @ I @ R.T))
                total += m
                first += m * To[:3, 3]
        if total <= 0:
            raise SpecError([Problem(robot.file, "inertial", None, "no link has a mass: the vehicle's mass is unknown")])
        self.total_kg = total
        self.cg = first / total
        cg = self.cg
        self.yaw_inertia_kgm2 = sum(I[2, 2] + m * ((c[0] - cg[0]) ** 2 + (c[1] - cg[1]) ** 2) for _, m, c, I in self.links)

    def placeholders(self, extent_m: float) -> list[str]:
        """Links whose own yaw inertia looks like a placeholder: a radius of gyration beyond twice the wheelbase's reach."""
        out = []
        for ln, m, _, I in self.links:
            k = (I[2, 2] / m) ** 0.5
            if k > 2 * extent_m and I[2, 2] > 0.1 * self.yaw_inertia_kgm2:
                out.append(
                    f"link {ln!r}: inertia I_zz {I[2, 2]:.4g} kg m^2 on {m:.4g} kg (radius of gyration {k:.3g} m, the "
                    f"wheels reach {extent_m:.3g} m) looks like a placeholder; it is "
                    f"{100 * I[2, 2] / self.yaw_inertia_kgm2:.0f} % of the yaw inertia"
                )
        return out

    def mass_of(self, names) -> float:
        return sum(m for ln, m, _, _ in self.links if ln in names)

    def inertia_about(self, names, point, axis) -> float:
        """Inertia of the links ``names`` about the line through ``point`` along ``axis``."""
        axis = np.asarray(axis) / np.linalg.norm(axis)
        tot = 0.0
        for ln, m, c, I in self.links:
            if ln in names:
                r = c - point
                r_perp = r - np.dot(r, axis) * axis
                tot += float(axis @ I @ axis) + m * float(r_perp @ r_perp)
        return tot
