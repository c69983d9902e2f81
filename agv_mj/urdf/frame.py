"""The vehicle frame of an imported robot, found from its wheels (not from the root link).

x lies along the common normal of the fixed wheels' axles (the only direction
such a vehicle can roll), turned to the side of the root link's x; where no
wheel fixes a direction (only steered wheels and casters) the root link's x is
kept. The origin is the mass centre's ground projection. A URDF's rounding
(``rpy="0 0 1.57"`` for pi/2) thus leaves no trace: the axles of a car whose
root link is turned by 0.8 mrad come out exactly collinear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SNAP_RAD = 1e-3  # spreads below this between axles are rounding, reported and removed


@dataclass(frozen=True)
class VehicleFrame:
    yaw_rad: float  # angle of the vehicle's x from the root link's x, about z
    origin: np.ndarray  # mass centre's x, y and the ground's z, in the root frame

    @property
    def R(self) -> np.ndarray:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def point(self, p_root) -> np.ndarray:
        """A root-frame point in the vehicle frame (z above the ground)."""
        return self.R.T @ (np.asarray(p_root, dtype=float) - self.origin)

    def direction(self, a_root) -> np.ndarray:
        return self.R.T @ np.asarray(a_root, dtype=float)


def horizontal(a) -> np.ndarray:
    h = np.array([a[0], a[1], 0.0])
    return h / np.linalg.norm(h)


def vehicle_frame(fixed_axes, cg, ground: float) -> tuple[VehicleFrame, list[str]]:
    """The frame, and what was decided on the way (for the assumptions)."""
    notes = []
    origin = np.array([cg[0], cg[1], ground])
    if not fixed_axes:
        notes.append("no fixed-axle wheel fixes the vehicle's heading: x is the root link's x")
        return VehicleFrame(0.0, origin), notes
    ref = horizontal(fixed_axes[0])
    axes = [horizontal(a) * (1.0 if np.dot(horizontal(a), ref) >= 0 else -1.0) for a in fixed_axes]
    mean = np.mean(axes, axis=0)
    mean /= np.linalg.norm(mean)
    spread = max(math.acos(min(1.0, float(np.dot(a, mean)))) for a in axes)
    normal = np.array([mean[1], -mean[0]])  # axle direction turned by -90 degrees
    if normal[0] < -1e-9 or (abs(normal[0]) <= 1e-9 and normal[1] < 0):
        normal = -normal
    yaw = math.atan2(normal[1], normal[0])
    if yaw != 0.0:
        what = "rounding in the URDF (such as 1.57 for pi/2)" if abs(yaw) < SNAP_RAD else "the root link's x is not the rolling direction"
        notes.append(f"vehicle x along the common normal of the fixed wheels' axles, {yaw * 1e3:.4g} mrad from the root link's x ({what})")
    if spread > 1e-9:
        notes.append(
            f"fixed wheels' axles taken as parallel to their mean, the largest deviation {spread * 1e3:.3g} mrad"
            + (" (rounding)" if spread < SNAP_RAD else "")
        )
    return VehicleFrame(yaw, origin), notes
