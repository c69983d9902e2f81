"""Wheel lift and tip-over in a run: which wheels carried no load, and whether the vehicle would roll past its support polygon.

From a trace of either engine (the same columns): the ground forces the
wheels carry in the plane give the mass centre's acceleration
(``m a = sum F``: the ground's are the only horizontal forces on the
vehicle), and with it the point where the floor must push for the vehicle to
stay on its wheels, the demanded centre of pressure (a rigid vehicle's zero
moment point):

    x_p = -h_g a_x / g,   y_p = -(h_g a_y + (m_s / m) h_s g sin(phi)) / g

in the body frame, whose origin is the mass centre (``vehicle/loads.py``:
the statics put it there; appendix C's load transfer is the same balance).
The vehicle tips when that point leaves the support polygon (the convex hull
of the wheels' contact points at their headings): LIMITS' rigid-vehicle rule,
sideways at ``a_y = g (t / 2) / h``. The margin is the point's signed
distance to the polygon's edge (positive inside). A wheel whose normal load
is 0 has lifted (the engines' laws never push a wheel into the floor: the
analytic load transfer clamps at 0, MuJoCo's contact carries none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle.prepared import PreparedVehicle

SIDES = {(1, 0): "front", (-1, 0): "rear", (0, 1): "left", (0, -1): "right"}


@dataclass(frozen=True, kw_only=True)
class SupportReport:
    time_s: np.ndarray
    centre_of_pressure_m: np.ndarray  # (k, 2) body frame, the demanded one
    margin_m: np.ndarray  # (k,) signed distance of the centre of pressure to the support polygon's edge, positive inside
    lifted: dict  # unit -> [(t_start, t_end), ...] where its normal load was 0
    tip_over_s: float | None  # the first time the centre of pressure left the polygon
    tip_side: str | None  # front, rear, left or right: the way it would tip

    def lines(self) -> list[str]:
        """What a user reads after a run."""
        out = []
        k = int(np.argmin(self.margin_m))
        if self.tip_over_s is not None:
            out.append(
                f"tip-over at t = {self.tip_over_s:.4g} s: the resultant of gravity and inertia leaves the support polygon "
                f"to the {self.tip_side} (by up to {-self.margin_m[k]:.3g} m at t = {self.time_s[k]:.4g} s)"
            )
        else:
            out.append(f"stability margin: at least {self.margin_m[k]:.3g} m inside the support polygon (t = {self.time_s[k]:.4g} s)")
        for name, spans in self.lifted.items():
            what = ", ".join(f"{a:.4g}-{b:.4g} s" for a, b in spans)
            out.append(f"wheel lift: {name} carried no load at {what}")
        return out


def hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of ``(n, 2)`` points, counter-clockwise (Andrew's monotone chain)."""
    p = sorted(map(tuple, np.round(points, 15)))
    if len(p) <= 2:
        return np.array(p)

    def half(seq):
        out = []
        for q in seq:
            while len(out) >= 2 and (out[-1][0] - out[-2][0]) * (q[1] - out[-2][1]) - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0]) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(reversed(p))
    return np.array(lower[:-1] + upper[:-1])


def signed_distance(points: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances of ``points`` ``(k, 2)`` to the edge of the convex polygon ``poly`` (counter-clockwise), positive inside, and each one's
    outward normal of the nearest edge ``(k, 2)``. A polygon of fewer than 3 corners (a line of wheels) has no inside."""
    points = np.atleast_2d(points)
    ends = [(poly[0], poly[-1])] if len(poly) < 3 else list(zip(poly, np.roll(poly, -1, axis=0)))
    best = np.full(len(points), np.inf)
    normal = np.zeros((len(points), 2))
    outside = np.full(len(points), len(poly) < 3)
    for a, b in ends:
        e = b - a
        L2 = float(np.dot(e, e))
        t = np.clip((points - a) @ e / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(points))
        d_vec = points - (a + t[:, None] * e)
        d = np.hypot(d_vec[:, 0], d_vec[:, 1])
        if len(poly) < 3:
            n = d_vec / np.maximum(d, 1e-300)[:, None]
        else:
            n = np.broadcast_to(np.array([e[1], -e[0]]) / np.sqrt(L2), points.shape)  # outward, counter-clockwise
            outside |= (points - a) @ n[0] > 0
        closer = d < best
        best = np.where(closer, d, best)
        normal[closer] = n[closer]
    return np.where(outside, -best, best), normal


def support_report(vehicle: PreparedVehicle, trace) -> SupportReport:
    """Lift and tip-over of a run's trace (either engine)."""
    spec, arr = vehicle.spec, vehicle.arrays
    b = spec.body
    col = lambda unit, c: np.asarray(trace[f"{unit}.{c}"], dtype=float)  # noqa: E731
    names = vehicle.names
    psi = np.stack([col(u, "steer_rad") for u in names], axis=1)
    c, s = np.cos(psi), np.sin(psi)
    _, _, px, py = arr.contact_points(c, s)
    F_long = np.stack([col(u, "F_long_N") for u in names], axis=1)
    F_lat = np.stack([col(u, "F_lat_N") for u in names], axis=1)
    Fx, Fy = np.sum(c * F_long - s * F_lat, axis=1), np.sum(s * F_long + c * F_lat, axis=1)
    a_x, a_y = Fx / b.mass_kg, Fy / b.mass_kg
    roll = np.asarray(trace["roll_rad"], dtype=float)
    cop = (
        -np.stack(
            [
                b.cg_height_m * a_x,
                b.cg_height_m * a_y + b.sprung_mass_kg / b.mass_kg * b.sprung_cg_above_roll_axis_m * GRAVITY_MPS2 * np.sin(roll),
            ],
            axis=1,
        )
        / GRAVITY_MPS2
    )
    t = np.asarray(trace["time_s"], dtype=float)
    margin, normals = np.empty(len(t)), np.zeros((len(t), 2))
    # One polygon per distinct set of contact points (fixed wheels: one for the whole run).
    corners = np.round(np.stack([px, py], axis=2).reshape(len(t), -1), 12)
    shapes, which = np.unique(corners, axis=0, return_inverse=True)
    for j, row in enumerate(shapes):
        k = np.flatnonzero(which.reshape(-1) == j)
        margin[k], normals[k] = signed_distance(cop[k], hull(row.reshape(-1, 2)))
    tipped = np.flatnonzero(margin < 0)
    side = None
    if len(tipped):
        nx, ny = normals[tipped[0]]
        side = SIDES[(int(np.sign(nx)), 0) if abs(nx) >= abs(ny) else (0, int(np.sign(ny)))]
    lifted = {}
    for u in names:
        off = col(u, "F_z_N") <= 0.0
        if off.any():
            edges = np.flatnonzero(np.diff(np.concatenate([[0], off.astype(int), [0]])))
            lifted[u] = [(float(t[i]), float(t[j - 1])) for i, j in zip(edges[::2], edges[1::2])]
    return SupportReport(
        time_s=t,
        centre_of_pressure_m=cop,
        margin_m=margin,
        lifted=lifted,
        tip_over_s=float(t[tipped[0]]) if len(tipped) else None,
        tip_side=side,
    )
