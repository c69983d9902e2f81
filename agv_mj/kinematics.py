"""Inverse kinematics: steering angles and wheel speeds for a desired body motion.

Thesis ch. 2.5: kinematic constraint 2 (no side slip) gives each steered
unit's angle, constraint 1 (pure rolling) each wheel's spin. Quasi-static, as
the analytic engine: steering-rate terms are left out.

* Type A (and zero offset): the offset arm is perpendicular to the wheel plane,
  so the no-slip condition at B equals the one at joint A (thesis eq. 2.27a):
  ``delta = atan2(v + r x_a, u - r y_a)``.
* Type B: B lies Delta ahead of A along the heading, so
  ``-sin(d) (u - r y_a) + cos(d) (v + r x_a) + r Delta = 0``, solved for the
  effective angle d, then ``delta_actual = atan(tan(d) / cos(lambda))``.

An angle outside ``[-pi/2, pi/2]`` is folded by pi (the wheel then rolls
backwards, negative spin).
"""

from __future__ import annotations

import numpy as np

from agv_mj.spec import VehicleSpec


def _fold(delta):
    """Bring an angle into [-pi/2, pi/2] by adding a multiple of pi."""
    return (delta + np.pi / 2) % np.pi - np.pi / 2


def body_velocity(X_dot, Y_dot, yaw):
    """Ground-frame velocity (Xdot, Ydot) to body-frame (u, v) at heading ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return c * X_dot + s * Y_dot, -s * X_dot + c * Y_dot


def inverse_kinematics(spec: VehicleSpec, u, v, r) -> dict:
    """Steering angles and wheel speeds for body velocity ``(u, v, r)``.

    Arguments broadcast (scalars or arrays of one shape ``S``). Returns
    ``{"steer_rad": {name: S}, "omega_radps": {name: S}}``: the commanded
    (actual) angle of every steered unit and the pure-rolling spin of every
    non-caster unit.
    """
    u, v, r = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (u, v, r)))
    steer, omega = {}, {}
    for unit in spec.units:
        if unit.kind == "caster":
            continue
        xa, ya = unit.position_m
        vx, vy = u - r * ya, v + r * xa
        if unit.steered:
            st = unit.steering
            if st.type == "A" or st.effective_offset_m == 0.0:
                d_eff = np.arctan2(vy, vx)
            else:
                D = st.effective_offset_m
                amp = np.hypot(vx, vy)
                phi0 = np.arctan2(vy, vx)
                # Vy cos d - Vx sin d = amp sin(phi0 - d) = -r Delta.
                ratio = np.clip(r * D / np.where(amp > 0, amp, 1.0), -1.0, 1.0)
                d_eff = phi0 + np.arcsin(ratio)
            d_eff = _fold(np.where(np.hypot(vx, vy) > 0, d_eff, 0.0))
            lam = st.inclination_rad if st.type == "B" else 0.0
            delta = np.arctan(np.tan(d_eff) / np.cos(lam))
            steer[unit.name] = delta
        else:
            d_eff = np.zeros_like(u)
        px, py = unit.wheel_centre_xy(d_eff)
        c, s = np.cos(d_eff), np.sin(d_eff)
        v_long = c * (u - r * py) + s * (v + r * px)
        omega[unit.name] = v_long / unit.radius_m
    return {"steer_rad": steer, "omega_radps": omega}
