"""The thesis's wheel-ground force law on plain arrays (shared by both engines).

Every function takes arrays of one broadcastable shape ``(..., n)`` (batch and
wheels) and returns arrays of that shape. Conventions: ``v_long`` is the
contact-point velocity along the wheel heading, ``v_lat`` across it (ISO 8855:
positive to the wheel's left); forces are along the same axes, on the vehicle.

Low-speed regularisation (the thesis's own start from rest is 0/0 in the slip
angle). With ``eps`` = ``v_eps_mps`` (default 0.05 m/s):

* slip angle ``alpha = atan(v_lat / sqrt(v_long^2 + eps^2))``: exactly 0 at
  rest, within (eps/v)^2 / 2 of ``atan2(v_lat, |v_long|)`` at speed v, and a
  lateral damper ``C_alpha / eps`` near standstill instead of a singularity;
* Coulomb laws (rolling resistance, caster side friction, motor static
  friction) use ``sat(x) = x / sqrt(x^2 + eps^2)`` instead of ``sign(x)``, so
  they vanish at rest and are smooth enough for RK4.
"""

from __future__ import annotations

import numpy as np

from agv_mj.formats.options import V_EPS_MPS


def sat(x, eps):
    """Smooth sign: ``x / sqrt(x^2 + eps^2)``; 0 at 0, -> +-1 for |x| >> eps."""
    return x / np.sqrt(x * x + eps * eps)


def slip_angle(v_long, v_lat, eps=V_EPS_MPS):
    """Regularised slip angle [rad] (see module docstring)."""
    return np.arctan(v_lat / np.sqrt(v_long * v_long + eps * eps))


def lateral_force(alpha, cornering_stiffness):
    """Cornering force ``-C_alpha * alpha`` [N] (thesis eq. 4.12)."""
    return -cornering_stiffness * alpha


def coulomb_side_force(v_lat, F_z, k_cn, eps=V_EPS_MPS):
    """Caster side friction ``-k_cn F_z sat(v_lat)`` [N]: opposes the side slip (docs/model.md, caster side force)."""
    return -k_cn * F_z * sat(v_lat, eps)


def rolling_coefficient(speed, k1, k2):
    """``f_r = k1 (1 + k2 |v|)`` (thesis eq. 4.11); k2 = 0 gives a constant."""
    return k1 * (1.0 + k2 * np.abs(speed))


def rolling_force(v_long, speed, F_z, k1, k2, eps=V_EPS_MPS):
    """Rolling resistance ``-f_r F_z sat(v_long)`` [N], against rolling."""
    return -rolling_coefficient(speed, k1, k2) * F_z * sat(v_long, eps)


def motor_force(current, omega, radius, K_T, N, D, T_f, eps_omega):
    """Drive force at the contact [N] from a current-driven DC motor (thesis eq. 4.13).

    ``(N / R) (K_T I - D N omega - T_f sat(N omega))``; the inertia term
    ``J N omega'`` is not here: with pure rolling it is an added mass
    ``(J N^2 + I_B) / R^2`` along the heading (docs/model.md, reflected inertia), which the engines
    put in their mass matrix (MuJoCo: armature on a spinning wheel).
    """
    return (N / radius) * (K_T * current - D * N * omega - T_f * sat(N * omega, eps_omega))


def voltage_to_current(voltage, omega, N, k_e, resistance):
    """Armature current of a voltage-driven motor, inductance neglected: ``(V - k_e N omega) / R_a``."""
    return (voltage - k_e * N * omega) / resistance
