"""Path tracking as a Gymnasium environment, on either engine (``docs/control.md``, *Gymnasium*).

An episode starts at rest at the path's start and runs at the controller's
rate (100 Hz) until the reference has rested 2 s (truncated) or the tracked
point is more than ``diverged_m`` from its reference point (terminated).

* **Action** (``Box``, float64): every driven unit's motor current [A], then
  every steered unit's steering angle [rad], in the vehicle's unit order;
  bounded by the motors (``peak_current_A``, where the file gives none
  :data:`DEFAULT_PEAK_CURRENT_A`) and the units' ``steer_limits_rad``.
* **Observation** (``Box``, float64): the tracking errors of the tracked point
  in the body frame ``e_x, e_y`` [m] and the heading error ``e_theta`` [rad];
  the body velocities ``u, v`` [m/s], ``r`` [rad/s]; the reference's speed
  [m/s] and yaw rate [rad/s]; every unit's wheel spin [rad/s] and heading
  relative to the body [rad].
* **Reward**: ``-(|e| / 0.01 m) - energy_weight * E``: the distance from the
  reference point in centimetres, and the mechanical energy the motors drew
  in the step [J] (``K_T N I omega``, only where positive).

The plant is the engine's own (:func:`agv_mj.engines.plant`), built once and
reset between episodes. The shipped controller runs through the environment
as :class:`TrackerPolicy` (and gives the states of ``agv-mj track``, bit for
bit: ``tests/test_rl.py``).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agv_mj import engines
from agv_mj.analytic.model import IR, IU, IV, NBODY
from agv_mj.analytic.run import model_of
from agv_mj.control.reference import SETTLE_S, load_path, reference_of
from agv_mj.control.run import controller_vehicle
from agv_mj.control.tracker import Gains, Tracker
from agv_mj.formats.shipped import resolve
from agv_mj.vehicle.load import load_spec
from agv_mj.vehicle.prepared import prepare

DEFAULT_PEAK_CURRENT_A = 10.0  # a motor without a peak current in its file (the thesis gives none; ASSUMED)
ERROR_SCALE_M = 0.01


class PathTrackingEnv(gym.Env):
    """Follow a path with motor currents and steering angles (see module docstring)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        vehicle="concic3",
        path="circle_2m",
        *,
        speed_mps: float | None = None,
        engine: str = "analytic",
        energy_weight: float = 0.01,
        diverged_m: float = 1.0,
        gains: Gains = Gains(),
    ):
        self.vehicle = v = prepare(vehicle if not isinstance(vehicle, str) else load_spec(resolve(vehicle, "models")))
        self.reference = reference_of(load_path(resolve(path, "paths")) if isinstance(path, str) else path, speed_mps)
        self.engine, self.energy_weight, self.diverged_m = engine, float(energy_weight), float(diverged_m)
        self.plant = engines.plant(v, engine=engine)
        self.model = model_of(controller_vehicle(v))  # its rolling twin where the wheels slip (control/run.py)
        self.tracker = Tracker(self.model, self.reference, gains)  # the tracked point and the rate; its law is TrackerPolicy's
        self.dt = self.tracker.dt
        self.steps = int(round((self.reference.duration_s + SETTLE_S) / self.dt))
        a = v.arrays
        self.driven, self.steered = np.flatnonzero(a.is_driven), np.flatnonzero(a.is_steered)
        units = v.spec.units
        peak = [units[i].motor.peak_current_A or DEFAULT_PEAK_CURRENT_A for i in self.driven]
        lo = [-p for p in peak] + [units[i].steer_limits_rad[0] for i in self.steered]
        hi = list(peak) + [units[i].steer_limits_rad[1] for i in self.steered]
        self.action_space = spaces.Box(np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64), dtype=np.float64)
        n_obs = 8 + 2 * v.n
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float64)
        self._k_TN = a.K_T * a.N
        self.k = 0
        self.measurement = None

    # ------------------------------------------------------------ helpers

    def controls(self, action) -> tuple[np.ndarray, np.ndarray]:
        """Steering angles and currents ``(n,)`` of an action (clipped to the action space)."""
        action = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        n = self.vehicle.n
        current, steer = np.zeros(n), np.zeros(n)
        current[self.driven] = action[: len(self.driven)]
        steer[self.steered] = action[len(self.driven) :]
        return steer, current

    def action_of(self, steer: np.ndarray, current: np.ndarray) -> np.ndarray:
        return np.concatenate([current[self.driven], steer[self.steered]])

    def errors(self, q: np.ndarray, t: float) -> tuple[float, float, float, dict]:
        r = self.reference.at(t)
        return (*self.tracker.errors(q, r), r)

    def _observe(self) -> np.ndarray:
        m = self.measurement = self.plant.measure()
        q = m.q
        e_x, e_y, e_th, r = self.errors(q, self.k * self.dt)
        heading = self.model.arr.headings(np.zeros((1, self.vehicle.n)), q[None, NBODY : NBODY + self.model.nsw])[0]
        return np.array([e_x, e_y, e_th, q[IU], q[IV], q[IR], r["speed"], r["yaw_rate"], *m.omega, *heading], dtype=np.float64)

    # ------------------------------------------------------------ gymnasium

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.plant.reset()
        self.tracker.reset()
        self.k = 0
        obs = self._observe()
        return obs, {"time_s": 0.0}

    def step(self, action):
        steer, current = self.controls(action)
        omega = self.measurement.omega
        energy = float(np.sum(np.maximum(self._k_TN * current * omega, 0.0)) * self.dt)
        self.plant.advance(steer, current, self.dt)
        self.k += 1
        obs = self._observe()
        distance = math.hypot(obs[0], obs[1])
        finite = bool(np.all(np.isfinite(obs)))
        reward = -distance / ERROR_SCALE_M - self.energy_weight * energy if finite else -1e6
        terminated = (not finite) or distance > self.diverged_m
        truncated = self.k >= self.steps
        return (
            (obs if finite else np.zeros_like(obs)),
            float(reward),
            terminated,
            truncated,
            {"time_s": self.k * self.dt, "energy_J": energy},
        )


class TrackerPolicy:
    """The shipped controller (inverse-dynamics feedforward, Kanayama, wheel-speed PI) as a policy of the environment."""

    def __init__(self, env: PathTrackingEnv):
        self.env = env.unwrapped
        self.tracker = Tracker(self.env.model, self.env.reference, self.env.tracker.g)

    def reset(self) -> None:
        self.tracker.reset()

    def __call__(self, obs=None) -> np.ndarray:
        env = self.env
        steer, current = self.tracker(env.k * env.dt, env.measurement)
        return env.action_of(steer, current)
