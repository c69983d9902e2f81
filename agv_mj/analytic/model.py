"""The thesis's analytic vehicle model: forward dynamics (numpy reference).

State per vehicle (ISO 8855, body frame origin below the mass centre)::

    q = [X, Y, theta, phi, u, v, p, r, zeta_1..zeta_nc, zetadot_1..zetadot_nc]

(``phi``, ``p`` stay 0 below 4 DOF; ``v`` stays 0 at 2 DOF.) Accelerations
solve ``M a = f`` with ``a = (u', v', p', r', zeta''_c)``: the thesis's
``a_Q = A^-1 (B + D)`` (eq. 3.78) extended by

* the reflected rotor and wheel spin inertia ``(J N^2 + I_B) / R^2`` as an
  added mass along each wheel's heading at its contact point (with pure
  rolling ``omega = v_long / R``; it enters ``M``, not ``f``);
* the second-order caster swivel: ``I_c (r' + zeta'') = -d F_c`` (moment of
  the side force about the swivel axis); the yaw row carries the matching
  ``I_c zeta''`` so angular momentum is conserved;
* 4 DOF roll of the sprung mass (eq. 3.14 rotated to ISO 8855)::

      sum X = m (u' - r v) + m_s h_s r p
      sum Y = m (v' + r u) - m_s h_s p'
      I_x p' - m_s h_s (v' + r u) - I_xz r' = m_s g h_s phi - C_phi phi - L_p p
      sum N = I_z r' - I_xz p'

Readings of the printed thesis (``docs/model.md``): direction angles from the
general eq. 4.5-4.10 (not 5.1.6); caster side force along the caster's
lateral axis against the slip of its contact point (not sign(zeta)); yaw
moment ``sum (x F_y - y F_x)`` at each force's point of application; steering
inputs are quasi-static (no steering-rate terms in the wheel velocities, as
eq. 4.8); a Type B unit steers by its effective angle
``atan(cos(lambda) tan(delta))``.
"""

from __future__ import annotations

import numpy as np

from agv_mj.formats.options import ModelOptions
from agv_mj.formats.vehicle import GRAVITY_MPS2, VehicleSpec
from agv_mj.vehicle import loads, wheel_law
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.mass import mass_matrix

# Index of the first few state entries.
IX, IY, ITH, IPHI, IU, IV, IP, IR = range(8)
NBODY = 8


