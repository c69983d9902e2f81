"""A vehicle spec as arrays: the one source of every constant both engines use.

Per-unit arrays have shape ``(n,)`` in the spec's (thesis) order. Geometry of a
unit (ISO 8855 body frame): joint A at ``(ax, ay)``; at heading ``psi`` (the
effective steering angle, or a caster's swivel angle) the wheel heading is
``h = (cos psi, sin psi)``, its lateral ``n = (-sin psi, cos psi)``, and the
contact point ``P = A + d (c1 h + c2 n)``: ``c1 = -1`` for a caster (the
wheel trails), ``c2 = sign(y)`` for Type A (offset outwards), ``c1 = 1`` for
Type B (offset ahead along the heading).
"""

from __future__ import annotations

import numpy as np

from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle import loads
from agv_mj.vehicle.mass import base_mass_matrix


class VehicleArrays:
    """Per-unit and body constants of a spec (see module docstring)."""

    def __init__(self, spec: VehicleSpec):
        self.spec = spec
        us = spec.units
        self.n = n = len(us)
        self.names = [u.name for u in us]
        f = lambda g: np.array([g(u) for u in us], dtype=float)  # noqa: E731
        self.ax, self.ay = f(lambda u: u.position_m[0]), f(lambda u: u.position_m[1])
        self.R = f(lambda u: u.radius_m)
        self.d = f(lambda u: u.offset_m)
        self.is_caster = np.array([u.kind == "caster" for u in us])
        self.is_steered = np.array([u.steered for u in us])
        self.is_driven = np.array([u.driven for u in us])
        self.caster_idx = np.flatnonzero(self.is_caster)
        self.nc = len(self.caster_idx)
        self.c1 = np.zeros(n)
        self.c2 = np.zeros(n)
        self.cos_lam = np.ones(n)
        for i, u in enumerate(us):
            if u.kind == "caster":
                self.c1[i] = -1.0
            elif u.steering is not None and u.steering.type == "A":
                self.c2[i] = np.copysign(1.0, u.position_m[1])
            elif u.steering is not None:
                self.c1[i] = 1.0
                self.cos_lam[i] = np.cos(u.steering.inclination_rad)
        # Lateral law: tyre (cornering stiffness) or Coulomb side friction.
        self.C_alpha = np.zeros(n)
        self.k_cn = np.zeros(n)
        for i, u in enumerate(us):
            if u.kind != "caster":
                self.C_alpha[i] = u.cornering_stiffness_N_per_rad
            elif u.side_friction.law == "cornering":
                self.C_alpha[i] = u.side_friction.cornering_stiffness_N_per_rad
            else:
                self.k_cn[i] = u.side_friction.k_cn
        self.k1 = f(lambda u: u.rolling_resistance.k1)
        self.k2 = f(lambda u: u.rolling_resistance.k2_s_per_m)
        mot = lambda g: f(lambda u: g(u.motor) if u.motor else 0.0)  # noqa: E731
        self.K_T = mot(lambda m: m.torque_constant_Nm_per_A)
        self.N = mot(lambda m: m.gear_ratio)
        self.J = mot(lambda m: m.rotor_inertia_kgm2)
        self.D = mot(lambda m: m.viscous_damping_Nms_per_rad)
        self.T_f = mot(lambda m: m.static_friction_Nm)
        self.k_e = mot(lambda m: m.back_emf_Vs_per_rad or 0.0)
        self.R_a = mot(lambda m: m.resistance_ohm or 1.0)
        self.I_B = f(lambda u: u.spin_inertia_kgm2)
        # Added mass of spin inertia along each heading (docs/model.md, reflected inertia).
        self.k_spin = (self.I_B + self.J * self.N**2) / self.R**2
        self.I_c = f(lambda u: u.steer_inertia_kgm2 if u.kind == "caster" else 0.0)[self.caster_idx]
        self.zeta0 = np.array([us[i].caster.initial_angle_rad for i in self.caster_idx])
        self.F_static = loads.static_loads(spec)
        # Body: roll only at 4 DOF (a sprung mass below 4 DOF rides rigidly).
        b = spec.body
        self.m, self.h_g = b.mass_kg, b.cg_height_m
        self.dof = spec.dof
        roll = spec.dof == 4
        self.ms = b.sprung_mass_kg if roll else 0.0
        self.hs = b.sprung_cg_above_roll_axis_m if roll else 0.0
        self.Ix = b.roll_inertia_kgm2 if roll else 1.0
        self.Ixz = b.roll_yaw_product_kgm2 if roll else 0.0
        self.Cphi = b.roll_stiffness_Nm_per_rad if roll else 0.0
        self.Lp = b.roll_damping_Nms_per_rad if roll else 0.0
        self.Iz = b.yaw_inertia_kgm2
        # Columns of the acceleration vector (u', v', p', r', zeta''...) that are free at this DOF.
        self.free = [0, 1, 2, 3] if roll else ([0, 1, 3] if spec.dof == 3 else [0, 3])
        self.free += [4 + k for k in range(self.nc)]
        self.M0 = base_mass_matrix(self.m, self.ms, self.hs, self.Ix, self.Ixz, self.Iz, self.I_c)

    def headings(self, steer: np.ndarray, zeta: np.ndarray) -> np.ndarray:
        """Heading ``psi`` of every unit, ``(B, n)``: effective steering angle (Type B), or caster swivel angle."""
        psi = np.where(self.is_steered, np.arctan(self.cos_lam * np.tan(steer)), 0.0)
        if self.nc:
            psi[:, self.caster_idx] = zeta
        return psi

    def contact_points(self, c: np.ndarray, s: np.ndarray):
        """Offset ``(ox, oy)`` of the contact point from joint A and the point ``(px, py)``, for headings ``(c, s)``."""
        ox = self.d * (self.c1 * c - self.c2 * s)
        oy = self.d * (self.c1 * s + self.c2 * c)
        return ox, oy, self.ax + ox, self.ay + oy

    def spin_points(self, px, py):
        """Where each wheel's spin added mass acts: joint A for a caster (its spin follows A's velocity along h), else the contact point."""
        return np.where(self.is_caster, self.ax, px), np.where(self.is_caster, self.ay, py)
