"""The thesis's wheel-ground force law on plain arrays (the numpy reference both engines follow).

Every function takes arrays of one broadcastable shape ``(..., n)`` (batch and
wheels) and returns arrays of that shape. Conventions: ``v_long`` is the
contact-point velocity along the wheel heading, ``v_lat`` across it (ISO 8855:
positive to the wheel's left); forces are along the same axes, on the vehicle.

Low-speed regularisation (``docs/model.md``, low-speed regularisation): the
thesis's slip angle is 0/0 at rest and its Coulomb laws jump. With ``eps``
(``v_eps_mps``) and ``law``:

* ``compact`` (default): the thesis's law exactly wherever the speed is at
  least ``eps``; below it, C1 polynomial blends: ``|x|`` becomes
  ``(x^2 + eps^2) / (2 eps)`` (so the slip angle
  ``atan(v_lat / |v_long|)`` is well-posed at rest) and ``sign(x)`` becomes
  ``(x / eps) (3 - (x / eps)^2) / 2``. No bias at working speeds; near rest a
  lateral damper ``2 C_alpha / eps``;
* ``smooth``: ``sqrt(x^2 + eps^2)`` and ``x / sqrt(x^2 + eps^2)`` everywhere:
  a relative bias of about ``(eps / v)^2 / 2`` at speed v (8 % at 0.12 m/s with
  eps = 0.05 m/s), a lateral damper ``C_alpha / eps`` near rest.
"""

from __future__ import annotations

import numpy as np

LAWS = ("compact", "smooth")


def sat(x, eps, law: str = "compact"):
    """Regularised ``sign(x)``: 0 at 0, exactly +-1 for ``|x| >= eps`` (compact) or -> +-1 for ``|x| >> eps`` (smooth)."""
    if law == "smooth":
        return x / np.sqrt(x * x + eps * eps)
    z = x / eps
    return np.where(np.abs(z) >= 1.0, np.sign(z), 0.5 * z * (3.0 - z * z))


def soft_abs(x, eps, law: str = "compact"):
    """Regularised ``|x|``: at least ``eps / 2`` (compact; exactly ``|x|`` for ``|x| >= eps``) or ``sqrt(x^2 + eps^2)`` (smooth)."""
    if law == "smooth":
        return np.sqrt(x * x + eps * eps)
    ax = np.abs(x)
    return np.where(ax >= eps, ax, (x * x + eps * eps) / (2.0 * eps))


def rest_slopes(law: str) -> tuple[float, float]:
    """``(lateral, sign)`` slopes at rest in units of ``1 / eps``: the slip angle's ``d alpha / d v_lat`` and ``d sat / dx``."""
    return (2.0, 1.5) if law == "compact" else (1.0, 1.0)


def slip_angle(v_long, v_lat, eps, law: str = "compact"):
    """Slip angle [rad]: ``atan(v_lat / |v_long|)`` with ``|.|`` regularised (see module docstring)."""
    return np.arctan(v_lat / soft_abs(v_long, eps, law))


