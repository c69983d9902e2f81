"""A vehicle's equations of motion, derived symbolically in the steps of the thesis's chapter 4.

:func:`derive` turns a prepared vehicle into a :class:`Derivation`: the
thesis's Steps 1-7 (joint locations, constrained velocities and direction
angles, slip angles and friction factors, contact forces, per-unit force
components ``X_i, Y_i``, the totals ``Sum X, Sum Y, Sum L, Sum N``, and the
equations of motion ``A a_Q = B + D``), each equation labelled with the
thesis's equation number. Frame: ISO 8855 (x forward, y left, z up), the
project's one frame; :mod:`agv_mj.equations.thesis_frame` turns expressions
into the thesis's (y right, z down).

The readings are agv-mj's (``docs/model.md``; ``docs/equations.md`` lists
what differs from the printed thesis and why):

* the contact point's velocity includes the unit's own rate where its angle
  is a state (free casters, servo steering); ``alpha = atan(v_n / |v_l|)``,
  which is the thesis's ``beta - delta`` while the wheel rolls forward;
* the side force lies along the wheel's lateral axis (eqs. 4.20-4.22 read
  as ``X = F_l cos psi - F_n sin psi``, ``Y = F_l sin psi + F_n cos psi``);
* the motor's inertia term ``-J N omega'`` of eq. 4.13, with the wheel's
  own spin inertia, is the added inertia ``(J N^2 + I_B)`` of the spinning
  wheel in ``A`` and ``D`` (it depends on the accelerations);
* ``A`` and ``D`` come from Kane's equations for the bodies the vehicle is
  made of (:func:`agv_mj.vehicle.mass.mass_layout`: the rigid part, each
  non-driving unit's wheel mass at its moving centre and its inertia about
  its steering axis, the spinning wheels), differentiated here from their
  positions; the sprung mass's roll terms are the thesis's eq. 4.27.

Parameters stay symbols; :attr:`Derivation.values` holds their numbers for
``--numeric`` and for generated code.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from agv_mj.equations.functions import Symbols, absf, clip, sgn
from agv_mj.equations.kane import KaneInertia
from agv_mj.equations.records import Derivation, Equation, Step
from agv_mj.errors import EngineError
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle.describe import counts
from agv_mj.vehicle.prepared import PreparedVehicle, prepare

__all__ = ["Derivation", "Equation", "Step", "derive"]


def _num(x) -> float:
    return float(x) if math.isfinite(float(x)) else math.inf


def derive(vehicle, options=None) -> Derivation:
    """The derivation of ``vehicle`` (a spec or prepared vehicle) under its model options."""
    pv: PreparedVehicle = prepare(vehicle, options)
    brush = [u.name for u, mu in zip(pv.spec.units, pv.arrays.mu) if mu > 0]
    if brush:  # a piecewise force law the thesis's procedure has no step for
        raise EngineError(
            f"{pv.spec.source}: the derivation is the thesis's, with its linear tyre; the units {', '.join(map(repr, brush))} have a "
            f"friction-limited tyre (tyre.model = 'brush' or 'magic_formula'): remove it to derive the equations"
        )
    return _Deriver(pv).run()


class _Deriver(KaneInertia):
    def __init__(self, pv: PreparedVehicle):
        self.pv, self.spec, self.opt, self.arr = pv, pv.spec, pv.model, pv.arrays
        self.S = Symbols()
        self.values: dict[sp.Symbol, float] = {}
        self._defs: dict[sp.Symbol, sp.Expr] = {}

    def par(self, name, latex, value, **kw) -> sp.Symbol:
        s = self.S(name, latex, **kw)
        self.values[s] = _num(value)
        return s

    def upar(self, base, latex, i, value, **kw) -> sp.Symbol:
        s = self.S.unit(base, latex, i + 1, **kw)
        self.values[s] = _num(value)
        return s

    # ------------------------------------------------------------------ run

    def run(self) -> Derivation:
        S, a, spec = self.S, self.arr, self.spec
        dof = spec.dof
        self.u, self.v, self.p, self.g = S("u"), S("v"), S("p"), S("gamma", r"\gamma")
        self.phi, self.theta = S("varphi", r"\varphi"), S("theta", r"\theta")
        X, Y = S("X_Q", "X_{Q}"), S("Y_Q", "Y_{Q}")
        # Below 3 DOF v is 0, below 4 DOF the roll rate is (the free accelerations leave them out).
        self.vv = self.v if dof >= 3 else sp.Integer(0)
        self.pp = self.p if dof == 4 else sp.Integer(0)
        # Unit angles: states (free casters, servo steering), inputs (ideal steering), constants.
        self.psi, self.rate, self.cmd = [], [], []
        sw_names, sw_rates, sw_acc = [], [], []
        for i, u in enumerate(spec.units):
            letter, tex = ("zeta", r"\zeta") if u.kind == "caster" else ("delta", r"\delta")
            cmd = sp.Integer(0)
            if u.steered:  # the commanded angle: the wheel's own (ideal) or its servo's target
                cmd = S.unit("delta_c", r"\delta_{c_{{i}}}", i + 1) if a.has_state[i] else S.unit("delta", r"\delta_{{i}}", i + 1)
            self.cmd.append(cmd)
            if a.has_state[i]:
                ang = S.unit(letter, tex + "_{{i}}", i + 1)
                rate = S.unit(letter + "_dot", r"\dot{" + tex + "}_{{i}}", i + 1)
                sw_names.append(ang)
                sw_rates.append(rate)
                sw_acc.append(S.unit(letter + "dot", r"\ddot{" + tex + "}_{{i}}", i + 1))
            elif u.steered:
                ang, rate = cmd, sp.Integer(0)
            elif u.kind == "caster":
                ang, rate = self.upar(letter, tex + "_{{i}}", i, a.psi0[i]), sp.Integer(0)
            else:
                ang, rate = sp.Integer(0), sp.Integer(0)
            self.psi.append(ang)
            self.rate.append(rate)
        self.sw_angles, self.sw_rates = sw_names, sw_rates
        self.speeds = [self.u, self.v, self.p, self.g, *sw_rates]
        self.accels = [S(f"{w.name}_dot", r"\dot{" + S.latex[w] + "}") for w in self.speeds[:4]]
        self.accels += sw_acc
        self.Fz = [S.unit("F_z", "F_{z_{{i}}}", i + 1) for i in range(a.n)]
        self.I = [S.unit("I", "I_{{i}}", i + 1) if a.is_driven[i] else sp.Integer(0) for i in range(a.n)]
        self.V = [S.unit("V", "V_{{i}}", i + 1) if a.is_driven[i] else sp.Integer(0) for i in range(a.n)]
        steps = [self.step1(), self.step2_1(), self.step2_2(), self.step3(), self.step4(), self.step5()]
        A, D = self.inertia()
        B = sp.Matrix([self.sumX, self.sumY, self.sumL, self.sumN, *self.pivot])
        steps.append(self.step6(A, B, D))
        loads = self.load_law()
        states = [X, Y, self.theta, self.phi, self.u, self.v, self.p, self.g, *sw_names, *sw_rates]
        tally = self.tally()
        th, c, sn = self.theta, sp.cos(self.theta), sp.sin(self.theta)
        rates = [self.u * c - self.v * sn, self.u * sn + self.v * c, self.g, self.p, *[self.speeds[4 + j] for j in range(len(sw_names))]]
        kin = [
            Equation(S(f"{x.name}__rate", r"\dot{" + S.latex[x] + "}"), r, "4.30") for x, r in zip([X, Y, th, self.phi, *sw_names], rates)
        ]
        return Derivation(
            name=spec.name,
            options=dict(vars(self.opt)),
            dof=dof,
            steps=steps,
            sym=S,
            states=states,
            speeds=self.speeds,
            accels=self.accels,
            free=list(a.free),
            steer=self.cmd,
            current=self.I,
            voltage=self.V,
            loads=self.Fz,
            load_law=loads,
            A=A,
            B=B,
            D=D,
            values=self.values,
            tally=tally,
            driven=[int(i) for i in np.flatnonzero(a.is_driven)],
            kinematics=kin,
        )

    # ---------------------------------------------------------------- steps

    def step1(self) -> Step:
        """Joint locations A_i (given) and B_i (eq. 4.2 a/b), with the unit's offset turned by its angle."""
        S, a, spec = self.S, self.arr, self.spec
        st = Step("1", "Specification of the vehicle: joint locations")
        c = counts(spec)
        st.notes.append(
            f"n = n_d + n_s + n_ds + n_c = {c['n_d']} + {c['n_s']} + {c['n_ds']} + {c['n_c']} = {c['n']}; "
            f"N_var = n_d + n_s + 2 n_ds = {c['N_var']} (eq. 4.1)"
        )
        self.xb, self.yb, self.ox, self.oy, self.head = [], [], [], [], []
        self.mass_offset = []  # the wheel centre's offset from A where it is not the contact point's (exact Type B)
        self.axle_z = []  # the axle's vertical part -sin(lambda) sin(delta) of a cambered wheel (exact Type B), else 0
        for i, u in enumerate(spec.units):
            xa = self.upar("x_a", "x_{a_{{i}}}", i, a.ax[i])
            ya = self.upar("y_a", "y_{a_{{i}}}", i, a.ay[i])
            psi = self.psi[i]
            head, mass, axle_z = psi, None, sp.Integer(0)  # mass: the wheel centre's offset where it is not the contact point's
            if u.kind == "driving":
                ox = oy = sp.Integer(0)
            elif u.kind == "caster":
                d = self.upar("d", "d_{{i}}", i, a.d[i])
                ox, oy = -d * sp.cos(psi), -d * sp.sin(psi)
            elif u.steering.type == "A":
                d = self.upar("d", "d_{{i}}", i, a.d[i])
                side = int(a.c2[i])  # sign(y_a): the offset points outwards (xi = sign(y_a) pi/2 + delta)
                ox, oy = -side * d * sp.sin(psi), side * d * sp.cos(psi)
            else:
                lam = self.upar("lambda", r"\lambda_{{i}}", i, u.steering.inclination_rad)
                L = self.upar("L", "L_{{i}}", i, u.steering.column_length_m)
                d = self.upar("d", "d_{{i}}", i, u.steering.offset_m)
                if not a.has_state[i]:  # ideal: the column angle is commanded; the wheel heads along the effective angle
                    head = S.unit("delta_e", r"\delta_{e_{{i}}}", i + 1)
                    self._defs[head] = sp.atan(sp.cos(lam) * sp.tan(psi))
                    st.add(head, self._defs[head], "2.18", "effective steering angle of a Type B column")
                if a.exact_b[i]:  # the offset d turns about the inclined axis, the column's foot L sin(lambda) ahead of A;
                    # the cambered wheel touches at its rim's lowest point, R sin(lambda) sin(delta) inwards of B
                    R = self.upar("R", "R_{{i}}", i, a.R[i], positive=True)
                    rim = R * sp.sin(lam) * sp.sin(psi)
                    axle_z = -sp.sin(lam) * sp.sin(psi)
                    mass = (L * sp.sin(lam) + d * sp.cos(lam) * sp.cos(psi), d * sp.sin(psi))
                    ox, oy = mass[0] + rim * sp.sin(head), mass[1] - rim * sp.cos(head)
                else:
                    Delta = S.unit("Delta", r"\Delta_{{i}}", i + 1)
                    st.add(Delta, d * sp.cos(lam) + L * sp.sin(lam), "4.2b", "effective offset")
                    self._defs[Delta] = d * sp.cos(lam) + L * sp.sin(lam)
                    ox, oy = Delta * sp.cos(head), Delta * sp.sin(head)
            self.head.append(head)
            self.ox.append(ox)
            self.oy.append(oy)
            self.mass_offset.append(mass)
            self.axle_z.append(axle_z)
            xb = st.add(S.unit("x_b", "x_{b_{{i}}}", i + 1), xa + ox, "4.2")
            yb = st.add(S.unit("y_b", "y_{b_{{i}}}", i + 1), ya + oy, "4.2")
            self.xb.append(xb)
            self.yb.append(yb)
        return st

    def step2_1(self) -> Step:
        """Constrained velocities at the contact points (eq. 4.3), their magnitude (4.4) and direction (4.5-4.10)."""
        S = self.S
        st = Step("2.1", "Constrained velocities and direction angles")
        self.vx, self.vy, self.vxy = [], [], []
        for i in range(self.arr.n):
            r = self.rate[i]
            vx = st.add(S.unit("v_x", "v_{x_{{i}}}", i + 1), self.u - self.g * self.yb[i] - r * self.oy[i], "4.3")
            vy = st.add(S.unit("v_y", "v_{y_{{i}}}", i + 1), self.vv + self.g * self.xb[i] + r * self.ox[i], "4.3")
            vxy = st.add(S.unit("v_xy", "v_{xy_{{i}}}", i + 1), sp.sqrt(vx**2 + vy**2), "4.4")
            st.add(
                S.unit("beta", r"\beta_{{i}}", i + 1),
                sp.atan2(vy, vx),
                "4.5",
                "direction angle (shown; the forces use v_l, v_n)",
                code=False,
            )
            self.vx.append(vx)
            self.vy.append(vy)
            self.vxy.append(vxy)
        return st

    def step2_2(self) -> Step:
        """Velocity along and across each wheel, slip angles and rolling friction factors (eq. 4.11)."""
        S, a, law = self.S, self.arr, self.opt.regularisation
        st = Step("2.2", "Slip angles, caster angles and friction factors")
        eps = self.par("epsilon_v", r"\varepsilon_{v}", self.opt.v_eps_mps, positive=True)
        self.eps = eps
        self.vl, self.vn, self.alpha, self.fr = [], [], [], []
        for i in range(a.n):
            c, s = sp.cos(self.head[i]), sp.sin(self.head[i])
            vl = st.add(S.unit("v_l", "v_{l_{{i}}}", i + 1), c * self.vx[i] + s * self.vy[i], "", "velocity along the wheel")
            vn = st.add(S.unit("v_n", "v_{n_{{i}}}", i + 1), -s * self.vx[i] + c * self.vy[i], "", "velocity across the wheel")
            note = "= beta_i - delta_i (beta_i - zeta_i for a caster) while v_l >= epsilon"
            al = st.add(S.unit("alpha", r"\alpha_{{i}}", i + 1), sp.atan(vn / absf(law)(vl, eps)), "4.11", note)
            k1 = self.upar("k_1", "k_{1_{{i}}}", i, a.k1[i])
            k2 = self.upar("k_2", "k_{2_{{i}}}", i, a.k2[i])
            fr = st.add(S.unit("f_r", "f_{r_{{i}}}", i + 1), k1 * (1 + k2 * self.vxy[i]), "4.11")
            self.vl.append(vl)
            self.vn.append(vn)
            self.alpha.append(al)
            self.fr.append(fr)
        return st

    def step3(self) -> Step:
        """Contact forces: cornering and side forces, rolling resistance (eq. 4.12), traction (eq. 4.13)."""
        S, a, law = self.S, self.arr, self.opt.regularisation
        st = Step("3", "External forces at the contacts")
        eps_w = self.par("epsilon_omega", r"\varepsilon_{\omega}", self.opt.omega_eps_radps, positive=True)
        self.Flat, self.Ff, self.Ft, self.omega = [], [], [], []
        for i, u in enumerate(self.spec.units):
            R = self.upar("R", "R_{{i}}", i, a.R[i], positive=True)
            if a.C_alpha[i] > 0 or u.kind != "caster":
                C = self.upar("C_alpha", r"C_{\alpha_{{i}}}", i, a.C_alpha[i])
                lat_rhs = -C * self.alpha[i]
            else:
                kcn = self.upar("k_cn", "k_{cn_{{i}}}", i, a.k_cn[i])
                lat_rhs = -kcn * self.Fz[i] * sgn(law)(self.vn[i], self.eps)
            name, tex = ("F_c", "F_{c_{{i}}}") if u.kind == "caster" else ("F_l", "F_{l_{{i}}}")
            self.Flat.append(st.add(S.unit(name, tex, i + 1), lat_rhs, "4.12"))
            self.Ff.append(st.add(S.unit("F_f", "F_{f_{{i}}}", i + 1), self.fr[i] * self.Fz[i] * sgn(law)(self.vl[i], self.eps), "4.12"))
            om = st.add(S.unit("omega", r"\omega_{{i}}", i + 1), self.vl[i] / R, "4.15", "pure rolling")
            self.omega.append(om)
            if a.is_driven[i]:
                KT = self.upar("K_T", "K_{T_{{i}}}", i, a.K_T[i])
                N = self.upar("N", "N_{{i}}", i, a.N[i])
                Dm = self.upar("D", "D_{{i}}", i, a.D[i])
                Tf = self.upar("T_f", "T_{f_{{i}}}", i, a.T_f[i])
                self.upar("k_e", "k_{e_{{i}}}", i, a.k_e[i])
                self.upar("R_a", "R_{a_{{i}}}", i, a.R_a[i])
                Ft = N / R * (KT * self.I[i] - Dm * N * om - Tf * sgn(law)(N * om, eps_w))
                self.Ft.append(st.add(S.unit("F_t", "F_{t_{{i}}}", i + 1), Ft, "4.13", "the inertia term J N omega' is in A (spin)"))
            else:
                self.Ft.append(sp.Integer(0))
        st.notes.append(
            "Voltage-driven motors: I_i = (V_i - k_e N_i omega_i) / R_a (app. B.5, inductance neglected), in place of the current."
        )
        return st

    def step4(self) -> Step:
        """Each unit's force along the body axes (eqs. 4.19-4.22), and its moment about the unit's own axis."""
        S = self.S
        st = Step("4", "Force components of each unit along x and y")
        self.Xi, self.Yi = [], []
        for i in range(self.arr.n):
            c, s = sp.cos(self.head[i]), sp.sin(self.head[i])
            Fh = self.Ft[i] - self.Ff[i]
            lab = "4.22" if self.spec.units[i].kind == "caster" else ("4.19" if self.spec.units[i].kind == "driving" else "4.21")
            self.Xi.append(st.add(S.unit("X", "X_{{i}}", i + 1), Fh * c - self.Flat[i] * s, lab))
            self.Yi.append(st.add(S.unit("Y", "Y_{{i}}", i + 1), Fh * s + self.Flat[i] * c, lab))
        return st

    def step5(self) -> Step:
        """The totals (eqs. 4.23-4.26) and, per unit whose angle is a state, the moment about its axis with its servo."""
        S, a = self.S, self.arr
        st = Step("5", "Total forces and moments on the vehicle")
        n = a.n
        self.sumX = st.add(S("Sum_X", r"\Sigma_{X}"), sp.Add(*self.Xi), "4.23")
        self.sumY = st.add(S("Sum_Y", r"\Sigma_{Y}"), sp.Add(*self.Yi), "4.24")
        if self.spec.dof == 4:
            ms = self.par("m_s", "m_{s}", a.ms)
            hs = self.par("h_s", "h_{s}", a.hs)
            Cp = self.par("C_phi", r"C_{\varphi}", a.Cphi)
            Lp = self.par("L_p", "L_{p}", a.Lp)
            g = self.par("g", "g", GRAVITY_MPS2)
            # the gravity moment of the rolled sprung mass, exactly (sin(phi); the thesis linearises)
            self.sumL = st.add(S("Sum_L", r"\Sigma_{L}"), ms * g * hs * sp.sin(self.phi) - Cp * self.phi - Lp * self.p, "4.25")
        else:
            self.sumL = sp.Integer(0)
        self.sumN = st.add(
            S("Sum_N", r"\Sigma_{N}"), sp.Add(*[self.xb[i] * self.Yi[i] - self.yb[i] * self.Xi[i] for i in range(n)]), "4.26"
        )
        self.pivot = []
        for i in a.sw_idx:
            M = self.ox[i] * self.Yi[i] - self.oy[i] * self.Xi[i]
            if a.is_steered[i]:  # servo: a position loop on the commanded (effective) angle
                kp = self.upar("k_p", "k_{p_{{i}}}", i, a.kp[i])
                kv = self.upar("k_v", "k_{v_{{i}}}", i, a.kv[i])
                cl = self.upar("cos_lambda", r"\cos\lambda_{{i}}", i, a.cos_lam[i]) if a.cos_lam[i] != 1.0 else 1
                target = sp.atan(cl * sp.tan(self.cmd[i]))
                lim = sp.oo if not math.isfinite(a.tau_max[i]) else self.upar("tau_max", r"\tau_{max_{{i}}}", i, a.tau_max[i])
                tau = st.add(
                    S.unit("tau", r"\tau_{{i}}", i + 1), clip(kp * (target - self.psi[i]) - kv * self.rate[i], lim), "", "servo torque"
                )
                M = M + tau
            self.pivot.append(st.add(S.unit("M", "M_{{i}}", i + 1), M, "", "moment about the unit's own axis (its swivel or steering)"))
        return st

    def step6(self, A, B, D) -> Step:
        st = Step("6", "Equations of motion: A a_Q = B + D (eqs. 4.27-4.29)")
        st.notes.append("A: generalised mass matrix; B: generalised active forces; D: velocity-dependent inertia terms.")
        return st

    def load_law(self) -> list[sp.Expr]:
        """Dynamic loads (app. C): the static loads plus the transfer of the body's acceleration and roll."""
        if not self.pv.dynamic_loads:
            for i in range(self.arr.n):
                self.values[self.Fz[i]] = float(self.arr.F_static[i])
            return []
        b, a = self.spec.body, self.arr
        P = self.pv.transfer_matrix
        m, h = self.par("m", "m", b.mass_kg), self.par("h", "h", b.cg_height_m)
        ax = self.accels[0] - self.g * self.vv
        ay = (self.accels[1] if self.spec.dof >= 3 else 0) + self.g * self.u
        my = m * ay * h
        if self.spec.dof == 4:
            my += self.S.by_name("m_s") * self.S.by_name("g") * self.S.by_name("h_s") * sp.sin(self.phi)
        out = []
        for i in range(a.n):
            Fs = self.upar("F_s", "F_{s_{{i}}}", i, a.F_static[i])
            P1 = self.upar("P_x", "P_{x_{{i}}}", i, P[i, 0])
            P2 = self.upar("P_y", "P_{y_{{i}}}", i, P[i, 1])
            out.append(sp.Max(Fs + P1 * m * ax * h + P2 * my, 0))
        return out

    def tally(self) -> dict:
        """Table 4.2 for this vehicle: variables created and eliminated per step, equations, DOF, N_var, N_R, ODE order."""
        c = counts(self.spec)
        n, ndrv = c["n"], c["n_d"] + c["n_ds"]
        nsteer = c["n_s"] + c["n_ds"]
        return {
            **c,
            "steps": [
                {"step": "1", "created": f"{nsteer} joint locations B_i (x, y)", "equations": 2 * n},
                {"step": "2.1", "created": f"{n} velocities V_i, {n} magnitudes v_xy_i, {n} direction angles beta_i", "equations": 4 * n},
                {"step": "2.2", "created": f"{n} slip angles alpha_i, {n} friction factors f_r_i", "equations": 2 * n},
                {"step": "3", "created": f"{n} side forces, {n} rolling resistances, {ndrv} tractive forces", "equations": 2 * n + ndrv},
                {"step": "4", "created": f"{n} pairs X_i, Y_i", "equations": 2 * n, "eliminated": "the step-3 forces"},
                {"step": "5", "created": "Sum X, Sum Y, Sum L, Sum N", "equations": 4, "eliminated": "X_i, Y_i"},
                {"step": "6-7", "created": f"a_Q ({len(self.arr.free)} free accelerations)", "equations": len(self.arr.free)},
            ],
            "accelerations": len(self.arr.free),
        }
