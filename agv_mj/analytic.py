"""The thesis's analytic vehicle model: forward dynamics and integration.

State per vehicle (ISO 8855, body frame origin below the mass centre)::

    q = [X, Y, theta, phi, u, v, p, r, zeta_1..zeta_nc, zetadot_1..zetadot_nc]

(``phi``, ``p`` stay 0 below 4 DOF; ``v`` stays 0 at 2 DOF.) Accelerations
solve ``M a = f`` with ``a = (u', v', p', r', zeta''_c)``: the thesis's
``a_Q = A^-1 (B + D)`` (eq. 3.78) extended by

* the reflected rotor and wheel spin inertia ``(J N^2 + I_B) / R^2`` as an
  added mass along each wheel's heading at its contact point (MODEL.md 4.5:
  with pure rolling ``omega = v_long / R``; it enters ``M``, not ``f``);
* the second-order caster swivel (MODEL.md 4.4): ``I_c (r' + zeta'') = -d F_c``
  (moment of the side force about the swivel axis); the yaw row carries the
  matching ``I_c zeta''`` so angular momentum is conserved;
* 4 DOF roll of the sprung mass (eq. 3.14 rotated to ISO 8855)::

      sum X = m (u' - r v) + m_s h_s r p
      sum Y = m (v' + r u) - m_s h_s p'
      I_x p' - m_s h_s (v' + r u) - I_xz r' = m_s g h_s phi - C_phi phi - L_p p
      sum N = I_z r' - I_xz p'

Readings of the printed thesis (MODEL.md 4): direction angles from the general
eq. 4.5-4.10 (not 5.1.6); caster side force along the caster's lateral axis
against the slip of its contact point (not sign(zeta)); yaw moment
``sum (x F_y - y F_x)`` at each force's point of application; steering inputs
are quasi-static (no steering-rate terms in the wheel velocities, as eq. 4.8);
a Type B unit steers by its effective angle ``atan(cos(lambda) tan(delta))``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agv_mj import loads, wheel_law
from agv_mj.errors import EngineError
from agv_mj.inputs import Schedule
from agv_mj.spec import GRAVITY_MPS2, VehicleSpec

# Index of the first few state entries.
IX, IY, ITH, IPHI, IU, IV, IP, IR = range(8)
NBODY = 8


@dataclass(frozen=True)
class Options:
    """Numerical options of the analytic engine.

    ``v_eps_mps``: low-speed regularisation (see :mod:`agv_mj.wheel_law`).
    ``omega_eps_radps``: regularisation of motor static friction.
    ``check_step``: refuse an RK4 step beyond the stability limit of the
    low-speed tyre damping (off only for motions without lateral dynamics).
    """

    v_eps_mps: float = wheel_law.V_EPS_MPS
    omega_eps_radps: float = 0.5
    check_step: bool = True


class Model:
    """Arrays of one spec, ready for vectorised evaluation.

    All per-unit arrays have shape ``(n,)`` in the spec's (thesis) order.
    """

    def __init__(self, spec: VehicleSpec, *, options: Options = Options()):
        self.spec = spec
        self.opt = options
        us = spec.units
        self.n = n = len(us)
        self.names = [u.name for u in us]
        f = lambda g: np.array([g(u) for u in us], dtype=float)  # noqa: E731
        self.ax, self.ay = f(lambda u: u.position_m[0]), f(lambda u: u.position_m[1])
        self.R = f(lambda u: u.radius_m)
        self.d = f(lambda u: u.offset_m)
        kinds = [u.kind for u in us]
        self.is_caster = np.array([k == "caster" for k in kinds])
        self.is_steered = np.array([u.steered for u in us])
        self.is_driven = np.array([u.driven for u in us])
        self.caster_idx = np.flatnonzero(self.is_caster)
        self.nc = len(self.caster_idx)
        # Offset direction in the wheel's (heading, lateral) axes: P = A + d (c1 h + c2 n).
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
        # Added mass of spin inertia along each heading (MODEL.md 4.5).
        self.k_spin = (f(lambda u: u.spin_inertia_kgm2) + self.J * self.N**2) / self.R**2
        self.I_c = f(lambda u: u.steer_inertia_kgm2 if u.kind == "caster" else 0.0)[self.caster_idx]
        self.zeta0 = np.array([us[i].caster.initial_angle_rad for i in self.caster_idx])
        # Loads: static part and transfer matrix.
        self.F_static = loads.static_loads(spec)
        self.dynamic = spec.load.model == "dynamic"
        self.P_transfer = loads.transfer_matrix(spec) if self.dynamic else None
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
        self.nstate = NBODY + 2 * self.nc
        # Columns of the acceleration vector that are free at this DOF.
        self.free = [0, 1, 2, 3] if roll else ([0, 1, 3] if spec.dof == 3 else [0, 3])
        self.free += [4 + k for k in range(self.nc)]
        self._M0 = self._base_mass_matrix()

    # ------------------------------------------------------------------ state

    def initial_state(self, batch: int | None = None) -> np.ndarray:
        """At rest at the origin, casters at their initial angles; shape ``(nstate,)`` or ``(batch, nstate)``."""
        q = np.zeros(self.nstate)
        q[NBODY : NBODY + self.nc] = self.zeta0
        return q if batch is None else np.tile(q, (batch, 1))

    # ------------------------------------------------------------- kinematics

    def wheels(self, q: np.ndarray, steer: np.ndarray) -> dict:
        """Contact-point kinematics of every unit, arrays of shape ``(B, n)``.

        ``q``: ``(B, nstate)``; ``steer``: commanded steering angle ``(B, n)``
        (0 for unsteered units).
        """
        B = q.shape[0]
        u, v, r = q[:, IU, None], q[:, IV, None], q[:, IR, None]
        # Heading: effective steering angle (Type B), or caster swivel angle.
        psi = np.where(self.is_steered, np.arctan(self.cos_lam * np.tan(steer)), 0.0)
        zrate = np.zeros((B, self.n))
        if self.nc:
            psi[:, self.caster_idx] = q[:, NBODY : NBODY + self.nc]
            zrate[:, self.caster_idx] = q[:, NBODY + self.nc :]
        c, s = np.cos(psi), np.sin(psi)
        # Contact point P = A + d (c1 h + c2 n), with h = (c, s), n = (-s, c).
        ox = self.d * (self.c1 * c - self.c2 * s)
        oy = self.d * (self.c1 * s + self.c2 * c)
        px, py = self.ax + ox, self.ay + oy
        # Inertial velocity of P (body axes); a caster's arm turns at r + zeta'.
        vx = u - r * py - zrate * oy
        vy = v + r * px + zrate * ox
        v_long = c * vx + s * vy
        v_lat = -s * vx + c * vy
        return dict(psi=psi, c=c, s=s, px=px, py=py, v_long=v_long, v_lat=v_lat, speed=np.hypot(vx, vy), zrate=zrate)

    # ----------------------------------------------------------------- forces

    def forces(self, w: dict, F_z: np.ndarray, current: np.ndarray, voltage: np.ndarray | None) -> dict:
        """Contact forces along heading (``F_h``) and lateral (``F_n``), ``(B, n)``."""
        eps = self.opt.v_eps_mps
        alpha = wheel_law.slip_angle(w["v_long"], w["v_lat"], eps)
        F_n = wheel_law.lateral_force(alpha, self.C_alpha) + wheel_law.coulomb_side_force(w["v_lat"], F_z, self.k_cn, eps)
        F_roll = wheel_law.rolling_force(w["v_long"], w["speed"], F_z, self.k1, self.k2, eps)
        omega = w["v_long"] / self.R
        if voltage is not None:
            current = np.where(self.k_e > 0, wheel_law.voltage_to_current(voltage, omega, self.N, self.k_e, self.R_a), current)
        F_drive = np.where(
            self.is_driven,
            wheel_law.motor_force(current, omega, self.R, self.K_T, self.N, self.D, self.T_f, self.opt.omega_eps_radps),
            0.0,
        )
        return dict(alpha=alpha, F_n=F_n, F_roll=F_roll, F_drive=F_drive, omega=omega, current=current)

    # -------------------------------------------------------------- dynamics

    def accelerations(self, q, steer, current, voltage=None, F_z=None):
        """Solve ``M a = f``; returns ``(a, wheels, forces, F_z)``, ``a`` of shape ``(B, 4 + nc)``."""
        B = q.shape[0]
        w = self.wheels(q, steer)
        if F_z is None:
            F_z = np.broadcast_to(self.F_static, (B, self.n))
        fo = self.forces(w, F_z, current, voltage)
        u, v, p, r, phi = q[:, IU], q[:, IV], q[:, IP], q[:, IR], q[:, IPHI]
        c, s, px, py = w["c"], w["s"], w["px"], w["py"]
        F_h = fo["F_drive"] + fo["F_roll"]
        F_n = fo["F_n"]
        # Point where the spin added mass acts, and the velocity part of its acceleration.
        qx = np.where(self.is_caster, self.ax, px)
        qy = np.where(self.is_caster, self.ay, py)
        a0x = -r[:, None] * v[:, None] - r[:, None] ** 2 * qx
        a0y = r[:, None] * u[:, None] - r[:, None] ** 2 * qy
        psidot = r[:, None] + w["zrate"]
        a_l0 = c * a0x + s * a0y + psidot * w["v_lat"] + np.where(self.is_caster, psidot**2 * self.d, 0.0)
        F_h = F_h - self.k_spin * a_l0
        Fx = c * F_h - s * F_n
        Fy = s * F_h + c * F_n
        k = 4 + self.nc
        f = np.zeros((B, k))
        f[:, 0] = Fx.sum(1) + self.m * r * v - self.ms * self.hs * r * p
        f[:, 1] = Fy.sum(1) - self.m * r * u
        f[:, 2] = self.ms * GRAVITY_MPS2 * self.hs * phi - self.Cphi * phi - self.Lp * p + self.ms * self.hs * r * u
        f[:, 3] = (px * Fy - py * Fx).sum(1)
        if self.nc:
            f[:, 4 + np.arange(self.nc)] = -self.d[self.caster_idx] * F_n[:, self.caster_idx]
        Jr = s * qx - c * qy
        M = self.mass_matrix(c, s, Jr)
        fr = self.free
        a = np.zeros((B, k))
        a[:, fr] = np.linalg.solve(M[:, fr][:, :, fr], f[:, fr][..., None])[..., 0]
        # Longitudinal ground force on each wheel: drive and rolling resistance
        # less what spins the wheel (and rotor) up, k (a_l0 + J a).
        a_l = a_l0 + np.einsum("bni,bi->bn", np.stack([c, s, np.zeros_like(c), Jr], axis=-1), a[:, :4])
        fo["F_ground_long"] = fo["F_drive"] + fo["F_roll"] - self.k_spin * a_l
        return a, w, fo, F_z

    def _base_mass_matrix(self) -> np.ndarray:
        """The constant part of ``M`` (body, roll coupling, caster swivels), ``(k, k)``."""
        k = 4 + self.nc
        M = np.zeros((k, k))
        M[0, 0] = M[1, 1] = self.m
        M[1, 2] = M[2, 1] = -self.ms * self.hs
        M[2, 2] = self.Ix
        M[2, 3] = M[3, 2] = -self.Ixz
        M[3, 3] = self.Iz
        if self.nc:
            ci = np.arange(self.nc)
            M[3, 4 + ci] = M[4 + ci, 3] = self.I_c
            M[4 + ci, 4 + ci] = self.I_c
        return M

    def mass_matrix(self, c, s, Jr):
        """``M`` of ``M a = f``, shape ``(B, 4 + nc, 4 + nc)``; ``c, s`` the headings, ``Jr`` the yaw lever of the spin added mass."""
        M = np.repeat(self._M0[None], c.shape[0], axis=0)
        # Added spin mass: sum_i k_i J_i^T J_i with J_i = (h_x, h_y, 0, h_y q_x - h_x q_y).
        k = self.k_spin
        kc, ks = k * c, k * s
        m00, m01, m03 = (kc * c).sum(1), (kc * s).sum(1), (kc * Jr).sum(1)
        m11, m13, m33 = (ks * s).sum(1), (ks * Jr).sum(1), (k * Jr * Jr).sum(1)
        M[:, 0, 0] += m00
        M[:, 1, 1] += m11
        M[:, 3, 3] += m33
        M[:, 0, 1] += m01
        M[:, 1, 0] += m01
        M[:, 0, 3] += m03
        M[:, 3, 0] += m03
        M[:, 1, 3] += m13
        M[:, 3, 1] += m13
        return M

    def stiffest_rate(self) -> float:
        """Largest decay rate [1/s] of the linearised damping at standstill.

        Near rest the regularised laws are dampers: lateral ``C_alpha / eps``
        (Coulomb casters ``k_cn F_z / eps``), rolling ``k1 F_z / eps``, motor
        friction ``(N / R)^2 T_f / omega_eps``. With their velocity rows ``J``
        in the free accelerations, the rate is the largest eigenvalue of
        ``M^-1 sum c J^T J``; an explicit step needs ``dt * rate`` below ~2.8 (RK4)
        or 2 (semi-implicit Euler).
        """
        q = self.initial_state(1)
        w = self.wheels(q, np.zeros((1, self.n)))
        c, s, px, py = w["c"][0], w["s"][0], w["px"][0], w["py"][0]
        eps = self.opt.v_eps_mps
        k = 4 + self.nc
        lat = np.zeros((self.n, k))
        lon = np.zeros((self.n, k))
        lat[:, 0], lat[:, 1], lat[:, 3] = -s, c, s * py + c * px
        lon[:, 0], lon[:, 1], lon[:, 3] = c, s, s * px - c * py
        if self.nc:
            lat[self.caster_idx, 4 + np.arange(self.nc)] = -self.d[self.caster_idx]
        Fz = self.F_static
        c_lat = self.C_alpha / eps + self.k_cn * Fz / eps
        c_lon = self.k1 * Fz / eps + (self.N / self.R) ** 2 * self.T_f / self.opt.omega_eps_radps
        C = np.einsum("n,ni,nj->ij", c_lat, lat, lat) + np.einsum("n,ni,nj->ij", c_lon, lon, lon)
        qx = np.where(self.is_caster, self.ax, px)
        qy = np.where(self.is_caster, self.ay, py)
        M = self.mass_matrix(c[None], s[None], (s * qx - c * qy)[None])[0]
        fr = self.free
        ev = np.linalg.eigvals(np.linalg.solve(M[np.ix_(fr, fr)], C[np.ix_(fr, fr)]))
        return float(np.max(ev.real))

    def loads_for(self, q, a):
        """Dynamic normal loads from the body accelerations ``a`` (``(B, n)``)."""
        u, v, r = q[:, IU], q[:, IV], q[:, IR]
        a_x = a[:, 0] - r * v
        a_y = a[:, 1] + r * u
        return loads.transferred_loads(self.spec, self.F_static, self.P_transfer, a_x, a_y, q[:, IPHI])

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


# ---------------------------------------------------------------------- inputs


class InputArrays:
    """A :class:`Schedule` evaluated as arrays ``(B, n)`` for a model."""

    def __init__(self, model: Model, schedules: list[Schedule]):
        for sch in schedules:
            for group, mask, what in (("current_A", model.is_driven, "driven"), ("voltage_V", model.is_driven, "driven"), ("steer_rad", model.is_steered, "steered")):
                for name in getattr(sch, group):
                    if name not in model.names or not mask[model.names.index(name)]:
                        raise EngineError(f"inputs.{group}.{name}: no {what} unit of that name; {what} units: {', '.join(n for n, k in zip(model.names, mask) if k) or '(none)'}")
        self.model = model
        self.schedules = schedules
        self.has_voltage = any(s.voltage_V for s in schedules)
        self._last_t, self._last = None, None

    def _eval(self, group: str, t: float) -> np.ndarray:
        out = np.zeros((len(self.schedules), self.model.n))
        for b, sch in enumerate(self.schedules):
            for name, sig in getattr(sch, group).items():
                out[b, self.model.names.index(name)] = float(sig(t))
        return out

    def at(self, t: float):
        """``(steer, current, voltage or None)`` at time ``t`` (the last time is cached: RK4 asks twice)."""
        if self._last_t != t:
            volt = self._eval("voltage_V", t) if self.has_voltage else None
            self._last = (self._eval("steer_rad", t), self._eval("current_A", t), volt)
            self._last_t = t
        return self._last


# ----------------------------------------------------------------- integration


def rk4_step(model: Model, q, t, dt, inputs: InputArrays):
    """One classical RK4 step for the batch ``q`` (``(B, nstate)``)."""
    f = lambda tt, qq: model.rhs(qq, *inputs.at(tt))  # noqa: E731
    k1 = f(t, q)
    k2 = f(t + dt / 2, q + dt / 2 * k1)
    k3 = f(t + dt / 2, q + dt / 2 * k2)
    k4 = f(t + dt, q + dt * k3)
    return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# Dormand-Prince 5(4) tableau.
_DP_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1])
_DP_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_DP_B5 = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
_DP_B4 = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])


def _dp_step(f, t, q, dt):
    ks = []
    for i in range(7):
        qi = q + dt * sum(a * k for a, k in zip(_DP_A[i], ks)) if i else q
        ks.append(f(t + _DP_C[i] * dt, qi))
    q5 = q + dt * sum(b * k for b, k in zip(_DP_B5, ks))
    q4 = q + dt * sum(b * k for b, k in zip(_DP_B4, ks))
    return q5, q5 - q4


def integrate(
    model: Model,
    inputs: InputArrays,
    duration_s: float,
    *,
    dt_s: float = 5e-4,
    method: str = "rk4",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    output_dt_s: float = 0.01,
    q0: np.ndarray | None = None,
    progress=None,
):
    """Integrate the batch from ``q0`` (default: at rest) for ``duration_s``.

    ``method``: ``"rk4"`` (fixed step ``dt_s``) or ``"rk45"`` (Dormand-Prince
    with error control: each step keeps ``|err| <= atol + rtol |q|`` in every
    component; ``dt_s`` is the first trial step). Returns ``(t, q)`` sampled every
    ``output_dt_s``: shapes ``(k,)`` and ``(k, B, nstate)``. ``progress(frac)``
    is called now and then.
    """
    if method not in ("rk4", "rk45"):
        raise EngineError(f"method = {method!r} is not a valid choice; valid choices: rk4, rk45")
    if not dt_s > 0:
        raise EngineError(f"dt_s = {dt_s!r} must be > 0")
    if method == "rk4" and model.opt.check_step:
        try:
            wheel_law.check_step(dt_s, model.stiffest_rate(), 2.5, "dt_s")
        except ValueError as e:
            raise EngineError(str(e)) from None
    B = len(inputs.schedules)
    q = model.initial_state(B) if q0 is None else np.array(q0, dtype=float).reshape(B, model.nstate)
    n_out = int(round(duration_s / output_dt_s))
    t_out = np.arange(n_out + 1) * output_dt_s
    Q = np.empty((n_out + 1, B, model.nstate))
    Q[0] = q
    t = 0.0
    f = lambda tt, qq: model.rhs(qq, *inputs.at(tt))  # noqa: E731
    h = dt_s
    for j in range(1, n_out + 1):
        t_end = t_out[j]
        if method == "rk4":
            steps = max(1, int(round(output_dt_s / dt_s)))
            hh = (t_end - t) / steps
            for _ in range(steps):
                q = rk4_step(model, q, t, hh, inputs)
                t += hh
        else:
            while t < t_end - 1e-14:
                hh = min(h, t_end - t)
                q_new, err = _dp_step(f, t, q, hh)
                scale = atol + rtol * np.maximum(np.abs(q), np.abs(q_new))
                e = float(np.max(np.abs(err) / scale)) if q.size else 0.0
                if e <= 1.0 or hh < 1e-10:
                    t += hh
                    q = q_new
                h = hh * min(5.0, max(0.2, 0.9 * (e + 1e-16) ** -0.2))
        t = float(t_end)
        Q[j] = q
        if not np.all(np.isfinite(q)):
            raise EngineError(f"the state became non-finite at t = {t_end:.4g} s")
        if progress is not None and (j % 50 == 0 or j == n_out):
            progress(j / n_out)
    return t_out, Q


# ----------------------------------------------------------------------- runs


def simulate(
    spec: VehicleSpec,
    schedule: Schedule | None = None,
    *,
    duration_s: float | None = None,
    dt_s: float = 5e-4,
    method: str = "rk4",
    output_dt_s: float = 0.01,
    options: Options = Options(),
    progress=None,
):
    """Run one vehicle from rest; returns a :class:`agv_mj.trace.Trace`.

    ``schedule`` defaults to the spec's own ``[inputs]`` (all inputs 0 when it
    has none); ``duration_s`` to the schedule's.
    """
    from agv_mj.trace import Trace

    schedule = schedule or spec.inputs or Schedule()
    duration_s = duration_s if duration_s is not None else schedule.duration_s
    if not duration_s > 0:
        raise EngineError(f"duration_s = {duration_s!r} must be > 0")
    model = Model(spec, options=options)
    inputs = InputArrays(model, [schedule])
    t, Q = integrate(model, inputs, duration_s, dt_s=dt_s, method=method, output_dt_s=output_dt_s, progress=progress)
    return Trace.from_states(model, inputs, t, Q[:, 0, :])
