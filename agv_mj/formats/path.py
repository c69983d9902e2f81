"""The path file: the ground track a vehicle should follow and the speed along it.

::

    [path]
    name = "circle_2m"         # the path starts where the vehicle stands, along its x axis
    [[segments]]
    type = "arc"
    radius_m = 2.0
    angle_rad = 6.283185307179586   # positive: turning left
    [speed]
    cruise_mps = 0.1
    accel_mps2 = 0.05

Segments join tangentially: ``straight`` (a length), ``arc`` (a radius and a
signed angle), ``clothoid`` (a length over which the curvature changes
linearly to ``curvature_end_per_m``). The speed profile rises from rest at
``accel_mps2``, cruises, and brakes to rest at the end; each ``[[stops]]``
entry brings the vehicle to rest at that arc length for ``wait_s``.
``agv-mj track --speed V`` scales the profile to a cruise speed of V.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar

from agv_mj.formats.declare import Tagged, decl, register_tagged


@dataclass(frozen=True, kw_only=True)
class Straight:
    TAG: ClassVar[str] = "straight"
    type: ClassVar[str] = "straight"
    length_m: float = decl(doc="Length (1 mm to 10 km).", ge=1e-3, le=1e4)


@dataclass(frozen=True, kw_only=True)
class Arc:
    TAG: ClassVar[str] = "arc"
    type: ClassVar[str] = "arc"
    radius_m: float = decl(doc="Radius.", gt=1e-3, le=1e4)
    angle_rad: float = decl(doc="Turned angle: positive to the left, negative to the right.", ge=-100.0, le=100.0)

    def check(self):
        return [(("angle_rad",), self.angle_rad, "must not be 0")] if self.angle_rad == 0 else []


@dataclass(frozen=True, kw_only=True)
class Clothoid:
    TAG: ClassVar[str] = "clothoid"
    type: ClassVar[str] = "clothoid"
    length_m: float = decl(doc="Length over which the curvature changes linearly (1 mm to 10 km).", ge=1e-3, le=1e4)
    curvature_end_per_m: float = decl(doc="Curvature at the end (the start's is the previous segment's end).", ge=-1e3, le=1e3)


Segment = register_tagged(
    Annotated[Straight | Arc | Clothoid, Tagged("type", "One piece of the path, joined tangentially to the previous one.")]
)


@dataclass(frozen=True, kw_only=True)
class Stop:
    at_m: float = decl(doc="Arc length where the vehicle comes to rest.", gt=0)
    wait_s: float = decl(1.0, doc="How long it stays at rest.", ge=0, le=1e4)


@dataclass(frozen=True, kw_only=True)
class SpeedProfile:
    cruise_mps: float = decl(doc="Cruise speed (1 mm/s to 100 m/s).", ge=1e-3, le=100.0)
    accel_mps2: float = decl(
        0.05, doc="Acceleration and braking (the speed is a trapezoid in time between rests; 1 mm/s^2 to 100 m/s^2).", ge=1e-3, le=100.0
    )


@dataclass(frozen=True, kw_only=True)
class PathHeader:
    name: str = decl(doc="Path name.")
    description: str = decl("", doc="What the path tests.")


@dataclass(frozen=True, kw_only=True)
class PathFile:
    """A path file."""

    path: PathHeader = decl(doc="Name and start.")
    segments: tuple[Segment, ...] = decl(doc="The pieces, in order.", min_items=1, max_items=1000)
    speed: SpeedProfile = decl(doc="The speed along the path.")
    stops: tuple[Stop, ...] = decl((), doc="Rests along the way.", max_items=100)

    @property
    def length_m(self) -> float:
        return sum(abs(s.angle_rad) * s.radius_m if isinstance(s, Arc) else s.length_m for s in self.segments)

    def check(self):
        out, L = [], self.length_m
        at = [s.at_m for s in self.stops]
        for i, a in enumerate(at):
            if a >= L:
                out.append((("stops", i, "at_m"), a, f"must lie before the path's end at {L:.4g} m"))
            if i and a <= at[i - 1]:
                out.append((("stops", i, "at_m"), a, "must be beyond the previous stop"))
        return out
