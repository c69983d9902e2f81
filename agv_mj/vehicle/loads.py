"""Normal loads F_z per wheel unit (thesis appendix C), in the ISO 8855 body frame.

Geometry: loads are computed for the *nominal* contact points — steering at 0,
casters trailing straight back — directly below each wheel centre.

Equilibrium of the rigid vehicle on flat ground, taking moments about the
ground point below the mass centre (derived from r x F, signs for ISO 8855)::

    sum F_i           = m g
    sum F_i * x_i     = -m a_x h_g
    sum F_i * y_i     = -m a_y h_g - m_s g h_s sin(phi)

(``a_x``, ``a_y``: body-frame acceleration of the mass centre; ``phi``: roll
angle of the sprung mass, positive about +x, i.e. leaning right.) Written as
``G @ F = b`` with ``G = [1; x; y]`` (3 x n).

Static determinacy follows the thesis's rule (app. C, case 3): a layout is
determinate with at most three non-collinear contacts, or with four contacts
on exactly two axles of two (case 1, where each axle load splits by the lever
rule). Otherwise the designer must state per-unit shares. Load *transfer*
(``dynamic``) is distributed with the minimum-norm solution of ``G dF = db``,
which is exact for determinate layouts and, for the others, is the answer of
equal vertical stiffness at every contact under a rigid body (the solution is
affine in x and y).
"""

from __future__ import annotations

import numpy as np

from agv_mj.errors import Problem
from agv_mj.formats.validate import did_you_mean
from agv_mj.formats.vehicle import GRAVITY_MPS2, VehicleSpec

_SHARE_SUM_TOL = 1e-6
NEGATIVE_LOAD_TOL_N = 1e-9  # below this a static load is taken as 0 (rounding), beyond it refused


def contact_points(spec: VehicleSpec) -> np.ndarray:
    """Nominal contact points (x, y) in the body frame, shape ``(n, 2)``."""
    return np.array([u.wheel_centre_xy(0.0) for u in spec.units], dtype=float)


def support_matrix(spec: VehicleSpec) -> np.ndarray:
    """``G = [1; x; y]`` of the nominal contact points, shape ``(3, n)``."""
    p = contact_points(spec)
    return np.vstack([np.ones(len(p)), p[:, 0], p[:, 1]])


def axles(spec: VehicleSpec, tol: float = 1e-9) -> list[list[int]]:
    """Groups of unit indices whose nominal contacts share one x (one wheel axis)."""
    xs = contact_points(spec)[:, 0]
    groups: list[list[int]] = []
    for i in np.argsort(xs, kind="stable"):
        if groups and abs(xs[groups[-1][0]] - xs[i]) <= tol:
            groups[-1].append(int(i))
        else:
            groups.append([int(i)])
    return groups


def is_statically_indeterminate(spec: VehicleSpec) -> bool:
    """The thesis's appendix-C criterion (see module docstring)."""
    n = len(spec.units)
    if n <= 3:
        return False
    ax = axles(spec)
    return not (n == 4 and len(ax) == 2 and all(len(a) == 2 for a in ax))


