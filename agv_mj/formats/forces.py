"""The force laws a vehicle file chooses per unit: the tyre's side force and a caster's side friction (docs/spec.md, docs/limits.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar

from agv_mj.formats.declare import Tagged, decl, register_tagged


@dataclass(frozen=True, kw_only=True)
class LinearTyre:
    """The thesis's side force F_y = -C_alpha * alpha, without bound (eq. 4.12)."""

    TAG: ClassVar[str] = "linear"
    model: ClassVar[str] = "linear"
    mu: ClassVar[float] = 0.0


@dataclass(frozen=True, kw_only=True)
class BrushTyre:
    """The brush model's side force (Pacejka, Tire and Vehicle Dynamics, 3rd ed., sec. 3.2, parabolic pressure): slope C_alpha at 0,
    saturating at mu * F_z (docs/limits.md)."""

    TAG: ClassVar[str] = "brush"
    model: ClassVar[str] = "brush"
    mu: float = decl(doc="Friction coefficient of the tyre on the floor (0.01 to 5).", ge=0.01, le=5.0)
    slip_stiffness_N: float | None = decl(
        None,
        doc="C_kappa: longitudinal slip stiffness (N per unit slip). Given, the wheel's spin is a state: traction and braking are "
        "friction-limited with the side force (the friction circle); absent, the wheel rolls without slip.",
        gt=0,
    )


@dataclass(frozen=True, kw_only=True)
class MagicFormulaCombined:
    """The Magic Formula's combined-slip weighting (Pacejka, Tire and Vehicle Dynamics, 3rd ed., sec. 4.3.2, shifts 0):
    F_x = G_xa F_x0, G_xa = cos(r_Cx1 atan(B a - r_Ex1 (B a - atan(B a)))), B = r_Bx1 cos(atan(r_Bx2 kappa)); F_y = G_yk F_y0 the
    same in kappa with r_By1, r_By2 (in alpha), r_Cy1, r_Ey1; each G clipped at 0. Defaults: the MF 5.2 example car tyre's."""

    r_Bx1: float = decl(13.276, doc="r_Bx1: B of G_xa at zero kappa (> 0).", gt=0)
    r_Bx2: float = decl(-13.778, doc="r_Bx2: how B of G_xa falls with kappa (its sign does not matter).")
    r_Cx1: float = decl(1.2568, doc="r_Cx1: C of G_xa (0.5 to 2).", ge=0.5, le=2.0)
    r_Ex1: float = decl(0.65225, doc="r_Ex1: E of G_xa (-10 to 1).", ge=-10.0, lt=1.0)
    r_By1: float = decl(7.1433, doc="r_By1: B of G_yk at zero alpha (> 0).", gt=0)
    r_By2: float = decl(9.1916, doc="r_By2: how B of G_yk falls with alpha (its sign does not matter).")
    r_Cy1: float = decl(1.0719, doc="r_Cy1: C of G_yk (0.5 to 2).", ge=0.5, le=2.0)
    r_Ey1: float = decl(-0.27572, doc="r_Ey1: E of G_yk (-10 to 1).", ge=-10.0, lt=1.0)

    def row(self) -> tuple[float, ...]:
        """The eight coefficients in the engines' order (vehicle/arrays.py mf_x, after C_x and E_x)."""
        return (self.r_Bx1, self.r_Bx2, self.r_Cx1, self.r_Ex1, self.r_By1, self.r_By2, self.r_Cy1, self.r_Ey1)


@dataclass(frozen=True, kw_only=True)
class MagicFormulaTyre:
    """A Magic Formula side force (Pacejka, Tire and Vehicle Dynamics, 3rd ed., sec. 4.3.2, pure side slip; camber and shifts 0):
    F_y = -mu F_z sin(C atan(B alpha - E (B alpha - atan(B alpha)))), the cornering stiffness C_alpha at the static load growing in
    proportion to the load, B = C_alpha / (C mu F_z0). With slip_stiffness_N also F_x = mu F_z sin(C_x atan(B_x kappa - E_x (B_x kappa
    - atan(B_x kappa)))), B_x = C_kappa / (C_x mu F_z0), both weighted for combined slip (docs/limits.md)."""

    TAG: ClassVar[str] = "magic_formula"
    model: ClassVar[str] = "magic_formula"
    mu: float = decl(doc="D / F_z: the peak friction coefficient (0.01 to 5).", ge=0.01, le=5.0)
    shape_C: float = decl(1.3, doc="C: the shape factor (1 to 2; about 1.3 for side force).", ge=1.0, le=2.0)
    curvature_E: float = decl(-1.0, doc="E: the curvature factor (-10 to 1; below 1 so the curve has its peak).", ge=-10.0, lt=1.0)
    slip_stiffness_N: float | None = decl(
        None,
        doc="C_kappa: longitudinal slip stiffness at the static load (N per unit slip). Given, the wheel's spin is a state and the "
        "tyre's forces follow the Magic Formula under combined slip (`combined`); absent, the wheel rolls without slip.",
        gt=0,
    )
    shape_Cx: float = decl(1.65, doc="C_x: the longitudinal shape factor (1 to 2; about 1.65), with slip_stiffness_N.", ge=1.0, le=2.0)
    curvature_Ex: float = decl(0.0, doc="E_x: the longitudinal curvature factor (-10 to 1), with slip_stiffness_N.", ge=-10.0, lt=1.0)
    combined: MagicFormulaCombined = decl(
        MagicFormulaCombined(), doc="The combined-slip weighting functions' coefficients (with slip_stiffness_N; docs/limits.md)."
    )


