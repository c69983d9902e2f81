"""A vehicle spec as arrays: the one source of every constant both engines use.

Per-unit arrays have shape ``(n,)`` in the spec's (thesis) order. Geometry of a
unit (ISO 8855 body frame): joint A at ``(ax, ay)``; at heading ``psi`` (the
effective steering angle, or a caster's swivel angle) the wheel heading is
``h = (cos psi, sin psi)``, its lateral ``n = (-sin psi, cos psi)``, and the
wheel centre and contact point ``P = A + d (c1 h + c2 n)``: ``c1 = -1`` for a
caster (the wheel trails), ``c2 = sign(y)`` for Type A (offset outwards),
``c1 = 1`` for Type B (offset ahead along the heading).

A unit's angle is a *state* (with its own rate in the generalised speeds)
when it is a free caster or a steered unit with ``steering = "servo"``; a held
caster keeps its initial angle and an ``ideal`` steered unit takes the
commanded angle at once (quasi-static, no steering-rate terms).
"""

from __future__ import annotations

import math

import numpy as np

from agv_mj.formats.forces import has_slip
from agv_mj.formats.options import ModelOptions
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle import loads
from agv_mj.vehicle.mass import mass_layout

STEER_DEFAULT_HZ = 25.0  # servo bandwidth without steering-motor data
STEER_STALL_ANGLE_RAD = 0.05  # the servo reaches stall torque at this angle error


def servo_gains(u, axis_inertia_kgm2: float) -> tuple[float, float, float]:
    """``(kp, kv, torque limit)`` of a steering servo: the motor's stall torque over 0.05 rad
    (else a 25 Hz loop on the steered inertia), critically damped; limit the stall torque (else none)."""
    if u.steer_motor is not None:
        kp, limit = u.steer_motor.stall_torque_Nm / STEER_STALL_ANGLE_RAD, u.steer_motor.stall_torque_Nm
    else:
        kp, limit = u.steer_inertia_kgm2 * (2 * math.pi * STEER_DEFAULT_HZ) ** 2, math.inf
    return kp, 2.0 * math.sqrt(kp * axis_inertia_kgm2), limit