def lateral_force(alpha, cornering_stiffness, F_z=None, mu=None, mf_C=None, mf_E=None, F_z0=None):
    """Cornering force [N]: ``-C_alpha * alpha`` (thesis eq. 4.12) where ``mu`` is 0 (or not given), else the brush model's.

    Brush (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., sec. 3.2.2, parabolic pressure) in the slip angle, with
    ``x = C_alpha |alpha| / (3 mu F_z)``: ``-C_alpha alpha (1 - x + x^2 / 3)`` below full sliding (``x < 1``),
    ``-mu F_z sgn(alpha)`` beyond. Slope ``C_alpha`` at 0, and exactly the thesis's law as ``mu`` grows. Pacejka writes it in
    ``tan(alpha)``: below the slide (``alpha < 3 mu F_z / C_alpha``) the two differ by O(alpha^2) relative (0.2 % at 0.07 rad),
    in it not at all (docs/limits.md). A wheel without load carries no brush force.

    Magic Formula where ``mf_C > 0`` (Pacejka sec. 4.3.2, pure side slip): ``-mu F_z sin(C atan(B alpha - E (B alpha -
    atan(B alpha))))`` with ``B = C_alpha / (C mu F_z0)``, ``F_z0`` the static load (the slope is ``C_alpha F_z / F_z0``).
    """
    linear = -cornering_stiffness * alpha
    if mu is None or not np.any(mu):
        return linear
    sigma = alpha
    cap = mu * F_z
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(cap > 0, cornering_stiffness * np.abs(sigma) / (3.0 * cap), np.inf)
        brush = np.where(x < 1.0, -cornering_stiffness * sigma * (1.0 - x + x * x / 3.0), -np.copysign(np.where(cap > 0, cap, 0.0), sigma))
    out = np.where(mu > 0, brush, linear)
    if mf_C is None or not np.any(mf_C):
        return out
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (mf_C > 0) & (F_z0 > 0)  # a wheel without static load has no stiffness to scale: no force
        B = np.where(ok, cornering_stiffness / (np.where(ok, mf_C * mu * F_z0, 1.0)), 0.0)
        Ba = B * alpha
        mf = np.where(ok, -mu * np.maximum(F_z, 0.0) * np.sin(mf_C * np.arctan(Ba - mf_E * (Ba - np.arctan(Ba)))), 0.0)
    return np.where(mf_C > 0, mf, out)


def floor_mu(x, y, mu, patches):
    """The friction coefficient at world points ``(x, y)``: the first patch (rows ``[X_min, X_max, Y_min, Y_max, mu]``) that holds
    the point, ``X_min <= x < X_max`` and ``Y_min <= y < Y_max``, gives its mu to a friction-limited tyre (``mu > 0``); elsewhere,
    and for the linear tyre (``mu = 0``), ``mu`` itself."""
    out = np.array(np.broadcast_to(mu, np.broadcast_shapes(np.shape(x), np.shape(mu))), dtype=float)
    taken = np.zeros(out.shape, dtype=bool)
    for x0, x1, y0, y1, m in patches:
        inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1) & ~taken & (out > 0)
        out = np.where(inside, m, out)
        taken |= inside
    return out


