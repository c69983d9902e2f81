"""The vehicle's mass matrix in the body-frame accelerations ``a = (u', v', p', r', zeta''...)``.

Both engines' step-size rates and the analytic engine's dynamics use it.
Body: total mass ``m`` on u and v, roll coupling ``-m_s h_s`` between v and
p, roll inertia ``I_x``, ``-I_xz`` between p and r, yaw inertia ``I_z``; each
caster's swivel inertia ``I_c`` couples r and its ``zeta''``. Each wheel's
spin (``I_B`` plus the reflected rotor ``J N^2``, over ``R^2``) is an added
mass ``k`` along its heading ``h`` at its spin point ``q``:
``sum k J^T J`` with ``J = (h_x, h_y, 0, h_y q_x - h_x q_y)``.
"""

from __future__ import annotations

import numpy as np


def base_mass_matrix(m, ms, hs, Ix, Ixz, Iz, I_c) -> np.ndarray:
    """The constant part of ``M`` (body, roll coupling, caster swivels), ``(k, k)`` with ``k = 4 + len(I_c)``."""
    nc = len(I_c)
    k = 4 + nc
    M = np.zeros((k, k))
    M[0, 0] = M[1, 1] = m
    M[1, 2] = M[2, 1] = -ms * hs
    M[2, 2] = Ix
    M[2, 3] = M[3, 2] = -Ixz
    M[3, 3] = Iz
    if nc:
        ci = np.arange(nc)
        M[3, 4 + ci] = M[4 + ci, 3] = I_c
        M[4 + ci, 4 + ci] = I_c
    return M


def mass_matrix(M0: np.ndarray, k_spin: np.ndarray, c, s, Jr) -> np.ndarray:
    """``M`` for headings ``(c, s)`` (``(B, n)``) and yaw levers ``Jr = s q_x - c q_y`` of the spin added mass, ``(B, k, k)``."""
    M = np.repeat(M0[None], c.shape[0], axis=0)
    k = k_spin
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
