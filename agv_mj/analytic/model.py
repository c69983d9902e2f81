"""The thesis's analytic vehicle model: forward dynamics (numpy reference).

State per vehicle (ISO 8855, body frame origin below the mass centre)::

    q = [X, Y, theta, phi, u, v, p, r, psi_1..psi_k, psi'_1..psi'_k, omega_1..omega_m]

(``phi``, ``p`` stay 0 below 4 DOF; ``v`` stays 0 at 2 DOF; ``psi_j`` are the
angles that are states: free casters' swivel angles and, with servo
steering, the steering angles; ``omega_j`` the spin of the wheels whose tyre
has longitudinal slip, docs/limits.md.) The generalised accelerations
``a = (u', v', p', r', psi''...)`` solve Kane's equations ``M a = f``
(``docs/model.md``, equations of motion):

* the rigid part (chassis, driving wheels, forks, sprung mass) with its mass
  centre where :func:`agv_mj.vehicle.mass.mass_layout` puts it, each unit's
  wheel mass at its moving wheel centre (``distributed``; the thesis lumps
  them: ``unit_masses = "lumped"``) and each unit's inertia about its
  steering axis turning with it;
* the reflected rotor and wheel spin inertia ``(J N^2 + I_B) / R^2`` as an
  added mass along each wheel's heading (pure rolling ``omega = v_long / R``);
* the contact forces at each contact point, their moments about the swivel
  axes (a caster: ``-d F_c``), the steering servo torques;
* 4 DOF roll of the sprung mass (eq. 3.14 rotated to ISO 8855)::

      I_x p' - m_s h_s (v' + r u) - I_xz r' = m_s g h_s phi - C_phi phi - L_p p

  with ``-m_s h_s`` coupling v and p, ``-I_xz`` coupling p and r.

Readings of the printed thesis (``docs/model.md``): direction angles from the
general eq. 4.5-4.10 (not 5.1.6); caster side force along the caster's
lateral axis against the slip of its contact point (not sign(zeta)); yaw
moment ``sum (x F_y - y F_x)`` at each force's point of application; ideal
steering is quasi-static (no steering-rate terms in the contact velocities, as eq. 4.8; the spin follows a
turning heading, docs/model.md); a Type B unit
steers by its effective angle ``atan(cos(lambda) tan(delta))``.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from agv_mj.analytic.compiled import CompiledModel
from agv_mj.errors import EngineError
from agv_mj.formats.options import ModelOptions
from agv_mj.formats.vehicle import GRAVITY_MPS2, VehicleSpec
from agv_mj.vehicle import loads, wheel_law
from agv_mj.vehicle.mass import add_roll_mass, mass_matrix, partials
from agv_mj.vehicle.prepared import PreparedVehicle, prepare

# Index of the first few state entries.
IX, IY, ITH, IPHI, IU, IV, IP, IR = range(8)
NBODY = 8


class Model:
    """A prepared vehicle's right-hand side, vectorised over a batch ``B``.

    ``vehicle``: a :class:`~agv_mj.vehicle.prepared.PreparedVehicle` (its arrays
    and load-transfer matrix are used, not rebuilt), or a spec prepared here
    under ``options``.
    """

    def __init__(self, vehicle: PreparedVehicle | VehicleSpec, *, options: ModelOptions | None = None):
        self.vehicle = v = prepare(vehicle, options)
        self.spec = v.spec
        self.opt = v.model
        self.arr = a = v.arrays
        self.n, self.nsw, self.names = a.n, a.nsw, a.names
        self.is_driven, self.is_steered, self.is_caster = a.is_driven, a.is_steered, a.is_caster
        self.dynamic = v.dynamic_loads
        self.P_transfer = v.transfer_matrix
        self.nspin = a.nspin
        self.nstate = NBODY + 2 * a.nsw + a.nspin
        if a.nspin and a.exact_b[a.spin_idx].any():
            raise EngineError(
                "longitudinal slip (tyre.slip_stiffness_N) on an exactly read Type B column is not built: use type_b = 'planar'"
            )

    @cached_property
    def compiled(self):
        """The compiled engine's structure of this model (built once, on first use)."""
        return CompiledModel(self)

    def initial_state(self, batch: int | None = None) -> np.ndarray:
        """At rest at the origin, casters at their initial angles; shape ``(nstate,)`` or ``(batch, nstate)``."""
        q = np.zeros(self.nstate)
        q[NBODY : NBODY + self.nsw] = self.arr.psi0[self.arr.sw_idx]
        return q if batch is None else np.tile(q, (batch, 1))

    # ------------------------------------------------------------- kinematics

    def wheels(self, q: np.ndarray, steer: np.ndarray) -> dict:
        """Contact-point kinematics of every unit, arrays of shape ``(B, n)``.

        ``q``: ``(B, nstate)``; ``steer``: commanded steering angle ``(B, n)``
        (0 for unsteered units).
        """
        a = self.arr
        B = q.shape[0]
        u, v, r = q[:, IU, None], q[:, IV, None], q[:, IR, None]
        psi = a.headings(steer, q[:, NBODY : NBODY + self.nsw])
        psidot = np.zeros((B, self.n))
        if self.nsw:
            psidot[:, a.sw_idx] = q[:, NBODY + self.nsw : NBODY + 2 * self.nsw]
        c, s = np.cos(psi), np.sin(psi)
        ox, oy, px, py = a.contact_points(c, s)
        # Inertial velocity of P (body axes); a unit's arm turns at r + psi'.
        vx = u - r * py - psidot * oy
        vy = v + r * px + psidot * ox
        v_long = c * vx + s * vy
        v_lat = -s * vx + c * vy
        out = dict(psi=psi, c=c, s=s, ox=ox, oy=oy, px=px, py=py, v_long=v_long, v_lat=v_lat, speed=np.hypot(vx, vy), psidot=psidot)
        if len(a.patches):  # the floor's friction at each contact point (its world position)
            th = q[:, ITH, None]
            ct, st = np.cos(th), np.sin(th)
            out["mu"] = wheel_law.floor_mu(q[:, IX, None] + (ct * px - st * py), q[:, IY, None] + (st * px + ct * py), a.mu, a.patches)
        if self.nspin:  # the spin of each slipping wheel (0 elsewhere)
            out["omega"] = np.zeros((B, self.n))
            out["omega"][:, a.spin_idx] = q[:, NBODY + 2 * self.nsw :]
        return out

    # ----------------------------------------------------------------- forces

    def forces(self, w: dict, F_z: np.ndarray, current: np.ndarray, voltage: np.ndarray | None, steer: np.ndarray, brake=None) -> dict:
        """Contact forces along heading and lateral, ``(B, n)``, and the steering servo torques.

        A slipping wheel (``has_spin``) pushes the vehicle with its tyre's force; its motor and brake turn the spin:
        ``spin_dot`` is its state's derivative."""
        a = self.arr
        eps, law = self.opt.v_eps_mps, self.opt.regularisation
        mu = w.get("mu", a.mu)  # the floor's where it has patches
        alpha = wheel_law.slip_angle(w["v_long"], w["v_lat"], eps, law)
        F_n = wheel_law.lateral_force(alpha, a.C_alpha, F_z, mu, a.mf_C, a.mf_E, a.F_static) + wheel_law.coulomb_side_force(
            w["v_lat"], F_z, a.k_cn, eps, law
        )
        F_roll = wheel_law.rolling_force(w["v_long"], w["speed"], F_z, a.k1, a.k2, eps, law)
        omega = w["v_long"] / a.R
        if self.nspin:
            omega = np.where(a.has_spin, w["omega"], omega)
        if voltage is not None:  # NaN where the motor is driven by its current
            current = np.where(np.isnan(voltage), current, wheel_law.voltage_to_current(voltage, omega, a.N, a.k_e, a.R_a))
        F_drive = np.where(
            a.is_driven,
            wheel_law.motor_force(current, omega, a.R, a.K_T, a.N, a.D, a.T_f, self.opt.omega_eps_radps, law),
            0.0,
        )
        tau = wheel_law.servo_torque(a.effective_steer(steer), w["psi"], w["psidot"], a.kp, a.kv, a.tau_max)
        if brake is not None:  # a rolling wheel's brake: its torque over R at the contact (a slipping wheel's acts on its spin, below)
            F_drive = F_drive + np.where(a.has_spin, 0.0, wheel_law.brake_torque(brake, omega, self.opt.omega_eps_radps, law) / a.R)
        out = dict(alpha=alpha, F_n=F_n, F_roll=F_roll, F_drive=F_drive, omega=omega, current=current, tau=tau)
        if self.nspin:
            kappa = np.where(a.has_spin, wheel_law.slip_ratio(omega, w["v_long"], a.R, eps, law), 0.0)
            F_x, F_y = wheel_law.combined_force(kappa, alpha, a.C_kappa, a.C_alpha, F_z, mu, a.mf_C, a.mf_E, a.F_static, a.mf_x)
            # The spin's torques: the motor's, the tyre's, the rolling resistance's couple R F_roll (it acts on the wheel: a locked
            # wheel's brake takes it, as MuJoCo's), the brake's.
            torque = out["F_drive"] * a.R - a.R * F_x + a.R * F_roll
            if brake is not None:  # (an anti-lock brake releases with the slip)
                torque = torque + wheel_law.brake_torque(
                    brake * wheel_law.abs_release(kappa, w["v_long"], a.abs_slip, eps, law), omega, self.opt.omega_eps_radps, law
                )
            hs = a.has_spin
            out.update(
                kappa=kappa,
                F_roll=np.where(hs, 0.0, F_roll),  # on the vehicle: through the tyre
                F_n=np.where(hs, F_y + wheel_law.coulomb_side_force(w["v_lat"], F_z, a.k_cn, eps, law), F_n),
                F_drive=np.where(hs, F_x, F_drive),  # the force the wheel's drive puts on the vehicle: the tyre's
                spin_dot=(torque / np.where(hs, a.J_spin, 1.0))[:, a.spin_idx],
            )
        return out

    # -------------------------------------------------------------- dynamics

    def accelerations(self, q, steer, current, voltage=None, F_z=None, steer_rate=None, brake=None):
        """Solve ``M a = f``; returns ``(a, wheels, forces, F_z)``, ``a`` of shape ``(B, 4 + nsw)``.

        ``steer_rate``: the commanded steering angles' rates (ramps, tables, sines; None: 0)."""
        ar = self.arr
        B = q.shape[0]
        w = self.wheels(q, steer)
        if F_z is None:
            F_z = np.repeat(ar.F_static[None, :], B, axis=0)
        fo = self.forces(w, F_z, current, voltage, steer, brake)
        u, v, p, r, phi = q[:, IU, None], q[:, IV, None], q[:, IP], q[:, IR, None], q[:, IPHI]
        c, s, px, py, ox, oy, psidot = w["c"], w["s"], w["px"], w["py"], w["ox"], w["oy"], w["psidot"]
        E = partials(ar, px, py, ox, oy)
        g = c[..., None] * E[:, :, 0, :] + s[..., None] * E[:, :, 1, :]
        # Velocity part of the contact points' accelerations, and of the spin rate's rate (h . a + (r + psi') n . V).
        spin = 2.0 * r * psidot + psidot**2
        a0x = -r * v - r**2 * px - spin * ox
        a0y = r * u - r**2 * py - spin * oy
        a_l0 = c * a0x + s * a0y + (r + psidot) * w["v_lat"]
        if steer_rate is not None and np.any(steer_rate[:, ar.is_ideal] != 0):
            # An ideally steered wheel turned at a rate keeps rolling: its spin follows v_long of the turning heading
            # (the limit of the steering jump's impulse, the ground re-matching the spin; MuJoCo's slip law does it).
            psid, oxd, oyd = ar.steering_rates(c, s, steer_rate)
            a_l0 = (
                a_l0 + psid * w["v_lat"] + r * (s * oxd - c * oyd)
            )  # The wheels' masses at their centres: the contact points but on an exactly read Type B column.
        Em, m0x, m0y = E, a0x, a0y
        if ar.any_exact_b:
            mox, moy, mpx, mpy = ar.contact_points(c, s, rim=False)
            Em = partials(ar, mpx, mpy, mox, moy)
            m0x = -r * v - r**2 * mpx - spin * mox
            m0y = r * u - r**2 * mpy - spin * moy
        F_h = fo["F_drive"] + fo["F_roll"]
        Fx = c * F_h - s * fo["F_n"]
        Fy = s * F_h + c * fo["F_n"]
        # Generalised forces: contacts, the wheels' own inertia, spin, the rigid part, roll, servos.
        f = np.einsum("bnk,bn->bk", E[:, :, 0, :], Fx) + np.einsum("bnk,bn->bk", E[:, :, 1, :], Fy)
        f -= np.einsum("bnk,bn->bk", Em[:, :, 0, :], ar.m_w * m0x) + np.einsum("bnk,bn->bk", Em[:, :, 1, :], ar.m_w * m0y)
        f -= np.einsum("n,bnk,bn->bk", ar.k_spin, g, a_l0)
        if ar.any_exact_b:  # the cambered wheel's spin-yaw coupling I_B a_z / R (mass.mass_matrix)
            cc = ar.I_B * ar.axle_z(c, s) / ar.R
            f[:, 3] -= np.sum(cc * a_l0, axis=1)
        r1, u1, v1 = r[:, 0], u[:, 0], v[:, 0]
        Sx, Sy = ar.S_R
        f[:, 0] += ar.m_R * r1 * v1 + r1**2 * Sx
        f[:, 1] += -ar.m_R * r1 * u1 + r1**2 * Sy
        f[:, 2] += -ar.Cphi * phi - ar.Lp * p
        f[:, 3] += -r1 * (Sx * u1 + Sy * v1)
        if ar.ms > 0:  # the sprung body rolled by phi, exactly (docs/model.md; the thesis's eq. 3.14 is its phi -> 0 limit)
            sp, cp, ms_hs, K = np.sin(phi), np.cos(phi), ar.ms * ar.hs, ar.K_roll
            f[:, 0] += -2.0 * ms_hs * cp * r1 * p
            f[:, 1] += -ms_hs * sp * (p * p + r1 * r1)
            f[:, 2] += ms_hs * GRAVITY_MPS2 * sp + ms_hs * cp * r1 * u1 + K * r1 * r1 * sp * cp
            f[:, 3] += ms_hs * sp * r1 * v1 - 2.0 * K * sp * cp * r1 * p - ar.Ixz * sp * p * p
        if self.nsw:
            f[:, 4:] += fo["tau"][:, ar.sw_idx]
        M = add_roll_mass(ar, phi, mass_matrix(ar, c, s, E, Em, g))
        fr, (rows, cols) = ar.free_rows, ar.free_block
        a = np.zeros((B, ar.k))
        a[:, fr] = np.linalg.solve(M[:, rows, cols], f[:, fr][..., None])[..., 0]
        # Longitudinal ground force on each wheel: drive and rolling resistance
        # less what spins the wheel (and rotor) up, k (a_l0 + g . a).
        a_l = a_l0 + np.einsum("bnk,bk->bn", g, a)
        fo["F_ground_long"] = F_h - ar.k_spin * a_l
        if ar.any_exact_b:
            fo["F_ground_long"] = fo["F_ground_long"] - cc * a[:, 3:4]
        return a, w, fo, F_z

    def steering_jump(self, q, steer_before, steer_after):
        """The state after ideal steering angles jump: the wheels' spin is re-matched to the new headings.

        The ground's impulse ``J`` along each new heading changes the vehicle's
        generalised momentum by ``J g+`` and the spin's by ``-J``: with ``M`` the
        mass matrix at the new headings, ``M w+ = M w- + sum k g+ (g- - g+) . w-``
        (``g = h . E``, the spin point's velocity along the heading per speed).
        MuJoCo's slip law applies the same impulse over its time constant.
        """
        a = self.arr
        qs = q[:, NBODY : NBODY + self.nsw]
        psi0, psi1 = a.headings(steer_before, qs), a.headings(steer_after, qs)
        changed = np.any(psi0 != psi1, axis=0)
        if not np.any(changed):
            return q
        w = np.zeros((q.shape[0], a.k))
        w[:, :4] = q[:, IU : IR + 1]
        w[:, 4:] = q[:, NBODY + self.nsw : NBODY + 2 * self.nsw]

        def g_of(psi):
            c, s = np.cos(psi), np.sin(psi)
            ox, oy, px, py = a.contact_points(c, s)
            E = partials(a, px, py, ox, oy)
            return c, s, E, c[..., None] * E[:, :, 0, :] + s[..., None] * E[:, :, 1, :]

        _, _, _, g0 = g_of(psi0)
        c1, s1, E1, g1 = g_of(psi1)
        Em1 = None
        if a.any_exact_b:
            mox, moy, mpx, mpy = a.contact_points(c1, s1, rim=False)
            Em1 = partials(a, mpx, mpy, mox, moy)
        M = add_roll_mass(a, q[:, IPHI], mass_matrix(a, c1, s1, E1, Em1, g1))
        dw = np.einsum("bnk,bk->bn", g0 - g1, w)
        rhs = np.einsum("bkl,bl->bk", M, w) + np.einsum("n,bnk,bn->bk", a.k_spin * changed, g1, dw)
        if a.any_exact_b:  # the spin's impulse also reaches the yaw through a cambered axle
            rhs[:, 3] += np.sum(changed * a.I_B * a.axle_z(c1, s1) / a.R * dw, axis=1)
        fr, (rows, cols) = a.free_rows, a.free_block
        w1 = w.copy()
        w1[:, fr] = np.linalg.solve(M[:, rows, cols], rhs[:, fr][..., None])[..., 0]
        out = q.copy()
        out[:, IU : IR + 1] = w1[:, :4]
        out[:, NBODY + self.nsw : NBODY + 2 * self.nsw] = w1[:, 4:]
        return out

    def loads_for(self, q, a):
        """Dynamic normal loads from the body accelerations ``a`` (``(B, n)``)."""
        u, v, r = q[:, IU], q[:, IV], q[:, IR]
        a_x = a[:, 0] - r * v
        a_y = a[:, 1] + r * u
        return loads.transferred_loads(self.spec, self.arr.F_static, self.P_transfer, a_x, a_y, q[:, IPHI])

    def evaluate(self, q, steer, current, voltage=None, steer_rate=None, brake=None):
        """Accelerations with the spec's load model (one fixed-point pass for ``dynamic``)."""
        a, w, fo, F_z = self.accelerations(q, steer, current, voltage, steer_rate=steer_rate, brake=brake)
        if self.dynamic:
            F_z = self.loads_for(q, a)
            a, w, fo, F_z = self.accelerations(q, steer, current, voltage, F_z, steer_rate, brake)
        return a, w, fo, F_z

    def rhs(self, q, steer, current, voltage=None, steer_rate=None, brake=None):
        """State derivative ``dq/dt``, shape ``(B, nstate)``; ``brake``: the brake torques ``(B, n)`` (None: none)."""
        a, _, fo, _ = self.evaluate(q, steer, current, voltage, steer_rate, brake)
        th, u, v = q[:, ITH], q[:, IU], q[:, IV]
        dq = np.empty_like(q)
        dq[:, IX] = u * np.cos(th) - v * np.sin(th)
        dq[:, IY] = u * np.sin(th) + v * np.cos(th)
        dq[:, ITH] = q[:, IR]
        dq[:, IPHI] = q[:, IP]
        dq[:, IU : IR + 1] = a[:, :4]
        nsw, base = self.nsw, NBODY + 2 * self.nsw
        dq[:, NBODY : NBODY + nsw] = q[:, NBODY + nsw : base]
        dq[:, NBODY + nsw : base] = a[:, 4:]
        if self.nspin:
            dq[:, base:] = fo["spin_dot"]
        return dq
