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

from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import VehicleSpec


def _fold(delta):
    """Bring an angle into [-pi/2, pi/2] by adding a multiple of pi."""
    return (delta + np.pi / 2) % np.pi - np.pi / 2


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


def path_motion(xy, speed_mps: float, *, samples: int | None = None) -> dict:
    """Body motion that follows a planar path at constant speed, heading along it.

    ``xy``: waypoints, shape ``(k, 2)`` in the ground frame (k >= 3), joined by
    straight segments and resampled evenly by arc length. Returns
    ``{"time_s", "u_mps", "v_mps", "r_radps", "yaw_rad"}`` arrays of shape
    ``(samples,)`` with u = speed, v = 0 and r = speed * curvature, the
    curvature from the turning of the path's tangent per arc length.
    """
    xy = np.asarray(xy, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 3:
        raise ValueError(f"xy has shape {xy.shape}; it must be (k, 2) with k >= 3 waypoints")
    if not speed_mps > 0:
        raise ValueError(f"speed_mps = {speed_mps!r} must be > 0")
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = samples or max(3, len(xy))
    si = np.linspace(0.0, s[-1], n)
    x, y = np.interp(si, s, xy[:, 0]), np.interp(si, s, xy[:, 1])
    yaw = np.unwrap(np.arctan2(np.gradient(y, si), np.gradient(x, si)))
    kappa = np.gradient(yaw, si)
    return {
        "time_s": si / speed_mps,
        "u_mps": np.full(n, float(speed_mps)),
        "v_mps": np.zeros(n),
        "r_radps": speed_mps * kappa,
        "yaw_rad": yaw,
    }


def path_schedule(spec: VehicleSpec, xy, speed_mps: float, *, samples: int | None = None):
    """Steering schedule (table signals) that makes ``spec`` follow a path (see :func:`path_motion`)."""
    m = path_motion(xy, speed_mps, samples=samples)
    ik = inverse_kinematics(spec, m["u_mps"], m["v_mps"], m["r_radps"])
    steer = {name: Signal.table(m["time_s"], ang) for name, ang in ik["steer_rad"].items()}
    return Schedule(duration_s=float(m["time_s"][-1]), steer_rad=steer), m
