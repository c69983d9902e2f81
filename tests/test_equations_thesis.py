"""The derived equations against the thesis's printed ones, transcribed by hand (ch. 5.2 CONCIC-3, ch. 5.3 CONCIC-2).

Each transcription below is the printed equation in the thesis's frame
(x forward, y right, z down) and symbols, with the corrections listed in
``docs/equations.md`` (errata table) applied and marked ``# erratum``. The
derivation (ISO 8855) is put into the thesis's frame by
:func:`agv_mj.equations.thesis_frame.to_thesis` and must equal the
transcription symbolically (the difference simplifies to 0), under the
thesis's readings: lumped masses, ideal steering, held casters, the laws at
working speeds (no regularisation), offsets 0 where the thesis takes them 0.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

sp = pytest.importorskip("sympy")

from agv_mj.equations.derive import derive  # noqa: E402
from agv_mj.equations.functions import thesis_limit  # noqa: E402
from agv_mj.equations.thesis_frame import to_thesis  # noqa: E402
from agv_mj.formats.options import ModelOptions  # noqa: E402
from agv_mj.vehicle.load import load_spec  # noqa: E402
from helpers import derived, shipped_vehicle  # noqa: E402

MODELS = Path(__file__).parent.parent / "models"
LUMPED = ModelOptions(unit_masses="lumped")
pytestmark = pytest.mark.xdist_group("equations")  # with tests/test_equations.py: the derivations once per process
pi = sp.pi


def zero(expr) -> bool:
    """``expr`` is identically 0: expanded, with every cos^2 written 1 - sin^2 (the residuals are polynomials in sin, cos)."""
    e = sp.expand(sp.expand_trig(expr))
    if e == 0:
        return True
    for c in {x for x in e.atoms(sp.cos)}:
        e = sp.expand(e.subs(c**2, 1 - sp.sin(c.args[0]) ** 2))
    return e == 0 or sp.simplify(e) == 0


def held(spec):
    return spec.with_units([replace(u, caster=replace(u.caster, swivel="held")) if u.kind == "caster" else u for u in spec.units])


def T(d, name):
    return d.sym.by_name(name)


def forces_level(d, expr, *, odd=False):
    """A derived total in the thesis frame, written in the step-3 force symbols (steps 1, 4 and 5 eliminated)."""
    keep = {s for s, _ in d.chain() if s.name.split("_")[0] == "F"}
    e = d.eliminated(expr, keep=keep)
    return to_thesis(d, e, quantity_is_odd=odd)


# ------------------------------------------------------------------ CONCIC-3


@pytest.fixture(scope="module")
def c3():
    return derived(shipped_vehicle("concic3", LUMPED))


def c3_thesis_units(d):
    """Eqs. 5.1.12-5.1.15 as printed, corrected: |F_t| -> |F_l| (erratum), sign(zeta) -> 1 (erratum)."""
    d1, d2, z3, z4 = (T(d, n) for n in ("delta_1", "delta_2", "zeta_3", "zeta_4"))
    Ft = [T(d, f"F_t_{i}") for i in (1, 2)]
    Ff = [T(d, f"F_f_{i}") for i in (1, 2, 3, 4)]
    Fl = [T(d, f"F_l_{i}") for i in (1, 2)]
    Fc = [T(d, f"F_c_{i}") for i in (3, 4)]
    a1, a2 = T(d, "alpha_1"), T(d, "alpha_2")
    X1 = (Ft[0] - Ff[0]) * sp.cos(d1) + sp.Abs(Fl[0]) * sp.cos(d1 - sp.sign(a1) * pi / 2)  # erratum: |F_t1| printed
    Y1 = (Ft[0] - Ff[0]) * sp.sin(d1) + sp.Abs(Fl[0]) * sp.sin(d1 - sp.sign(a1) * pi / 2)
    X2 = (Ft[1] - Ff[1]) * sp.cos(d2) + sp.Abs(Fl[1]) * sp.cos(d2 - sp.sign(a2) * pi / 2)
    Y2 = (Ft[1] - Ff[1]) * sp.sin(d2) + sp.Abs(Fl[1]) * sp.sin(d2 - sp.sign(a2) * pi / 2)
    X3 = -Ff[2] * sp.cos(z3) + Fc[0] * sp.cos(z3 + pi / 2)  # erratum: sign(zeta_3) pi/2 printed
    Y3 = -Ff[2] * sp.sin(z3) + Fc[0] * sp.sin(z3 + pi / 2)
    X4 = -Ff[3] * sp.cos(z4) + Fc[1] * sp.cos(z4 + pi / 2)
    Y4 = -Ff[3] * sp.sin(z4) + Fc[1] * sp.sin(z4 + pi / 2)
    return [X1, X2, X3, X4], [Y1, Y2, Y3, Y4]


def slip_cases(d, exprs, names=("alpha_1", "alpha_2")):
    """Each expression with F_l = -C_alpha alpha (eq. 5.1.9) for every sign of the slip angles (|F_l| and sign(alpha) resolved)."""
    out = []
    for signs in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        sub = {}
        for nm, sg in zip(names, signs):
            i = nm[-1]
            a = sp.Symbol(f"alpha_pos_{i}", positive=True)
            C = sp.Symbol(f"C_pos_{i}", positive=True)
            sub[T(d, f"F_l_{i}")] = -C * sg * a
            sub[T(d, nm)] = sg * a
        out.append([sp.sympify(e).xreplace(sub) for e in exprs])
    return out


def c3_geometry(d):
    """Eqs. 5.1.1-5.1.2 (thesis frame), offsets 0 (ch. 5.2 assumptions); erratum: x_b1 = -a_2, y_a3 = -l."""
    a1, a2, l = sp.symbols("a_1 a_2 l", positive=True)
    sub = {T(d, "x_a_1"): -a2, T(d, "y_a_1"): 0, T(d, "x_a_2"): a1, T(d, "y_a_2"): 0}
    sub.update({T(d, "x_a_3"): 0, T(d, "y_a_3"): -l, T(d, "x_a_4"): 0, T(d, "y_a_4"): l})
    sub.update({T(d, f"d_{i}"): 0 for i in (1, 2, 3, 4)})
    return sub, (a1, a2, l)


def test_concic3_force_totals_equal_the_corrected_5_1_16_to_5_1_18(c3):
    d = c3
    X, Y = c3_thesis_units(d)
    geo, (a1, a2, l) = c3_geometry(d)
    sumX_t = sum(X)  # 5.1.16
    sumY_t = sum(Y)  # 5.1.17
    xa = [-a2, a1, 0, 0]
    ya = [0, 0, -l, l]
    sumN_t = sum(-X[i] * ya[i] + Y[i] * xa[i] for i in range(4))  # 5.1.18 (-X y + Y x)
    # 5.1.20's third line, printed with the arms of each force: the same moment.
    z3, z4 = T(d, "zeta_3"), T(d, "zeta_4")
    Ff3, Ff4, Fc3, Fc4 = T(d, "F_f_3"), T(d, "F_f_4"), T(d, "F_c_3"), T(d, "F_c_4")
    N_520 = (
        (Ff3 * sp.cos(z3) - Fc3 * sp.cos(z3 + pi / 2)) * (-l) + (Ff4 * sp.cos(z4) - Fc4 * sp.cos(z4 + pi / 2)) * l - Y[0] * a2 + Y[1] * a1
    )
    sX = forces_level(d, T(d, "Sum_X")).xreplace(geo)
    sY = forces_level(d, T(d, "Sum_Y"), odd=True).xreplace(geo)
    sN = forces_level(d, T(d, "Sum_N"), odd=True).xreplace(geo)
    for got, want in ((sX, sumX_t), (sY, sumY_t), (sN, sumN_t), (sN, N_520)):
        for g, w in slip_cases(d, [got, want]):
            assert zero(g - w), sp.simplify(g - w)


def test_a_printed_error_is_caught(c3):
    """The check can fail: the printed caster terms (sign(zeta) pi/2, zeta = 0 gives the side force along x) do not equal the derivation."""
    d = c3
    geo, _ = c3_geometry(d)
    z3, Ff3, Fc3 = T(d, "zeta_3"), T(d, "F_f_3"), T(d, "F_c_3")
    printed_X3 = -Ff3 * sp.cos(z3) + Fc3 * sp.cos(z3 + sp.sign(z3) * pi / 2)
    derived_X3 = forces_level(d, T(d, "X_3")).xreplace(geo)
    assert not zero((printed_X3 - derived_X3).xreplace({z3: 0}))


def test_concic3_direction_and_slip_angles_equal_the_general_4_5_to_4_11(c3):
    """beta_i of eq. 4.8/4.10 (not 5.1.6, whose coefficients are wrong) and alpha_i = beta_i - delta_i (5.1.7) at working speeds."""
    d = c3
    geo, (a1, a2, l) = c3_geometry(d)
    u, v, g = T(d, "u"), T(d, "v"), T(d, "gamma")
    want = {1: sp.atan((v - a2 * g) / u), 2: sp.atan((v + a1 * g) / u), 3: sp.atan(v / (u + l * g)), 4: sp.atan(v / (u - l * g))}
    for i, b in want.items():
        vx = to_thesis(d, d.eliminated(T(d, f"v_x_{i}"))).xreplace(geo)
        vy = to_thesis(d, d.eliminated(T(d, f"v_y_{i}")), quantity_is_odd=True).xreplace(geo)
        assert zero(sp.tan(b) - vy / vx)
    for i in (1, 2):
        delta = T(d, f"delta_{i}")
        alpha = to_thesis(d, thesis_limit(d.eliminated(T(d, f"alpha_{i}"))), quantity_is_odd=True).xreplace(geo)
        beta = want[i]
        # At working speeds (v_l > 0): tan(alpha) = tan(beta - delta); the |v_l| of the regularised law is v_l itself there.
        tan_alpha = sp.tan(alpha).replace(sp.Abs, lambda x: x)
        assert zero(sp.expand_trig(sp.tan(beta - delta)) - tan_alpha)


def test_concic3_equations_of_motion_equal_5_1_19_to_5_1_21(c3):
    """m(u' - r v) = Sum X, m(v' + r u) = Sum Y, I_z r' = Sum N with eq. 5.1.10's traction and 5.1.11 differentiated.

    Corrections: D = (m v r, -m u r, 0) (printed without m); the traction's
    inertia term J N omega' also carries the wheel's spin inertia I_B
    (erratum: eq. 4.13 leaves it out, eq. 3.26 has it); omega' is 5.1.11
    differentiated with the steering held (the thesis's quasi-static reading).
    Readings of the comparison: the casters' spin inertia is neglected (the thesis has none).
    """
    d = c3
    geo, _ = c3_geometry(d)
    X, Y = c3_thesis_units(d)
    u, v, g, th = T(d, "u"), T(d, "v"), T(d, "gamma"), T(d, "theta")
    ud, vd, gd = T(d, "u_dot"), T(d, "v_dot"), T(d, "gamma_dot")
    m, Iz = sp.symbols("m I_z", positive=True)
    Xd, Yd = u * sp.cos(th) - v * sp.sin(th), u * sp.sin(th) + v * sp.cos(th)
    # 5.1.11, then its time derivative (theta' = r; u, v, r at their rates; delta held).
    Ft_thesis = {}
    xa, yb = {1: geo[T(d, "x_a_1")], 2: geo[T(d, "x_a_2")]}, {1: 0, 2: 0}
    for i in (1, 2):
        dl, R, N, J, IB = (T(d, f"{n}_{i}") for n in ("delta", "R", "N", "J", "I_B"))
        om = (Xd * sp.cos(th + dl) + Yd * sp.sin(th + dl) + (xa[i] * sp.sin(dl) - yb[i] * sp.cos(dl)) * g) / R
        omd = sp.diff(om, u) * ud + sp.diff(om, v) * vd + sp.diff(om, g) * gd + sp.diff(om, th) * g
        F0 = T(d, f"F_t_{i}")  # the quasi-static part N/R (K_T I - D N omega - T_f), as derived
        Ft_thesis[F0] = F0 - N / R * J * N * omd - IB / R * omd  # erratum: + I_B omega' / R
    xs = [geo[T(d, f"x_a_{i}")] for i in (1, 2, 3, 4)]
    ys = [geo[T(d, f"y_a_{i}")] for i in (1, 2, 3, 4)]
    res_t = [
        m * (ud - g * v) - sum(X),  # erratum: u' printed as u
        m * (vd + g * u) - sum(Y),
        Iz * gd - sum(xs[i] * Y[i] - ys[i] * X[i] for i in range(4)),
    ]
    res_t = [sp.sympify(r).xreplace(Ft_thesis) for r in res_t]
    # The derivation: A a - (B + D), rows u, v, r, in force symbols; lumped: m_R = m, S_R = 0, I_R = I_z - sum I_z_i.
    lumped = {T(d, "m_R"): m, T(d, "S_Rx"): 0, T(d, "S_Ry"): 0, T(d, "I_R"): Iz - sum(T(d, f"I_z_{i}") for i in (1, 2, 3, 4))}
    lumped.update({T(d, "I_B_3"): 0, T(d, "I_B_4"): 0})
    rows = []
    for r, odd in ((0, False), (1, True), (3, True)):
        e = sum(d.A[r, c] * d.accels[c] for c in d.free) - d.B[r] - d.D[r]
        rows.append(forces_level(d, e.xreplace(lumped), odd=odd).xreplace(geo))
    for got, want in zip(rows, res_t):
        for g_, w in slip_cases(d, [got, want]):
            assert zero(g_ - w)


# ------------------------------------------------------------------ CONCIC-2


def test_concic2_equations_of_motion_equal_5_2_18_to_5_2_21():
    """2 DOF: m u' = Sum X, I_z r' = Sum N (5.2.20 prints u'' and I_x: erratum), Sum N as 5.2.21 (5.2.19 has a sign wrong).

    Readings: casters held at zeta (5.2.9 holds them), their forces taken at
    joint A (the printed moments have no trail: d = 0), caster spin inertia
    neglected; traction 5.2.11 with omega' from 5.2.12 differentiated
    (5.2.13 prints r' for r and r'' for r': erratum) and the spin inertia I_B.
    """
    d = derive(held(load_spec(MODELS / "concic2.toml")), LUMPED)
    k, l = sp.symbols("k l", positive=True)
    geo = {T(d, "x_a_1"): 0, T(d, "y_a_1"): -l, T(d, "x_a_2"): 0, T(d, "y_a_2"): l}
    geo.update({T(d, "x_a_3"): -k, T(d, "y_a_3"): 0, T(d, "x_a_4"): k, T(d, "y_a_4"): 0, T(d, "d_3"): 0, T(d, "d_4"): 0})
    z3, z4 = T(d, "zeta_3"), T(d, "zeta_4")
    Ft1, Ft2 = T(d, "F_t_1"), T(d, "F_t_2")
    Ff = [T(d, f"F_f_{i}") for i in (1, 2, 3, 4)]
    Fc3, Fc4 = T(d, "F_c_3"), T(d, "F_c_4")
    sumX = (Ft1 - Ff[0]) + (Ft2 - Ff[1]) - Ff[2] * sp.cos(z3) + Fc3 * sp.cos(z3 + pi / 2) - Ff[3] * sp.cos(z4) + Fc4 * sp.cos(z4 + pi / 2)
    sumN = (
        (Ft1 - Ff[0]) * l
        - (Ft2 - Ff[1]) * l
        + (Ff[2] * sp.sin(z3) - Fc3 * sp.sin(z3 + pi / 2)) * k
        + (-Ff[3] * sp.sin(z4) + Fc4 * sp.sin(z4 + pi / 2)) * k
    )
    ud, gd = T(d, "u_dot"), T(d, "gamma_dot")
    m, Iz = sp.symbols("m I_z", positive=True)
    Ft_thesis = {}
    for i, sgn in ((1, 1), (2, -1)):
        R, N, J, IB = (T(d, f"{n}_{i}") for n in ("R", "N", "J", "I_B"))
        omd = (ud + sgn * l * gd) / R  # 5.2.13 corrected (v = 0 at 2 DOF)
        Ft_thesis[T(d, f"F_t_{i}")] = T(d, f"F_t_{i}") - N / R * J * N * omd - IB / R * omd
    res_t = [(m * ud - sumX).xreplace(Ft_thesis), (Iz * gd - sumN).xreplace(Ft_thesis)]
    lumped = {T(d, "m_R"): m, T(d, "S_Rx"): 0, T(d, "S_Ry"): 0, T(d, "I_R"): Iz - sum(T(d, f"I_z_{i}") for i in (3, 4))}
    lumped.update({T(d, "I_B_3"): 0, T(d, "I_B_4"): 0})
    assert d.free == [0, 3]
    for r, odd, want in ((0, False, res_t[0]), (3, True, res_t[1])):
        e = sum(d.A[r, c] * d.accels[c] for c in d.free) - d.B[r] - d.D[r]
        got = forces_level(d, e.xreplace(lumped), odd=odd).xreplace(geo)
        assert zero(got - want), sp.simplify(got - want)
