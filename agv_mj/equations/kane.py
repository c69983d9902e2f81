"""Kane's generalised inertia forces of the vehicle's bodies, from their positions (the ``A`` and ``D`` of a derivation).

A mixin of :class:`agv_mj.equations.derive._Deriver`: for each body of the
mass layout the velocity is written from the body's position, differentiated
in time (unit angles that are states move; ideal steering angles are held,
the thesis's quasi-static reading), and ``F*_k = -sum m a . dV/dw_k - sum I
Omega' dOmega/dw_k``; ``A = -dF*/dw'`` (each body's share read off its
partial velocities, :meth:`KaneInertia.inertia`) and ``D = F*`` at ``w' = 0``.
The sprung mass's roll terms are the thesis's eq. 4.27 in ISO 8855.
"""

from __future__ import annotations

from math import gcd

import sympy as sp


def _inner_sum(e) -> bool:
    return not e.is_Atom and any(isinstance(a, sp.Add) or _inner_sum(a) for a in e.args)


def factor_terms(e):
    """``sympy.factor_terms(e)`` of an expanded expression, without its cost where it has nothing to do.

    factor_terms pulls out of a sum what all its terms share (a factor, the gcd of their coefficients, a sign common to all) and
    does the same inside every inner sum. A sum whose terms have integer coefficients of gcd 1, not all negative, no base (of
    any power) common to all terms and no sum inside, is its own result; most entries of ``A`` and ``D`` are
    such sums, and sympy's gcd over every term's factors was a third of a derivation. Anything else goes to sympy
    (tests/test_equations.py holds the two equal, structurally, on every entry of a derivation and on the cases that differ).
    """
    if not isinstance(e, sp.Add):
        return sp.factor_terms(e)
    common, all_negative, g = None, True, 0
    for t in e.args:
        c, rest = t.as_coeff_Mul()
        if not c.is_Integer or _inner_sum(rest):
            return sp.factor_terms(e)
        all_negative = all_negative and c < 0
        g = gcd(g, int(c))
        bases = {f.as_base_exp()[0] for f in sp.Mul.make_args(rest)}
        common = bases if common is None else common & bases
    if common or all_negative or g != 1:
        return sp.factor_terms(e)
    return e