class Model:
    """The spec's arrays (:class:`VehicleArrays`) and the right-hand side, vectorised over a batch ``B``."""

    def __init__(self, spec: VehicleSpec, *, options: ModelOptions = ModelOptions()):
        self.spec = spec
        self.opt = options
        self.arr = a = VehicleArrays(spec)
        self.n, self.nc, self.names = a.n, a.nc, a.names
        self.is_driven, self.is_steered, self.is_caster = a.is_driven, a.is_steered, a.is_caster
        self.dynamic = spec.load.model == "dynamic"
        self.P_transfer = loads.transfer_matrix(spec) if self.dynamic else None
        self.nstate = NBODY + 2 * a.nc

    def initial_state(self, batch: int | None = None) -> np.ndarray:
        """At rest at the origin, casters at their initial angles; shape ``(nstate,)`` or ``(batch, nstate)``."""
        q = np.zeros(self.nstate)
        q[NBODY : NBODY + self.nc] = self.arr.zeta0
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
        psi = a.headings(steer, q[:, NBODY : NBODY + self.nc])
        zrate = np.zeros((B, self.n))
        if self.nc:
            zrate[:, a.caster_idx] = q[:, NBODY + self.nc :]
        c, s = np.cos(psi), np.sin(psi)
        ox, oy, px, py = a.contact_points(c, s)
        # Inertial velocity of P (body axes); a caster's arm turns at r + zeta'.
        vx = u - r * py - zrate * oy
        vy = v + r * px + zrate * ox
        v_long = c * vx + s * vy
        v_lat = -s * vx + c * vy
        return dict(psi=psi, c=c, s=s, px=px, py=py, v_long=v_long, v_lat=v_lat, speed=np.hypot(vx, vy), zrate=zrate)

    # ----------------------------------------------------------------- forces

    def forces(self, w: dict, F_z: np.ndarray, current: np.ndarray, voltage: np.ndarray | None) -> dict:
        """Contact forces along heading (``F_h``) and lateral (``F_n``), ``(B, n)``."""
        a = self.arr
        eps = self.opt.v_eps_mps
        alpha = wheel_law.slip_angle(w["v_long"], w["v_lat"], eps)
        F_n = wheel_law.lateral_force(alpha, a.C_alpha) + wheel_law.coulomb_side_force(w["v_lat"], F_z, a.k_cn, eps)
        F_roll = wheel_law.rolling_force(w["v_long"], w["speed"], F_z, a.k1, a.k2, eps)
        omega = w["v_long"] / a.R
        if voltage is not None:
            current = np.where(a.k_e > 0, wheel_law.voltage_to_current(voltage, omega, a.N, a.k_e, a.R_a), current)
        F_drive = np.where(
            a.is_driven,
            wheel_law.motor_force(current, omega, a.R, a.K_T, a.N, a.D, a.T_f, self.opt.omega_eps_radps),
            0.0,
        )
        return dict(alpha=alpha, F_n=F_n, F_roll=F_roll, F_drive=F_drive, omega=omega, current=current)

    # -------------------------------------------------------------- dynamics

    def accelerations(self, q, steer, current, voltage=None, F_z=None):
        """Solve ``M a = f``; returns ``(a, wheels, forces, F_z)``, ``a`` of shape ``(B, 4 + nc)``."""
        ar = self.arr
        B = q.shape[0]
        w = self.wheels(q, steer)
        if F_z is None:
            F_z = np.broadcast_to(ar.F_static, (B, self.n))
        fo = self.forces(w, F_z, current, voltage)
        u, v, p, r, phi = q[:, IU], q[:, IV], q[:, IP], q[:, IR], q[:, IPHI]
        c, s, px, py = w["c"], w["s"], w["px"], w["py"]
        F_h = fo["F_drive"] + fo["F_roll"]
        F_n = fo["F_n"]
        # Point where the spin added mass acts, and the velocity part of its acceleration.
        qx, qy = ar.spin_points(px, py)
        a0x = -r[:, None] * v[:, None] - r[:, None] ** 2 * qx
        a0y = r[:, None] * u[:, None] - r[:, None] ** 2 * qy
        psidot = r[:, None] + w["zrate"]
        a_l0 = c * a0x + s * a0y + psidot * w["v_lat"] + np.where(ar.is_caster, psidot**2 * ar.d, 0.0)
        F_h = F_h - ar.k_spin * a_l0
        Fx = c * F_h - s * F_n
        Fy = s * F_h + c * F_n
        k = 4 + self.nc
        f = np.zeros((B, k))
        f[:, 0] = Fx.sum(1) + ar.m * r * v - ar.ms * ar.hs * r * p
        f[:, 1] = Fy.sum(1) - ar.m * r * u
        f[:, 2] = ar.ms * GRAVITY_MPS2 * ar.hs * phi - ar.Cphi * phi - ar.Lp * p + ar.ms * ar.hs * r * u
        f[:, 3] = (px * Fy - py * Fx).sum(1)
        if self.nc:
            f[:, 4 + np.arange(self.nc)] = -ar.d[ar.caster_idx] * F_n[:, ar.caster_idx]
        Jr = s * qx - c * qy
        M = mass_matrix(ar.M0, ar.k_spin, c, s, Jr)
        fr = ar.free
        a = np.zeros((B, k))
        a[:, fr] = np.linalg.solve(M[:, fr][:, :, fr], f[:, fr][..., None])[..., 0]
        # Longitudinal ground force on each wheel: drive and rolling resistance
        # less what spins the wheel (and rotor) up, k (a_l0 + J a).
        a_l = a_l0 + np.einsum("bni,bi->bn", np.stack([c, s, np.zeros_like(c), Jr], axis=-1), a[:, :4])
        fo["F_ground_long"] = fo["F_drive"] + fo["F_roll"] - ar.k_spin * a_l
        return a, w, fo, F_z

    def loads_for(self, q, a):
        """Dynamic normal loads from the body accelerations ``a`` (``(B, n)``)."""
        u, v, r = q[:, IU], q[:, IV], q[:, IR]
        a_x = a[:, 0] - r * v
        a_y = a[:, 1] + r * u
        return loads.transferred_loads(self.spec, self.arr.F_static, self.P_transfer, a_x, a_y, q[:, IPHI])

    def evaluate(self, q, steer, current, voltage=None):
        """Accelerations with the spec's load model (one fixed-point pass for ``dynamic``)."""
        a, w, fo, F_z = self.accelerations(q, steer, current, voltage)
        if self.dynamic:
            F_z = self.loads_for(q, a)
            a, w, fo, F_z = self.accelerations(q, steer, current, voltage, F_z)
        return a, w, fo, F_z

    def rhs(self, q, steer, current, voltage=None):
        """State derivative ``dq/dt``, shape ``(B, nstate)``."""
        a = self.evaluate(q, steer, current, voltage)[0]
        th, u, v = q[:, ITH], q[:, IU], q[:, IV]
        dq = np.empty_like(q)
        dq[:, IX] = u * np.cos(th) - v * np.sin(th)
        dq[:, IY] = u * np.sin(th) + v * np.cos(th)
        dq[:, ITH] = q[:, IR]
        dq[:, IPHI] = q[:, IP]
        dq[:, IU : IR + 1] = a[:, :4]
        dq[:, NBODY : NBODY + self.nc] = q[:, NBODY + self.nc :]
        dq[:, NBODY + self.nc :] = a[:, 4:]
        return dq
