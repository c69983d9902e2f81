"""Expressions of a derivation (ISO 8855) written in the thesis's frame (x forward, y right, z down).

The two frames differ by a rotation of 180 degrees about x (``docs/model.md``,
frame): every quantity that is odd under it changes sign: lateral
coordinates and velocities, yaw rates and accelerations, steering, caster and
slip angles, lateral forces and yaw moments, the first moment ``S_Ry`` and
the product of inertia ``I_xz``. Even quantities (x, u, roll, longitudinal
forces, masses, inertias about z) keep theirs.
"""

from __future__ import annotations

import re

import sympy as sp

from agv_mj.equations.derive import Derivation

# Plain names (without the unit index) of the quantities that change sign.
ODD = {
    "v", "gamma", "v_dot", "gamma_dot", "y_a", "y_b", "v_y", "v_n", "beta", "alpha", "delta", "delta_e", "delta_dot",
    "deltadot", "delta_c", "zeta", "zeta_dot", "zetadot", "theta", "Y_Q", "theta__rate", "Y_Q__rate",
    "F_l", "F_c", "Y", "Sum_Y", "Sum_N", "M", "tau", "S_Ry", "I_xz", "P_y",
}  # fmt: skip


def _base(name: str) -> str:
    return re.sub(r"_\d+$", "", name)


def odd(s: sp.Symbol) -> bool:
    """Whether the quantity ``s`` changes sign between the frames."""
    return _base(s.name) in ODD


def to_thesis(d: Derivation, expr, *, quantity_is_odd: bool = False):
    """``expr`` (an ISO quantity of ``d``'s symbols) as the same quantity in the thesis frame, in the same-named symbols.

    ``quantity_is_odd``: the quantity itself changes sign (a lateral force, a yaw moment, the v or r equation).
    """
    flip = {s: -s for s in sp.sympify(expr).free_symbols if isinstance(s, sp.Symbol) and odd(s)}
    out = sp.sympify(expr).xreplace(flip)
    return -out if quantity_is_odd else out