def combined_brush(kappa, alpha, C_kappa, C_alpha, F_z, mu):
    """The brush tyre's ground force ``(F_x, F_y)`` [N] under combined slip (friction circle; docs/limits.md).

    Slips ``kappa`` (longitudinal, :func:`slip_ratio`) and ``alpha`` (the slip
    angle), normalised ``s_x = C_kappa kappa / (3 mu F_z)``, ``s_y = C_alpha alpha / (3 mu F_z)``, ``s = |(s_x, s_y)|``: the
    resultant is the pure-slip brush curve ``mu F_z (3 s - 3 s^2 + s^3)`` (``mu F_z`` from ``s = 1``: the whole contact slides)
    along ``(s_x, -s_y)``. Written ``G (s_x, -s_y)`` with ``G = mu F_z (3 - 3 s + s^2)`` below the slide and ``mu F_z / s``
    beyond, so nothing divides by ``s`` at zero slip. Pure side slip is :func:`lateral_force`'s brush law; slopes ``C_kappa``
    and ``-C_alpha`` at 0. A wheel without load carries no force.
    """
    cap = mu * np.maximum(F_z, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = np.where(cap > 0, C_kappa * kappa / (3.0 * cap), 0.0)
        sy = np.where(cap > 0, C_alpha * alpha / (3.0 * cap), 0.0)
        sn = np.sqrt(sx * sx + sy * sy)
        G = np.where(sn < 1.0, cap * (3.0 - 3.0 * sn + sn * sn), cap / np.where(sn < 1.0, 1.0, sn))
    return G * sx, -G * sy


def _weight(s, B, C, E):
    """A Magic Formula combined-slip weighting ``cos(C atan(B s - E (B s - atan(B s))))``, clipped at 0 (a weighting never turns
    a force against its pure-slip sign: Pacejka's cosine with ``C > 1`` would, at slips far past a fit)."""
    Bs = B * s
    return np.maximum(np.cos(C * np.arctan(Bs - E * (Bs - np.arctan(Bs)))), 0.0)


def magic_formula_combined(kappa, alpha, C_kappa, C_alpha, F_z, mu, mf_C, mf_E, F_z0, mf_x):
    """The Magic Formula tyre's ground force ``(F_x, F_y)`` [N] under combined slip (Pacejka, *Tire and Vehicle Dynamics*, 3rd
    ed., sec. 4.3.2, camber and shifts 0; docs/limits.md).

    Pure slip: ``F_y0`` is :func:`lateral_force`'s Magic Formula, ``F_x0 = mu F_z sin(C_x atan(B_x kappa - E_x (B_x kappa -
    atan(B_x kappa))))`` with ``B_x = C_kappa / (C_x mu F_z0)`` (slope ``C_kappa F_z / F_z0``, as the side force's). Combined:
    ``F_x = G_xa(alpha) F_x0``, ``F_y = G_yk(kappa) F_y0``, the weightings :func:`_weight` with ``B_xa = r_Bx1 cos(atan(r_Bx2
    kappa))``, ``B_yk = r_By1 cos(atan(r_By2 alpha))``. ``mf_x[..., :]`` = ``C_x, E_x, r_Bx1, r_Bx2, r_Cx1, r_Ex1, r_By1, r_By2,
    r_Cy1, r_Ey1`` (vehicle/arrays.py). A wheel without load, or without static load to scale, carries no force.
    """
    C_x, E_x, rBx1, rBx2, rCx1, rEx1, rBy1, rBy2, rCy1, rEy1 = (mf_x[..., k] for k in range(10))
    F_y0 = lateral_force(alpha, C_alpha, F_z, mu, mf_C, mf_E, F_z0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (F_z0 > 0) & (mu > 0) & (C_x > 0)
        Bk = C_kappa / np.where(ok, C_x * mu * F_z0, 1.0) * kappa
        F_x0 = np.where(ok, mu * np.maximum(F_z, 0.0) * np.sin(C_x * np.arctan(Bk - E_x * (Bk - np.arctan(Bk)))), 0.0)
    bk, ba = rBx2 * kappa, rBy2 * alpha  # cos(atan(b)) = 1 / sqrt(1 + b^2)
    G_xa = _weight(alpha, rBx1 / np.sqrt(1.0 + bk * bk), rCx1, rEx1)
    G_yk = _weight(kappa, rBy1 / np.sqrt(1.0 + ba * ba), rCy1, rEy1)
    return G_xa * F_x0, G_yk * F_y0


def combined_force(kappa, alpha, C_kappa, C_alpha, F_z, mu, mf_C=None, mf_E=None, F_z0=None, mf_x=None):
    """A slipping wheel's tyre force ``(F_x, F_y)`` [N]: :func:`magic_formula_combined` where ``mf_C > 0``, else
    :func:`combined_brush`."""
    F_x, F_y = combined_brush(kappa, alpha, C_kappa, C_alpha, F_z, mu)
    if mf_C is None or not np.any(mf_C > 0):
        return F_x, F_y
    mx, my = magic_formula_combined(kappa, alpha, C_kappa, C_alpha, F_z, mu, mf_C, mf_E, F_z0, mf_x)
    return np.where(mf_C > 0, mx, F_x), np.where(mf_C > 0, my, F_y)


def slip_ratio(omega, v_long, radius, eps, law: str = "compact"):
    """Longitudinal slip ``kappa = (R omega - v_long) / |v_long|`` (driving positive), ``|.|`` regularised as in the slip angle:
    exact from ``eps`` on (compact), 0 for a wheel that neither turns nor moves (no creep at rest: nothing pushes)."""
    return (radius * omega - v_long) / soft_abs(v_long, eps, law)


def contact_slip_ratio(v_slip, v_long, eps, law: str = "compact"):
    """:func:`slip_ratio` from the slip velocity of the contact's material point ``v_slip = v_long - R omega`` (MuJoCo's wheel law
    and its trace, where the wheel spins anyway): ``-v_slip / |v_long|``."""
    return -v_slip / soft_abs(v_long, eps, law)


def slipping_forces(kappa, v_lat, alpha, tyre, F_z, mu, k_cn, eps, law: str = "compact"):
    """``(F_long, F_lat)`` [N] of a slipping wheel at slip ``kappa``: its tyre's law under combined slip (:func:`combined_force`,
    ``tyre = (C_kappa, C_alpha, mf_C, mf_E, F_z0, mf_x)``), plus Coulomb side friction."""
    C_kappa, C_alpha, mf_C, mf_E, F_z0, mf_x = tyre
    F_x, F_y = combined_force(kappa, alpha, C_kappa, C_alpha, F_z, mu, mf_C, mf_E, F_z0, mf_x)
    return F_x, F_y + coulomb_side_force(v_lat, F_z, k_cn, eps, law)


def abs_release(kappa, v_long, abs_slip, eps, law: str = "compact"):
    """The share of the brake torque an ideal anti-lock brake applies: with the braking slip ``s = -kappa sat(v_long)`` (the wheel
    turning slower than the ground moves), 1 while ``s <= abs_slip``, linearly to 0 at twice it; 1 for a wheel that spins faster
    than the ground (the brake takes slip away) and where ``abs_slip`` is 0 (no anti-lock)."""
    s = -kappa * sat(v_long, eps, law)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.clip(2.0 - np.maximum(s, 0.0) / np.where(abs_slip > 0, abs_slip, 1.0), 0.0, 1.0)
    return np.where(abs_slip > 0, share, 1.0)


def brake_torque(brake, omega, eps_omega, law: str = "compact"):
    """The brake's torque on the wheel ``-|T_b| sat(omega)`` [N m] (Coulomb, regularised like the motor's friction)."""
    return -np.abs(brake) * sat(omega, eps_omega, law)


def coulomb_side_force(v_lat, F_z, k_cn, eps, law: str = "compact"):
    """Caster side friction ``-k_cn F_z sat(v_lat)`` [N]: opposes the side slip (docs/model.md, caster side force)."""
    return -k_cn * F_z * sat(v_lat, eps, law)


def rolling_coefficient(speed, k1, k2):
    """``f_r = k1 (1 + k2 |v|)`` (thesis eq. 4.11); k2 = 0 gives a constant."""
    return k1 * (1.0 + k2 * np.abs(speed))


def rolling_force(v_long, speed, F_z, k1, k2, eps, law: str = "compact"):
    """Rolling resistance ``-f_r F_z sat(v_long)`` [N], against rolling."""
    return -rolling_coefficient(speed, k1, k2) * F_z * sat(v_long, eps, law)


def motor_force(current, omega, radius, K_T, N, D, T_f, eps_omega, law: str = "compact"):
    """Drive force at the contact [N] from a current-driven DC motor (thesis eq. 4.13).

    ``(N / R) (K_T I - D N omega - T_f sat(N omega))``; the inertia term
    ``J N omega'`` is not here: with pure rolling it is an added mass
    ``(J N^2 + I_B) / R^2`` along the heading (docs/model.md, reflected inertia),
    which the engines put in their mass matrix (MuJoCo: armature on a spinning wheel).
    """
    return (N / radius) * (K_T * current - D * N * omega - T_f * sat(N * omega, eps_omega, law))


def voltage_to_current(voltage, omega, N, k_e, resistance):
    """Armature current of a voltage-driven motor, inductance neglected: ``(V - k_e N omega) / R_a``."""
    return (voltage - k_e * N * omega) / resistance


def servo_torque(target, angle, rate, kp, kv, limit):
    """Steering servo ``clip(kp (target - angle) - kv rate, -limit, limit)`` [N m] (both engines: MuJoCo's position actuator)."""
    return np.minimum(np.maximum(kp * (target - angle) - kv * rate, -limit), limit)  # (np.clip's arithmetic, without its wrapper)
