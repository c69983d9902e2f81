"""The printed thesis's equations that the derivation does not reproduce as printed: what is printed, what is used, why.

``tests/test_equations_thesis.py`` transcribes the case-study equations with
these corrections (marked ``# erratum``) and checks the derivation equals them.
``docs/equations.md`` prints this table (generated).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Erratum:
    equations: str
    printed: str
    corrected: str
    why: str


ERRATA = (
    Erratum("4.19", "Y_i = F_t_i", "Y_i = F_l_i", "a fixed wheel's traction is along x; its y force is the lateral force"),
    Erratum(
        "4.20, 4.21, 5.1.12, 5.1.13",
        "|F_t_i| cos(delta_i - sign(alpha_i) pi/2)",
        "|F_l_i| cos(delta_i - sign(alpha_i) pi/2) = -F_l_i sin(delta_i)",
        "the side term is the lateral force (a steering unit has none); with F_l = -C alpha either sign of alpha gives -F_l sin(delta)",
    ),
    Erratum(
        "4.22, 5.1.14, 5.1.15, 5.2.16, 5.2.17",
        "F_c_i cos(zeta_i + sign(zeta_i) pi/2)",
        "F_c_i cos(zeta_i + pi/2) = -F_c_i sin(zeta_i)",
        "the side force lies along the caster's lateral axis whatever the sign of zeta; printed, zeta = 0 turns it along x",
    ),
    Erratum(
        "4.12, 5.1.9, 5.2.10a",
        "F_c_i = k_cn F_z sign(beta_i - zeta_i)",
        "F_c_i = -k_cn F_z sign(v_n_i)",
        "Coulomb friction opposes the contact point's side slip (eq. 3.58 carries the minus sign)",
    ),
    Erratum(
        "4.11",
        "zeta_i = F_c_i d_i / I_z_i",
        "I_z_i (r' + zeta_i'') = moment of the contact force about the swivel axis",
        "the printed form equates an angle with an angular acceleration; a free caster is a second-order swivel",
    ),
    Erratum(
        "4.13, 5.1.10, 5.2.11",
        "F_t = (N/R)(K_T I - J N omega' - D N omega - T_f)",
        "the inertia term is -(J N^2 + I_B) omega' / R, moved into A",
        "eq. 3.26 gives the wheel its own spin inertia I_B; the term depends on the accelerations, so it belongs to the mass matrix",
    ),
    Erratum(
        "4.25, 4.28",
        "Sum L = m_s g h_s phi + C_phi phi' + L_p p'",
        "Sum L = m_s g h_s phi - C_phi phi - L_p p",
        "the roll stiffness acts on the angle, the damping on the rate, both against them (eq. 3.14)",
    ),
    Erratum(
        "4.26, 4.28, 3.76",
        "signs of the y_i and x_i terms differ between the three",
        "Sum N = sum (x_i Y_i - y_i X_i)",
        "r x F at each force's point",
    ),
    Erratum(
        "4.27, 4.29",
        "Sum L = I_x p' + m h_s (v' + r u) - I_x r'; Sum N = I_z r' - I_x p'; D_3 = -m h_s u r",
        "m_s h_s for m h_s, I_xz for I_x in the coupling terms",
        "the sprung mass alone rolls (eq. 3.14); the coupling of roll and yaw is the product of inertia",
    ),
    Erratum(
        "5.1.1",
        "x_b1 = -a_1 = -0.39, x_b2 = a_1 = 0.32",
        "x_b1 = -a_2 = -0.39, x_b2 = a_1 = 0.32",
        "eq. 5.1.20 and the correspondence a_1 = a, a_2 = b",
    ),
    Erratum("5.1.2", "y_a3 = -l = 0.26", "y_a3 = -l = -0.26", "the left caster, y to the right"),
    Erratum(
        "5.1.6",
        "beta_1 = atan((v + 0.32 r)/u), beta_3 = atan((v - 0.6 r)/(u - 0.26 r)), ...",
        "beta_i = atan(v_y_i / v_x_i) of eqs. 4.8, 4.10: beta_1 = atan((v - 0.39 r)/u), beta_3 = atan(v/(u + 0.26 r))",
        "wrong coefficients and the units swapped; the general equations are consistent with eq. 5.1.4-5.1.5",
    ),
    Erratum("5.1.19, 5.1.20", "m(u - r v) = Sum X", "m(u' - r v) = Sum X", "the acceleration's dot is missing"),
    Erratum("5.1.21", "D = (v r, -u r, 0)", "D = (m v r, -m u r, 0)", "a force needs the mass"),
    Erratum(
        "5.2.13",
        "omega_1' = (X'' cos + Y'' sin - (X' sin - Y' cos) r' + l r'')/R",
        "omega_1' = (X'' cos + Y'' sin - (X' sin - Y' cos) r + l r')/R = (u' + l r')/R at v = 0",
        "the time derivative of eq. 5.2.12 (theta' = r)",
    ),
    Erratum("5.2.19", "- (F_f4 sin zeta_4 + F_c4 sin(...)) k", "(-F_f4 sin zeta_4 + F_c4 sin(...)) k", "x_a4 Y_4; eq. 5.2.21 prints it so"),
    Erratum("5.2.20", "m u'' = Sum X, I_x r'' = Sum N", "m u' = Sum X, I_z r' = Sum N", "first derivatives of the speeds; the yaw inertia"),
    Erratum("5.2.9", "f_r3 = k_1 (1 + k_2 v_xyA4)", "f_r3 = k_1 (1 + k_2 v_xyA3)", "each caster's own speed"),
    Erratum(
        "3.14, 4.27 (4 DOF)",
        "Sum X = m(u' - r v) - m_s h_s r p",
        "Sum X = m(u' - r v) - 2 m_s h_s r p cos(phi) + ..., the sprung body rolled exactly",
        "the sprung centre moves sideways at h_s p in the turning frame: its Coriolis acceleration is 2 r h_s p",
    ),
)
