"""Inverse dynamics: the steering angles and motor currents that realise a desired body motion.

The vehicle's motion is described by the motion of a *tracked point* P and
the yaw rate. With fixed driving wheels P is on their axle (x = the wheels'
mean x, y = 0): it cannot move sideways, and the body's side speed at the
origin is ``v = -r x_P`` (thesis ch. 2.5, constraint 2 at the fixed wheels).
Without fixed wheels (all driving units steered) P is the origin. The
outputs the currents produce are ``y = (u, r)`` by default, ``(u)`` where
the driven wheels have no lateral lever (:func:`default_outputs`), or any
chosen subset of ``(u, v, r)``.

Steering angles come from inverse kinematics; the currents from the forward
model itself: the generalised accelerations are affine in the currents
(``a = a0 + B i``, the motor force is linear in its current), so
``C B i = y'_des - C a0`` is solved exactly when the drive has as many
independent currents as outputs (N_R = 0), and by least norm (minimum sum of
squared currents, optionally weighted ``sum w_k i_k^2``) when it has more
(N_R > 0: four driving-steering units). A request that the drive cannot
produce is refused naming the output.
"""

from __future__ import annotations

import numpy as np

from agv_mj.analytic import compiled, point
from agv_mj.analytic.model import IR, IU, IV, NBODY, Model
from agv_mj.errors import EngineError
from agv_mj.vehicle.kinematics import inverse_kinematics

# Singular values of the drive below this fraction of the largest are not used: no current is spent on a direction it barely reaches.
RCOND = 1e-3

OUTPUT_NAMES = {IU: "u' (longitudinal acceleration)", IV: "v' (lateral acceleration)", IR: "r' (yaw acceleration)"}


def default_outputs(model: Model) -> list[int]:
    """What the currents produce by default: the speed ``u``, and the yaw rate ``r`` where the driven wheels have a lateral lever.

    Side motion ``v`` is left to the steering (its force comes through the
    tyres): near straight running a current reaches it only through
    ``sin(delta)``, and asking it of the currents makes them fight each other.
    ``outputs = (IU, IV, IR)`` asks for it all (N_R = 1 on four driving-steering units).
    """
    drv = [u for u in model.spec.units if u.driven]
    ys = [u.wheel_centre_xy(0.0)[1] for u in drv]
    return [IU, IR] if ys and max(ys) - min(ys) > 1e-6 else [IU]


