"""A path file as a reference motion: the ground track by arc length and the speed profile in time.

The track is tabulated every ``DS_M`` (exact on straights and arcs; a
clothoid's heading is exact, its position integrated by the trapezoid rule
at that spacing: an error below kappa' ds^2 / 12 per metre). Positions are in
the ground frame of the vehicle's start: the path starts at the origin along
x, where both engines start the vehicle at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.path import Arc, PathFile, Straight

DS_M = 1e-3


@dataclass(frozen=True)
class Track:
    """The path tabulated by arc length ``s``: position, heading, curvature and its derivative."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    kappa: np.ndarray
    dkappa: np.ndarray

    @property
    def length_m(self) -> float:
        return float(self.s[-1])

    def at(self, s):
        """``(x, y, heading, kappa, dkappa)`` at arc length ``s`` (clipped to the path)."""
        s = np.clip(s, 0.0, self.length_m)
        return tuple(np.interp(s, self.s, a) for a in (self.x, self.y, self.heading, self.kappa, self.dkappa))

    def nearest(self, x, y, s_guess: float, window_m: float = 0.5) -> tuple[float, float, float]:
        """``(s, signed cross-track error, path heading)`` of the point nearest to (x, y) within ``window_m`` of ``s_guess`` (left of the
        path positive).
        """
        i0, i1 = np.searchsorted(self.s, [s_guess - window_m, s_guess + window_m])
        i1 = max(i1, i0 + 2)
        xs, ys = self.x[i0:i1], self.y[i0:i1]
        k = int(np.argmin((xs - x) ** 2 + (ys - y) ** 2))
        # Refine on the segment to the better neighbour: project the point onto it.
        j = i0 + k
        best = None
        for a, b in ((j - 1, j), (j, j + 1)):
            if a < 0 or b >= len(self.s):
                continue
            ex, ey = self.x[b] - self.x[a], self.y[b] - self.y[a]
            L2 = ex * ex + ey * ey
            tpar = min(1.0, max(0.0, ((x - self.x[a]) * ex + (y - self.y[a]) * ey) / L2)) if L2 > 0 else 0.0
            px, py = self.x[a] + tpar * ex, self.y[a] + tpar * ey
            d2 = (x - px) ** 2 + (y - py) ** 2
            if best is None or d2 < best[0]:
                h = self.heading[a] + tpar * (self.heading[b] - self.heading[a])
                best = (d2, self.s[a] + tpar * (self.s[b] - self.s[a]), px, py, h)
        _, s, px, py, h = best
        e = -math.sin(h) * (x - px) + math.cos(h) * (y - py)
        return float(s), float(e), float(h)


def track_of(path: PathFile) -> Track:
    """Tabulate ``path`` every :data:`DS_M` from the origin along x (the vehicle's start)."""
    kappa0 = 0.0
    pieces = []
    for seg in path.segments:
        if isinstance(seg, Straight):
            L, k0, k1 = seg.length_m, 0.0, 0.0
        elif isinstance(seg, Arc):
            L = abs(seg.angle_rad) * seg.radius_m
            k0 = k1 = math.copysign(1.0 / seg.radius_m, seg.angle_rad)
        else:
            L, k0, k1 = seg.length_m, kappa0, seg.curvature_end_per_m
        pieces.append((L, k0, k1))
        kappa0 = k1
    s_list, kap, dkap = [np.zeros(1)], [np.array([pieces[0][1]])], [np.array([(pieces[0][2] - pieces[0][1]) / pieces[0][0]])]
    s0 = 0.0
    for L, k0, k1 in pieces:
        n = max(2, int(math.ceil(L / DS_M)))
        u = np.linspace(0.0, 1.0, n + 1)[1:]
        s_list.append(s0 + u * L)
        kap.append(k0 + (k1 - k0) * u)
        dkap.append(np.full(n, (k1 - k0) / L))
        s0 += L
    s = np.concatenate(s_list)
    kappa = np.concatenate(kap)
    dkappa = np.concatenate(dkap)
    # Heading: the exact integral of the piecewise linear curvature (trapezoid is exact for linear kappa).
    ds = np.diff(s)
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)])
    # Position: integrate (cos, sin) of the heading; exact for straights and arcs by chords.
    dh = np.diff(heading)
    mid = 0.5 * (heading[1:] + heading[:-1])
    chord = np.where(np.abs(dh) > 1e-12, 2.0 * np.sin(0.5 * dh) / np.where(np.abs(dh) > 1e-12, dh, 1.0), 1.0) * ds
    x = np.concatenate([[0.0], np.cumsum(chord * np.cos(mid))])
    y = np.concatenate([[0.0], np.cumsum(chord * np.sin(mid))])
    return Track(s, x, y, heading, kappa, dkappa)


@dataclass(frozen=True)
class Phase:
    t0: float
    t1: float
    s0: float
    v0: float
    a: float


