"""The path-tracking controller: one implementation that steps either engine.

At a fixed rate it reads the engine's state (a :class:`Measurement`) and
returns steering angles and motor currents, held until the next tick:

1. Kanayama's kinematic tracking law (Kanayama et al., "A stable tracking
   control method for an autonomous mobile robot", ICRA 1990) on the tracked
   point P: with the pose error ``(e_x, e_y, e_theta)`` in the body frame,
   ``v_c = v_r cos(e_theta) + k_x e_x`` and
   ``w_c = w_r + v_r (k_y e_y + k_theta sin(e_theta))``. Linearised on a
   straight line the lateral error obeys ``e'' + k_theta v_r e' + k_y v_r^2 e = 0``:
   ``k_y = (omega_n / v_cruise)^2`` and ``k_theta = 2 zeta omega_n / v_cruise``
   put its poles at ``omega_n``, damping ``zeta``, at cruise speed. An
   integral of ``e_y`` (at ``0.3 omega_n``, while the reference moves) removes
   the steady offset a model mismatch leaves on a circle.
2. Inverse kinematics of ``(v_c, w_c)``: steering angles and wheel speeds.
3. Per driven motor a wheel-speed PI loop (as CONCIC-2's velocity loops) on
   the inverse-dynamics feedforward: ``i = i_ff + K_p e_omega + K_i int e_omega``,
   the speed measured as the wheel's rolling speed over the ground
   (``v_long / R`` of the measured motion at the steering in force: what
   the gains' ``J`` assumes; on the analytic engine it is the wheel's spin),
   on the part of the wheel-speed errors a rigid motion can remove
   (:meth:`Tracker.rigid_part`),
   ``K_p = omega_b J / (K_T N)`` with ``J`` the wheel's share of the vehicle's
   inertia reflected to its axle, ``K_i = K_p omega_b / 4``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agv_mj.analytic import point
from agv_mj.analytic.model import IR, ITH, IU, IV, IX, IY, Model
from agv_mj.control.inverse import InverseDynamics
from agv_mj.control.reference import Reference
from agv_mj.engines import Measurement
from agv_mj.engines.analytic import OMEGA_ROW

HOLD_MPS = 1e-3  # below this speed of its joint a steered wheel keeps its angle


@dataclass(frozen=True)
class Gains:
    omega_n_radps: float = 1.0  # lateral error loop natural frequency at cruise speed
    zeta: float = 0.9
    k_x_per_s: float = 1.0  # along-track error
    integral_ratio: float = 0.3  # cross-track integral at this fraction of omega_n (removes a steady offset on a circle)
    wheel_bandwidth_radps: float = 40.0
    rate_hz: float = 100.0  # control rate
    sign: float = 1.0  # -1 flips the lateral gains (a test of the tests: it must diverge)


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class Tracker:
    def __init__(self, model: Model, reference: Reference, gains: Gains = Gains()):
        self.model, self.ref, self.g = model, reference, gains
        self.inv = InverseDynamics(model)
        a = model.arr
        v = reference.plan.cruise_mps
        self.k_y = gains.sign * (gains.omega_n_radps / v) ** 2
        self.k_th = gains.sign * 2 * gains.zeta * gains.omega_n_radps / v
        n_drv = max(1, int(np.sum(a.is_driven)))
        mass = model.spec.body.mass_kg
        J = mass / n_drv * a.R**2 + a.k_spin * a.R**2  # the wheel's share of the vehicle, and its own spin inertia, at the axle
        with np.errstate(divide="ignore", invalid="ignore"):
            self.K_p = np.where(a.is_driven, gains.wheel_bandwidth_radps * J / (a.K_T * a.N), 0.0)
        self.K_i = self.K_p * gains.wheel_bandwidth_radps / 4
        self.w_i = gains.integral_ratio * gains.omega_n_radps
        self.dt = 1.0 / gains.rate_hz
        self.reset()

    def reset(self):
        self.integral = np.zeros(self.model.n)
        self.last_steer = np.zeros(self.model.n)
        self.e_y_int = 0.0

    def hold_at_rest(self, steer: np.ndarray, u: float, v: float, r: float) -> np.ndarray:
        """A steered wheel whose joint would move slower than :data:`HOLD_MPS` keeps its last angle (at rest the angle is undefined)."""
        a = self.model.arr
        speed = np.hypot(u - r * a.ay, v + r * a.ax)
        out = np.where(a.is_steered & (speed < HOLD_MPS), self.last_steer, steer)
        self.last_steer = out
        return out

    def rigid_part(self, q, steer, e_w: np.ndarray) -> np.ndarray:
        """The part of the wheel-speed errors that a rigid body motion can remove.

        With more driven wheels than outputs (four driving-steering units) the
        wheel speeds of a rigid motion satisfy constraints; an error outside
        them is slip no current removes, and integrating it would wind the
        loops up against each other. ``omega = G (u, v, r)`` at the commanded
        steering: the error is projected onto the range of ``G`` (the identity
        for a differential drive).
        """
        drv = self.model.arr.is_driven
        if np.count_nonzero(drv) <= len(self.inv.outputs):
            return e_w
        G = self.inv.speed_map(q, steer)[drv]
        out = np.zeros_like(e_w)
        out[drv] = G @ (np.linalg.pinv(G, rcond=1e-6) @ e_w[drv])
        return out

    def rolling_speeds(self, q) -> np.ndarray:
        """Each wheel's rolling speed over the ground, ``v_long / R`` (rad/s), at state ``q`` and the steering last commanded.

        Not the wheel's own spin: on MuJoCo that leads the ground speed by the
        slip its wheel law needs to carry traction (docs/model.md), a fast mode
        the wheel-speed gains are not designed for (with the 2268 kg six-wheel
        AGV's gains it made the loop unstable within 0.2 s).
        """
        zero = np.zeros(self.model.n)
        if self.inv.cm is not None:
            return point.outputs(self.inv.cm, q, self.last_steer, zero)[1][OMEGA_ROW]
        w = self.model.wheels(np.asarray(q, dtype=float)[None, :], self.last_steer[None, :])
        return (w["v_long"] / self.model.arr.R)[0]

    def point(self, q) -> tuple[float, float]:
        th = q[ITH]
        return q[IX] + math.cos(th) * self.inv.x_P, q[IY] + math.sin(th) * self.inv.x_P

    def errors(self, q, r: dict) -> tuple[float, float, float]:
        """The tracked point's errors ``(e_x, e_y)`` in the body frame and the heading error, against the reference sample ``r``."""
        px, py = self.point(q)
        th = q[ITH]
        dx, dy = r["x"] - px, r["y"] - py
        return math.cos(th) * dx + math.sin(th) * dy, -math.sin(th) * dx + math.cos(th) * dy, wrap(r["heading"] - th)

    def __call__(self, t: float, m: Measurement) -> tuple[np.ndarray, np.ndarray]:
        q = m.q[: self.model.nstate]  # (a slipping plant's spins follow the controller's state: control/run.py)
        omega = self.rolling_speeds(q)
        self.last_ref = r = self.ref.at(t)  # kept for the caller's metrics
        e_x, e_y, e_th = self.errors(q, r)
        v_r, w_r = r["speed"], r["yaw_rate"]
        v_c = v_r * math.cos(e_th) + self.g.k_x_per_s * e_x
        self.e_y_int += e_y * self.dt * (v_r > 0)
        w_c = w_r + v_r * (self.k_y * (e_y + self.w_i * self.e_y_int) + self.k_th * math.sin(e_th))
        u, v, rr = self.inv.body_velocity(v_c, w_c)
        steer, omega_des = self.inv.kinematics(u, v, rr)
        steer = self.hold_at_rest(steer, u, v, rr)
        # Feedforward: the reference's accelerations, at the measured state with the commanded steering.
        rates = {IU: r["accel"], IV: -r["yaw_accel"] * self.inv.x_P, IR: r["yaw_accel"]}
        y_dot = [rates[o] for o in self.inv.outputs]
        i_ff = self.inv.currents(q, steer, y_dot, strict=False)
        e_w = self.rigid_part(q, steer, np.where(self.model.arr.is_driven, omega_des - omega, 0.0))
        self.integral += e_w * self.dt
        current = i_ff + self.K_p * e_w + self.K_i * self.integral
        return steer, np.where(self.model.arr.is_driven, current, 0.0)
