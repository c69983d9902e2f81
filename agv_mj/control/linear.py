"""The linearised model at an operating point, and the tracking loop's closed-loop eigenvalues.

:func:`linearise` gives ``dq' = A dq + B di`` of the analytic model at
``(q0, steer, current)``: ``A`` by central differences of the right-hand
side (steps ``h_j = 1e-6 (1 + |q_j|)``, error O(h^2)), ``B`` exactly (the
right-hand side is affine in the currents, so one difference is exact).
``tests/test_control.py`` holds both against the closed-form linear
single-track model.

:func:`closed_loop_eigenvalues` linearises the whole discrete loop (plant
over one control period, controller, integrators) about straight running at
cruise speed, the pose measured from the moving reference; the eigenvalues
``mu`` of its map are returned as ``log(mu) / T`` (continuous-time
equivalents: negative real parts are stable; 0 for a mode the loop neither
sees nor moves, such as two wheels' integrals pushing against each other on
one line).
"""

from __future__ import annotations

import math

import numpy as np

from agv_mj.analytic import compiled, point
from agv_mj.analytic.model import IP, IPHI, IR, IU, IV, IX, NBODY, Model
from agv_mj.control.inverse import InverseDynamics
from agv_mj.control.reference import reference_of
from agv_mj.control.tracker import Gains, Tracker
from agv_mj.engines.analytic import AnalyticPlant
from agv_mj.formats.path import PathFile


def rhs_of(model: Model):
    cm = model.compiled if compiled.available() else None

    def f(q, steer, current):
        if cm is not None:
            return point.rhs(cm, q, steer, current)
        return model.rhs(np.asarray(q, dtype=float)[None, :], np.asarray(steer)[None, :], np.asarray(current)[None, :])[0]

    return f


def linearise(model: Model, q0, steer, current) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)``: state Jacobian by central differences, input Jacobian exact (affine in the currents; undriven columns 0)."""
    f = rhs_of(model)
    q0 = np.asarray(q0, dtype=float)
    n = len(q0)
    A = np.empty((n, n))
    for j in range(n):
        h = 1e-6 * (1.0 + abs(q0[j]))
        qp, qm = q0.copy(), q0.copy()
        qp[j] += h
        qm[j] -= h
        A[:, j] = (f(qp, steer, current) - f(qm, steer, current)) / (2 * h)
    f0 = f(q0, steer, current)
    B = np.zeros((n, model.n))
    for k in np.flatnonzero(model.arr.is_driven):
        c = np.array(current, dtype=float)
        c[k] += 1.0
        B[:, k] = f(q0, steer, c) - f0
    return A, B


def cruise_point(model: Model, speed_mps: float):
    """Straight running at ``speed_mps``: ``(q0, steer, current)`` with the currents that hold the speed (inverse dynamics, zero
    acceleration).
    """
    inv = InverseDynamics(model)
    q = model.initial_state()
    u, v, r = inv.body_velocity(speed_mps, 0.0)
    q[IU], q[IV], q[IR] = u, v, r
    a = model.arr
    steer = inv.steering(u, v, r)
    for j, i in enumerate(a.sw_idx):  # free casters trail their joints' velocity; servo-steered wheels at the commanded angle
        q[NBODY + j] = math.atan2(v + r * a.ax[i], u - r * a.ay[i]) if a.is_caster[i] else steer[i]
    current = inv.currents(q, steer, np.zeros(len(inv.outputs)))
    return q, steer, current


def straight_path(length_m: float, cruise_mps: float) -> PathFile:
    from agv_mj.formats.path import PathHeader, SpeedProfile, Straight

    return PathFile(
        path=PathHeader(name="straight"), segments=(Straight(length_m=length_m),), speed=SpeedProfile(cruise_mps=cruise_mps, accel_mps2=1.0)
    )


def closed_loop_eigenvalues(model: Model, speed_mps: float, gains: Gains = Gains()) -> np.ndarray:
    """Continuous-time equivalents of the closed loop's eigenvalues about straight running at ``speed_mps``, sorted by real part (largest
    first).
    """
    T = 1.0 / gains.rate_hz
    t0 = math.ceil(speed_mps / 1.0 / T + 10) * T  # in the cruise phase
    # Long enough to cruise past t0 + T (braking takes speed^2 / accel): a longer path tabulates more and changes nothing.
    ref = reference_of(straight_path(speed_mps * (t0 + 2.0) + speed_mps**2 + 1.0, speed_mps))
    q0, steer0, _ = cruise_point(model, speed_mps)
    s0 = ref.at(t0)["s"]
    nq, n = model.nstate, model.n

    plant = AnalyticPlant(model.vehicle)
    ctl = Tracker(model, ref, gains)

    def step(z):
        """One control period from the loop state ``z = (q with X from the reference, wheel integrals, e_y integral)``."""
        q = z[:nq].copy()
        q[IX] += s0
        plant.q, plant.steer, plant.current = q, steer0.copy(), np.zeros(n)
        ctl.reset()
        ctl.integral = z[nq : nq + n].copy()
        ctl.e_y_int = float(z[-1])
        ctl.last_steer = steer0.copy()
        s, c = ctl(t0, plant.measure())
        plant.advance(s, c, T)
        out = np.concatenate([plant.q, ctl.integral, [ctl.e_y_int]])
        out[IX] -= ref.at(t0 + T)["s"]
        return out

    z0 = np.concatenate([q0, np.zeros(n), [0.0]])
    z0[IX] = 0.0
    # Left out: the integrals of undriven units, and roll below 4 DOF (never moves).
    frozen = {IPHI, IP} if model.spec.dof < 4 else set()
    keep = [j for j in range(len(z0)) if j not in frozen and not (nq <= j < nq + n and not model.arr.is_driven[j - nq])]
    J = np.zeros((len(keep), len(keep)))
    for col, j in enumerate(keep):
        h = 1e-7 * (1.0 + abs(z0[j]))
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        J[:, col] = ((step(zp) - step(zm)) / (2 * h))[keep]
    mu = np.linalg.eigvals(J)
    lam = np.log(mu.astype(complex)) / T
    return lam[np.argsort(-lam.real)]
