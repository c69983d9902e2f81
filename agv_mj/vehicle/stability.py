"""The stiffest rate of the regularised wheel laws near rest, and the step-size check of both engines.

Near rest the regularised laws are dampers: lateral ``C_alpha / eps``
(Coulomb casters ``k_cn F_z / eps``), rolling ``k1 F_z / eps``, motor
friction ``(N / R)^2 T_f / omega_eps``. With their velocity rows ``J`` in the
free accelerations, the rate is the largest eigenvalue of
``M^-1 sum c J^T J``; an explicit step needs ``dt * rate`` below ~2.8 (RK4)
or 2 (semi-implicit Euler).
"""

from __future__ import annotations

import numpy as np

from agv_mj.formats.options import ModelOptions
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.mass import mass_matrix

RK4_LIMIT = 2.5  # dt * rate allowed for RK4 (its real-axis limit is 2.79)
EULER_LIMIT = 1.5  # dt * rate allowed for MuJoCo's semi-implicit Euler (limit 2)


def stiffest_rate(arr: VehicleArrays, options: ModelOptions = ModelOptions()) -> float:
    """Largest decay rate [1/s] of the linearised damping at standstill (zero steering, casters at their initial angles)."""
    n, nc = arr.n, arr.nc
    psi = arr.headings(np.zeros((1, n)), arr.zeta0[None] if nc else np.zeros((1, 0)))
    c, s = np.cos(psi)[0], np.sin(psi)[0]
    _, _, px, py = arr.contact_points(c, s)
    eps = options.v_eps_mps
    k = 4 + nc
    lat = np.zeros((n, k))
    lon = np.zeros((n, k))
    lat[:, 0], lat[:, 1], lat[:, 3] = -s, c, s * py + c * px
    lon[:, 0], lon[:, 1], lon[:, 3] = c, s, s * px - c * py
    if nc:
        lat[arr.caster_idx, 4 + np.arange(nc)] = -arr.d[arr.caster_idx]
    Fz = arr.F_static
    c_lat = arr.C_alpha / eps + arr.k_cn * Fz / eps
    c_lon = arr.k1 * Fz / eps + (arr.N / arr.R) ** 2 * arr.T_f / options.omega_eps_radps
    C = np.einsum("n,ni,nj->ij", c_lat, lat, lat) + np.einsum("n,ni,nj->ij", c_lon, lon, lon)
    qx, qy = arr.spin_points(px, py)
    M = mass_matrix(arr.M0, arr.k_spin, c[None], s[None], (s * qx - c * qy)[None])[0]
    fr = arr.free
    ev = np.linalg.eigvals(np.linalg.solve(M[np.ix_(fr, fr)], C[np.ix_(fr, fr)]))
    return float(np.max(ev.real))


def check_step(dt_s: float, rate: float, limit: float, what: str) -> str | None:
    """The problem with ``dt_s * rate`` above ``limit`` (a message that gives the fix), or None."""
    if dt_s * rate > limit:
        return (
            f"{what} = {dt_s:g} s is too long for this vehicle's low-speed damping (rate {rate:.0f} 1/s; "
            f"stable below {limit / rate:.3g} s): use a shorter step or a larger v_eps_mps"
        )
    return None