Tyre = register_tagged(
    Annotated[LinearTyre | BrushTyre | MagicFormulaTyre, Tagged("model", "Side-force law of the tyre (its cornering stiffness's).")]
)


@dataclass(frozen=True, kw_only=True)
class CoulombSideFriction:
    """Coulomb-like side force F_c = k_cn * F_z opposing the side slip."""

    TAG: ClassVar[str] = "coulomb"
    law: ClassVar[str] = "coulomb"
    k_cn: float = decl(doc="Side-friction coefficient k_cn.", gt=0)
    cornering_stiffness_N_per_rad: ClassVar[None] = None


@dataclass(frozen=True, kw_only=True)
class CorneringSideFriction:
    """Linear side force F_c = -C_alpha * alpha, like a tyre."""

    TAG: ClassVar[str] = "cornering"
    law: ClassVar[str] = "cornering"
    cornering_stiffness_N_per_rad: float = decl(doc="Cornering stiffness C_alpha of the caster wheel.", gt=0)
    k_cn: ClassVar[None] = None


SideFriction = register_tagged(
    Annotated[CoulombSideFriction | CorneringSideFriction, Tagged("law", "How a caster resists side slip of its contact point.")]
)


@dataclass(frozen=True, kw_only=True)
class Brake:
    """The wheel's brake (its torque is the input inputs.brake_Nm): with abs_slip, an ideal slip-limiting anti-lock brake."""

    abs_slip: float | None = decl(
        None,
        doc="Anti-lock: the brake is fully applied while the wheel's braking slip (turning slower than the ground moves) is below "
        "abs_slip, released linearly to nothing at twice it (0.01 to 0.5; needs tyre.slip_stiffness_N). Absent: the brake locks the "
        "wheel when it can.",
        ge=0.01,
        le=0.5,
    )


@dataclass(frozen=True, kw_only=True)
class FloorPatch:
    """A rectangle of floor with its own friction coefficient, in the world frame of the trace (ISO 8855: its X_m, Y_m)."""

    x_m: tuple[float, float] = decl(doc="[X_min, X_max] of the patch [m], the world frame's (the run starts at the origin, heading +X).")
    y_m: tuple[float, float] = decl(doc="[Y_min, Y_max] of the patch [m] (ISO 8855: Y to the left of the start heading).")
    mu: float = decl(
        doc="The friction coefficient of a friction-limited tyre on this patch (0.01 to 5), in place of its tyre.mu.", ge=0.01, le=5.0
    )

    def check(self):
        return [
            ((f,), list(v), "must be [min, max] with min < max")
            for f, v in (("x_m", self.x_m), ("y_m", self.y_m))
            if not (len(v) == 2 and v[0] < v[1])
        ]


@dataclass(frozen=True, kw_only=True)
class Floor:
    """The floor under a vehicle: patches with their own friction (split-mu, a dusty aisle); elsewhere each tyre's mu."""

    patches: tuple[FloorPatch, ...] = decl(
        (), doc="Rectangles with their own mu (`[[floor.patches]]`); the first that holds a contact point applies.", max_items=64
    )


def has_slip(tyre) -> bool:
    """Whether the tyre models longitudinal slip (its wheel's spin a state of the analytic engine)."""
    return getattr(tyre, "slip_stiffness_N", None) is not None


def tyre_note(units) -> str | None:
    """A line for the user where a unit has a friction-limited tyre without longitudinal slip: what is not friction-limited."""
    rolling = [u.name for u in units if u.tyre is not None and u.tyre.model != "linear" and not has_slip(u.tyre)]
    if not rolling:
        return None
    return (
        f"note: friction-limited tyres on {', '.join(rolling)}: their side forces are friction-limited, their traction and braking "
        "are not (no tyre.slip_stiffness_N: the wheels roll without slip): docs/limits.md"
    )