class SpeedPlan:
    """Arc length, speed and acceleration in time: trapezoids between rests, a wait at each stop."""

    def __init__(self, path: PathFile, cruise_mps: float | None = None):
        v = cruise_mps if cruise_mps is not None else path.speed.cruise_mps
        acc = path.speed.accel_mps2
        ends = [st.at_m for st in path.stops] + [path.length_m]
        waits = [st.wait_s for st in path.stops] + [0.0]
        phases, t, s = [], 0.0, 0.0
        for end, wait in zip(ends, waits):
            L = end - s
            vp = min(v, math.sqrt(acc * L))  # the peak: a triangle when the piece is short
            if vp > 0:  # a piece too short for any speed (L or acc L below the doubles) takes no time
                ta = vp / acc
                tc = (L - vp * ta) / vp
                phases.append(Phase(t, t + ta, s, 0.0, acc))
                phases.append(Phase(t + ta, t + ta + tc, s + 0.5 * vp * ta, vp, 0.0))
                phases.append(Phase(t + ta + tc, t + 2 * ta + tc, end - 0.5 * vp * ta, vp, -acc))
                t += 2 * ta + tc
            if wait > 0:
                phases.append(Phase(t, t + wait, end, 0.0, 0.0))
                t += wait
            s = end
        self.phases = phases
        self.duration_s = t
        self.cruise_mps = v

    def at(self, t: float) -> tuple[float, float, float]:
        """``(s, speed, acceleration)`` at time ``t`` (at rest at the end after the last phase)."""
        for p in self.phases:
            if t < p.t1:
                tau = max(0.0, t - p.t0)
                return p.s0 + p.v0 * tau + 0.5 * p.a * tau * tau, p.v0 + p.a * tau, p.a
        last = self.phases[-1]
        tau = last.t1 - last.t0
        return last.s0 + last.v0 * tau + 0.5 * last.a * tau * tau, 0.0, 0.0

    def at_times(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` at every time of ``t`` (the same arithmetic, element by element)."""
        t = np.asarray(t, dtype=float)
        t1 = np.array([p.t1 for p in self.phases])
        k = np.searchsorted(t1, t, side="right")  # the first phase with t < t1
        inside = k < len(self.phases)
        kk = np.minimum(k, len(self.phases) - 1)
        t0, s0, v0, a = (np.array([getattr(p, f) for p in self.phases])[kk] for f in ("t0", "s0", "v0", "a"))
        tau = np.where(inside, np.maximum(0.0, t - t0), t1[kk] - t0)
        s = s0 + v0 * tau + 0.5 * a * tau * tau
        return s, np.where(inside, v0 + a * tau, 0.0), np.where(inside, a, 0.0)


@dataclass(frozen=True)
class Reference:
    """The reference motion of the tracked point: pose, speed, yaw rate and their rates at time ``t``."""

    track: Track
    plan: SpeedPlan

    @property
    def duration_s(self) -> float:
        return self.plan.duration_s

    def at(self, t: float) -> dict:
        s, v, a = self.plan.at(t)
        x, y, h, k, dk = self.track.at(s)
        return {
            "s": s,
            "x": float(x),
            "y": float(y),
            "heading": float(h),
            "speed": v,
            "accel": a,
            "yaw_rate": v * float(k),
            "yaw_accel": a * float(k) + v * v * float(dk),
        }

    def samples(self, t: np.ndarray) -> dict:
        """:meth:`at` at every time of ``t``: arrays of the same keys."""
        s, v, a = self.plan.at_times(t)
        x, y, h, k, dk = self.track.at(s)
        return {"s": s, "x": x, "y": y, "heading": h, "speed": v, "accel": a, "yaw_rate": v * k, "yaw_accel": a * k + v * v * dk}


SETTLE_S = 2.0  # a tracked run goes on this long after the reference comes to rest
MAX_TICKS = 1_000_000  # control periods of one run (10^4 s at 100 Hz): its arrays and its minutes stay bounded


def check_length(timed: Reference | SpeedPlan, T: float) -> None:
    """Refuse a run of more than :data:`MAX_TICKS` control periods of ``T``: ``timed`` is the reference or, before its path is
    tabulated, its speed plan."""
    k_end = int(round((timed.duration_s + SETTLE_S) / T))
    if k_end > MAX_TICKS:
        raise EngineError(
            f"the path takes {timed.duration_s:.4g} s at this speed profile: {k_end:.3g} control periods, at most {MAX_TICKS:g}; "
            "raise the speed or the acceleration, or shorten the path"
        )


def reference_of(path: PathFile, cruise_mps: float | None = None, *, period_s: float | None = None) -> Reference:
    """The reference of ``path`` at ``cruise_mps`` (None: the path's own); with the control period ``period_s``, an endless run is
    refused (:func:`check_length`) before the path is tabulated."""
    plan = SpeedPlan(path, cruise_mps)
    if period_s is not None:
        check_length(plan, period_s)
    return Reference(track_of(path), plan)


def load_path(file) -> PathFile:
    """Read and check a path file (raises :class:`~agv_mj.errors.SpecError`, one line per problem)."""
    from agv_mj.formats.files import read_toml
    from agv_mj.formats.validate import parse

    return parse(PathFile, read_toml(file), str(file))
