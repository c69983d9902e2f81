"""Where the vehicle's masses are, and its mass matrix in the generalised speeds.

Generalised speeds ``w = (u, v, p, r, psi'_1 .. psi'_k)``: body velocities
and the rates of the units whose angle is a state (free casters, servo-steered
units). :func:`mass_layout` places the masses as bodies (both engines build
from it); :func:`mass_matrix` is Kane's ``sum_i m_i E_i^T E_i`` over those
bodies plus the spin added masses (``docs/model.md``, unit masses and
reflected inertia).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def partials(arr, px, py, ox, oy) -> np.ndarray:
    """``E``: velocity of each wheel centre (body axes) per generalised speed, ``(B, n, 2, k)``.

    ``V_B = E w`` with ``w = (u, v, p, r, psi'_1..)``: ``(1, 0)`` for u,
    ``(0, 1)`` for v, ``J B`` for r and ``J (B - A)`` for the unit's own swivel
    or steering rate (``J (x, y) = (-y, x)``).
    """
    Bn = px.shape[0]
    E = np.zeros((Bn, arr.n, 2, arr.k))
    E[:, :, 0, 0] = 1.0
    E[:, :, 1, 1] = 1.0
    E[:, :, 0, 3] = -py
    E[:, :, 1, 3] = px
    if arr.nsw:
        j, col = arr.sw_idx, 4 + np.arange(arr.nsw)
        E[:, j, 0, col] = -oy[:, j]
        E[:, j, 1, col] = ox[:, j]
    return E


def mass_matrix(arr, c, s, E, Em=None, g=None) -> np.ndarray:
    """``M`` of ``M a = f`` for headings ``(c, s)`` (``(B, n)``), ``(B, k, k)``.

    The constant part (the rigid body with its mass centre offset, the roll
    coupling, every unit's inertia about its steering axis) plus the wheels'
    masses at their centres, ``sum m Em^T Em``, and the spin added masses along
    the headings at the contact points, ``sum k g g^T`` with ``g = h . E``
    (``Em``, the wheel centres' partials, is ``E`` unless a Type B column is read exactly; ``g``, if the caller has it).
    """
    Em = E if Em is None else Em
    if g is None:
        g = c[..., None] * E[:, :, 0, :] + s[..., None] * E[:, :, 1, :]
    M = arr.M0 + np.einsum("n,bnik,bnil->bkl", arr.m_w, Em, Em) + np.einsum("n,bnk,bnl->bkl", arr.k_spin, g, g)
    if arr.any_exact_b:  # a cambered wheel's axle turns with the yaw: I_B (omega + a_z r)^2 / 2 (the rotor's J N^2 does not)
        az = arr.axle_z(c, s)
        cc = arr.I_B * az / arr.R
        Mr = np.einsum("bn,bnk->bk", cc, g)
        M = M.copy()
        M[:, 3, :] += Mr
        M[:, :, 3] += Mr
        M[:, 3, 3] += np.einsum("n,bn->b", arr.I_B, az * az)
    return M


def add_roll_mass(arr, phi, M) -> np.ndarray:
    """``M`` (``(B, k, k)``) with the rolled sprung body's terms beyond the constant ones at ``phi = 0`` (docs/model.md):
    its centre ``h_s sin(phi)`` aside couples u and r and adds ``K sin^2(phi)`` of yaw inertia, and the v-p and p-r
    couplings scale with ``cos(phi)``. ``M`` is returned unchanged without a sprung mass."""
    if not arr.ms > 0:
        return M
    sp, cp = np.sin(phi), np.cos(phi)
    M = M.copy()
    M[:, 0, 3] += arr.ms * arr.hs * sp
    M[:, 3, 0] += arr.ms * arr.hs * sp
    M[:, 3, 3] += arr.K_roll * sp * sp
    M[:, 1, 2] += arr.ms * arr.hs * (1.0 - cp)
    M[:, 2, 1] += arr.ms * arr.hs * (1.0 - cp)
    M[:, 2, 3] += arr.Ixz * (1.0 - cp)
    M[:, 3, 2] += arr.Ixz * (1.0 - cp)
    return M


# ------------------------------------------------------------------ layout

MIN_MASS_KG = 1e-3  # a fork's mass (its swivel needs a body); MuJoCo also needs > 0 where the layout says 0
FORK_INERTIA_KGM2 = 1e-6


@dataclass(frozen=True)
class UnitBodies:
    """Where one unit's mass sits (body frame, at zero steering or swivel angle)."""

    wheel_mass_kg: float
    wheel_inertia_kgm2: tuple[float, float, float]  # about the wheel centre: (across, spin axle, vertical)
    wheel_centre_m: tuple[float, float, float]  # B
    fork_mass_kg: float  # at joint A (0 for a driving unit: no fork)
    fork_inertia_kgm2: float  # about the steering axis
    joint_a_m: tuple[float, float, float]


@dataclass(frozen=True)
class MassLayout:
    """The vehicle's masses as bodies: both engines build from this one layout (``docs/model.md``, unit masses).

    ``distributed``: each unit's mass at its wheel centre (a caster's mass
    swings with its swivel), a fork of :data:`MIN_MASS_KG` at joint A, and the
    main body ("chassis") where it puts the whole vehicle's centre at
    ``(0, 0, h_g)`` and the yaw inertia at ``I_z``. ``lumped`` (the thesis's
    reading): every mass in the chassis at the mass centre; a unit keeps only
    its inertia about its steering axis, rotating with it.
    """

    mode: str
    units: tuple[UnitBodies, ...]
    chassis_mass_kg: float
    chassis_com_m: tuple[float, float, float]
    chassis_inertia_kgm2: tuple[float, float, float]
    sprung_mass_kg: float
    sprung_yaw_inertia_kgm2: float

    def sprung_inertia_kgm2(self, roll_inertia_kgm2: float, h_s: float) -> tuple[float, float, float]:
        """The sprung body's principal inertias about its own centre ``(I_xx, I_yy, I_zz)``: roll from the roll inertia about
        the axis, yaw from the layout; pitch is not in a vehicle file and is taken as ``I_xx + I_zz`` (the largest a body
        allows). Both engines use it: MuJoCo's sprung body, and the roll equation's ``(m_s h_s^2 + I_yy - I_zz) r^2`` term."""
        ixx = roll_inertia_kgm2 - self.sprung_mass_kg * h_s**2
        izz = self.sprung_yaw_inertia_kgm2
        return ixx, ixx + izz, izz

    def unit_yaw_inertia(self, i: int) -> float:
        """A unit's inertia about its steering axis, the parts that turn with it (fork and wheel about their own centres)."""
        b = self.units[i]
        return b.fork_inertia_kgm2 + b.wheel_inertia_kgm2[2]


def _wheel_inertia(u, mass: float) -> tuple[float, float, float]:
    """About the wheel centre: spin I_B about the axle; about the vertical what the
    steering/swivel inertia leaves after the parallel axis, raised to I_B / 2 where
    needed for a physical (triangle-inequality) inertia; across like vertical."""
    ib = u.spin_inertia_kgm2
    izz = ib / 2
    if u.steer_inertia_kgm2 is not None:
        izz = max(u.steer_inertia_kgm2 - mass * u.offset_m**2, ib / 2)
    return (izz, ib, izz)


def wheel_offset_3d(u) -> tuple[np.ndarray, np.ndarray]:
    """(B - A) at zero steering, and the steering axis (unit, pointing up), in the body frame."""
    if u.kind == "caster":
        return np.array([-u.caster.trail_m, 0.0, -u.caster.column_length_m]), np.array([0.0, 0.0, 1.0])
    st = u.steering
    if st.type == "A":
        side = math.copysign(1.0, u.position_m[1])
        return np.array([0.0, side * st.offset_m, -st.column_length_m]), np.array([0.0, 0.0, 1.0])
    lam, L, d = st.inclination_rad, st.column_length_m, st.offset_m
    col = L * np.array([math.sin(lam), 0.0, -math.cos(lam)]) + d * np.array([math.cos(lam), 0.0, math.sin(lam)])
    return col, np.array([-math.sin(lam), 0.0, math.cos(lam)])


class LayoutError(ValueError):
    """The masses cannot be laid out: ``(field path, value, message)``."""


def mass_layout(spec, mode: str = "distributed") -> MassLayout:
    """The bodies of ``spec`` (see :class:`MassLayout`); raises :class:`LayoutError` naming the field when the masses cannot fit."""
    b = spec.body
    roll = spec.dof == 4 and b.sprung_mass_kg > 0
    ms = b.sprung_mass_kg if roll else 0.0
    z_s = b.roll_axis_height_m + b.sprung_cg_above_roll_axis_m
    units = []
    for u in spec.units:
        A = np.array([*u.position_m, u.joint_a_height_m])
        Bc = A + wheel_offset_3d(u)[0] if u.kind != "driving" else np.array([*u.position_m, u.radius_m])
        if mode == "lumped":
            wm, fm = 0.0, 0.0
            # Across equal to vertical: a wheel whose inertia is not symmetric about its
            # axle changes its yaw inertia as it spins (MuJoCo would show it, the planar model cannot).
            izz = max(u.steer_inertia_kgm2 if u.steer_inertia_kgm2 is not None else 0.0, u.spin_inertia_kgm2 / 2)
            inertia = (izz, u.spin_inertia_kgm2, izz)
            fi = 0.0
        else:
            fm = 0.0 if u.kind == "driving" else MIN_MASS_KG
            wm = max(u.mass_kg - fm, MIN_MASS_KG)
            inertia = _wheel_inertia(u, wm)
            fi = 0.0 if u.kind == "driving" else FORK_INERTIA_KGM2
        units.append(UnitBodies(wm, inertia, tuple(map(float, Bc)), fm, fi, tuple(map(float, A))))
    m_units = sum(x.wheel_mass_kg + x.fork_mass_kg for x in units)
    m_ch = b.mass_kg - m_units - ms
    # The chassis's own centre puts the whole vehicle's centre at (0, 0, h_g).
    first = sum(x.wheel_mass_kg * np.array(x.wheel_centre_m) + x.fork_mass_kg * np.array(x.joint_a_m) for x in units) + ms * np.array(
        [0.0, 0.0, z_s]
    )
    r_ch = (np.array([0.0, 0.0, b.mass_kg * b.cg_height_m]) - first) / m_ch
    if r_ch[2] < 0:
        raise LayoutError(
            "body.cg_height_m",
            b.cg_height_m,
            f"the main body's own centre would lie {r_ch[2]:.3f} m below the ground once the units and the sprung "
            f"mass are placed; raise cg_height_m",
        )
    # Yaw inertia left for the chassis once the units (and the sprung mass) are accounted.
    unit_izz = sum(
        x.wheel_mass_kg * (x.wheel_centre_m[0] ** 2 + x.wheel_centre_m[1] ** 2)
        + x.wheel_inertia_kgm2[2]
        + x.fork_mass_kg * (x.joint_a_m[0] ** 2 + x.joint_a_m[1] ** 2)
        + x.fork_inertia_kgm2
        for x in units
    )
    izz_s = 0.5 * b.roll_inertia_kgm2 if roll else 0.0
    izz_ch = b.yaw_inertia_kgm2 - unit_izz - izz_s - m_ch * (r_ch[0] ** 2 + r_ch[1] ** 2)
    if izz_ch <= 0:
        raise LayoutError(
            "body.yaw_inertia_kgm2",
            b.yaw_inertia_kgm2,
            f"the wheel units alone have {unit_izz:.4g} kg m^2 about the mass centre; the whole vehicle's yaw inertia must exceed it",
        )
    # Roll and pitch inertias of the main body are not in the spec (3 DOF): the
    # spec's I_x if given, else 0.6 I_z; pitch then satisfies the triangle
    # inequality with margin (MJCF output rounds to 6 digits).
    ixx_ch = b.roll_inertia_kgm2 if (b.roll_inertia_kgm2 > 0 and not roll) else 0.6 * izz_ch
    iyy_ch = max(0.6 * izz_ch, 1.05 * abs(izz_ch - ixx_ch), 0.05 * (ixx_ch + izz_ch))
    return MassLayout(mode, tuple(units), float(m_ch), tuple(map(float, r_ch)), (float(ixx_ch), float(iyy_ch), float(izz_ch)), ms, izz_s)