class VehicleArrays:
    """Per-unit and body constants of a spec under the model options (see module docstring)."""

    def __init__(self, spec: VehicleSpec, options: ModelOptions = ModelOptions()):
        self.spec, self.options = spec, options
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
        self.c1 = np.zeros(n)
        self.c2 = np.zeros(n)
        self.cos_lam = np.ones(n)
        # Type B read exactly (options.type_b = "exact"): the column's foot L sin(lambda) ahead of A, the offset d swinging about it.
        self.exact_b = np.zeros(n, dtype=bool)
        self.b_foot = np.zeros(n)
        self.b_arm = np.zeros(n)
        self.b_rim = np.zeros(n)  # R sin(lambda): the cambered rim's contact point lies R sin(lambda) sin(delta) inwards of B
        self.b_sin = np.zeros(n)  # sin(lambda): the axle's vertical part is a_z = -sin(lambda) sin(delta)
        for i, u in enumerate(us):
            if u.kind == "caster":
                self.c1[i] = -1.0
            elif u.steering is not None and u.steering.type == "A":
                self.c2[i] = np.copysign(1.0, u.position_m[1])
            elif u.steering is not None:
                self.c1[i] = 1.0
                self.cos_lam[i] = np.cos(u.steering.inclination_rad)
                if options.type_b == "exact":
                    self.exact_b[i] = True
                    self.b_foot[i] = u.steering.column_length_m * np.sin(u.steering.inclination_rad)
                    self.b_arm[i] = u.steering.offset_m
                    self.b_rim[i] = u.radius_m * np.sin(u.steering.inclination_rad)
                    self.b_sin[i] = np.sin(u.steering.inclination_rad)
        self.any_exact_b = bool(self.exact_b.any())  # (read at every evaluation: a Python bool, not an array reduction)
        self._laws(us)
        # The floor's patches, rows [X_min, X_max, Y_min, Y_max, mu] in the world frame (docs/limits.md).
        self.patches = np.array([[*p.x_m, *p.y_m, p.mu] for p in spec.floor.patches], dtype=float).reshape(-1, 5)
        self.b_cam = self.I_B * self.b_sin / self.R  # the cambered axle's spin-yaw coupling is -b_cam sin(delta) (I_B a_z / R)
        self.b_cam2 = self.I_B * self.b_sin * self.b_sin
        self._angles(us, options)
        self._masses(spec, options)
        self.F_static = loads.static_loads(spec)

    def _laws(self, us) -> None:
        """Force-law constants: tyre or Coulomb side law, rolling resistance, motor, spin added mass."""
        n, f = self.n, lambda g: np.array([g(u) for u in us], dtype=float)  # noqa: E731
        self.C_alpha = np.zeros(n)
        self.k_cn = np.zeros(n)
        for i, u in enumerate(us):
            if u.kind != "caster":
                self.C_alpha[i] = u.cornering_stiffness_N_per_rad
            elif u.side_friction.law == "cornering":
                self.C_alpha[i] = u.side_friction.cornering_stiffness_N_per_rad
            else:
                self.k_cn[i] = u.side_friction.k_cn
        # Friction-limited side force (brush): mu > 0; 0 is the thesis's linear law.
        self.mu = f(lambda u: u.tyre.mu if u.tyre is not None else 0.0)
        # Magic Formula: its shape C (0: not one) and curvature E.
        self.mf_C = f(lambda u: u.tyre.shape_C if u.tyre is not None and u.tyre.model == "magic_formula" else 0.0)
        self.mf_E = f(lambda u: u.tyre.curvature_E if u.tyre is not None and u.tyre.model == "magic_formula" else 0.0)
        # Its longitudinal shape and curvature and the combined-slip weighting, (n, 10): C_x, E_x, r_Bx1 ... r_Ey1 (0 elsewhere).
        self.mf_x = np.array(
            [(u.tyre.shape_Cx, u.tyre.curvature_Ex, *u.tyre.combined.row()) if self.mf_C[i] > 0 else (0.0,) * 10 for i, u in enumerate(us)],
            dtype=float,
        ).reshape(n, 10)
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
        # Longitudinal slip (a tyre with slip_stiffness_N): the wheel's spin is a state (docs/limits.md); C_kappa 0 elsewhere.
        self.C_kappa = f(lambda u: u.tyre.slip_stiffness_N if has_slip(u.tyre) else 0.0)
        self.has_spin = self.C_kappa > 0
        self.spin_idx = np.flatnonzero(self.has_spin)
        self.nspin = len(self.spin_idx)
        self.J_spin = self.I_B + self.J * self.N**2  # the spin's inertia with the reflected rotor's [kg m^2]
        self.abs_slip = f(lambda u: u.brake.abs_slip or 0.0)  # anti-lock brakes: the slip they hold (0: none)
        # Added mass of spin inertia along each heading (docs/model.md, reflected inertia) of a wheel that rolls without slip;
        # a wheel whose spin is a state carries its inertia there.
        self.k_spin = np.where(self.has_spin, 0.0, self.J_spin / self.R**2)

    def _angles(self, us, options: ModelOptions) -> None:
        """Which unit angles are states, and the initial angle of every unit."""
        servo = options.steering == "servo"
        self.has_state = np.array([(u.kind == "caster" and u.caster.swivel == "free") or (u.steered and servo) for u in us])
        self.is_ideal = self.is_steered & ~self.has_state
        self.sw_idx = np.flatnonzero(self.has_state)
        self.nsw = len(self.sw_idx)
        self.k = 4 + self.nsw
        self.psi0 = np.array([u.caster.initial_angle_rad if u.kind == "caster" else 0.0 for u in us])

    def _masses(self, spec: VehicleSpec, options: ModelOptions) -> None:
        """The mass layout as the rigid part (chassis, driving wheels, forks, sprung mass) and the unit bodies."""
        lay = mass_layout(spec, options.unit_masses)
        self.layout = lay
        n = self.n
        self.m_w = np.zeros(n)  # a unit's wheel mass at its (moving) centre; driving wheels are rigid
        self.izz_u = np.zeros(n)  # inertia about the steering axis turning with the unit's angle
        cx, cy = lay.chassis_com_m[:2]
        m_R, S, I_R = (
            lay.chassis_mass_kg + lay.sprung_mass_kg,
            np.array([lay.chassis_mass_kg * cx, lay.chassis_mass_kg * cy]),
            lay.chassis_inertia_kgm2[2] + lay.chassis_mass_kg * (cx * cx + cy * cy) + lay.sprung_yaw_inertia_kgm2,
        )
        for i, (u, ub) in enumerate(zip(spec.units, lay.units)):
            A, Bc = np.array(ub.joint_a_m[:2]), np.array(ub.wheel_centre_m[:2])
            m_R += ub.fork_mass_kg
            S += ub.fork_mass_kg * A
            I_R += ub.fork_mass_kg * (A @ A)
            if u.kind == "driving":
                m_R += ub.wheel_mass_kg
                S += ub.wheel_mass_kg * Bc
                I_R += ub.wheel_mass_kg * (Bc @ Bc) + ub.wheel_inertia_kgm2[2]
            else:
                self.m_w[i] = ub.wheel_mass_kg
                self.izz_u[i] = lay.unit_yaw_inertia(i)
        self.m_R, self.S_R, self.I_R = float(m_R), S, float(I_R)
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
        # The rolled sprung body, exactly (docs/model.md): K = m_s h_s^2 + I_yy - I_zz about the roll axis.
        self.K_roll = 0.0
        if roll and self.ms > 0:
            _, iyy, izz = lay.sprung_inertia_kgm2(b.roll_inertia_kgm2, self.hs)
            self.K_roll = self.ms * self.hs**2 + iyy - izz
        # Columns of the generalised accelerations (u', v', p', r', psi''...) that are free at this DOF.
        self.free = [0, 1, 2, 3] if roll else ([0, 1, 3] if spec.dof == 3 else [0, 3])
        self.free += [4 + j for j in range(self.nsw)]
        self.free_rows, self.free_block = np.array(self.free), np.ix_(self.free, self.free)  # (indices of M's free rows and block)
        # Steering servos (servo mode): gains on the unit's inertia about its axis, with the wheel mass's offset.
        self.kp, self.kv, self.tau_max = np.zeros(n), np.zeros(n), np.full(n, np.inf)
        for i, u in enumerate(spec.units):
            if u.steered and self.has_state[i]:
                self.kp[i], self.kv[i], self.tau_max[i] = servo_gains(u, self.izz_u[i] + self.m_w[i] * self.d[i] ** 2)
        self.M0 = self._constant_mass_matrix()

    def _constant_mass_matrix(self) -> np.ndarray:
        """The rigid part (mass ``m_R`` with first moment ``S`` about the origin, yaw inertia ``I_R``), roll, unit inertias."""
        M = np.zeros((self.k, self.k))
        Sx, Sy = self.S_R
        M[0, 0] = M[1, 1] = self.m_R
        M[0, 3] = M[3, 0] = -Sy
        M[1, 3] = M[3, 1] = Sx
        M[1, 2] = M[2, 1] = -self.ms * self.hs
        M[2, 2] = self.Ix
        M[2, 3] = M[3, 2] = -self.Ixz
        M[3, 3] = self.I_R + self.izz_u.sum()
        for j, i in enumerate(self.sw_idx):
            M[3, 4 + j] = M[4 + j, 3] = self.izz_u[i]
            M[4 + j, 4 + j] = self.izz_u[i]
        return M

    # ------------------------------------------------------------- geometry

    def headings(self, steer: np.ndarray, psi_state: np.ndarray) -> np.ndarray:
        """Heading ``psi`` of every unit, ``(B, n)``: the state angles, the commanded (effective) steering angle, or the fixed angle."""
        psi = np.where(self.is_ideal, np.arctan(self.cos_lam * np.tan(steer)), self.psi0)
        if self.nsw:
            psi[:, self.sw_idx] = psi_state
        return psi

    def effective_steer(self, steer: np.ndarray) -> np.ndarray:
        """The ground heading a commanded column angle gives (Type B: ``atan(cos(lambda) tan(delta))``)."""
        return np.arctan(self.cos_lam * np.tan(steer))

    def axle_z(self, c: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The vertical part ``a_z = -sin(lambda) sin(delta)`` of each wheel's axle for headings ``(c, s)``: 0 but on an
        exactly read Type B column, whose wheel cambers (``sin(delta) = s / sqrt(cos^2(lambda) c^2 + s^2)``)."""
        cl = self.cos_lam
        return np.where(self.exact_b, -self.b_sin * (s / np.sqrt(cl * cl * c * c + s * s)), 0.0)

    def steering_rates(self, c: np.ndarray, s: np.ndarray, steer_rate: np.ndarray):
        """For ideally steered units turned at ``steer_rate`` (the commanded column angle's rate): the heading's rate and the
        contact point's ``(psi', o_x', o_y')``, ``(B, n)`` each (0 for the other units)."""
        cl = self.cos_lam
        den = np.sqrt(cl * cl * c * c + s * s)
        sd, cd = s / den, cl * c / den  # sin, cos of the column angle (Type B: tan(psi) = cos(lambda) tan(delta))
        rate = np.where(self.is_ideal, steer_rate, 0.0)
        psid = rate * cl / (cd * cd + cl * cl * sd * sd)
        ox, oy, _, _ = self.contact_points(c, s)
        oxd, oyd = -oy * psid, ox * psid  # an offset that turns with the heading
        if self.any_exact_b:  # the offset swings about the inclined axis, the rim point with the camber
            e = self.exact_b
            bxd = rate * (-self.b_arm * cl * sd + self.b_rim * cd * s) + psid * self.b_rim * sd * c
            byd = rate * (self.b_arm * cd - self.b_rim * cd * c) + psid * self.b_rim * sd * s
            oxd, oyd = np.where(e, bxd, oxd), np.where(e, byd, oyd)
        return psid, oxd, oyd

    def contact_points(self, c: np.ndarray, s: np.ndarray, *, rim: bool = True):
        """Offset ``(ox, oy)`` of the contact point from joint A and the point ``(px, py)``, for headings ``(c, s)``.

        The wheel centre's ground point is the same except on an exactly read
        Type B column, whose cambered wheel touches at its rim's lowest point
        (``rim=False``: the wheel centre, where its mass is)."""
        ox = self.d * (self.c1 * c - self.c2 * s)
        oy = self.d * (self.c1 * s + self.c2 * c)
        if self.any_exact_b:  # the real inclined axis: column angle delta from the heading, tan(psi) = cos(lambda) tan(delta)
            e = self.exact_b
            cl = self.cos_lam
            den = np.sqrt(cl * cl * c * c + s * s)
            bx = self.b_foot + self.b_arm * cl * (cl * c / den)
            by = self.b_arm * (s / den)
            if rim:  # the rim's lowest point: -R sin(lambda) sin(delta) along the lateral (-s, c), sin(delta) = s / den
                bx = bx + self.b_rim * s * (s / den)
                by = by - self.b_rim * c * (s / den)
            ox = np.where(e, bx, ox)
            oy = np.where(e, by, oy)
        return ox, oy, self.ax + ox, self.ay + oy