def _solve(G: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Minimum-norm solution of ``G F = b`` (exact when G is square and regular)."""
    return np.linalg.pinv(G) @ b


def static_loads(spec: VehicleSpec) -> np.ndarray:
    """F_z per unit at rest [N], shape ``(n,)``, by the spec's load model."""
    n = len(spec.units)
    W = spec.weight_N
    if spec.load.model == "equal":
        return np.full(n, W / n)
    if spec.load.shares:
        return W * np.asarray([float(spec.load.shares[u.name]) for u in spec.units])
    F = _solve(support_matrix(spec), np.array([W, 0.0, 0.0]))
    # Rounding leaves an unloaded wheel at a few 1e-13 N either side of 0: that is 0.
    # A real negative load (mass centre outside the support) is refused by check_supported.
    return np.where(np.abs(F) < NEGATIVE_LOAD_TOL_N, 0.0, F)


def transfer_matrix(spec: VehicleSpec) -> np.ndarray:
    """``P`` with ``dF = P @ [m a_x h_g, m a_y h_g + m_s g h_s sin(phi)]``, shape ``(n, 2)``."""
    Gp = np.linalg.pinv(support_matrix(spec))
    return -Gp[:, 1:3]


def dynamic_loads(spec: VehicleSpec, a_x, a_y, roll_rad=0.0, *, clamp: bool = True) -> np.ndarray:
    """F_z with load transfer, broadcast over a batch.

    ``a_x``, ``a_y``, ``roll_rad``: arrays of one shape ``S`` (or scalars);
    returns shape ``S + (n,)``. With ``clamp`` a lifted wheel carries 0, never
    a negative load (the remainder is not redistributed; see docs/model.md).
    """
    return transferred_loads(spec, static_loads(spec), transfer_matrix(spec), a_x, a_y, roll_rad, clamp=clamp)


def transferred_loads(spec: VehicleSpec, F_static, P, a_x, a_y, roll_rad=0.0, *, clamp: bool = True) -> np.ndarray:
    """:func:`dynamic_loads` with the static loads and :func:`transfer_matrix` given (hot path)."""
    b = spec.body
    a_x, a_y, roll = np.broadcast_arrays(np.asarray(a_x, float), np.asarray(a_y, float), np.asarray(roll_rad, float))
    mx = b.mass_kg * a_x * b.cg_height_m
    my = b.mass_kg * a_y * b.cg_height_m + b.sprung_mass_kg * GRAVITY_MPS2 * b.sprung_cg_above_roll_axis_m * np.sin(roll)
    F = F_static + mx[..., None] * P[:, 0] + my[..., None] * P[:, 1]
    return np.maximum(F, 0.0) if clamp else F


def moment_residual(spec: VehicleSpec) -> np.ndarray:
    """``G F - b`` of the static loads: (force [N], pitch [N m], roll [N m]).

    Non-zero when an assumption (``equal`` loads, explicit shares) does not
    balance the weight about the mass centre; ``describe`` reports it.
    """
    return support_matrix(spec) @ static_loads(spec) - np.array([spec.weight_N, 0.0, 0.0])


def check_load_model(spec: VehicleSpec, file: str) -> list[Problem]:
    """Shares name every unit once and sum to 1; an indeterminate layout needs them for statics."""
    problems: list[Problem] = []
    model, shares = spec.load.model, spec.load.shares
    names = [u.name for u in spec.units]
    if shares:
        if model == "equal":
            problems.append(
                Problem(
                    file,
                    "load.shares",
                    None,
                    "shares are used by the static and dynamic models only",
                    choices=("static", "dynamic"),
                    hint="set load.model or remove load.shares",
                )
            )
        for k in shares:
            if k not in names:
                problems.append(Problem(file, f"load.shares.{k}", None, "names no unit", choices=tuple(names), hint=did_you_mean(k, names)))
        missing = [n for n in names if n not in shares]
        if missing:
            problems.append(Problem(file, "load.shares", None, f"has no share for {', '.join(missing)}; give every unit a share"))
        if not problems:
            total = sum(shares.values())
            if abs(total - 1.0) > _SHARE_SUM_TOL:
                problems.append(Problem(file, "load.shares", None, f"shares sum to {total:.6g}; they must sum to 1"))
    if model in ("static", "dynamic") and not shares and is_statically_indeterminate(spec):
        problems.append(
            Problem(
                file,
                "load.shares",
                None,
                f"is required: this layout of {len(names)} units on {len(axles(spec))} wheel axes is statically indeterminate "
                "(thesis app. C), so statics cannot split the weight",
                hint='give load.shares = { <unit> = <fraction>, ... } summing to 1, or use load.model = "equal"',
            )
        )
    return problems


def check_supported(spec: VehicleSpec, file: str) -> list[Problem]:
    """The contacts must hold the body up: not collinear, no negative static load."""
    G = support_matrix(spec)
    if np.linalg.matrix_rank(G, tol=1e-9) < 3:
        return [
            Problem(
                file,
                "units",
                None,
                f"the {len(spec.units)} contact points are collinear (or fewer than 3): the vehicle cannot stand; add "
                f"a support off that line",
            )
        ]
    F = static_loads(spec)
    out = []
    for u, f in zip(spec.units, F):
        if f < -NEGATIVE_LOAD_TOL_N:
            out.append(
                Problem(
                    file,
                    f"load ({u.name})",
                    round(float(f), 6),
                    "static load is negative: the mass centre lies outside the support polygon",
                    hint="check positions; the body frame origin is below the mass centre",
                )
            )
    return out