class InverseDynamics:
    """Inverse kinematics and dynamics of one vehicle on the analytic model (compiled where it is available)."""

    def __init__(self, model: Model, weights=None, outputs=None):
        self.model = model
        spec = model.spec
        self.cm = model.compiled if compiled.available() else None
        fixed = [u for u in spec.units if u.kind == "driving"]
        self.x_P = float(np.mean([u.position_m[0] for u in fixed])) if fixed else 0.0
        self.fixed = fixed
        self.outputs = list(outputs) if outputs is not None else default_outputs(model)
        self.driven = np.flatnonzero(model.arr.is_driven)
        self.names = model.names
        w = (
            np.ones(len(self.driven))
            if weights is None
            else np.asarray([weights.get(self.names[k], 1.0) for k in self.driven], dtype=float)
        )
        if np.any(w <= 0):
            raise EngineError("inverse dynamics: every current weight must be > 0")
        self.w_sqrt_inv = 1.0 / np.sqrt(w)

    @property
    def redundancy(self) -> int:
        """N_R: driven currents beyond the outputs they must produce."""
        return len(self.driven) - len(self.outputs)

    # ------------------------------------------------------------- kinematics

    def body_velocity(self, speed, yaw_rate, lateral=0.0):
        """``(u, v, r)`` at the body origin for P moving at ``speed`` forward and ``lateral`` sideways with yaw rate ``yaw_rate``."""
        if self.fixed and np.any(np.asarray(lateral) != 0):
            raise EngineError(
                f"inverse kinematics: the fixed wheels {', '.join(repr(u.name) for u in self.fixed)} cannot move "
                f"sideways: lateral speed {lateral!r} m/s of the tracked point cannot be realised"
            )
        return speed, lateral - yaw_rate * self.x_P, yaw_rate

    def check_realisable(self, u, v, r, tol=1e-9) -> None:
        """Refuse a body velocity that makes a fixed wheel slip sideways."""
        bad = [
            (x.name, v + r * x.wheel_centre_xy(0.0)[0])
            for x in self.fixed
            if abs(v + r * x.wheel_centre_xy(0.0)[0]) > tol * (1 + abs(u) + abs(v))
        ]
        if bad:
            what = ", ".join(f"{n!r} at {s:.3g} m/s" for n, s in bad)
            raise EngineError(
                f"inverse kinematics: the motion (u, v, r) = ({u:.4g}, {v:.4g}, {r:.4g}) makes the fixed wheels slip "
                f"sideways ({what}): a vehicle with fixed wheels cannot move sideways at their axle"
            )

    def kinematics(self, u, v, r) -> tuple[np.ndarray, np.ndarray]:
        """Steering angles and wheel speeds of every unit (one inverse-kinematics call)."""
        ik = inverse_kinematics(self.model.spec, u, v, r)
        steer = np.array([float(ik["steer_rad"].get(name, 0.0)) for name in self.names])
        return steer, np.array([float(ik["omega_radps"].get(name, 0.0)) for name in self.names])

    def steering(self, u, v, r) -> np.ndarray:
        """Commanded steering angle of every unit (0 for unsteered ones)."""
        return self.kinematics(u, v, r)[0]

    def speed_map(self, q, steer) -> np.ndarray:
        """``G`` with wheel spins ``omega = G (u, v, r)`` at state ``q`` and steering ``steer`` (pure rolling; exact: linear in the
        velocities).

        The columns are ``v_long / R`` of a unit speed along u, v and r with the unit rates held (as the model's
        contact kinematics: ``v_long = c (u - r p_y) + s (v + r p_x)``), written out: ``(c, s, c (-p_y) + s p_x) / R``.
        """
        a = self.model.arr
        qs = np.asarray(q, dtype=float)[None, NBODY : NBODY + self.model.nsw]
        psi = a.headings(np.asarray(steer, dtype=float)[None, :], qs)
        c, s = np.cos(psi), np.sin(psi)
        _, _, px, py = a.contact_points(c, s)
        return (np.stack([c, s, c * -py + s * px], axis=-1) / a.R[None, :, None])[0]

    # ---------------------------------------------------------------- dynamics

    def accelerations(self, q, steer, current) -> np.ndarray:
        """Generalised accelerations ``(u', v', p', r', psi''...)`` of the forward model."""
        if self.cm is not None:
            return point.outputs(self.cm, q, steer, current)[0]
        return self.model.evaluate(np.asarray(q, dtype=float)[None, :], np.asarray(steer)[None, :], np.asarray(current)[None, :])[0][0]

    def affine(self, q, steer) -> tuple[np.ndarray, np.ndarray]:
        """``a0`` (all currents 0) and ``B`` (per driven current) with ``a = a0 + B i``."""
        n = self.model.n
        # All currents 0, then one driven current at 1 A each.
        E = np.zeros((1 + len(self.driven), n))
        E[1 + np.arange(len(self.driven)), self.driven] = 1.0
        if self.cm is not None:
            acc = point.accelerations_for_currents(self.cm, q, steer, E)
        else:
            acc = np.array([self.accelerations(q, steer, e) for e in E])
        a0 = acc[0]
        return a0, (acc[1:] - a0).T

    def currents(self, q, steer, y_dot, *, strict: bool = True) -> np.ndarray:
        """Currents ``(n,)`` (0 on undriven units) that give the outputs the rates ``y_dot`` at state ``q``.

        Least norm (weighted) among the exact solutions; ``strict``: refuse
        when no current vector reaches ``y_dot``, else the least-squares
        currents (the controller's feedforward).
        """
        a0, B = self.affine(q, steer)
        rows = [o - IU for o in self.outputs]  # accelerations start at u' (index 0)
        CB = B[rows] * self.w_sqrt_inv
        rhs = np.asarray(y_dot, dtype=float) - a0[rows]
        z = np.linalg.pinv(CB, rcond=RCOND) @ rhs
        i_d = self.w_sqrt_inv * z
        if strict:
            resid = CB @ z - rhs
            scale = np.abs(rhs) + np.abs(CB).max(axis=1) * (np.abs(i_d).max() + 1.0) * 1e-9
            bad = [OUTPUT_NAMES[self.outputs[j]] for j in range(len(rows)) if abs(resid[j]) > 1e-6 * (scale[j] + 1e-9) + 1e-12]
            if bad:
                raise EngineError(
                    f"inverse dynamics: {', '.join(bad)} cannot be produced by the drive currents at these steering "
                    f"angles (the driven wheels' forces do not span it)"
                )
        out = np.zeros(self.model.n)
        out[self.driven] = i_d
        return out
