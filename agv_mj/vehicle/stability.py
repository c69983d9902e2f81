"""The stiffest rate of the regularised wheel laws near rest, and the step-size check of both engines.

Near rest the regularised laws are dampers: lateral ``C_alpha / eps``
(Coulomb casters ``k_cn F_z / eps``), rolling ``k1 F_z / eps``, motor
friction ``(N / R)^2 T_f / omega_eps``, each times the slope of the chosen
regularisation at rest (:func:`agv_mj.vehicle.wheel_law.rest_slopes`), and
the steering servos' damping. With their velocity rows ``J`` in the
free accelerations, the rate is the largest eigenvalue of
``M^-1 sum c J^T J``; an explicit step needs ``dt * rate`` below ~2.8 (RK4)
or 2 (semi-implicit Euler). A wheel with longitudinal slip adds its spin to the
speeds (inertia ``J_spin``): its slip ratio's damper ``C_kappa / eps`` (times the
slope) on the slip velocity ``R omega - v_long``, and its motor's friction and
brake (``brake_peak_Nm``, the schedule's largest) on the spin.
"""

from __future__ import annotations

import numpy as np

from agv_mj.formats.options import ModelOptions
from agv_mj.vehicle import wheel_law
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.mass import mass_matrix, partials

RK4_LIMIT = 2.5  # dt * rate allowed for RK4 (its real-axis limit is 2.79)
EULER_LIMIT = 1.5  # dt * rate allowed for MuJoCo's semi-implicit Euler (limit 2)


def stiffest_rate(arr: VehicleArrays, options: ModelOptions | None = None, brake_peak_Nm=None) -> float:
    """Largest decay rate [1/s] of the linearised damping at standstill (zero steering, casters at their initial angles)."""
    options = options or arr.options
    n = arr.n
    psi = arr.headings(np.zeros((1, n)), arr.psi0[arr.sw_idx][None])
    c, s = np.cos(psi), np.sin(psi)
    ox, oy, px, py = arr.contact_points(c, s)
    E = partials(arr, px, py, ox, oy)[0]  # (n, 2, k)
    lat = -s[0, :, None] * E[:, 0, :] + c[0, :, None] * E[:, 1, :]  # d v_lat / d w
    lon = c[0, :, None] * E[:, 0, :] + s[0, :, None] * E[:, 1, :]  # d v_long / d w
    eps = options.v_eps_mps
    k_lat, k_sat = wheel_law.rest_slopes(options.regularisation)
    Fz = arr.F_static
    c_lat = (k_lat * arr.C_alpha + k_sat * arr.k_cn * Fz) / eps
    brake = np.zeros(arr.n) if brake_peak_Nm is None else np.abs(np.asarray(brake_peak_Nm, dtype=float))
    # A rolling wheel's motor friction and brake act at the contact; a spin state's on the spin (below).
    friction = np.where(arr.has_spin, 0.0, ((arr.N / arr.R) ** 2 * arr.T_f + brake / arr.R**2) / options.omega_eps_radps)
    c_lon = k_sat * (arr.k1 * Fz / eps + friction)
    C = np.einsum("n,ni,nj->ij", c_lat, lat, lat) + np.einsum("n,ni,nj->ij", c_lon, lon, lon)
    for j, i in enumerate(arr.sw_idx):
        C[4 + j, 4 + j] += arr.kv[i]  # steering servo damping
    M = mass_matrix(arr, c, s, E[None])[0]
    fr = arr.free
    M, C = M[arr.free_block], C[arr.free_block]
    if arr.nspin:  # the speeds (free w, the spins)
        nf, m = len(fr), arr.nspin
        Ms, Cs = np.zeros((nf + m, nf + m)), np.zeros((nf + m, nf + m))
        Ms[:nf, :nf], Cs[:nf, :nf] = M, C
        for j, i in enumerate(arr.spin_idx):
            Ms[nf + j, nf + j] = arr.J_spin[i]
            g = np.zeros(nf + m)  # the slip velocity R omega - v_long per speed
            g[:nf], g[nf + j] = -lon[i, fr], arr.R[i]
            Cs += (k_lat * arr.C_kappa[i] / eps) * np.outer(g, g)
            Cs[nf + j, nf + j] += k_sat * (arr.N[i] ** 2 * arr.T_f[i] + brake[i]) / options.omega_eps_radps + arr.D[i] * arr.N[i] ** 2
            if arr.abs_slip[i] > 0:  # an anti-lock brake's release with the slip: T_b R / (abs_slip |v_long|), |v_long| >= eps
                Cs[nf + j, nf + j] += brake[i] * arr.R[i] / (arr.abs_slip[i] * eps)
        M, C = Ms, Cs
    ev = np.linalg.eigvals(np.linalg.solve(M, C))
    return float(np.max(ev.real))


def check_step(dt_s: float, rate: float, limit: float, what: str) -> str | None:
    """The problem with ``dt_s * rate`` above ``limit`` (a message that gives the fix), or None."""
    if dt_s * rate > limit:
        return (
            f"{what} = {dt_s:g} s is too long for this vehicle's low-speed damping (rate {rate:.0f} 1/s; "
            f"stable below {limit / rate:.3g} s): use a shorter step or a larger v_eps_mps"
        )
    return None


BASE_STEP_S = 5e-4  # the default step, halved until stable (it divides the default output interval)


def auto_step(rate: float, limit: float, base: float = BASE_STEP_S) -> float:
    """The longest of ``base``, ``base / 2``, ... with ``dt * rate <= limit``."""
    dt = base
    while dt * rate > limit and dt > 1e-9:
        dt /= 2
    return dt