class KaneInertia:
    # -------------------------------------------------------------- inertia

    def _ddt(self, e):
        """Time derivative of an expression of the speeds and unit angles (ideal steering angles held: quasi-static)."""
        out = sum((sp.diff(e, w) * wd for w, wd in zip(self.speeds, self.accels)), sp.Integer(0))
        out += sum((sp.diff(e, ang) * r for ang, r in zip(self.sw_angles, self.sw_rates)), sp.Integer(0))
        return out

    def inertia(self) -> tuple[sp.Matrix, sp.Matrix]:
        """Kane's generalised inertia forces ``F* = -(A w' - D)`` of the vehicle's bodies, from their positions.

        Each body's acceleration is linear in ``w'``: its ``w'_c`` part is ``dV/dw_c w'_c`` (:meth:`_ddt`). So each body's
        share of ``A = -dF*/dw'`` is read off its partial velocities, ``A_kc += m dV/dw_k . dV/dw_c`` (a rotor: ``I dOmega/dw_k
        dOmega/dw_c``), and of ``D = F*(w' = 0)`` from its acceleration at ``w' = 0``: the same polynomials as differentiating
        the assembled sum (identical expressions once expanded), without differentiating the whole sum k^2 times."""
        a, S = self.arr, self.S
        ws, k = self.speeds, len(self.speeds)
        subs_v = {self.v: self.vv, self.p: self.pp}
        zero = {x: 0 for x in self.accels}
        A_terms = [[[] for _ in range(k)] for _ in range(k)]
        D_terms = [[] for _ in range(k)]

        def share(mass, partials, rest):
            # One body's share: partials[j] = (dV_x/dw_j, dV_y/dw_j) (a rotor: (dOmega/dw_j,)), rest = its acceleration at w' = 0.
            for kk in range(k):
                D_terms[kk].append(-mass * sum((r * e for r, e in zip(rest, partials[kk])), sp.Integer(0)))
                for c in range(kk, k):  # A is symmetric: its upper triangle, mirrored below
                    A_terms[kk][c].append(mass * sum((e * f for e, f in zip(partials[kk], partials[c])), sp.Integer(0)))

        def point(mass, px, py):
            # A point fixed to the body or moved by the unit angles: velocity in body axes, then acceleration.
            Vx = (self.u - self.g * py + self._ddt_pos(px)).xreplace(subs_v)
            Vy = (self.vv + self.g * px + self._ddt_pos(py)).xreplace(subs_v)
            ax = self._ddt(Vx) - self.g * Vy
            ay = self._ddt(Vy) + self.g * Vx
            share(mass, [(sp.diff(Vx, w), sp.diff(Vy, w)) for w in ws], (ax.xreplace(zero), ay.xreplace(zero)))

        def rotor(inertia, Omega):
            share(inertia, [(sp.diff(Omega, w),) for w in ws], (self._ddt(Omega).xreplace(zero),))

        # The rigid part: mass m_R with first moment S_R about the origin and yaw inertia I_R about it.
        mR = self.par("m_R", "m_{R}", a.m_R, positive=True)
        Sx = self.par("S_Rx", "S_{R_x}", a.S_R[0])
        Sy = self.par("S_Ry", "S_{R_y}", a.S_R[1])
        IR = self.par("I_R", "I_{R}", a.I_R)
        point(mR, Sx / mR, Sy / mR)
        rotor(IR - (Sx**2 + Sy**2) / mR, self.g)
        for i, u in enumerate(self.spec.units):
            if u.kind != "driving":
                if a.m_w[i]:
                    mw = self.upar("m_w", "m_{w_{{i}}}", i, a.m_w[i])
                    point(mw, *self._mass_pos(i))
                Iz = self.upar("I_z", "I_{z_{{i}}}", i, a.izz_u[i])
                rotor(Iz, self.g + self.rate[i])
            if a.k_spin[i]:
                R = self.S.by_name(f"R_{i + 1}")
                IB = self.upar("I_B", "I_{B_{{i}}}", i, a.I_B[i])
                rotor_inertia = self.upar("J", "J_{{i}}", i, a.J[i]) * self.S.by_name(f"N_{i + 1}") ** 2 if a.is_driven[i] else 0
                omega = self._explicit_vl(i).xreplace(subs_v) / R
                if self.axle_z[i] == 0:
                    rotor(IB + rotor_inertia, omega)
                else:  # a cambered axle turns with the yaw: the wheel spins at omega + a_z r about it (the rotor at omega)
                    rotor(IB, omega + self.axle_z[i] * self.g)
                    rotor(rotor_inertia, omega)
        # The roll terms, written in F* directly (explicit in w').
        Fstar = [sp.Integer(0)] * k
        if self.spec.dof == 4:  # the sprung mass on its roll axis (its translation at phi = 0 is the rigid part's)
            ms, hs = S.by_name("m_s"), S.by_name("h_s")
            Ix = self.par("I_x", "I_{x}", a.Ix)
            Ixz = self.par("I_xz", "I_{xz}", a.Ixz)
            ud, vd, pd, gd = self.accels[:4]
            r, p = self.g, self.p
            if a.ms > 0:  # rolled by phi exactly: its centre h_s sin(phi) aside, its inertia turned (docs/model.md)
                K = self.par("K_phi", r"K_{\varphi}", a.K_roll)
                s, c = sp.sin(self.phi), sp.cos(self.phi)
                Fstar[0] += -ms * hs * (s * gd + 2 * c * r * p)
                Fstar[1] += -ms * hs * (-c * pd + s * p**2 + s * r**2)
                Fstar[2] += ms * hs * c * (vd + r * self.u) - Ix * pd + Ixz * c * gd + K * r**2 * s * c
                Fstar[3] += -ms * hs * s * (ud - r * self.v) - K * s**2 * gd - 2 * K * s * c * r * p + Ixz * c * pd - Ixz * s * p**2
            else:  # thesis eq. 4.27 in ISO 8855 (no sprung mass: only the roll inertia)
                Fstar[2] += -(Ix * pd - Ixz * gd)
                Fstar[3] += Ixz * pd
        # (the roll terms' A is symmetric too: each coupling appears in both rows, e.g. m_s h_s sin(phi) in (u', r') and (r', u'))
        upper = {
            (r, c): factor_terms(sp.expand(sp.Add(*A_terms[r][c]) - sp.diff(Fstar[r], self.accels[c])))
            for r in range(k)
            for c in range(r, k)
        }
        A = sp.Matrix(k, k, lambda r, c: upper[(min(r, c), max(r, c))])
        D = sp.Matrix([factor_terms(sp.expand(sp.Add(*D_terms[r]) + Fstar[r].xreplace(zero))) for r in range(k)])
        return A, D

    def _pos(self, i):
        """A unit's contact point as an explicit function of its angle (for Kane's partial velocities)."""
        xa, ya = self.S.by_name(f"x_a_{i + 1}"), self.S.by_name(f"y_a_{i + 1}")
        return xa + self._explicit(self.ox[i]), ya + self._explicit(self.oy[i])

    def _mass_pos(self, i):
        """A unit's wheel centre (its mass): the contact point but on an exactly read Type B column."""
        if self.mass_offset[i] is None:
            return self._pos(i)
        xa, ya = self.S.by_name(f"x_a_{i + 1}"), self.S.by_name(f"y_a_{i + 1}")
        mox, moy = self.mass_offset[i]
        return xa + self._explicit(mox), ya + self._explicit(moy)

    def _explicit(self, e):
        """``e`` with the step-1 intermediates (effective angles and offsets) written out."""
        return e.xreplace(self._defs).xreplace(self._defs)

    def _ddt_pos(self, e):
        """The rate of a position that moves only with the unit angles that are states."""
        return sum((sp.diff(e, ang) * r for ang, r in zip(self.sw_angles, self.sw_rates)), sp.Integer(0))

    def _explicit_vl(self, i):
        px, py = self._pos(i)
        c, s = sp.cos(self._explicit(self.head[i])), sp.sin(self._explicit(self.head[i]))
        vx = self.u - self.g * py + self._ddt_pos(px)
        vy = self.v + self.g * px + self._ddt_pos(py)
        return c * vx + s * vy

    # ----------------------------------------------------------- equations
